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
    })
}

/// `ω_max` (rad/s) at positions `x`: the square root of the largest eigenvalue of
/// `M^{-1/2} H M^{-1/2}` (projected Hessian, free DOFs) by Lanczos iteration on
/// matrix-free Hessian products, from a deterministic start. The Ritz value approaches
/// `ω_max²` from below; it stops when it changes by less than 1e-11 relative.
/// `None` when no DOF is free or a value is non-finite.
pub fn max_angular_frequency(network: &Network, x: &[f64]) -> Option<f64> {
    let free = network.free_dofs();
    if free.is_empty() {
        return None;
    }
    let inverse_sqrt_mass: Vec<f64> = free
        .iter()
        .map(|&dof| network.dof_masses()[dof].sqrt().recip())
        .collect();
    let mut z = vec![0.0; network.dof_count()];
    let mut product = vec![0.0; network.dof_count()];
    let apply = |v: &[f64], out: &mut [f64]| {
        for ((&dof, vi), s) in free.iter().zip(v).zip(&inverse_sqrt_mass) {
            z[dof] = vi * s;
        }
        product.fill(0.0);
        add_hessian_product(network, x, HessianMode::Projected, &z, &mut product);
        for ((&dof, o), s) in free.iter().zip(out.iter_mut()).zip(&inverse_sqrt_mass) {
            *o = product[dof] * s;
        }
    };
    let (lambda, _) =
        lanczos::largest_eigenvalue(&start_vector(free.len()), lanczos_steps(free.len()), apply)?;
    Some(lambda.max(0.0).sqrt())
}

/// `ω_min` (rad/s) at positions `x`: one over the square root of the largest eigenvalue of
/// `M^{1/2} H⁻¹ M^{1/2}` (shift-invert Lanczos on a sparse Cholesky factorisation of the
/// projected Hessian over the free DOFs). `Some(0.0)` when that Hessian is singular (a
/// mechanism, a part tied to nothing); `None` when no DOF is free or a value is
/// non-finite.
pub fn min_angular_frequency(network: &Network, x: &[f64]) -> Option<f64> {
    let free = network.free_dofs();
    let (pattern, values) = stiffness_matrix(network, x)?;
    let mut cholesky = crate::solve::SparseCholesky::try_new(&pattern).ok()?;
    if cholesky.factorize(&pattern, &values).is_err() {
        return Some(0.0);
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
    let (inverse, _) =
        lanczos::largest_eigenvalue(&start_vector(free.len()), lanczos_steps(free.len()), apply)?;
    Some(if inverse > 0.0 {
        inverse.sqrt().recip()
    } else {
        0.0
    })
}

/// A guaranteed upper bound (rad/s) of `ω_max` at positions `x`: the square root of the
/// largest Gershgorin row sum `Σⱼ |Aᵢⱼ|` of `A = M^{-1/2} H M^{-1/2}` (projected Hessian,
/// free DOFs). So `2/ω_bound ≤ Δt_crit`: a step that symplectic Euler and Verlet take
/// stably whatever the eigenvalue estimate's error. `None` when no DOF is free or a value
/// is non-finite.
pub fn max_angular_frequency_bound(network: &Network, x: &[f64]) -> Option<f64> {
    let free = network.free_dofs();
    let (pattern, values) = stiffness_matrix(network, x)?;
    let inverse_sqrt_mass: Vec<f64> = free
        .iter()
        .map(|&dof| network.dof_masses()[dof].sqrt().recip())
        .collect();
    let symbolic = pattern.symbolic();
    let mut row_sums = vec![0.0; free.len()];
    for column in 0..free.len() {
        let range = symbolic.col_range(column);
        for (&row, &value) in symbolic.row_idx()[range.clone()].iter().zip(&values[range]) {
            let entry = (value * inverse_sqrt_mass[row] * inverse_sqrt_mass[column]).abs();
            row_sums[row] += entry;
            if row != column {
                row_sums[column] += entry;
            }
        }
    }
    let largest = row_sums.iter().copied().fold(0.0, f64::max);
    largest.is_finite().then(|| largest.sqrt())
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
