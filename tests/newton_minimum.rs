//! Every Newton solve makes at least one iteration (issue 12, part 7). Before, a step
//! whose start was already within the tolerance made none, so near its equilibrium
//! network (b) froze: its trajectory stopped 1.1e-7 m short of the static equilibrium,
//! with a velocity of exactly 0.

use springnet::analysis;
use springnet::integrate::{ImplicitEuler, Integrator, State};
use springnet::io::{load_network, scenario::Scenario};
use springnet::network::Network;
use springnet::solve::{IncrementalPotential, NewtonSettings, NewtonSolver};
use std::path::Path;

fn network_b() -> Network {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/homework-b/scenario.toml");
    load_network(&Scenario::from_file(&path).expect("scenario")).expect("network (b)")
}

/// Network (b)'s static equilibrium, to the rounding floor.
fn equilibrium(network: &Network) -> Vec<f64> {
    let settings = NewtonSettings {
        tolerance: 1e-13,
        max_iterations: 200,
        ..Default::default()
    };
    analysis::equilibrium(network, settings, network.initial_positions())
        .expect("network (b) has an equilibrium")
        .positions
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_start_within_the_tolerance_still_gets_one_iteration() {
    let network = network_b();
    let x_eq = equilibrium(&network);
    // A step of Δt = 0.1 s whose predictor is 1e-9 m off the equilibrium: at the start
    // x = x_eq the residual is w m δ = 100 · 1 · 1e-9 = 1e-7 N, below the 1e-6 N tolerance.
    let mut predictor = x_eq.clone();
    predictor[7] += 1e-9; // node 3, y
    let phi = IncrementalPotential::new(&network, &predictor, 100.0);
    let mut solver = NewtonSolver::try_new(&network, NewtonSettings::default()).expect("solver");
    let mut x = x_eq.clone();
    let report = solver.solve(&phi, &mut x).expect("converges");
    assert_eq!(report.iterations, 1);
    // The minimiser of Φ lies between x_eq and the predictor: node 3 moved up, by less
    // than 1e-9 m, and the residual fell far below its start.
    let moved = x[7] - x_eq[7];
    assert!(moved > 0.0 && moved < 1e-9, "node 3 moved {moved:e} m");
    assert!(report.residual_norm < 1e-9, "{report:?}");
}

#[test]
fn network_b_settles_onto_its_equilibrium_instead_of_freezing() {
    let network = network_b();
    let x_eq = equilibrium(&network);
    let mut euler = ImplicitEuler::try_new(&network, NewtonSettings::default()).expect("solver");
    let mut state = State::at_rest(&network);
    let mut gaps = Vec::new();
    // The shipped example: Δt = 0.1 s to t = 100 s, tolerance 1e-6 N.
    for step in 1..=1000 {
        let stats = euler.step(&network, &mut state, 0.1).expect("a step");
        assert!(
            stats.newton_iterations >= 1,
            "step {step} made no iteration"
        );
        if step % 250 == 0 {
            gaps.push(distance(&state.positions, &x_eq));
        }
    }
    // The gap to the equilibrium keeps shrinking (t = 25, 50, 75 s) until it reaches
    // rounding at t = 100 s, where the frozen trajectory stood 1.1e-7 m away.
    assert!(
        gaps[1] < 0.1 * gaps[0] && gaps[2] < 0.1 * gaps[1],
        "gaps {gaps:?}"
    );
    assert!(gaps[3] < 1e-13, "gaps {gaps:?}");
}
