//! The explicit stability check at a bounded cost: the Gershgorin bound first, a bounded
//! Lanczos refinement only when the bound cannot certify the step.
//!
//! With `A = M^{-1/2} H M^{-1/2}` (projected spring Hessian `H`, free DOFs), symplectic
//! Euler and Verlet are stable for `Δt < 2/ω_max`, `ω_max² = λ_max(A)`. Two cheap facts
//! bracket it:
//!
//! * **Gershgorin** (Golub & Van Loan, *Matrix Computations*, 4th ed., Thm. 7.2.1): every
//!   eigenvalue lies within a row sum `Σⱼ |Aᵢⱼ|` of zero for a positive semidefinite `A`,
//!   so `ω_G = √max_i Σⱼ |Aᵢⱼ| ≥ ω_max`. One pass over the springs, no matrix formed.
//!   A `Δt ≤ 2/ω_G` is stable for certain. On homework network (b) at rest it is exact
//!   (√30 rad/s): each free node's row holds only its own block.
//! * **Lanczos** Ritz values approach `λ_max` from below, so after any number of steps
//!   `ω_L ≤ ω_max`: a `Δt > 2/ω_L` is unstable for certain.
//!
//! [`explicit_check`] computes `ω_G`; only when the run's Δt lies above `2/ω_G` does it
//! spend at most [`CHECK_LANCZOS_STEPS`] Lanczos steps on matrix-free products with the
//! spring blocks computed once ([`MassScaledStiffness`]).

use super::{lanczos, StabilityLimit};
use crate::network::Network;
use crate::physics::spring::{hessian_block, HessianMode};
use serde::{Deserialize, Serialize};

/// Most Lanczos steps of [`explicit_check`] (and of `info`'s spectrum estimates, through
/// [`bounded_max_angular_frequency`]). On the 355² sheet (252,490 free DOFs) 40 steps
/// take ≈ 0.2 s and leave `ω_max` low by < 2e-3 relative (the top of a sheet's spectrum
/// is clustered); the Gershgorin bound is reported beside it.
pub const CHECK_LANCZOS_STEPS: usize = 40;

/// How a [`StabilityLimit`]'s `ω_max` was found (a `summary.json` written before this
/// field existed reads as [`LimitSource::Lanczos`], which it was).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LimitSource {
    /// The Gershgorin bound: `omega_max ≥` the true ω_max, so `dt_crit ≤` the true limit
    /// and every step up to it is stable for certain. Used when it certifies the run's Δt.
    GershgorinBound,
    /// Lanczos iteration: `omega_max ≤` the true ω_max (it converges from below), so
    /// `dt_crit ≥` the true limit; converged to 1e-11 relative, or after the step bound.
    #[default]
    Lanczos,
}

/// The projected spring blocks `H_s` (N/m) at fixed positions, computed once, with the
/// free DOFs' `M^{-1/2}`: the operator `A = M^{-1/2} H M^{-1/2}` for repeated products.
#[derive(Clone, Debug)]
pub struct MassScaledStiffness {
    dim: usize,
    /// `D × D` numbers per spring, row-major.
    blocks: Vec<f64>,
    first: Vec<u32>,
    second: Vec<u32>,
    /// `1/√m` per DOF, 0 on fixed DOFs (so fixed DOFs take no part).
    inverse_sqrt_mass: Vec<f64>,
    /// Free DOFs, increasing.
    free: Vec<usize>,
    scratch_in: Vec<f64>,
    scratch_out: Vec<f64>,
}

impl MassScaledStiffness {
    /// The blocks at positions `x` (all DOFs, m); `None` when a value is non-finite or a
    /// node index does not fit `u32`.
    pub fn new(network: &Network, x: &[f64]) -> Option<Self> {
        let dim = network.dim();
        let springs = network.springs();
        u32::try_from(network.node_count()).ok()?;
        let mut blocks = Vec::with_capacity(springs.len() * dim * dim);
        fn fill<const D: usize>(network: &Network, x: &[f64], blocks: &mut Vec<f64>) {
            let node = |n: usize| -> &[f64; D] { x[n * D..][..D].try_into().expect("whole nodes") };
            for s in network.springs() {
                let h = hessian_block::<D>(
                    s.stiffness,
                    s.rest_length,
                    node(s.i),
                    node(s.j),
                    HessianMode::Projected,
                );
                blocks.extend(h.iter().flatten());
            }
        }
        match dim {
            2 => fill::<2>(network, x, &mut blocks),
            _ => fill::<3>(network, x, &mut blocks),
        }
        if !blocks.iter().all(|v| v.is_finite()) {
            return None;
        }
        let inverse_sqrt_mass = inverse_sqrt_masses(network);
        Some(Self {
            dim,
            blocks,
            first: springs.iter().map(|s| s.i as u32).collect(),
            second: springs.iter().map(|s| s.j as u32).collect(),
            inverse_sqrt_mass,
            free: network.free_dofs().to_vec(),
            scratch_in: vec![0.0; network.dof_count()],
            scratch_out: vec![0.0; network.dof_count()],
        })
    }

    /// Number of free DOFs (the operator's size).
    pub fn size(&self) -> usize {
        self.free.len()
    }

    /// `out = A v` over the free DOFs.
    pub fn apply(&mut self, v: &[f64], out: &mut [f64]) {
        for (&dof, vi) in self.free.iter().zip(v) {
            self.scratch_in[dof] = vi * self.inverse_sqrt_mass[dof];
        }
        self.scratch_out.fill(0.0);
        match self.dim {
            2 => self.spring_products::<2>(),
            _ => self.spring_products::<3>(),
        }
        for (&dof, o) in self.free.iter().zip(out.iter_mut()) {
            *o = self.scratch_out[dof] * self.inverse_sqrt_mass[dof];
        }
    }

    fn spring_products<const D: usize>(&mut self) {
        let (z, y) = (&self.scratch_in, &mut self.scratch_out);
        for ((h, &i), &j) in self
            .blocks
            .chunks_exact(D * D)
            .zip(&self.first)
            .zip(&self.second)
        {
            let (i, j) = (i as usize * D, j as usize * D);
            for a in 0..D {
                let mut hd = 0.0;
                for b in 0..D {
                    hd += h[a * D + b] * (z[i + b] - z[j + b]);
                }
                y[i + a] += hd;
                y[j + a] -= hd;
            }
        }
    }

    /// `(ω_L, steps)`: the Lanczos estimate of `ω_max` (rad/s, from below) after at most
    /// `max_steps` steps, from the same deterministic start as the unbounded estimate.
    pub fn lanczos_omega_max(&mut self, max_steps: usize) -> Option<(f64, usize)> {
        let start = super::start_vector(self.size());
        let (lambda, steps) =
            lanczos::largest_eigenvalue(&start, max_steps, |v, out| self.apply(v, out))?;
        Some((lambda.max(0.0).sqrt(), steps))
    }
}

/// `ω_G = √max_i Σⱼ |Aᵢⱼ|` (rad/s), the Gershgorin bound of `ω_max` (module docs), at
/// positions `x` in one pass over the springs, no spring block stored. Each free node's
/// own block is summed before its absolute values are taken; the coupling blocks are
/// taken spring by spring (a duplicate spring makes the bound no tighter, never wrong).
/// `None` when a block is non-finite or a node index does not fit `u32`.
fn streamed_gershgorin_bound(network: &Network, x: &[f64]) -> Option<f64> {
    fn inner<const D: usize>(network: &Network, x: &[f64], w: &[f64]) -> Option<f64> {
        let nodes = network.node_count();
        // Per node: its own block, its coupling sums, its `1/√m`, its position, each one
        // array (one bounds check a node, not one a number).
        let mut own = vec![[[0.0; D]; D]; nodes];
        let mut coupling = vec![[0.0; D]; nodes];
        let node_w: Vec<[f64; D]> = (0..nodes)
            .map(|n| w[n * D..][..D].try_into().expect("whole nodes"))
            .collect();
        let node = |n: usize| -> &[f64; D] { x[n * D..][..D].try_into().expect("whole nodes") };
        let mut finite = true;
        for s in network.springs() {
            let h = hessian_block::<D>(
                s.stiffness,
                s.rest_length,
                node(s.i),
                node(s.j),
                HessianMode::Projected,
            );
            finite &= h.iter().flatten().all(|v| v.is_finite());
            for (n, m) in [(s.i, s.j), (s.j, s.i)] {
                let own = &mut own[n];
                for a in 0..D {
                    for b in 0..D {
                        own[a][b] += h[a][b];
                    }
                }
                let (coupling, w_m) = (&mut coupling[n], &node_w[m]);
                for a in 0..D {
                    let row: f64 = (0..D).map(|b| h[a][b].abs() * w_m[b]).sum();
                    coupling[a] += row;
                }
            }
        }
        if !finite {
            return None;
        }
        let mut largest: f64 = 0.0;
        for &dof in network.free_dofs() {
            let (n, a) = (dof / D, dof % D);
            let (block, w_n) = (&own[n], &node_w[n]);
            let diagonal: f64 = (0..D).map(|b| block[a][b].abs() * w_n[b]).sum();
            largest = largest.max(w_n[a] * (diagonal + coupling[n][a]));
        }
        Some(largest.sqrt())
    }
    u32::try_from(network.node_count()).ok()?;
    let w = inverse_sqrt_masses(network);
    match network.dim() {
        2 => inner::<2>(network, x, &w),
        _ => inner::<3>(network, x, &w),
    }
}

/// `1/√m` per DOF, 0 on fixed DOFs.
fn inverse_sqrt_masses(network: &Network) -> Vec<f64> {
    let (dim, fixed) = (network.dim(), network.fixed_nodes());
    network
        .dof_masses()
        .iter()
        .enumerate()
        .map(|(dof, m)| {
            if fixed[dof / dim] {
                0.0
            } else {
                m.sqrt().recip()
            }
        })
        .collect()
}

/// The Gershgorin bound `ω_G ≥ ω_max` (rad/s) at positions `x`, in one pass over the
/// springs; `None` when no DOF is free or a value is non-finite.
pub fn max_angular_frequency_bound(network: &Network, x: &[f64]) -> Option<f64> {
    if network.free_dofs().is_empty() {
        return None;
    }
    let bound = streamed_gershgorin_bound(network, x)?;
    bound.is_finite().then_some(bound)
}

/// `ω_max` (rad/s) at `x` by at most `max_steps` Lanczos steps (a value from below), and
/// the steps taken; `None` when no DOF is free or a value is non-finite.
pub fn bounded_max_angular_frequency(
    network: &Network,
    x: &[f64],
    max_steps: usize,
) -> Option<(f64, usize)> {
    if network.free_dofs().is_empty() {
        return None;
    }
    MassScaledStiffness::new(network, x)?.lanczos_omega_max(max_steps)
}

/// The stability limit an explicit run with step `dt` (s) records, at positions `x`:
/// the Gershgorin bound when it certifies `dt` (`dt ≤ 2/ω_G`, one pass over the springs),
/// else at most [`CHECK_LANCZOS_STEPS`] Lanczos steps. `None` when nothing is free or
/// nothing is stiff.
pub fn explicit_check(network: &Network, x: &[f64], dt: f64) -> Option<StabilityLimit> {
    if network.free_dofs().is_empty() {
        return None;
    }
    // The bound streams over the springs; the stored blocks only if Lanczos is needed.
    let bound = streamed_gershgorin_bound(network, x)?;
    if !(bound.is_finite() && bound > 0.0) {
        return None;
    }
    if dt <= 2.0 / bound {
        return Some(StabilityLimit {
            omega_max: bound,
            dt_crit: 2.0 / bound,
            source: LimitSource::GershgorinBound,
        });
    }
    let (omega, _) =
        MassScaledStiffness::new(network, x)?.lanczos_omega_max(CHECK_LANCZOS_STEPS)?;
    (omega > 0.0).then(|| StabilityLimit {
        omega_max: omega,
        dt_crit: 2.0 / omega,
        source: LimitSource::Lanczos,
    })
}

/// The stability limit a divergence message quotes, at positions `x`: Lanczos as
/// [`stability_limit`](super::stability_limit) up to [`INFO_OMEGA_MIN_MAX_DOFS`] free
/// DOFs, above them at most [`CHECK_LANCZOS_STEPS`] steps (a value of ω_max from below,
/// so a `dt_crit` at or above the true one: a failed run's Δt above it was unstable for
/// certain). `None` when nothing is free or nothing is stiff.
pub fn divergence_limit(network: &Network, x: &[f64]) -> Option<StabilityLimit> {
    let free = network.free_dofs().len();
    if free <= INFO_OMEGA_MIN_MAX_DOFS {
        return super::stability_limit(network, x);
    }
    let (omega, _) = bounded_max_angular_frequency(network, x, CHECK_LANCZOS_STEPS)?;
    (omega > 0.0).then(|| StabilityLimit {
        omega_max: omega,
        dt_crit: 2.0 / omega,
        source: LimitSource::Lanczos,
    })
}

impl std::fmt::Display for StabilityLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.source {
            LimitSource::Lanczos => write!(
                f,
                "Δt_crit = 2/ω_max = {:.6} s (ω_max = {:.6} rad/s)",
                self.dt_crit, self.omega_max
            ),
            LimitSource::GershgorinBound => write!(
                f,
                "Δt ≤ {:.6} s is stable for certain (2/ω_bound, the Gershgorin bound ω_max ≤ \
                 {:.6} rad/s, which certified this run's Δt; `springnet info` estimates ω_max)",
                self.dt_crit, self.omega_max
            ),
        }
    }
}

/// `ω_min` (rad/s) at `x` by at most `max_steps` steps of shift-invert Lanczos on a
/// sparse Cholesky factorisation of the projected Hessian over the free DOFs (the
/// largest eigenvalue of `M^{1/2} H⁻¹ M^{1/2}` is `1/ω_min²`; its Ritz value approaches
/// from below, so the estimate approaches ω_min from above), and the steps taken.
/// `Some((0.0, 0))` when that Hessian is singular (a mechanism, a part tied to nothing);
/// `None` when no DOF is free or a value is non-finite.
pub fn bounded_min_angular_frequency(
    network: &Network,
    x: &[f64],
    max_steps: usize,
) -> Option<(f64, usize)> {
    let free = network.free_dofs();
    let (pattern, values) = super::stiffness_matrix(network, x)?;
    let mut cholesky = crate::solve::SparseCholesky::try_new(&pattern).ok()?;
    if cholesky.factorize(&pattern, &values).is_err() {
        return Some((0.0, 0));
    }
    let sqrt_mass: Vec<f64> = free
        .iter()
        .map(|&dof| network.dof_masses()[dof].sqrt())
        .collect();
    let apply = |v: &[f64], out: &mut [f64]| {
        for ((o, vi), s) in out.iter_mut().zip(v).zip(&sqrt_mass) {
            *o = vi * s;
        }
        cholesky.solve_in_place(out);
        for (o, s) in out.iter_mut().zip(&sqrt_mass) {
            *o *= s;
        }
    };
    let (inverse, steps) =
        lanczos::largest_eigenvalue(&super::start_vector(free.len()), max_steps, apply)?;
    Some((
        if inverse > 0.0 {
            inverse.sqrt().recip()
        } else {
            0.0
        },
        steps,
    ))
}

/// Free DOFs above which `info` leaves ω_min out unless asked (`springnet info --full`):
/// the shift-invert needs a sparse Cholesky factorisation, ≈ 2–3 s at 250,000 free DOFs
/// on one core, where the rest of `info` takes < 1 s.
pub const INFO_OMEGA_MIN_MAX_DOFS: usize = 100_000;

/// `info`'s Lanczos estimates above its dense limit: `(how, ω_min, ω_max)`, each by at
/// most [`CHECK_LANCZOS_STEPS`] steps so that `info` stays fast on large networks; ω_min
/// only up to [`INFO_OMEGA_MIN_MAX_DOFS`] free DOFs unless `full_spectrum`. `how` says
/// how many steps each took, whether it stopped at the bound (then ω_max is low and ω_min
/// high by an unknown amount: 4.5e-4 relative for ω_max on the 355² sheet), the Gershgorin
/// bound that brackets ω_max from above, and whether ω_min was left out.
pub fn info_estimates(
    network: &Network,
    x: &[f64],
    full_spectrum: bool,
) -> (String, Option<f64>, Option<f64>) {
    let limit = CHECK_LANCZOS_STEPS;
    let free = network.free_dofs().len();
    let mut operator = MassScaledStiffness::new(network, x);
    let max = operator.as_mut().and_then(|a| a.lanczos_omega_max(limit));
    let bound = streamed_gershgorin_bound(network, x);
    let with_min = full_spectrum || free <= INFO_OMEGA_MIN_MAX_DOFS;
    let min = with_min
        .then(|| bounded_min_angular_frequency(network, x, limit))
        .flatten();
    let state = |steps: usize| {
        if steps >= limit {
            format!("stopped at {limit} steps, not converged")
        } else {
            format!("converged in {steps} steps")
        }
    };
    let mut how = String::from("Lanczos");
    if let Some((_, steps)) = max {
        how += &format!(" ({}", state(steps));
        if let Some(bound) = bound.filter(|b| b.is_finite()) {
            how += &format!("; ω_max ≤ {bound:.6} rad/s by Gershgorin");
        }
        how += ")";
    }
    if with_min {
        how += ", shift-invert for ω_min";
        if let Some((_, steps)) = min.filter(|(_, steps)| *steps > 0) {
            how += &format!(" ({})", state(steps));
        }
    } else {
        how += &format!(
            "; ω_min left out above {INFO_OMEGA_MIN_MAX_DOFS} free DOFs (a sparse \
             factorisation): `springnet info --full` computes it"
        );
    }
    (how, min.map(|m| m.0), max.map(|m| m.0))
}

#[cfg(test)]
mod tests {
    use super::{hessian_block, inverse_sqrt_masses, streamed_gershgorin_bound, HessianMode};
    use crate::network::Network;

    /// The bound as it was first written, every number indexed in flat arrays.
    fn flat_gershgorin_bound<const D: usize>(network: &Network, x: &[f64]) -> Option<f64> {
        let w = inverse_sqrt_masses(network);
        let nodes = network.node_count();
        let mut own = vec![0.0; nodes * D * D];
        let mut coupling = vec![0.0; nodes * D];
        let node = |n: usize| -> &[f64; D] { x[n * D..][..D].try_into().expect("whole nodes") };
        let mut finite = true;
        for s in network.springs() {
            let h = hessian_block::<D>(
                s.stiffness,
                s.rest_length,
                node(s.i),
                node(s.j),
                HessianMode::Projected,
            );
            finite &= h.iter().flatten().all(|v| v.is_finite());
            for (n, m) in [(s.i, s.j), (s.j, s.i)] {
                for a in 0..D {
                    for b in 0..D {
                        own[n * D * D + a * D + b] += h[a][b];
                    }
                }
                for a in 0..D {
                    let row: f64 = (0..D).map(|b| h[a][b].abs() * w[m * D + b]).sum();
                    coupling[n * D + a] += row;
                }
            }
        }
        if !finite {
            return None;
        }
        let mut largest: f64 = 0.0;
        for &dof in network.free_dofs() {
            let (n, a) = (dof / D, dof % D);
            let block = &own[n * D * D..][..D * D];
            let diagonal: f64 = (0..D).map(|b| block[a * D + b].abs() * w[n * D + b]).sum();
            largest = largest.max(w[dof] * (diagonal + coupling[dof]));
        }
        Some(largest.sqrt())
    }

    /// The per-node arrays give the flat arrays' bound to the bit: random 2D and 3D
    /// networks, stretched and compressed, with fixed nodes, duplicate springs and masses
    /// of every size.
    #[test]
    fn per_node_arrays_give_the_flat_bound() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut compared = 0;
        for case in 0..500 {
            let dim = 2 + case % 2;
            let nodes = 2 + (next() % 30) as usize;
            let positions: Vec<f64> = (0..nodes * dim)
                .map(|_| (next() % 1000) as f64 * 1e-3 - 0.5)
                .collect();
            let springs: Vec<(usize, usize, f64)> = (0..(next() % 60) as usize)
                .filter_map(|_| {
                    let (i, j) = (
                        (next() % nodes as u64) as usize,
                        (next() % nodes as u64) as usize,
                    );
                    let stiffness = 0.1 + (next() % 10_000) as f64 * 0.37;
                    (i != j).then_some((i, j, stiffness))
                })
                .collect();
            let masses: Vec<f64> = (0..nodes).map(|_| 1e-3 + (next() % 100) as f64).collect();
            let fixed: Vec<usize> = (0..nodes).filter(|_| next() % 4 == 0).collect();
            let Ok(network) = Network::new(
                dim,
                positions.clone(),
                &springs,
                masses,
                &fixed,
                vec![0.0; dim],
            ) else {
                continue; // two nodes at one place
            };
            // Moved positions: some springs stretched, some compressed.
            let x: Vec<f64> = positions
                .iter()
                .map(|p| p * (0.8 + (next() % 400) as f64 * 1e-3))
                .collect();
            let flat = match dim {
                2 => flat_gershgorin_bound::<2>(&network, &x),
                _ => flat_gershgorin_bound::<3>(&network, &x),
            };
            let streamed = streamed_gershgorin_bound(&network, &x);
            assert_eq!(
                streamed.map(f64::to_bits),
                flat.map(f64::to_bits),
                "case {case}"
            );
            compared += 1;
        }
        assert!(compared > 300, "{compared}");
    }
}
