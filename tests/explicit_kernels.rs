//! The explicit step's kernels: the node-block gradient (`physics::gather`) against the
//! serial scatter, bit for bit, for any thread count and any node numbering; the fused
//! Euler step against a plain reference loop; and the bounded-cost stability check.

use springnet::analysis::bounded_spectrum::{
    explicit_check, max_angular_frequency_bound, LimitSource, MassScaledStiffness,
};
use springnet::generate::{cloth, hanging_sheet, lattice, Generated};
use springnet::integrate::{
    integrator_for, Explicit, ExplicitScheme, Integrator, IntegratorSettings, Method, NodeOrder,
    State,
};
use springnet::network::{default_gravity, Network};
use springnet::physics::assembly::{add_elastic_gradient, ParallelGradient};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Deterministic xorshift numbers.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// `generated` with its nodes renumbered and its springs reordered and flipped at random,
/// and a few fixed nodes: nearly every spring straddles two node blocks.
fn shuffled(generated: &Generated, seed: u64) -> Network {
    let dim = generated.dim;
    let nodes = generated.positions.len() / dim;
    let mut rng = Rng(seed);
    let mut new_of: Vec<usize> = (0..nodes).collect();
    for k in (1..nodes).rev() {
        new_of.swap(k, rng.below(k + 1));
    }
    let mut positions = vec![0.0; generated.positions.len()];
    for (old, &new) in new_of.iter().enumerate() {
        positions[new * dim..][..dim].copy_from_slice(&generated.positions[old * dim..][..dim]);
    }
    let mut springs: Vec<(usize, usize, f64)> = generated
        .springs
        .iter()
        .map(|&(i, j, k)| {
            let (i, j) = (new_of[i], new_of[j]);
            if rng.next() & 1 == 0 {
                (i, j, k * (1.0 + (rng.below(100) as f64) / 100.0))
            } else {
                (j, i, k)
            }
        })
        .collect();
    for k in (1..springs.len()).rev() {
        springs.swap(k, rng.below(k + 1));
    }
    let fixed: Vec<usize> = (0..nodes).step_by(17).collect();
    let masses: Vec<f64> = (0..nodes).map(|n| 0.5 + (n % 5) as f64 * 0.25).collect();
    Network::new(
        dim,
        positions,
        &springs,
        masses,
        &fixed,
        default_gravity(dim),
    )
    .unwrap()
}

/// A stretched, irregular state of `network`.
fn perturbed(network: &Network) -> Vec<f64> {
    network
        .initial_positions()
        .iter()
        .enumerate()
        .map(|(k, v)| v + 1e-3 * ((k * 7919) % 13) as f64 - 6e-3)
        .collect()
}

fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn networks() -> Vec<(&'static str, Network)> {
    vec![
        ("sheet 120²", hanging_sheet(120, 120, 0.01, 1e3).unwrap()),
        ("shuffled sheet 60²", shuffled(&sheet_data(60), 1)),
        (
            "shuffled cloth 30²",
            shuffled(&cloth(30, 30, 0.02, 50.0, 2.0), 2),
        ),
        (
            "shuffled lattice 12³",
            shuffled(&lattice([12, 12, 12], 0.1, 100.0, 5.0), 3),
        ),
        ("sheet 3²", hanging_sheet(3, 3, 0.1, 10.0).unwrap()),
    ]
}

fn sheet_data(n: usize) -> Generated {
    springnet::generate::Sheet {
        nx: n,
        ny: n,
        spacing: 0.05,
        stiffness: 200.0,
        total_mass: 3.0,
        shear: true,
        bend: true,
        fix: springnet::generate::Fix::Top,
    }
    .generate()
}

#[test]
fn block_gradient_is_bit_identical_to_the_serial_scatter_for_any_threads_and_numbering() {
    for (name, network) in networks() {
        let x = perturbed(&network);
        let mut serial = vec![0.0; network.dof_count()];
        add_elastic_gradient(&network, &x, &mut serial);
        for threads in [1, 2, 3] {
            let mut parallel = vec![f64::NAN; network.dof_count()];
            let mut kernel = ParallelGradient::new(&network);
            with_threads(threads, || kernel.compute(&network, &x, &mut parallel));
            assert_eq!(bits(&parallel), bits(&serial), "{name}, {threads} threads");
        }
    }
}

/// Symplectic or forward Euler written out plainly over the free DOFs, with the serial
/// gradient: the explicit integrator must reproduce it to the bit.
fn reference_euler(network: &Network, symplectic: bool, dt: f64, steps: usize) -> State {
    let mut state = State::at_rest(network);
    let mut gradient = vec![0.0; network.dof_count()];
    for _ in 0..steps {
        gradient.fill(0.0);
        add_elastic_gradient(network, &state.positions, &mut gradient);
        for &dof in network.free_dofs() {
            let m = network.dof_masses()[dof];
            let a = (network.external_force(dof) - gradient[dof]) / m - 0.0 * state.velocities[dof];
            let v = state.velocities[dof] + dt * a;
            state.positions[dof] += dt * if symplectic { v } else { state.velocities[dof] };
            state.velocities[dof] = v;
        }
        state.time += dt;
    }
    state
}

#[test]
fn fused_euler_steps_match_a_plain_reference_loop_bit_for_bit_on_any_threads() {
    for (name, network) in networks() {
        for (method, symplectic) in [
            (Method::SymplecticEuler, true),
            (Method::ForwardEuler, false),
        ] {
            let reference = reference_euler(&network, symplectic, 1e-4, 6);
            for threads in [1, 2, 3] {
                let state = with_threads(threads, || {
                    let mut integrator =
                        integrator_for(method, &network, &IntegratorSettings::default()).unwrap();
                    let mut state = State::at_rest(&network);
                    for _ in 0..6 {
                        integrator.step(&network, &mut state, 1e-4).unwrap();
                    }
                    state
                });
                assert_eq!(
                    bits(&state.positions),
                    bits(&reference.positions),
                    "{name}, {method}, {threads} threads"
                );
                assert_eq!(bits(&state.velocities), bits(&reference.velocities));
            }
        }
    }
}

#[test]
fn damped_explicit_runs_are_bit_identical_for_any_thread_count() {
    let network = shuffled(&sheet_data(40), 9);
    let settings = IntegratorSettings {
        damping: 0.7,
        ..Default::default()
    };
    for method in [
        Method::SymplecticEuler,
        Method::ForwardEuler,
        Method::Verlet,
    ] {
        let runs: Vec<State> = [1, 2, 3]
            .into_iter()
            .map(|threads| {
                with_threads(threads, || {
                    let mut integrator = integrator_for(method, &network, &settings).unwrap();
                    let mut state = State::at_rest(&network);
                    for _ in 0..10 {
                        integrator.step(&network, &mut state, 2e-4).unwrap();
                    }
                    state
                })
            })
            .collect();
        for run in &runs[1..] {
            assert_eq!(bits(&run.positions), bits(&runs[0].positions), "{method}");
            assert_eq!(run.dissipated.to_bits(), runs[0].dissipated.to_bits());
        }
        assert!(runs[0].dissipated > 0.0, "{method}: damping removed energy");
    }
}

/// Homework network (b): nodes (0,0), (1,0), (2,0), (1,−1); springs 0–1 (10 N), 1–2
/// (20 N), 0–3 and 2–3 (5 N); nodes 0 and 2 fixed; 1 kg each. ω_max = √30 rad/s at rest
/// (node 1 along x: k/l = 10 + 20 N/m on 1 kg).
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

/// The largest eigenvalue of `M^{-1/2} H M^{-1/2}` by forming it densely from the operator.
fn dense_omega_max(network: &Network, x: &[f64]) -> f64 {
    let mut operator = MassScaledStiffness::new(network, x).unwrap();
    let n = operator.size();
    let mut matrix = faer::Mat::<f64>::zeros(n, n);
    let (mut e, mut column) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        e.fill(0.0);
        e[j] = 1.0;
        operator.apply(&e, &mut column);
        for i in 0..n {
            matrix[(i, j)] = column[i];
        }
    }
    let values = matrix.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    values.last().unwrap().sqrt()
}

#[test]
fn the_gershgorin_bound_is_exact_on_network_b_and_above_omega_max_elsewhere() {
    let b = network_b();
    let bound = max_angular_frequency_bound(&b, b.initial_positions()).unwrap();
    assert!((bound - 30f64.sqrt()).abs() < 1e-14, "{bound}");
    for (name, network) in [
        ("shuffled sheet 12²", shuffled(&sheet_data(12), 4)),
        (
            "shuffled lattice 5³",
            shuffled(&lattice([5, 5, 5], 0.1, 100.0, 5.0), 5),
        ),
    ] {
        let x = perturbed(&network);
        let exact = dense_omega_max(&network, &x);
        let bound = max_angular_frequency_bound(&network, &x).unwrap();
        assert!(bound >= exact * (1.0 - 1e-12), "{name}: {bound} < {exact}");
        assert!(bound <= 2.5 * exact, "{name}: {bound} vs {exact}");
    }
}

#[test]
fn the_stability_check_uses_the_bound_when_it_certifies_the_step_else_lanczos() {
    let network = shuffled(&sheet_data(7), 6);
    let x = network.initial_positions();
    let exact = dense_omega_max(&network, x);
    let bound = max_angular_frequency_bound(&network, x).unwrap();
    assert!(
        bound > 1.001 * exact,
        "{bound} vs {exact}: no room between them"
    );
    // Below 2/ω_G: certified by the bound alone.
    let certified = explicit_check(&network, x, 1.9 / bound).unwrap();
    assert_eq!(certified.source, LimitSource::GershgorinBound);
    assert_eq!(certified.omega_max, bound);
    assert!(certified.dt_crit <= 2.0 / exact);
    // Between 2/ω_G and 2/ω_max: Lanczos, from below and close (92 free DOFs).
    let refined = explicit_check(&network, x, 2.0 / exact * 0.999).unwrap();
    assert_eq!(refined.source, LimitSource::Lanczos);
    assert!(refined.omega_max <= exact * (1.0 + 1e-12));
    assert!(
        (refined.omega_max - exact).abs() <= 1e-4 * exact,
        "{} vs {exact}",
        refined.omega_max
    );
    // Network (b): the bound is exact, so it certifies every stable step.
    let b = network_b();
    let limit = explicit_check(&b, b.initial_positions(), 0.3).unwrap();
    assert_eq!(limit.source, LimitSource::GershgorinBound);
    assert!((limit.dt_crit - 2.0 / 30f64.sqrt()).abs() < 1e-14);
}

/// `network` with every spring's stiffness scaled (some nearly to 0, as a breaking spring) and its
/// rest lengths those of positions moved by `stretch` (as an actuator): same springs,
/// same nodes, other parameters.
fn reparametrised(network: &Network, stretch: f64) -> Network {
    let dim = network.dim();
    let moved: Vec<f64> = network
        .initial_positions()
        .iter()
        .enumerate()
        .map(|(k, v)| v * (1.0 + stretch * ((k % 3) as f64)))
        .collect();
    let springs: Vec<(usize, usize, f64)> = network
        .springs()
        .iter()
        .enumerate()
        .map(|(n, s)| {
            (
                s.i,
                s.j,
                if n % 7 == 0 {
                    1e-9 * s.stiffness
                } else {
                    1.5 * s.stiffness
                },
            )
        })
        .collect();
    let fixed: Vec<usize> = (0..network.node_count())
        .filter(|&n| network.fixed_nodes()[n])
        .collect();
    Network::new(
        dim,
        moved,
        &springs,
        network.node_masses().to_vec(),
        &fixed,
        network.gravity().to_vec(),
    )
    .unwrap()
}

#[test]
fn refreshed_spring_parameters_give_the_gradient_and_steps_of_the_changed_network() {
    for (name, network) in networks() {
        let changed = reparametrised(&network, 0.01);
        let x = perturbed(&network);
        let mut serial = vec![0.0; network.dof_count()];
        add_elastic_gradient(&changed, &x, &mut serial);
        let mut kernel = ParallelGradient::new(&network);
        for threads in [1, 2] {
            let mut refreshed = vec![f64::NAN; network.dof_count()];
            with_threads(threads, || {
                kernel.refresh_springs(&changed);
                kernel.compute(&changed, &x, &mut refreshed)
            });
            assert_eq!(bits(&refreshed), bits(&serial), "{name}, {threads} threads");
        }
        for method in [Method::SymplecticEuler, Method::Verlet] {
            let settings = IntegratorSettings::default();
            let mut fresh = integrator_for(method, &changed, &settings).unwrap();
            let mut stale = Explicit::new(&network, scheme_of(method), 0.0);
            let (mut a, mut b) = (State::at_rest(&network), State::at_rest(&network));
            for step in 0..4 {
                if step == 2 {
                    // Parameters change mid-run: before it, `stale` steps the old network.
                    stale.refresh_springs(&changed);
                }
                let stepped = if step < 2 { &network } else { &changed };
                stale.step(stepped, &mut b, 1e-4).unwrap();
                if step < 2 {
                    let mut old = integrator_for(method, &network, &settings).unwrap();
                    old.step(&network, &mut a, 1e-4).unwrap();
                } else {
                    fresh.reset();
                    fresh.step(&changed, &mut a, 1e-4).unwrap();
                }
            }
            assert_eq!(bits(&a.positions), bits(&b.positions), "{name}, {method}");
            assert_eq!(bits(&a.velocities), bits(&b.velocities), "{name}, {method}");
        }
    }
}

/// Velocity Verlet written out plainly over the free DOFs with the serial gradient
/// (damping `c`, closed form in `vₙ₊₁`): the fused two-pass Verlet must reproduce it.
fn reference_verlet(network: &Network, c: f64, dt: f64, steps: usize) -> State {
    let mut state = State::at_rest(network);
    let n = network.dof_count();
    let gradient_at = |x: &[f64]| {
        let mut g = vec![0.0; n];
        add_elastic_gradient(network, x, &mut g);
        g
    };
    let mut g = gradient_at(&state.positions);
    for _ in 0..steps {
        let (x, v) = (state.positions.clone(), state.velocities.clone());
        for &dof in network.free_dofs() {
            let m = network.dof_masses()[dof];
            let a = (network.external_force(dof) - g[dof]) / m - c * v[dof];
            state.velocities[dof] = v[dof] + 0.5 * dt * a;
            state.positions[dof] = x[dof] + dt * state.velocities[dof];
        }
        g = gradient_at(&state.positions);
        for &dof in network.free_dofs() {
            let m = network.dof_masses()[dof];
            state.velocities[dof] = (state.velocities[dof]
                + 0.5 * dt * ((network.external_force(dof) - g[dof]) / m))
                / (1.0 + 0.5 * dt * c);
        }
        state.time += dt;
    }
    state
}

fn scheme_of(method: Method) -> ExplicitScheme {
    match method {
        Method::ForwardEuler => ExplicitScheme::ForwardEuler,
        Method::Verlet => ExplicitScheme::Verlet,
        _ => ExplicitScheme::SymplecticEuler,
    }
}

fn explicit_run(
    network: &Network,
    method: Method,
    c: f64,
    order: NodeOrder,
    threads: usize,
    steps: usize,
) -> (State, bool) {
    with_threads(threads, || {
        let mut integrator = Explicit::with_order(network, scheme_of(method), c, order);
        let mut state = State::at_rest(network);
        for _ in 0..steps {
            integrator.step(network, &mut state, 1e-4).unwrap();
        }
        (state, integrator.is_renumbered())
    })
}

#[test]
fn fused_verlet_matches_a_plain_reference_loop_bit_for_bit_on_any_threads() {
    for (name, network) in networks() {
        let reference = reference_verlet(&network, 0.0, 1e-4, 6);
        for threads in [1, 2, 3] {
            let (state, _) =
                explicit_run(&network, Method::Verlet, 0.0, NodeOrder::Auto, threads, 6);
            assert_eq!(
                bits(&state.positions),
                bits(&reference.positions),
                "{name}, {threads}"
            );
            assert_eq!(
                bits(&state.velocities),
                bits(&reference.velocities),
                "{name}"
            );
        }
        // Damped: the same states (the damping work is summed per block, so only it may
        // differ from the plain loop's sum, in its last bits).
        let damped = reference_verlet(&network, 0.7, 1e-4, 6);
        let (state, _) = explicit_run(&network, Method::Verlet, 0.7, NodeOrder::Auto, 2, 6);
        assert_eq!(
            bits(&state.positions),
            bits(&damped.positions),
            "{name}, damped"
        );
        assert_eq!(
            bits(&state.velocities),
            bits(&damped.velocities),
            "{name}, damped"
        );
    }
}

#[test]
fn renumbered_runs_equal_runs_in_the_users_numbering_to_the_bit() {
    for (name, network) in networks() {
        for method in [
            Method::SymplecticEuler,
            Method::ForwardEuler,
            Method::Verlet,
        ] {
            for c in [0.0, 0.7] {
                let (plain, renumbered) =
                    explicit_run(&network, method, c, NodeOrder::AsGiven, 1, 8);
                assert!(!renumbered);
                for threads in [1, 2] {
                    let (spatial, renumbered) =
                        explicit_run(&network, method, c, NodeOrder::Spatial, threads, 8);
                    assert!(renumbered);
                    let what = format!("{name}, {method}, c = {c}, {threads} threads");
                    assert_eq!(bits(&spatial.positions), bits(&plain.positions), "{what}");
                    assert_eq!(bits(&spatial.velocities), bits(&plain.velocities), "{what}");
                    assert_eq!(
                        spatial.dissipated.to_bits(),
                        plain.dissipated.to_bits(),
                        "{what}"
                    );
                    assert_eq!(spatial.time.to_bits(), plain.time.to_bits());
                }
            }
        }
    }
}

#[test]
fn auto_renumbers_scattered_numberings_only_and_follows_a_reset_state() {
    let rows = hanging_sheet(120, 120, 0.01, 1e3).unwrap();
    let scattered = shuffled(&sheet_data(120), 11);
    let settings = (ExplicitScheme::SymplecticEuler, 0.0);
    assert!(!Explicit::new(&rows, settings.0, settings.1).is_renumbered());
    let mut integrator = Explicit::new(&scattered, settings.0, settings.1);
    assert!(integrator.is_renumbered());
    // A state changed between steps, announced by `reset`, is what the next step starts
    // from (the internal renumbered copy is refreshed).
    let mut plain = Explicit::with_order(&scattered, settings.0, settings.1, NodeOrder::AsGiven);
    let (mut a, mut b) = (State::at_rest(&scattered), State::at_rest(&scattered));
    for step in 0..5 {
        if step == 3 {
            for s in [&mut a, &mut b] {
                let free = scattered.free_dofs()[10];
                s.positions[free] += 1e-3;
                s.velocities[free] -= 0.5;
            }
            integrator.reset();
            plain.reset();
        }
        integrator.step(&scattered, &mut a, 1e-4).unwrap();
        plain.step(&scattered, &mut b, 1e-4).unwrap();
    }
    assert_eq!(bits(&a.positions), bits(&b.positions));
    assert_eq!(bits(&a.velocities), bits(&b.velocities));
}

#[test]
fn the_divergence_checks_energy_is_the_same_for_any_thread_count_and_near_the_serial_sum() {
    use springnet::analysis::{total_for_divergence_check, Energies};
    // 160² shear sheet: 101,442 springs, seven leaves of the fixed summation tree.
    let network = hanging_sheet(160, 160, 0.01, 1e3).unwrap();
    let mut state = State::at_rest(&network);
    state.positions = perturbed(&network);
    state.velocities = (0..network.dof_count())
        .map(|k| 1e-3 * (k % 11) as f64)
        .collect();
    let serial = Energies::of(&network, &state).total();
    let totals: Vec<u64> = [1, 2, 3]
        .into_iter()
        .map(|t| with_threads(t, || total_for_divergence_check(&network, &state)).to_bits())
        .collect();
    assert!(totals.iter().all(|&t| t == totals[0]), "{totals:?}");
    let total = f64::from_bits(totals[0]);
    assert!(
        (total - serial).abs() <= 1e-12 * serial.abs().max(1.0),
        "{total} vs {serial}"
    );
    assert!(Energies::of(&network, &state).elastic > 0.0);
}

#[test]
fn soft_node_warnings_survive_the_eigen_solve_prefilter_in_2d_and_3d() {
    use springnet::warnings::{structural, Warning};
    let soft = |network: &Network| -> Vec<usize> {
        structural(network)
            .into_iter()
            .flat_map(|w| match w {
                Warning::NoStiffness { node, .. } => vec![node],
                Warning::NoStiffnessNodes { first, .. } => first,
                _ => vec![],
            })
            .collect()
    };
    // Stiff everywhere: a 3D lattice and a 2D shear sheet.
    assert!(soft(&lattice([4, 4, 4], 0.1, 100.0, 5.0).network().unwrap()).is_empty());
    assert!(soft(&hanging_sheet(12, 12, 0.1, 10.0).unwrap()).is_empty());
    // A straight chain has no stiffness across it at rest: every free node is soft.
    for dim in [2, 3] {
        let positions: Vec<f64> = (0..4)
            .flat_map(|n| {
                let mut p = vec![0.0; dim];
                p[0] = n as f64;
                p
            })
            .collect();
        let chain = Network::new(
            dim,
            positions,
            &[(0, 1, 10.0), (1, 2, 20.0), (2, 3, 10.0)],
            vec![1.0; 4],
            &[0, 3],
            default_gravity(dim),
        )
        .unwrap();
        assert_eq!(soft(&chain), vec![1, 2], "{dim}D");
    }
}

/// The kept frames of a run: step, time, positions and velocities (bits).
#[derive(Default)]
struct Frames(Vec<(usize, u64, Vec<u64>, Vec<u64>)>);

impl springnet::simulate::FrameSink for Frames {
    fn frame(&mut self, frame: &springnet::simulate::Frame<'_>) -> std::io::Result<()> {
        let s = frame.state;
        self.0.push((
            frame.step,
            s.time.to_bits(),
            bits(&s.positions),
            bits(&s.velocities),
        ));
        Ok(())
    }
}

/// A run's frames, final state (bits of positions, velocities, time, dissipated), steps
/// completed and error text.
type RunResult = (
    Frames,
    (Vec<u64>, Vec<u64>, u64, u64),
    usize,
    Option<String>,
);

/// A whole `simulate::run` of `network` in `order`.
fn time_loop(
    network: &Network,
    method: Method,
    c: f64,
    order: NodeOrder,
    (dt, steps, every): (f64, usize, usize),
    ceiling: Option<f64>,
    stop_after: Option<usize>,
) -> RunResult {
    use springnet::simulate::{run, Progress, RunOptions, TimeGrid};
    use std::sync::atomic::{AtomicBool, Ordering};
    /// Raises the interrupt flag after step `at`.
    #[derive(Debug)]
    struct StopAt<'a>(usize, &'a AtomicBool);
    impl Progress for StopAt<'_> {
        fn update(&self, step: usize, _: usize, _: f64) {
            if step == self.0 {
                self.1.store(true, Ordering::Relaxed);
            }
        }
    }
    let flag = AtomicBool::new(false);
    let stop = stop_after.map(|at| StopAt(at, &flag));
    let mut integrator = Explicit::with_order(network, scheme_of(method), c, order);
    assert_eq!(integrator.is_renumbered(), order == NodeOrder::Spatial);
    let grid = TimeGrid::new(dt, dt * steps as f64).unwrap();
    let options = RunOptions {
        every,
        energy_ceiling: ceiling,
        interrupt: Some(&flag),
        progress: stop.as_ref().map(|s| s as &dyn Progress),
        ..RunOptions::default()
    };
    let mut frames = Frames::default();
    let outcome = run(
        network,
        &mut integrator,
        State::at_rest(network),
        &grid,
        &options,
        &mut frames,
    );
    let s = &outcome.final_state;
    let last = (
        bits(&s.positions),
        bits(&s.velocities),
        s.time.to_bits(),
        s.dissipated.to_bits(),
    );
    let error = outcome.error.map(|e| e.to_string());
    (frames, last, outcome.steps_completed, error)
}

#[test]
fn renumbered_runs_that_write_back_only_when_read_keep_the_same_frames_to_the_bit() {
    // A renumbered undamped run writes its state back into the user's numbering only at
    // kept frames, energy checks, failures and the end (`Integrator::defer_state`): every
    // frame, the final state and the error must still be those of the run in the user's
    // numbering.
    let network = shuffled(&sheet_data(60), 5);
    for method in [
        Method::SymplecticEuler,
        Method::ForwardEuler,
        Method::Verlet,
    ] {
        for c in [0.0, 0.7] {
            for (ceiling, stop) in [(None, None), (Some(1e9), None), (None, Some(12))] {
                let what = format!("{method}, c = {c}, ceiling {ceiling:?}, stop {stop:?}");
                let grid = (1e-4, 37, 5);
                let plain = time_loop(&network, method, c, NodeOrder::AsGiven, grid, ceiling, stop);
                let renumbered =
                    time_loop(&network, method, c, NodeOrder::Spatial, grid, ceiling, stop);
                assert_eq!(
                    plain.0 .0.len(),
                    if stop.is_some() { 3 } else { 9 },
                    "{what}"
                );
                assert!(plain.0 .0 == renumbered.0 .0, "frames differ: {what}");
                assert!(plain.1 == renumbered.1, "final state differs: {what}");
                assert_eq!(plain.2, renumbered.2, "{what}");
                assert_eq!(plain.3, renumbered.3, "{what}");
                assert_eq!(plain.2, stop.unwrap_or(37), "{what}");
            }
        }
    }
    // A run that diverges (symplectic Euler far above its stability limit) fails at the
    // same step with the same message, its last finite state kept as the last frame.
    let too_large = (2e-2, 400, 7);
    for ceiling in [None, Some(1e3)] {
        let plain = time_loop(
            &network,
            Method::SymplecticEuler,
            0.0,
            NodeOrder::AsGiven,
            too_large,
            ceiling,
            None,
        );
        let renumbered = time_loop(
            &network,
            Method::SymplecticEuler,
            0.0,
            NodeOrder::Spatial,
            too_large,
            ceiling,
            None,
        );
        let error = plain.3.as_deref().expect("the run diverges");
        assert!(error.contains("diverged"), "{error}");
        assert!(plain.2 < 400 && plain.2 % 7 != 0, "{}", plain.2);
        assert_eq!(plain.3, renumbered.3);
        assert_eq!(plain.2, renumbered.2);
        assert!(plain.0 .0 == renumbered.0 .0, "frames differ ({ceiling:?})");
        assert_eq!(plain.0 .0.last().unwrap().0, plain.2);
        assert!(plain.1 == renumbered.1);
    }
}

/// `network` with loads and prescribed motion on every kind of DOF: a ramped load on
/// every 5th free node and a table load on every 7th (`with_loads`), a moving support on
/// every axis of every 11th, every 13th pulled along x only and every 19th held in y only
/// (partly held nodes), each set shifted so that all exist on small networks.
fn loaded(network: &Network, with_loads: bool) -> Network {
    use springnet::physics::loads::{
        LoadProfile, Loading, Motion, MotionKind, NodalLoad, TimeTable,
    };
    let (dim, nodes) = (network.dim(), network.node_count());
    let free: Vec<usize> = (0..nodes).filter(|&n| !network.fixed_nodes()[n]).collect();
    // Every `k`-th free node from the `first`-th, less those of the motions before it.
    let every = |k: usize, first: usize, skip: &[(usize, usize)]| -> Vec<usize> {
        (first..free.len())
            .step_by(k)
            .filter(|n| skip.iter().all(|&(s, f)| n % s != f))
            .map(|n| free[n])
            .collect()
    };
    let pull = |axis: usize| {
        let mut v = vec![0.0; dim];
        v[axis] = 0.01;
        v
    };
    let loads = if with_loads {
        vec![
            NodalLoad {
                nodes: every(5, 0, &[]),
                profile: LoadProfile::Ramp {
                    force: (0..dim).map(|a| 0.3 - 0.2 * a as f64).collect(),
                    duration: 3e-4,
                },
            },
            NodalLoad {
                nodes: every(7, 4, &[]),
                profile: LoadProfile::Table(
                    TimeTable::new(
                        vec![0.0, 2e-4, 1.0],
                        (0..3 * dim).map(|k| 0.1 * k as f64 - 0.25).collect(),
                        dim,
                    )
                    .unwrap(),
                ),
            },
        ]
    } else {
        Vec::new()
    };
    let motions = vec![
        Motion {
            nodes: every(11, 1, &[]),
            axes: [true; 3],
            kind: MotionKind::Velocity(pull(dim - 1)),
        },
        Motion {
            nodes: every(13, 2, &[(11, 1)]),
            axes: [true, false, false],
            kind: MotionKind::Velocity(pull(0)),
        },
        Motion {
            nodes: every(19, 3, &[(11, 1), (13, 2)]),
            axes: [false, true, false],
            kind: MotionKind::Held,
        },
    ];
    let loaded = network
        .clone()
        .with_loading(Loading::new(loads, motions))
        .unwrap();
    assert!(loaded.has_partial_holds());
    loaded
}

/// The explicit step written out plainly over the free DOFs with the serial gradient, the
/// loads at the force's time and the moving DOFs placed at `tₙ₊₁` (Verlet: before its
/// second gradient), the loads' and supports' work by `Loading::step_work`: what the
/// integrators' serial loops do, and the fused passes must reproduce to the bit.
fn reference_loaded(network: &Network, method: Method, c: f64, dt: f64, steps: usize) -> State {
    use springnet::physics::loads::When;
    let (n, dim, loading) = (network.dof_count(), network.dim(), network.loading());
    let gradient_at = |x: &[f64]| {
        let mut g = vec![0.0; n];
        add_elastic_gradient(network, x, &mut g);
        g
    };
    let load_at = |t: f64| {
        let mut f = vec![0.0; n];
        loading.load_into(dim, When::At(t), &mut f);
        f
    };
    let force_per_mass = |g: &[f64], f: &[f64], dof: usize| {
        let m = network.dof_masses()[dof];
        if loading.has_loads() {
            (network.external_force(dof) + f[dof] - g[dof]) / m
        } else {
            (network.external_force(dof) - g[dof]) / m
        }
    };
    let place = |t: f64, state: &mut State| {
        let initial = network.initial_positions();
        let (x, v) = (&mut state.positions, &mut state.velocities);
        loading
            .prescribe(dim, When::At(t), initial, x, Some(v))
            .unwrap();
    };
    let mut state = State::at_rest(network);
    let mut g = gradient_at(&state.positions);
    for _ in 0..steps {
        let t0 = state.time;
        let (x, v) = (state.positions.clone(), state.velocities.clone());
        let mut work = 0.0;
        let (load_now, load_next) = (load_at(t0), load_at(t0 + dt));
        if method == Method::Verlet {
            for &dof in network.free_dofs() {
                let a = force_per_mass(&g, &load_now, dof) - c * v[dof];
                state.velocities[dof] = v[dof] + 0.5 * dt * a;
                state.positions[dof] = x[dof] + dt * state.velocities[dof];
            }
            place(t0 + dt, &mut state);
            g = gradient_at(&state.positions);
            for &dof in network.free_dofs() {
                let v_new = (state.velocities[dof]
                    + 0.5 * dt * force_per_mass(&g, &load_next, dof))
                    / (1.0 + 0.5 * dt * c);
                let m = network.dof_masses()[dof];
                work += c * m * 0.5 * (v[dof] + v_new) * (state.positions[dof] - x[dof]);
                state.velocities[dof] = v_new;
            }
        } else {
            let g = gradient_at(&x);
            for &dof in network.free_dofs() {
                let v_new = v[dof] + dt * (force_per_mass(&g, &load_now, dof) - c * v[dof]);
                let moved = if method == Method::SymplecticEuler {
                    v_new
                } else {
                    v[dof]
                };
                state.positions[dof] = x[dof] + dt * moved;
                state.velocities[dof] = v_new;
                let m = network.dof_masses()[dof];
                work += c * m * v[dof] * (state.positions[dof] - x[dof]);
            }
            place(t0 + dt, &mut state);
        }
        let (external, supports) = loading.step_work(network, t0, t0 + dt, &x, &state.positions);
        state.load_work += external;
        state.support_work += supports;
        state.dissipated += work;
        state.time += dt;
    }
    state
}

#[test]
fn loads_and_motion_in_the_fused_passes_match_a_plain_reference_loop_bit_for_bit() {
    let bases = [
        ("sheet 120²", hanging_sheet(120, 120, 0.01, 1e3).unwrap()),
        ("shuffled sheet 60²", shuffled(&sheet_data(60), 1)),
        (
            "shuffled lattice 12³",
            shuffled(&lattice([12, 12, 12], 0.1, 100.0, 5.0), 3),
        ),
        ("sheet 3²", hanging_sheet(3, 3, 0.1, 10.0).unwrap()),
    ];
    let mut checked = 0;
    for (name, base) in &bases {
        for with_loads in [true, false] {
            let network = loaded(base, with_loads);
            for method in [
                Method::SymplecticEuler,
                Method::ForwardEuler,
                Method::Verlet,
            ] {
                for c in [0.0, 0.7] {
                    let reference = reference_loaded(&network, method, c, 1e-4, 6);
                    assert!(reference.support_work != 0.0, "{name}: the supports work");
                    if with_loads {
                        assert!(reference.load_work != 0.0, "{name}: the loads work");
                    }
                    for threads in [1, 2, 3] {
                        let (state, renumbered) =
                            explicit_run(&network, method, c, NodeOrder::Auto, threads, 6);
                        let case = format!(
                            "{name}, loads {with_loads}, {method}, c = {c}, {threads} threads"
                        );
                        assert!(!renumbered, "{case}: loaded networks keep their numbering");
                        assert_eq!(bits(&state.positions), bits(&reference.positions), "{case}");
                        assert_eq!(
                            bits(&state.velocities),
                            bits(&reference.velocities),
                            "{case}"
                        );
                        assert_eq!(
                            state.load_work.to_bits(),
                            reference.load_work.to_bits(),
                            "{case}"
                        );
                        assert_eq!(
                            state.support_work.to_bits(),
                            reference.support_work.to_bits(),
                            "{case}"
                        );
                        // The damping work is summed per node block, then over the blocks
                        // (the same for any thread count), not in one chain: round-off.
                        let tolerance = 1e-12 * reference.dissipated.abs();
                        assert!(
                            (state.dissipated - reference.dissipated).abs() <= tolerance,
                            "{case}: dissipated {} vs {}",
                            state.dissipated,
                            reference.dissipated
                        );
                        assert_eq!(c == 0.0, state.dissipated == 0.0, "{case}");
                        checked += 1;
                    }
                }
            }
        }
    }
    assert_eq!(checked, 4 * 2 * 3 * 2 * 3);
}

#[test]
fn refreshing_some_springs_gives_the_gradient_of_a_kernel_built_afresh() {
    for (name, base) in networks() {
        let mut network = base.clone();
        let mut kernel = ParallelGradient::new(&network);
        let count = network.springs().len();
        // Every 3rd spring re-lengthened, every 7th broken (some straddle two blocks).
        let changed: Vec<usize> = (0..count).filter(|s| s % 3 == 0 || s % 7 == 0).collect();
        for &s in &changed {
            if s % 7 == 0 {
                network.set_stiffness(s, 0.0).unwrap();
            } else {
                let l = network.springs()[s].rest_length;
                network.set_rest_length(s, l * 1.01).unwrap();
            }
        }
        kernel.refresh_some_springs(&network, &mut changed.iter().copied());
        let x = perturbed(&network);
        let mut refreshed = vec![f64::NAN; network.dof_count()];
        kernel.compute(&network, &x, &mut refreshed);
        let mut afresh = vec![f64::NAN; network.dof_count()];
        ParallelGradient::new(&network).compute(&network, &x, &mut afresh);
        assert_eq!(bits(&refreshed), bits(&afresh), "{name}");
        let mut before = vec![0.0; network.dof_count()];
        ParallelGradient::new(&base).compute(&base, &x, &mut before);
        assert_ne!(
            bits(&before),
            bits(&afresh),
            "{name}: the changes change the gradient"
        );
    }
}
