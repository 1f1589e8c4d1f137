//! What a run's numbers mean: energies, the static equilibrium and the explicit
//! stability limit.
//!
//! * Energies (J): kinetic `½ Σ m v²`, elastic `Σ ½ k l ε²` and gravitational `−Σ m g·x`
//!   (zero at `x = 0`); their sum is the total, which an undamped continuous network
//!   conserves. Damping removes `State::dissipated`.
//! * The static equilibrium is a local minimum of `E(x) − f_ext·x`, found by Newton on
//!   the exact Hessian shifted until it factorises ([`NewtonSolver::minimize`]); the
//!   energy above it, `E₀ − E_eq`, is what a run has available to lose.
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
mod energy;
mod equilibrium;
mod info;
mod lanczos;
mod report;
mod spectrum;

pub use energy::*;
pub use equilibrium::*;
pub use info::*;
pub use report::{InfoJson, InfoReport};
pub use spectrum::*;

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
        // Straight below its support, to rounding (the solve starts from a nudged start).
        assert!(eq.positions[2].abs() < 1e-12, "{:?}", eq.positions);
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
        let warnings = crate::warnings::structural(&network);
        assert!(warnings.is_empty(), "{warnings:?}");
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
