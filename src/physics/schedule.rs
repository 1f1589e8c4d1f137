//! Spring parameters that change during a run: actuated rest lengths
//! ([`super::actuators`]) and broken springs ([`super::fracture`]).
//!
//! The [`Network`] holds the current values (its springs' `rest_length` and
//! `stiffness`), so every kernel reads them as it reads any spring; a
//! [`SpringSchedule`] changes them between steps, and the time loop
//! ([`crate::simulate`]) tells the integrator ([`Integrator::springs_changed`]) so that
//! the packed copies of its kernels follow. When a step's forces see which values:
//!
//! * implicit Euler, Newmark and velocity Verlet: the rest lengths at the end of the step,
//!   `l(tₙ₊₁)` (for Verlet both force evaluations of the step; the acceleration carried
//!   from the previous step is evaluated again);
//! * forward and symplectic Euler: the rest lengths at the start of the step, `l(tₙ)`,
//!   where their one force is evaluated;
//! * a kept frame (its energies, strains and plots): the rest lengths at its time.
//!
//! Every change is made at the positions of the moment, and its energy change is the
//! actuators' work ([`State::actuation`]). Breaks are found at the end of each step (each
//! sub-step of a halved one) and take effect from the next.
//!
//! [`Integrator::springs_changed`]: crate::integrate::Integrator::springs_changed
//! [`State::actuation`]: crate::integrate::State::actuation

use super::actuators::{Actuation, Actuator, ActuatorError};
use super::fracture::{Break, Fracture};
use crate::integrate::Method;
use crate::network::Network;
use std::borrow::Cow;

/// The actuators and the break strain of a run, and what they have done to its network.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpringSchedule {
    actuation: Option<Actuation>,
    fracture: Option<Fracture>,
    /// The time (s) the network's actuated rest lengths are at.
    time: f64,
}

impl SpringSchedule {
    /// The schedule of `network` (as loaded: rest lengths `l₀`) with `actuators` and
    /// springs that break past `break_strain`. Sets the actuated rest lengths to `l(0)`
    /// (the initial state: no work).
    pub fn new(
        network: &mut Network,
        actuators: &[Actuator],
        break_strain: Option<f64>,
    ) -> Result<Self, ActuatorError> {
        let mut actuation = match actuators.is_empty() {
            true => None,
            false => Some(Actuation::new(actuators, network)?),
        };
        if let Some(a) = &mut actuation {
            let x = network.initial_positions().to_vec();
            a.apply(network, 0.0, &x);
        }
        Ok(Self {
            actuation,
            fracture: break_strain.map(Fracture::new),
            time: 0.0,
        })
    }

    /// Whether anything changes in time: without actuators or a break strain the time
    /// loop skips every call.
    pub fn is_active(&self) -> bool {
        self.actuation.is_some() || self.fracture.is_some()
    }

    /// Whether some springs are actuated.
    pub fn is_actuated(&self) -> bool {
        self.actuation.is_some()
    }

    /// The actuation, if any.
    pub fn actuation(&self) -> Option<&Actuation> {
        self.actuation.as_ref()
    }

    /// Whether springs can break.
    pub fn breaks(&self) -> bool {
        self.fracture.is_some()
    }

    /// Every break so far, in time order.
    pub fn broken(&self) -> &[Break] {
        self.fracture.as_ref().map_or(&[], |f| f.broken())
    }

    /// The time (s) at which `method`'s forces in the step from `start` to `end` see the
    /// springs (see the module docs).
    pub fn force_time(method: Method, start: f64, end: f64) -> f64 {
        match method {
            Method::ForwardEuler | Method::SymplecticEuler => start,
            _ => end,
        }
    }

    /// Sets the actuated rest lengths to `l(t)` at positions `x` (all DOFs, m); returns
    /// the actuators' work (J), or `None` where nothing changed (no actuator, or already
    /// at `t`).
    pub fn move_to(&mut self, network: &mut Network, t: f64, x: &[f64]) -> Option<f64> {
        let actuation = self.actuation.as_mut()?;
        if t.to_bits() == self.time.to_bits() {
            return None;
        }
        self.time = t;
        Some(actuation.apply(network, t, x))
    }

    /// Breaks the springs strained past the break strain at positions `x` at time `t`
    /// (the end of a step); returns how many broke and the elastic energy they held (J).
    pub fn break_overstrained(&mut self, network: &mut Network, t: f64, x: &[f64]) -> (usize, f64) {
        let actuated = self.actuation.is_some();
        match &mut self.fracture {
            Some(fracture) => fracture.break_overstrained(network, t, x, actuated),
            None => (0, 0.0),
        }
    }

    /// Mends the springs that broke after `t` (s) (see [`Fracture::undo_after`]).
    pub fn undo_after(&mut self, network: &mut Network, t: f64) {
        if let Some(fracture) = &mut self.fracture {
            fracture.undo_after(network, t);
        }
    }

    /// Puts `network` back as it was at `t = 0`: the actuated rest lengths at `l(0)`, every
    /// broken spring mended. The list of breaks stays (for the summary); the schedule is
    /// spent.
    pub fn rewind(&mut self, network: &mut Network) {
        if let Some(fracture) = &self.fracture {
            fracture.mend(network);
        }
        if let Some(actuation) = &mut self.actuation {
            let x = network.initial_positions().to_vec();
            actuation.apply(network, 0.0, &x);
            self.time = 0.0;
        }
    }

    /// Puts `network` back as it was loaded: the actuated rest lengths at `l₀` (not at
    /// `l(0)`, which differ where an actuator's factor at `t = 0` is not 1), every broken
    /// spring mended. What a run hands its caller, and what the pictures'
    /// [`SpringHistory`] starts from (hostile trial 26: a run's own pictures applied the
    /// walker's actuators twice).
    pub fn restore_loaded(&mut self, network: &mut Network) {
        if let Some(fracture) = &self.fracture {
            fracture.mend(network);
        }
        if let Some(actuation) = &self.actuation {
            actuation.restore_loaded(network);
            // At no time's rest lengths now: a later move to any time sets them again.
            self.time = f64::NAN;
        }
    }

    /// A resumed run at time `t` (s): the actuated rest lengths at `t` (their work is in
    /// the resumed state already) and the breaks read back from `broken.csv`.
    pub fn resume(&mut self, network: &mut Network, t: f64, x: &[f64], breaks: Vec<Break>) {
        let _ = self.move_to(network, t, x);
        if let Some(fracture) = &mut self.fracture {
            fracture.restore(network, breaks);
        }
    }
}

/// The springs of a run at any of its times, for its pictures: the actuated rest lengths
/// at `t` and the springs broken by `t`, from the run's actuators and its list of breaks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpringHistory {
    actuation: Option<Actuation>,
    broken: Vec<Break>,
}

impl SpringHistory {
    /// The history of a run of `network` (as loaded, rest lengths `l₀`) with `actuators`
    /// and the breaks `broken` (in time order).
    pub fn new(
        network: &Network,
        actuators: &[Actuator],
        broken: Vec<Break>,
    ) -> Result<Self, ActuatorError> {
        let actuation = match actuators.is_empty() {
            true => None,
            false => Some(Actuation::new(actuators, network)?),
        };
        Ok(Self { actuation, broken })
    }

    /// Whether the springs never changed: then every time's network is the loaded one.
    pub fn is_empty(&self) -> bool {
        self.actuation.is_none() && self.broken.is_empty()
    }

    /// `network` (as loaded) at time `t` (s): borrowed where nothing changed, else a copy
    /// with the actuated rest lengths at `l(t)` and the springs broken by `t` at stiffness
    /// 0.
    pub fn network_at<'a>(&self, network: &'a Network, t: f64) -> Cow<'a, Network> {
        if self.is_empty() {
            return Cow::Borrowed(network);
        }
        let mut at = network.clone();
        if let Some(actuation) = &self.actuation {
            actuation.set_rest_lengths(&mut at, t);
        }
        let springs = at.springs().len();
        for b in self.broken.iter().take_while(|b| b.t <= t) {
            if b.spring < springs {
                at.set_stiffness(b.spring, 0.0)
                    .expect("0 is a valid stiffness");
            }
        }
        Cow::Owned(at)
    }
}
