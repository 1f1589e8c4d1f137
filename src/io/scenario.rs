//! The scenario file (TOML): which files make the network and how to run it.
//!
//! Paths are relative to the scenario file's folder. Unknown keys are errors. See the
//! README for every key, its unit and its default.

use super::InputError;
use crate::integrate::{IntegratorSettings, Method, NewmarkParameters};
use crate::simulate::TimeGrid;
use crate::solve::NewtonSettings;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The masses of the nodes.
#[derive(Clone, Debug, PartialEq)]
pub enum MassSpec {
    /// The same mass for every node (kg).
    Uniform(f64),
    /// One mass per line in a file (kg).
    File(PathBuf),
}

/// A complete run description, from a scenario file, the command line, or both.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// The scenario file, or `None` when the run is described on the command line.
    pub origin: Option<PathBuf>,
    /// A label for the run.
    pub name: String,
    /// The nodes file.
    pub nodes: PathBuf,
    /// The springs file.
    pub springs: PathBuf,
    /// Fixed nodes (0-based): every DOF of each is held at its initial position.
    pub fixed: Vec<usize>,
    /// Node masses.
    pub masses: MassSpec,
    /// Gravity (m/s²); `None` means `[0, −9.81]` in 2D and `[0, 0, −9.81]` in 3D.
    pub gravity: Option<Vec<f64>>,
    /// Time step (s); unused by `static`.
    pub dt: f64,
    /// End time (s); unused by `static`.
    pub t_end: f64,
    /// Integration method.
    pub method: Method,
    /// Newton tolerance (N) and iteration limit.
    pub newton: NewtonSettings,
    /// Newmark's β and γ.
    pub newmark: NewmarkParameters,
    /// Linear viscous damping `c` (1/s): the force `−c m v`. 0 is off.
    pub damping: f64,
    /// How many times a failing implicit step is halved before the run stops.
    pub max_halvings: usize,
    /// Accept springs that join the same two nodes (their stiffnesses add).
    pub allow_duplicate_springs: bool,
    /// Keep every n-th step in the output (the first and last are always kept).
    pub output_every: usize,
    /// Write `energy.csv` and the energy figures of `summary.json` (this costs one static
    /// solve for the equilibrium energy).
    pub energy: bool,
    /// CSV or NPY frame files.
    pub format: crate::io::output::OutputFormat,
    /// Write only these nodes (0-based) to the frame files; `None` writes every node.
    pub output_nodes: Option<Vec<usize>>,
    /// Write a ParaView `.vtp` file per kept frame and `run.pvd`.
    pub vtk: bool,
    /// Plots and animation made from the results (they do not change the results, so the
    /// fingerprint leaves them out).
    pub plots: crate::plot::PlotSettings,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioToml {
    name: Option<String>,
    nodes: PathBuf,
    springs: PathBuf,
    #[serde(default)]
    fixed: Vec<usize>,
    mass: Option<f64>,
    masses: Option<PathBuf>,
    gravity: Option<Vec<f64>>,
    #[serde(default)]
    allow_duplicate_springs: bool,
    time: Option<TimeToml>,
    #[serde(default)]
    integrator: IntegratorToml,
    #[serde(default)]
    output: OutputToml,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TimeToml {
    dt: f64,
    end: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct IntegratorToml {
    #[serde(default)]
    method: Method,
    #[serde(default = "default_tolerance")]
    tolerance: f64,
    #[serde(default = "default_max_iterations")]
    max_iterations: usize,
    #[serde(default = "default_beta")]
    beta: f64,
    #[serde(default = "default_gamma")]
    gamma: f64,
    #[serde(default)]
    damping: f64,
    #[serde(default = "default_max_halvings")]
    max_halvings: usize,
    #[serde(default)]
    reuse_factorization: crate::solve::Reuse,
    #[serde(default)]
    linear_solver: crate::solve::LinearSolver,
}

impl Default for IntegratorToml {
    fn default() -> Self {
        Self {
            method: Method::default(),
            tolerance: default_tolerance(),
            max_iterations: default_max_iterations(),
            beta: default_beta(),
            gamma: default_gamma(),
            damping: 0.0,
            max_halvings: default_max_halvings(),
            reuse_factorization: crate::solve::Reuse::Auto,
            linear_solver: crate::solve::LinearSolver::Cholesky,
        }
    }
}

fn default_max_halvings() -> usize {
    crate::simulate::DEFAULT_MAX_HALVINGS
}
fn default_beta() -> f64 {
    NewmarkParameters::default().beta
}
fn default_gamma() -> f64 {
    NewmarkParameters::default().gamma
}

fn default_tolerance() -> f64 {
    NewtonSettings::default().tolerance
}
fn default_max_iterations() -> usize {
    NewtonSettings::default().max_iterations
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputToml {
    #[serde(default = "default_every")]
    every: usize,
    #[serde(default = "default_true")]
    energy: bool,
    #[serde(default)]
    format: crate::io::output::OutputFormat,
    nodes: Option<Vec<usize>>,
    #[serde(default)]
    vtk: bool,
    #[serde(default = "default_true")]
    plots: bool,
    snapshots: Option<Vec<f64>>,
    plot_nodes: Option<Vec<usize>>,
    #[serde(default)]
    animation: bool,
    #[serde(default = "default_fps")]
    animation_fps: f64,
    #[serde(default = "default_animation_seconds")]
    animation_seconds: f64,
}

impl Default for OutputToml {
    fn default() -> Self {
        Self {
            every: default_every(),
            energy: true,
            format: Default::default(),
            nodes: None,
            vtk: false,
            plots: true,
            snapshots: None,
            plot_nodes: None,
            animation: false,
            animation_fps: default_fps(),
            animation_seconds: default_animation_seconds(),
        }
    }
}

fn default_fps() -> f64 {
    crate::plot::PlotSettings::default().animation.fps
}
fn default_animation_seconds() -> f64 {
    crate::plot::PlotSettings::default().animation.seconds
}

fn default_every() -> usize {
    1
}
fn default_true() -> bool {
    true
}

/// Default mass of every node (kg).
pub const DEFAULT_MASS: f64 = 1.0;

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let text = crate::limits::read_text(path, crate::limits::MAX_SCENARIO_BYTES)?;
        let scenario = Self::from_toml(&text, path)?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Parses scenario TOML `text` as if read from `path` (which names it in errors and
    /// anchors its relative paths). Does not [`validate`](Self::validate).
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, InputError> {
        let parsed: ScenarioToml = toml::from_str(text).map_err(|e| {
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
        let base = path.parent().unwrap_or(Path::new(""));
        let masses =
            match (parsed.mass, parsed.masses) {
                (Some(_), Some(_)) => return Err(InputError::setting(
                    Some(path),
                    "masses",
                    "give either `mass` (the same for every node) or `masses` (a file), not both",
                )),
                (Some(mass), None) => MassSpec::Uniform(mass),
                (None, Some(file)) => MassSpec::File(base.join(file)),
                (None, None) => MassSpec::Uniform(DEFAULT_MASS),
            };
        // Default name: the scenario's folder (`examples/homework-b/scenario.toml` →
        // `homework-b`), else the file's stem.
        let name = parsed.name.unwrap_or_else(|| {
            path.parent()
                .and_then(Path::file_name)
                .or_else(|| path.file_stem())
                .map_or_else(|| "scenario".into(), |n| n.to_string_lossy().into_owned())
        });
        let method = parsed.integrator.method;
        let (dt, t_end) = match (parsed.time, method) {
            (Some(time), _) => (time.dt, time.end),
            (None, Method::Static) => (0.0, 0.0),
            (None, _) => {
                return Err(InputError::setting(
                    Some(path),
                    "time",
                    format!(
                        "missing the [time] table: method `{method}` needs `dt` and `end` (s), \
                         e.g. [time] dt = 0.01, end = 10"
                    ),
                ))
            }
        };
        Ok(Self {
            origin: Some(path.to_path_buf()),
            name,
            nodes: base.join(parsed.nodes),
            springs: base.join(parsed.springs),
            fixed: parsed.fixed,
            masses,
            gravity: parsed.gravity,
            dt,
            t_end,
            method,
            newton: NewtonSettings {
                tolerance: parsed.integrator.tolerance,
                max_iterations: parsed.integrator.max_iterations,
                reuse_factorization: parsed.integrator.reuse_factorization,
                linear_solver: parsed.integrator.linear_solver,
                ..NewtonSettings::default()
            },
            newmark: NewmarkParameters {
                beta: parsed.integrator.beta,
                gamma: parsed.integrator.gamma,
            },
            damping: parsed.integrator.damping,
            max_halvings: parsed.integrator.max_halvings,
            allow_duplicate_springs: parsed.allow_duplicate_springs,
            output_every: parsed.output.every,
            energy: parsed.output.energy,
            format: parsed.output.format,
            output_nodes: parsed.output.nodes,
            vtk: parsed.output.vtk,
            plots: crate::plot::PlotSettings {
                plots: parsed.output.plots,
                snapshots: parsed.output.snapshots,
                plot_nodes: parsed.output.plot_nodes,
                animate: parsed.output.animation,
                animation: crate::plot::AnimationSettings {
                    fps: parsed.output.animation_fps,
                    seconds: parsed.output.animation_seconds,
                },
            },
        })
    }

    /// The settings an integrator is built with.
    pub fn integrator_settings(&self) -> IntegratorSettings {
        IntegratorSettings {
            newton: self.newton,
            newmark: self.newmark,
            damping: self.damping,
        }
    }

    /// How the time loop keeps frames and retries steps (the energy ceiling is the
    /// runner's).
    pub fn run_options(&self) -> crate::simulate::RunOptions<'static> {
        crate::simulate::RunOptions {
            every: self.output_every,
            max_halvings: self.max_halvings,
            ..Default::default()
        }
    }

    /// Checks the settings that need no input file: time step, end time (except for
    /// `static`), tolerance, iteration limit, Newmark parameters, damping, output stride
    /// and a uniform mass.
    pub fn validate(&self) -> Result<(), InputError> {
        let origin = self.origin.as_deref();
        let fail = |key: &str, message: String| Err(InputError::setting(origin, key, message));
        if self.method != Method::Static {
            self.validate_time()?;
        }
        let NewmarkParameters { beta, gamma } = self.newmark;
        if !(beta.is_finite() && beta > 0.0) {
            return fail(
                "integrator.beta",
                format!(
                    "beta = {beta}: Newmark's β must be a finite number > 0 (0.25 is the \
                     average-acceleration rule; for β = 0 use method = \"verlet\")"
                ),
            );
        }
        if !(gamma.is_finite() && gamma >= 0.0) {
            return fail(
                "integrator.gamma",
                format!("gamma = {gamma}: Newmark's γ must be a finite number ≥ 0 (0.5 is usual)"),
            );
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return fail(
                "integrator.damping",
                format!(
                    "damping = {}: it must be a finite number ≥ 0 (1/s; 0 is off)",
                    self.damping
                ),
            );
        }
        self.validate_solver()?;
        crate::limits::check_scenario(self)?;
        self.plots
            .validate()
            .map_err(|(key, message)| InputError::setting(origin, key, message))
    }

    fn validate_time(&self) -> Result<(), InputError> {
        let origin = self.origin.as_deref();
        let fail = |key: &str, message: String| Err(InputError::setting(origin, key, message));
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return fail(
                "time.dt",
                format!(
                    "dt = {}: the time step must be a finite number > 0 (s)",
                    self.dt
                ),
            );
        }
        if !(self.t_end.is_finite() && self.t_end >= 0.0) {
            return fail(
                "time.end",
                format!(
                    "end = {}: the end time must be a finite number ≥ 0 (s)",
                    self.t_end
                ),
            );
        }
        self.time_grid()?;
        Ok(())
    }

    fn validate_solver(&self) -> Result<(), InputError> {
        let origin = self.origin.as_deref();
        let fail = |key: &str, message: String| Err(InputError::setting(origin, key, message));
        if !(self.newton.tolerance.is_finite() && self.newton.tolerance > 0.0) {
            return fail(
                "integrator.tolerance",
                format!(
                    "tolerance = {}: it must be a finite number > 0 (N)",
                    self.newton.tolerance
                ),
            );
        }
        if self.max_halvings > 30 {
            return fail(
                "integrator.max_halvings",
                format!(
                    "max_halvings = {}: at most 30 (2^30 sub-steps per step); 8 is the default",
                    self.max_halvings
                ),
            );
        }
        if self.newton.max_iterations == 0 {
            return fail(
                "integrator.max_iterations",
                "max_iterations must be at least 1".into(),
            );
        }
        if self.output_every == 0 {
            return fail(
                "output.every",
                "every must be at least 1 (1 keeps every step)".into(),
            );
        }
        if let MassSpec::Uniform(mass) = self.masses {
            if !(mass.is_finite() && mass > 0.0) {
                return fail(
                    "mass",
                    format!("mass = {mass}: it must be a finite number > 0 (kg)"),
                );
            }
        }
        Ok(())
    }

    /// The run's time grid.
    pub fn time_grid(&self) -> Result<TimeGrid, InputError> {
        TimeGrid::new(self.dt, self.t_end)
            .map_err(|e| InputError::setting(self.origin.as_deref(), "time", e.to_string()))
    }
}
