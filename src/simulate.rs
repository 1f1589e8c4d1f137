//! The time loop: steps an [`Integrator`] over a [`TimeGrid`] and hands the kept frames
//! to a [`FrameSink`]. A failing step ends the run cleanly: every frame before it has
//! been handed over, the last completed state too, and the outcome says what failed.
//!
//! The loop also watches for divergence: a non-finite explicit step, or a total energy
//! above [`RunOptions::energy_ceiling`] (checked every [`ENERGY_CHECK_INTERVAL`] steps and
//! at the last). The error then carries the explicit stability limit `2/ω_max`.

use crate::analysis::{self, StabilityLimit};
use crate::integrate::{Integrator, Method, State, StepError, StepStats};
use crate::network::Network;
use crate::physics::contact::{barrier, Contact};
use crate::physics::fracture::Break;
use crate::physics::schedule::SpringSchedule;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;
use thiserror::Error;

/// The steps of a run from `t = 0` to `end` with step `dt`.
///
/// Step `k` ends at `t = k·dt` (computed by multiplication, so times do not drift). If
/// `end` is not a whole number of steps (to a relative 1e-9), the last step is shortened
/// so that the run ends exactly at `end`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct TimeGrid {
    dt: f64,
    end: f64,
    steps: usize,
    uniform: bool,
}

/// Why a time grid is invalid.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TimeGridError {
    /// `dt` is not a finite positive number.
    #[error("dt = {0} s: the time step must be a finite number > 0")]
    Step(f64),
    /// `end` is negative or not finite.
    #[error("end = {0} s: the end time must be a finite number ≥ 0")]
    End(f64),
    /// More steps than can be counted.
    #[error("end / dt = {0:e} steps is too many")]
    TooManySteps(f64),
}

impl TimeGrid {
    /// A grid from 0 to `end` (s) with step `dt` (s).
    pub fn new(dt: f64, end: f64) -> Result<Self, TimeGridError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(TimeGridError::Step(dt));
        }
        if !(end.is_finite() && end >= 0.0) {
            return Err(TimeGridError::End(end));
        }
        let ratio = end / dt;
        if ratio > 1e15 {
            return Err(TimeGridError::TooManySteps(ratio));
        }
        let rounded = ratio.round();
        // A run of some time takes a step at least: a `dt` a million million times
        // `end` rounded to no step at all, "0 of 0 steps to t = 0 s" (hostile trial 12);
        // it is one step, shortened to `end`, as any `dt` above `end` is.
        let uniform =
            (ratio - rounded).abs() <= 1e-9 * rounded.max(1.0) && (rounded >= 1.0 || end == 0.0);
        let steps = if uniform { rounded } else { ratio.ceil() } as usize;
        Ok(Self {
            dt,
            end,
            steps,
            uniform,
        })
    }

    /// The nominal step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The end time (s).
    pub fn end(&self) -> f64 {
        self.end
    }
    /// Number of steps.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// Whether every step is `dt` long (`end` is a whole number of steps).
    pub fn is_uniform(&self) -> bool {
        self.uniform
    }
    /// Time at the end of step `k` (s); step 0 is the initial state, and the last step
    /// ends exactly at `end`.
    pub fn time(&self, k: usize) -> f64 {
        if k == self.steps {
            self.end
        } else {
            k as f64 * self.dt
        }
    }
    /// Length of step `k ≥ 1` (s): `dt`, except a shortened last step.
    pub fn step_length(&self, k: usize) -> f64 {
        if k == self.steps && !self.uniform {
            self.end - (k - 1) as f64 * self.dt
        } else {
            self.dt
        }
    }
}

/// A kept frame: the state, and the network as it is at the state's time (its springs'
/// current rest lengths and stiffnesses: actuated springs at `l(t)`, broken ones at 0).
#[derive(Copy, Clone, Debug)]
pub struct Frame<'a> {
    /// The step index, 0 for the initial state.
    pub step: usize,
    /// The state.
    pub state: &'a State,
    /// The network at `state.time`.
    pub network: &'a Network,
    /// Every spring broken by then, in time order (empty without `break_strain`).
    pub broken: &'a [Break],
    /// The loop's counts up to this frame's step, in this process (a resumed run counts
    /// from where it resumed).
    pub counts: Counts,
}

/// What the time loop has counted so far in this process.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Counts {
    /// Newton iterations over all steps.
    pub newton_iterations_total: usize,
    /// Most Newton iterations in one step.
    pub newton_iterations_max: usize,
    /// Steps that converged only as halved sub-steps.
    pub steps_halved: usize,
    /// The shortest sub-step taken (s), if any step was halved.
    pub smallest_dt: Option<f64>,
}

/// Receives the frames a run keeps.
pub trait FrameSink {
    /// Called for every kept frame.
    fn frame(&mut self, frame: &Frame<'_>) -> std::io::Result<()>;

    /// Puts the kept frames on disk, if the sink writes any (called before the loop
    /// waits for a [`LaterCeiling`]: a `kill -9` in the wait keeps them).
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A sink that keeps nothing.
#[derive(Debug, Default)]
pub struct DiscardFrames;

impl FrameSink for DiscardFrames {
    fn frame(&mut self, _: &Frame<'_>) -> std::io::Result<()> {
        Ok(())
    }
}

/// Both sinks get every frame.
impl<A: FrameSink, B: FrameSink> FrameSink for (A, B) {
    fn frame(&mut self, frame: &Frame<'_>) -> std::io::Result<()> {
        self.0.frame(frame)?;
        self.1.frame(frame)
    }
}

/// A sink that may be absent.
impl<A: FrameSink> FrameSink for Option<A> {
    fn frame(&mut self, frame: &Frame<'_>) -> std::io::Result<()> {
        self.as_mut().map_or(Ok(()), |sink| sink.frame(frame))
    }
}

/// "after step N", or for a run stopped at its start "before the first step" (as the
/// watchdog's summary says; it said "after step 0": hostile trial 9 N5).
fn stopped_where(step: usize) -> String {
    match step {
        0 => "before the first step".into(),
        n => format!("after step {n}"),
    }
}

/// How often (in steps) the loop compares the total energy with its ceiling.
pub const ENERGY_CHECK_INTERVAL: usize = 16;

/// How a run keeps frames, retries steps, watches for divergence and stops.
#[derive(Copy, Clone, Debug)]
pub struct RunOptions<'a> {
    /// Keep every n-th step (the first and the last are always kept).
    pub every: usize,
    /// Declare divergence when the total energy (J) exceeds this.
    pub energy_ceiling: Option<f64>,
    /// The ceiling, when it is still being computed as the run starts (beside the first
    /// steps): asked for at the first energy check, and only where `energy_ceiling` is
    /// `None`.
    pub ceiling_later: Option<&'a dyn LaterCeiling>,
    /// Retry a step whose Newton solve fails as two half steps, recursively, this many
    /// times deep; then go on at the original step.
    pub max_halvings: usize,
    /// The step the given state is at: 0 for a new run, where its frame is kept; a
    /// resumed run starts later and keeps no frame for it (it is on disk already).
    pub start_step: usize,
    /// When this is set (by a signal handler, say), the run stops after the current step
    /// with [`RunError::Interrupted`].
    pub interrupt: Option<&'a AtomicBool>,
    /// Told after every step.
    pub progress: Option<&'a dyn Progress>,
}

/// Watches a run step by step (a progress bar, say). Called after every step: keep it
/// cheap.
pub trait Progress: fmt::Debug {
    /// Step `step` of `steps` is done; the state is at `time` (s).
    fn update(&self, step: usize, steps: usize, time: f64);
}

/// An energy ceiling (J) that is still being computed as the run starts
/// ([`RunOptions::ceiling_later`]): [`LaterCeiling::ceiling`] waits for it. The loop asks
/// for it before the step of its first energy check, so that a stop in the wait leaves
/// the run after the step before, as any stop between steps does, and the check is made
/// with the same ceiling whenever the run is resumed.
pub trait LaterCeiling: fmt::Debug + Sync {
    /// The ceiling, once it is known; `None` if `stop()` turned true first.
    fn ceiling(&self, stop: &dyn Fn() -> bool) -> Option<f64>;
}

/// Default [`RunOptions::max_halvings`].
pub const DEFAULT_MAX_HALVINGS: usize = 8;

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            every: 1,
            energy_ceiling: None,
            ceiling_later: None,
            max_halvings: DEFAULT_MAX_HALVINGS,
            start_step: 0,
            interrupt: None,
            progress: None,
        }
    }
}

/// What gave a divergence away.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum DivergenceCause {
    /// A position or velocity became NaN or infinite.
    NonFinite,
    /// The total energy (J) rose above the ceiling (J).
    Energy {
        /// The total energy.
        energy: f64,
        /// The ceiling.
        ceiling: f64,
    },
}

/// A run that blew up, with what would have kept it stable.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// The method.
    pub method: Method,
    /// The step at which it was found (1-based).
    pub step: usize,
    /// Time the step reached or was to reach (s).
    pub time: f64,
    /// The step length (s).
    pub dt: f64,
    /// What gave it away.
    pub cause: DivergenceCause,
    /// Time of the last finite state (s).
    pub last_time: f64,
    /// `2/ω_max` at the initial positions.
    pub initial_limit: Option<StabilityLimit>,
    /// `2/ω_max` at the last finite state, and its time (s).
    pub last_limit: Option<(StabilityLimit, f64)>,
    /// With obstacles: the contact at the last finite state, which the message blames
    /// instead of the explicit limit (the implicit methods have none).
    pub contact: Option<DivergenceContact>,
}

/// The contact at a divergence with obstacles (the last finite state).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct DivergenceContact {
    /// The node nearest to an obstacle.
    pub node: usize,
    /// That obstacle.
    pub obstacle: usize,
    /// Their signed distance (m).
    pub distance: f64,
    /// `contact.distance` d̂ (m).
    pub reach: f64,
    /// κ at the last finite state (J/m²).
    pub stiffness: f64,
    /// `1/ω` (s) with `ω = √(b″(d)/m)`, the barrier's frequency for that node at
    /// `d = min(distance, d̂/2)`: a step that resolves the barrier is well below it.
    pub resolving_dt: f64,
}

impl DivergenceContact {
    /// The contact of `contact`'s nearest node at `state`; `None` without contact nodes.
    fn at(network: &Network, contact: &Contact, state: &State) -> Option<Self> {
        let (node, obstacle, distance) = contact.nearest(&state.positions)?;
        let reach = contact.parameters().distance;
        let stiffness = contact.stiffness_at(state);
        let d = if distance.is_finite() && distance > 0.0 {
            distance.min(0.5 * reach)
        } else {
            0.5 * reach
        };
        let (_, _, curvature) = barrier(d, reach, stiffness);
        let mass = network.dof_masses()[node * network.dim()];
        Some(Self {
            node,
            obstacle,
            distance,
            reach,
            stiffness,
            resolving_dt: (mass / curvature).sqrt(),
        })
    }
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} diverged at step {} (t = {} s): ",
            self.method,
            self.step,
            seconds(self.time)
        )?;
        match self.cause {
            DivergenceCause::NonFinite => {
                write!(f, "the state became non-finite (NaN or infinite)")?
            }
            DivergenceCause::Energy { energy, ceiling } => write!(
                f,
                "the total energy rose to {energy:.4e} J, above the divergence ceiling \
                 {ceiling:.4e} J (its start plus {DIVERGENCE_FACTOR}× the energy available \
                 and the work done)"
            )?,
        }
        write!(f, ". dt = {} s", self.dt)?;
        if let Some(c) = self.contact {
            // An implicit method with obstacles: no explicit limit applies, the barrier's
            // stiffness in a hard contact is what the step fails to resolve.
            return write!(
                f,
                "; with obstacles the likely cause is contact, not the step's stability: \
                 node {}, the nearest to an obstacle, was {:.3e} m from obstacle {} at the \
                 last finite state (t = {} s{}), the barrier acting within \
                 contact.distance = {:.3e} m with stiffness κ = {:.3e} J/m² \
                 (contact.stiffness; 0 chooses it). {}",
                c.node,
                c.distance,
                c.obstacle,
                seconds(self.last_time),
                if c.distance > c.reach {
                    ": out of the barrier's reach by then"
                } else {
                    ""
                },
                c.reach,
                c.stiffness,
                match self.method {
                    Method::Newmark => format!(
                        "Newmark keeps energy only where dt resolves the barrier and gains it \
                         on an impact it does not (docs/contact.md): use \
                         integrator.method = \"implicit-euler\" for hard contact; resolving \
                         the barrier takes a dt well below 1/ω = {:.3e} s (ω = √(b″/m), its \
                         frequency for node {} at d̂/2 or nearer), and a hard impact may still \
                         not be resolved",
                        c.resolving_dt, c.node
                    ),
                    _ => format!(
                        "A κ far above what the loads need, or a dt far above 1/ω = {:.3e} s \
                         (ω = √(b″/m), the barrier's frequency for node {}), makes the step \
                         too stiff: lower contact.stiffness (0 chooses it) or dt",
                        c.resolving_dt, c.node
                    ),
                }
            );
        }
        if let Some(limit) = self.initial_limit {
            write!(
                f,
                "; the explicit stability limit of this network is \
                 Δt_crit = 2/ω_max = {:.4} s at t = 0 (ω_max = {:.4} rad/s)",
                limit.dt_crit, limit.omega_max
            )?;
        }
        if let Some((limit, time)) = self.last_limit {
            write!(f, " and {:.4} s at t = {} s", limit.dt_crit, seconds(time))?;
        }
        f.write_str(". ")?;
        f.write_str(match self.method {
            Method::ForwardEuler => {
                "Forward Euler gains energy at every dt on an undamped network: use \
                 symplectic-euler or verlet with dt below Δt_crit, or an implicit method \
                 (implicit-euler, newmark)"
            }
            Method::SymplecticEuler | Method::Verlet => {
                "Use dt below Δt_crit (with a safety factor, e.g. 0.8 Δt_crit), or an \
                 implicit method (implicit-euler, newmark)"
            }
            _ => "Lower dt",
        })
    }
}

/// A time (s) for a message: nine decimals at most, so `2624 × 0.01` reads `26.24`.
fn seconds(t: f64) -> String {
    let text = format!("{t:.9}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The energy ceiling is the start's total energy plus this many times the energy scale
/// (the energy available above the static equilibrium).
///
/// A stable explicit run's energy error is bounded but can be large near the limit: on a
/// linear mode symplectic Euler's energy swings by up to `(1 + r)/(1 − r)` times the
/// mode's energy, `r = ωΔt/2`, which is 39 at `Δt = 0.95 Δt_crit`. 100 flags only what
/// grows past that (`r > 0.98`), while exponential growth such as forward Euler's crosses
/// it within a few e-foldings.
pub const DIVERGENCE_FACTOR: f64 = 100.0;

/// Why a run stopped early.
#[derive(Debug, Error)]
pub enum RunError {
    /// A step failed, also as `2^halvings` sub-steps.
    #[error(
        "step {step} (t = {time} s → {target} s) failed{}: {source}",
        if *halvings > 0 {
            format!(" also when split into sub-steps down to {} s ({})", target_dt(*time, *target, *halvings), crate::plural::count(*halvings, "halving"))
        } else {
            String::new()
        }
    )]
    Step {
        /// The step that failed (1-based).
        step: usize,
        /// Time at the start of the step (s).
        time: f64,
        /// Time the step was to reach (s).
        target: f64,
        /// How many times the step was halved before giving up.
        halvings: usize,
        /// Why the last attempt failed.
        source: StepError,
    },
    /// The run blew up.
    #[error("{0}")]
    Diverged(Box<Divergence>),
    /// The run was asked to stop; it stopped after step `step`, at `time` (s).
    #[error("interrupted {} (t = {} s)", stopped_where(*.step), crate::plot::format_time(*.time))]
    Interrupted {
        /// The last completed step.
        step: usize,
        /// Its time (s).
        time: f64,
    },
    /// Writing a frame failed.
    #[error("writing the frame of step {step} failed: {source}")]
    Output {
        /// The step.
        step: usize,
        /// Why.
        source: std::io::Error,
    },
}

/// The sub-step length (s) after `halvings` halvings of the step from `time` to `target`.
fn target_dt(time: f64, target: f64, halvings: usize) -> f64 {
    (target - time) / (1u64 << halvings) as f64
}

/// What a run did.
#[derive(Debug)]
pub struct RunOutcome {
    /// Steps completed.
    pub steps_completed: usize,
    /// Steps that converged only as halved sub-steps.
    pub steps_halved: usize,
    /// The shortest sub-step taken (s), if any step was halved.
    pub smallest_dt: Option<f64>,
    /// Frames handed to the sink.
    pub frames_written: usize,
    /// Newton iterations over all steps.
    pub newton_iterations_total: usize,
    /// Most Newton iterations in one step.
    pub newton_iterations_max: usize,
    /// Wall-clock time of the loop (s).
    pub wall_seconds: f64,
    /// The last completed state.
    pub final_state: State,
    /// Why the run stopped early, if it did.
    pub error: Option<RunError>,
}

/// Runs `integrator` from `state` over `grid`, keeping step 0, every `options.every`-th
/// step and the last step (or, on failure, the last completed step).
pub fn run(
    network: &Network,
    integrator: &mut dyn Integrator,
    state: State,
    grid: &TimeGrid,
    options: &RunOptions<'_>,
    sink: &mut dyn FrameSink,
) -> RunOutcome {
    run_springs(
        Springs::Fixed(network),
        integrator,
        state,
        grid,
        options,
        sink,
    )
}

/// [`run`] with spring parameters that `schedule` changes during the run (actuated rest
/// lengths, broken springs: [`crate::physics::schedule`]). `network` holds them, and at
/// the end holds them as they are at the last completed state; `schedule` has every
/// break.
pub fn run_scheduled(
    network: &mut Network,
    schedule: &mut SpringSchedule,
    integrator: &mut dyn Integrator,
    state: State,
    grid: &TimeGrid,
    options: &RunOptions<'_>,
    sink: &mut dyn FrameSink,
) -> RunOutcome {
    let springs = match schedule.is_active() {
        true => Springs::Scheduled(network, schedule),
        false => Springs::Fixed(network),
    };
    run_springs(springs, integrator, state, grid, options, sink)
}

fn run_springs(
    mut springs: Springs<'_>,
    integrator: &mut dyn Integrator,
    mut state: State,
    grid: &TimeGrid,
    options: &RunOptions<'_>,
    sink: &mut dyn FrameSink,
) -> RunOutcome {
    let start = Instant::now();
    let mut tally = Tally {
        steps_completed: options.start_step,
        ..Tally::default()
    };
    let options = RunOptions {
        every: options.every.max(1),
        ..*options
    };
    // Scheduled springs read the positions after every step; otherwise the state is read
    // only where `run_steps` syncs it.
    integrator.defer_state(matches!(springs, Springs::Fixed(_)));
    let error = run_steps(
        &mut springs,
        integrator,
        &mut state,
        grid,
        &options,
        sink,
        &mut tally,
    )
    .err();
    integrator.sync_state(&mut state);
    integrator.defer_state(false);
    RunOutcome {
        steps_completed: tally.steps_completed,
        steps_halved: tally.steps_halved,
        smallest_dt: tally.smallest_dt,
        frames_written: tally.frames_written,
        newton_iterations_total: tally.newton_iterations_total,
        newton_iterations_max: tally.newton_iterations_max,
        wall_seconds: start.elapsed().saturating_sub(tally.waited).as_secs_f64(),
        final_state: state,
        error,
    }
}

/// The network as the time loop steps it: with fixed springs, or with a schedule that
/// changes their parameters between steps.
enum Springs<'a> {
    Fixed(&'a Network),
    Scheduled(&'a mut Network, &'a mut SpringSchedule),
}

impl Springs<'_> {
    fn network(&self) -> &Network {
        match self {
            Springs::Fixed(network) => network,
            Springs::Scheduled(network, _) => network,
        }
    }

    fn broken(&self) -> &[Break] {
        match self {
            Springs::Fixed(_) => &[],
            Springs::Scheduled(_, schedule) => schedule.broken(),
        }
    }

    /// One step of `dt` ending at `end` (s): the springs as `integrator`'s forces see
    /// them in it, the step, then the springs at the time the state is at, and the
    /// springs strained past breaking at the end of a completed step broken.
    fn step(
        &mut self,
        integrator: &mut dyn Integrator,
        state: &mut State,
        dt: f64,
        end: f64,
    ) -> Result<StepStats, StepError> {
        let (network, schedule) = match self {
            Springs::Fixed(network) => return integrator.step(network, state, dt),
            Springs::Scheduled(network, schedule) => (&mut **network, &mut **schedule),
        };
        let start = state.time;
        let force_time = SpringSchedule::force_time(integrator.method(), start, end);
        move_springs(network, schedule, force_time, state, integrator);
        let result = integrator.step(network, state, dt);
        let now = if result.is_ok() { end } else { start };
        move_springs(network, schedule, now, state, integrator);
        if result.is_ok() {
            let (broke, released) = schedule.break_overstrained(network, end, &state.positions);
            if broke > 0 {
                state.fracture += released;
                let broken = schedule.broken();
                let mut just_broken = broken[broken.len() - broke..].iter().map(|b| b.spring);
                integrator.some_springs_changed(network, &mut just_broken);
            }
        }
        result
    }

    /// The springs at the state's time (where the grid's time of a step differs in its last
    /// bits from the sum of its sub-steps).
    fn settle(&mut self, state: &mut State, integrator: &mut dyn Integrator) {
        if let Springs::Scheduled(network, schedule) = self {
            move_springs(network, schedule, state.time, state, integrator);
        }
    }

    /// A step failed for good and `state` is back where it started: the breaks of its
    /// completed sub-steps did not happen.
    fn undo_after(&mut self, state: &mut State, integrator: &mut dyn Integrator) {
        if let Springs::Scheduled(network, schedule) = self {
            schedule.undo_after(network, state.time);
            move_springs(network, schedule, state.time, state, integrator);
            integrator.springs_changed(network);
        }
    }
}

/// The actuated rest lengths at `t`, their work added to the state, the integrator told.
fn move_springs(
    network: &mut Network,
    schedule: &mut SpringSchedule,
    t: f64,
    state: &mut State,
    integrator: &mut dyn Integrator,
) {
    if let Some(work) = schedule.move_to(network, t, &state.positions) {
        state.actuation += work;
        let actuated = schedule
            .actuation()
            .map(|a| a.springs().map(|(spring, _)| spring));
        integrator.some_springs_changed(network, &mut actuated.into_iter().flatten());
    }
}

/// Steps, at least, between two checkpoints: kept frames after which the implicit
/// methods factorise afresh ([`Integrator::frame_kept`]), so that a run resumed from
/// one repeats the uninterrupted run bit for bit. `--resume` starts from the last
/// checkpoint on disk, recomputing (identically) the kept frames after it.
pub const CHECKPOINT_STEPS: usize = 10;

/// Whether the kept frame of step `step` (a multiple of `every`) is a checkpoint: the
/// kept frames at least [`CHECKPOINT_STEPS`] steps apart, counted from `t = 0`.
pub fn is_checkpoint(step: usize, every: usize) -> bool {
    step % checkpoint_interval(every) == 0
}

/// The last checkpoint at or before `step` ([`is_checkpoint`]).
pub fn last_checkpoint(step: usize, every: usize) -> usize {
    step - step % checkpoint_interval(every)
}

fn checkpoint_interval(every: usize) -> usize {
    let every = every.max(1);
    every * CHECKPOINT_STEPS.div_ceil(every)
}

/// Counts of a run in progress.
#[derive(Default)]
struct Tally {
    steps_completed: usize,
    steps_halved: usize,
    smallest_dt: Option<f64>,
    frames_written: usize,
    newton_iterations_total: usize,
    newton_iterations_max: usize,
    /// Waiting for a [`LaterCeiling`]: not the time loop's time.
    waited: std::time::Duration,
}

impl Tally {
    fn keep(
        &mut self,
        sink: &mut dyn FrameSink,
        springs: &Springs<'_>,
        step: usize,
        state: &State,
    ) -> Result<(), RunError> {
        let frame = Frame {
            step,
            state,
            network: springs.network(),
            broken: springs.broken(),
            counts: Counts {
                newton_iterations_total: self.newton_iterations_total,
                newton_iterations_max: self.newton_iterations_max,
                steps_halved: self.steps_halved,
                smallest_dt: self.smallest_dt,
            },
        };
        sink.frame(&frame)
            .map_err(|source| RunError::Output { step, source })?;
        self.frames_written += 1;
        Ok(())
    }
}

fn run_steps(
    springs: &mut Springs<'_>,
    integrator: &mut dyn Integrator,
    state: &mut State,
    grid: &TimeGrid,
    options: &RunOptions<'_>,
    sink: &mut dyn FrameSink,
    tally: &mut Tally,
) -> Result<(), RunError> {
    let every = options.every;
    if options.start_step == 0 {
        tally.keep(sink, springs, 0, state)?;
    }
    let stop_asked = || {
        crate::interrupt::requested()
            || options
                .interrupt
                .is_some_and(|flag| flag.load(Ordering::Relaxed))
    };
    if stop_asked() {
        // Asked before the first step (while reading, or in the reference solve).
        return Err(RunError::Interrupted {
            step: options.start_step,
            time: state.time,
        });
    }
    // Known from the start, or from the first energy check on.
    let mut known_ceiling = options.energy_ceiling;
    let checks_energy = known_ceiling.is_some() || options.ceiling_later.is_some();
    for k in options.start_step + 1..=grid.steps() {
        let checks_at_k = checks_energy && (k % ENERGY_CHECK_INTERVAL == 0 || k == grid.steps());
        if let (true, None, Some(later)) = (checks_at_k, known_ceiling, options.ceiling_later) {
            // The ceiling is still being computed: wait for it before this step, with the
            // frames so far on disk.
            sink.flush().map_err(|source| RunError::Output {
                step: k - 1,
                source,
            })?;
            let waiting = Instant::now();
            let ceiling = later.ceiling(&stop_asked);
            tally.waited += waiting.elapsed();
            match ceiling {
                Some(ceiling) => known_ceiling = Some(ceiling),
                None => {
                    return Err(RunError::Interrupted {
                        step: k - 1,
                        time: state.time,
                    })
                }
            }
        }
        let time = state.time;
        let dt = grid.step_length(k);
        let step = step_with_halving(springs, integrator, state, dt, grid.time(k), options);
        let stats = match step {
            Ok((stats, halved)) => {
                if let Some(smallest) = halved {
                    tally.steps_halved += 1;
                    tally.smallest_dt =
                        Some(tally.smallest_dt.map_or(smallest, |s| s.min(smallest)));
                }
                stats
            }
            // Stopped inside a Newton solve: the state is step k − 1's; the frames kept
            // so far are where a resume starts.
            Err((source, _)) if source.is_interrupt() => {
                return Err(RunError::Interrupted { step: k - 1, time })
            }
            Err((source, halvings)) => {
                integrator.sync_state(state);
                // Keep the last completed state unless it was kept already (a multiple
                // of `every`); the step's failure is the error to report.
                if tally.steps_completed % every != 0 {
                    let _ = tally.keep(sink, springs, tally.steps_completed, state);
                }
                if source == StepError::NonFinite {
                    let network = springs.network();
                    let divergence = diverged(network, &*integrator, state, k, grid.time(k), dt);
                    return Err(divergence(DivergenceCause::NonFinite));
                }
                return Err(RunError::Step {
                    step: k,
                    time,
                    target: grid.time(k),
                    halvings,
                    source,
                });
            }
        };
        state.time = grid.time(k);
        springs.settle(state, integrator);
        tally.steps_completed = k;
        tally.newton_iterations_total += stats.newton_iterations;
        tally.newton_iterations_max = tally.newton_iterations_max.max(stats.newton_iterations);
        let kept = k % every == 0 || k == grid.steps();
        let energy_check = checks_at_k;
        if kept || energy_check {
            integrator.sync_state(state);
        }
        if kept {
            tally.keep(sink, springs, k, state)?;
            if is_checkpoint(k, every) {
                integrator.frame_kept();
            }
        }
        if energy_check {
            let ceiling = known_ceiling.expect("asked for before the step");
            {
                // The actuators' work is energy put in, not a divergence.
                let energy = analysis::total_for_divergence_check(springs.network(), state)
                    - state.actuation
                    // So is what the loads and the moving supports put in.
                    - (state.load_work + state.support_work);
                // The balance may stray in proportion to the work done, too: a run that
                // starts at rest with no gravity has a ceiling of 0 J before it (plus 0 for
                // a run that does no work: the same ceiling, to the bit).
                let ceiling = ceiling
                    + DIVERGENCE_FACTOR
                        * (state.actuation.abs()
                            + state.load_work.abs()
                            + state.support_work.abs());
                if energy > ceiling || energy.is_nan() {
                    if !kept {
                        let _ = tally.keep(sink, springs, k, state);
                    }
                    let divergence =
                        diverged(springs.network(), &*integrator, state, k, state.time, dt);
                    return Err(divergence(DivergenceCause::Energy { energy, ceiling }));
                }
            }
        }
        if let Some(progress) = options.progress {
            progress.update(k, grid.steps(), state.time);
        }
        if stop_asked() {
            return Err(RunError::Interrupted {
                step: k,
                time: state.time,
            });
        }
    }
    Ok(())
}

/// Steps `state` by `dt` to `end` (s); where the Newton solve fails, retries as two half
/// steps, recursively up to `options.max_halvings` deep. Returns the step's stats and, if
/// it was halved, its shortest sub-step (s). On failure `state` is as it was, and the
/// error comes with the number of halvings tried.
fn step_with_halving(
    springs: &mut Springs<'_>,
    integrator: &mut dyn Integrator,
    state: &mut State,
    dt: f64,
    end: f64,
    options: &RunOptions<'_>,
) -> Result<(StepStats, Option<f64>), (StepError, usize)> {
    match springs.step(integrator, state, dt, end) {
        Ok(stats) => return Ok((stats, None)),
        Err(
            error @ (StepError::NonFinite | StepError::PrescribedIntoObstacle { free: false, .. }),
        ) => return Err((error, 0)),
        Err(error) if error.is_interrupt() || options.max_halvings == 0 => return Err((error, 0)),
        Err(_) => integrator.sync_state(state),
    }
    // The failed step left the state as it was. Copying it costs an allocation, on this
    // path only.
    let backup = state.clone();
    let mut smallest = dt;
    match halves(
        springs,
        integrator,
        state,
        dt / 2.0,
        1,
        options.max_halvings,
        &mut smallest,
    ) {
        Ok(stats) => Ok((stats, Some(smallest))),
        Err(failure) => {
            *state = backup;
            springs.undo_after(state, integrator);
            integrator.reset();
            Err(failure)
        }
    }
}

/// Two steps of `half` (s), each halved again where it fails, down to `max` halvings.
fn halves(
    springs: &mut Springs<'_>,
    integrator: &mut dyn Integrator,
    state: &mut State,
    half: f64,
    depth: usize,
    max: usize,
    smallest: &mut f64,
) -> Result<StepStats, (StepError, usize)> {
    let mut total = StepStats {
        newton_iterations: 0,
        damping_work: 0.0,
    };
    for _ in 0..2 {
        let end = state.time + half;
        let stats = match springs.step(integrator, state, half, end) {
            Ok(stats) => {
                *smallest = smallest.min(half);
                stats
            }
            Err(
                error @ (StepError::NonFinite
                | StepError::PrescribedIntoObstacle { free: false, .. }),
            ) => return Err((error, depth)),
            Err(error) if error.is_interrupt() || depth == max => return Err((error, depth)),
            Err(_) => halves(
                springs,
                integrator,
                state,
                half / 2.0,
                depth + 1,
                max,
                smallest,
            )?,
        };
        total.newton_iterations += stats.newton_iterations;
        total.damping_work += stats.damping_work;
    }
    Ok(total)
}

/// The error for a divergence found at step `step`, `state` being the last finite state.
fn diverged(
    network: &Network,
    integrator: &dyn Integrator,
    state: &State,
    step: usize,
    time: f64,
    dt: f64,
) -> impl FnOnce(DivergenceCause) -> RunError {
    let method = integrator.method();
    let contact = integrator
        .contact_terms()
        .and_then(|c| DivergenceContact::at(network, c, state));
    let last_time = state.time;
    let initial_limit =
        analysis::bounded_spectrum::divergence_limit(network, network.initial_positions());
    let last_limit = analysis::bounded_spectrum::divergence_limit(network, &state.positions)
        .filter(|_| state.time > 0.0)
        .map(|limit| (limit, state.time));
    move |cause| {
        RunError::Diverged(Box::new(Divergence {
            method,
            step,
            time,
            dt,
            cause,
            last_time,
            initial_limit,
            last_limit,
            contact,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::default_gravity;
    use crate::solve::NewtonError;

    /// Moves every DOF by `dt` per step and fails at step `fail_at`.
    struct Scripted {
        steps: usize,
        fail_at: usize,
    }

    impl Integrator for Scripted {
        fn method(&self) -> Method {
            Method::ImplicitEuler
        }
        fn step(
            &mut self,
            _: &Network,
            state: &mut State,
            dt: f64,
        ) -> Result<StepStats, StepError> {
            self.steps += 1;
            if self.steps == self.fail_at {
                return Err(NewtonError::MaxIterations {
                    iterations: 3,
                    residual_norm: 1.0,
                    tolerance: 1e-6,
                }
                .into());
            }
            state.positions.iter_mut().for_each(|x| *x += dt);
            state.time += dt;
            Ok(StepStats {
                newton_iterations: self.steps,
                damping_work: 0.0,
            })
        }
    }

    #[derive(Default)]
    struct Recorder(Vec<(usize, f64)>);

    impl FrameSink for Recorder {
        fn frame(&mut self, frame: &Frame<'_>) -> std::io::Result<()> {
            self.0.push((frame.step, frame.state.time));
            Ok(())
        }
    }

    /// Two nodes 1 m apart joined by one spring, 1 kg each, under gravity.
    fn two_nodes() -> Network {
        Network::new(
            2,
            vec![0.0, 0.0, 1.0, 0.0],
            &[(0, 1, 1.0)],
            vec![1.0; 2],
            &[],
            default_gravity(2),
        )
        .unwrap()
    }

    /// Runs the scripted integrator (failing at step `fail_at`) on a two-node network;
    /// returns the kept `(step, time)` pairs and the outcome.
    fn scripted_run(dt: f64, every: usize, fail_at: usize) -> (Vec<(usize, f64)>, RunOutcome) {
        let network = two_nodes();
        let grid = TimeGrid::new(dt, 10.0).unwrap();
        let mut recorder = Recorder::default();
        let mut integrator = Scripted { steps: 0, fail_at };
        let outcome = run(
            &network,
            &mut integrator,
            State::at_rest(&network),
            &grid,
            &RunOptions {
                every,
                max_halvings: 0,
                ..Default::default()
            },
            &mut recorder,
        );
        (recorder.0, outcome)
    }

    #[test]
    fn failure_keeps_every_kept_frame_and_the_last_completed_state() {
        let (kept, outcome) = scripted_run(0.5, 3, 6);
        assert_eq!(kept, vec![(0, 0.0), (3, 1.5), (5, 2.5)]);
        assert_eq!(outcome.steps_completed, 5);
        assert_eq!(outcome.frames_written, 3);
        assert_eq!(
            (
                outcome.newton_iterations_total,
                outcome.newton_iterations_max
            ),
            (15, 5)
        );
        assert_eq!(outcome.final_state.time, 2.5);
        let message = outcome.error.unwrap().to_string();
        assert!(
            message.starts_with("step 6 (t = 2.5 s → 3 s) failed: Newton did not converge"),
            "{message}"
        );
    }

    #[test]
    fn failure_right_after_a_kept_frame_does_not_repeat_it() {
        let (kept, _) = scripted_run(1.0, 2, 5);
        assert_eq!(kept, vec![(0, 0.0), (2, 2.0), (4, 4.0)]);
    }

    /// A ceiling still being computed: counts how often it is asked for.
    #[derive(Debug)]
    struct Later(f64, std::sync::atomic::AtomicUsize);

    impl LaterCeiling for Later {
        fn ceiling(&self, _: &dyn Fn() -> bool) -> Option<f64> {
            self.1.fetch_add(1, Ordering::Relaxed);
            Some(self.0)
        }
    }

    /// The scripted integrator (never failing) for `steps` steps of 0.5 s on a two-node
    /// network, whose gravity energy rises by 2 · 9.81 · 0.5 J a step, with `options`.
    fn climbing_run(steps: usize, options: RunOptions<'_>) -> RunOutcome {
        let network = two_nodes();
        let grid = TimeGrid::new(0.5, 0.5 * steps as f64).unwrap();
        let mut integrator = Scripted {
            steps: 0,
            fail_at: usize::MAX,
        };
        let state = State::at_rest(&network);
        run(
            &network,
            &mut integrator,
            state,
            &grid,
            &options,
            &mut Recorder::default(),
        )
    }

    #[test]
    fn a_ceiling_computed_beside_the_run_is_asked_for_once_at_the_first_energy_check() {
        // 100 J is passed at step 11 (9.81 J a step); the check at step 16 finds it.
        let known = climbing_run(
            40,
            RunOptions {
                energy_ceiling: Some(100.0),
                ..Default::default()
            },
        );
        let later = Later(100.0, Default::default());
        let beside = climbing_run(
            40,
            RunOptions {
                ceiling_later: Some(&later),
                ..Default::default()
            },
        );
        assert_eq!(later.1.load(Ordering::Relaxed), 1, "asked for once");
        for outcome in [&known, &beside] {
            assert_eq!(outcome.steps_completed, ENERGY_CHECK_INTERVAL);
            let Some(RunError::Diverged(divergence)) = &outcome.error else {
                panic!("{:?}", outcome.error);
            };
            let DivergenceCause::Energy { energy, ceiling } = divergence.cause else {
                panic!("{:?}", divergence.cause);
            };
            assert_eq!(ceiling, 100.0);
            assert!((energy - 16.0 * 9.81).abs() < 1e-9, "{energy}");
        }
        // A known ceiling wins; a run shorter than one check interval asks at its end.
        let unused = Later(0.0, Default::default());
        let short = Later(1e9, Default::default());
        let both = climbing_run(
            20,
            RunOptions {
                energy_ceiling: Some(1e9),
                ceiling_later: Some(&unused),
                ..Default::default()
            },
        );
        let brief = climbing_run(
            3,
            RunOptions {
                ceiling_later: Some(&short),
                ..Default::default()
            },
        );
        assert_eq!(unused.1.load(Ordering::Relaxed), 0);
        assert_eq!(short.1.load(Ordering::Relaxed), 1);
        assert!(both.error.is_none() && brief.error.is_none());
        assert_eq!((both.steps_completed, brief.steps_completed), (20, 3));
    }

    /// A ceiling whose search is cut short by a stop, after `sleep`.
    #[derive(Debug)]
    struct CutShort(std::time::Duration, Option<f64>);

    impl LaterCeiling for CutShort {
        fn ceiling(&self, _: &dyn Fn() -> bool) -> Option<f64> {
            std::thread::sleep(self.0);
            self.1
        }
    }

    #[test]
    fn a_stop_while_the_ceiling_is_awaited_leaves_the_run_after_the_step_before() {
        let network = two_nodes();
        let grid = TimeGrid::new(0.5, 20.0).unwrap();
        let (mut recorder, mut integrator) = (
            Recorder::default(),
            Scripted {
                steps: 0,
                fail_at: usize::MAX,
            },
        );
        let later = CutShort(std::time::Duration::ZERO, None);
        let outcome = run(
            &network,
            &mut integrator,
            State::at_rest(&network),
            &grid,
            &RunOptions {
                ceiling_later: Some(&later),
                ..Default::default()
            },
            &mut recorder,
        );
        // Step 16 (the first check) is never taken: the run stops after step 15, with
        // its frame, as a stop between any two steps leaves it; a resume takes step 16
        // and its check again.
        assert_eq!(integrator.steps, ENERGY_CHECK_INTERVAL - 1);
        assert!(matches!(
            outcome.error,
            Some(RunError::Interrupted { step: 15, time }) if time == 7.5
        ));
        assert_eq!(outcome.steps_completed, 15);
        assert_eq!(recorder.0.last(), Some(&(15, 7.5)));
    }

    #[test]
    fn the_wait_for_the_ceiling_is_not_the_time_loops_time() {
        let slow = CutShort(std::time::Duration::from_millis(300), Some(1e9));
        let outcome = climbing_run(
            3,
            RunOptions {
                ceiling_later: Some(&slow),
                ..Default::default()
            },
        );
        assert!(outcome.error.is_none());
        assert!(outcome.wall_seconds < 0.1, "{} s", outcome.wall_seconds);
    }

    #[test]
    fn a_stop_at_the_start_is_said_to_be_before_the_first_step() {
        let at = |step, time| RunError::Interrupted { step, time }.to_string();
        assert_eq!(at(0, 0.0), "interrupted before the first step (t = 0 s)");
        assert_eq!(at(15, 0.75), "interrupted after step 15 (t = 0.75 s)");
        // To 12 digits, as the run line (newcomer trial 6: 1.9100000000000001 s).
        assert_eq!(
            at(191, 191.0 * 0.01),
            "interrupted after step 191 (t = 1.91 s)"
        );
    }

    #[test]
    fn time_grid_lands_on_the_end_time() {
        let uniform = TimeGrid::new(0.1, 100.0).unwrap();
        assert!(uniform.is_uniform());
        assert_eq!(uniform.steps(), 1000);
        assert_eq!((uniform.time(3), uniform.time(1000)), (3.0 * 0.1, 100.0));
        assert_eq!(uniform.step_length(1000), 0.1);

        let shortened = TimeGrid::new(0.3, 1.0).unwrap();
        assert!(!shortened.is_uniform());
        assert_eq!(shortened.steps(), 4);
        assert_eq!(shortened.time(4), 1.0);
        assert!((shortened.step_length(4) - 0.1).abs() < 1e-15);

        assert_eq!(TimeGrid::new(0.1, 0.0).unwrap().steps(), 0);
        // A step far longer than the run: one step, shortened to the end.
        for dt in [0.5, 1e12, 1e20] {
            let once = TimeGrid::new(dt, 0.4).unwrap();
            assert_eq!((once.steps(), once.time(1)), (1, 0.4), "dt {dt}");
            assert_eq!(once.step_length(1), 0.4, "dt {dt}");
        }
        assert!(matches!(
            TimeGrid::new(0.0, 1.0),
            Err(TimeGridError::Step(_))
        ));
        assert!(matches!(
            TimeGrid::new(0.1, f64::INFINITY),
            Err(TimeGridError::End(_))
        ));
        assert!(matches!(
            TimeGrid::new(1e-20, 1e3),
            Err(TimeGridError::TooManySteps(_))
        ));
    }
}
