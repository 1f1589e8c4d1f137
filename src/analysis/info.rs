//! What `springnet info` reports: counts, every natural frequency (dense up to
//! [`DENSE_EIGEN_MAX`] free DOFs), Δt advice and structural warnings.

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

/// Free nodes whose own stiffness block has a zero direction at `x` (no spring pulls
/// them that way, e.g. a node between two collinear springs at rest).
pub(super) fn zero_stiffness_warnings(network: &Network, x: &[f64]) -> Vec<String> {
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
pub(super) fn component_warnings(network: &Network) -> Vec<String> {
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
