//! Runs a [`Scenario`] end to end: load the network, integrate, write the result files.

use crate::integrate::{integrator_for, State};
use crate::io::output::{self, CsvFrameWriter, FinalState, NewtonCounts, Summary};
use crate::io::scenario::Scenario;
use crate::io::{load_network, InputError};
use crate::network::Network;
use crate::simulate::{self, RunError};
use crate::solve::LinearSolveError;
use std::path::{Path, PathBuf};
use thiserror::Error;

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

/// A finished run: what it wrote and, if it stopped early, why.
#[derive(Debug)]
pub struct ScenarioRun {
    /// The network that was run.
    pub network: Network,
    /// The contents of `summary.json`.
    pub summary: Summary,
    /// Where `summary.json` is.
    pub summary_path: PathBuf,
    /// Why the run stopped early; everything before it is on disk.
    pub error: Option<RunError>,
}

/// Loads `scenario`, integrates it and writes `trajectory.csv`, `velocity.csv` and
/// `summary.json` into `out_dir`. A run that fails part-way still writes everything up
/// to the failure and a summary with `"status": "failed"`; the failure is in
/// [`ScenarioRun::error`].
pub fn run_scenario(scenario: &Scenario, out_dir: &Path) -> Result<ScenarioRun, RunnerError> {
    scenario.validate()?;
    let grid = scenario.time_grid()?;
    let network = load_network(scenario)?;
    let mut integrator = integrator_for(scenario.method, &network, scenario.newton)?;
    let out_error = |source| RunnerError::Output {
        path: out_dir.to_path_buf(),
        source,
    };
    let mut writer =
        CsvFrameWriter::create(out_dir, network.dim(), network.node_count()).map_err(out_error)?;
    let outcome = simulate::run(
        &network,
        integrator.as_mut(),
        State::at_rest(&network),
        &grid,
        scenario.output_every,
        &mut writer,
    );
    writer.flush().map_err(out_error)?;
    drop(writer);

    let summary = Summary {
        status: if outcome.error.is_some() {
            "failed"
        } else {
            "completed"
        }
        .into(),
        error: outcome.error.as_ref().map(ToString::to_string),
        name: scenario.name.clone(),
        method: scenario.method.to_string(),
        dt: grid.dt(),
        t_end: grid.end(),
        steps: outcome.steps_completed,
        steps_planned: grid.steps(),
        frames: outcome.frames_written,
        output_every: scenario.output_every,
        dim: network.dim(),
        nodes: network.node_count(),
        springs: network.springs().len(),
        free_dofs: network.free_dofs().len(),
        tolerance: scenario.newton.tolerance,
        max_iterations: scenario.newton.max_iterations,
        newton_iterations: NewtonCounts {
            total: outcome.newton_iterations_total,
            max: outcome.newton_iterations_max,
        },
        wall_seconds: outcome.wall_seconds,
        final_state: FinalState::from_state(&outcome.final_state, network.dim()),
        springnet_version: env!("CARGO_PKG_VERSION").into(),
    };
    let summary_path = output::write_summary(out_dir, &summary).map_err(out_error)?;
    Ok(ScenarioRun {
        network,
        summary,
        summary_path,
        error: outcome.error,
    })
}
