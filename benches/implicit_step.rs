//! Release benchmarks of implicit Euler (the kernels, and an explicit step, are in
//! `benches/kernels.rs`).
//!
//! Run with `cargo bench --bench implicit_step`. Sizes are free DOFs of a hanging square
//! sheet (structural and shear springs, top row fixed).

use divan::Bencher;
use springnet::generate::hanging_sheet;
use springnet::integrate::{ImplicitEuler, Integrator, State};
use springnet::io::{load_network, scenario::Scenario};
use springnet::simulate::{self, DiscardFrames, RunOptions, TimeGrid};
use springnet::solve::NewtonSettings;
use std::path::Path;

fn main() {
    divan::main();
}

/// One implicit Euler step (Δt = 0.01 s) of an `n × n` sheet: 71² nodes ≈ 1e4 free DOFs,
/// 224² ≈ 1e5. Each sample is a step further along the same fall.
#[divan::bench(args = [71, 224], sample_count = 10, sample_size = 1)]
fn implicit_step_sheet(bencher: Bencher, n: usize) {
    let network = hanging_sheet(n, n, 0.01, 1e3).expect("valid sheet");
    let mut euler = ImplicitEuler::try_new(&network, NewtonSettings::default()).expect("solver");
    let mut state = State::at_rest(&network);
    euler.step(&network, &mut state, 0.01).expect("first step");
    bencher
        .counter(divan::counter::ItemsCount::new(network.free_dofs().len()))
        .bench_local(|| {
            euler
                .step(&network, &mut state, 0.01)
                .expect("step converges")
        });
}

/// Homework network (b) from t = 0 to 100 s at Δt = 1e-3: 100,000 implicit steps,
/// frames discarded (the time loop and solver alone).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn homework_b_100k_steps(bencher: Bencher) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/homework-b/scenario.toml");
    let scenario = Scenario::from_file(&path).expect("example scenario");
    let network = load_network(&scenario).expect("example network");
    let grid = TimeGrid::new(1e-3, 100.0).expect("grid");
    bencher.bench_local(|| {
        let mut euler = ImplicitEuler::try_new(&network, scenario.newton()).expect("solver");
        let outcome = simulate::run(
            &network,
            &mut euler,
            State::at_rest(&network),
            &grid,
            &RunOptions::default(),
            &mut DiscardFrames,
        );
        assert!(outcome.error.is_none());
        outcome.steps_completed
    });
}
