//! ParaView / VTK export: one XML PolyData file (`.vtp`) per kept frame — nodes as
//! points, springs as lines — and a `.pvd` collection that lists every frame with its
//! time, so ParaView opens a run as a time series.
//!
//! Point data: `velocity` (m/s) and `fixed` (1 or 0). Cell data, per spring: `strain`
//! `ε = L/l − 1` and `force` `k ε` (N, positive in tension). Points always have three
//! coordinates (z = 0 in 2D).

use crate::integrate::State;
use crate::network::Network;
use crate::simulate::FrameSink;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// The collection file.
pub const PVD_FILE: &str = "run.pvd";
/// The folder of the frame files.
pub const VTK_DIR: &str = "vtk";

/// Writes a `.vtp` file per kept frame and keeps `run.pvd` listing them.
#[derive(Debug)]
pub struct VtkWriter<'a> {
    network: &'a Network,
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

impl<'a> VtkWriter<'a> {
    /// Writes into `out_dir/vtk/` and `out_dir/run.pvd`.
    pub fn create(out_dir: &Path, network: &'a Network) -> io::Result<Self> {
        let dir = out_dir.join(VTK_DIR);
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        std::fs::create_dir_all(&dir)?;
        Ok(Self {
            network,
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
        network: &'a Network,
        start_step: usize,
        time_of: impl Fn(usize) -> f64,
    ) -> io::Result<Self> {
        let dir = out_dir.join(VTK_DIR);
        std::fs::create_dir_all(&dir)?;
        let mut frames = Vec::new();
        for entry in std::fs::read_dir(&dir)? {
            let name = entry?.file_name().to_string_lossy().into_owned();
            let step = name
                .strip_prefix("frame_")
                .and_then(|n| n.strip_suffix(".vtp"))
                .and_then(|n| n.parse::<usize>().ok());
            match step {
                Some(step) if step <= start_step => frames.push((step, name)),
                Some(_) => std::fs::remove_file(dir.join(&name))?,
                None => {}
            }
        }
        frames.sort_unstable();
        Ok(Self {
            network,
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
        std::fs::write(&temporary, pvd)?;
        std::fs::rename(temporary, out.join(PVD_FILE))
    }

    fn write_frame(&mut self, step: usize, state: &State) -> io::Result<()> {
        let network = self.network;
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
        let mut file = io::BufWriter::new(std::fs::File::create(self.dir.join(&name))?);
        file.write_all(self.text.as_bytes())?;
        file.flush()?;
        self.frames.push((state.time, name));
        Ok(())
    }
}

impl FrameSink for VtkWriter<'_> {
    /// Writes the frame; rewrites `run.pvd` for the first 100 frames and then at most once
    /// a second (call [`VtkWriter::write_collection`] at the end).
    fn frame(&mut self, step: usize, state: &State) -> io::Result<()> {
        self.write_frame(step, state)?;
        if self.frames.len() <= 100 || self.listed.elapsed().as_secs_f64() >= 1.0 {
            self.write_collection()?;
            self.listed = std::time::Instant::now();
        }
        Ok(())
    }
}
