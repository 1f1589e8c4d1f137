//! What a run's numbers mean: energies, the static equilibrium and the explicit
//! stability limit.
//!
//! * Energies (J): kinetic `½ Σ m v²`, elastic `Σ ½ k l ε²` and gravitational `−Σ m g·x`
//!   (zero at `x = 0`); their sum is the total, which an undamped continuous network
//!   conserves. Damping removes `State::dissipated`.
//! * The static equilibrium minimises `E(x) − f_ext·x` by Levenberg-damped Newton
//!   ([`NewtonSolver::solve_regularized`]); the energy above it, `E₀ − E_eq`, is what a
//!   run has available to lose.
//! * The explicit stability limit is `Δt_crit = 2/ω_max`, with `ω_max²` the largest
//!   eigenvalue of the mass-scaled Hessian `M^{-1/2} ∇²E M^{-1/2}` over the free DOFs,
//!   found by Lanczos iteration on Hessian-vector products; `ω_min` by shift-invert
//!   Lanczos on a sparse Cholesky factorisation.

use crate::integrate::State;
use crate::network::Network;
use crate::physics::assembly::{add_hessian_product, elastic_energy, gravity_energy};
use crate::physics::HessianMode;
use crate::solve::{
    IncrementalPotential, LinearSolveError, NewtonError, NewtonSettings, NewtonSolver,
};
use serde::Serialize;
use thiserror::Error;

pub mod bounded_spectrum;
mod lanczos;

/// The energies of a state (J).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct Energies {
    /// `½ Σ m v²`.
    pub kinetic: f64,
    /// `Σ ½ k l ε²`.
    pub elastic: f64,
    /// `−Σ m g·x`.
    pub gravity: f64,
    /// Removed by damping since `t = 0`.
    pub dissipated: f64,
}

impl Energies {
    /// The energies of `state`.
    pub fn of(network: &Network, state: &State) -> Self {
        Self {
            kinetic: kinetic_energy(network, &state.velocities),
            elastic: elastic_energy(network, &state.positions),
            gravity: gravity_energy(network, &state.positions),
            dissipated: state.dissipated,
        }
    }

    /// The mechanical energy `kinetic + elastic + gravity` (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.elastic + self.gravity
    }
}

/// `½ Σ m v²` (J) for velocities `v` (all DOFs).
pub fn kinetic_energy(network: &Network, v: &[f64]) -> f64 {
    0.5 * network
        .dof_masses()
        .iter()
        .zip(v)
        .map(|(m, v)| m * v * v)
        .sum::<f64>()
}

/// A static equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Positions (all DOFs, m).
    pub positions: Vec<f64>,
    /// 2-norm of the free residual force there (N).
    pub residual_norm: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Potential energy `E + gravity` there (J).
    pub potential_energy: f64,
}

/// Why no equilibrium was found.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EquilibriumError {
    /// The linear solver could not be set up.
    #[error(transparent)]
    Setup(#[from] LinearSolveError),
    /// Newton did not converge.
    #[error("no static equilibrium found: {0}")]
    Newton(#[from] NewtonError),
}

/// The static equilibrium reached from `start` (all DOFs, m): the positions where the
/// spring forces balance gravity, found by Levenberg-damped Newton with line search on
/// the potential `E(x) − f_ext·x`. It converges from a start where the stiffness matrix
/// is singular (a node between collinear springs has none across them).
pub fn equilibrium(
    network: &Network,
    settings: NewtonSettings,
    start: &[f64],
) -> Result<Equilibrium, EquilibriumError> {
    let mut solver = NewtonSolver::try_new(network, settings)?;
    let mut positions = start.to_vec();
    let potential = IncrementalPotential {
        network,
        predictor: start,
        mass_weight: 0.0,
    };
    let report = solver.solve_regularized(&potential, &mut positions)?;
    let potential_energy =
        elastic_energy(network, &positions) + gravity_energy(network, &positions);
    Ok(Equilibrium {
        positions,
        residual_norm: report.residual_norm,
        iterations: report.iterations,
        potential_energy,
    })
}

/// The explicit stability limit at a state.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct StabilityLimit {
    /// The largest natural angular frequency (rad/s).
    pub omega_max: f64,
    /// `2/ω_max` (s): symplectic Euler and Verlet are stable below it.
    pub dt_crit: f64,
    /// Whether `omega_max` is the Gershgorin bound (above the true value) or a Lanczos
    /// estimate (from below).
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
fn stiffness_matrix(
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
fn lanczos_steps(n: usize) -> usize {
    (LANCZOS_BASIS_BUDGET / n.max(1)).clamp(20, LANCZOS_MAX_STEPS)
}

/// A deterministic, mode-rich start vector: xorshift values in [−1, 1].
fn start_vector(n: usize) -> Vec<f64> {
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

/// A datum-free energy scale (J) of `state`, for when the static equilibrium is not
/// known: its kinetic and elastic energy plus the work gravity does on the free nodes
/// over the diagonal of the network's bounding box.
pub fn energy_scale(network: &Network, state: &State) -> f64 {
    let dim = network.dim();
    let mut low = vec![f64::INFINITY; dim];
    let mut high = vec![f64::NEG_INFINITY; dim];
    for point in state.positions.chunks_exact(dim) {
        for a in 0..dim {
            low[a] = low[a].min(point[a]);
            high[a] = high[a].max(point[a]);
        }
    }
    let diagonal = low
        .iter()
        .zip(&high)
        .map(|(l, h)| (h - l).powi(2))
        .sum::<f64>()
        .sqrt();
    let weight: f64 = network
        .free_dofs()
        .iter()
        .map(|&dof| network.external_force(dof).abs())
        .sum();
    let energies = Energies::of(network, state);
    energies.kinetic + energies.elastic + weight * diagonal
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::default_gravity;

    /// Homework network (b): nodes (0,0), (1,0), (2,0), (1,−1); springs 0–1 (10 N),
    /// 1–2 (20 N), 0–3 and 2–3 (5 N); nodes 0 and 2 fixed; 1 kg each.
    pub(super) fn network_b() -> Network {
        Network::new(
            2,
            vec![0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 1.0, -1.0],
            &[(0, 1, 10.0), (1, 2, 20.0), (0, 3, 5.0), (2, 3, 5.0)],
            vec![1.0; 4],
            &[0, 2],
            default_gravity(2),
        )
        .unwrap()
    }

    #[test]
    fn omega_max_of_network_b_at_rest_is_root_30() {
        // At rest every spring Hessian is (k/l) u uᵀ. Node 1 has k/l = 10 + 20 = 30 N/m
        // along x and nothing along y; node 3 has (5/√2)(u uᵀ + u' uᵀ') = 5/√2 I. The
        // largest eigenvalue of M⁻¹H is 30 (rad/s)².
        let network = network_b();
        let limit = stability_limit(&network, network.initial_positions()).unwrap();
        assert!((limit.omega_max - 30f64.sqrt()).abs() < 1e-9, "{limit:?}");
        assert!((limit.dt_crit - 2.0 / 30f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn omega_max_scales_by_the_masses() {
        // One node on one spring: ω² = k/(l m) = 100 / (2 · 4).
        let network = Network::new(
            2,
            vec![0.0, 0.0, 2.0, 0.0],
            &[(0, 1, 100.0)],
            vec![1.0, 4.0],
            &[0],
            default_gravity(2),
        )
        .unwrap();
        let omega = max_angular_frequency(&network, network.initial_positions()).unwrap();
        assert!((omega - 12.5f64.sqrt()).abs() < 1e-9, "{omega}");
    }

    #[test]
    fn equilibrium_of_a_hanging_mass_stretches_its_spring_by_m_g_over_k() {
        // k ε = m g: ε = 9.81 / 100, so the node hangs at y = −1 − 0.0981 (l = 1 m).
        let network = Network::new(
            2,
            vec![0.0, 0.0, 0.0, -1.0],
            &[(0, 1, 100.0)],
            vec![1.0; 2],
            &[0],
            default_gravity(2),
        )
        .unwrap();
        let settings = NewtonSettings {
            tolerance: 1e-12,
            ..Default::default()
        };
        let eq = equilibrium(&network, settings, network.initial_positions()).unwrap();
        assert!(
            (eq.positions[3] - (-1.0981)).abs() < 1e-13,
            "{:?}",
            eq.positions
        );
        assert_eq!(eq.positions[2], 0.0);
        // E = ½ k l ε² + m g y
        let expected = 0.5 * 100.0 * 0.0981f64.powi(2) - 9.81 * 1.0981;
        assert!((eq.potential_energy - expected).abs() < 1e-12);
    }

    #[test]
    fn energies_split_into_their_parts() {
        let network = network_b();
        let mut state = State::at_rest(&network);
        state.velocities[2] = 2.0; // node 1, vx = 2 m/s
        let e = Energies::of(&network, &state);
        assert_eq!(e.kinetic, 2.0);
        assert_eq!(e.elastic, 0.0);
        // −m g·x = −(1 kg)(−9.81 m/s²)(−1 m) for node 3; the nodes at y = 0 add nothing.
        assert_eq!(e.gravity, -9.81);
        assert_eq!(e.total(), 2.0 - 9.81);
    }
}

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
    /// What deserves attention.
    pub warnings: Vec<String>,
}

/// The natural frequencies, stability limit and structural warnings of `network` at its
/// initial positions (projected Hessian, which is exact there: every spring is at rest),
/// at a bounded cost ([`bounded_spectrum::info_estimates`]).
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
    let mut warnings = zero_stiffness_warnings(network, x);
    warnings.extend(component_warnings(network));
    if let Some(w_min) = omega_min {
        if w_min <= 1e-6 * omega_scale && warnings.is_empty() {
            warnings.push(
                "the stiffness matrix is singular at t = 0 (ω_min = 0): a mechanism moves \
                 without stretching any spring"
                    .into(),
            );
        }
    }
    NetworkInfo {
        dim: network.dim(),
        nodes: network.node_count(),
        fixed_nodes: network.fixed_nodes().iter().filter(|f| **f).count(),
        springs: springs.len(),
        free_dofs: free,
        total_mass: network.node_masses().iter().sum(),
        shortest_spring: by_length(|a, b| a < b),
        longest_spring: by_length(|a, b| a > b),
        frequencies_by,
        omega_min,
        omega_max,
        period_min: positive(omega_max).map(|w| tau / w),
        period_max: positive(omega_min.filter(|w| *w > 1e-6 * omega_scale)).map(|w| tau / w),
        dt_crit: positive(omega_max).map(|w| 2.0 / w),
        dt_safe: positive(max_angular_frequency_bound(network, x)).map(|w| 2.0 / w),
        dt_suggested: positive(omega_max).map(|w| tau / w / 20.0),
        warnings,
    }
}

/// Eigenvalues (ascending, (rad/s)²) of `M^{-1/2} H M^{-1/2}` over the free DOFs, dense.
fn dense_mass_scaled_eigenvalues(network: &Network, x: &[f64]) -> Vec<f64> {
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

/// Free nodes whose own stiffness block has a zero direction at `x` (no spring pulls
/// them that way, e.g. a node between two collinear springs at rest).
fn zero_stiffness_warnings(network: &Network, x: &[f64]) -> Vec<String> {
    let dim = network.dim();
    let mut blocks = vec![0.0; network.node_count() * dim * dim];
    fn add<const D: usize>(network: &Network, x: &[f64], blocks: &mut [f64]) {
        for s in network.springs() {
            let xi: &[f64; D] = x[s.i * D..s.i * D + D].try_into().expect("whole nodes");
            let xj: &[f64; D] = x[s.j * D..s.j * D + D].try_into().expect("whole nodes");
            let h = crate::physics::spring::hessian_block::<D>(
                s.stiffness,
                s.rest_length,
                xi,
                xj,
                HessianMode::Projected,
            );
            for n in [s.i, s.j] {
                for a in 0..D {
                    for b in 0..D {
                        blocks[n * D * D + a * D + b] += h[a][b];
                    }
                }
            }
        }
    }
    match dim {
        2 => add::<2>(network, x, &mut blocks),
        _ => add::<3>(network, x, &mut blocks),
    }
    let mut soft: Vec<(usize, String)> = Vec::new();
    for n in 0..network.node_count() {
        if network.fixed_nodes()[n] {
            continue;
        }
        let block = faer::Mat::<f64>::from_fn(dim, dim, |a, b| blocks[n * dim * dim + a * dim + b]);
        let trace: f64 = (0..dim).map(|a| block[(a, a)]).sum();
        if trace == 0.0 {
            continue; // no spring at all: reported with the components
        }
        let Ok(eigen) = block.self_adjoint_eigen(faer::Side::Lower) else {
            continue;
        };
        if eigen.S().column_vector()[0] <= 1e-12 * trace {
            let u = eigen.U();
            let direction: Vec<String> = (0..dim)
                .map(|a| format!("{:.3}", u[(a, 0)] + 0.0))
                .collect();
            soft.push((n, direction.join(", ")));
        }
    }
    const CONSEQUENCE: &str = "no spring resists that motion until the springs turn; a \
        static (plain Newton) solve is singular there, and the step's inertia or `static`'s \
        regularisation carries it";
    if soft.len() <= 5 {
        return soft
            .iter()
            .map(|(n, d)| format!("node {n} has no stiffness along ({d}) at t = 0: {CONSEQUENCE}"))
            .collect();
    }
    let listed: Vec<String> = soft.iter().take(5).map(|(n, _)| n.to_string()).collect();
    vec![format!(
        "{} free nodes have a direction with no stiffness at t = 0 (nodes {}, …; node {} along \
         ({})): {CONSEQUENCE}",
        soft.len(),
        listed.join(", "),
        soft[0].0,
        soft[0].1
    )]
}

/// Disconnected parts and parts that no fixed node holds.
fn component_warnings(network: &Network) -> Vec<String> {
    let n = network.node_count();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for s in network.springs() {
        let (a, b) = (root(&mut parent, s.i), root(&mut parent, s.j));
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut size = vec![0usize; n];
    let mut held = vec![false; n];
    let mut has_spring = vec![false; n];
    for s in network.springs() {
        has_spring[s.i] = true;
        has_spring[s.j] = true;
    }
    for node in 0..n {
        let r = root(&mut parent, node);
        size[r] += 1;
        held[r] |= network.fixed_nodes()[node];
    }
    let roots: Vec<usize> = (0..n)
        .filter(|&r| parent[r] == r && has_spring[r])
        .collect();
    let lonely = (0..n).filter(|&r| !has_spring[r]).count();
    let mut warnings = Vec::new();
    if roots.len() > 1 {
        warnings.push(format!(
            "the springs form {} disconnected parts (of {} nodes)",
            roots.len(),
            roots
                .iter()
                .map(|&r| size[r].to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let loose: Vec<usize> = roots.iter().copied().filter(|&r| !held[r]).collect();
    if !loose.is_empty() {
        warnings.push(format!(
            "{} part(s) are tied to no fixed node (the one with node {}): they fall freely, and \
             have no static equilibrium",
            loose.len(),
            loose[0]
        ));
    }
    if lonely > 0 {
        warnings.push(format!("{lonely} node(s) have no spring"));
    }
    warnings
}

#[cfg(test)]
mod info_tests {
    use super::*;
    use crate::generate::hanging_sheet;

    #[test]
    fn lanczos_agrees_with_dense_eigenvalues_on_omega_min_and_omega_max() {
        // 20 × 20 sheet: 760 free DOFs, dense; its ω_min and ω_max by Lanczos too. The top
        // of its spectrum is clustered, where power iteration erred by 1e-3.
        let network = hanging_sheet(20, 20, 0.1, 50.0).unwrap();
        let dense = info(&network);
        assert_eq!(dense.frequencies_by, "dense");
        let x = network.initial_positions();
        let (omega_min, omega_max) = (dense.omega_min.unwrap(), dense.omega_max.unwrap());
        let lanczos_max = max_angular_frequency(&network, x).unwrap();
        let lanczos_min = min_angular_frequency(&network, x).unwrap();
        assert!(
            (lanczos_max - omega_max).abs() <= 1e-9 * omega_max,
            "{lanczos_max} vs {omega_max}"
        );
        assert!(
            (lanczos_min - omega_min).abs() <= 1e-9 * omega_min,
            "{lanczos_min} vs {omega_min}"
        );
        // A hanging sheet at rest: every free node is held in both directions.
        assert!(dense.warnings.is_empty(), "{:?}", dense.warnings);
        assert!(omega_min > 0.0);
    }

    #[test]
    fn the_gershgorin_bound_is_above_omega_max() {
        // Gershgorin's theorem: every eigenvalue lies within a row sum of |A|.
        let sheet = hanging_sheet(20, 20, 0.1, 50.0).unwrap();
        let network_b = super::tests::network_b();
        for network in [&sheet, &network_b] {
            let x = network.initial_positions();
            let exact = dense_mass_scaled_eigenvalues(network, x)
                .last()
                .unwrap()
                .sqrt();
            let bound = max_angular_frequency_bound(network, x).unwrap();
            assert!(bound >= exact * (1.0 - 1e-12), "{bound} < {exact}");
            // Not a vacuous bound: within a factor 2 here.
            assert!(bound <= 2.0 * exact, "{bound} vs {exact}");
        }
        // A mass on one spring: the bound is exact, √(k/(l m)).
        let spring = Network::new(
            2,
            vec![0.0, 0.0, 0.0, -2.0],
            &[(0, 1, 8.0)],
            vec![1.0, 1.0],
            &[0],
            crate::network::default_gravity(2),
        )
        .unwrap();
        let bound = max_angular_frequency_bound(&spring, spring.initial_positions()).unwrap();
        assert!((bound - 2.0).abs() < 1e-14, "{bound}");
    }

    #[test]
    fn a_singular_stiffness_has_omega_min_zero() {
        // Network (b) at rest: node 1 sits between two collinear springs, free to move
        // sideways with no stiffness.
        let network = super::tests::network_b();
        let x = network.initial_positions();
        assert_eq!(min_angular_frequency(&network, x), Some(0.0));
        let omega_max = max_angular_frequency(&network, x).unwrap();
        assert!((omega_max - 30f64.sqrt()).abs() < 1e-12, "{omega_max}");
    }

    #[test]
    fn info_of_a_large_sheet_reports_both_ends_of_the_spectrum() {
        // 40 × 40: 3,120 free DOFs, above the dense limit.
        let network = hanging_sheet(40, 40, 0.1, 50.0).unwrap();
        let report = info(&network);
        assert!(
            report.frequencies_by.starts_with("Lanczos"),
            "{}",
            report.frequencies_by
        );
        let (w_min, w_max) = (report.omega_min.unwrap(), report.omega_max.unwrap());
        assert!(0.0 < w_min && w_min < w_max);
        let tau = std::f64::consts::TAU;
        assert!((report.period_max.unwrap() - tau / w_min).abs() < 1e-12 * tau / w_min);
    }
}
