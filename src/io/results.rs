//! Reading a run's result files back: the frame files (`trajectory.csv` or `.npy`) and
//! `energy.csv`, for plots, animations and comparisons.
//!
//! A table is opened in one pass that reads every row's time (and, for CSV, where each
//! row starts); [`ResultTable::visit`] then parses only the rows asked for. A torn last
//! line (a run killed mid-write, or one still running) is left out, never misread.

use super::output::{KeptFrames, Summary};
use std::io::{self, BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why result files could not be read.
#[derive(Debug, Error)]
pub enum ResultsError {
    /// The file could not be opened or read.
    #[error("cannot read `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: io::Error,
    },
    /// The file is not what springnet writes.
    #[error("`{}`{}: {message}", path.display(), line.map_or(String::new(), |l| format!(":{l}")))]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The 1-based line (CSV), if one is to blame.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

impl ResultsError {
    fn io(path: &Path, source: io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    fn corrupt(path: &Path, line: Option<usize>, message: impl Into<String>) -> Self {
        Self::Corrupt {
            path: path.to_path_buf(),
            line,
            message: message.into(),
        }
    }
}

impl Summary {
    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<Self, ResultsError> {
        let path = dir.join(super::output::SUMMARY_FILE);
        let mut text = String::new();
        super::folder::open_read(&path)
            .and_then(|file| {
                std::io::Read::read_to_string(&mut std::io::Read::take(file, 64 << 20), &mut text)
            })
            .map_err(|e| ResultsError::io(&path, e))?;
        serde_json::from_str(&text).map_err(|e| {
            ResultsError::corrupt(
                &path,
                Some(e.line()),
                format!("not a springnet summary: {e}"),
            )
        })
    }
}

/// A run read back: its summary and its frame file.
#[derive(Debug)]
pub struct RunResults {
    /// `summary.json`.
    pub summary: Summary,
    /// `trajectory.csv` or `.npy`.
    pub trajectory: Trajectory,
}

impl RunResults {
    /// Reads `dir/summary.json` and opens the frame file it describes.
    pub fn open(dir: &Path) -> Result<Self, ResultsError> {
        let summary = Summary::read(dir)?;
        let trajectory = Trajectory::open(dir, &summary)?;
        Ok(Self {
            summary,
            trajectory,
        })
    }
}

#[derive(Debug)]
enum Layout {
    /// Byte offset of every complete data row.
    Csv { row_starts: Vec<u64> },
    /// Offset of the first row; rows are `8 × columns` bytes.
    Npy { data_start: u64 },
}

/// A table of float rows with the time first: a frame file or `energy.csv`.
#[derive(Debug)]
pub struct ResultTable {
    path: PathBuf,
    layout: Layout,
    /// Column names (`t`, `x0`, `y0`, …); NPY files have none and get `c0`, `c1`, ….
    pub columns: Vec<String>,
    /// The time of every complete row (s).
    pub times: Vec<f64>,
    /// Every row's values, row after row, once [`keep_small`](Self::keep_small) has
    /// parsed them: [`visit`](Self::visit) then reads them from here.
    kept: std::sync::OnceLock<Vec<f64>>,
}

impl ResultTable {
    /// Opens a CSV table: reads its header and the time of every complete row.
    pub fn open_csv(path: &Path) -> Result<Self, ResultsError> {
        let file = super::folder::open_read(path).map_err(|e| ResultsError::io(path, e))?;
        let mut reader = BufReader::with_capacity(1 << 16, file);
        let mut line = Vec::new();
        reader
            .read_until(b'\n', &mut line)
            .map_err(|e| ResultsError::io(path, e))?;
        if line.last() != Some(&b'\n') {
            return Err(ResultsError::corrupt(
                path,
                Some(1),
                "no complete header line",
            ));
        }
        let header = std::str::from_utf8(&line)
            .map_err(|_| ResultsError::corrupt(path, Some(1), "the header is not UTF-8 text"))?;
        let columns: Vec<String> = header.trim_end().split(',').map(str::to_owned).collect();
        if columns.first().map(String::as_str) != Some("t") {
            return Err(ResultsError::corrupt(
                path,
                Some(1),
                "the header must start with `t`: this is not a springnet result file",
            ));
        }
        let mut offset = line.len() as u64;
        let (mut row_starts, mut times) = (Vec::new(), Vec::new());
        loop {
            line.clear();
            let n = reader
                .read_until(b'\n', &mut line)
                .map_err(|e| ResultsError::io(path, e))?;
            if n == 0 || line.last() != Some(&b'\n') {
                break; // the end, or a torn last line
            }
            let line_number = times.len() + 2;
            let first = line.split(|&b| b == b',').next().unwrap_or(&[]);
            let time = std::str::from_utf8(first)
                .ok()
                .and_then(|s| s.trim_end().parse::<f64>().ok())
                .ok_or_else(|| {
                    ResultsError::corrupt(path, Some(line_number), "the time is not a number")
                })?;
            row_starts.push(offset);
            times.push(time);
            offset += n as u64;
        }
        Ok(Self {
            path: path.to_path_buf(),
            layout: Layout::Csv { row_starts },
            columns,
            times,
            kept: std::sync::OnceLock::new(),
        })
    }

    /// Opens an NPY table (2-D little-endian float64, C order) and reads every row's time.
    pub fn open_npy(path: &Path) -> Result<Self, ResultsError> {
        let file = super::folder::open_read(path).map_err(|e| ResultsError::io(path, e))?;
        let length = file
            .metadata()
            .map_err(|e| ResultsError::io(path, e))?
            .len();
        let mut reader = BufReader::with_capacity(1 << 16, file);
        let bad = |message: &str| ResultsError::corrupt(path, None, message);
        let mut magic = [0u8; 10];
        reader
            .read_exact(&mut magic)
            .map_err(|_| bad("too short for an NPY file"))?;
        if &magic[..6] != b"\x93NUMPY" || magic[6] != 1 {
            return Err(bad("not an NPY version 1 file"));
        }
        let header_length = u16::from_le_bytes([magic[8], magic[9]]) as usize;
        let mut header = vec![0u8; header_length];
        reader
            .read_exact(&mut header)
            .map_err(|_| bad("the NPY header is cut short"))?;
        let header = String::from_utf8_lossy(&header);
        if !header.contains("'descr': '<f8'") || !header.contains("'fortran_order': False") {
            return Err(bad("expected little-endian float64 in C order"));
        }
        let columns: usize = header
            .split("'shape': (")
            .nth(1)
            .and_then(|s| s.split(')').next())
            .and_then(|s| s.split(',').nth(1))
            .and_then(|s| s.trim().parse().ok())
            .filter(|&c| c > 0)
            .ok_or_else(|| bad("the NPY header has no 2-D shape"))?;
        let data_start = 10 + header_length as u64;
        let row_bytes = 8 * columns as u64;
        let rows = length.saturating_sub(data_start) / row_bytes;
        let mut times = Vec::with_capacity(rows as usize);
        let mut row = vec![0u8; row_bytes as usize];
        for _ in 0..rows {
            reader
                .read_exact(&mut row)
                .map_err(|e| ResultsError::io(path, e))?;
            times.push(f64::from_le_bytes(row[..8].try_into().expect("8 bytes")));
        }
        Ok(Self {
            path: path.to_path_buf(),
            layout: Layout::Npy { data_start },
            columns: (0..columns).map(|c| format!("c{c}")).collect(),
            times,
            kept: std::sync::OnceLock::new(),
        })
    }

    /// The file read.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of complete rows.
    pub fn rows(&self) -> usize {
        self.times.len()
    }

    /// Parses every row of a CSV table of at most `max_values` numbers once, for the
    /// [`visit`](Self::visit)s that follow: the drawing of a run visits its frames twice,
    /// for the snapshots and for y(t), on two threads, and parsing them twice cost the
    /// 40 × 40 sheet's drawing 0.8 ms. Anything unexpected (a row that does not parse,
    /// a file changed since it was opened) keeps nothing, and the visits then read the
    /// file and report it as they always do.
    pub fn keep_small(&self, max_values: usize) {
        let Layout::Csv { row_starts } = &self.layout else {
            return; // NPY rows are read, not parsed
        };
        let (rows, columns) = (self.times.len(), self.columns.len());
        if rows == 0 || rows.saturating_mul(columns) > max_values || self.kept.get().is_some() {
            return;
        }
        let Some(values) = self.parse_every_row(row_starts) else {
            return;
        };
        let _ = self.kept.set(values);
    }

    /// Every row of the CSV table, parsed; `None` if any is not as [`open_csv`] found it.
    ///
    /// [`open_csv`]: Self::open_csv
    fn parse_every_row(&self, row_starts: &[u64]) -> Option<Vec<f64>> {
        let mut file = super::folder::open_read(&self.path).ok()?;
        let first = row_starts[0];
        file.seek(SeekFrom::Start(first)).ok()?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).ok()?;
        let mut values = Vec::with_capacity(self.times.len() * self.columns.len());
        let mut row = Vec::with_capacity(self.columns.len());
        for (r, &start) in row_starts.iter().enumerate() {
            let from = usize::try_from(start - first).ok()?;
            let line = bytes.get(from..)?;
            let end = line.iter().position(|&b| b == b'\n')?;
            row.clear();
            self.parse_csv_row(r + 2, &line[..=end], &mut row).ok()?;
            if row[0].to_bits() != self.times[r].to_bits() {
                return None;
            }
            values.extend_from_slice(&row);
        }
        Some(values)
    }

    /// Calls `each(row, values)` for every row in `rows` (ascending, each below
    /// [`rows`](Self::rows)), in that order; `values` holds every column, the time first.
    pub fn visit(
        &self,
        rows: &[usize],
        mut each: impl FnMut(usize, &[f64]) -> Result<(), ResultsError>,
    ) -> Result<(), ResultsError> {
        if let Some(kept) = self.kept.get() {
            let columns = self.columns.len();
            for &row in rows {
                each(row, &kept[row * columns..(row + 1) * columns])?;
            }
            return Ok(());
        }
        let file =
            super::folder::open_read(&self.path).map_err(|e| ResultsError::io(&self.path, e))?;
        let mut reader = BufReader::with_capacity(1 << 16, file);
        let mut values = Vec::with_capacity(self.columns.len());
        let mut bytes = Vec::new();
        let mut position: Option<u64> = None;
        for &row in rows {
            values.clear();
            match &self.layout {
                Layout::Csv { row_starts } => {
                    let start = row_starts[row];
                    if position != Some(start) {
                        reader
                            .seek(SeekFrom::Start(start))
                            .map_err(|e| ResultsError::io(&self.path, e))?;
                    }
                    bytes.clear();
                    let n = reader
                        .read_until(b'\n', &mut bytes)
                        .map_err(|e| ResultsError::io(&self.path, e))?;
                    position = Some(start + n as u64);
                    self.parse_csv_row(row + 2, &bytes, &mut values)?;
                }
                Layout::Npy { data_start } => {
                    let row_bytes = 8 * self.columns.len() as u64;
                    let start = data_start + row as u64 * row_bytes;
                    if position != Some(start) {
                        reader
                            .seek(SeekFrom::Start(start))
                            .map_err(|e| ResultsError::io(&self.path, e))?;
                    }
                    bytes.resize(row_bytes as usize, 0);
                    reader
                        .read_exact(&mut bytes)
                        .map_err(|e| ResultsError::io(&self.path, e))?;
                    position = Some(start + row_bytes);
                    values.extend(
                        bytes
                            .chunks_exact(8)
                            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))),
                    );
                }
            }
            each(row, &values)?;
        }
        Ok(())
    }

    fn parse_csv_row(
        &self,
        line_number: usize,
        bytes: &[u8],
        values: &mut Vec<f64>,
    ) -> Result<(), ResultsError> {
        let text = std::str::from_utf8(bytes)
            .map_err(|_| ResultsError::corrupt(&self.path, Some(line_number), "not UTF-8 text"))?;
        for field in text.trim_end().split(',') {
            let value = field.parse::<f64>().map_err(|_| {
                ResultsError::corrupt(
                    &self.path,
                    Some(line_number),
                    format!("`{}` is not a number", crate::limits::quote(field)),
                )
            })?;
            values.push(value);
        }
        if values.len() != self.columns.len() {
            return Err(ResultsError::corrupt(
                &self.path,
                Some(line_number),
                format!(
                    "{} values, but the header names {} columns",
                    values.len(),
                    self.columns.len()
                ),
            ));
        }
        Ok(())
    }
}

/// The positions a run kept: a [`ResultTable`] and the nodes its columns hold.
#[derive(Debug)]
pub struct Trajectory {
    /// The rows: `t` and then `dim` coordinates per node of [`nodes`](Self::nodes) (m).
    pub table: ResultTable,
    /// 2 or 3.
    pub dim: usize,
    /// The node of each group of `dim` columns.
    pub nodes: Vec<usize>,
}

impl Trajectory {
    /// Opens the frame file in `dir` (`trajectory.csv`, else `trajectory.npy`) of the run
    /// `record` describes.
    pub fn open(dir: &Path, record: &Summary) -> Result<Self, ResultsError> {
        let csv = dir.join(super::output::TRAJECTORY_FILE);
        let npy = dir.join(super::output::TRAJECTORY_NPY);
        let dim = record.dim;
        let (table, nodes) = if csv.exists() {
            let table = ResultTable::open_csv(&csv)?;
            let nodes = nodes_of_header(&table.columns, dim)
                .map_err(|message| ResultsError::corrupt(&csv, Some(1), message))?;
            (table, nodes)
        } else if npy.exists() {
            let table = ResultTable::open_npy(&npy)?;
            let nodes = record
                .output_nodes
                .clone()
                .unwrap_or_else(|| (0..record.nodes).collect());
            if table.columns.len() != 1 + dim * nodes.len() {
                return Err(ResultsError::corrupt(
                    &npy,
                    None,
                    format!(
                        "{} columns, but summary.json describes 1 + {dim} × {} nodes",
                        table.columns.len(),
                        nodes.len()
                    ),
                ));
            }
            (table, nodes)
        } else {
            return Err(ResultsError::io(
                &csv,
                io::Error::new(
                    io::ErrorKind::NotFound,
                    "no trajectory.csv or trajectory.npy: is this a springnet output folder?",
                ),
            ));
        };
        if let Some(&node) = nodes.iter().find(|&&n| n >= record.nodes) {
            return Err(ResultsError::corrupt(
                table.path(),
                Some(1),
                format!("node {node}, but the run had {} nodes", record.nodes),
            ));
        }
        Ok(Self { table, dim, nodes })
    }

    /// The frame file in `dir` of the run `record` describes, from the rows its writer
    /// kept as it wrote them ([`KeptFrames`]): what [`open`](Self::open) would read and
    /// parse, without the file. `None` where they cannot be that (another dimension, or
    /// values that are not whole rows): read the file then.
    pub fn from_kept(dir: &Path, record: &Summary, kept: KeptFrames) -> Option<Self> {
        let KeptFrames {
            dim, nodes, values, ..
        } = kept;
        let header = super::output::header_for(dim, &nodes, "");
        let columns: Vec<String> = header.split(',').map(str::to_owned).collect();
        if dim != record.dim || columns.len() != 1 + dim * nodes.len() {
            return None;
        }
        if values.len() % columns.len() != 0 {
            return None;
        }
        let times = values
            .chunks_exact(columns.len())
            .map(|row| row[0])
            .collect();
        let table = ResultTable {
            path: dir.join(super::output::TRAJECTORY_FILE),
            layout: Layout::Csv {
                row_starts: Vec::new(),
            },
            columns,
            times,
            kept: std::sync::OnceLock::from(values),
        };
        Some(Self { table, dim, nodes })
    }

    /// The column of coordinate `axis` (0 = x) of `node`, if the file holds that node.
    pub fn column(&self, node: usize, axis: usize) -> Option<usize> {
        // The `k`-th node is node `k` in a file of every node (the default): no search.
        let k = match self.nodes.get(node) {
            Some(&n) if n == node => Some(node),
            _ => self.nodes.iter().position(|&n| n == node),
        };
        k.map(|k| 1 + k * self.dim + axis)
    }

    /// Whether every node of a network of `node_count` nodes is in the file, in order.
    pub fn has_every_node(&self, node_count: usize) -> bool {
        self.nodes.len() == node_count && self.nodes.iter().enumerate().all(|(i, &n)| i == n)
    }
}

/// The nodes of a frame file's header `t,x0,y0,x1,y1,…` (`x,y,z` in 3D).
fn nodes_of_header(columns: &[String], dim: usize) -> Result<Vec<usize>, String> {
    let axes = &["x", "y", "z"][..dim];
    let data = &columns[1..];
    if data.len() % dim != 0 {
        return Err(format!(
            "{} coordinate columns is not a multiple of the dimension {dim}",
            data.len()
        ));
    }
    data.chunks_exact(dim)
        .map(|group| {
            let node = group[0]
                .strip_prefix('x')
                .and_then(|n| n.parse::<usize>().ok())
                .ok_or_else(|| format!("column `{}` is not `x<node>`", group[0]))?;
            for (name, axis) in group.iter().zip(axes) {
                if *name != format!("{axis}{node}") {
                    return Err(format!("column `{name}`, expected `{axis}{node}`"));
                }
            }
            Ok(node)
        })
        .collect()
}

/// The row whose time is nearest `t`: a search over the kept times, never a float
/// comparison for equality. Ties go to the earlier row. `times` must be ascending and not
/// empty.
pub fn nearest_row(times: &[f64], t: f64) -> usize {
    let after = times.partition_point(|&time| time < t);
    match after {
        0 => 0,
        n if n == times.len() => n - 1,
        n => {
            if t - times[n - 1] <= times[n] - t {
                n - 1
            } else {
                n
            }
        }
    }
}

/// `count` rows spread evenly over `0..rows` (all of them when there are fewer), the first
/// and the last included.
pub fn spread_rows(rows: usize, count: usize) -> Vec<usize> {
    if rows <= count {
        return (0..rows).collect();
    }
    if count < 2 {
        return vec![0; count];
    }
    let mut picked: Vec<usize> = (0..count)
        .map(|i| ((i as f64) * (rows - 1) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    picked.dedup();
    picked
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_row_takes_the_closest_kept_time() {
        // Δt = 0.3 s: t = 1 lies between 0.9 and 1.2; 0.9 is nearer.
        let times: Vec<f64> = (0..=10).map(|k| k as f64 * 0.3).collect();
        assert_eq!(nearest_row(&times, 1.0), 3);
        assert_eq!(nearest_row(&times, 1.1), 4);
        assert_eq!(nearest_row(&times, -5.0), 0);
        assert_eq!(nearest_row(&times, 99.0), 10);
        // 0.1 + 0.2 is stored as 0.30000000000000004; asking for 0.3 still finds it.
        let times = [0.0, 0.1, 0.1 + 0.2, 0.4];
        assert_eq!(nearest_row(&times, 0.3), 2);
    }

    /// A file of every node finds a node's columns without a search; a file of some
    /// nodes (`output_nodes`), and one whose nodes are in another order, by their place.
    #[test]
    fn a_nodes_columns_follow_its_place_in_the_file() {
        let table = |nodes: &[usize], dim: usize| Trajectory {
            table: ResultTable {
                path: PathBuf::new(),
                layout: Layout::Npy { data_start: 0 },
                columns: vec!["t".into(); 1 + dim * nodes.len()],
                times: Vec::new(),
                kept: std::sync::OnceLock::new(),
            },
            dim,
            nodes: nodes.to_vec(),
        };
        let every = table(&[0, 1, 2, 3], 2);
        assert_eq!(every.column(0, 0), Some(1));
        assert_eq!(every.column(2, 1), Some(6));
        assert_eq!(every.column(4, 0), None);
        let some = table(&[3, 7, 1], 3);
        assert_eq!(some.column(7, 2), Some(1 + 3 + 2));
        assert_eq!(some.column(1, 0), Some(1 + 6));
        // Node 1 is not the file's second node here, nor is node 0 in it.
        assert_eq!(some.column(0, 0), None);
        assert_eq!(some.column(2, 0), None);
    }

    fn scratch(name: &str, text: &[u8]) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("springnet-results-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("trajectory.csv");
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_torn_last_line_is_left_out_and_rows_are_read_by_offset() {
        // A run killed mid-write: the last line has no newline.
        let path = scratch("torn", b"t,x0,y0\n0.0,1.0,2.0\n0.1,1.5,2.5\n0.2,1.7");
        let table = ResultTable::open_csv(&path).unwrap();
        assert_eq!(table.times, vec![0.0, 0.1]);
        let mut seen = Vec::new();
        table
            .visit(&[1], |row, values| {
                seen.push((row, values.to_vec()));
                Ok(())
            })
            .unwrap();
        assert_eq!(seen, vec![(1, vec![0.1, 1.5, 2.5])]);
    }

    #[test]
    fn a_bad_row_is_an_error_with_its_line() {
        let path = scratch("bad", b"t,x0,y0\n0.0,1.0,2.0\n0.1,oops,2.5\n");
        let table = ResultTable::open_csv(&path).unwrap();
        let error = table.visit(&[0, 1], |_, _| Ok(())).unwrap_err();
        let text = error.to_string();
        assert!(
            text.ends_with("trajectory.csv`:3: `oops` is not a number"),
            "{text}"
        );
        let path = scratch("short", b"t,x0,y0\n0.0,1.0\n");
        let error = ResultTable::open_csv(&path)
            .unwrap()
            .visit(&[0], |_, _| Ok(()))
            .unwrap_err();
        assert!(error
            .to_string()
            .contains(":2: 2 values, but the header names 3 columns"));
        let path = scratch("header", b"x0,y0\n");
        let error = ResultTable::open_csv(&path).unwrap_err();
        assert!(error
            .to_string()
            .contains(":1: the header must start with `t`"));
    }

    #[test]
    fn rows_kept_in_memory_are_visited_as_the_file_reads_and_anything_odd_keeps_none() {
        let text = b"t,x0,y0\n0.0,1.0,2.0\n0.1,1.5,-0.0\n0.2,1e-5,0.30000000000000004\n0.3,1.7";
        let visited = |table: &ResultTable, rows: &[usize]| {
            let mut seen = Vec::new();
            table
                .visit(rows, |row, values| {
                    seen.push((row, values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()));
                    Ok(())
                })
                .map(|()| seen)
                .map_err(|e| e.to_string())
        };
        let path = scratch("kept", text);
        let (read, kept) = (
            ResultTable::open_csv(&path).unwrap(),
            ResultTable::open_csv(&path).unwrap(),
        );
        kept.keep_small(1 << 20);
        assert!(kept.kept.get().is_some());
        assert!(read.kept.get().is_none());
        for rows in [&[0, 1, 2][..], &[1], &[0, 2], &[]] {
            assert_eq!(visited(&kept, rows), visited(&read, rows), "rows {rows:?}");
        }
        // More numbers than allowed: nothing kept.
        let large = ResultTable::open_csv(&path).unwrap();
        large.keep_small(8);
        assert!(large.kept.get().is_none());
        // A bad row keeps nothing, and the visit reports it with its line as before.
        let path = scratch("kept-bad", b"t,x0,y0\n0.0,1.0,2.0\n0.1,oops,2.5\n");
        let table = ResultTable::open_csv(&path).unwrap();
        table.keep_small(1 << 20);
        assert!(table.kept.get().is_none());
        let error = visited(&table, &[0, 1]).unwrap_err();
        assert!(error.ends_with(":3: `oops` is not a number"), "{error}");
        // A file rewritten since it was opened (another time in a row) keeps nothing.
        let path = scratch("kept-changed", b"t,x0\n0.0,1.0\n0.1,2.0\n");
        let table = ResultTable::open_csv(&path).unwrap();
        std::fs::write(&path, b"t,x0\n0.0,1.0\n0.5,2.0\n").unwrap();
        table.keep_small(1 << 20);
        assert!(table.kept.get().is_none());
    }

    #[test]
    fn spread_rows_keeps_the_ends() {
        assert_eq!(spread_rows(11, 3), vec![0, 5, 10]);
        assert_eq!(spread_rows(3, 10), vec![0, 1, 2]);
        assert_eq!(spread_rows(1001, 5), vec![0, 250, 500, 750, 1000]);
        assert_eq!(spread_rows(0, 5), Vec::<usize>::new());
    }
}
