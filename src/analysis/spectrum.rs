//! How fast the network can oscillate: natural frequencies and the explicit stability
//! limit.

use super::*;

/// The explicit stability limit at a state.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct StabilityLimit {
    /// The largest natural angular frequency (rad/s).
    pub omega_max: f64,
    /// `2/ω_max` (s): symplectic Euler and Verlet are stable below it.
    pub dt_crit: f64,
    /// Whether `omega_max` is the Gershgorin bound (above the true value) or a Lanczos
    /// estimate (from below).
    #[serde(default)]
    pub source: bounded_spectrum::LimitSource,
}

/// Most Lanczos steps of an eigenvalue estimate.
pub const LANCZOS_MAX_STEPS: usize = 150;
/// The Lanczos basis may hold at most this many numbers (8 bytes each): fewer steps on
/// very large networks.
const LANCZOS_BASIS_BUDGET: usize = 50_000_000;

/// `Δt_crit = 2/ω_max` at positions `x` (all DOFs, m), `ω_max²` being the largest
/// eigenvalue of `M^{-1/2} H M^{-1/2}` over the free DOFs with the projected spring
/// Hessian `H` (the exact one where springs are stretched). `None` when nothing is free
/// or nothing is stiff.
pub fn stability_limit(network: &Network, x: &[f64]) -> Option<StabilityLimit> {
    let omega_max = max_angular_frequency(network, x)?;
    (omega_max > 0.0).then(|| StabilityLimit {
        omega_max,
        dt_crit: 2.0 / omega_max,
        source: bounded_spectrum::LimitSource::Lanczos,
    })
}

/// `ω_max` (rad/s) at positions `x`: the square root of the largest eigenvalue of
/// `M^{-1/2} H M^{-1/2}` (projected Hessian, free DOFs) by Lanczos iteration on
/// matrix-free Hessian products, from a deterministic start. The Ritz value approaches
/// `ω_max²` from below; it stops when it changes by less than 1e-11 relative.
/// `None` when no DOF is free or a value is non-finite.
pub fn max_angular_frequency(network: &Network, x: &[f64]) -> Option<f64> {
    let steps = lanczos_steps(network.free_dofs().len());
    bounded_spectrum::bounded_max_angular_frequency(network, x, steps).map(|(omega, _)| omega)
}

/// `ω_min` (rad/s) at positions `x`: one over the square root of the largest eigenvalue of
/// `M^{1/2} H⁻¹ M^{1/2}` (shift-invert Lanczos on a sparse Cholesky factorisation of the
/// projected Hessian over the free DOFs). `Some(0.0)` when that Hessian is singular (a
/// mechanism, a part tied to nothing); `None` when no DOF is free or a value is
/// non-finite.
pub fn min_angular_frequency(network: &Network, x: &[f64]) -> Option<f64> {
    let steps = lanczos_steps(network.free_dofs().len());
    bounded_spectrum::bounded_min_angular_frequency(network, x, steps).map(|(omega, _)| omega)
}

/// A guaranteed upper bound (rad/s) of `ω_max` at positions `x`: the square root of the
/// largest Gershgorin row sum `Σⱼ |Aᵢⱼ|` of `A = M^{-1/2} H M^{-1/2}` (projected Hessian,
/// free DOFs). So `2/ω_bound ≤ Δt_crit`: a step that symplectic Euler and Verlet take
/// stably whatever the eigenvalue estimate's error. `None` when no DOF is free or a value
/// is non-finite.
pub fn max_angular_frequency_bound(network: &Network, x: &[f64]) -> Option<f64> {
    bounded_spectrum::max_angular_frequency_bound(network, x)
}

/// The projected Hessian over the free DOFs at `x` (N/m), lower triangle in its pattern;
/// `None` when no DOF is free or a value is non-finite.
pub(super) fn stiffness_matrix(
    network: &Network,
    x: &[f64],
) -> Option<(crate::physics::assembly::HessianPattern, Vec<f64>)> {
    if network.free_dofs().is_empty() {
        return None;
    }
    let pattern = crate::physics::assembly::HessianPattern::new(network);
    let mut values = vec![0.0; pattern.nnz()];
    pattern.fill(network, x, 0.0, HessianMode::Projected, &mut values);
    values
        .iter()
        .all(|v| v.is_finite())
        .then_some((pattern, values))
}

/// Lanczos steps for an operator of size `n`: [`LANCZOS_MAX_STEPS`], fewer where the
/// basis would outgrow its memory budget.
pub(super) fn lanczos_steps(n: usize) -> usize {
    (LANCZOS_BASIS_BUDGET / n.max(1)).clamp(20, LANCZOS_MAX_STEPS)
}

/// A deterministic, mode-rich start vector: xorshift values in [−1, 1].
pub(super) fn start_vector(n: usize) -> Vec<f64> {
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    (0..n)
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}
