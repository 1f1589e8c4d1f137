//! Runs a [`Scenario`] end to end: load the network, integrate (or find the static
//! equilibrium), write the result files.

use crate::analysis::{self, Energies, Equilibrium, EquilibriumError};
use crate::integrate::{integrator_for, Method, SetupError, State};
use crate::io::output::{
    self, CsvFrameWriter, EnergySummary, EnergyWriter, EquilibriumSummary, FinalState,
    NewmarkSummary, NewtonCounts, Summary, ENERGY_FILE, TRAJECTORY_FILE, VELOCITY_FILE,
};
use crate::io::scenario::Scenario;
use crate::io::{load_network, InputError};
use crate::network::Network;
use crate::simulate::{self, RunError, RunOptions, DIVERGENCE_FACTOR};
use crate::solve::{LinearSolveError, NewtonSettings};
use std::path::{Path, PathBuf};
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

/// The static equilibrium reached from the initial positions, or why there is none.
fn reference_equilibrium(network: &Network, newton: NewtonSettings) -> Result<Equilibrium, String> {
    let gravity_pulls = network.gravity().iter().any(|g| *g != 0.0);
    if gravity_pulls && network.fixed_nodes().iter().all(|fixed| !fixed) {
        return Err("no node is fixed, so the network falls forever: no equilibrium".into());
    }
    analysis::equilibrium(
        network,
        static_settings(newton),
        network.initial_positions(),
    )
    .map_err(|e| e.to_string())
}

/// Loads `scenario` and runs it into `out_dir`:
/// * a time integrator writes `trajectory.csv`, `velocity.csv`, `energy.csv` (unless
///   `[output] energy = false`) and `summary.json`;
/// * `static` writes `summary.json` with the equilibrium.
///
/// A run that fails part-way still writes everything up to the failure and a summary
/// with `"status": "failed"`; the failure is in [`ScenarioRun::error`].
pub fn run_scenario(scenario: &Scenario, out_dir: &Path) -> Result<ScenarioRun, RunnerError> {
    scenario.validate()?;
    let network = load_network(scenario)?;
    let out_error = |source| RunnerError::Output {
        path: out_dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(out_dir).map_err(out_error)?;
    if scenario.method == Method::Static {
        return run_static(scenario, network, out_dir);
    }
    let (summary, files, error) = run_dynamic(scenario, &network, out_dir)?;
    finish(network, summary, files, error, out_dir)
}

/// A time integration: the result files except the summary, and the summary.
fn run_dynamic(
    scenario: &Scenario,
    network: &Network,
    out_dir: &Path,
) -> Result<(Summary, Vec<PathBuf>, Option<Failure>), RunnerError> {
    let out_error = |source| RunnerError::Output {
        path: out_dir.to_path_buf(),
        source,
    };
    let grid = scenario.time_grid()?;
    let mut integrator = integrator_for(scenario.method, network, &scenario.integrator_settings())?;
    let initial = State::at_rest(network);

    let equilibrium = scenario
        .energy
        .then(|| reference_equilibrium(network, scenario.newton));
    let start_energy = Energies::of(network, &initial).total();
    let available = match &equilibrium {
        Some(Ok(eq)) => Some(start_energy - eq.potential_energy),
        _ => None,
    };
    let scale = available
        .filter(|a| *a > 0.0)
        .unwrap_or_else(|| analysis::energy_scale(network, &initial));
    let options = RunOptions {
        every: scenario.output_every,
        energy_ceiling: Some(start_energy + DIVERGENCE_FACTOR * scale),
    };

    let frames =
        CsvFrameWriter::create(out_dir, network.dim(), network.node_count()).map_err(out_error)?;
    let energies = if scenario.energy {
        Some(EnergyWriter::create(out_dir, network, scenario.damping > 0.0).map_err(out_error)?)
    } else {
        None
    };
    let mut sinks = (frames, energies);
    let outcome = simulate::run(
        network,
        integrator.as_mut(),
        initial,
        &grid,
        &options,
        &mut sinks,
    );
    let (mut frames, mut energies) = sinks;
    frames.flush().map_err(out_error)?;
    if let Some(e) = energies.as_mut() {
        e.flush().map_err(out_error)?;
    }

    let mut files = vec![out_dir.join(TRAJECTORY_FILE), out_dir.join(VELOCITY_FILE)];
    let mut summary = base_summary(scenario, network);
    summary.status = status(outcome.error.is_some());
    summary.error = outcome.error.as_ref().map(ToString::to_string);
    summary.dt = grid.dt();
    summary.t_end = grid.end();
    summary.steps = outcome.steps_completed;
    summary.steps_planned = grid.steps();
    summary.frames = outcome.frames_written;
    summary.newton_iterations = NewtonCounts {
        total: outcome.newton_iterations_total,
        max: outcome.newton_iterations_max,
    };
    summary.wall_seconds = outcome.wall_seconds;
    summary.final_state = FinalState::from_state(&outcome.final_state, network.dim());
    if scenario.method.is_explicit() {
        summary.stability_limit = analysis::stability_limit(network, network.initial_positions());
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
    out_dir: &Path,
) -> Result<ScenarioRun, RunnerError> {
    let start = Instant::now();
    let result = analysis::equilibrium(
        &network,
        static_settings(scenario.newton),
        network.initial_positions(),
    );
    let mut summary = base_summary(scenario, &network);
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
