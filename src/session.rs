//! A simulation its caller steps: the Python package's core, and any program that runs
//! its own loop around springnet (a controller, an optimiser).
//!
//! A [`Session`] owns a scenario's [`Network`], its integrator and the current [`State`].
//! It is set up as [`run_scenario`](crate::runner::run_scenario) sets up a run (the same loader, integrator,
//! energy reference and divergence ceiling) and every step goes through
//! [`simulate::run`], the CLI's time loop, with its step halving and divergence checks.
//! So [`Session::run`] from `t = 0` to `t_end` gives the numbers `springnet run` writes,
//! bit for bit, and steps taken in several calls give the numbers of one call (as a
//! `--resume`d run does).
//!
//! Times stay on the CLI's grid: step `k` ends at `k·dt`. A run to an end that is not a
//! whole number of steps shortens its last step, as the CLI does; the session is then
//! off the grid and steps no further.

use crate::analysis::Energies;
use crate::integrate::{integrator_with_contact, Integrator, Method, SetupError, State};
use crate::io::output::{
    contact_values, reactions_header, ContactColumns, ContactSummary, EnergyColumns, EnergyHistory,
    ReactionsSummary, Summary,
};
use crate::io::scenario::{Scenario, TimeSettings};
use crate::io::Warning;
use crate::network::Network;
use crate::physics::contact::Contact;
use crate::physics::loads::When;
use crate::physics::schedule::SpringSchedule;
use crate::runner::{EnergyReference, RunnerError};
use crate::simulate::{self, Frame, FrameSink, Progress, RunError, RunOptions, TimeGrid};
use std::sync::atomic::AtomicBool;

/// A scenario's network, integrator and state, stepped on request.
pub struct Session {
    scenario: Scenario,
    /// The network, its springs as they are at the current state (actuated rest lengths,
    /// broken springs: [`crate::physics::schedule`]).
    network: Network,
    /// The scenario's actuators and break strain.
    schedule: SpringSchedule,
    warnings: Vec<Warning>,
    integrator: Box<dyn Integrator + Send>,
    /// The obstacles, for the contact forces of kept frames (`contacts.csv`'s columns);
    /// the integrator holds its own copy.
    contact: Option<Contact>,
    state: State,
    /// The step `state` is at: its time is `step·dt` while `on_grid`.
    step: usize,
    on_grid: bool,
    reference: EnergyReference,
    scenario_hash: String,
    network_hash: String,
}

/// Where a caller can stop a long call or watch it.
#[derive(Clone, Copy, Default)]
pub struct Hooks<'a> {
    /// When set, the call stops after the current step with [`RunError::Interrupted`].
    pub interrupt: Option<&'a AtomicBool>,
    /// Told after every step.
    pub progress: Option<&'a dyn Progress>,
}

/// What a [`Session::run`] kept: its first state and every kept frame after it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frames {
    /// Times (s), one per frame.
    pub times: Vec<f64>,
    /// Positions, frame after frame, each `[x0, y0, …]` (m).
    pub positions: Vec<f64>,
    /// Velocities, laid out as `positions` (m/s).
    pub velocities: Vec<f64>,
    /// The columns of `energy.csv` after `t`, each with one value per frame (J); empty
    /// with `[output] energy = false`.
    pub energies: Vec<(String, Vec<f64>)>,
    /// The columns of `reactions.csv` after `t` (`rx0`, `ry0`, …: the reaction at each
    /// prescribed DOF, N), each with one value per frame; empty without `[[load]]` or
    /// `[[motion]]`, as the CLI then writes no `reactions.csv`.
    pub reactions: Vec<(String, Vec<f64>)>,
    /// The columns of `contacts.csv` after `t` (`active0`, `normal0` (N), `friction0`
    /// (N), … per obstacle), each with one value per frame; empty without obstacles.
    pub contacts: Vec<(String, Vec<f64>)>,
}

/// A finished [`Session::run`]: its frames, its summary (`summary.json`'s fields) and,
/// if it stopped early, why. The session is at the last completed step either way.
#[derive(Debug)]
pub struct SessionRun {
    /// The kept frames.
    pub frames: Frames,
    /// What `springnet run` would write to `summary.json` for this call.
    pub summary: Summary,
    /// Why the run stopped before `t_end`.
    pub error: Option<RunError>,
}

/// Why [`Session::step`], [`Session::run`] or a setter refused.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// The request itself is wrong (a time off the grid, a wrongly sized array).
    #[error("{0}")]
    Request(String),
    /// The time loop stopped: a failing step, a divergence or an interrupt. The session
    /// is at the last completed step.
    #[error(transparent)]
    Run(#[from] RunError),
}

impl Session {
    /// Loads `scenario`'s network and sets up its integrator at `t = 0`, as
    /// [`run_scenario`](crate::runner::run_scenario) does. The scenario's `[time] end`
    /// is not used: each [`run`](Self::run) names its own end.
    pub fn new(scenario: &Scenario) -> Result<Self, RunnerError> {
        scenario.validate()?;
        let method = scenario.method();
        if method == Method::Static {
            return Err(SetupError::NotAnIntegrator.into());
        }
        let (loaded, fingerprints) = crate::io::load_fingerprinted(scenario)?;
        let mut network = loaded.network;
        let schedule = crate::io::spring_schedule(scenario, &mut network)?;
        let contact = crate::io::obstacles::contact_for(scenario, &network)?;
        let integrator = integrator_with_contact(
            method,
            &network,
            &scenario.integrator_settings(),
            contact.clone(),
        )?;
        let reference =
            EnergyReference::before_run(scenario, &network, &schedule, contact.as_ref());
        Ok(Self {
            state: State::initial(&network),
            scenario: scenario.clone(),
            network,
            schedule,
            warnings: loaded.warnings,
            integrator,
            contact,
            step: 0,
            on_grid: true,
            reference,
            scenario_hash: fingerprints.scenario,
            network_hash: fingerprints.network,
        })
    }

    /// The scenario (its `[time] end` as the last run set it).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The network.
    pub fn network(&self) -> &Network {
        &self.network
    }
    /// The warnings about the network, as `springnet run` prints them.
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }
    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }
    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.scenario.dt()
    }
    /// The step the state is at (`time = step·dt`).
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// Replaces the positions (all DOFs, m) between steps; a controller may. Fixed DOFs
    /// take the value given too. The integrator forgets what it derived from the old
    /// state (Newmark's acceleration). With obstacles, every node with a free DOF must be
    /// outside each of them, as at the start of a run (the state is left as it was
    /// otherwise): no step can start from inside.
    pub fn set_positions(&mut self, positions: &[f64]) -> Result<(), SessionError> {
        self.check_length(positions.len())?;
        if let Some((node, obstacle, d)) = self
            .contact
            .as_ref()
            .and_then(|c| c.nearest(positions))
            .filter(|&(_, _, d)| d <= 0.0)
        {
            return Err(SessionError::Request(format!(
                "node {node} would be {} obstacle {obstacle} ({}): every node with a free \
                 DOF must stay outside the obstacles, as at the start of a run; the \
                 positions are unchanged",
                if d == 0.0 { "on" } else { "inside" },
                if d == 0.0 {
                    "distance 0 m".to_string()
                } else {
                    format!("depth {:.3e} m", -d)
                }
            )));
        }
        self.state.positions.copy_from_slice(positions);
        self.integrator.reset();
        Ok(())
    }

    /// Replaces the velocities (all DOFs, m/s) between steps.
    pub fn set_velocities(&mut self, velocities: &[f64]) -> Result<(), SessionError> {
        self.check_length(velocities.len())?;
        self.state.velocities.copy_from_slice(velocities);
        self.integrator.reset();
        Ok(())
    }

    /// Moves the clock to `time` (s), which must be a step of the grid, `k·dt` exactly.
    pub fn set_time(&mut self, time: f64) -> Result<(), SessionError> {
        let dt = self.dt();
        let k = (time / dt).round();
        if !((0.0..1e15).contains(&k) && (k * dt).to_bits() == time.to_bits()) {
            return Err(SessionError::Request(format!(
                "t = {time} s is not a step of dt = {dt} s: the time must be k·dt for a whole \
                 k ≥ 0 (e.g. {} s), as in the CLI's runs",
                k.max(0.0) * dt
            )));
        }
        self.step = k as usize;
        self.state.time = time;
        self.on_grid = true;
        // The actuated rest lengths of the new time (a jump of the clock, not work).
        if self
            .schedule
            .move_to(&mut self.network, time, &self.state.positions)
            .is_some()
        {
            self.integrator.springs_changed(&self.network);
        }
        self.integrator.reset();
        Ok(())
    }

    fn check_length(&self, len: usize) -> Result<(), SessionError> {
        let dofs = self.network.dof_count();
        if len != dofs {
            return Err(SessionError::Request(format!(
                "{len} values given for {dofs} DOFs ({} nodes × {}): give one per DOF",
                self.network.node_count(),
                self.network.dim()
            )));
        }
        Ok(())
    }

    /// `steps` more steps of `dt`, through the CLI's time loop (halving failing steps,
    /// watching for divergence), keeping every step (`every = 1`): the implicit methods
    /// factorise afresh at the checkpoints of that grid (every tenth step,
    /// [`simulate::is_checkpoint`]), as a CLI run with `every = 1` does, so steps taken
    /// one call at a time give that run's numbers.
    pub fn step(&mut self, steps: usize, hooks: &Hooks<'_>) -> Result<(), SessionError> {
        let end = (self.step + steps) as f64 * self.dt();
        let (advanced, ()) = self.advance(end, 1, hooks, |_| simulate::DiscardFrames, drop)?;
        advanced.outcome.error.map_or(Ok(()), |e| Err(e.into()))
    }

    /// Runs from the current state to `t_end` (s), keeping every `every`-th step of the
    /// grid (counted from `t = 0`, as the CLI does) and the last one, with the current
    /// state as the first frame. A failing step, a divergence or an interrupt ends the
    /// run early: [`SessionRun::error`] says which, and the frames and the session keep
    /// everything up to the last completed step.
    pub fn run(
        &mut self,
        t_end: f64,
        every: usize,
        hooks: &Hooks<'_>,
    ) -> Result<SessionRun, SessionError> {
        let energy = self
            .scenario
            .output
            .energy
            .then(|| EnergyColumns::of(&self.scenario));
        // `simulate::run` keeps the first frame of a run from t = 0 only.
        let first = (self.step > 0).then(|| self.state.clone());
        let frames_before = usize::from(first.is_some());
        // One copy per run (not per step), as the CLI's `ContactWriter` has.
        let contact = self.contact.clone().map(|c| (c, self.dt()));
        let make = |network: &Network| {
            let mut keeper = Keeper::new(energy, network, contact);
            if let Some(state) = &first {
                keeper.keep(state, network);
            }
            keeper
        };
        let (mut outcome, (frames, history)) =
            self.advance(t_end, every, hooks, make, Keeper::into_parts)?;
        // One copy per run (not per step), for the summary and the energy reference.
        outcome.outcome.final_state.clone_from(&self.state);
        let mut summary = Summary::start(
            &self.scenario,
            &self.network,
            self.scenario.integrator.tolerance,
        );
        summary.scenario_hash.clone_from(&self.scenario_hash);
        summary.network_hash.clone_from(&self.network_hash);
        summary.warnings = self.warnings.iter().map(ToString::to_string).collect();
        summary.dt = self.dt();
        summary.t_end = t_end;
        summary.steps_planned = outcome.steps_planned;
        summary.output_every = every;
        summary.record(
            &outcome.outcome,
            frames_before,
            self.network.dim(),
            self.scenario.integrator.max_halvings,
        );
        summary.contact = self
            .contact
            .as_ref()
            .map(|c| ContactSummary::of(c, &self.state));
        if self.schedule.breaks() {
            summary.broken = Some(self.schedule.broken().to_vec());
        }
        if !self.network.loading().is_empty() {
            let last = &self.state;
            summary.reactions = Some(ReactionsSummary::of(
                &self.network,
                When::At(last.time),
                &last.positions,
            ));
        }
        if self.scenario.method().is_explicit() {
            summary.stability_limit = crate::analysis::bounded_spectrum::explicit_check(
                &self.network,
                self.network.initial_positions(),
                self.dt(),
            );
        }
        let driven = EnergyReference::is_driven(&self.network, &self.schedule);
        let reference =
            self.reference
                .clone()
                .settle(&self.network, &self.scenario, &outcome.outcome, driven);
        if let Some(history) = history {
            summary.record_energy(
                &history,
                reference.start_energy,
                reference.equilibrium,
                reference.at_end,
            );
        }
        Ok(SessionRun {
            frames,
            summary,
            error: outcome.outcome.error,
        })
    }

    /// Steps to `end` (s) through [`simulate::run`] from the current step into the sink
    /// `make` builds, which `finish` takes apart; the session takes the last completed
    /// state whatever happens.
    fn advance<'s, S: FrameSink + 's, T>(
        &'s mut self,
        end: f64,
        every: usize,
        hooks: &Hooks<'_>,
        make: impl FnOnce(&Network) -> S,
        finish: impl FnOnce(S) -> T,
    ) -> Result<(Advanced, T), SessionError> {
        if !self.on_grid {
            return Err(SessionError::Request(format!(
                "the last run ended at t = {} s, between two steps of dt = {} s: this \
                 simulation steps no further (set `t` to a step k·dt, or start a new one)",
                self.state.time,
                self.dt()
            )));
        }
        let now = self.state.time;
        let request = |message: String| Err(SessionError::Request(message));
        if !(end.is_finite() && end >= now) {
            return request(format!(
                "t_end = {end} s: it must be a finite time ≥ the current t = {now} s"
            ));
        }
        let grid = TimeGrid::new(self.dt(), end)
            .map_err(|e| SessionError::Request(format!("t_end = {end} s: {e}")))?;
        if grid.steps() < self.step {
            return request(format!("t_end = {end} s is before the current t = {now} s"));
        }
        self.scenario.time = Some(TimeSettings { dt: self.dt(), end });
        let options = RunOptions {
            every: every.max(1),
            max_halvings: self.scenario.integrator.max_halvings,
            energy_ceiling: Some(self.reference.ceiling),
            ceiling_later: None,
            interrupt: hooks.interrupt,
            progress: hooks.progress,
            start_step: self.step,
        };
        let start = std::mem::replace(&mut self.state, placeholder());
        let mut sink = make(&self.network);
        let mut outcome = simulate::run_scheduled(
            &mut self.network,
            &mut self.schedule,
            self.integrator.as_mut(),
            start,
            &grid,
            &options,
            &mut sink,
        );
        let kept = finish(sink);
        // The state moves back without a copy; `outcome.final_state` is left empty.
        std::mem::swap(&mut self.state, &mut outcome.final_state);
        self.step = outcome.steps_completed;
        self.on_grid = grid.is_uniform() || self.step < grid.steps();
        let advanced = Advanced {
            outcome,
            steps_planned: grid.steps(),
        };
        Ok((advanced, kept))
    }
}

/// A state holding nothing (no allocation), while the real one is inside the time loop.
fn placeholder() -> State {
    State {
        time: 0.0,
        positions: Vec::new(),
        velocities: Vec::new(),
        dissipated: 0.0,
        actuation: 0.0,
        fracture: 0.0,
        load_work: 0.0,
        support_work: 0.0,
        friction: 0.0,
        barrier_stiffness: 0.0,
        stiffening: 0.0,
    }
}

/// A [`simulate::run`] (its `final_state` moved into the session) and its grid's length.
struct Advanced {
    outcome: simulate::RunOutcome,
    steps_planned: usize,
}

/// Keeps frames in memory: what the CLI's frame, energy, reaction and contact writers
/// write, with the energy figures `EnergyWriter` keeps.
struct Keeper {
    /// The columns of `energy.csv`, when energies are kept.
    energy: Option<EnergyColumns>,
    frames: Frames,
    history: Option<EnergyHistory>,
    /// One reaction per prescribed DOF (N), when `reactions.csv` would be written.
    reactions: Option<Vec<f64>>,
    /// The obstacles and the step `dt` (s), as `ContactWriter` has them.
    contact: Option<(Contact, f64)>,
}

/// Empty columns named as a CSV header's, after its `t`.
fn columns(header: &str) -> Vec<(String, Vec<f64>)> {
    header
        .split(',')
        .skip(1)
        .map(|name| (name.to_string(), Vec::new()))
        .collect()
}

impl Keeper {
    fn new(
        energy: Option<EnergyColumns>,
        network: &Network,
        contact: Option<(Contact, f64)>,
    ) -> Self {
        let mut frames = Frames::default();
        if let Some(energy) = energy {
            frames.energies = columns(&energy.header());
        }
        let loading = network.loading();
        let reactions = (!loading.is_empty()).then(|| {
            frames.reactions = columns(&reactions_header(network));
            vec![0.0; loading.support_dofs().len()]
        });
        if let Some((contact, _)) = &contact {
            frames.contacts = columns(&ContactColumns::of(contact).header());
        }
        Self {
            energy,
            frames,
            history: None,
            reactions,
            contact,
        }
    }

    fn into_parts(self) -> (Frames, Option<EnergyHistory>) {
        (self.frames, self.history)
    }

    /// Keeps `state`, with its energies in `network` (its springs at the state's time).
    fn keep(&mut self, state: &State, network: &Network) {
        self.frames.times.push(state.time);
        self.frames.positions.extend_from_slice(&state.positions);
        self.frames.velocities.extend_from_slice(&state.velocities);
        if let Some(reactions) = self.reactions.as_mut() {
            // As `ReactionWriter` finds them.
            let when = When::At(state.time);
            let loading = network.loading();
            loading.reactions_into(network, when, &state.positions, reactions);
            for ((_, column), value) in self.frames.reactions.iter_mut().zip(reactions.iter()) {
                column.push(*value);
            }
        }
        if let Some((contact, dt)) = &self.contact {
            // As `ContactWriter` finds them.
            let values = contact_values(contact, state, *dt);
            for ((_, column), value) in self.frames.contacts.iter_mut().zip(values) {
                column.push(value);
            }
        }
        let Some(columns) = self.energy else {
            return;
        };
        let e = Energies::with_contact(network, state, self.contact.as_ref().map(|(c, _)| c));
        for ((_, column), value) in self.frames.energies.iter_mut().zip(columns.values(&e)) {
            column.push(value);
        }
        // As `EnergyWriter` keeps them.
        EnergyHistory::push(&mut self.history, columns, e);
    }
}

impl FrameSink for Keeper {
    fn frame(&mut self, frame: &Frame<'_>) -> std::io::Result<()> {
        self.keep(frame.state, frame.network);
        Ok(())
    }
}
