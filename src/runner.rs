//! Runs a [`Scenario`] end to end: load the network, integrate (or find the static
//! equilibrium), write the result files.

use crate::analysis::{self, Energies, Equilibrium, EquilibriumError};
use crate::integrate::{integrator_with_contact, Method, SetupError, State};
use crate::io::output::{
    self, ContactWriter, EnergyWriter, EquilibriumSummary, FinalState, FrameWriter, NewtonCounts,
    OutputFormat, ResumedFrom, RunStatus, Summary, ENERGY_FILE, TRAJECTORY_FILE, TRAJECTORY_NPY,
    VELOCITY_FILE, VELOCITY_NPY,
};
use crate::io::resume::{self, ResumeError};
use crate::io::run_dir::{self, FolderUse, RunDirError};
use crate::io::scenario::Scenario;
use crate::io::vtk::{VtkWriter, PVD_FILE};
use crate::io::{load, InputError, Warning};
use crate::network::Network;
use crate::physics::contact::Contact;
use crate::reference;
use crate::simulate::{self, RunError, RunOptions, RunOutcome, TimeGrid, DIVERGENCE_FACTOR};
use crate::solve::PotentialTerm;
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
    #[error(transparent)]
    OutputFolder(#[from] RunDirError),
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
    /// Told each warning about the network ([`crate::warnings`]) before the run starts.
    pub on_warning: Option<&'a dyn Fn(&Warning)>,
    /// Told after every step.
    pub progress: Option<&'a dyn crate::simulate::Progress>,
}

impl From<SetupError> for RunnerError {
    fn from(error: SetupError) -> Self {
        match error {
            SetupError::Linear(e) => Self::Setup(e),
            // `run_scenario` solves `static` without an integrator; should another caller
            // ask for one, say so instead of panicking.
            SetupError::NotAnIntegrator | SetupError::ContactNeedsImplicit(_) => Self::Input(
                InputError::setting(None, "integrator.method", error.to_string()),
            ),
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
    #[error(
        "{error}{}",
        likely_cause.as_ref().map(|c| format!("; likely cause: {c}")).unwrap_or_default()
    )]
    Static {
        /// What failed.
        error: EquilibriumError,
        /// What probably caused it (a free-floating part, named), and what to do.
        likely_cause: Option<String>,
    },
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
/// `force`; with `resume` the run continues from its last complete frame instead (see
/// [`run_dir::guard`]).
pub fn run_scenario_with(
    scenario: &Scenario,
    out_dir: &Path,
    control: &RunControl<'_>,
) -> Result<ScenarioRun, RunnerError> {
    let _lock = crate::io::lock::OutputLock::acquire(out_dir)?;
    let setup = RunSetup::prepare(scenario, out_dir, control)?;
    if scenario.method() == Method::Static {
        return setup.solve_static();
    }
    setup.integrate(control)
}

/// A run ready to start: its scenario checked, its network loaded, its output folder
/// guarded and created, and the summary fields that come from these alone.
struct RunSetup<'a> {
    scenario: &'a Scenario,
    out_dir: &'a Path,
    network: Network,
    summary: Summary,
    /// The obstacles' terms of `Φ`, if the scenario has any.
    contact: Option<Contact>,
}

impl<'a> RunSetup<'a> {
    fn prepare(
        scenario: &'a Scenario,
        out_dir: &'a Path,
        control: &RunControl<'_>,
    ) -> Result<Self, RunnerError> {
        crate::interrupt::enter(crate::interrupt::Phase::Reading);
        scenario.validate()?;
        let loaded = load(scenario)?;
        crate::limits::check_run(scenario, &loaded.network, out_dir)?;
        if let Some(tell) = control.on_warning {
            loaded.warnings.iter().for_each(tell);
        }
        check_settings(scenario, &loaded.network)?;
        let contact = crate::io::obstacles::contact_for(scenario, &loaded.network)?;
        let hash = run_dir::fingerprint(scenario)?;
        let folder_use = if control.resume {
            FolderUse::Resume
        } else {
            FolderUse::Write {
                force: control.force,
            }
        };
        run_dir::guard(out_dir, scenario, &hash, folder_use)?;
        std::fs::create_dir_all(out_dir).map_err(output_error(out_dir))?;
        run_dir::write_resolved(out_dir, scenario).map_err(output_error(out_dir))?;
        let tolerance = match scenario.method() {
            Method::Static => static_settings(scenario.newton()).tolerance,
            _ => scenario.integrator.tolerance,
        };
        let mut summary = Summary::start(scenario, &loaded.network, tolerance);
        summary.scenario_hash = hash;
        summary.network_hash = run_dir::network_fingerprint(scenario)?;
        summary.warnings = loaded.warnings.iter().map(ToString::to_string).collect();
        Ok(Self {
            scenario,
            out_dir,
            network: loaded.network,
            summary,
            contact,
        })
    }

    /// `static`: the equilibrium from the initial positions, into `summary.json`.
    fn solve_static(self) -> Result<ScenarioRun, RunnerError> {
        let Self {
            scenario,
            out_dir,
            network,
            mut summary,
            mut contact,
        } = self;
        let start = Instant::now();
        crate::interrupt::enter(crate::interrupt::Phase::Static);
        // A static solve has no step to lag friction over: the barrier alone.
        if let Some(contact) = contact.as_mut() {
            contact.set_friction(false);
        }
        let term = contact.as_ref().map(|c| c as &dyn PotentialTerm);
        let result = analysis::equilibrium_with(
            &network,
            static_settings(scenario.newton()),
            network.initial_positions(),
            term.as_slice(),
        );
        summary.wall_seconds = start.elapsed().as_secs_f64();
        let mut state = State::at_rest(&network);
        let error = match result {
            Ok(eq) => {
                summary.status = RunStatus::Completed;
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
                use crate::solve::NewtonError;
                let likely_cause = match &error {
                    EquilibriumError::Newton(NewtonError::Interrupted) => None,
                    EquilibriumError::Newton(newton) => {
                        Some(crate::solve::newton::likely_static_cause(newton, &network))
                    }
                    EquilibriumError::Setup(_) => None,
                };
                summary.status = match likely_cause {
                    None if matches!(error, EquilibriumError::Newton(_)) => RunStatus::Interrupted,
                    _ => RunStatus::Failed,
                };
                let failure = Failure::Static {
                    error,
                    likely_cause,
                };
                summary.error = Some(failure.to_string());
                Some(failure)
            }
        };
        summary.final_state = FinalState::from_state(&state, network.dim());
        finish(network, summary, Vec::new(), error, out_dir)
    }

    /// A time integration: writers opened (or resumed), the time loop, the summary.
    fn integrate(self, control: &RunControl<'_>) -> Result<ScenarioRun, RunnerError> {
        let Self {
            scenario,
            out_dir,
            network,
            mut summary,
            contact,
        } = self;
        let grid = scenario.time_grid()?;
        let writers = Writers::open(
            scenario,
            &network,
            out_dir,
            &grid,
            control.resume,
            contact.as_ref(),
        )?;
        let mut integrator = integrator_with_contact(
            scenario.method(),
            &network,
            &scenario.integrator_settings(),
            contact,
        )?;
        let reference = EnergyReference::before_run(scenario, &network);
        let options = RunOptions {
            every: scenario.output.every,
            max_halvings: scenario.integrator.max_halvings,
            energy_ceiling: Some(reference.ceiling),
            interrupt: control.interrupt,
            progress: control.progress,
            start_step: writers.start_step,
        };
        summary.resumed_from.clone_from(&writers.resumed_from);
        summary.status = RunStatus::Running;
        summary.dt = grid.dt();
        summary.t_end = grid.end();
        summary.steps_planned = grid.steps();
        output::write_summary(out_dir, &summary).map_err(output_error(out_dir))?;
        let frames_before = writers.frames_before;
        crate::interrupt::enter(crate::interrupt::Phase::Stepping);
        let (start, mut sinks) = writers.into_sinks();
        let outcome = simulate::run(
            &network,
            integrator.as_mut(),
            start,
            &grid,
            &options,
            &mut sinks,
        );
        crate::interrupt::enter(crate::interrupt::Phase::Writing);
        let (files, energies) = Writers::close(sinks, scenario, out_dir)?;
        summary.record(
            &outcome,
            frames_before,
            network.dim(),
            scenario.integrator.max_halvings,
        );
        if scenario.method().is_explicit() && !crate::interrupt::requested() {
            summary.stability_limit = analysis::bounded_spectrum::explicit_check(
                &network,
                network.initial_positions(),
                grid.dt(),
            );
        }
        let reference = reference.settle(&network, scenario, &outcome);
        if let Some(history) = energies {
            summary.record_energy(&history, reference.start_energy, reference.equilibrium);
        }
        finish(
            network,
            summary,
            files,
            outcome.error.map(Failure::from),
            out_dir,
        )
    }
}

fn output_error(out_dir: &Path) -> impl Fn(std::io::Error) -> RunnerError + '_ {
    move |source| RunnerError::Output {
        path: out_dir.to_path_buf(),
        source,
    }
}

/// Every check of `scenario` against its `network` that `run` makes before anything is
/// written, and `check` reports: `[output] nodes` and `plot_nodes` name nodes of the
/// network (and `plot_nodes` nodes that the frame files hold), and the time grid can
/// be made. The settings alone are checked by [`Scenario::validate`].
pub fn check_settings(scenario: &Scenario, network: &Network) -> Result<(), InputError> {
    check_output_nodes(scenario, network)?;
    check_plot_nodes(scenario, network)?;
    if scenario.method() != Method::Static {
        scenario.time_grid()?;
    }
    Ok(())
}

/// `[output] plot_nodes` must name nodes of the network that the frame files hold.
fn check_plot_nodes(scenario: &Scenario, network: &Network) -> Result<(), InputError> {
    let Some(nodes) = &scenario.output.plot_nodes else {
        return Ok(());
    };
    if let Some(&bad) = nodes.iter().find(|&&n| n >= network.node_count()) {
        return Err(scenario.setting_error(
            "output.plot_nodes",
            format!(
                "node {bad} does not exist: there are {} nodes (0 to {})",
                network.node_count(),
                network.node_count() - 1
            ),
        ));
    }
    let kept = scenario.output.nodes.as_deref();
    match nodes
        .iter()
        .find(|n| kept.is_some_and(|kept| !kept.contains(n)))
    {
        Some(&missing) => Err(scenario.setting_error(
            "output.plot_nodes",
            format!(
                "node {missing} is not among [output] nodes, so the frame files will not \
                 hold it: add it there, or plot another node"
            ),
        )),
        None => Ok(()),
    }
}

/// `[output] nodes` must name nodes of the network.
fn check_output_nodes(scenario: &Scenario, network: &Network) -> Result<(), InputError> {
    let Some(nodes) = &scenario.output.nodes else {
        return Ok(());
    };
    match nodes.iter().find(|&&n| n >= network.node_count()) {
        Some(&bad) => Err(scenario.setting_error(
            "output.nodes",
            format!(
                "node {bad} does not exist: there are {} nodes (0 to {})",
                network.node_count(),
                network.node_count() - 1
            ),
        )),
        None => Ok(()),
    }
}

/// The energy a run is measured against: the total at t = 0 and the static equilibrium,
/// first tried from the initial positions, then, if that failed, from the run's last state
/// ([`reference::equilibrium`]). Shared with [`crate::session`].
#[derive(Clone)]
pub(crate) struct EnergyReference {
    pub(crate) start_energy: f64,
    /// Declare divergence above this total energy (J).
    pub(crate) ceiling: f64,
    /// `None` when `[output] energy = false`.
    pub(crate) equilibrium: Option<Result<Equilibrium, String>>,
}

impl EnergyReference {
    pub(crate) fn before_run(scenario: &Scenario, network: &Network) -> Self {
        crate::interrupt::enter(crate::interrupt::Phase::Reference);
        let equilibrium = scenario.output.energy.then(|| {
            let start = network.initial_positions();
            reference::equilibrium(
                network,
                scenario.newton(),
                start,
                reference::QUICK_ITERATIONS,
            )
        });
        let initial = State::initial(network);
        let start_energy = Energies::of(network, &initial).total();
        let available = match &equilibrium {
            Some(Ok(eq)) => Some(start_energy - eq.potential_energy),
            _ => None,
        };
        let scale = available
            .filter(|a| *a > 0.0)
            .unwrap_or_else(|| analysis::energy_scale(network, &initial));
        Self {
            start_energy,
            ceiling: start_energy + DIVERGENCE_FACTOR * scale,
            equilibrium,
        }
    }

    /// After the run: retries a failed equilibrium from the last state.
    pub(crate) fn settle(
        mut self,
        network: &Network,
        scenario: &Scenario,
        outcome: &RunOutcome,
    ) -> Self {
        if crate::interrupt::requested() {
            return self;
        }
        if let Some(Err(first_try)) = &self.equilibrium {
            let last = &outcome.final_state.positions;
            let from_end = reference::equilibrium(
                network,
                scenario.newton(),
                last,
                reference::RETRY_ITERATIONS,
            );
            self.equilibrium = Some(from_end.map_err(|e| {
                format!("from the initial positions: {first_try}; from the last state: {e}")
            }));
        }
        self
    }
}

/// The frame, energy and VTK writers of a run, created or (with `--resume`) reopened
/// after the last complete frame.
struct Writers<'n> {
    start: State,
    start_step: usize,
    frames: FrameWriter,
    energies: Option<EnergyWriter<'n>>,
    vtk: Option<VtkWriter<'n>>,
    resumed_from: Option<ResumedFrom>,
    frames_before: usize,
    contacts: Option<ContactWriter>,
}

/// What [`simulate::run`] writes into.
type Sinks<'n> = (
    (FrameWriter, Option<EnergyWriter<'n>>),
    (Option<VtkWriter<'n>>, Option<ContactWriter>),
);

impl<'n> Writers<'n> {
    fn open(
        scenario: &Scenario,
        network: &'n Network,
        out_dir: &Path,
        grid: &TimeGrid,
        resume: bool,
        contact: Option<&Contact>,
    ) -> Result<Self, RunnerError> {
        let resumed = match resume {
            true => Self::resume(scenario, network, out_dir, grid)?,
            false => None,
        };
        let mut writers = match resumed {
            Some(writers) => writers,
            None => Self::create(scenario, network, out_dir)?,
        };
        let out_error = output_error(out_dir);
        if scenario.output.vtk {
            writers.vtk = Some(
                match writers.start_step {
                    0 => VtkWriter::create(out_dir, network),
                    step => VtkWriter::resume(out_dir, network, step, |k| grid.time(k)),
                }
                .map_err(&out_error)?,
            );
        }
        if let Some(contact) = contact {
            writers.contacts = Some(
                match writers.start_step {
                    0 => ContactWriter::create(out_dir, contact.clone(), grid.dt()),
                    _ => ContactWriter::append(out_dir, contact.clone(), grid.dt()),
                }
                .map_err(&out_error)?,
            );
        }
        Ok(writers)
    }

    fn create(
        scenario: &Scenario,
        network: &'n Network,
        out_dir: &Path,
    ) -> Result<Self, RunnerError> {
        let damped = scenario.integrator.damping > 0.0;
        let out_error = output_error(out_dir);
        let frames = FrameWriter::create(
            out_dir,
            network.dim(),
            network.node_count(),
            scenario.output.format,
            scenario.output.nodes.as_deref(),
        )
        .map_err(&out_error)?;
        let energies = match scenario.output.energy {
            true => Some(EnergyWriter::create(out_dir, network, damped).map_err(&out_error)?),
            false => None,
        };
        Ok(Self {
            start: State::initial(network),
            start_step: 0,
            frames,
            energies,
            vtk: None,
            resumed_from: None,
            frames_before: 0,
            contacts: None,
        })
    }

    /// Reopens the files of an interrupted run after their last complete frame, which
    /// must lie on this scenario's time grid; `None` when there is none to resume from.
    fn resume(
        scenario: &Scenario,
        network: &'n Network,
        out_dir: &Path,
        grid: &TimeGrid,
    ) -> Result<Option<Self>, RunnerError> {
        let refuse = |message: String| {
            RunnerError::OutputFolder(RunDirError::Refused {
                path: out_dir.to_path_buf(),
                message,
            })
        };
        if scenario.output.format != OutputFormat::Csv || scenario.output.nodes.is_some() {
            return Err(refuse(
                "--resume needs the full state on disk: [output] format = \"csv\" and \
                 every node (no [output] nodes)"
                    .into(),
            ));
        }
        let damped = scenario.integrator.damping > 0.0;
        let energy = scenario.output.energy.then_some(damped);
        let obstacles = scenario.obstacle.len();
        let Some(point) = resume::prepare_with_contacts(out_dir, network, energy, obstacles)?
        else {
            return Ok(None);
        };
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
            return Err(refuse(format!(
                "the last complete frame is at t = {time} s, which is not a step of dt = {} \
                 s: these files were not written by this scenario",
                grid.dt()
            )));
        }
        let out_error = output_error(out_dir);
        let energies = match &point.energy {
            Some(history) => {
                Some(EnergyWriter::append(out_dir, network, damped, history).map_err(&out_error)?)
            }
            None => None,
        };
        Ok(Some(Self {
            start: point.state,
            start_step: step as usize,
            frames: FrameWriter::append(out_dir).map_err(&out_error)?,
            energies,
            vtk: None,
            resumed_from: Some(ResumedFrom {
                step: step as usize,
                t: time,
                frames_kept: point.frames,
                bytes_cut: point.bytes_cut,
            }),
            frames_before: point.frames,
            contacts: None,
        }))
    }

    fn into_sinks(self) -> (State, Sinks<'n>) {
        (
            self.start,
            ((self.frames, self.energies), (self.vtk, self.contacts)),
        )
    }

    /// Flushes the writers; the files written (`summary.json` comes last, later) and the
    /// energy history.
    fn close(
        sinks: Sinks<'n>,
        scenario: &Scenario,
        out_dir: &Path,
    ) -> Result<(Vec<PathBuf>, Option<output::EnergyHistory>), RunnerError> {
        let ((mut frames, mut energies), (vtk, mut contacts)) = sinks;
        let out_error = output_error(out_dir);
        if let Some(vtk) = &vtk {
            vtk.write_collection().map_err(&out_error)?;
        }
        frames.flush().map_err(&out_error)?;
        if let Some(e) = energies.as_mut() {
            e.flush().map_err(&out_error)?;
        }
        if let Some(c) = contacts.as_mut() {
            c.flush().map_err(&out_error)?;
        }
        let mut files = match scenario.output.format {
            OutputFormat::Csv => vec![out_dir.join(TRAJECTORY_FILE), out_dir.join(VELOCITY_FILE)],
            OutputFormat::Npy => vec![out_dir.join(TRAJECTORY_NPY), out_dir.join(VELOCITY_NPY)],
        };
        if vtk.is_some() {
            files.push(out_dir.join(PVD_FILE));
        }
        if contacts.is_some() {
            files.push(out_dir.join(output::CONTACTS_FILE));
        }
        let history = energies.map(|writer| {
            files.push(out_dir.join(ENERGY_FILE));
            writer.history()
        });
        Ok((files, history))
    }
}

fn finish(
    network: Network,
    summary: Summary,
    mut files: Vec<PathBuf>,
    error: Option<Failure>,
    out_dir: &Path,
) -> Result<ScenarioRun, RunnerError> {
    let summary_path = output::write_summary(out_dir, &summary).map_err(output_error(out_dir))?;
    files.push(summary_path);
    Ok(ScenarioRun {
        network,
        summary,
        files,
        error,
    })
}

/// The report `springnet run` prints: what ran, how it went, what it wrote.
impl std::fmt::Display for ScenarioRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.summary;
        writeln!(
            f,
            "springnet: {} ({}D, {} nodes, {} springs, {} free DOFs), {}",
            s.name, s.dim, s.nodes, s.springs, s.free_dofs, s.method
        )?;
        let is_static = s.method == Method::Static;
        match &s.equilibrium {
            Some(eq) => writeln!(
                f,
                "  static equilibrium: residual {:.3e} N after {} Newton iterations, potential \
                 energy {:.6} J, {:.3} s",
                eq.residual_norm, eq.iterations, eq.potential_energy, s.wall_seconds
            )?,
            None if is_static => {}
            None => writeln!(
                f,
                "  {} of {} steps of dt = {} s to t = {} s, {} Newton iterations (max {} per \
                 step), {:.3} s",
                s.steps,
                s.steps_planned,
                s.dt,
                s.final_state.t,
                s.newton_iterations.total,
                s.newton_iterations.max,
                s.wall_seconds
            )?,
        }
        if let Some(h) = s.halving.as_ref().filter(|h| h.steps_halved > 0) {
            writeln!(
                f,
                "  {} steps converged only as halved sub-steps (shortest {} s)",
                h.steps_halved,
                h.smallest_dt.unwrap_or(f64::NAN)
            )?;
        }
        if let Some(r) = &s.resumed_from {
            writeln!(
                f,
                "  resumed from step {} (t = {} s; {} frames were on disk, {} bytes of torn \
                 lines cut)",
                r.step, r.t, r.frames_kept, r.bytes_cut
            )?;
        }
        if let Some(limit) = &s.stability_limit {
            writeln!(f, "  explicit stability limit at t = 0: {limit}")?;
        }
        if let (Some(lost), Some(drift)) = (s.energy_lost_fraction, s.energy_drift) {
            writeln!(
                f,
                "  energy: lost {:.2} % of the {:.6} J available above equilibrium; drift \
                 {:+.3e}",
                100.0 * lost,
                s.energy
                    .as_ref()
                    .and_then(|e| e.available)
                    .unwrap_or(f64::NAN),
                drift
            )?;
        }
        if let Some(reason) = s.energy.as_ref().and_then(|e| e.equilibrium_error.as_ref()) {
            writeln!(
                f,
                "  energy: no figures, no reference equilibrium: {reason}"
            )?;
        }
        let files: Vec<String> = self.files.iter().map(|f| f.display().to_string()).collect();
        match is_static {
            true => writeln!(f, "  wrote {}", files.join(", ")),
            false => writeln!(f, "  wrote {} ({} frames)", files.join(", "), s.frames),
        }
    }
}
