//! Implicit Euler against a high-accuracy solution of the continuous equations, and its
//! observed order of accuracy.
//!
//! Reference (quoted in springnet issue #3): SciPy's DOP853 at rtol = atol = 1e-12 on a
//! chain of 3 nodes, springs 0–1 and 1–2 (k = 100 N), node 0 fixed, m = 1 kg, g = 9.81
//! m/s², E = ½ k l ε², rest lengths from the initial positions, released at rest; values at
//! t = 1 s.
#![allow(clippy::excessive_precision)] // reference values are quoted digit for digit

mod common;

use springnet::integrate::Integrator;
use springnet::network::{default_gravity, Network};

/// Horizontal chain from (0,0), (1,0), (2,0): nodes 1 and 2 at t = 1 s.
const HORIZONTAL_START: [f64; 6] = [0.0, 0.0, 1.0, 0.0, 2.0, 0.0];
const HORIZONTAL_AT_1S: [f64; 4] = [
    0.041617098320119,
    -1.553876101603162,
    -0.567202659339339,
    -2.693906214203103,
];
/// Vertical chain from (0,0), (0,−1), (0,−2): nodes 1 and 2 at t = 1 s (x stays 0).
const VERTICAL_START: [f64; 6] = [0.0, 0.0, 0.0, -1.0, 0.0, -2.0];
const VERTICAL_AT_1S: [f64; 4] = [0.0, -1.020561200930770, 0.0, -1.989488259896639];

/// The largest position error at t = 1 s (the largest coordinate error of the free
/// nodes, m) after integrating with step `dt`.
fn error_at_one_second(start: [f64; 6], reference: [f64; 4], dt: f64) -> f64 {
    let network = Network::new(
        2,
        start.to_vec(),
        &[(0, 1, 100.0), (1, 2, 100.0)],
        vec![1.0; 3],
        &[0],
        default_gravity(2),
    )
    .unwrap();
    let (mut euler, mut state) =
        common::implicit_euler_at_rest(&network, common::newton_tolerance(1e-10));
    let steps = (1.0 / dt).round() as usize;
    for _ in 0..steps {
        euler.step(&network, &mut state, dt).unwrap();
    }
    (0..4)
        .map(|a| (state.positions[2 + a] - reference[a]).abs())
        .fold(0.0, f64::max)
}

/// Least-squares slope of log(error) against log(dt).
fn fitted_order(dts: &[f64], errors: &[f64]) -> f64 {
    let xs: Vec<f64> = dts.iter().map(|d| d.ln()).collect();
    let ys: Vec<f64> = errors.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

#[test]
fn horizontal_chain_errors_match_the_published_sweep_and_are_first_order() {
    let dts = [1e-2, 1e-3, 1e-4];
    // Issue #3: "about 4.3e-2 / 4.7e-3 / 4.8e-4 for implicit Euler".
    let published = [4.3e-2, 4.7e-3, 4.8e-4];
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| error_at_one_second(HORIZONTAL_START, HORIZONTAL_AT_1S, dt))
        .collect();
    for (e, p) in errors.iter().zip(published) {
        // The published values have two digits: agree to within 3 %.
        assert!((e / p - 1.0).abs() < 0.03, "error {e:e} vs published {p:e}");
    }
    let order = fitted_order(&dts, &errors);
    assert!((order - 1.0).abs() < 0.05, "observed order {order}");
}

#[test]
fn vertical_chain_converges_to_the_reference_at_first_order() {
    let dts = [1e-2, 1e-3, 1e-4];
    let errors: Vec<f64> = dts
        .iter()
        .map(|&dt| error_at_one_second(VERTICAL_START, VERTICAL_AT_1S, dt))
        .collect();
    let order = fitted_order(&dts, &errors);
    assert!((order - 1.0).abs() < 0.05, "observed order {order}");
    assert!(errors[2] < 1e-3, "{errors:?}");
}

/// The vertical chain stays on its axis, where both springs are linear (`k/l` = 100 N/m):
/// with downward displacements `u`, `ü + K u = g (1, 1)ᵀ`, `K = 100 [[2, −1], [−1, 1]]`.
/// From rest at `u = 0`: `u(t) = Σᵢ φᵢ (φᵢ·u_eq) (1 − cos ωᵢt)` with `u_eq = K⁻¹ g (1, 1)ᵀ`,
/// `ωᵢ² = 100 (3 ∓ √5)/2` and `φᵢ` the unit eigenvectors of `K`. This closed form and the
/// published DOP853 values agree to 1e-11.
#[test]
fn vertical_chain_reference_agrees_with_its_closed_form() {
    let g = 9.81;
    let u_eq = [2.0 * g / 100.0, 3.0 * g / 100.0];
    let mut u = [0.0; 2];
    for sign in [-1.0, 1.0] {
        let lambda = 100.0 * (3.0 + sign * 5f64.sqrt()) / 2.0;
        // (K − λ) φ = 0 → φ ∝ (100, 200 − λ)
        let phi = [100.0, 200.0 - lambda];
        let norm = (phi[0] * phi[0] + phi[1] * phi[1]).sqrt();
        let phi = [phi[0] / norm, phi[1] / norm];
        let amplitude = (phi[0] * u_eq[0] + phi[1] * u_eq[1]) * (1.0 - lambda.sqrt().cos());
        u[0] += phi[0] * amplitude;
        u[1] += phi[1] * amplitude;
    }
    assert!(
        (-1.0 - u[0] - VERTICAL_AT_1S[1]).abs() < 1e-11,
        "y1 = {}",
        -1.0 - u[0]
    );
    assert!(
        (-2.0 - u[1] - VERTICAL_AT_1S[3]).abs() < 1e-11,
        "y2 = {}",
        -2.0 - u[1]
    );
}
