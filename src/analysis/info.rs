//! What `springnet info` reports: counts, every natural frequency (dense up to
//! [`DENSE_EIGEN_MAX`] free DOFs) and Δt advice. The warnings are
//! [`crate::warnings`]' (the loader's list), shared with `check` and `run`.

use super::*;

/// Free DOFs up to which [`info`] computes every natural frequency densely.
pub const DENSE_EIGEN_MAX: usize = 1000;

/// What `springnet info` reports about a network at its initial state.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NetworkInfo {
    /// 2 or 3.
    pub dim: usize,
    /// Nodes.
    pub nodes: usize,
    /// Fixed nodes.
    pub fixed_nodes: usize,
    /// Springs.
    pub springs: usize,
    /// Free DOFs.
    pub free_dofs: usize,
    /// Total mass of all nodes (kg).
    pub total_mass: f64,
    /// The shortest spring: index and rest length (m).
    pub shortest_spring: Option<(usize, f64)>,
    /// The longest spring: index and rest length (m).
    pub longest_spring: Option<(usize, f64)>,
    /// The springs that start strained (rest lengths from the springs file's 4th column):
    /// `None` when every spring starts at its rest length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prestrain: Option<Prestrain>,
    /// How the frequencies were found: `dense`, or Lanczos above 1,000 free DOFs.
    pub frequencies_by: String,
    /// Smallest natural angular frequency (rad/s); 0 when the stiffness is singular.
    pub omega_min: Option<f64>,
    /// Largest natural angular frequency (rad/s).
    pub omega_max: Option<f64>,
    /// Shortest period `2π/ω_max` (s).
    pub period_min: Option<f64>,
    /// Longest period `2π/ω_min` (s); `None` if `ω_min` is 0 or unknown.
    pub period_max: Option<f64>,
    /// `2/ω_max` (s): the explicit stability limit.
    pub dt_crit: Option<f64>,
    /// `2/ω_bound` (s) with the Gershgorin bound `ω_bound ≥ ω_max`: a step that is stable
    /// for symplectic Euler and Verlet for certain.
    pub dt_safe: Option<f64>,
    /// `T_min / 20` (s): a step that resolves the fastest oscillation.
    pub dt_suggested: Option<f64>,
    /// Whether the stiffness matrix is singular at t = 0 (`ω_min ≤ 10⁻⁶ ω_max`): a
    /// mechanism, unless a warning (a direction with no stiffness, a loose part)
    /// explains it.
    pub stiffness_singular: bool,
}

/// Springs that start away from their rest length.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Prestrain {
    /// Springs that start stretched (`ε > 0`).
    pub stretched: usize,
    /// Springs that start compressed (`ε < 0`).
    pub compressed: usize,
    /// The spring of the largest `|ε|`, and its `ε`.
    pub largest: (usize, f64),
}

/// The springs of `network` that start strained, if any.
pub fn prestrain(network: &Network) -> Option<Prestrain> {
    let x = network.initial_positions();
    let dim = network.dim();
    let mut found = Prestrain {
        stretched: 0,
        compressed: 0,
        largest: (0, 0.0),
    };
    for (index, s) in network.springs().iter().enumerate() {
        let strain = s.strain_at(x, dim);
        // Lengths computed from the same coordinates differ from the 4th column's by
        // rounding only: that is at rest.
        if strain.abs() <= 1e-12 {
            continue;
        }
        match strain > 0.0 {
            true => found.stretched += 1,
            false => found.compressed += 1,
        }
        if strain.abs() > found.largest.1.abs() {
            found.largest = (index, strain);
        }
    }
    (found.stretched + found.compressed > 0).then_some(found)
}

/// The natural frequencies and stability limit of `network` at its initial positions
/// (projected Hessian, which is exact there when every spring starts at its rest length or
/// stretched; a compressed spring's negative geometric stiffness is left out), at a bounded cost
/// ([`bounded_spectrum::info_estimates`]).
pub fn info(network: &Network) -> NetworkInfo {
    info_with(network, false)
}

/// [`info`]; with `full_spectrum`, ω_min also above
/// [`bounded_spectrum::INFO_OMEGA_MIN_MAX_DOFS`] free DOFs.
pub fn info_with(network: &Network, full_spectrum: bool) -> NetworkInfo {
    let x = network.initial_positions();
    let springs = network.springs();
    let by_length = |pick: fn(f64, f64) -> bool| {
        springs
            .iter()
            .enumerate()
            .map(|(k, s)| (k, s.rest_length))
            .reduce(|a, b| if pick(b.1, a.1) { b } else { a })
    };
    let free = network.free_dofs().len();
    let (frequencies_by, omega_min, omega_max) = if free == 0 {
        ("none (no free DOF)".to_string(), None, None)
    } else if free <= DENSE_EIGEN_MAX {
        let eigenvalues = dense_mass_scaled_eigenvalues(network, x);
        let clamp = |l: f64| l.max(0.0).sqrt();
        (
            "dense".to_string(),
            eigenvalues.first().copied().map(clamp),
            eigenvalues.last().copied().map(clamp),
        )
    } else {
        bounded_spectrum::info_estimates(network, x, full_spectrum)
    };
    let positive = |w: Option<f64>| w.filter(|w| *w > 0.0);
    let tau = std::f64::consts::TAU;
    let omega_scale = omega_max.unwrap_or(0.0);
    NetworkInfo {
        dim: network.dim(),
        nodes: network.node_count(),
        fixed_nodes: network.fixed_nodes().iter().filter(|f| **f).count(),
        springs: springs.len(),
        free_dofs: free,
        total_mass: network.node_masses().iter().sum(),
        shortest_spring: by_length(|a, b| a < b),
        longest_spring: by_length(|a, b| a > b),
        prestrain: prestrain(network),
        frequencies_by,
        omega_min,
        omega_max,
        period_min: positive(omega_max).map(|w| tau / w),
        period_max: positive(omega_min.filter(|w| *w > 1e-6 * omega_scale)).map(|w| tau / w),
        dt_crit: positive(omega_max).map(|w| 2.0 / w),
        dt_safe: positive(max_angular_frequency_bound(network, x)).map(|w| 2.0 / w),
        dt_suggested: positive(omega_max).map(|w| tau / w / 20.0),
        stiffness_singular: omega_min.is_some_and(|w| w <= 1e-6 * omega_scale),
    }
}

/// Eigenvalues (ascending, (rad/s)²) of `M^{-1/2} H M^{-1/2}` over the free DOFs, dense.
pub(super) fn dense_mass_scaled_eigenvalues(network: &Network, x: &[f64]) -> Vec<f64> {
    let free = network.free_dofs();
    let n = free.len();
    let mut matrix = faer::Mat::<f64>::zeros(n, n);
    let mut z = vec![0.0; network.dof_count()];
    let mut column = vec![0.0; network.dof_count()];
    let scale: Vec<f64> = free
        .iter()
        .map(|&d| network.dof_masses()[d].sqrt().recip())
        .collect();
    for (j, &dof) in free.iter().enumerate() {
        z.fill(0.0);
        z[dof] = scale[j];
        column.fill(0.0);
        add_hessian_product(network, x, HessianMode::Projected, &z, &mut column);
        for (i, &row) in free.iter().enumerate() {
            matrix[(i, j)] = column[row] * scale[i];
        }
    }
    matrix
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap_or_default()
}
