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
//!   found by power iteration on Hessian-vector products.

use crate::integrate::State;
use crate::network::Network;
use crate::physics::assembly::{add_hessian_product, elastic_energy, gravity_energy};
use crate::physics::HessianMode;
use crate::solve::{
    IncrementalPotential, LinearSolveError, NewtonError, NewtonSettings, NewtonSolver,
};
use serde::Serialize;
use thiserror::Error;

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
}

/// Most power iterations.
const POWER_ITERATIONS: usize = 5000;
/// Relative change of the Rayleigh quotient at which power iteration stops.
const POWER_TOLERANCE: f64 = 1e-10;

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

/// `ω_max` (rad/s) at positions `x` by power iteration (deterministic start, stopped when
/// the Rayleigh quotient changes by less than 1e-10 relative, or after 5000 iterations).
/// `None` when no DOF is free or a value is non-finite.
pub fn max_angular_frequency(network: &Network, x: &[f64]) -> Option<f64> {
    let free = network.free_dofs();
    if free.is_empty() {
        return None;
    }
    let scale: Vec<f64> = free
        .iter()
        .map(|&dof| network.dof_masses()[dof].sqrt().recip())
        .collect();
    // A deterministic, mode-rich start: xorshift values in [−1, 1].
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut u: Vec<f64> = free
        .iter()
        .map(|_| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect();
    let mut z = vec![0.0; network.dof_count()];
    let mut product = vec![0.0; network.dof_count()];
    let mut lambda = 0.0;
    for iteration in 0..POWER_ITERATIONS {
        let norm = u.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return (norm == 0.0).then_some(0.0);
        }
        for ((&dof, ui), s) in free.iter().zip(&u).zip(&scale) {
            z[dof] = ui / norm * s;
        }
        product.fill(0.0);
        add_hessian_product(network, x, HessianMode::Projected, &z, &mut product);
        let mut rayleigh = 0.0;
        for ((&dof, ui), s) in free.iter().zip(u.iter_mut()).zip(&scale) {
            let w = product[dof] * s;
            rayleigh += *ui / norm * w;
            *ui = w;
        }
        if !rayleigh.is_finite() {
            return None;
        }
        let converged = iteration > 0 && (rayleigh - lambda).abs() <= POWER_TOLERANCE * rayleigh;
        lambda = rayleigh;
        if converged {
            break;
        }
    }
    Some(lambda.max(0.0).sqrt())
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
    fn network_b() -> Network {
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
    fn power_iteration_scales_by_the_masses() {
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
