//! ParaView / VTK export: one XML PolyData file (`.vtp`) per kept frame — nodes as
//! points, springs as lines — and a `.pvd` collection that lists every frame with its
//! time, so ParaView opens a run as a time series.
//!
//! Point data: `velocity` (m/s) and `fixed` (1 or 0). Cell data, per spring: `strain`
//! `ε = L/l − 1` and `force` `k ε` (N, positive in tension; 0 for a broken spring), with
//! the rest lengths and stiffnesses of the frame's time. Points always have three
//! coordinates (z = 0 in 2D).

use crate::integrate::State;
use crate::network::Network;
use crate::simulate::{Frame, FrameSink};
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The collection file.
pub const PVD_FILE: &str = "run.pvd";
/// The folder of the frame files.
pub const VTK_DIR: &str = "vtk";

/// Writes a `.vtp` file per kept frame and keeps `run.pvd` listing them.
#[derive(Debug)]
pub struct VtkWriter {
    dir: PathBuf,
    /// `(time, file name)` of every frame written.
    frames: Vec<(f64, String)>,
    text: String,
    /// When `run.pvd` was last rewritten.
    listed: std::time::Instant,
}

fn frame_name(step: usize) -> String {
    format!("frame_{step:09}.vtp")
}

/// The step of a frame file springnet writes (`frame_NNNNNNNNN.vtp`, nine digits), or
/// `None` for any other name.
pub(crate) fn frame_step(name: &str) -> Option<usize> {
    let digits = name.strip_prefix("frame_")?.strip_suffix(".vtp")?;
    (digits.len() == 9 && digits.bytes().all(|b| b.is_ascii_digit()))
        .then(|| digits.parse().ok())
        .flatten()
}

/// Removes from `out_dir/vtk/` the frame files springnet wrote (`frame_NNNNNNNNN.vtp`)
/// after step `keep_upto` (all of them when `None`), never any other file, and never
/// through a link (`vtk/` being a link is an error). Returns `(step, name)` of the
/// frames kept.
pub fn remove_frames(out_dir: &Path, keep_upto: Option<usize>) -> io::Result<Vec<(usize, String)>> {
    let dir = out_dir.join(VTK_DIR);
    super::folder::refuse_link(&dir)?;
    let entries = match std::fs::read_dir(&dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let mut kept = Vec::new();
    for entry in entries {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(step) = frame_step(&name) else {
            continue;
        };
        if !super::folder::is_recorded(&entry.path()) {
            continue; // named like a frame, but not written by springnet
        }
        if entry.file_type()?.is_symlink() {
            return Err(super::folder::link_error(&entry.path()));
        }
        match keep_upto {
            Some(last) if step <= last => kept.push((step, name)),
            _ => super::folder::remove_file(&entry.path())?,
        }
    }
    Ok(kept)
}

impl VtkWriter {
    /// Writes into `out_dir/vtk/` and `out_dir/run.pvd`.
    pub fn create(out_dir: &Path) -> io::Result<Self> {
        let dir = out_dir.join(VTK_DIR);
        remove_frames(out_dir, None)?;
        super::folder::create_dir(&dir)?;
        Ok(Self {
            dir,
            frames: Vec::new(),
            text: String::new(),
            listed: std::time::Instant::now(),
        })
    }

    /// Continues a run resumed at `start_step`: keeps the frames up to it (their times from
    /// `time_of`) and deletes the later ones.
    pub fn resume(
        out_dir: &Path,
        start_step: usize,
        time_of: impl Fn(usize) -> f64,
    ) -> io::Result<Self> {
        let dir = out_dir.join(VTK_DIR);
        super::folder::create_dir(&dir)?;
        let mut frames = remove_frames(out_dir, Some(start_step))?;
        frames.sort_unstable();
        Ok(Self {
            dir,
            frames: frames.into_iter().map(|(s, n)| (time_of(s), n)).collect(),
            text: String::new(),
            listed: std::time::Instant::now(),
        })
    }

    /// Rewrites `run.pvd` with every frame so far (atomically).
    pub fn write_collection(&self) -> io::Result<()> {
        let mut pvd = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (time, name) in &self.frames {
            let _ = writeln!(
                pvd,
                "    <DataSet timestep=\"{time:?}\" group=\"\" part=\"0\" file=\"{VTK_DIR}/{name}\"/>"
            );
        }
        pvd.push_str("  </Collection>\n</VTKFile>\n");
        let out = self.dir.parent().unwrap_or(Path::new("."));
        let temporary = out.join(format!(".{PVD_FILE}.tmp"));
        super::folder::write(&temporary, pvd)?;
        super::folder::rename(&temporary, &out.join(PVD_FILE))
    }

    fn write_frame(&mut self, step: usize, state: &State, network: &Network) -> io::Result<()> {
        let dim = network.dim();
        let springs = network.springs();
        let t = &mut self.text;
        t.clear();
        let _ = write!(
            t,
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <PolyData>\n    <Piece NumberOfPoints=\"{}\" \
             NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" \
             NumberOfPolys=\"0\">\n",
            network.node_count(),
            springs.len()
        );
        let point3 = |t: &mut String, values: &[f64]| {
            for p in values.chunks_exact(dim) {
                let z = if dim == 3 { p[2] } else { 0.0 };
                let _ = write!(t, "{:?} {:?} {z:?} ", p[0], p[1]);
            }
        };
        t.push_str("      <PointData Vectors=\"velocity\" Scalars=\"fixed\">\n");
        t.push_str("        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">");
        point3(t, &state.velocities);
        t.push_str(
            "</DataArray>\n        <DataArray type=\"UInt8\" Name=\"fixed\" format=\"ascii\">",
        );
        for &f in network.fixed_nodes() {
            t.push_str(if f { "1 " } else { "0 " });
        }
        t.push_str("</DataArray>\n      </PointData>\n      <CellData Scalars=\"strain\">\n");
        t.push_str("        <DataArray type=\"Float64\" Name=\"strain\" format=\"ascii\">");
        let x = &state.positions;
        for s in springs {
            let _ = write!(t, "{:?} ", s.strain_at(x, dim));
        }
        t.push_str(
            "</DataArray>\n        <DataArray type=\"Float64\" Name=\"force\" format=\"ascii\">",
        );
        for s in springs {
            let _ = write!(t, "{:?} ", s.stiffness * s.strain_at(x, dim));
        }
        t.push_str("</DataArray>\n      </CellData>\n      <Points>\n");
        t.push_str(
            "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">",
        );
        point3(t, x);
        t.push_str("</DataArray>\n      </Points>\n      <Lines>\n");
        t.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">");
        for s in springs {
            let _ = write!(t, "{} {} ", s.i, s.j);
        }
        t.push_str(
            "</DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">",
        );
        for k in 1..=springs.len() {
            let _ = write!(t, "{} ", 2 * k);
        }
        t.push_str("</DataArray>\n      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
        let name = frame_name(step);
        let mut file = io::BufWriter::new(super::folder::create(&self.dir.join(&name))?);
        file.write_all(self.text.as_bytes())?;
        file.flush()?;
        self.frames.push((state.time, name));
        Ok(())
    }
}

impl FrameSink for VtkWriter {
    /// Writes the frame; rewrites `run.pvd` for the first 100 frames and then at most once
    /// a second (call [`VtkWriter::write_collection`] at the end).
    fn frame(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        self.write_frame(frame.step, frame.state, frame.network)?;
        if self.frames.len() <= 100 || self.listed.elapsed().as_secs_f64() >= 1.0 {
            self.write_collection()?;
            self.listed = std::time::Instant::now();
        }
        Ok(())
    }
}
