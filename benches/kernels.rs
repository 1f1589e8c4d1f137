//! Release benchmarks of the kernels of a step, on hanging sheets (structural and shear
//! springs, top row fixed): 224² nodes ≈ 1e5 free DOFs, 708² ≈ 1e6.
//!
//! Run with `cargo bench --bench kernels`. `factorize_and_solve` is the lower bound of a
//! Newton iteration; `newton_iteration` is one step of implicit Euler divided by its
//! iterations (printed once per size), the figure to compare with it.

use divan::Bencher;
use springnet::generate::hanging_sheet;
use springnet::integrate::{Explicit, ExplicitScheme, ImplicitEuler, Integrator, State};
use springnet::network::Network;
use springnet::physics::assembly::{add_elastic_gradient, HessianPattern, ParallelGradient};
use springnet::physics::HessianMode;
use springnet::solve::{NewtonSettings, Reuse, SparseCholesky};

fn main() {
    divan::main();
}

const DT: f64 = 0.01;

/// The sheet after one implicit step, so that springs are stretched as in a run.
fn stretched_sheet(n: usize) -> (Network, State) {
    let network = hanging_sheet(n, n, 0.01, 1e3).expect("valid sheet");
    let mut euler = ImplicitEuler::try_new(&network, NewtonSettings::default()).expect("solver");
    let mut state = State::at_rest(&network);
    euler.step(&network, &mut state, DT).expect("first step");
    (network, state)
}

/// `∇E` over all springs.
#[divan::bench(args = [224, 708], sample_count = 10)]
fn assemble_gradient(bencher: Bencher, n: usize) {
    let (network, state) = stretched_sheet(n);
    let mut gradient = vec![0.0; network.dof_count()];
    bencher
        .counter(divan::counter::ItemsCount::new(network.springs().len()))
        .bench_local(|| {
            gradient.fill(0.0);
            add_elastic_gradient(&network, &state.positions, &mut gradient);
        });
}

/// `∇E` on rayon's threads (`RAYON_NUM_THREADS`), deterministic.
#[divan::bench(args = [224, 708], sample_count = 10)]
fn assemble_gradient_parallel(bencher: Bencher, n: usize) {
    let (network, state) = stretched_sheet(n);
    let mut forces = ParallelGradient::new(&network);
    let mut gradient = vec![0.0; network.dof_count()];
    bencher
        .counter(divan::counter::ItemsCount::new(network.springs().len()))
        .bench_local(|| forces.compute(&network, &state.positions, &mut gradient));
}

/// `M/Δt² + ∇²E` refilled into the CSC pattern.
#[divan::bench(args = [224, 708], sample_count = 10)]
fn assemble_hessian(bencher: Bencher, n: usize) {
    let (network, state) = stretched_sheet(n);
    let pattern = HessianPattern::new(&network);
    let mut values = vec![0.0; pattern.nnz()];
    bencher
        .counter(divan::counter::ItemsCount::new(network.springs().len()))
        .bench_local(|| {
            pattern.fill(
                &network,
                &state.positions,
                1.0 / (DT * DT),
                HessianMode::Projected,
                &mut values,
            );
        });
}

/// Numeric Cholesky of the Newton matrix and one solve: the floor of an iteration.
#[divan::bench(args = [224, 708], sample_count = 5, sample_size = 1)]
fn factorize_and_solve(bencher: Bencher, n: usize) {
    let (network, state) = stretched_sheet(n);
    let pattern = HessianPattern::new(&network);
    let mut values = vec![0.0; pattern.nnz()];
    pattern.fill(
        &network,
        &state.positions,
        1.0 / (DT * DT),
        HessianMode::Projected,
        &mut values,
    );
    let mut cholesky = SparseCholesky::try_new(&pattern).expect("symbolic");
    let mut rhs = vec![1.0; pattern.size()];
    bencher.bench_local(|| {
        cholesky
            .factorize(&pattern, &values)
            .expect("positive definite");
        cholesky.solve_in_place(&mut rhs);
    });
}

/// One implicit-Euler step, a fresh factorisation every iteration, divided by its Newton
/// iterations.
#[divan::bench(args = [224, 708], sample_count = 5, sample_size = 1)]
fn newton_iteration(bencher: Bencher, n: usize) {
    let (network, state) = stretched_sheet(n);
    let settings = NewtonSettings {
        reuse_factorization: Reuse::Never,
        ..NewtonSettings::default()
    };
    let mut euler = ImplicitEuler::try_new(&network, settings).expect("solver");
    let mut probe = state.clone();
    let iterations = euler
        .step(&network, &mut probe, DT)
        .expect("step")
        .newton_iterations;
    eprintln!(
        "newton_iteration({n}): the timed step takes {iterations} Newton iterations; divide by it"
    );
    // Every sample takes the same step, from a copy of the same state.
    bencher.bench_local(|| {
        let mut s = state.clone();
        let stats = euler.step(&network, &mut s, DT).expect("step");
        assert_eq!(stats.newton_iterations, iterations);
    });
}

/// One symplectic-Euler step (the fused node-block kernel, `physics::gather`) on
/// sheets of 1e4, 1e5, 1e6 and 4e6 springs; the counter is springs.
#[divan::bench(args = [50, 158, 500, 1000], sample_count = 20, sample_size = 5)]
fn explicit_step(bencher: Bencher, n: usize) {
    explicit_step_on(
        bencher,
        hanging_sheet(n, n, 0.01, 1e3).expect("valid sheet"),
    );
}

/// The same step on the 500² sheet with its nodes numbered at random: what a poor node
/// numbering costs (nearly every spring then lies in two node blocks).
#[divan::bench(sample_count = 10, sample_size = 5)]
fn explicit_step_random_numbering(bencher: Bencher) {
    let sheet = hanging_sheet(500, 500, 0.01, 1e3).expect("valid sheet");
    let nodes = sheet.node_count();
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut new_of: Vec<usize> = (0..nodes).collect();
    for k in (1..nodes).rev() {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        new_of.swap(k, (seed % (k as u64 + 1)) as usize);
    }
    let mut positions = vec![0.0; 2 * nodes];
    for (old, &new) in new_of.iter().enumerate() {
        positions[2 * new..2 * new + 2].copy_from_slice(&sheet.initial_positions()[2 * old..][..2]);
    }
    let springs: Vec<_> = sheet
        .springs()
        .iter()
        .map(|s| (new_of[s.i], new_of[s.j], s.stiffness))
        .collect();
    let fixed: Vec<usize> = (0..500).map(|n| new_of[n]).collect();
    let network = Network::new(
        2,
        positions,
        &springs,
        sheet.node_masses().to_vec(),
        &fixed,
        sheet.gravity().to_vec(),
    )
    .expect("valid network");
    explicit_step_on(bencher, network);
}

fn explicit_step_on(bencher: Bencher, network: Network) {
    let mut integrator = Explicit::new(&network, ExplicitScheme::SymplecticEuler, 0.0);
    let mut state = State::at_rest(&network);
    bencher
        .counter(divan::counter::ItemsCount::new(network.springs().len()))
        .bench_local(|| {
            integrator
                .step(&network, &mut state, 1e-4)
                .expect("finite step")
        });
}
