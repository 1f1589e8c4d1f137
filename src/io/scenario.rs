//! The scenario file (TOML): which files make the network and how to run it.
//!
//! [`Scenario`] *is* the schema: each TOML table is one settings struct below, read with
//! `#[serde(default)]` (the defaults are its `Default` impl, written once) and
//! `deny_unknown_fields`. Adding a setting is one field with its doc line in the struct of
//! its table; `Scenario::to_toml` writes the resolved scenario back. Command-line flags
//! apply onto the same struct through [`Overrides`]. Paths are relative to the scenario
//! file's folder. See the README for every key, its unit and its default.

use super::InputError;
use crate::integrate::{IntegratorSettings, Method, NewmarkParameters};
use crate::io::output::OutputFormat;
use crate::physics::actuators::Actuator;
use crate::simulate::TimeGrid;
use crate::solve::{LinearSolver, NewtonSettings, Reuse};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The masses of the nodes.
#[derive(Clone, Debug, PartialEq)]
pub enum MassSpec {
    /// The same mass for every node (kg).
    Uniform(f64),
    /// One mass per line in a file (kg).
    File(PathBuf),
}

/// Default mass of every node (kg).
pub const DEFAULT_MASS: f64 = 1.0;
/// The most frames an animation may have.
pub const MAX_ANIMATION_FRAMES: usize = 10_000;

/// A setting that a command-line flag gave.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SetByFlag {
    /// The scenario key, e.g. `time.dt`.
    pub key: &'static str,
    /// The flag as given, e.g. `--dt 0.05`.
    pub flag: String,
}

/// The line of each key of a scenario file (`time.dt`, `actuator[0].springs`), and of
/// each table's header (`time`, `actuator[0]`), read line by line: `[table]` and
/// `[[array]]` headers and `key = value` lines, dotted and quoted keys included, past
/// strings (multi-line ones too), comments and arrays that span lines. A key written
/// inside an inline table is found at its table's line. Where the reading meets what it
/// does not follow (a header it cannot read), it records nothing more: a key's line is
/// then missing, never wrong. Where the keys are written is not a setting: two scenarios
/// compare equal whatever their lines.
#[derive(Clone, Debug, Default)]
struct KeyLines(std::sync::Arc<std::collections::BTreeMap<String, (usize, bool)>>);

impl PartialEq for KeyLines {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// What a line of TOML leaves open for the next: a multi-line string, an array.
#[derive(Default)]
struct Open {
    /// The quote of an open multi-line string (`"` or `'`).
    string: Option<u8>,
    /// Arrays open.
    depth: usize,
}

impl Open {
    fn is_open(&self) -> bool {
        self.string.is_some() || self.depth > 0
    }

    /// Follows `text` (the rest of a line, after any key): strings, comments and
    /// brackets. `None` where a one-line string does not end on its line.
    fn follow(&mut self, text: &[u8]) -> Option<()> {
        let mut i = 0;
        while i < text.len() {
            let c = text[i];
            if let Some(q) = self.string {
                if text[i..].starts_with(&[q; 3]) {
                    // One or two quotes may stand before the closing three: `""""` ends a
                    // string that ends in a quote (hostile trial 12).
                    self.string = None;
                    i += text[i..].iter().take_while(|&&b| b == q).count().min(5);
                } else {
                    i += if q == b'"' && c == b'\\' { 2 } else { 1 };
                }
                continue;
            }
            match c {
                b'#' => return Some(()),
                b'"' | b'\'' if text[i..].starts_with(&[c; 3]) => {
                    self.string = Some(c);
                    i += 3;
                    continue;
                }
                b'"' | b'\'' => i = i + 1 + quoted_len(&text[i + 1..], c)? + 1,
                b'[' => self.depth += 1,
                b']' => self.depth = self.depth.saturating_sub(1),
                _ => {}
            }
            i += usize::from(!matches!(c, b'"' | b'\''));
        }
        Some(())
    }
}

/// The bytes of a one-line string of quote `q` before its closing quote (`text` starts
/// after the opening one).
fn quoted_len(text: &[u8], q: u8) -> Option<usize> {
    let mut i = 0;
    while i < text.len() {
        match text[i] {
            c if c == q => return Some(i),
            b'\\' if q == b'"' => i += 2,
            _ => i += 1,
        }
    }
    None
}

/// The dotted key `text` (`time.dt`, `"time" . 'dt'`) as `time.dt`; `None` where a part
/// is neither bare nor a plain quoted name (one holding no quote, backslash or dot).
fn dotted_key(text: &str) -> Option<String> {
    let parts: Option<Vec<&str>> = text
        .split('.')
        .map(|part| {
            let part = part.trim();
            let unquoted = ['"', '\''].iter().find_map(|&q| {
                part.strip_prefix(q)?
                    .strip_suffix(q)
                    .filter(|inner| !inner.contains(['"', '\'', '\\']))
            });
            let bare = |p: &str| {
                !p.is_empty()
                    && p.bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
            };
            match unquoted {
                Some(inner) => bare(inner).then_some(inner),
                None => bare(part).then_some(part),
            }
        })
        .collect();
    parts.map(|parts| parts.join("."))
}

/// The byte where the key of a `key = value` line ends (its `=`), outside quotes.
fn key_end(line: &[u8]) -> Option<usize> {
    let mut i = 0;
    while i < line.len() {
        match line[i] {
            b'=' => return Some(i),
            q @ (b'"' | b'\'') => i += 1 + quoted_len(&line[i + 1..], q)? + 1,
            _ => i += 1,
        }
    }
    None
}

impl KeyLines {
    fn of(text: &str) -> Self {
        let mut lines = std::collections::BTreeMap::new();
        let mut arrays: std::collections::BTreeMap<String, usize> = Default::default();
        let mut table = String::new();
        let mut open = Open::default();
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        for (number, line) in text.lines().enumerate().map(|(n, l)| (n + 1, l.trim())) {
            if open.is_open() {
                if open.follow(line.as_bytes()).is_none() {
                    break;
                }
                continue;
            }
            let header = |close: &str, from: usize| {
                let inner = &line[from..];
                let end = inner.find(close)?;
                let name = dotted_key(&inner[..end])?;
                let rest = inner[end + close.len()..].trim_start();
                (rest.is_empty() || rest.starts_with('#')).then_some(name)
            };
            if line.starts_with("[[") {
                // A header not read would leave the tables after it miscounted.
                let Some(name) = header("]]", 2) else { break };
                let count = arrays.entry(name.clone()).or_insert(0);
                table = format!("{name}[{count}]");
                *count += 1;
                lines.entry(table.clone()).or_insert((number, false));
            } else if line.starts_with('[') {
                let Some(name) = header("]", 1) else { break };
                table = name;
                lines.entry(table.clone()).or_insert((number, false));
            } else if !line.is_empty() && !line.starts_with('#') {
                let Some(end) = key_end(line.as_bytes()) else {
                    break;
                };
                if open.follow(&line.as_bytes()[end + 1..]).is_none() {
                    break;
                }
                if let Some(key) = dotted_key(&line[..end]) {
                    let full = match table.is_empty() {
                        true => key,
                        false => format!("{table}.{key}"),
                    };
                    // Whether its value goes on past this line (an array over lines).
                    lines.entry(full).or_insert((number, open.is_open()));
                }
            }
        }
        Self(std::sync::Arc::new(lines))
    }

    /// The line of `key`, else of the nearest table that holds it.
    ///
    /// An element of an array written over several lines (`load = [` then `{ … },` on
    /// lines of their own) is on none of the array's first line: no line (hostile trial
    /// 12). An `[[array]]` table's element is its header's line.
    fn line(&self, key: &str) -> Option<usize> {
        let (mut key, mut element) = (key, false);
        loop {
            if let Some(&(line, spans)) = self.0.get(key) {
                return (!(element && spans)).then_some(line);
            }
            let cut = key.rfind(['.', '['])?;
            element |= key[cut..].starts_with('[');
            key = &key[..cut];
        }
    }
}

/// A complete run description, from a scenario file, the command line, or both: the
/// top-level keys of the scenario file, then its tables. (`Default` has no input files:
/// the start of a run described by flags alone.)
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The scenario file, or `None` when the run is described on the command line (not a
    /// key).
    #[serde(skip)]
    pub origin: Option<PathBuf>,
    /// The settings that command-line flags gave (by [`apply`](Self::apply)), so that an
    /// error or a difference names the flag, not the file (not a key).
    #[serde(skip)]
    pub set_by_flags: Vec<SetByFlag>,
    /// Where each key is written in the scenario file, for the line of an error.
    #[serde(skip)]
    key_lines: KeyLines,
    /// A label for the run [default: the scenario's folder name, else the file's stem].
    #[serde(default)]
    pub name: String,
    /// The nodes file.
    pub nodes: PathBuf,
    /// The springs file.
    pub springs: PathBuf,
    /// Fixed nodes (0-based): every DOF of each is held at its initial position.
    #[serde(default, deserialize_with = "crate::physics::loads::node_indices")]
    pub fixed: Vec<usize>,
    /// The same mass for every node (kg) [default: [`DEFAULT_MASS`]]; not with `masses`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// A masses file: one mass (kg) per line, in node order; not with `mass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub masses: Option<PathBuf>,
    /// Gravity (m/s²); `None` means `[0, −9.81]` in 2D and `[0, 0, −9.81]` in 3D.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Vec<f64>>,
    /// Accept springs that join the same two nodes (their stiffnesses add).
    #[serde(default)]
    pub allow_duplicate_springs: bool,
    /// A spring whose strain `|ε|` exceeds this at the end of a step breaks for good
    /// (stiffness 0); `None`: springs never break.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub break_strain: Option<f64>,
    /// The same initial velocity (m/s) for every free node, `[vx, vy]` or `[vx, vy, vz]`;
    /// not with `velocities`. `None` (and no `velocities`): the network starts at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// An initial velocities file: one `vx vy` (2D) or `vx vy vz` (3D) row (m/s) per node,
    /// in node order, like the nodes file; not with `velocity`. A held node's row is
    /// ignored (a warning says so where it is not zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocities: Option<PathBuf>,
    /// `[time]`: required by every method but `static`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<TimeSettings>,
    /// `[integrator]`.
    #[serde(default)]
    pub integrator: IntegratorSection,
    /// `[output]`.
    #[serde(default)]
    pub output: OutputSection,
    /// `[[actuator]]` tables: springs whose rest length follows
    /// `l(t) = l₀ (1 + amplitude sin(2π frequency t + phase))`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub actuator: Vec<Actuator>,
    /// `[[load]]` tables: nodal loads, on top of gravity.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub load: Vec<LoadSection>,
    /// `[[motion]]` tables: DOFs held or moved (prescribed motion, partial supports).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motion: Vec<MotionSection>,
    /// `[[obstacle]]`: rigid obstacles the network cannot pass (see
    /// [`ObstacleSpec`](super::obstacles::ObstacleSpec)); none by default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacle: Vec<super::obstacles::ObstacleSpec>,
    /// `[contact]`: the barrier's reach and stiffness and the friction smoothing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<super::obstacles::ContactSection>,
}

/// One `[[load]]`: the same force on each of its nodes, on top of gravity. Give `force`
/// (optionally with `ramp`) or `table`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSection {
    /// The loaded nodes (0-based).
    #[serde(deserialize_with = "crate::physics::loads::node_indices")]
    pub nodes: Vec<usize>,
    /// The force on each node (N), `[fx, fy]` or `[fx, fy, fz]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<Vec<f64>>,
    /// The force grows linearly from 0 to `force` over this time (s), then stays.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp: Option<f64>,
    /// Instead of `force`: a CSV file of rows `t, fx, fy(, fz)` (s, N), increasing in t;
    /// linear between rows, the first row held before it and the last after it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<PathBuf>,
}

/// One `[[motion]]`: DOFs of its nodes held at their initial position (neither
/// `velocity` nor `table`), moved at a constant velocity, or displaced by a table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSection {
    /// The nodes (0-based).
    #[serde(deserialize_with = "crate::physics::loads::node_indices")]
    pub nodes: Vec<usize>,
    /// Which DOFs are prescribed: any of `x`, `y`, `z`, e.g. `"x"` or `"xz"` [default:
    /// all].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dofs: Option<String>,
    /// The prescribed DOFs move at this velocity (m/s) from their initial position,
    /// `[vx, vy(, vz)]` (components of DOFs not prescribed must be 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// Instead of `velocity`: a CSV file of rows `t, dx, dy(, dz)` (s, m), displacements
    /// from the initial position, increasing in t, linear between rows, held outside them.
    /// A `static` solve imposes its last row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table: Option<PathBuf>,
}

/// `[time]`: both keys are required.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSettings {
    /// Time step (s).
    pub dt: f64,
    /// End time (s); the run starts at t = 0.
    pub end: f64,
}

/// `[integrator]`: the method and its solver settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorSection {
    /// Integration method.
    pub method: Method,
    /// Newton tolerance on the 2-norm of the free residual force (N).
    pub tolerance: f64,
    /// Most Newton iterations per step.
    pub max_iterations: usize,
    /// Newmark's β (> 0).
    pub beta: f64,
    /// Newmark's γ (≥ 0).
    pub gamma: f64,
    /// Linear viscous damping `c` (1/s): the force `−c m v`. 0 is off.
    pub damping: f64,
    /// How many times a failing implicit step is halved before the run stops.
    pub max_halvings: usize,
    /// When the Newton matrix's factorisation is reused (chord Newton).
    pub reuse_factorization: Reuse,
    /// The linear solver of each Newton iteration.
    pub linear_solver: LinearSolver,
}

impl Default for IntegratorSection {
    fn default() -> Self {
        let newton = NewtonSettings::default();
        let newmark = NewmarkParameters::default();
        Self {
            method: Method::default(),
            tolerance: newton.tolerance,
            max_iterations: newton.max_iterations,
            beta: newmark.beta,
            gamma: newmark.gamma,
            damping: 0.0,
            max_halvings: crate::simulate::DEFAULT_MAX_HALVINGS,
            reuse_factorization: newton.reuse_factorization,
            linear_solver: newton.linear_solver,
        }
    }
}

impl IntegratorSection {
    /// The Newton settings of a time step.
    pub fn newton(&self) -> NewtonSettings {
        NewtonSettings {
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            reuse_factorization: self.reuse_factorization,
            linear_solver: self.linear_solver,
            ..NewtonSettings::default()
        }
    }

    /// Newmark's β and γ.
    pub fn newmark(&self) -> NewmarkParameters {
        NewmarkParameters {
            beta: self.beta,
            gamma: self.gamma,
        }
    }
}

/// `[output]`: what is written, and what is drawn after the run (the drawing keys do not
/// change the results, so the fingerprint leaves them out).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputSection {
    /// Keep every n-th step (the first and last are always kept).
    pub every: usize,
    /// Write `energy.csv` and the energy figures of `summary.json` (this costs one static
    /// solve for the equilibrium energy).
    pub energy: bool,
    /// CSV or NPY frame files.
    pub format: OutputFormat,
    /// Write only these nodes (0-based) to the frame files; `None` writes every node.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::physics::loads::optional_node_indices"
    )]
    pub nodes: Option<Vec<usize>>,
    /// Write a ParaView `.vtp` file per kept frame and `run.pvd`.
    pub vtk: bool,
    /// Draw the shape, y(t) and energy plots after the run.
    pub plots: bool,
    /// Also write each plot as SVG, beside its PNG (left out of the resolved scenario when
    /// false, so older folders' scenarios read the same).
    #[serde(skip_serializing_if = "is_false")]
    pub svg: bool,
    /// Times (s) of the shape snapshots; `None`: five spread over the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshots: Option<Vec<f64>>,
    /// Nodes whose y(t) to draw; `None`: every free node, or their envelope above 12.
    #[serde(
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::physics::loads::optional_node_indices"
    )]
    pub plot_nodes: Option<Vec<usize>>,
    /// Write `animation.gif` after the run.
    pub animation: bool,
    /// Frames per second of the GIF (0.5 to 100).
    pub animation_fps: f64,
    /// Length of the GIF (s); the whole run is spread over it.
    pub animation_seconds: f64,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            every: 1,
            energy: true,
            format: OutputFormat::default(),
            nodes: None,
            vtk: false,
            plots: true,
            svg: false,
            snapshots: None,
            plot_nodes: None,
            animation: false,
            animation_fps: 20.0,
            animation_seconds: 10.0,
        }
    }
}

impl OutputSection {
    /// Checks the drawing keys, which need no network.
    pub fn validate_drawing(&self, origin: Option<&Path>) -> Result<(), InputError> {
        let fail = |key: &str, message: String| Err(InputError::setting(origin, key, message));
        if let Some(t) = self
            .snapshots
            .iter()
            .flatten()
            .find(|t| !t.is_finite() || **t < 0.0)
        {
            return fail(
                "output.snapshots",
                format!("snapshot time {t}: times must be finite numbers ≥ 0 (s)"),
            );
        }
        // Each snapshot is a file `shape_t<T>`: two times that make one name would draw
        // one picture over the other.
        let mut names: Vec<(String, f64)> = Vec::new();
        for &t in self.snapshots.iter().flatten() {
            let name = format!("shape_t{}", crate::plot::format_time(t));
            if let Some((_, earlier)) = names.iter().find(|(n, _)| *n == name) {
                return fail(
                    "output.snapshots",
                    format!(
                        "snapshot times {earlier} and {t} both make the file name {name}.png \
                         (times are named to 12 significant digits): list each time once"
                    ),
                );
            }
            names.push((name, t));
        }
        let (fps, seconds) = (self.animation_fps, self.animation_seconds);
        if !(fps.is_finite() && (0.5..=100.0).contains(&fps)) {
            return fail(
                "output.animation_fps",
                format!(
                    "animation_fps = {fps}: between 0.5 and 100 frames per second (20 is usual)"
                ),
            );
        }
        if !(seconds.is_finite() && seconds > 0.0) {
            return fail(
                "output.animation_seconds",
                format!("animation_seconds = {seconds}: the GIF's length must be > 0 s"),
            );
        }
        if fps * seconds > MAX_ANIMATION_FRAMES as f64 {
            return fail(
                "output.animation_seconds",
                format!(
                    "{fps} frames/s × {seconds} s is more than {MAX_ANIMATION_FRAMES} frames: \
                     shorten the animation or lower the rate"
                ),
            );
        }
        Ok(())
    }
}

/// Why a scenario could not be put together from a file and flags.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The scenario file could not be read.
    #[error("cannot read scenario file `{}`", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// No scenario file, and not all of the flags that replace it.
    #[error("without a scenario file, give {} (see `springnet run --help`)", missing.join(", "))]
    MissingFlags {
        /// The flags missing.
        missing: Vec<&'static str>,
    },
    /// A bad key or value.
    #[error(transparent)]
    Input(#[from] InputError),
}

/// The `springnet run` flags that override a scenario's settings (each `None` or `false`
/// leaves the scenario's value). The doc comments are the `--help` text.
#[allow(rustdoc::broken_intra_doc_links)] // `[output]` is a TOML table, not a link
#[derive(Clone, Debug, Default, clap::Args)]
pub struct Overrides {
    /// Time step Δt in s.
    #[arg(long)]
    pub dt: Option<f64>,
    /// End time in s (the run starts at t = 0).
    #[arg(long = "t-end")]
    pub t_end: Option<f64>,
    /// Integration method [default: implicit-euler].
    #[arg(long, value_parser = Method::value_parser())]
    pub method: Option<Method>,
    /// Nodes file: `x y` (2D) or `x y z` (3D) per line, in m.
    #[arg(long)]
    pub nodes: Option<PathBuf>,
    /// Springs file: `i j k` per line (0-based node indices, stiffness k in N), or `i j k l`
    /// with the rest length l in m (without it, the initial length).
    #[arg(long)]
    pub springs: Option<PathBuf>,
    /// Fixed nodes, comma-separated 0-based indices, e.g. 0,2.
    #[arg(long, value_delimiter = ',')]
    pub fixed: Option<Vec<usize>>,
    /// Mass of every node in kg [default: 1].
    #[arg(long, conflicts_with = "masses")]
    pub mass: Option<f64>,
    /// Masses file: one mass in kg per line, in node order.
    #[arg(long)]
    pub masses: Option<PathBuf>,
    /// Gravity in m/s², comma-separated [default: 0,-9.81 in 2D; 0,0,-9.81 in 3D].
    #[arg(long, value_delimiter = ',')]
    pub gravity: Option<Vec<f64>>,
    /// The same initial velocity for every free node in m/s, comma-separated, e.g. 1,0
    /// [default: at rest].
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        conflicts_with = "velocities"
    )]
    pub velocity: Option<Vec<f64>>,
    /// Initial velocities file: `vx vy` (2D) or `vx vy vz` (3D) per line in m/s, one
    /// line per node, like the nodes file.
    #[arg(long)]
    pub velocities: Option<PathBuf>,
    /// Newton tolerance on the 2-norm of the free residual force, in N [default: 1e-6].
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Most Newton iterations per step [default: 50].
    #[arg(long = "max-iterations")]
    pub max_iterations: Option<usize>,
    /// Reuse the Newton matrix's factorisation while Newton contracts fast (chord Newton):
    /// auto (from 200 free DOFs), always or never [default: auto].
    #[arg(long = "reuse-factorization")]
    pub reuse_factorization: Option<Reuse>,
    /// Linear solver of each Newton iteration: cholesky or cg (Jacobi-preconditioned
    /// conjugate gradients, for small dt) [default: cholesky].
    #[arg(long = "linear-solver")]
    pub linear_solver: Option<LinearSolver>,
    /// Halve a failing implicit step up to this many times before stopping [default: 8].
    #[arg(long = "max-halvings")]
    pub max_halvings: Option<usize>,
    /// Newmark's β (> 0) [default: 0.25].
    #[arg(long)]
    pub beta: Option<f64>,
    /// Newmark's γ (≥ 0) [default: 0.5].
    #[arg(long)]
    pub gamma: Option<f64>,
    /// Linear viscous damping c in 1/s: the force −c m v on every free node [default: 0].
    #[arg(long)]
    pub damping: Option<f64>,
    /// Keep every n-th step in the output (the first and last are always kept) [default: 1].
    #[arg(long)]
    pub every: Option<usize>,
    /// Frame files: csv or npy (NumPy arrays) [default: csv].
    #[arg(long)]
    pub format: Option<OutputFormat>,
    /// Write only these nodes to the frame files, comma-separated 0-based indices.
    #[arg(long = "output-nodes", value_delimiter = ',')]
    pub output_nodes: Option<Vec<usize>>,
    /// Also write a ParaView .vtp file per kept frame (vtk/) and run.pvd.
    #[arg(long)]
    pub vtk: bool,
    /// Skip energy.csv and the energy figures (saves one static solve).
    #[arg(long = "no-energy")]
    pub no_energy: bool,
    /// Draw no plots after the run ([output] plots = false).
    #[arg(long = "no-plots")]
    pub no_plots: bool,
    /// Also write animation.gif after the run ([output] animation = true).
    #[arg(long)]
    pub animate: bool,
    /// Also write each plot as SVG beside its PNG ([output] svg = true).
    #[arg(long)]
    pub svg: bool,
}

/// The flags [`Scenario::apply`] has applied, each with its key.
struct Flagged(Vec<SetByFlag>);

impl Flagged {
    /// `target = value` where a value is given, remembered as given by `flag`.
    fn set<T: Clone + Serialize>(
        &mut self,
        flag: &str,
        key: &'static str,
        target: &mut T,
        value: &Option<T>,
    ) {
        if let Some(value) = value {
            target.clone_from(value);
            // Quoted short: a list of 20,000 nodes must not make a 100 kB message.
            let text = flag_value(value).map_or_else(
                || flag.to_string(),
                |v| format!("{flag} {}", crate::limits::quote(&v)),
            );
            self.0.push(SetByFlag { key, flag: text });
        }
    }

    /// The `[integrator]` flags.
    fn integrator(&mut self, integrator: &mut IntegratorSection, flags: &Overrides) {
        self.set(
            "--method",
            "integrator.method",
            &mut integrator.method,
            &flags.method,
        );
        self.set(
            "--tolerance",
            "integrator.tolerance",
            &mut integrator.tolerance,
            &flags.tolerance,
        );
        self.set(
            "--max-iterations",
            "integrator.max_iterations",
            &mut integrator.max_iterations,
            &flags.max_iterations,
        );
        self.set(
            "--beta",
            "integrator.beta",
            &mut integrator.beta,
            &flags.beta,
        );
        self.set(
            "--gamma",
            "integrator.gamma",
            &mut integrator.gamma,
            &flags.gamma,
        );
        self.set(
            "--damping",
            "integrator.damping",
            &mut integrator.damping,
            &flags.damping,
        );
        self.set(
            "--max-halvings",
            "integrator.max_halvings",
            &mut integrator.max_halvings,
            &flags.max_halvings,
        );
        self.set(
            "--reuse-factorization",
            "integrator.reuse_factorization",
            &mut integrator.reuse_factorization,
            &flags.reuse_factorization,
        );
        self.set(
            "--linear-solver",
            "integrator.linear_solver",
            &mut integrator.linear_solver,
            &flags.linear_solver,
        );
    }

    /// The `[output]` flags.
    fn output(&mut self, output: &mut OutputSection, flags: &Overrides) {
        self.set("--every", "output.every", &mut output.every, &flags.every);
        self.set(
            "--format",
            "output.format",
            &mut output.format,
            &flags.format,
        );
        if flags.output_nodes.is_some() {
            self.set(
                "--output-nodes",
                "output.nodes",
                &mut output.nodes,
                &Some(flags.output_nodes.clone()),
            );
        }
        self.switch("--vtk", "output.vtk", &mut output.vtk, flags.vtk, true);
        self.switch(
            "--no-energy",
            "output.energy",
            &mut output.energy,
            flags.no_energy,
            false,
        );
        self.switch(
            "--no-plots",
            "output.plots",
            &mut output.plots,
            flags.no_plots,
            false,
        );
        self.switch(
            "--animate",
            "output.animation",
            &mut output.animation,
            flags.animate,
            true,
        );
        self.switch("--svg", "output.svg", &mut output.svg, flags.svg, true);
    }

    /// A switch: `target = to` where the switch is on.
    fn switch(&mut self, flag: &str, key: &'static str, target: &mut bool, on: bool, to: bool) {
        if on {
            *target = to;
            self.0.push(SetByFlag {
                key,
                flag: flag.to_string(),
            });
        }
    }
}

/// A value as a flag takes it: numbers and names as they are, lists comma-separated.
pub(crate) fn flag_value<T: Serialize + ?Sized>(value: &T) -> Option<String> {
    toml::Value::try_from(value).ok().map(|v| flag_text(&v))
}

/// A TOML value as a flag takes it: `0.05`, `implicit-euler`, `0,2`, a path.
pub(crate) fn flag_text(value: &toml::Value) -> String {
    match value {
        toml::Value::String(text) => text.clone(),
        toml::Value::Array(items) => items.iter().map(flag_text).collect::<Vec<_>>().join(","),
        // Whole numbers as a user types them (`-1`, not `-1.0`), the others in their
        // shortest form (`1e20` and `1e-300`, not 21 and 302 digits: hostile trial 11).
        toml::Value::Float(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{x}"),
        toml::Value::Float(x) => format!("{x:?}"),
        other => other.to_string(),
    }
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let text = crate::limits::read_text(path, crate::limits::MAX_SCENARIO_BYTES)?;
        let scenario = Self::from_toml(&text, path)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The scenario file (if any) with `overrides` applied, checked: what `springnet run`
    /// runs. Without a file, `--nodes`, `--springs`, `--dt` and `--t-end` are required
    /// (`--dt` and `--t-end` not for `--method static`).
    pub fn resolve(file: Option<&Path>, overrides: &Overrides) -> Result<Self, ScenarioError> {
        let mut scenario = match file {
            Some(path) => {
                let text = crate::limits::read_text(path, crate::limits::MAX_SCENARIO_BYTES)?;
                Self::from_toml(&text, path)?
            }
            None => Self::from_flags(overrides)?,
        };
        scenario.apply(overrides);
        Ok(scenario)
    }

    /// The scenario of a run described by flags alone (before they are applied). A
    /// static solve has no time, so it needs no `--dt` or `--t-end`.
    fn from_flags(overrides: &Overrides) -> Result<Self, ScenarioError> {
        let timed = overrides.method != Some(Method::Static);
        let missing: Vec<&'static str> = [
            ("--nodes", overrides.nodes.is_none()),
            ("--springs", overrides.springs.is_none()),
            ("--dt", timed && overrides.dt.is_none()),
            ("--t-end", timed && overrides.t_end.is_none()),
        ]
        .into_iter()
        .filter_map(|(flag, absent)| absent.then_some(flag))
        .collect();
        if !missing.is_empty() {
            return Err(ScenarioError::MissingFlags { missing });
        }
        Ok(Self {
            name: "command-line".into(),
            ..Self::default()
        })
    }

    /// Applies the given flags onto the scenario (paths as given, not relative to the
    /// scenario file), and remembers each in [`set_by_flags`](Self::set_by_flags).
    pub fn apply(&mut self, flags: &Overrides) {
        let mut given = Flagged(std::mem::take(&mut self.set_by_flags));
        given.set("--nodes", "nodes", &mut self.nodes, &flags.nodes);
        given.set("--springs", "springs", &mut self.springs, &flags.springs);
        given.set("--fixed", "fixed", &mut self.fixed, &flags.fixed);
        if flags.dt.is_some() || flags.t_end.is_some() {
            let time = self.time.get_or_insert(TimeSettings { dt: 0.0, end: 0.0 });
            given.set("--dt", "time.dt", &mut time.dt, &flags.dt);
            given.set("--t-end", "time.end", &mut time.end, &flags.t_end);
        }
        given.integrator(&mut self.integrator, flags);
        given.output(&mut self.output, flags);
        if flags.mass.is_some() {
            self.masses = None;
            given.set("--mass", "mass", &mut self.mass, &Some(flags.mass));
        }
        if flags.masses.is_some() {
            self.mass = None;
            given.set(
                "--masses",
                "masses",
                &mut self.masses,
                &Some(flags.masses.clone()),
            );
        }
        if flags.gravity.is_some() {
            given.set(
                "--gravity",
                "gravity",
                &mut self.gravity,
                &Some(flags.gravity.clone()),
            );
        }
        if flags.velocity.is_some() {
            self.velocities = None;
            given.set(
                "--velocity",
                "velocity",
                &mut self.velocity,
                &Some(flags.velocity.clone()),
            );
        }
        if flags.velocities.is_some() {
            self.velocity = None;
            given.set(
                "--velocities",
                "velocities",
                &mut self.velocities,
                &Some(flags.velocities.clone()),
            );
        }
        self.set_by_flags = given.0;
    }

    /// The flag that gave setting `key` (e.g. `--dt 0.05` for `time.dt`), if one did.
    pub fn flag_of(&self, key: &str) -> Option<&str> {
        self.set_by_flags
            .iter()
            .rev()
            .find(|given| given.key == key)
            .map(|given| given.flag.as_str())
    }

    /// An error about setting `key`: named by its flag where a flag gave it (`command
    /// line: `--dt -1`: …`), else by the key in the scenario file (`scenario.toml:
    /// `time.dt`: …`). `message` says what is wrong and what would be right.
    pub fn setting_error(&self, key: &str, message: impl Into<String>) -> InputError {
        match self.flag_of(key) {
            Some(flag) => InputError::setting(None, flag, message),
            None => self.locate(InputError::setting(self.origin.as_deref(), key, message)),
        }
    }

    /// The line of the scenario file where `key` (or the table holding it) is written.
    pub fn key_line(&self, key: &str) -> Option<usize> {
        self.key_lines.line(key)
    }

    /// `error` with the line of its key where it is an error of this scenario file's key
    /// without one: `scenario.toml:6: \`fixed\`: …`.
    pub fn locate(&self, mut error: InputError) -> InputError {
        if let InputError::Invalid {
            location:
                super::Location::Setting {
                    scenario: Some(path),
                    key,
                    line: line @ None,
                },
            ..
        } = &mut error
        {
            if self.origin.as_deref() == Some(path.as_path()) {
                *line = self.key_lines.line(key);
            }
        }
        error
    }

    /// [`setting_error`](Self::setting_error) for the value `value` of `key`: the file's
    /// message reads `dt = -1: why`, the flag's `` `--dt -1`: why ``.
    fn invalid(&self, key: &str, value: impl std::fmt::Display, why: &str) -> InputError {
        match self.flag_of(key) {
            Some(flag) => InputError::setting(None, flag, why),
            None => {
                let leaf = key.rsplit('.').next().unwrap_or(key);
                self.locate(InputError::setting(
                    self.origin.as_deref(),
                    key,
                    format!("{leaf} = {value}: {why}"),
                ))
            }
        }
    }

    /// The scenario with absolute input paths (relative ones taken from the current
    /// folder), as it is written into the output folder.
    pub fn with_absolute_paths(&self) -> Self {
        let absolute =
            |path: &Path| std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        Self {
            nodes: absolute(&self.nodes),
            springs: absolute(&self.springs),
            masses: self.masses.as_deref().map(absolute),
            velocities: self.velocities.as_deref().map(absolute),
            ..self.clone()
        }
        .with_table_paths(absolute)
    }

    /// The scenario with `change` applied to the path of every `[[load]]` and `[[motion]]`
    /// table.
    fn with_table_paths(mut self, change: impl Fn(&Path) -> PathBuf) -> Self {
        self.map_table_paths(|p| change(&p));
        self
    }

    /// Whether a load or a motion reads a table file.
    pub(crate) fn has_table_files(&self) -> bool {
        self.load.iter().any(|l| l.table.is_some()) || self.motion.iter().any(|m| m.table.is_some())
    }

    fn map_table_paths(&mut self, change: impl Fn(PathBuf) -> PathBuf) {
        let tables = self.load.iter_mut().map(|l| &mut l.table);
        for table in tables.chain(self.motion.iter_mut().map(|m| &mut m.table)) {
            *table = table.take().map(&change);
        }
    }

    /// Parses scenario TOML `text` as if read from `path` (which names it in errors and
    /// anchors its relative paths). Does not [`validate`](Self::validate).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, InputError> {
        let mut scenario: Scenario = toml::from_str(text).map_err(|e| {
            let (line, column) = match e.span() {
                Some(span) => {
                    let before = text.get(..span.start).unwrap_or(text);
                    let line = before.matches('\n').count() + 1;
                    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                    (Some(line), Some(column))
                }
                None => (None, None),
            };
            InputError::Invalid {
                location: super::Location::File {
                    path: path.to_path_buf(),
                    line,
                    column,
                },
                message: crate::limits::clip(e.message().trim_end()),
            }
        })?;
        scenario.key_lines = KeyLines::of(text);
        scenario.origin = Some(path.to_path_buf());
        if scenario.mass.is_some() && scenario.masses.is_some() {
            return Err(scenario.setting_error(
                "masses",
                "give either `mass` (the same for every node) or `masses` (a file), not both",
            ));
        }
        if scenario.velocity.is_some() && scenario.velocities.is_some() {
            return Err(scenario.setting_error(
                "velocities",
                "give either `velocity` (the same for every free node) or `velocities` (a \
                 file), not both",
            ));
        }
        let base = path.parent().unwrap_or(Path::new(""));
        scenario.nodes = base.join(&scenario.nodes);
        scenario.springs = base.join(&scenario.springs);
        scenario.masses = scenario.masses.map(|file| base.join(file));
        scenario.velocities = scenario.velocities.map(|file| base.join(file));
        scenario.map_table_paths(|file| base.join(file));
        // Default name: the scenario's folder (`examples/homework-b/scenario.toml` →
        // `homework-b`), else the file's stem. The folder as it is, links and `.` / `..`
        // resolved, so that one scenario has one name from any working folder: run from
        // its folder (`scenario.toml`) it was named `scenario`, and through a link to
        // its folder after the link, and either was refused beside the other as another
        // scenario (newcomer trial 27, hostile trial 27b).
        if scenario.name.is_empty() {
            let folder = path
                .parent()
                .map(|folder| match folder.as_os_str().is_empty() {
                    true => Path::new("."),
                    false => folder,
                });
            let found = folder.and_then(|folder| {
                std::fs::canonicalize(folder)
                    .ok()
                    .and_then(|real| real.file_name().map(Into::into))
                    .or_else(|| folder.file_name().map(|name| name.to_os_string()))
            });
            scenario.name = found
                .or_else(|| path.file_stem().map(Into::into))
                .map_or_else(|| "scenario".into(), |n| n.to_string_lossy().into_owned());
        }
        Ok(scenario)
    }

    /// The resolved scenario as TOML (paths as resolved, every default written out);
    /// [`from_toml`](Self::from_toml) reads it back to the same settings.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# cannot write the scenario: {e}\n"))
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.integrator.method
    }

    /// Time step (s); 0 when the scenario has no `[time]` (`static`).
    pub fn dt(&self) -> f64 {
        self.time.map_or(0.0, |time| time.dt)
    }

    /// End time (s); 0 when the scenario has no `[time]` (`static`).
    pub fn t_end(&self) -> f64 {
        self.time.map_or(0.0, |time| time.end)
    }

    /// The Newton settings of a time step.
    pub fn newton(&self) -> NewtonSettings {
        self.integrator.newton()
    }

    /// The node masses.
    pub fn mass_spec(&self) -> MassSpec {
        match &self.masses {
            Some(file) => MassSpec::File(file.clone()),
            None => MassSpec::Uniform(self.mass.unwrap_or(DEFAULT_MASS)),
        }
    }

    /// The input files beyond the nodes, springs and masses files (the initial
    /// velocities, the load and motion tables), whose contents the fingerprint hashes.
    pub fn further_inputs(&self) -> Vec<&Path> {
        let tables = self.load.iter().filter_map(|l| l.table.as_deref());
        let tables = tables.chain(self.motion.iter().filter_map(|m| m.table.as_deref()));
        self.velocities
            .as_deref()
            .into_iter()
            .chain(tables)
            .collect()
    }

    /// The scenario with the paths of [`further_inputs`](Self::further_inputs) emptied:
    /// where they lie is not a setting (their contents are hashed instead), so a run
    /// resumed from its folder's absolute paths keeps its fingerprint.
    pub fn without_further_input_paths(&self) -> Self {
        Self {
            velocities: self.velocities.as_ref().map(|_| PathBuf::new()),
            ..self.clone()
        }
        .with_table_paths(|_| PathBuf::new())
    }

    /// The settings an integrator is built with.
    pub fn integrator_settings(&self) -> IntegratorSettings {
        IntegratorSettings {
            newton: self.newton(),
            newmark: self.integrator.newmark(),
            damping: self.integrator.damping,
        }
    }

    /// Checks the settings that need no input file: time step, end time (except for
    /// `static`), tolerance, iteration limit, Newmark parameters, damping, output stride,
    /// a uniform mass and the drawing keys.
    pub fn validate(&self) -> Result<(), InputError> {
        self.validate_settings().map_err(|e| self.locate(e))
    }

    fn validate_settings(&self) -> Result<(), InputError> {
        let method = self.method();
        if self.time.is_none() && method != Method::Static {
            return Err(self.setting_error(
                "time",
                format!(
                    "missing the [time] table: method `{method}` needs `dt` and `end` (s), \
                     e.g. [time] dt = 0.01, end = 10"
                ),
            ));
        }
        if method != Method::Static {
            self.validate_time()?;
        } else if let Some(time) = &self.time {
            // A static solve uses no time, but a bad value given is still refused
            // (hostile trial 27: `--method static --dt -1` ran, and its resolved scenario
            // kept `dt = -1.0`). A value not given is 0 (`--t-end 5` alone leaves
            // `dt = 0`), which a static solve does not use: not refused.
            if !(time.dt.is_finite() && time.dt >= 0.0) {
                return Err(self.invalid(
                    "time.dt",
                    time.dt,
                    "the time step must be a finite number > 0 (s); a static solve uses none",
                ));
            }
            if !(time.end.is_finite() && time.end >= 0.0) {
                return Err(self.invalid(
                    "time.end",
                    time.end,
                    "the end time must be a finite number ≥ 0 (s); a static solve uses none",
                ));
            }
        }
        let IntegratorSection {
            beta,
            gamma,
            damping,
            ..
        } = self.integrator;
        if !(beta.is_finite() && beta > 0.0) {
            return Err(self.invalid(
                "integrator.beta",
                beta,
                "Newmark's β must be a finite number > 0 (0.25 is the average-acceleration \
                 rule; for β = 0 use method = \"verlet\")",
            ));
        }
        if !(gamma.is_finite() && gamma >= 0.0) {
            return Err(self.invalid(
                "integrator.gamma",
                gamma,
                "Newmark's γ must be a finite number ≥ 0 (0.5 is usual)",
            ));
        }
        if !(damping.is_finite() && damping >= 0.0) {
            return Err(self.invalid(
                "integrator.damping",
                damping,
                "it must be a finite number ≥ 0 (1/s; 0 is off)",
            ));
        }
        self.validate_solver()?;
        super::obstacles::validate(self)?;
        self.validate_springs()?;
        crate::limits::check_scenario(self)?;
        self.output.validate_drawing(self.origin.as_deref())
    }

    fn validate_time(&self) -> Result<(), InputError> {
        let (dt, end) = (self.dt(), self.t_end());
        if !(dt.is_finite() && dt > 0.0) {
            return Err(self.invalid(
                "time.dt",
                dt,
                "the time step must be a finite number > 0 (s)",
            ));
        }
        if !(end.is_finite() && end >= 0.0) {
            return Err(self.invalid(
                "time.end",
                end,
                "the end time must be a finite number ≥ 0 (s)",
            ));
        }
        self.time_grid()?;
        Ok(())
    }

    fn validate_solver(&self) -> Result<(), InputError> {
        let integrator = &self.integrator;
        if !(integrator.tolerance.is_finite() && integrator.tolerance > 0.0) {
            return Err(self.invalid(
                "integrator.tolerance",
                integrator.tolerance,
                "it must be a finite number > 0 (N)",
            ));
        }
        if integrator.max_halvings > 30 {
            return Err(self.invalid(
                "integrator.max_halvings",
                integrator.max_halvings,
                "at most 30 (2^30 sub-steps per step); 8 is the default",
            ));
        }
        if integrator.max_iterations == 0 {
            return Err(self.invalid("integrator.max_iterations", 0, "it must be at least 1"));
        }
        if self.output.every == 0 {
            return Err(self.invalid(
                "output.every",
                0,
                "it must be at least 1 (1 keeps every step)",
            ));
        }
        if let MassSpec::Uniform(mass) = self.mass_spec() {
            if !(mass.is_finite() && mass > 0.0) {
                return Err(self.invalid("mass", mass, "it must be a finite number > 0 (kg)"));
            }
        }
        if let Some(v) = self
            .velocity
            .as_ref()
            .filter(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(self.invalid(
                "velocity",
                format!("{v:?}"),
                "every component must be a finite number (m/s)",
            ));
        }
        Ok(())
    }

    /// The spring keys that need no network: `break_strain` and the numbers of each
    /// `[[actuator]]` (their spring indices are checked against the network when it is
    /// loaded).
    fn validate_springs(&self) -> Result<(), InputError> {
        if let Some(strain) = self.break_strain {
            if !(strain.is_finite() && strain > 0.0) {
                return Err(self.invalid(
                    "break_strain",
                    strain,
                    "the strain |ε| past which a spring breaks must be a finite number > 0 \
                     (e.g. 0.3 for 30 %)",
                ));
            }
        }
        for (table, actuator) in self.actuator.iter().enumerate() {
            if let Some((key, value, why)) = actuator.problem() {
                return Err(self.invalid(&format!("actuator[{table}].{key}"), value, why));
            }
        }
        Ok(())
    }

    /// The run's time grid.
    pub fn time_grid(&self) -> Result<TimeGrid, InputError> {
        TimeGrid::new(self.dt(), self.t_end()).map_err(|e| {
            let flags: Vec<&str> = ["time.dt", "time.end"]
                .iter()
                .filter_map(|key| self.flag_of(key))
                .collect();
            match flags.is_empty() {
                true => self.setting_error("time", e.to_string()),
                false => InputError::setting(None, &flags.join(" "), e.to_string()),
            }
        })
    }
}

/// For `skip_serializing_if`: a switch left off.
fn is_false(value: &bool) -> bool {
    !*value
}

#[cfg(test)]
mod tests {
    use super::KeyLines;

    #[test]
    fn key_lines_follow_tables_arrays_of_tables_and_dotted_keys() {
        let text = "name = \"a\"  # a comment\n\
                    fixed = [\n  0,\n  9,\n]\n\
                    output.every = 2\n\
                    [ time ]\n\
                    dt = 0.1\n\
                    end = 1.0\n\
                    [[actuator]]\n\
                    springs = [0]\n\
                    [[actuator]]  # the second\n\
                    \"quoted\" = 1\n\
                    amplitude = 0.5\n\
                    [integrator]\n\
                    newton = { tolerance = 1e-9 }\n";
        let lines = KeyLines::of(text);
        for (key, line) in [
            ("name", Some(1)),
            ("fixed", Some(2)),
            ("output.every", Some(6)),
            ("time", Some(7)),
            ("time.dt", Some(8)),
            ("time.end", Some(9)),
            ("actuator[0]", Some(10)),
            ("actuator[0].springs", Some(11)),
            ("actuator[1].amplitude", Some(14)),
            // Not written: the table's line, or the key's own table's.
            ("actuator[1].springs", Some(12)),
            ("integrator.newton.tolerance", Some(16)),
            ("integrator.method", Some(15)),
            // A quoted key is read as its name; nothing holds `contact`.
            ("actuator[1].quoted", Some(13)),
            ("quoted", None),
            ("contact", None),
            ("contact.stiffness", None),
        ] {
            assert_eq!(lines.line(key), line, "{key}");
        }
    }

    #[test]
    fn key_lines_are_never_taken_from_strings_or_arrays_and_stop_where_a_header_is_unread() {
        // (Hostile trial 11: a multi-line string holding `fixed = …` or `[[actuator]]`
        // before the real key gave the string's line; a quoted header was skipped and
        // the tables after it miscounted.)
        let text = concat!(
            "\u{feff}name = \"\"\"\n",          // 1
            "fixed = [1]\n",                    // 2
            "[[actuator]]\n",                   // 3
            "\"\"\"\n",                         // 4
            "'masses' = 'm.txt' # a ' quote\n", // 5
            "fixed = [0, 9]\n",                 // 6
            "velocity = [\n",                   // 7
            "  [0.0, # ]\n",                    // 8
            "  1.0],\n",                        // 9
            "]\n",                              // 10
            "gravity = [0, -9.81]\n",           // 11
            "[[actuator]]\n",                   // 12
            "note = '''\n",                     // 13
            "frequency = 1\n",                  // 14
            "'''\n",                            // 15
            "[[\"actuator\"]]\n",               // 16
            "frequency = -1\n",                 // 17
            "[ \"time\" ]\n",                   // 18
            "dt = \"a = b\"\n",                 // 19
            "[a.\"b.c\"]\n",                    // 20
            "end = 1\n",                        // 21
        );
        let lines = KeyLines::of(text);
        for (key, line) in [
            ("name", Some(1)),
            ("fixed", Some(6)),
            ("masses", Some(5)),
            ("velocity", Some(7)),
            ("gravity", Some(11)),
            ("actuator[0]", Some(12)),
            ("actuator[0].note", Some(13)),
            ("actuator[0].frequency", Some(12)),
            ("actuator[1].frequency", Some(17)),
            ("time.dt", Some(19)),
            // `[a."b.c"]` is not read: nothing after it is recorded.
            ("time.end", Some(18)),
            ("a", None),
        ] {
            assert_eq!(lines.line(key), line, "{key}");
        }
        let later = concat!(
            "name = \"\"\"x\"\"\"\" #\" \"\"\"\n", // 1: a string ending in a quote
            "note = '''y''''\n",                   // 2
            "load = [\n",                          // 3
            "  { nodes = [1], force = [0, 1] },\n", // 4
            "  { nodes = [3], force = [0, 1, 2] },\n",
            "]\n",           // 6
            "[[motion]]\n",  // 7
            "nodes = [0]\n", // 8
        );
        let after = KeyLines::of(later);
        for (key, line) in [
            ("name", Some(1)),
            ("note", Some(2)),
            ("load", Some(3)),
            ("load[1].force", None),
            ("motion[0]", Some(7)),
            ("motion[0].nodes", Some(8)),
        ] {
            assert_eq!(after.line(key), line, "{key}");
        }
    }

    #[test]
    fn every_key_line_of_the_examples_and_their_resolved_files_holds_that_key() {
        let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        let mut checked = 0;
        for entry in std::fs::read_dir(&examples).unwrap() {
            let path = entry.unwrap().path().join("scenario.toml");
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            let resolved = super::Scenario::from_toml(&text, &path).unwrap().to_toml();
            for text in [text, resolved] {
                let file: Vec<&str> = text.lines().collect();
                for (key, &(line, _)) in KeyLines::of(&text).0.iter() {
                    let written = file[line - 1].trim();
                    let leaf = key.rsplit('.').next().unwrap();
                    let leaf = leaf.split('[').next().unwrap();
                    let holds = written.starts_with('[') && written.contains(leaf)
                        || written.starts_with(&format!("{leaf} "))
                        || written.starts_with(&format!("{leaf}="));
                    assert!(
                        holds,
                        "{}: `{key}` at line {line}: {written}",
                        path.display()
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{checked} keys");
    }
}
