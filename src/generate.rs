//! Generated networks: sheets, cloth and lattices, for users (`springnet generate`),
//! tests and benchmarks.
//!
//! A [`Generated`] network is plain data — positions, springs, fixed nodes, a node mass
//! — that becomes a [`Network`] or is written as `nodes.txt`, `springs.txt` and
//! `scenario.toml`.

use crate::network::{default_gravity, Network, NetworkError};
use std::fmt::Write as _;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use thiserror::Error;

/// Which nodes of a sheet are fixed.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Fix {
    /// The top row.
    #[default]
    Top,
    /// The left column.
    Left,
    /// The four corners.
    Corners,
    /// None: the sheet falls freely.
    None,
}

impl std::str::FromStr for Fix {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "top" => Ok(Fix::Top),
            "left" => Ok(Fix::Left),
            "corners" => Ok(Fix::Corners),
            "none" => Ok(Fix::None),
            _ => Err(format!("`{s}`: expected top, left, corners or none")),
        }
    }
}

/// A 2D sheet of `nx × ny` nodes.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Sheet {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Node spacing (m).
    pub spacing: f64,
    /// Stiffness of every spring (N).
    pub stiffness: f64,
    /// Total mass (kg), shared equally by the nodes.
    pub total_mass: f64,
    /// Both diagonals of every cell.
    pub shear: bool,
    /// Skip-one springs along x and y (bending).
    pub bend: bool,
    /// Fixed nodes.
    pub fix: Fix,
}

/// Network data ready to build or write.
#[derive(Clone, Debug, PartialEq)]
pub struct Generated {
    /// 2 or 3.
    pub dim: usize,
    /// Flat positions (m).
    pub positions: Vec<f64>,
    /// `(i, j, k)`.
    pub springs: Vec<(usize, usize, f64)>,
    /// Fixed nodes.
    pub fixed: Vec<usize>,
    /// Mass of every node (kg).
    pub node_mass: f64,
}

/// Index of node `(ix, iy)` in a row-major grid `nx` wide.
fn grid(nx: usize) -> impl Fn(usize, usize) -> usize {
    move |ix, iy| iy * nx + ix
}

impl Sheet {
    /// The sheet in the x–y plane, row 0 at y = 0 and the rows below it.
    pub fn generate(&self) -> Generated {
        let (nx, ny, k) = (self.nx, self.ny, self.stiffness);
        let id = grid(nx);
        let mut positions = Vec::with_capacity(2 * nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                positions.push(ix as f64 * self.spacing);
                // 0 − y, not −y: row 0 is at y = 0, not −0 (nodes.txt printed `-0.0`).
                positions.push(0.0 - iy as f64 * self.spacing);
            }
        }
        let mut springs = Vec::with_capacity(nx * ny * (2 + 2 * usize::from(self.shear)));
        for iy in 0..ny {
            for ix in 0..nx {
                if ix + 1 < nx {
                    springs.push((id(ix, iy), id(ix + 1, iy), k));
                }
                if iy + 1 < ny {
                    springs.push((id(ix, iy), id(ix, iy + 1), k));
                }
                if self.shear && ix + 1 < nx && iy + 1 < ny {
                    springs.push((id(ix, iy), id(ix + 1, iy + 1), k));
                    springs.push((id(ix + 1, iy), id(ix, iy + 1), k));
                }
                if self.bend && ix + 2 < nx {
                    springs.push((id(ix, iy), id(ix + 2, iy), k));
                }
                if self.bend && iy + 2 < ny {
                    springs.push((id(ix, iy), id(ix, iy + 2), k));
                }
            }
        }
        let fixed = match self.fix {
            Fix::Top => (0..nx).collect(),
            Fix::Left => (0..ny).map(|iy| id(0, iy)).collect(),
            Fix::Corners => {
                let mut c = vec![id(0, 0), id(nx - 1, 0), id(0, ny - 1), id(nx - 1, ny - 1)];
                c.sort_unstable();
                c.dedup();
                c
            }
            Fix::None => Vec::new(),
        };
        Generated {
            dim: 2,
            positions,
            springs,
            fixed,
            node_mass: self.total_mass / (nx * ny) as f64,
        }
    }
}

/// A 3D cloth: an `nx × ny` sheet in the horizontal x–y plane at z = 0, with structural
/// and shear springs, pinned at its two corners on the y = 0 edge, falling under gravity.
pub fn cloth(nx: usize, ny: usize, spacing: f64, stiffness: f64, total_mass: f64) -> Generated {
    let flat = Sheet {
        nx,
        ny,
        spacing,
        stiffness,
        total_mass,
        shear: true,
        bend: false,
        fix: Fix::None,
    }
    .generate();
    let positions = flat
        .positions
        .chunks_exact(2)
        .flat_map(|p| [p[0], 0.0 - p[1], 0.0])
        .collect();
    let mut fixed = vec![0, nx - 1];
    fixed.dedup();
    Generated {
        dim: 3,
        positions,
        fixed,
        ..flat
    }
}

/// A 3D cubic lattice of `nx × ny × nz` nodes with edge springs and both diagonals of
/// every face, its bottom layer (z = 0) fixed.
pub fn lattice(
    [nx, ny, nz]: [usize; 3],
    spacing: f64,
    stiffness: f64,
    total_mass: f64,
) -> Generated {
    let id = |x: usize, y: usize, z: usize| (z * ny + y) * nx + x;
    let mut positions = Vec::with_capacity(3 * nx * ny * nz);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                positions.extend([x as f64, y as f64, z as f64].map(|c| c * spacing));
            }
        }
    }
    let k = stiffness;
    let mut springs = Vec::new();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let here = id(x, y, z);
                let (px, py, pz) = (x + 1 < nx, y + 1 < ny, z + 1 < nz);
                if px {
                    springs.push((here, id(x + 1, y, z), k));
                }
                if py {
                    springs.push((here, id(x, y + 1, z), k));
                }
                if pz {
                    springs.push((here, id(x, y, z + 1), k));
                }
                // Both diagonals of the faces whose lowest corner this node is.
                if px && py {
                    springs.push((here, id(x + 1, y + 1, z), k));
                    springs.push((id(x + 1, y, z), id(x, y + 1, z), k));
                }
                if px && pz {
                    springs.push((here, id(x + 1, y, z + 1), k));
                    springs.push((id(x + 1, y, z), id(x, y, z + 1), k));
                }
                if py && pz {
                    springs.push((here, id(x, y + 1, z + 1), k));
                    springs.push((id(x, y + 1, z), id(x, y, z + 1), k));
                }
            }
        }
    }
    let fixed = (0..nx * ny).collect();
    Generated {
        dim: 3,
        positions,
        springs,
        fixed,
        node_mass: total_mass / (nx * ny * nz) as f64,
    }
}

/// A generated network's shape and node counts: what `springnet generate` asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A 2D [`Sheet`].
    Sheet {
        /// Nodes along x (≥ 2).
        nx: usize,
        /// Nodes along y (≥ 2).
        ny: usize,
        /// Both diagonals of every cell.
        shear: bool,
        /// Skip-one (bending) springs along x and y.
        bend: bool,
        /// Fixed side.
        fix: Fix,
    },
    /// A 3D [`cloth`].
    Cloth {
        /// Nodes along x (≥ 2).
        nx: usize,
        /// Nodes along y (≥ 2).
        ny: usize,
    },
    /// A 3D [`lattice`].
    Lattice {
        /// Nodes along x, y and z (each ≥ 2).
        n: [usize; 3],
    },
}

/// A network to generate (shape, spacing, stiffness, total mass) and the time settings of
/// the scenario written with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    /// Shape and node counts.
    pub shape: Shape,
    /// Node spacing (m).
    pub spacing: f64,
    /// Stiffness of every spring (N).
    pub stiffness: f64,
    /// Total mass (kg), shared equally; `None`: 1 kg per node.
    pub total_mass: Option<f64>,
    /// Time step of the scenario written with it (s).
    pub dt: f64,
    /// End time of that scenario (s).
    pub t_end: f64,
}

/// A [`Spec`] that makes no network: the flag to blame and why.
#[derive(Clone, Debug, PartialEq, Error)]
#[error("{0}")]
pub struct SpecError(String);

impl Spec {
    /// The name (`sheet-40x40`) and the network, or why the spec makes none.
    pub fn generate(&self) -> Result<(String, Generated), SpecError> {
        let counts = match self.shape {
            Shape::Sheet { nx, ny, .. } | Shape::Cloth { nx, ny } => vec![nx, ny],
            Shape::Lattice { n } => n.to_vec(),
        };
        if counts.iter().any(|&n| n < 2) {
            return Err(SpecError(
                "every node count (--nx, --ny, --nz) must be at least 2".into(),
            ));
        }
        crate::limits::check_generated(&counts).map_err(SpecError)?;
        let nodes: usize = counts.iter().product();
        let total_mass = self.total_mass.unwrap_or(nodes as f64);
        for (flag, value) in [
            ("--spacing", self.spacing),
            ("--stiffness", self.stiffness),
            ("--mass", total_mass),
            ("--dt", self.dt),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SpecError(format!(
                    "{flag} = {value}: it must be a finite number > 0"
                )));
            }
        }
        // The scenario written must be one `run` takes (hostile trial 12: `--t-end inf`
        // wrote `end = inf`, which `check` then refused).
        if let Err(error) = crate::simulate::TimeGrid::new(self.dt, self.t_end) {
            return Err(SpecError(format!(
                "--dt {:?} --t-end {:?}: {error}",
                self.dt, self.t_end
            )));
        }
        // Every spring's length and the network's size must square within double
        // precision, as a springs file's rest lengths must (the energy squares them).
        let largest = *counts.iter().max().unwrap_or(&1) as f64;
        let size = self.spacing * largest * 2.0;
        if !(crate::network::is_rest_length(self.spacing) && crate::network::is_rest_length(size)) {
            return Err(SpecError(format!(
                "--spacing = {:e}: the springs' lengths and the network's size must square \
                 within double precision (about 1.5e-154 to 1.3e154 m); give a spacing in m \
                 well inside that, e.g. between 1e-150 and {:.0e}",
                self.spacing,
                1e150 / largest
            )));
        }
        let (spacing, stiffness) = (self.spacing, self.stiffness);
        Ok(match self.shape {
            Shape::Sheet {
                nx,
                ny,
                shear,
                bend,
                fix,
            } => (
                format!("sheet-{nx}x{ny}"),
                Sheet {
                    nx,
                    ny,
                    spacing,
                    stiffness,
                    total_mass,
                    shear,
                    bend,
                    fix,
                }
                .generate(),
            ),
            Shape::Cloth { nx, ny } => (
                format!("cloth-{nx}x{ny}"),
                cloth(nx, ny, spacing, stiffness, total_mass),
            ),
            Shape::Lattice { n } => (
                format!("lattice-{}x{}x{}", n[0], n[1], n[2]),
                lattice(n, spacing, stiffness, total_mass),
            ),
        })
    }
}

/// The files `generate` writes into its folder.
pub const GENERATED_FILES: [&str; 3] = ["nodes.txt", "springs.txt", "scenario.toml"];

/// Removes the first `begun` of [`GENERATED_FILES`] from `dir` (a write stopped part-way);
/// says what is left.
fn remove_begun(dir: &Path, begun: usize) -> String {
    let begun = &GENERATED_FILES[..begun.min(GENERATED_FILES.len())];
    for name in begun {
        if let Err(e) = crate::io::folder::remove_file(&dir.join(name)) {
            return format!(
                "cannot remove the half-written `{}`: {e}",
                dir.join(name).display()
            );
        }
    }
    match begun.is_empty() {
        true => format!("nothing was written into `{}`", dir.display()),
        false => format!(
            "the files begun ({}) were removed from `{}`, so none is left half-written; run \
             `springnet generate` again",
            begun.join(", "),
            dir.display()
        ),
    }
}

impl Generated {
    /// The network under default gravity.
    pub fn network(&self) -> Result<Network, NetworkError> {
        Network::new(
            self.dim,
            self.positions.clone(),
            &self.springs,
            vec![self.node_mass; self.positions.len() / self.dim],
            &self.fixed,
            default_gravity(self.dim),
        )
    }

    /// Writes nodes.txt and springs.txt into `dir`, counting in `begun` the files begun;
    /// a stop asked for meanwhile ([`crate::interrupt`]) ends it with an `Interrupted`
    /// error (checked every 65,536 lines).
    fn write_network(&self, dir: &Path, begun: &std::sync::atomic::AtomicUsize) -> io::Result<()> {
        let stop = |line: usize| match line % (1 << 16) == 0 {
            true => crate::interrupt::check()
                .map_err(|stop| io::Error::new(io::ErrorKind::Interrupted, stop)),
            false => Ok(()),
        };
        let create = |name: &str| {
            begun.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            crate::io::folder::create(&dir.join(name)).map(|f| BufWriter::with_capacity(1 << 20, f))
        };
        let mut nodes = create(GENERATED_FILES[0])?;
        let mut line = String::new();
        for (n, point) in self.positions.chunks_exact(self.dim).enumerate() {
            stop(n)?;
            line.clear();
            for (a, c) in point.iter().enumerate() {
                let _ = write!(line, "{}{c:?}", if a > 0 { " " } else { "" });
            }
            line.push('\n');
            nodes.write_all(line.as_bytes())?;
        }
        nodes.flush()?;
        let mut springs = create(GENERATED_FILES[1])?;
        for (n, &(i, j, k)) in self.springs.iter().enumerate() {
            stop(n)?;
            writeln!(springs, "{i} {j} {k:?}")?;
        }
        springs.flush()?;
        begun.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }

    /// Writes `nodes.txt`, `springs.txt` and a `scenario.toml` (implicit Euler with
    /// step `dt` to `end`, s) named `name` into `dir`. Refused where `dir` holds one of
    /// them that springnet did not write (not in its `.springnet-manifest`), unless
    /// `force`, and where one is a symbolic link. Stopped by a signal while the network is written, it
    /// removes the files it began (none is left half-written).
    pub fn write(&self, dir: &Path, name: &str, dt: f64, end: f64, force: bool) -> io::Result<()> {
        let names = GENERATED_FILES.map(String::from);
        // One writer per folder, as for a run; it also records what is written here.
        let _lock = crate::io::lock::OutputLock::acquire(dir)
            .map_err(|e| io::Error::other(e.to_string()))?;
        crate::io::folder::claim(dir, &names, force).map_err(io::Error::other)?;
        // A stop while the files are written removes the ones this call began: a
        // half-written nodes.txt must not pass for a network.
        let begun = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let _stuck = {
            let (begun, dir) = (begun.clone(), dir.to_path_buf());
            crate::interrupt::on_stuck(move || {
                remove_begun(&dir, begun.load(std::sync::atomic::Ordering::Relaxed))
            })
        };
        let written = self.write_network(dir, &begun);
        if let Err(error) = written {
            if error.kind() != io::ErrorKind::Interrupted {
                return Err(error);
            }
            let left = remove_begun(dir, begun.load(std::sync::atomic::Ordering::Relaxed));
            return Err(io::Error::new(
                io::ErrorKind::Interrupted,
                format!("interrupted (SIGINT or SIGTERM) while writing the network: {left}"),
            ));
        }
        let fixed: Vec<String> = self.fixed.iter().map(ToString::to_string).collect();
        crate::io::folder::write(
            &dir.join("scenario.toml"),
            format!(
                "# Written by `springnet generate`: {nodes} nodes, {springs} springs.\n\
                 name = \"{name}\"\nnodes = \"nodes.txt\"\nsprings = \"springs.txt\"\n\
                 fixed = [{fixed}]\nmass = {mass:?}\n\n[time]\ndt = {dt:?}\nend = {end:?}\n\n\
                 [integrator]\nmethod = \"implicit-euler\"\n\n[output]\nevery = 1\n",
                nodes = self.positions.len() / self.dim,
                springs = self.springs.len(),
                fixed = fixed.join(", "),
                mass = self.node_mass,
            ),
        )
    }
}

/// A 2D square sheet of `nx × ny` nodes with spacing `spacing` (m), structural springs
/// (horizontal and vertical) and both shear diagonals, all of stiffness `stiffness` (N),
/// 1 kg per node, hanging from its fixed top row under default gravity.
pub fn hanging_sheet(
    nx: usize,
    ny: usize,
    spacing: f64,
    stiffness: f64,
) -> Result<Network, NetworkError> {
    Sheet {
        nx,
        ny,
        spacing,
        stiffness,
        total_mass: (nx * ny) as f64,
        shear: true,
        bend: false,
        fix: Fix::Top,
    }
    .generate()
    .network()
}
