//! The time loop: steps an [`Integrator`] over a [`TimeGrid`] and hands the kept frames
//! to a [`FrameSink`]. A failing step ends the run cleanly: every frame before it has
//! been handed over, the last completed state too, and the outcome says what failed.

use crate::integrate::{Integrator, State};
use crate::network::Network;
use crate::solve::NewtonError;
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
        let uniform = (ratio - rounded).abs() <= 1e-9 * rounded.max(1.0);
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

/// Receives the frames a run keeps.
pub trait FrameSink {
    /// Called for every kept frame: `step` is the step index, 0 for the initial state.
    fn frame(&mut self, step: usize, state: &State) -> std::io::Result<()>;
}

/// A sink that keeps nothing.
#[derive(Debug, Default)]
pub struct DiscardFrames;

impl FrameSink for DiscardFrames {
    fn frame(&mut self, _: usize, _: &State) -> std::io::Result<()> {
        Ok(())
    }
}

/// Why a run stopped early.
#[derive(Debug, Error)]
pub enum RunError {
    /// A step failed.
    #[error("step {step} (t = {time} s → {target} s) failed: {source}")]
    Step {
        /// The step that failed (1-based).
        step: usize,
        /// Time at the start of the step (s).
        time: f64,
        /// Time the step was to reach (s).
        target: f64,
        /// Why.
        source: NewtonError,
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

/// What a run did.
#[derive(Debug)]
pub struct RunOutcome {
    /// Steps completed.
    pub steps_completed: usize,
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

/// Runs `integrator` from `state` over `grid`, keeping step 0, every `every`-th step and
/// the last step (or, on failure, the last completed step).
pub fn run(
    network: &Network,
    integrator: &mut dyn Integrator,
    mut state: State,
    grid: &TimeGrid,
    every: usize,
    sink: &mut dyn FrameSink,
) -> RunOutcome {
    let every = every.max(1);
    let start = Instant::now();
    let mut steps_completed = 0;
    let mut frames_written = 0;
    let mut newton_iterations_total = 0;
    let mut newton_iterations_max = 0;
    let mut error = None;
    let mut keep = |step: usize, state: &State| -> Result<(), RunError> {
        sink.frame(step, state)
            .map_err(|source| RunError::Output { step, source })?;
        frames_written += 1;
        Ok(())
    };

    match keep(0, &state) {
        Err(e) => error = Some(e),
        Ok(()) => {
            for k in 1..=grid.steps() {
                let time = state.time;
                match integrator.step(network, &mut state, grid.step_length(k)) {
                    Ok(stats) => {
                        state.time = grid.time(k);
                        steps_completed = k;
                        newton_iterations_total += stats.newton_iterations;
                        newton_iterations_max = newton_iterations_max.max(stats.newton_iterations);
                        if k % every == 0 || k == grid.steps() {
                            if let Err(e) = keep(k, &state) {
                                error = Some(e);
                                break;
                            }
                        }
                    }
                    Err(source) => {
                        error = Some(RunError::Step {
                            step: k,
                            time,
                            target: grid.time(k),
                            source,
                        });
                        // Steps before the last are kept when they are multiples of `every`.
                        if steps_completed % every != 0 {
                            // Keep the last completed state; the step error is the one to report.
                            let _ = keep(steps_completed, &state);
                        }
                        break;
                    }
                }
            }
        }
    }
    RunOutcome {
        steps_completed,
        frames_written,
        newton_iterations_total,
        newton_iterations_max,
        wall_seconds: start.elapsed().as_secs_f64(),
        final_state: state,
        error,
    }
}
