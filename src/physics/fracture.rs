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

/// The nodes that no support holds once broken springs are left out: each part joined by
/// unbroken springs that has no node with a held DOF, and that some spring joined to the
/// rest before it broke (a node that never had a spring is not torn off). In node order.
pub fn torn_off_nodes(network: &Network) -> Vec<usize> {
    let n = network.node_count();
    let part = network.parts(|s| s.stiffness > 0.0);
    let mut had_spring = vec![false; n];
    for s in network.springs() {
        had_spring[s.i] = true;
        had_spring[s.j] = true;
    }
    let dim = network.dim();
    let mut held = vec![false; n];
    for node in 0..n {
        held[part[node]] |=
            network.free_index()[node * dim..(node + 1) * dim].contains(&crate::network::FIXED_DOF);
    }
    (0..n)
        .filter(|&node| had_spring[node] && !held[part[node]])
        .collect()
}

/// Springs break past `break_strain`; the breaks so far, in the order they happened.
#[derive(Clone, Debug, PartialEq)]
pub struct Fracture {
    break_strain: f64,
    broken: Vec<Break>,
    /// Each broken spring's stiffness before it broke (N), for [`Fracture::undo_after`].
    stiffness: Vec<f64>,
    /// The positions of the last check of every spring (empty before the first).
    checked: Vec<f64>,
    /// The least distance (m) of any unbroken spring's length from its breaking lengths
    /// `l (1 ± break_strain)` at that check: until the nodes have moved by half of it, no
    /// spring can break, and the check of every spring is skipped.
    slack: f64,
}

impl Fracture {
    /// Springs will break at `|ε| > break_strain` (finite, > 0, checked by the scenario).
    pub fn new(break_strain: f64) -> Self {
        Self {
            break_strain,
            broken: Vec::new(),
            stiffness: Vec::new(),
            checked: Vec::new(),
            slack: 0.0,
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
    ///
    /// `rest_lengths_changed` says whether any rest length changed since the last call
    /// (actuators): if none did and no node has moved by half the slack of the last full
    /// check since it, no spring can have reached a breaking length (each end of a spring
    /// moved less than that), and the springs are not looked at. Either way the breaks are
    /// exactly those of a check of every spring.
    pub fn break_overstrained(
        &mut self,
        network: &mut Network,
        t: f64,
        x: &[f64],
        rest_lengths_changed: bool,
    ) -> (usize, f64) {
        let dim = network.dim();
        if !rest_lengths_changed && self.checked.len() == x.len() {
            let moved = largest_move(&self.checked, x, dim);
            // NaN (a non-finite state) fails the test: then every spring is checked.
            if 2.0 * moved < self.slack {
                return (0, 0.0);
            }
        }
        let before = self.broken.len();
        self.slack = match dim {
            2 => self.find::<2>(network, t, x),
            _ => self.find::<3>(network, t, x),
        };
        self.checked.clear();
        self.checked.extend_from_slice(x);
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

    /// Records the breaks at `x`; returns the least slack (m) of the springs that hold.
    fn find<const D: usize>(&mut self, network: &Network, t: f64, x: &[f64]) -> f64 {
        let node = |n: usize| -> &[f64; D] { x[n * D..][..D].try_into().expect("whole nodes") };
        let limit = self.break_strain;
        let mut slack = f64::INFINITY;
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
            } else {
                // The length's distance to l (1 ± limit), less a rounding margin.
                let margin = (limit - strain.abs()) * s.rest_length;
                slack = slack.min(margin - 1e-12 * s.rest_length);
            }
        }
        slack
    }

    /// Forgets the last full check: the next call looks at every spring.
    fn recheck(&mut self) {
        self.checked.clear();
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
        self.recheck();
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
        self.recheck();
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

/// The largest distance (m) a node moved from `before` to `now` (flat positions of
/// `dim` coordinates per node).
fn largest_move(before: &[f64], now: &[f64], dim: usize) -> f64 {
    let squared = before
        .chunks_exact(dim)
        .zip(now.chunks_exact(dim))
        .map(|(a, b)| a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>())
        .fold(0.0, |m: f64, d| if d > m || d.is_nan() { d } else { m });
    squared.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::default_gravity;

    #[test]
    fn skipping_checks_finds_exactly_the_breaks_of_checking_every_spring() {
        // A chain of 20 springs stretched a little more at each of 400 steps, unevenly
        // (spring k by (1 + k/20) per step) and with a wobble: one fracture checks every
        // spring every step, the other skips while the nodes cannot have moved far
        // enough. Their breaks must be the same, step for step.
        let n = 21;
        let x0: Vec<f64> = (0..n).flat_map(|k| [k as f64, 0.0]).collect();
        let springs: Vec<(usize, usize, f64)> = (0..n - 1).map(|k| (k, k + 1, 10.0)).collect();
        let network = Network::new(
            2,
            x0.clone(),
            &springs,
            vec![1.0; n],
            &[0],
            default_gravity(2),
        )
        .unwrap();
        let (mut every, mut skipping) = (network.clone(), network);
        let (mut a, mut b) = (Fracture::new(0.05), Fracture::new(0.05));
        let mut skipped = 0;
        for step in 1..=400 {
            let t = step as f64 * 0.01;
            let mut x = x0.clone();
            let mut offset = 0.0;
            for k in 1..n {
                let stretch = 1e-4 * step as f64 * (1.0 + k as f64 / 20.0);
                offset += stretch + 1e-3 * (0.7 * t * k as f64).sin();
                x[2 * k] += offset;
            }
            let full = a.break_overstrained(&mut every, t, &x, true);
            let before = b.checked.clone();
            let part = b.break_overstrained(&mut skipping, t, &x, false);
            skipped += usize::from(b.checked == before);
            assert_eq!(full.0, part.0, "step {step}");
            assert_eq!(full.1.to_bits(), part.1.to_bits(), "step {step}");
            assert_eq!(a.broken(), b.broken(), "step {step}");
        }
        assert!(a.broken().len() > 5, "{:?}", a.broken());
        assert!(skipped > 100, "the skip was used: {skipped} steps");
    }
}
