//! Breaking springs: a spring whose strain `|ε|` exceeds `break_strain` at the end of a
//! step breaks for good.
//!
//! A broken spring keeps its place in every pattern (the Hessian's, the gather kernel's)
//! with stiffness 0, so nothing is rebuilt: its force, Hessian and energy are zero from
//! then on. The elastic energy it held, `½ k l ε²` at the break, leaves the network;
//! `energy.csv` counts it as `fracture`, so the energy bookkeeping still closes.

use super::spring;
use crate::network::Network;
use serde::{Deserialize, Serialize};

/// One spring that broke.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Break {
    /// The spring (0-based, in springs-file order).
    pub spring: usize,
    /// When: the end of the step at which its strain first exceeded `break_strain` (s).
    pub t: f64,
    /// Its strain `ε` then (signed: negative in compression).
    pub strain: f64,
}

/// Springs break past `break_strain`; the breaks so far, in the order they happened.
#[derive(Clone, Debug, PartialEq)]
pub struct Fracture {
    break_strain: f64,
    broken: Vec<Break>,
    /// Each broken spring's stiffness before it broke (N), for [`Fracture::undo_after`].
    stiffness: Vec<f64>,
}

impl Fracture {
    /// Springs will break at `|ε| > break_strain` (finite, > 0, checked by the scenario).
    pub fn new(break_strain: f64) -> Self {
        Self {
            break_strain,
            broken: Vec::new(),
            stiffness: Vec::new(),
        }
    }

    /// The strain past which a spring breaks.
    pub fn break_strain(&self) -> f64 {
        self.break_strain
    }

    /// Every break so far, in time order (springs that broke in the same step in spring
    /// order).
    pub fn broken(&self) -> &[Break] {
        &self.broken
    }

    /// Breaks every unbroken spring of `network` with `|ε| > break_strain` at positions
    /// `x` (all DOFs, m) at time `t` (s): its stiffness becomes 0. Returns how many broke
    /// and the elastic energy they held (J).
    pub fn break_overstrained(&mut self, network: &mut Network, t: f64, x: &[f64]) -> (usize, f64) {
        let before = self.broken.len();
        match network.dim() {
            2 => self.find::<2>(network, t, x),
            _ => self.find::<3>(network, t, x),
        }
        let mut released = 0.0;
        for b in &self.broken[before..] {
            let s = network.springs()[b.spring];
            released += 0.5 * s.stiffness * s.rest_length * b.strain * b.strain;
            self.stiffness.push(s.stiffness);
            network
                .set_stiffness(b.spring, 0.0)
                .expect("0 is a valid stiffness");
        }
        (self.broken.len() - before, released)
    }

    fn find<const D: usize>(&mut self, network: &Network, t: f64, x: &[f64]) {
        let node = |n: usize| -> &[f64; D] { x[n * D..][..D].try_into().expect("whole nodes") };
        let limit = self.break_strain;
        for (index, s) in network.springs().iter().enumerate() {
            if s.stiffness == 0.0 {
                continue;
            }
            let strain = spring::strain::<D>(s.rest_length, node(s.i), node(s.j));
            // NaN compares false: a non-finite state is the time loop's to report.
            if strain.abs() > limit {
                self.broken.push(Break {
                    spring: index,
                    t,
                    strain,
                });
            }
        }
    }

    /// Breaks `breaks` again, as read back from `broken.csv` by a resumed run: the
    /// springs' stiffness becomes 0 and they are the breaks so far.
    pub fn restore(&mut self, network: &mut Network, breaks: Vec<Break>) {
        self.stiffness.clear();
        for b in &breaks {
            self.stiffness.push(network.springs()[b.spring].stiffness);
            network
                .set_stiffness(b.spring, 0.0)
                .expect("0 is a valid stiffness");
        }
        self.broken = breaks;
    }

    /// Gives every broken spring of `network` its stiffness back (the list of breaks
    /// stays): the network as it was before any broke.
    pub fn mend(&self, network: &mut Network) {
        for (b, &stiffness) in self.broken.iter().zip(&self.stiffness) {
            network
                .set_stiffness(b.spring, stiffness)
                .expect("the stiffness it had");
        }
    }

    /// Mends the springs that broke after time `t` (s): a step that failed for good, and
    /// whose state was put back, did not happen.
    pub fn undo_after(&mut self, network: &mut Network, t: f64) {
        while self.broken.last().is_some_and(|b| b.t > t) {
            let (b, stiffness) = (self.broken.pop(), self.stiffness.pop());
            if let (Some(b), Some(stiffness)) = (b, stiffness) {
                network
                    .set_stiffness(b.spring, stiffness)
                    .expect("the stiffness it had");
            }
        }
    }
}
