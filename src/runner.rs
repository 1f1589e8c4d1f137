//! Runs a [`Scenario`] end to end: load the network, integrate (or find the static
//! equilibrium), write the result files.

use crate::analysis::{self, Energies, EquilibriumError};
use crate::integrate::{integrator_for, Method, SetupError, State};
use crate::io::output::{
    self, EnergySummary, EnergyWriter, EquilibriumSummary, FinalState, FrameWriter, HalvingSummary,
    NewmarkSummary, NewtonCounts, OutputFormat, ResumedFrom, Summary, ENERGY_FILE, SUMMARY_FILE,
    TRAJECTORY_FILE, TRAJECTORY_NPY, VELOCITY_FILE, VELOCITY_NPY,
};
use crate::io::resume::{self, ResumeError};
use crate::io::scenario::{MassSpec, Scenario};
use crate::io::vtk::{VtkWriter, PVD_FILE};
use crate::io::{load, InputError, InputWarning};
use crate::network::Network;
use crate::reference;
use crate::simulate::{self, RunError, RunOptions, DIVERGENCE_FACTOR};
use crate::solve::{LinearSolveError, NewtonSettings};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use thiserror::Error;

/// A static solve converges to at most this residual (N), or to its rounding floor:
/// one solve is cheap, and its energy is the reference of every energy fraction.
pub const STATIC_TOLERANCE: f64 = 1e-10;
/// A static solve may take at least this many (Levenberg-damped) iterations.
pub const STATIC_MIN_ITERATIONS: usize = 200;

/// Why a run could not start, or could not record its result.
#[derive(Debug, Error)]
pub enum RunnerError {
    /// Bad input.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The linear solver could not be set up.
    #[error(transparent)]
    Setup(#[from] LinearSolveError),
    /// An output file could not be written.
    #[error("cannot write results to `{}`: {source}", path.display())]
    Output {
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The output folder holds something this run must not overwrite, or cannot resume.
    #[error("`{}`: {message}", path.display())]
    OutputFolder {
        /// The folder.
        path: PathBuf,
        /// What is there and what to do.
        message: String,
    },
    /// The files to resume from are unreadable or inconsistent.
    #[error(transparent)]
    Resume(#[from] ResumeError),
}

/// How [`run_scenario_with`] treats the output folder and when it stops.
#[derive(Clone, Copy, Default)]
pub struct RunControl<'a> {
    /// Continue the run in the output folder from its last complete frame.
    pub resume: bool,
    /// Overwrite an output folder that holds other results.
    pub force: bool,
    /// When set (by a signal handler), stop after the current step: `"interrupted"`.
    pub interrupt: Option<&'a AtomicBool>,
    /// Told each input warning before the run starts.
    pub on_warning: Option<&'a dyn Fn(&InputWarning)>,
    /// Told after every step.
    pub progress: Option<&'a dyn crate::simulate::Progress>,
}

impl From<SetupError> for RunnerError {
    fn from(error: SetupError) -> Self {
        match error {
            SetupError::Linear(e) => Self::Setup(e),
            // `run_scenario` solves `static` without an integrator; should another caller
            // ask for one, say so instead of panicking.
            SetupError::NotAnIntegrator => Self::Input(InputError::setting(
                None,
                "integrator.method",
                error.to_string(),
            )),
        }
    }
}

/// Why a run stopped before its end.
#[derive(Debug, Error)]
pub enum Failure {
    /// The time loop stopped.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The static solve failed.
    #[error(transparent)]
    Static(#[from] EquilibriumError),
}

/// A finished run: what it wrote and, if it stopped early, why.
#[derive(Debug)]
pub struct ScenarioRun {
    /// The network that was run.
    pub network: Network,
    /// The contents of `summary.json`.
    pub summary: Summary,
    /// The files written, `summary.json` last.
    pub files: Vec<PathBuf>,
    /// Why the run stopped early; everything before it is on disk.
    pub error: Option<Failure>,
}

/// The Newton settings of a static solve: the scenario's, tightened to
/// [`STATIC_TOLERANCE`] and allowed [`STATIC_MIN_ITERATIONS`].
pub fn static_settings(newton: NewtonSettings) -> NewtonSettings {
    NewtonSettings {
        tolerance: newton.tolerance.min(STATIC_TOLERANCE),
        max_iterations: newton.max_iterations.max(STATIC_MIN_ITERATIONS),
        ..newton
    }
}

/// Loads `scenario` and runs it into `out_dir`:
/// * a time integrator writes `trajectory.csv`, `velocity.csv`, `energy.csv` (unless
///   `[output] energy = false`) and `summary.json`;
/// * `static` writes `summary.json` with the equilibrium.
///
/// A run that fails part-way still writes everything up to the failure and a summary
/// with `"status": "failed"`; the failure is in [`ScenarioRun::error`]. An output folder
/// that holds the results of another scenario is refused (see [`run_scenario_with`]).
pub fn run_scenario(scenario: &Scenario, out_dir: &Path) -> Result<ScenarioRun, RunnerError> {
    run_scenario_with(scenario, out_dir, &RunControl::default())
}

/// [`run_scenario`] with control over the output folder and interruption.
///
/// `summary.json` is written when the run starts (`"status": "running"`, with the
/// scenario's fingerprint) and when it ends. A non-empty `out_dir` is overwritten only
/// if its summary has the same fingerprint (the same scenario and input files), or with
/// `force`; with `resume` the run continues from its last complete frame instead.
pub fn run_scenario_with(
    scenario: &Scenario,
    out_dir: &Path,
    control: &RunControl<'_>,
) -> Result<ScenarioRun, RunnerError> {
    scenario.validate()?;
    let loaded = load(scenario)?;
    let network = loaded.network;
    let warnings: Vec<String> = loaded.warnings.iter().map(ToString::to_string).collect();
    if let Some(tell) = control.on_warning {
        loaded.warnings.iter().for_each(tell);
    }
    let hash = fingerprint(scenario)?;
    guard_output_folder(out_dir, &hash, scenario, control)?;
    let out_error = |source| RunnerError::Output {
        path: out_dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(out_dir).map_err(out_error)?;
    let mut summary = base_summary(scenario, &network);
    summary.scenario_hash = hash;
    summary.network_hash = network_fingerprint(scenario)?;
    summary.warnings = warnings;
    if scenario.method == Method::Static {
        return run_static(scenario, network, summary, out_dir);
    }
    let (summary, files, error) = run_dynamic(scenario, &network, summary, out_dir, control)?;
    finish(network, summary, files, error, out_dir)
}

/// A 64-bit FNV-1a hash (hex) of everything that shapes a run's results: the scenario's
/// settings and the contents of its input files (not their paths). Another springnet
/// version may hash differently, and then refuses to resume.
pub fn fingerprint(scenario: &Scenario) -> Result<String, InputError> {
    let mut hash = Fnv1a::default();
    let mut canonical = scenario.clone();
    canonical.origin = None;
    canonical.nodes = PathBuf::new();
    canonical.springs = PathBuf::new();
    canonical.plots = Default::default();
    let mut inputs = vec![scenario.nodes.clone(), scenario.springs.clone()];
    if let MassSpec::File(path) = &scenario.masses {
        inputs.push(path.clone());
        canonical.masses = MassSpec::File(PathBuf::new());
    }
    hash.write(format!("{canonical:?}").as_bytes());
    for path in inputs {
        hash.write_file(&path)?;
    }
    Ok(format!("{:016x}", hash.0))
}

/// A 64-bit FNV-1a hash (hex) of what a picture of the run depends on: the contents of
/// the nodes and springs files and the fixed nodes. `springnet plot` checks it, so it never
/// draws a run with a network that has changed since.
pub fn network_fingerprint(scenario: &Scenario) -> Result<String, InputError> {
    let mut hash = Fnv1a::default();
    hash.write_file(&scenario.nodes)?;
    hash.write_file(&scenario.springs)?;
    hash.write(format!("{:?}", scenario.fixed).as_bytes());
    Ok(format!("{:016x}", hash.0))
}

/// The 64-bit Fowler–Noll–Vo hash, FNV-1a.
struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Hashes a file's contents, then a separator.
    fn write_file(&mut self, path: &Path) -> Result<(), InputError> {
        let mut file = std::fs::File::open(path).map_err(|e| InputError::io(path, e))?;
        let mut buffer = vec![0; 1 << 16];
        loop {
            let n =
                std::io::Read::read(&mut file, &mut buffer).map_err(|e| InputError::io(path, e))?;
            if n == 0 {
                break;
            }
            self.write(&buffer[..n]);
        }
        self.write(&[0xff]);
        Ok(())
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// The result files springnet writes into an output folder.
const RESULT_FILES: [&str; 7] = [
    PVD_FILE,
    TRAJECTORY_FILE,
    VELOCITY_FILE,
    TRAJECTORY_NPY,
    VELOCITY_NPY,
    ENERGY_FILE,
    SUMMARY_FILE,
];

/// Refuses an output folder this run must not write into: one that holds anything but
/// the results of this very scenario (unless `force`), or, to resume, one that holds no
/// run of it.
fn guard_output_folder(
    out_dir: &Path,
    hash: &str,
    scenario: &Scenario,
    control: &RunControl<'_>,
) -> Result<(), RunnerError> {
    let refuse = |message: String| {
        Err(RunnerError::OutputFolder {
            path: out_dir.to_path_buf(),
            message,
        })
    };
    let empty = match std::fs::read_dir(out_dir) {
        Ok(mut entries) => entries.next().is_none(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
        Err(source) => {
            return Err(RunnerError::Output {
                path: out_dir.to_path_buf(),
                source,
            })
        }
    };
    let recorded = std::fs::read_to_string(out_dir.join(SUMMARY_FILE))
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|summary| summary["scenario_hash"].as_str().map(String::from));
    let same = recorded.as_deref() == Some(hash);
    if control.resume {
        if scenario.method == Method::Static {
            return refuse("a static solve has nothing to resume: run it without --resume".into());
        }
        return match recorded {
            None if empty => refuse("there is nothing to resume here: run without --resume".into()),
            None => refuse(format!(
                "no readable {SUMMARY_FILE} with a scenario fingerprint: these are not results \
                 springnet can resume"
            )),
            Some(_) if !same => refuse(format!(
                "these results come from a different scenario or different input files \
                 (fingerprint {}, this one is {hash}): resume with the scenario that made \
                 them, or run without --resume into another folder",
                recorded.unwrap_or_default()
            )),
            Some(_) => Ok(()),
        };
    }
    if empty || same {
        return Ok(());
    }
    if !control.force {
        let what = if recorded.is_some() {
            "the results of a different scenario or different input files"
        } else {
            "files that are not this scenario's results"
        };
        return refuse(format!(
            "the folder holds {what}; pass --force to overwrite them, --resume to continue \
             a run of this scenario, or choose another --out"
        ));
    }
    match std::fs::remove_dir_all(out_dir.join(crate::io::vtk::VTK_DIR)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(RunnerError::Output {
                path: out_dir.join(crate::io::vtk::VTK_DIR),
                source: e,
            })
        }
        _ => {}
    }
    crate::plot::remove_drawings(out_dir).map_err(|source| RunnerError::Output {
        path: out_dir.join(crate::plot::PLOTS_DIR),
        source,
    })?;
    for name in RESULT_FILES {
        match std::fs::remove_file(out_dir.join(name)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(RunnerError::Output {
                    path: out_dir.join(name),
                    source: e,
                })
            }
            _ => {}
        }
    }
    Ok(())
}

/// A time integration: the result files except the summary, and the summary.
fn run_dynamic(
    scenario: &Scenario,
    network: &Network,
    mut summary: Summary,
    out_dir: &Path,
    control: &RunControl<'_>,
) -> Result<(Summary, Vec<PathBuf>, Option<Failure>), RunnerError> {
    let out_error = |source| RunnerError::Output {
        path: out_dir.to_path_buf(),
        source,
    };
    let grid = scenario.time_grid()?;
    let mut integrator = integrator_for(scenario.method, network, &scenario.integrator_settings())?;
    let initial = State::at_rest(network);

    let mut equilibrium = scenario.energy.then(|| {
        let start = network.initial_positions();
        reference::equilibrium(network, scenario.newton, start, reference::QUICK_ITERATIONS)
    });
    let start_energy = Energies::of(network, &initial).total();
    let available = match &equilibrium {
        Some(Ok(eq)) => Some(start_energy - eq.potential_energy),
        _ => None,
    };
    let scale = available
        .filter(|a| *a > 0.0)
        .unwrap_or_else(|| analysis::energy_scale(network, &initial));
    let mut options = RunOptions {
        energy_ceiling: Some(start_energy + DIVERGENCE_FACTOR * scale),
        interrupt: control.interrupt,
        progress: control.progress,
        ..scenario.run_options()
    };

    let damped = scenario.damping > 0.0;
    if let Some(nodes) = &scenario.output_nodes {
        if let Some(&bad) = nodes.iter().find(|&&n| n >= network.node_count()) {
            return Err(InputError::setting(
                scenario.origin.as_deref(),
                "output.nodes",
                format!(
                    "node {bad} does not exist: there are {} nodes (0 to {})",
                    network.node_count(),
                    network.node_count() - 1
                ),
            )
            .into());
        }
    }
    if control.resume && (scenario.format != OutputFormat::Csv || scenario.output_nodes.is_some()) {
        return Err(RunnerError::OutputFolder {
            path: out_dir.to_path_buf(),
            message: "--resume needs the full state on disk: [output] format = \"csv\" and \
                      every node (no [output] nodes)"
                .into(),
        });
    }
    let point = if control.resume {
        resume::prepare(out_dir, network, scenario.energy.then_some(damped))?
    } else {
        None
    };
    let (start, frames, energies, frames_before) = match point {
        Some(point) => {
            let time = point.state.time;
            // The shortened last step of an uneven grid ends at `end`, off the `k·dt` grid.
            let step = if time.to_bits() == grid.end().to_bits() {
                grid.steps() as f64
            } else {
                (time / grid.dt()).round()
            };
            let on_grid = step >= 0.0
                && step <= grid.steps() as f64
                && grid.time(step as usize).to_bits() == time.to_bits();
            if !on_grid {
                return Err(RunnerError::OutputFolder {
                    path: out_dir.to_path_buf(),
                    message: format!(
                        "the last complete frame is at t = {time} s, which is not a step of \
                         dt = {} s: these files were not written by this scenario",
                        grid.dt()
                    ),
                });
            }
            options.start_step = step as usize;
            summary.resumed_from = Some(ResumedFrom {
                step: options.start_step,
                t: time,
                frames_kept: point.frames,
                bytes_cut: point.bytes_cut,
            });
            let frames = FrameWriter::append(out_dir).map_err(out_error)?;
            let energies = match &point.energy {
                Some(history) => Some(
                    EnergyWriter::append(out_dir, network, damped, history).map_err(out_error)?,
                ),
                None => None,
            };
            (point.state, frames, energies, point.frames)
        }
        None => {
            let frames = FrameWriter::create(
                out_dir,
                network.dim(),
                network.node_count(),
                scenario.format,
                scenario.output_nodes.as_deref(),
            )
            .map_err(out_error)?;
            let energies = if scenario.energy {
                Some(EnergyWriter::create(out_dir, network, damped).map_err(out_error)?)
            } else {
                None
            };
            (initial, frames, energies, 0)
        }
    };
    summary.status = "running".into();
    summary.dt = grid.dt();
    summary.t_end = grid.end();
    summary.steps_planned = grid.steps();
    output::write_summary(out_dir, &summary).map_err(out_error)?;
    let vtk = if scenario.vtk {
        Some(
            if options.start_step > 0 {
                VtkWriter::resume(out_dir, network, options.start_step, |k| grid.time(k))
            } else {
                VtkWriter::create(out_dir, network)
            }
            .map_err(out_error)?,
        )
    } else {
        None
    };
    let mut sinks = ((frames, energies), vtk);
    let outcome = simulate::run(
        network,
        integrator.as_mut(),
        start,
        &grid,
        &options,
        &mut sinks,
    );
    let ((mut frames, mut energies), vtk) = sinks;
    if let Some(vtk) = &vtk {
        vtk.write_collection().map_err(out_error)?;
    }
    frames.flush().map_err(out_error)?;
    if let Some(e) = energies.as_mut() {
        e.flush().map_err(out_error)?;
    }

    let mut files = match scenario.format {
        OutputFormat::Csv => vec![out_dir.join(TRAJECTORY_FILE), out_dir.join(VELOCITY_FILE)],
        OutputFormat::Npy => vec![out_dir.join(TRAJECTORY_NPY), out_dir.join(VELOCITY_NPY)],
    };
    summary.status = match &outcome.error {
        None => "completed",
        Some(RunError::Interrupted { .. }) => "interrupted",
        Some(_) => "failed",
    }
    .into();
    summary.error = outcome.error.as_ref().map(ToString::to_string);
    summary.steps = outcome.steps_completed;
    summary.halving = Some(HalvingSummary {
        max_halvings: scenario.max_halvings,
        steps_halved: outcome.steps_halved,
        smallest_dt: outcome.smallest_dt,
    });
    summary.frames = frames_before + outcome.frames_written;
    summary.newton_iterations = NewtonCounts {
        total: outcome.newton_iterations_total,
        max: outcome.newton_iterations_max,
    };
    summary.wall_seconds = outcome.wall_seconds;
    summary.final_state = FinalState::from_state(&outcome.final_state, network.dim());
    if scenario.method.is_explicit() {
        summary.stability_limit = analysis::stability_limit(network, network.initial_positions());
    }
    if let Some(Err(first_try)) = &equilibrium {
        let last = &outcome.final_state.positions;
        let from_end =
            reference::equilibrium(network, scenario.newton, last, reference::RETRY_ITERATIONS);
        equilibrium = Some(from_end.map_err(|e| {
            format!("from the initial positions: {first_try}; from the last state: {e}")
        }));
    }
    let available = match &equilibrium {
        Some(Ok(eq)) => Some(start_energy - eq.potential_energy),
        _ => None,
    };
    if vtk.is_some() {
        files.push(out_dir.join(PVD_FILE));
    }
    if let Some(writer) = &energies {
        files.push(out_dir.join(ENERGY_FILE));
        let (first, last) = (
            writer.first.unwrap_or_default(),
            writer.last.unwrap_or_default(),
        );
        let available = available.filter(|a| *a > 0.0);
        let relative = |x: f64| available.map(|a| x / a);
        summary.energy_drift = relative(last.total() + last.dissipated - first.total());
        summary.energy_lost_fraction = relative(first.total() - last.total());
        summary.energy = Some(EnergySummary {
            initial: first.total(),
            last: last.total(),
            dissipated: last.dissipated,
            equilibrium: match &equilibrium {
                Some(Ok(eq)) => Some(eq.potential_energy),
                _ => None,
            },
            available,
            max_relative_drift: relative(writer.max_drift),
            equilibrium_error: match &equilibrium {
                Some(Err(reason)) => Some(reason.clone()),
                _ => None,
            },
        });
    }
    Ok((summary, files, outcome.error.map(Failure::from)))
}

/// `static`: the equilibrium from the initial positions, into `summary.json`.
fn run_static(
    scenario: &Scenario,
    network: Network,
    mut summary: Summary,
    out_dir: &Path,
) -> Result<ScenarioRun, RunnerError> {
    let start = Instant::now();
    let result = analysis::equilibrium(
        &network,
        static_settings(scenario.newton),
        network.initial_positions(),
    );
    summary.wall_seconds = start.elapsed().as_secs_f64();
    summary.status = status(result.is_err());
    let mut state = State::at_rest(&network);
    let error = match result {
        Ok(eq) => {
            summary.newton_iterations = NewtonCounts {
                total: eq.iterations,
                max: eq.iterations,
            };
            state.positions.clone_from(&eq.positions);
            summary.equilibrium = Some(EquilibriumSummary {
                residual_norm: eq.residual_norm,
                iterations: eq.iterations,
                potential_energy: eq.potential_energy,
                positions: FinalState::from_state(&state, network.dim()).positions,
            });
            None
        }
        Err(error) => {
            summary.error = Some(error.to_string());
            Some(Failure::Static(error))
        }
    };
    summary.final_state = FinalState::from_state(&state, network.dim());
    finish(network, summary, Vec::new(), error, out_dir)
}

fn status(failed: bool) -> String {
    if failed { "failed" } else { "completed" }.into()
}

/// The summary fields that come from the scenario and the network alone.
fn base_summary(scenario: &Scenario, network: &Network) -> Summary {
    let at_rest = State::at_rest(network);
    Summary {
        status: String::new(),
        error: None,
        name: scenario.name.clone(),
        scenario: scenario
            .origin
            .as_deref()
            .map(|p| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())),
        output_nodes: scenario.output_nodes.clone(),
        method: scenario.method.to_string(),
        dt: scenario.dt,
        t_end: scenario.t_end,
        steps: 0,
        steps_planned: 0,
        frames: 0,
        output_every: scenario.output_every,
        dim: network.dim(),
        nodes: network.node_count(),
        springs: network.springs().len(),
        free_dofs: network.free_dofs().len(),
        tolerance: if scenario.method == Method::Static {
            static_settings(scenario.newton).tolerance
        } else {
            scenario.newton.tolerance
        },
        max_iterations: scenario.newton.max_iterations,
        newton_iterations: NewtonCounts { total: 0, max: 0 },
        newmark: (scenario.method == Method::Newmark).then_some(NewmarkSummary {
            beta: scenario.newmark.beta,
            gamma: scenario.newmark.gamma,
        }),
        damping: scenario.damping,
        wall_seconds: 0.0,
        energy_drift: None,
        energy_lost_fraction: None,
        energy: None,
        stability_limit: None,
        equilibrium: None,
        halving: None,
        warnings: Vec::new(),
        scenario_hash: String::new(),
        network_hash: String::new(),
        resumed_from: None,
        final_state: FinalState::from_state(&at_rest, network.dim()),
        springnet_version: env!("CARGO_PKG_VERSION").into(),
    }
}

fn finish(
    network: Network,
    summary: Summary,
    mut files: Vec<PathBuf>,
    error: Option<Failure>,
    out_dir: &Path,
) -> Result<ScenarioRun, RunnerError> {
    let summary_path =
        output::write_summary(out_dir, &summary).map_err(|source| RunnerError::Output {
            path: out_dir.to_path_buf(),
            source,
        })?;
    files.push(summary_path);
    Ok(ScenarioRun {
        network,
        summary,
        files,
        error,
    })
}
