//! Every time integrator against a high-accuracy solution of the continuous equations,
//! and its observed order of accuracy.
//!
//! Reference (quoted in springnet issue #3): SciPy's DOP853 at rtol = atol = 1e-12 on a
//! chain of 3 nodes, springs 0–1 and 1–2 (k = 100 N), node 0 fixed, m = 1 kg, g = 9.81
//! m/s², E = ½ k l ε², rest lengths from the initial positions, released at rest; values at
//! t = 1 s.
#![allow(clippy::excessive_precision)] // reference values are quoted digit for digit

mod common;

use springnet::integrate::{integrator_for, IntegratorSettings, Method, State};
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
/// nodes, m) after integrating with `method` and step `dt`.
fn error_at_one_second(method: Method, start: [f64; 6], reference: [f64; 4], dt: f64) -> f64 {
    let network = Network::new(
        2,
        start.to_vec(),
        &[(0, 1, 100.0), (1, 2, 100.0)],
        vec![1.0; 3],
        &[0],
        default_gravity(2),
    )
    .unwrap();
    let settings = IntegratorSettings {
        newton: common::newton_tolerance(1e-10),
        ..Default::default()
    };
    let mut integrator = integrator_for(method, &network, &settings).unwrap();
    let mut state = State::at_rest(&network);
    let steps = (1.0 / dt).round() as usize;
    for _ in 0..steps {
        integrator.step(&network, &mut state, dt).unwrap();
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

const SWEEP: [f64; 3] = [1e-2, 1e-3, 1e-4];

/// The horizontal-chain errors of `method` over [`SWEEP`], checked against the values
/// issue #3 publishes (two digits: to within 3 %) where it gives them, and the order
/// fitted to them (to within 0.05).
fn check_horizontal_sweep(method: Method, published: Option<[f64; 3]>, order: f64) {
    let errors: Vec<f64> = SWEEP
        .iter()
        .map(|&dt| error_at_one_second(method, HORIZONTAL_START, HORIZONTAL_AT_1S, dt))
        .collect();
    if let Some(published) = published {
        for (e, p) in errors.iter().zip(published) {
            assert!(
                (e / p - 1.0).abs() < 0.03,
                "{method}: error {e:e} vs published {p:e}"
            );
        }
    }
    let fitted = fitted_order(&SWEEP, &errors);
    eprintln!("{method}: errors {errors:?} at dt {SWEEP:?}, fitted order {fitted:.4}");
    assert!(
        (fitted - order).abs() < 0.05,
        "{method}: observed order {fitted} (errors {errors:?})"
    );
}

#[test]
fn implicit_euler_matches_the_published_sweep_at_first_order() {
    // Issue #3: "about 4.3e-2 / 4.7e-3 / 4.8e-4 for implicit Euler".
    check_horizontal_sweep(Method::ImplicitEuler, Some([4.3e-2, 4.7e-3, 4.8e-4]), 1.0);
}

#[test]
fn newmark_matches_the_published_sweep_at_second_order() {
    // Issue #3: "9.7e-4 / 9.7e-6 / 9.7e-8 for Newmark" (β = ¼, γ = ½).
    check_horizontal_sweep(Method::Newmark, Some([9.7e-4, 9.7e-6, 9.7e-8]), 2.0);
}

#[test]
fn forward_euler_matches_the_published_sweep_at_first_order() {
    // Issue #3: "5.5e-2 / 4.8e-3 / 4.8e-4 for forward Euler".
    check_horizontal_sweep(Method::ForwardEuler, Some([5.5e-2, 4.8e-3, 4.8e-4]), 1.0);
}

#[test]
fn symplectic_euler_is_first_order() {
    check_horizontal_sweep(Method::SymplecticEuler, None, 1.0);
}

#[test]
fn verlet_is_second_order() {
    check_horizontal_sweep(Method::Verlet, None, 2.0);
}

#[test]
fn every_method_converges_on_the_vertical_chain_at_its_order() {
    for (method, order) in [
        (Method::ImplicitEuler, 1.0),
        (Method::Newmark, 2.0),
        (Method::ForwardEuler, 1.0),
        (Method::SymplecticEuler, 1.0),
        (Method::Verlet, 2.0),
    ] {
        let errors: Vec<f64> = SWEEP
            .iter()
            .map(|&dt| error_at_one_second(method, VERTICAL_START, VERTICAL_AT_1S, dt))
            .collect();
        let fitted = fitted_order(&SWEEP, &errors);
        assert!(
            (fitted - order).abs() < 0.05,
            "{method}: observed order {fitted} (errors {errors:?})"
        );
        assert!(errors[2] < 1e-3, "{method}: {errors:?}");
    }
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
