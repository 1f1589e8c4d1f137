//! Runs a [`Scenario`] end to end: load the network, integrate (or find the static
//! equilibrium), write the result files.

use crate::analysis::{self, Energies, Equilibrium, EquilibriumError};
use crate::integrate::{integrator_with_contact, Method, SetupError, State};
use crate::io::broken::{read_broken, BrokenWriter, BROKEN_FILE};
use crate::io::output::{
    self, ContactColumns, ContactSummary, ContactWriter, EnergyColumns, EnergyWriter,
    EquilibriumSummary, FinalState, FrameWriter, NewtonCounts, OutputFormat, ReactionWriter,
    ReactionsSummary, ResumedFrom, RunStatus, Summary, WorkWriter, ENERGY_FILE, REACTIONS_FILE,
    TRAJECTORY_FILE, TRAJECTORY_NPY, VELOCITY_FILE, VELOCITY_NPY, WORK_FILE,
};
use crate::io::resume::{self, ResumeError};
use crate::io::run_dir::{self, FolderUse, RunDirError};
use crate::io::scenario::Scenario;
use crate::io::vtk::{VtkWriter, PVD_FILE};
use crate::io::{load_fingerprinted, InputError, Warning};
use crate::network::Network;
use crate::physics::contact::Contact;
use crate::physics::loads::When;
use crate::physics::schedule::SpringSchedule;
use crate::plural::count;
use crate::reference;
use crate::simulate::{self, RunError, RunOptions, RunOutcome, TimeGrid, DIVERGENCE_FACTOR};
use crate::solve::PotentialTerm;
use crate::solve::{LinearSolveError, NewtonSettings};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;
use thiserror::Error;

/// A static solve may take at least this many iterations.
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
    /// The network that was run, as loaded: every spring whole, the actuated ones at
    /// their rest lengths `l₀` (the pictures apply the actuators and breaks over it).
    pub network: Network,
    /// The contents of `summary.json`.
    pub summary: Summary,
    /// The files written, `summary.json` last.
    pub files: Vec<PathBuf>,
    /// Why the run stopped early; everything before it is on disk.
    pub error: Option<Failure>,
    /// The rows of `trajectory.csv`, kept in memory as they were written, for the
    /// pictures ([`crate::plot::plot_written_run`]): a run with plots, whose frames are
    /// few (at most 2²⁰ numbers), and that wrote the whole file (not a resumed one).
    pub frames: Option<output::KeptFrames>,
    /// Asked to resume ([`RunControl::resume`]), the run started again from `t = 0`: its
    /// folder held nothing past it to continue from (a run stopped in its set-up, or,
    /// reusing factorisations, before its first checkpoint).
    pub from_start: bool,
}

/// The Newton settings of a static solve of `network`: the scenario's, tightened to
/// [`reference::RELATIVE_TOLERANCE`] of the network's [`reference::force_scale`] where
/// that is smaller (one solve is cheap), and allowed [`STATIC_MIN_ITERATIONS`]. A
/// tolerance relative to the forces can be met where a fixed one cannot: a 100 × 100
/// sheet's residual stalls near 1e-9 N, in rounding, against its 97 kN weight.
pub fn static_settings(network: &Network, newton: NewtonSettings) -> NewtonSettings {
    NewtonSettings {
        tolerance: newton
            .tolerance
            .min(reference::RELATIVE_TOLERANCE * reference::force_scale(network)),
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
    /// The actuators and the break strain, with the network's rest lengths at `t = 0`.
    schedule: SpringSchedule,
    summary: Summary,
    /// The obstacles' terms of `Φ`, if the scenario has any.
    contact: Option<Contact>,
    /// Continue the folder's run ([`RunControl::resume`]), unless it holds no saved step
    /// (its start was removed by [`run_dir::guard`] and it runs from `t = 0`).
    resume: bool,
}

impl<'a> RunSetup<'a> {
    fn prepare(
        scenario: &'a Scenario,
        out_dir: &'a Path,
        control: &RunControl<'_>,
    ) -> Result<Self, RunnerError> {
        crate::interrupt::enter(crate::interrupt::Phase::Reading);
        scenario.validate()?;
        // The fingerprints come from the files' bytes as they are parsed: read before
        // the folder is cleared (a signal in a read after the old results were removed
        // would report only "cannot read nodes.txt: interrupted").
        let (mut loaded, fingerprints) = load_fingerprinted(scenario)?;
        let schedule = crate::io::spring_schedule(scenario, &mut loaded.network)?;
        crate::limits::check_run(scenario, &loaded.network, out_dir)
            .map_err(|e| scenario.locate(e))?;
        if let Some(tell) = control.on_warning {
            loaded.warnings.iter().for_each(tell);
        }
        check_settings(scenario, &loaded.network)?;
        let contact = crate::io::obstacles::contact_for(scenario, &loaded.network)?;
        let folder_use = if control.resume {
            FolderUse::Resume
        } else {
            FolderUse::Write {
                force: control.force,
            }
        };
        let from_start = run_dir::guard(out_dir, scenario, &fingerprints.scenario, folder_use)?;
        std::fs::create_dir_all(out_dir).map_err(output_error(out_dir))?;
        run_dir::write_resolved(out_dir, scenario).map_err(output_error(out_dir))?;
        let tolerance = match scenario.method() {
            Method::Static => static_settings(&loaded.network, scenario.newton()).tolerance,
            _ => scenario.integrator.tolerance,
        };
        let mut summary = Summary::start(scenario, &loaded.network, tolerance);
        summary.scenario_hash = fingerprints.scenario;
        summary.network_hash = fingerprints.network;
        summary.warnings = loaded.warnings.iter().map(ToString::to_string).collect();
        summary.contact = contact
            .as_ref()
            .map(|c| ContactSummary::of(c, &State::at_rest(&loaded.network)));
        Ok(Self {
            scenario,
            out_dir,
            network: loaded.network,
            schedule,
            summary,
            contact,
            resume: control.resume && !from_start,
        })
    }

    /// `static`: the equilibrium from the initial positions, into `summary.json`.
    fn solve_static(self) -> Result<ScenarioRun, RunnerError> {
        let Self {
            scenario,
            out_dir,
            mut network,
            mut schedule,
            mut summary,
            mut contact,
            resume: _,
        } = self;
        let start = Instant::now();
        crate::interrupt::enter(crate::interrupt::Phase::Static);
        let _stuck = {
            let mut stopped = summary.clone();
            stopped.status = RunStatus::Interrupted;
            stopped.error = Some(
                Failure::Static {
                    error: EquilibriumError::Newton(crate::solve::NewtonError::Interrupted),
                    likely_cause: None,
                }
                .to_string(),
            );
            stopped.final_state = FinalState::at_rest(&network);
            last_resort_summary(
                out_dir,
                stopped,
                "a static solve starts again: run it again",
            )
        };
        let result = static_equilibrium(scenario, &mut network, &mut schedule, contact.as_mut());
        if schedule.breaks() {
            summary.broken = Some(schedule.broken().to_vec());
        }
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
                if !network.loading().is_empty() {
                    summary.reactions =
                        Some(ReactionsSummary::of(&network, When::End, &eq.positions));
                }
                summary.equilibrium = Some(EquilibriumSummary {
                    residual_norm: eq.residual_norm,
                    iterations: eq.iterations,
                    potential_energy: eq.potential_energy,
                    positions: FinalState::from_state(&state, network.dim()).positions,
                });
                None
            }
            Err(error) => {
                let likely_cause =
                    static_failure_cause(&error, scenario, &network, &schedule, contact.as_ref());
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
        schedule.restore_loaded(&mut network);
        finish(network, summary, Vec::new(), error, out_dir)
    }

    /// A time integration: writers opened (or resumed), the time loop, the summary.
    fn integrate(self, control: &RunControl<'_>) -> Result<ScenarioRun, RunnerError> {
        let Self {
            scenario,
            out_dir,
            mut network,
            mut schedule,
            mut summary,
            contact,
            resume,
        } = self;
        let grid = scenario.time_grid()?;
        let stop = || {
            crate::interrupt::requested()
                || control
                    .interrupt
                    .is_some_and(|flag| flag.load(std::sync::atomic::Ordering::Relaxed))
        };
        // Each phase's last resort is set before the one before it goes: at no moment
        // can the watchdog end the run without its summary.
        let (integrator, reference, _before_steps) = {
            let mut stopped = summary.clone();
            stopped.status = RunStatus::Interrupted;
            stopped.error = Some(format!(
                "interrupted while {} (before the first step)",
                crate::interrupt::Phase::Reference.doing()
            ));
            stopped.dt = grid.dt();
            stopped.t_end = grid.end();
            stopped.steps_planned = grid.steps();
            stopped.final_state = FinalState::at_rest(&network);
            let stuck = match resume {
                // The folder's summary is the earlier process's, which the next resume
                // needs as it is (its counts, its state): a stop before this process's
                // first step leaves it (hostile trial 8: it was overwritten with 0 steps
                // and 0 frames, no `resumed_from`, though the folder held 8 frames).
                true => {
                    let out = out_dir.to_path_buf();
                    crate::interrupt::on_stuck(move || {
                        format!(
                            "{}/summary.json is the earlier run's, as it was; {}",
                            out.display(),
                            continue_with(&out)
                        )
                    })
                }
                false => last_resort_summary(out_dir, stopped, &continue_with(out_dir)),
            };
            // The reference equilibrium needs nothing of the integrator nor of the steps
            // until the first energy check ([`simulate::ENERGY_CHECK_INTERVAL`] steps in,
            // or the last step): on a thread of its own, on a copy of the network, it is
            // found beside the integrator's set-up (its Hessian pattern and symbolic
            // factorisation) and the first steps. The 40 × 40 sheet's run waited 4 ms for
            // it before its first step. It computes what it did alone: the same results.
            let reference = ReferenceBeside::start(scenario, &network, &schedule, contact.as_ref());
            let integrator = integrator_with_contact(
                scenario.method(),
                &network,
                &scenario.integrator_settings(),
                contact.clone(),
            );
            if network.free_dofs().len() > BESIDE_MAX_FREE_DOFS {
                // (A stop in the wait: the time loop stops before its first step.)
                let _ = reference.wait(&stop);
            }
            (integrator, reference, stuck)
        };
        let mut integrator = integrator?;
        let writers = Writers::open(
            scenario,
            &mut network,
            &mut schedule,
            out_dir,
            &grid,
            resume.then_some(integrator.carries_history()),
            contact.as_ref(),
        )?;
        if writers.resumed_from.is_some()
            && (!schedule.broken().is_empty() || schedule.actuation().is_some())
        {
            // Resumed: the integrator was set up from the network as loaded, and the
            // springs broken before the resume point and the actuated rest lengths at it
            // are in `network` only now (an explicit method refreshes only the actuated
            // springs, and only when their rest lengths move; hostile trials 4 D1, 5 N1).
            integrator.springs_changed(&network);
        }
        let options = RunOptions {
            every: scenario.output.every,
            max_halvings: scenario.integrator.max_halvings,
            energy_ceiling: None,
            ceiling_later: Some(&reference),
            interrupt: control.interrupt,
            progress: control.progress,
            start_step: writers.start_step,
        };
        // The counts of the steps before the resume point, where the earlier summary
        // counts exactly those (it stopped there, or completed): added to this process's.
        let earlier = writers.resumed_from.as_ref().and_then(|from| {
            Summary::read(out_dir)
                .ok()
                .filter(|earlier| earlier.steps == from.step)
        });
        summary.resumed_from.clone_from(&writers.resumed_from);
        // Asked to resume, with no step past t = 0 saved: it ran from the start.
        let restarted = control.resume && writers.resumed_from.is_none();
        summary.status = RunStatus::Running;
        summary.dt = grid.dt();
        summary.t_end = grid.end();
        summary.steps_planned = grid.steps();
        output::write_summary(out_dir, &summary).map_err(output_error(out_dir))?;
        let frames_before = writers.frames_before;
        crate::interrupt::enter(crate::interrupt::Phase::Stepping);
        let (start, sinks) = writers.into_sinks();
        let shared = SharedSinks::new(sinks, &start, options.start_step);
        let stepping = shared.last_resort(
            scenario,
            out_dir,
            &summary,
            frames_before,
            network.dim(),
            &reference,
        );
        let outcome = simulate::run_scheduled(
            &mut network,
            &mut schedule,
            integrator.as_mut(),
            start,
            &grid,
            &options,
            &mut shared.clone(),
        );
        // A run shorter than the reference's search waits for it here, unless stopped.
        let reference = reference.wait_or_cut_short(&stop);
        crate::interrupt::enter(crate::interrupt::Phase::Writing);
        summary.record(
            &outcome,
            frames_before,
            network.dim(),
            scenario.integrator.max_halvings,
        );
        if let Some(earlier) = &earlier {
            summary.count_earlier(earlier);
            if let Some(from) = summary.resumed_from.as_mut() {
                from.counts_whole_run = true;
            }
        }
        if schedule.breaks() {
            summary.broken = Some(schedule.broken().to_vec());
        }
        if !network.loading().is_empty() {
            let last = &outcome.final_state;
            summary.reactions = Some(ReactionsSummary::of(
                &network,
                When::At(last.time),
                &last.positions,
            ));
        }
        summary.contact = contact
            .as_ref()
            .map(|c| ContactSummary::of(c, &outcome.final_state));
        // The reference of a driven run is the network's as it is at the end.
        let driven = EnergyReference::is_driven(&network, &schedule);
        let (files, energies, kept, _closed) = crate::interrupt::critical(|| {
            let sinks = shared.take().map_err(output_error(out_dir))?;
            let (files, energies, kept) = Writers::close(sinks, scenario, out_dir)?;
            // The results are on disk: from here a stop (a process stuck in the checks
            // below, or a second signal) writes the summary as it stands. A driven run's
            // figures are measured against the end's equilibrium, still to be found: a
            // stop before it leaves none, and `--resume` finds it (hostile trial 9 N1:
            // the start's was recorded, in a summary "completed" with no advice).
            let mut so_far = summary.clone();
            let end_to_find = driven && reference.equilibrium.is_some();
            if let Some(history) = &energies {
                let equilibrium = match end_to_find {
                    true => Some(Err(format!(
                        "{} before the end's equilibrium was found",
                        crate::interrupt::Interrupted
                    ))),
                    false => reference.equilibrium.clone(),
                };
                so_far.record_energy(
                    history,
                    reference.start_energy,
                    equilibrium,
                    reference.at_end,
                );
            }
            let advice = match so_far.status {
                RunStatus::Interrupted => continue_with(out_dir),
                _ if end_to_find && energies.is_some() => format!(
                    "the energy figures were not made: `springnet run --resume {}` makes them",
                    out_dir.display()
                ),
                _ => String::new(),
            };
            let closed = last_resort_summary(out_dir, so_far, &advice);
            drop(stepping);
            Ok::<_, RunnerError>((files, energies, kept, closed))
        })?;
        let reference = {
            // (A solve, for a driven run or a retry: a stop meanwhile names it.)
            let _solving = crate::interrupt::enter_for_now(crate::interrupt::Phase::Reference);
            reference.settle(&network, scenario, &outcome, driven)
        };
        // The network as it was at t = 0: the stability check sees that one (the caller,
        // the network as loaded).
        schedule.rewind(&mut network);
        if scenario.method().is_explicit() && !crate::interrupt::requested() {
            summary.stability_limit = analysis::bounded_spectrum::explicit_check(
                &network,
                network.initial_positions(),
                grid.dt(),
            );
        }
        if let Some(history) = energies {
            summary.record_energy(
                &history,
                reference.start_energy,
                reference.equilibrium,
                reference.at_end,
            );
        }
        schedule.restore_loaded(&mut network);
        let mut run = finish(
            network,
            summary,
            files,
            outcome.error.map(Failure::from),
            out_dir,
        )?;
        run.frames = kept;
        run.from_start = restarted;
        Ok(run)
    }
}

/// The likely cause of `error`, a failure of [`static_equilibrium`] on `network` with
/// the springs `schedule` broke, against the obstacles of `contact`: `None` where the
/// solve was interrupted or never set up. The CLI's summary and the Python package's
/// `equilibrium` both give this one.
pub fn static_failure_cause(
    error: &EquilibriumError,
    scenario: &Scenario,
    network: &Network,
    schedule: &SpringSchedule,
    contact: Option<&Contact>,
) -> Option<String> {
    match error {
        EquilibriumError::Newton(crate::solve::NewtonError::Interrupted) => None,
        EquilibriumError::Newton(newton) => Some(static_cause(
            newton,
            network,
            contact.map_or(&[][..], |c| c.obstacles()),
            schedule.broken().len(),
            scenario.break_strain,
        )),
        EquilibriumError::Setup(_) => None,
    }
}

/// Why a static solve failed: with springs broken at an equilibrium, the parts they tore
/// off (held by nothing, so no equilibrium exists) or the network they left; else
/// [`likely_static_cause`](crate::solve::newton::likely_static_cause).
fn static_cause(
    error: &crate::solve::NewtonError,
    network: &Network,
    obstacles: &[crate::physics::contact::Obstacle],
    broken: usize,
    break_strain: Option<f64>,
) -> String {
    let (Some(break_strain), true) = (break_strain, broken > 0) else {
        return crate::solve::newton::likely_static_cause(error, network, obstacles);
    };
    let springs = crate::plural::count(broken, "spring");
    let torn = crate::physics::fracture::torn_off_nodes(network);
    match torn.len() {
        0 => format!(
            "{springs} broke past break_strain = {break_strain:?} at the equilibrium of the \
             springs before {}; in the network they left, {}",
            if broken == 1 { "it" } else { "them" },
            crate::solve::newton::likely_static_cause(error, network, obstacles)
        ),
        n => {
            let shown: Vec<String> = torn.iter().take(8).map(ToString::to_string).collect();
            let more = if n > 8 { ", …" } else { "" };
            format!(
                "{springs} broke past break_strain = {break_strain:?} at the equilibrium, and \
                 that tore {} ({}{more}) off every support: a torn network has no static \
                 equilibrium; raise break_strain, or watch it tear with a time method (e.g. \
                 --method implicit-euler)",
                crate::plural::count(n, "node"),
                shown.join(", ")
            )
        }
    }
}

/// `a`, `a and b`, `a, b and c`; `nothing` for none.
fn list(items: &[String]) -> String {
    match items {
        [] => "nothing".into(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// The static equilibrium of `scenario`'s loaded `network` as `springnet run --method
/// static` finds it (`static_with_breaks`), against the obstacles of `contact` without
/// friction (a static solve has no step to lag it over: the barrier alone). The springs
/// that break are in `schedule`. Shared with the Python package's `equilibrium`.
pub fn static_equilibrium(
    scenario: &Scenario,
    network: &mut Network,
    schedule: &mut SpringSchedule,
    contact: Option<&mut Contact>,
) -> Result<Equilibrium, EquilibriumError> {
    let contact = contact.map(|contact| {
        contact.set_friction(false);
        &*contact as &dyn PotentialTerm
    });
    static_with_breaks(scenario, network, schedule, contact.as_slice())
}

/// Most rounds of breaking and solving again in a static solve with `break_strain`.
pub const MAX_STATIC_BREAK_ROUNDS: usize = 100;

/// The static equilibrium from the initial positions. With `break_strain`, the springs
/// strained past it there break (at `t = 0`) and the equilibrium is found again from
/// there, until none breaks, or for [`MAX_STATIC_BREAK_ROUNDS`] rounds.
fn static_with_breaks(
    scenario: &Scenario,
    network: &mut Network,
    schedule: &mut SpringSchedule,
    terms: &[&dyn PotentialTerm],
) -> Result<Equilibrium, EquilibriumError> {
    let settings = static_settings(network, scenario.newton());
    // The full load, and each motion at its end (a table's last row).
    let loading = network.loading();
    let mut from = network.initial_positions().to_vec();
    let _ = loading.prescribe(
        network.dim(),
        When::End,
        network.initial_positions(),
        &mut from,
        None,
    );
    let load = loading.has_loads().then(|| {
        let mut load = vec![0.0; network.dof_count()];
        loading.load_into(network.dim(), When::End, &mut load);
        load
    });
    let load = load.as_deref();
    let mut equilibrium = analysis::equilibrium_with(network, settings, &from, load, terms)?;
    for _ in 0..MAX_STATIC_BREAK_ROUNDS {
        let (broke, _) = schedule.break_overstrained(network, 0.0, &equilibrium.positions);
        if broke == 0 {
            break;
        }
        equilibrium =
            analysis::equilibrium_with(network, settings, &equilibrium.positions, load, terms)?;
    }
    Ok(equilibrium)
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
///
/// A *driven* run (loads, moving supports, actuators, or springs that broke) ends in
/// another network than it started with: its reference is the equilibrium of the network
/// as it is at the end (the loads and supports at the last time, the rest lengths then,
/// the broken springs broken), reached from the last state ([`Self::settle`]). Its
/// [`Equilibrium::potential_energy`] is then `E(x_eq) − f·(x_eq − x_end)`: the energy the
/// network would hold at rest there, credited with the work the end's loads `f` would do
/// on the way from the last state to it, so that the energy left above it,
/// `E_end − E_ref`, is what the method could still lose (≥ 0 at a minimum).
#[derive(Clone)]
pub(crate) struct EnergyReference {
    pub(crate) start_energy: f64,
    /// Declare divergence above this total energy (J).
    pub(crate) ceiling: f64,
    /// `None` when `[output] energy = false`.
    pub(crate) equilibrium: Option<Result<Equilibrium, String>>,
    /// Whether `equilibrium` is the end's (a driven run, after [`Self::settle`]).
    pub(crate) at_end: bool,
    /// The obstacles' terms the equilibrium rests against, if any.
    contact: Option<Contact>,
}

impl EnergyReference {
    pub(crate) fn before_run(
        scenario: &Scenario,
        network: &Network,
        schedule: &SpringSchedule,
        contact: Option<&Contact>,
    ) -> Self {
        crate::interrupt::enter(crate::interrupt::Phase::Reference);
        let actuation = schedule.actuation().map(|a| a.energy_scale(network));
        Self::of(
            scenario.newton(),
            scenario.output.energy,
            network,
            actuation,
            contact,
        )
    }

    /// [`Self::before_run`] with the actuators' energy scale `actuation` given, and
    /// `newton`'s settings for the equilibrium (found only if `energy`).
    fn of(
        newton: NewtonSettings,
        energy: bool,
        network: &Network,
        actuation: Option<f64>,
        contact: Option<&Contact>,
    ) -> Self {
        let equilibrium = energy.then(|| {
            let start = network.initial_positions();
            reference::equilibrium_against(
                network,
                newton,
                start,
                None,
                reference::QUICK_ITERATIONS,
                contact,
            )
        });
        let initial = State::initial(network);
        let start = Energies::with_contact(network, &initial, contact);
        let start_energy = start.total() + start.contact;
        let available = match &equilibrium {
            Some(Ok(eq)) => Some(start_energy - eq.potential_energy),
            _ => None,
        };
        let mut scale = available
            .filter(|a| *a > 0.0)
            .unwrap_or_else(|| analysis::energy_scale_with(network, &initial, &start));
        // Actuators may drive a network that starts with no energy at all.
        if let Some(actuation) = actuation {
            scale += actuation;
        }
        Self {
            start_energy,
            ceiling: start_energy + DIVERGENCE_FACTOR * scale,
            equilibrium,
            at_end: false,
            contact: contact.cloned(),
        }
    }

    /// Whether a run of `network` with `schedule` (after it) is driven: loads, moving
    /// supports, actuators, or springs that broke.
    pub(crate) fn is_driven(network: &Network, schedule: &SpringSchedule) -> bool {
        let loading = network.loading();
        loading.has_loads()
            || loading.has_moving()
            || schedule.is_actuated()
            || !schedule.broken().is_empty()
    }

    /// After the run, with `network` as it is at its end: a driven run
    /// ([`Self::is_driven`]) takes the end's equilibrium as its reference; another retries
    /// a failed equilibrium from the last state.
    pub(crate) fn settle(
        mut self,
        network: &Network,
        scenario: &Scenario,
        outcome: &RunOutcome,
        driven: bool,
    ) -> Self {
        if crate::interrupt::requested() {
            return self;
        }
        if driven && self.equilibrium.is_some() {
            self.equilibrium = Some(end_equilibrium(
                network,
                scenario,
                &outcome.final_state,
                self.contact.as_ref(),
            ));
            self.at_end = true;
        } else if let Some(Err(first_try)) = self
            .equilibrium
            .as_ref()
            .filter(|eq| !matches!(eq, Err(why) if why == reference::ONLY_FRICTION_HOLDS))
        {
            let last = &outcome.final_state.positions;
            let from_end = reference::equilibrium_against(
                network,
                scenario.newton(),
                last,
                None,
                reference::RETRY_ITERATIONS,
                self.contact.as_ref(),
            );
            self.equilibrium = Some(from_end.map_err(|e| {
                format!("from the initial positions: {first_try}; from the last state: {e}")
            }));
        }
        let rough = self
            .contact
            .as_ref()
            .is_some_and(|c| c.obstacles().iter().any(|o| o.friction > 0.0));
        if let (Some(Err(why)), true) = (&mut self.equilibrium, rough) {
            if why == reference::ONLY_FRICTION_HOLDS {
                return self;
            }
            why.push_str(&format!("; {}", reference::WITHOUT_FRICTION));
        }
        self
    }
}

/// A run's [`EnergyReference`], found on a thread of its own, on a copy of the network,
/// beside the integrator's set-up and the first steps ([`RunSetup::integrate`]); the run
/// asks for it before the step of its first energy check ([`simulate::LaterCeiling`])
/// and after its last step ([`Self::wait`]). A wait gives way to a stop (SIGINT,
/// SIGTERM, the caller's flag): the run then stops as between two steps. Without energy
/// figures it is at hand at once (its ceiling needs no equilibrium).
///
/// Beside the steps, the reference's working set adds to the run's: only networks of at
/// most [`BESIDE_MAX_FREE_DOFS`] free DOFs search for it so (a 300 × 300 sheet's
/// implicit run peaked at 420 MB instead of 281 MB: hostile trial 8); a larger one waits
/// for it after the integrator's set-up, before its first step, as before.
struct ReferenceBeside(std::sync::Arc<BesideSlot>);

/// The most free DOFs of a network whose reference is searched for beside the steps.
const BESIDE_MAX_FREE_DOFS: usize = 20_000;

struct BesideSlot {
    /// Set by the thread when it is done.
    found: std::sync::OnceLock<EnergyReference>,
    /// The search beside the run ([`crate::beside`]), until it is waited for.
    thread: std::sync::Mutex<Option<crate::beside::Handle>>,
    /// The start's energy (J), and whether an equilibrium is searched for: what a
    /// reference cut short by a stop still has.
    start_energy: f64,
    energy: bool,
    contact: Option<Contact>,
}

impl ReferenceBeside {
    /// Starts the search for the reference of a run of `network` (as loaded, at t = 0).
    fn start(
        scenario: &Scenario,
        network: &Network,
        schedule: &SpringSchedule,
        contact: Option<&Contact>,
    ) -> Self {
        crate::interrupt::enter(crate::interrupt::Phase::Reference);
        let actuation = schedule.actuation().map(|a| a.energy_scale(network));
        let (newton, energy) = (scenario.newton(), scenario.output.energy);
        let slot = |start_energy| BesideSlot {
            found: std::sync::OnceLock::new(),
            thread: std::sync::Mutex::new(None),
            start_energy,
            energy,
            contact: contact.cloned(),
        };
        if !energy {
            // At hand: no equilibrium to find.
            let found = EnergyReference::of(newton, energy, network, actuation, contact);
            let here = slot(found.start_energy);
            let _ = here.found.set(found);
            return Self(std::sync::Arc::new(here));
        }
        let start = Energies::with_contact(network, &State::initial(network), contact);
        let slot = std::sync::Arc::new(slot(start.total() + start.contact));
        let (network, contact, beside) = (network.clone(), contact.cloned(), slot.clone());
        let search = crate::beside::spawn(move || {
            let found = EnergyReference::of(newton, true, &network, actuation, contact.as_ref());
            let _ = beside.found.set(found);
        });
        *slot.lock_thread() = Some(search);
        Self(slot)
    }

    /// The reference, if it is found already (never waits: for the watchdog).
    fn found(&self) -> Option<&EnergyReference> {
        self.0.found.get()
    }

    /// The reference, waited for if need be (in the phase of the reference, so that a
    /// signal meanwhile names it), unless `stop()` turns true first: then `None`. Only
    /// the run's own thread calls this.
    fn wait(&self, stop: &dyn Fn() -> bool) -> Option<&EnergyReference> {
        if let Some(found) = self.found() {
            return Some(found);
        }
        if stop() {
            return None;
        }
        let mut searching = self.0.lock_thread();
        let _waiting = crate::interrupt::enter_for_now(crate::interrupt::Phase::Reference);
        if let Some(search) = searching.as_mut() {
            while !search.wait_for(std::time::Duration::from_millis(5)) {
                if stop() {
                    return None;
                }
            }
        }
        if let Some(search) = searching.take() {
            // Done: a panic in the search goes on here.
            search.join();
        }
        self.found()
    }

    /// [`Self::wait`], or where a stop came first, the reference as far as it goes
    /// without the equilibrium: no energy figures ("interrupted").
    fn wait_or_cut_short(&self, stop: &dyn Fn() -> bool) -> EnergyReference {
        if let Some(found) = self.wait(stop) {
            return found.clone();
        }
        let slot = &self.0;
        EnergyReference {
            start_energy: slot.start_energy,
            ceiling: f64::INFINITY,
            equilibrium: slot
                .energy
                .then(|| Err(crate::interrupt::Interrupted.to_string())),
            at_end: false,
            contact: slot.contact.clone(),
        }
    }
}

impl BesideSlot {
    fn lock_thread(&self) -> std::sync::MutexGuard<'_, Option<crate::beside::Handle>> {
        // Nothing is left half done under this lock.
        self.thread
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

impl std::fmt::Debug for ReferenceBeside {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReferenceBeside")
            .field("ceiling", &self.found().map(|r| r.ceiling))
            .finish()
    }
}

impl simulate::LaterCeiling for ReferenceBeside {
    fn ceiling(&self, stop: &dyn Fn() -> bool) -> Option<f64> {
        self.wait(stop).map(|r| r.ceiling)
    }
}

/// The reference of a driven run: the equilibrium of `network` as it is at the end of
/// the run, under the loads of the last time, reached from the last state `last` (whose
/// prescribed DOFs are at their last place), against the obstacles of `contact` (no
/// friction), its potential energy credited with the loads' work from `last` to it (see
/// [`EnergyReference`]).
fn end_equilibrium(
    network: &Network,
    scenario: &Scenario,
    last: &State,
    contact: Option<&Contact>,
) -> Result<Equilibrium, String> {
    let loading = network.loading();
    let load = loading.has_loads().then(|| {
        let mut load = vec![0.0; network.dof_count()];
        loading.load_into(network.dim(), When::At(last.time), &mut load);
        load
    });
    let mut equilibrium = reference::equilibrium_against(
        network,
        scenario.newton(),
        &last.positions,
        load.as_deref(),
        reference::QUICK_ITERATIONS,
        contact,
    )?;
    // Π(x_eq) = E(x_eq) − f·x_eq; the credited energy is E(x_eq) − f·(x_eq − x_end).
    if let Some(load) = &load {
        equilibrium.potential_energy += load
            .iter()
            .zip(&last.positions)
            .map(|(f, x)| f * x)
            .sum::<f64>();
    }
    Ok(equilibrium)
}

/// The frame, energy, VTK and broken-spring writers of a run, created or (with
/// `--resume`) reopened after the last complete frame.
struct Writers {
    start: State,
    start_step: usize,
    frames: FrameWriter,
    energies: Option<EnergyWriter>,
    work: Option<WorkWriter>,
    vtk: Option<VtkWriter>,
    broken: Option<BrokenWriter>,
    reactions: Option<ReactionWriter>,
    resumed_from: Option<ResumedFrom>,
    frames_before: usize,
    contacts: Option<ContactWriter>,
}

/// What [`Writers::close`] leaves: the files written, the energy history and the frames
/// kept in memory.
type Closed = (
    Vec<PathBuf>,
    Option<output::EnergyHistory>,
    Option<output::KeptFrames>,
);

/// The numbers of frames a run keeps in memory for its pictures (8 MB), at most
/// ([`FrameWriter::keep_rows`]); the drawing parses no more than this of a file either.
const KEPT_FRAME_VALUES: usize = 1 << 20;

/// What [`simulate::run`] writes into.
type Sinks = (
    (FrameWriter, (Option<EnergyWriter>, Option<WorkWriter>)),
    (
        (
            (Option<VtkWriter>, Option<BrokenWriter>),
            Option<ReactionWriter>,
        ),
        Option<ContactWriter>,
    ),
);

impl Writers {
    /// The writers; a resumed run (`resume` says whether its integrator carries history
    /// from step to step) also puts the springs (actuated rest lengths, breaks) back as
    /// they were at its last complete frame, or its last checkpoint.
    fn open(
        scenario: &Scenario,
        network: &mut Network,
        schedule: &mut SpringSchedule,
        out_dir: &Path,
        grid: &TimeGrid,
        resume: Option<bool>,
        contact: Option<&Contact>,
    ) -> Result<Self, RunnerError> {
        let resumed = match resume {
            Some(history) => {
                Self::resume(scenario, network, schedule, out_dir, grid, history, contact)?
            }
            None => None,
        };
        let mut writers = match resumed {
            Some(writers) => writers,
            None => Self::create(scenario, network, schedule, out_dir)?,
        };
        let out_error = output_error(out_dir);
        if scenario.output.vtk {
            writers.vtk = Some(
                match writers.start_step {
                    0 => VtkWriter::create(out_dir),
                    step => VtkWriter::resume(out_dir, step, |k| grid.time(k)),
                }
                .map_err(&out_error)?,
            );
        }
        if let Some(contact) = contact {
            writers.energies = writers
                .energies
                .take()
                .map(|e| e.with_contact(Some(contact.clone())));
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
        network: &Network,
        schedule: &SpringSchedule,
        out_dir: &Path,
    ) -> Result<Self, RunnerError> {
        let out_error = output_error(out_dir);
        let mut frames = FrameWriter::create(
            out_dir,
            network.dim(),
            network.node_count(),
            scenario.output.format,
            scenario.output.nodes.as_deref(),
        )
        .map_err(&out_error)?;
        if scenario.output.plots && scenario.output.format == OutputFormat::Csv {
            // The pictures drawn after the run take its frames from memory, while they are
            // few: the 40 × 40 sheet's drawing read and parsed trajectory.csv back before
            // its first snapshot, 0.7 ms of its 7.5.
            let nodes = (scenario.output.nodes.clone())
                .unwrap_or_else(|| (0..network.node_count()).collect());
            frames.keep_rows(KEPT_FRAME_VALUES, network.dim(), nodes);
        }
        let energies = match scenario.output.energy {
            true => Some(
                EnergyWriter::create(out_dir, EnergyColumns::of(scenario)).map_err(&out_error)?,
            ),
            false => None,
        };
        let work = match keeps_work(scenario, network, schedule) {
            true => Some(WorkWriter::create(out_dir).map_err(&out_error)?),
            false => None,
        };
        let broken = match scenario.break_strain {
            Some(_) => Some(BrokenWriter::create(out_dir).map_err(&out_error)?),
            None => None,
        };
        let reactions = match network.loading().is_empty() {
            true => None,
            false => Some(ReactionWriter::create(out_dir, network).map_err(&out_error)?),
        };
        Ok(Self {
            start: State::initial(network),
            start_step: 0,
            frames,
            energies,
            work,
            vtk: None,
            broken,
            reactions,
            resumed_from: None,
            frames_before: 0,
            contacts: None,
        })
    }

    /// Reopens the files of an interrupted run after their last complete frame, which
    /// must lie on this scenario's time grid; `None` when there is none to resume from.
    /// Where the integrator carries `history` from step to step, the files are cut back
    /// to the last checkpoint ([`simulate::is_checkpoint`]) instead: what follows is
    /// recomputed, bit for bit.
    fn resume(
        scenario: &Scenario,
        network: &mut Network,
        schedule: &mut SpringSchedule,
        out_dir: &Path,
        grid: &TimeGrid,
        history: bool,
        contact: Option<&Contact>,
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
        if std::fs::symlink_metadata(out_dir.join(TRAJECTORY_FILE)).is_err() {
            // Stopped before its first frame was written (in the reference solve): it
            // starts from the beginning.
            return Ok(None);
        }
        let columns = EnergyColumns::of(scenario);
        let energy = scenario.output.energy.then_some(columns);
        let contacts = contact.map(ContactColumns::of).unwrap_or_default();
        let work = keeps_work(scenario, network, schedule);
        let Some(mut point) =
            resume::prepare_at_most(out_dir, network, energy, contacts, work, usize::MAX)?
        else {
            return Ok(None);
        };
        let every = scenario.output.every;
        let last = (point.state.time / grid.dt()).round();
        if history && last >= 0.0 && last <= grid.steps() as f64 {
            let checkpoint = simulate::last_checkpoint(last as usize, every);
            let rows = checkpoint / every + 1;
            if rows < point.frames {
                let earlier =
                    resume::prepare_at_most(out_dir, network, energy, contacts, work, rows)?;
                let cut = point.bytes_cut;
                point = earlier.ok_or_else(|| {
                    refuse("the checkpoint to resume from could not be read".into())
                })?;
                point.bytes_cut += cut;
            }
        }
        // κ only doubles from its initial value, up to its cap: a `kappa` outside that
        // range was not written by this run.
        if let Some(c) = contact.filter(|c| c.adapts() && point.state.barrier_stiffness > 0.0) {
            let (kappa, low, high) = (
                point.state.barrier_stiffness,
                c.parameters().stiffness,
                c.max_stiffness(),
            );
            if kappa < low || kappa > high {
                return Err(refuse(format!(
                    "contacts.csv: its last kept frame's kappa = {kappa:e} J/m² lies outside \
                     [{low:e}, {high:e}], the barrier stiffness this scenario starts at and \
                     the most its adaptation reaches: these files were not written by this \
                     scenario"
                )));
            }
        }
        // The work done so far drives the divergence check: it must be a number.
        let s = &point.state;
        let work_done = [
            ("external", s.load_work),
            ("supports", s.support_work),
            ("actuation", s.actuation),
            ("dissipated", s.dissipated),
            ("fracture", s.fracture),
            ("friction", s.friction),
            ("stiffening", s.stiffening),
        ];
        if let Some((column, bad)) = work_done.iter().find(|(_, w)| !w.is_finite()) {
            return Err(refuse(format!(
                "its last kept frame's `{column}` (work.csv or energy.csv) is {bad} J: the \
                 work done so far must be a finite number, so these files were not written \
                 by this scenario (or were edited)"
            )));
        }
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
        if step == 0.0 {
            // Only the initial frame is on disk (stopped before the first step, or cut back
            // to the first checkpoint): a fresh start writes the same bytes, and a resumed
            // one would keep t = 0 twice.
            return Ok(None);
        }
        let mut bytes_cut = point.bytes_cut;
        let (breaks, broken) = match scenario.break_strain {
            Some(_) => {
                let springs = network.springs().len();
                let (breaks, cut) = read_broken(out_dir, time, springs)?;
                bytes_cut += cut;
                let writer = BrokenWriter::append(out_dir, breaks.len());
                (breaks, Some(writer.map_err(output_error(out_dir))?))
            }
            None => (Vec::new(), None),
        };
        schedule.resume(network, time, &point.state.positions, breaks);
        let out_error = output_error(out_dir);
        let energies = match &point.energy {
            Some(history) => {
                Some(EnergyWriter::append(out_dir, columns, history).map_err(&out_error)?)
            }
            None => None,
        };
        let work = match work {
            true => Some(WorkWriter::append(out_dir).map_err(&out_error)?),
            false => None,
        };
        let reactions = match network.loading().is_empty() {
            true => None,
            false => Some(ReactionWriter::append(out_dir, network).map_err(&out_error)?),
        };
        Ok(Some(Self {
            start: point.state,
            start_step: step as usize,
            frames: FrameWriter::append(out_dir).map_err(&out_error)?,
            energies,
            work,
            vtk: None,
            broken,
            reactions,
            resumed_from: Some(ResumedFrom {
                step: step as usize,
                t: time,
                frames_kept: point.frames,
                bytes_cut,
                counts_whole_run: false,
            }),
            frames_before: point.frames,
            contacts: None,
        }))
    }

    fn into_sinks(self) -> (State, Sinks) {
        (
            self.start,
            (
                (self.frames, (self.energies, self.work)),
                (((self.vtk, self.broken), self.reactions), self.contacts),
            ),
        )
    }

    /// Flushes the writers; the files written (`summary.json` comes last, later) and the
    /// energy history.
    fn close(sinks: Sinks, scenario: &Scenario, out_dir: &Path) -> Result<Closed, RunnerError> {
        let mut sinks = sinks;
        Self::flush(&mut sinks).map_err(output_error(out_dir))?;
        let ((mut frames, (energies, work)), (((vtk, broken), reactions), contacts)) = sinks;
        let kept = frames.take_kept();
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
        if work.is_some() {
            files.push(out_dir.join(WORK_FILE));
        }
        if broken.is_some() {
            files.push(out_dir.join(BROKEN_FILE));
        }
        if reactions.is_some() {
            files.push(out_dir.join(REACTIONS_FILE));
        }
        Ok((files, history, kept))
    }

    /// Puts every frame handed to the writers into their files (and the VTK frames into
    /// `run.pvd`): the files on disk then end at the last kept frame.
    fn flush(sinks: &mut Sinks) -> std::io::Result<()> {
        let ((frames, (energies, work)), (((vtk, _broken), reactions), contacts)) = sinks;
        if let Some(vtk) = vtk {
            vtk.write_collection()?;
        }
        frames.flush()?;
        if let Some(e) = energies.as_mut() {
            e.flush()?;
        }
        if let Some(w) = work.as_mut() {
            w.flush()?;
        }
        if let Some(c) = contacts.as_mut() {
            c.flush()?;
        }
        if let Some(r) = reactions.as_mut() {
            r.flush()?;
        }
        Ok(())
    }
}

/// Whether a run keeps `work.csv`: it does work (loads, moving supports, actuators) and
/// keeps no `energy.csv`, which would hold that work. The work so far is part of the
/// state a resumed run needs (the divergence check counts it).
fn keeps_work(scenario: &Scenario, network: &Network, schedule: &SpringSchedule) -> bool {
    let loading = network.loading();
    !scenario.output.energy
        && (loading.has_loads() || loading.has_moving() || schedule.is_actuated())
}

/// "continue with: springnet run --resume OUT".
fn continue_with(out_dir: &Path) -> String {
    format!(
        "continue with: springnet run --resume {}",
        out_dir.display()
    )
}

/// The watchdog's last resort while `summary` is what a stop now should leave: writes
/// it ([`crate::interrupt::on_stuck`]); `advice` ends the message.
fn last_resort_summary(
    out_dir: &Path,
    summary: Summary,
    advice: &str,
) -> crate::interrupt::LastResortGuard {
    let (out_dir, advice) = (out_dir.to_path_buf(), advice.to_string());
    crate::interrupt::on_stuck(move || match output::write_summary(&out_dir, &summary) {
        Ok(_) => format!(
            "{}/summary.json has \"status\": \"{}\"; {advice}",
            out_dir.display(),
            summary.status
        ),
        Err(e) => format!("cannot write {}/summary.json: {e}", out_dir.display()),
    })
}

/// The run's writers behind a lock, so that the watchdog can flush them while the time
/// loop is stuck in a step ([`crate::interrupt`]), with the last frame they were given.
#[derive(Clone)]
struct SharedSinks(std::sync::Arc<std::sync::Mutex<Kept>>);

struct Kept {
    sinks: Option<Sinks>,
    /// The last kept frame's step, state and the loop's counts up to it.
    step: usize,
    state: State,
    counts: simulate::Counts,
    /// Frames kept by this process.
    frames: usize,
}

impl SharedSinks {
    fn new(sinks: Sinks, start: &State, start_step: usize) -> Self {
        Self(std::sync::Arc::new(std::sync::Mutex::new(Kept {
            sinks: Some(sinks),
            step: start_step,
            state: start.clone(),
            counts: simulate::Counts::default(),
            frames: 0,
        })))
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Kept> {
        // Every change is whole before the lock is let go: a poisoned lock is sound.
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The writers, for closing; after this no frame can be kept.
    fn take(&self) -> std::io::Result<Sinks> {
        self.lock()
            .sinks
            .take()
            .ok_or_else(|| std::io::Error::other("the results were closed already"))
    }

    /// The last resort of the time loop: flush the writers and write the summary of a
    /// run interrupted at the last kept frame, so `--resume` continues from the files.
    fn last_resort(
        &self,
        scenario: &Scenario,
        out_dir: &Path,
        summary: &Summary,
        frames_before: usize,
        dim: usize,
        reference: &ReferenceBeside,
    ) -> crate::interrupt::LastResortGuard {
        let shared = self.clone();
        let (out_dir, mut summary) = (out_dir.to_path_buf(), summary.clone());
        let max_halvings = scenario.integrator.max_halvings;
        let reference = ReferenceBeside(reference.0.clone());
        let started = Instant::now();
        crate::interrupt::on_stuck(move || {
            let mut kept = shared.lock();
            let Kept {
                sinks,
                step,
                state,
                counts,
                frames,
            } = &mut *kept;
            let Some(sinks) = sinks.as_mut() else {
                return "the results were already closed".into();
            };
            if let Err(e) = Writers::flush(sinks) {
                return format!("cannot write the results to {}: {e}", out_dir.display());
            }
            let outcome = RunOutcome {
                steps_completed: *step,
                steps_halved: counts.steps_halved,
                smallest_dt: counts.smallest_dt,
                frames_written: *frames,
                newton_iterations_total: counts.newton_iterations_total,
                newton_iterations_max: counts.newton_iterations_max,
                wall_seconds: started.elapsed().as_secs_f64(),
                final_state: state.clone(),
                error: Some(RunError::Interrupted {
                    step: *step,
                    time: state.time,
                }),
            };
            summary.record(&outcome, frames_before, dim, max_halvings);
            // Between steps, waiting for the reference (its phase), or inside a step.
            let waiting = crate::interrupt::phase() == Some(crate::interrupt::Phase::Reference);
            let doing = match waiting {
                true => "while waiting for the reference equilibrium".to_string(),
                false => format!("inside step {}", *step + 1),
            };
            summary.error = Some(format!(
                "interrupted {doing} (the watchdog ended the process): the frames up to step \
                 {step} (t = {} s) are on disk, and the counts are those up to it",
                outcome.final_state.time
            ));
            let (_, (energies, _)) = &sinks.0;
            // (Not yet found: the summary has no energy figures.)
            if let (Some(energies), Some(reference)) = (energies, reference.found()) {
                summary.record_energy(
                    &energies.history(),
                    reference.start_energy,
                    reference.equilibrium.clone(),
                    reference.at_end,
                );
            }
            match output::write_summary(&out_dir, &summary) {
                Ok(_) => format!(
                    "the frames up to t = {} s are in {} (summary.json has \"status\": \
                     \"interrupted\"); {}",
                    outcome.final_state.time,
                    out_dir.display(),
                    continue_with(&out_dir)
                ),
                Err(e) => format!("cannot write {}/summary.json: {e}", out_dir.display()),
            }
        })
    }
}

impl simulate::FrameSink for SharedSinks {
    fn frame(&mut self, frame: &simulate::Frame<'_>) -> std::io::Result<()> {
        let mut kept = self.lock();
        let Kept {
            sinks,
            step,
            state,
            counts,
            frames,
        } = &mut *kept;
        match sinks.as_mut() {
            Some(sinks) => sinks.frame(frame)?,
            None => return Err(std::io::Error::other("the results are closed")),
        }
        *step = frame.step;
        *counts = frame.counts;
        *frames += 1;
        // Into the buffers kept (no allocation per frame).
        state.time = frame.state.time;
        state.positions.clone_from(&frame.state.positions);
        state.velocities.clone_from(&frame.state.velocities);
        state.dissipated = frame.state.dissipated;
        state.load_work = frame.state.load_work;
        state.support_work = frame.state.support_work;
        state.actuation = frame.state.actuation;
        state.fracture = frame.state.fracture;
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.lock().sinks.as_mut() {
            Some(sinks) => Writers::flush(sinks),
            None => Ok(()),
        }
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
        frames: None,
        from_start: false,
    })
}

/// The report `springnet run` prints: what ran, how it went, what it wrote.
impl std::fmt::Display for ScenarioRun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.summary;
        writeln!(
            f,
            "springnet: {} ({}D, {}, {}, {}), {}",
            s.name,
            s.dim,
            count(s.nodes, "node"),
            count(s.springs, "spring"),
            count(s.free_dofs, "free DOF"),
            s.method
        )?;
        let is_static = s.method == Method::Static;
        match &s.equilibrium {
            Some(eq) => writeln!(
                f,
                "  static equilibrium: residual {:.3e} N after {}, potential energy {:.6} J, \
                 {:.3} s",
                eq.residual_norm,
                count(eq.iterations, "Newton iteration"),
                eq.potential_energy,
                s.wall_seconds
            )?,
            None if is_static => {}
            None => writeln!(
                f,
                "  {} of {} of dt = {} s to t = {} s, {} (max {} per step), {:.3} s",
                s.steps,
                count(s.steps_planned, "step"),
                s.dt,
                // To 12 digits: "t = 26.24 s", not the 26.240000000000002 of 2624 steps of
                // 0.01 (newcomer trial 5); summary.json has the exact time.
                crate::plot::format_time(s.final_state.t),
                count(s.newton_iterations.total, "Newton iteration"),
                s.newton_iterations.max,
                s.wall_seconds
            )?,
        }
        if let Some(h) = s.halving.as_ref().filter(|h| h.steps_halved > 0) {
            writeln!(
                f,
                "  {} converged only as halved sub-steps (shortest {} s)",
                count(h.steps_halved, "step"),
                h.smallest_dt.unwrap_or(f64::NAN)
            )?;
        }
        if self.from_start {
            // Hostile trial 27: such a resume looked like a fresh run, with no word of it.
            writeln!(
                f,
                "  resumed from the start: the folder held nothing past t = 0 that a run can \
                 continue from (no frame, or none at a checkpoint), so the run was made again \
                 from t = 0"
            )?;
        }
        if let Some(r) = &s.resumed_from {
            // "151 frames kept, 0 bytes cut: torn lines, and any frames past …" read as if
            // torn lines had been found (newcomer trial 7): what was cut is said only when
            // something was.
            let cut = match r.bytes_cut {
                0 => "nothing cut".to_string(),
                n => format!(
                    "{} cut: torn lines, and the frames past the last checkpoint, which are \
                     computed again",
                    count(n, "byte")
                ),
            };
            writeln!(
                f,
                "  resumed from step {} (t = {} s; {} kept, {cut})",
                r.step,
                // To 12 digits: 0.7, not the 0.7000000000000001 of 7 steps of 0.1 s.
                crate::plot::format_time(r.t),
                count(r.frames_kept, "frame"),
            )?;
            if r.step >= s.steps_planned {
                writeln!(
                    f,
                    "  the run was already complete: no step was left to take"
                )?;
            } else if !r.counts_whole_run {
                writeln!(
                    f,
                    "  its counts and time in summary.json are this process's, from step {} on \
                     (the earlier summary's do not end at that step)",
                    r.step
                )?;
            }
        }
        match (&s.stability_limit, s.method) {
            // The 2/ω_max limit is symplectic Euler's and Verlet's: forward Euler gains
            // energy at every Δt without damping (it was "stable for certain" here, then
            // diverged: newcomer trial 5).
            (Some(limit), Method::ForwardEuler) => writeln!(
                f,
                "  explicit stability limit at t = 0: none for forward-euler, which gains \
                 energy at every Δt without damping (symplectic-euler and verlet: Δt_crit = \
                 {:.6} s)",
                limit.dt_crit
            )?,
            (Some(limit), _) => writeln!(f, "  explicit stability limit at t = 0: {limit}")?,
            (None, _) => {}
        }
        let finite = |x: Option<f64>| x.filter(|x| x.is_finite());
        let shown = match (
            finite(s.energy_lost_fraction),
            finite(s.energy_drift),
            &s.energy,
        ) {
            (Some(lost), Some(drift), Some(e)) => {
                let above = match e.reference_at_end {
                    true => "above the equilibrium at the end",
                    false => "above equilibrium",
                };
                let available = e.available.unwrap_or(f64::NAN);
                let work = [e.external, e.supports, e.actuation]
                    .into_iter()
                    .flatten()
                    .map(f64::abs)
                    .fold(0.0, f64::max);
                // A quasi-static pull: the fraction is of a figure far below the work.
                let small = match available < 1e-3 * work {
                    true => format!(
                        " (small against the {} J of work done: a share of a small figure)",
                        joules(work)
                    ),
                    false => String::new(),
                };
                // "-0.00 %" for a loss of -1e-7 % read as a sign (newcomer trial 6), and a
                // run that gained energy (one that diverged: "lost -26508867.25 %",
                // newcomer trial 7) says it gained, in times the figure past 10×.
                let change = match format!("{:.2}", 100.0 * lost) {
                    zero if zero == "-0.00" => "lost 0.00 % of".to_string(),
                    _ if lost < -10.0 => format!("gained {:.3e} times", -lost),
                    shown => match shown.strip_prefix('-') {
                        Some(gained) => format!("gained {gained} % of"),
                        None => format!("lost {shown} % of"),
                    },
                };
                writeln!(
                    f,
                    "  energy: {change} the {} J available {above}{small}; drift \
                     {drift:+.3e}",
                    joules(available),
                )?;
                true
            }
            _ => false,
        };
        if let (Some(drift), Some(e)) = (finite(s.energy_drift), &s.energy) {
            let inputs: Vec<String> = [
                ("loads", e.external),
                ("moving supports", e.supports),
                ("actuators", e.actuation),
            ]
            .into_iter()
            .filter_map(|(what, work)| {
                work.filter(|w| *w != 0.0)
                    .map(|w| format!("{what} {} J", joules(w)))
            })
            .collect();
            let mut parts = Vec::new();
            if !inputs.is_empty() {
                parts.push(format!("work done by {}", list(&inputs)));
            }
            if let Some(j) = e.fracture.filter(|j| *j != 0.0) {
                parts.push(format!("broken springs took {} J", joules(j)));
            }
            if !shown && !parts.is_empty() {
                parts.push(format!("balance drift {drift:+.3e}"));
            }
            if !parts.is_empty() {
                writeln!(f, "  energy: {}", parts.join("; "))?;
            }
        }
        if let Some(reason) = s.energy.as_ref().and_then(|e| e.equilibrium_error.as_ref()) {
            // A driven run's drift is measured against the work done (shown above).
            let missing = match finite(s.energy_drift) {
                Some(_) => "no lost fraction",
                None => "no drift or lost fraction",
            };
            match reason == reference::ONLY_FRICTION_HOLDS {
                // Known before the run: the reason, short.
                true => writeln!(f, "  energy: {missing}: {reason}")?,
                false => writeln!(
                    f,
                    "  energy: {missing} (measured against a reference equilibrium; none \
                     was found): {reason}"
                )?,
            }
        }
        let files: Vec<String> = self.files.iter().map(|f| f.display().to_string()).collect();
        match is_static {
            true => writeln!(f, "  wrote {}", files.join(", ")),
            false => writeln!(
                f,
                "  wrote {} ({})",
                files.join(", "),
                count(s.frames, "frame")
            ),
        }
    }
}

/// An energy for the console: six decimals (`16.619413`), or three significant digits in
/// exponent form below a thousandth of a joule (`4.070e-6`), where six decimals would show
/// only zeros, and from 10⁹ J up, where they would show a long run of digits.
fn joules(value: f64) -> String {
    match value != 0.0 && (value.abs() < 1e-3 || value.abs() >= 1e9) {
        true => format!("{value:.3e}"),
        false => format!("{value:.6}"),
    }
}
