//! The factorisation-reuse policy of the Newton solver (chord Newton): reuse saves
//! factorisations, `refactorize_next` forces a fresh one, and either way each solve
//! meets the tolerance.

use springnet::generate::hanging_sheet;
use springnet::solve::{IncrementalPotential, NewtonSettings, NewtonSolver, Reuse};

/// Two implicit-Euler-like solves of a 10 × 10 hanging sheet (Δt = 0.01 s, from rest):
/// the factorisations each took, with `refactorize_next` called between them or not.
fn two_solves(refactorize_between: bool) -> (usize, usize, Vec<f64>) {
    let network = hanging_sheet(10, 10, 0.1, 50.0).unwrap();
    let settings = NewtonSettings {
        tolerance: 1e-9,
        reuse_factorization: Reuse::Always,
        ..NewtonSettings::default()
    };
    let mut solver = NewtonSolver::try_new(&network, settings).unwrap();
    let dt: f64 = 0.01;
    let mut x = network.initial_positions().to_vec();
    let predictor = x.clone();
    let phi = IncrementalPotential::new(&network, &predictor, 1.0 / (dt * dt));
    solver.solve(&phi, &mut x).unwrap();
    let first = solver.factorizations();
    // The next step's predictor: x₁ + Δt v₁ with v₁ = (x₁ − x₀)/Δt.
    let predictor: Vec<f64> = x
        .iter()
        .zip(network.initial_positions())
        .map(|(x1, x0)| 2.0 * x1 - x0)
        .collect();
    let phi = IncrementalPotential {
        predictor: &predictor,
        ..phi
    };
    if refactorize_between {
        solver.refactorize_next();
    }
    let report = solver.solve(&phi, &mut x).unwrap();
    assert!(report.residual_norm <= 1e-9, "{report:?}");
    (first, solver.factorizations() - first, x)
}

#[test]
fn refactorize_next_makes_the_next_iteration_factorise() {
    let (first, reused, x_reused) = two_solves(false);
    let (first_again, fresh, x_fresh) = two_solves(true);
    assert_eq!(
        first, first_again,
        "the first solve does not depend on the call"
    );
    assert!(first >= 1);
    // The first solve contracts fast, so the second reuses its factorisation throughout;
    // after `refactorize_next` it factorises once and reuses that.
    assert_eq!(
        reused, 0,
        "chord Newton reuses the first solve's factorisation"
    );
    assert_eq!(
        fresh, 1,
        "refactorize_next makes exactly the next iteration factorise"
    );
    // Both meet the tolerance, so they agree to about tolerance / stiffness.
    let largest = x_reused
        .iter()
        .zip(&x_fresh)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(largest < 1e-8, "{largest}");
}
