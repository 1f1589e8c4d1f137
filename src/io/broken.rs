//! `broken.csv`: the springs that broke (`spring,t,strain`, one row per break, in time
//! order), written as the frames that follow each break are kept, and read back by a
//! resumed run, for which the broken springs are part of the state.

use super::folder;
use super::output::write_float;
use super::resume::ResumeError;
use crate::physics::fracture::Break;
use crate::simulate::{Frame, FrameSink};
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::Path;

/// Name of the file of broken springs.
pub const BROKEN_FILE: &str = "broken.csv";

/// Its header.
pub const BROKEN_HEADER: &str = "spring,t,strain";

/// Streams the breaks to `broken.csv`: at each kept frame, the breaks since the frame
/// before, flushed at once (so the file never lags behind the frame files).
#[derive(Debug)]
pub struct BrokenWriter {
    out: BufWriter<std::fs::File>,
    written: usize,
    row: Vec<u8>,
}

impl BrokenWriter {
    /// Creates `dir/broken.csv` with its header.
    pub fn create(dir: &Path) -> io::Result<Self> {
        let mut out = BufWriter::new(folder::create(&dir.join(BROKEN_FILE))?);
        out.write_all(BROKEN_HEADER.as_bytes())?;
        out.write_all(b"\n")?;
        out.flush()?;
        Ok(Self {
            out,
            written: 0,
            row: Vec::new(),
        })
    }

    /// Opens `dir/broken.csv` (cut by [`read_broken`]) to append to; it holds `written`
    /// breaks.
    pub fn append(dir: &Path, written: usize) -> io::Result<Self> {
        Ok(Self {
            out: BufWriter::new(folder::append(&dir.join(BROKEN_FILE))?),
            written,
            row: Vec::new(),
        })
    }
}

impl FrameSink for BrokenWriter {
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let new = frame.broken.get(self.written..).unwrap_or_default();
        if new.is_empty() {
            return Ok(());
        }
        for b in new {
            self.row.clear();
            self.row.extend_from_slice(b.spring.to_string().as_bytes());
            self.row.push(b',');
            write_float(&mut self.row, b.t);
            self.row.push(b',');
            write_float(&mut self.row, b.strain);
            self.row.push(b'\n');
            self.out.write_all(&self.row)?;
        }
        self.written += new.len();
        self.out.flush()
    }
}

/// Reads `dir/broken.csv` back for a run resumed at time `t` (s) of a network of
/// `springs` springs: the breaks up to `t`, and the file cut after them (a torn last
/// line and later breaks removed); returns them and the bytes cut.
pub fn read_broken(dir: &Path, t: f64, springs: usize) -> Result<(Vec<Break>, u64), ResumeError> {
    let path = dir.join(BROKEN_FILE);
    let io_error = |source| ResumeError::Io {
        path: path.clone(),
        source,
    };
    let corrupt = |line: usize, message: String| ResumeError::Corrupt {
        path: path.clone(),
        line,
        message,
    };
    let mut reader = BufReader::new(folder::open_read(&path).map_err(io_error)?);
    let mut line = String::new();
    let mut offset = reader.read_line(&mut line).map_err(io_error)? as u64;
    if line.trim_end_matches('\n') != BROKEN_HEADER {
        return Err(corrupt(
            1,
            format!("the header is not `{BROKEN_HEADER}`: not a springnet file of broken springs"),
        ));
    }
    let mut breaks: Vec<Break> = Vec::new();
    for number in 2.. {
        line.clear();
        let n = reader.read_line(&mut line).map_err(io_error)?;
        if n == 0 || !line.ends_with('\n') {
            break; // the end, or a torn last line
        }
        let b = parse_break(line.trim_end(), springs).map_err(|m| corrupt(number, m))?;
        if b.t > t {
            break;
        }
        if breaks.last().is_some_and(|last| last.t > b.t) {
            return Err(corrupt(number, "the breaks are not in time order".into()));
        }
        breaks.push(b);
        offset += n as u64;
    }
    let file = folder::open_write(&path).map_err(io_error)?;
    let length = file.metadata().map_err(io_error)?.len();
    file.set_len(offset).map_err(io_error)?;
    Ok((breaks, length - offset))
}

/// One row, `spring,t,strain`.
fn parse_break(row: &str, springs: usize) -> Result<Break, String> {
    let fields: Vec<&str> = row.split(',').collect();
    let [spring, t, strain] = fields[..] else {
        return Err(format!(
            "{} values, expected 3 (spring,t,strain)",
            fields.len()
        ));
    };
    let spring: usize = spring
        .parse()
        .ok()
        .filter(|&s| s < springs)
        .ok_or_else(|| {
            format!(
                "`{}` is not a spring of this network (0 to {})",
                crate::limits::quote(spring),
                springs.saturating_sub(1)
            )
        })?;
    let number = |text: &str| {
        text.parse::<f64>()
            .map_err(|_| format!("`{}` is not a number", crate::limits::quote(text)))
    };
    Ok(Break {
        spring,
        t: number(t)?,
        strain: number(strain)?,
    })
}
