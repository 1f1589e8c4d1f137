//! Result files: `trajectory.csv`, `velocity.csv` (streamed as the run goes) and
//! `summary.json` (written atomically at the end).
//!
//! Floats are written in Rust's shortest round-trip form, so every value reads back
//! bit-exact.

use crate::integrate::State;
use crate::simulate::FrameSink;
use serde::Serialize;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Name of the positions file.
pub const TRAJECTORY_FILE: &str = "trajectory.csv";
/// Name of the velocities file.
pub const VELOCITY_FILE: &str = "velocity.csv";
/// Name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";

/// Buffered rows reach the disk at least this often.
const FLUSH_INTERVAL: Duration = Duration::from_millis(200);

/// Streams kept frames to `trajectory.csv` and `velocity.csv`.
#[derive(Debug)]
pub struct CsvFrameWriter {
    trajectory: BufWriter<File>,
    velocity: BufWriter<File>,
    row: String,
    last_flush: Instant,
}

fn header(dim: usize, nodes: usize, prefix: &str) -> String {
    let mut h = String::from("t");
    for n in 0..nodes {
        for axis in &["x", "y", "z"][..dim] {
            let _ = write!(h, ",{prefix}{axis}{n}");
        }
    }
    h.push('\n');
    h
}

impl CsvFrameWriter {
    /// Creates `dir` if needed and both CSV files in it, with their headers.
    pub fn create(dir: &Path, dim: usize, nodes: usize) -> io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let open = |name: &str, prefix: &str| -> io::Result<BufWriter<File>> {
            let mut w = BufWriter::with_capacity(1 << 16, File::create(dir.join(name))?);
            w.write_all(header(dim, nodes, prefix).as_bytes())?;
            Ok(w)
        };
        Ok(Self {
            trajectory: open(TRAJECTORY_FILE, "")?,
            velocity: open(VELOCITY_FILE, "v")?,
            row: String::new(),
            last_flush: Instant::now(),
        })
    }

    /// Flushes both files.
    pub fn flush(&mut self) -> io::Result<()> {
        self.trajectory.flush()?;
        self.velocity.flush()
    }

    fn write_row(
        row: &mut String,
        out: &mut BufWriter<File>,
        time: f64,
        values: &[f64],
    ) -> io::Result<()> {
        row.clear();
        let _ = write!(row, "{time:?}");
        for v in values {
            let _ = write!(row, ",{v:?}");
        }
        row.push('\n');
        out.write_all(row.as_bytes())
    }
}

impl FrameSink for CsvFrameWriter {
    fn frame(&mut self, _step: usize, state: &State) -> io::Result<()> {
        Self::write_row(
            &mut self.row,
            &mut self.trajectory,
            state.time,
            &state.positions,
        )?;
        Self::write_row(
            &mut self.row,
            &mut self.velocity,
            state.time,
            &state.velocities,
        )?;
        if self.last_flush.elapsed() >= FLUSH_INTERVAL {
            self.flush()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }
}

impl Drop for CsvFrameWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// Newton iteration counts of a run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct NewtonCounts {
    /// Over all steps.
    pub total: usize,
    /// Most in one step.
    pub max: usize,
}

/// The state at the end of a run, per node.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct FinalState {
    /// Time (s).
    pub t: f64,
    /// `[[x, y], …]` (m).
    pub positions: Vec<Vec<f64>>,
    /// `[[vx, vy], …]` (m/s).
    pub velocities: Vec<Vec<f64>>,
}

impl FinalState {
    /// Splits a flat state into per-node rows.
    pub fn from_state(state: &State, dim: usize) -> Self {
        let rows = |v: &[f64]| v.chunks_exact(dim).map(<[f64]>::to_vec).collect();
        Self {
            t: state.time,
            positions: rows(&state.positions),
            velocities: rows(&state.velocities),
        }
    }
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// `completed` or `failed`.
    pub status: String,
    /// Why the run failed, if it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The scenario's name.
    pub name: String,
    /// The method.
    pub method: String,
    /// Time step (s).
    pub dt: f64,
    /// End time asked for (s).
    pub t_end: f64,
    /// Steps completed.
    pub steps: usize,
    /// Steps planned.
    pub steps_planned: usize,
    /// Frames in the CSV files.
    pub frames: usize,
    /// Keep every n-th step.
    pub output_every: usize,
    /// 2 or 3.
    pub dim: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of springs.
    pub springs: usize,
    /// Number of free DOFs.
    pub free_dofs: usize,
    /// Newton tolerance on the 2-norm of the free residual (N).
    pub tolerance: f64,
    /// Newton iteration limit.
    pub max_iterations: usize,
    /// Newton iterations.
    pub newton_iterations: NewtonCounts,
    /// Wall-clock time of the time loop (s).
    pub wall_seconds: f64,
    /// The last completed state.
    #[serde(rename = "final")]
    pub final_state: FinalState,
    /// springnet's version.
    pub springnet_version: String,
}

/// Writes `summary` to `dir/summary.json` atomically: a temporary file, then a rename.
pub fn write_summary(dir: &Path, summary: &Summary) -> io::Result<PathBuf> {
    let path = dir.join(SUMMARY_FILE);
    let temporary = dir.join(format!(".{SUMMARY_FILE}.tmp"));
    {
        let mut w = BufWriter::new(File::create(&temporary)?);
        serde_json::to_writer_pretty(&mut w, summary)?;
        w.write_all(b"\n")?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
    }
    std::fs::rename(&temporary, &path)?;
    Ok(path)
}
