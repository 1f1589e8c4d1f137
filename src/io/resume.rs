//! Reading a run's result files back to resume it from its last complete frame.
//!
//! Each CSV file is cut after its last complete line (a killed run may leave a torn
//! one), and all of them to the same number of frames. The last frame's positions and
//! velocities read back bit-exact (they were written in shortest round-trip form), so
//! the resumed run repeats the uninterrupted one.

use super::output::{
    header, reactions_header, ContactColumns, EnergyColumns, EnergyHistory, CONTACTS_FILE,
    ENERGY_FILE, REACTIONS_FILE, TRAJECTORY_FILE, VELOCITY_FILE, WORK_FILE, WORK_HEADER,
};
use crate::integrate::State;
use crate::network::Network;
use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a run's files cannot be resumed from.
#[derive(Debug, Error)]
pub enum ResumeError {
    /// A file could not be read or cut.
    #[error("cannot resume from `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: io::Error,
    },
    /// A file does not hold what this scenario writes.
    #[error("cannot resume from `{}:{line}`: {message}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Where a resumed run starts.
#[derive(Clone, Debug, PartialEq)]
pub struct ResumePoint {
    /// Frames left in every file (the initial one included).
    pub frames: usize,
    /// The state of the last frame (`dissipated` from `energy.csv` when it has it).
    pub state: State,
    /// What `energy.csv` holds, if it is kept.
    pub energy: Option<EnergyHistory>,
    /// Bytes cut off the files: torn last lines and frames missing from another file.
    pub bytes_cut: u64,
}

/// One CSV file of a run.
struct Csv {
    path: PathBuf,
    header: String,
    columns: usize,
}

impl Csv {
    /// Counts the complete data lines after a header that must be `self.header`.
    fn complete_rows(&self) -> Result<usize, ResumeError> {
        let mut reader = self.open()?;
        let mut line = Vec::new();
        self.read_header(&mut reader, &mut line)?;
        let mut rows = 0;
        loop {
            line.clear();
            let n = reader
                .read_until(b'\n', &mut line)
                .map_err(|e| self.io(e))?;
            if n == 0 || line.last() != Some(&b'\n') {
                return Ok(rows);
            }
            rows += 1;
        }
    }

    /// Cuts the file after `rows` data lines; returns every row kept, parsed, through
    /// `each` (called with the 1-based line and the values), and the bytes cut.
    fn cut_after(
        &self,
        rows: usize,
        mut each: impl FnMut(usize, &[f64]),
    ) -> Result<u64, ResumeError> {
        let mut reader = self.open()?;
        let mut line = Vec::new();
        let mut offset = self.read_header(&mut reader, &mut line)? as u64;
        let mut values = Vec::with_capacity(self.columns);
        for row in 0..rows {
            line.clear();
            offset += reader
                .read_until(b'\n', &mut line)
                .map_err(|e| self.io(e))? as u64;
            let line_number = row + 2;
            let text = std::str::from_utf8(&line)
                .map_err(|_| self.corrupt(line_number, "not UTF-8 text".into()))?;
            values.clear();
            for field in text.trim_end().split(',') {
                let value = field.parse::<f64>().map_err(|_| {
                    self.corrupt(
                        line_number,
                        format!("`{}` is not a number", crate::limits::quote(field)),
                    )
                })?;
                values.push(value);
            }
            if values.len() != self.columns {
                return Err(self.corrupt(
                    line_number,
                    format!("{} values, expected {}", values.len(), self.columns),
                ));
            }
            each(line_number, &values);
        }
        let file = super::folder::open_write(&self.path).map_err(|e| self.io(e))?;
        let length = file.metadata().map_err(|e| self.io(e))?.len();
        file.set_len(offset).map_err(|e| self.io(e))?;
        Ok(length - offset)
    }

    fn open(&self) -> Result<BufReader<File>, ResumeError> {
        super::folder::open_read(&self.path)
            .map(|f| BufReader::with_capacity(1 << 16, f))
            .map_err(|e| self.io(e))
    }

    /// Reads the header line into `line`; returns its length in bytes.
    fn read_header(
        &self,
        reader: &mut BufReader<File>,
        line: &mut Vec<u8>,
    ) -> Result<usize, ResumeError> {
        let n = reader.read_until(b'\n', line).map_err(|e| self.io(e))?;
        if line.strip_suffix(b"\n") != Some(self.header.as_bytes()) {
            return Err(self.corrupt(
                1,
                format!(
                    "the header is not `{}`: these results are of another network",
                    crate::limits::quote(&self.header)
                ),
            ));
        }
        Ok(n)
    }

    fn io(&self, source: io::Error) -> ResumeError {
        ResumeError::Io {
            path: self.path.clone(),
            source,
        }
    }

    fn corrupt(&self, line: usize, message: String) -> ResumeError {
        ResumeError::Corrupt {
            path: self.path.clone(),
            line,
            message,
        }
    }
}

/// Prepares `dir` to resume a run of `network`: cuts every CSV file to the frames all of
/// them hold complete, and reads the last one. `energy` has the columns of `energy.csv`
/// when the run keeps it. `None` when no frame is complete: the run starts over.
pub fn prepare(
    dir: &Path,
    network: &Network,
    energy: Option<EnergyColumns>,
) -> Result<Option<ResumePoint>, ResumeError> {
    prepare_with_contacts(dir, network, energy, ContactColumns::default())
}

/// [`prepare`], cutting `contacts.csv` too when the run has obstacles (`contacts`'
/// columns), and reading the adaptive barrier stiffness back from its `kappa` column.
pub fn prepare_with_contacts(
    dir: &Path,
    network: &Network,
    energy: Option<EnergyColumns>,
    contacts: ContactColumns,
) -> Result<Option<ResumePoint>, ResumeError> {
    prepare_at_most(dir, network, energy, contacts, false, usize::MAX)
}

/// [`prepare_with_contacts`], cutting `work.csv` too where `work` (a run that does work
/// and keeps no `energy.csv`: the work so far is read from it), and keeping at most
/// `max_rows` frames (to resume from an earlier frame than the last complete one).
pub fn prepare_at_most(
    dir: &Path,
    network: &Network,
    energy: Option<EnergyColumns>,
    contacts: ContactColumns,
    work: bool,
    max_rows: usize,
) -> Result<Option<ResumePoint>, ResumeError> {
    let (dim, nodes) = (network.dim(), network.node_count());
    let frames_of = |name: &str, prefix: &str| Csv {
        path: dir.join(name),
        header: header(dim, nodes, prefix),
        columns: 1 + dim * nodes,
    };
    let trajectory = frames_of(TRAJECTORY_FILE, "");
    let velocity = frames_of(VELOCITY_FILE, "v");
    let energy_csv = energy.map(|columns| Csv {
        path: dir.join(ENERGY_FILE),
        header: columns.header(),
        columns: columns.count(),
    });
    let reactions_csv = (!network.loading().is_empty()).then(|| Csv {
        path: dir.join(REACTIONS_FILE),
        header: reactions_header(network),
        columns: 1 + network.loading().support_dofs().len(),
    });
    let contacts_csv = (contacts.obstacles > 0).then(|| Csv {
        path: dir.join(CONTACTS_FILE),
        header: contacts.header(),
        columns: contacts.count(),
    });
    let work_csv = work.then(|| Csv {
        path: dir.join(WORK_FILE),
        header: WORK_HEADER.to_string(),
        columns: 4,
    });
    let mut files = vec![&trajectory, &velocity];
    files.extend(energy_csv.as_ref());
    files.extend(work_csv.as_ref());
    files.extend(contacts_csv.as_ref());
    files.extend(reactions_csv.as_ref());
    let mut rows = max_rows;
    for file in &files {
        rows = rows.min(file.complete_rows()?);
    }
    let mut bytes_cut = 0;
    let mut positions = Vec::new();
    let mut times = Vec::new();
    bytes_cut += trajectory.cut_after(rows, |_, v| {
        positions.clear();
        positions.extend_from_slice(&v[1..]);
        times.push(v[0]);
    })?;
    // The first frame (line, time) whose time differs between the files.
    let mut mismatch: Option<(usize, f64)> = None;
    let mut check_time = |line: usize, time: f64| {
        if times[line - 2].to_bits() != time.to_bits() {
            mismatch.get_or_insert((line, time));
        }
    };
    let mut velocities = Vec::new();
    bytes_cut += velocity.cut_after(rows, |line, v| {
        velocities.clear();
        velocities.extend_from_slice(&v[1..]);
        check_time(line, v[0]);
    })?;
    let mut history: Option<EnergyHistory> = None;
    if let (Some(csv), Some(columns)) = (&energy_csv, energy) {
        bytes_cut += csv.cut_after(rows, |line, v| {
            check_time(line, v[0]);
            EnergyHistory::push(&mut history, columns, columns.energies(v));
        })?;
    }
    // `[external, supports, actuation]` at the last frame, from `work.csv`.
    let mut work_done = None;
    if let Some(csv) = &work_csv {
        bytes_cut += csv.cut_after(rows, |line, v| {
            check_time(line, v[0]);
            work_done = Some([v[1], v[2], v[3]]);
        })?;
    }
    if let Some(csv) = &reactions_csv {
        bytes_cut += csv.cut_after(rows, |line, v| check_time(line, v[0]))?;
    }
    // κ of the last frame where it adapts (its last column), else 0: the fixed κ.
    let mut barrier_stiffness = 0.0;
    if let Some(csv) = &contacts_csv {
        bytes_cut += csv.cut_after(rows, |line, v| {
            check_time(line, v[0]);
            if contacts.kappa {
                barrier_stiffness = v[v.len() - 1];
            }
        })?;
        let stiffness = barrier_stiffness.is_finite() && barrier_stiffness > 0.0;
        if contacts.kappa && rows > 0 && !stiffness {
            return Err(csv.corrupt(
                rows + 1,
                format!(
                    "kappa = {barrier_stiffness}: the barrier stiffness must be a finite \
                     number > 0 (J/m²)"
                ),
            ));
        }
    }
    if let Some((line, time)) = mismatch {
        return Err(ResumeError::Corrupt {
            path: dir.to_path_buf(),
            line,
            message: format!("the files disagree on the time of this frame ({time} s)"),
        });
    }
    if rows == 0 {
        return Ok(None);
    }
    let time = *times.last().expect("rows > 0");
    let [load_work, support_work, actuation] = match (work_done, history) {
        (Some(work), _) => work,
        (None, Some(h)) => [h.last.external, h.last.supports, h.last.actuation],
        (None, None) => [0.0; 3],
    };
    Ok(Some(ResumePoint {
        frames: rows,
        state: State {
            time,
            positions,
            velocities,
            dissipated: history.map_or(0.0, |h| h.last.dissipated),
            actuation,
            load_work,
            support_work,
            fracture: history.map_or(0.0, |h| h.last.fracture),
            friction: history.map_or(0.0, |h| h.last.friction),
            barrier_stiffness,
            stiffening: history.map_or(0.0, |h| h.last.stiffening),
        },
        energy: history,
        bytes_cut,
    }))
}
