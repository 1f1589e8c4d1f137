//! The integrators' behaviour beyond their order: energy on network (b), the static
//! equilibrium, forward Euler's convergence and divergence, damping against a closed
//! form, and the explicit stability limit.

mod common;

use springnet::integrate::{integrator_for, IntegratorSettings, Method, State};
use springnet::io::scenario::{Overrides, Scenario, TimeSettings};
use springnet::network::{default_gravity, Network};
use springnet::runner::{run_scenario, Failure, ScenarioRun};
use springnet::simulate::{DivergenceCause, RunError};
use springnet::solve::{IncrementalPotential, NewtonError, NewtonSettings, NewtonSolver};

/// Homework network (b) (`examples/homework-b`, Δt = 0.1 s to 100 s) run with `method`
/// into a fresh folder, with `edit` applied to the scenario first.
fn run_homework_b(method: Method, edit: impl FnOnce(&mut Scenario)) -> ScenarioRun {
    let mut scenario =
        Scenario::from_file(&common::example("homework-b").join("scenario.toml")).unwrap();
    scenario.integrator.method = method;
    edit(&mut scenario);
    let out = common::fresh_dir(&format!("integrators-{method}-{}", scenario.dt()));
    run_scenario(&scenario, &out).unwrap()
}

/// `(t, total)` from a run's `energy.csv`.
fn total_energy(run: &ScenarioRun) -> Vec<(f64, f64)> {
    let path = run
        .files
        .iter()
        .find(|f| f.ends_with("energy.csv"))
        .unwrap();
    let (header, rows) = common::read_csv(path);
    assert_eq!(header, ["t", "kinetic", "elastic", "gravity", "total"]);
    rows.iter().map(|r| (r[0], r[4])).collect()
}

/// Least-squares slope of `y` against `t`.
fn trend(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let mt = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sty: f64 = points.iter().map(|(t, y)| (t - mt) * (y - my)).sum();
    let stt: f64 = points.iter().map(|(t, _)| (t - mt).powi(2)).sum();
    sty / stt
}

/// Largest `|E − E₀|` over the first and over the second half of a run, as shares of
/// the available energy `available`.
fn drift_by_half(energy: &[(f64, f64)], available: f64) -> (f64, f64) {
    let start = energy[0].1;
    let max = |part: &[(f64, f64)]| {
        part.iter()
            .map(|(_, e)| (e - start).abs() / available)
            .fold(0.0, f64::max)
    };
    let half = energy.len() / 2;
    (max(&energy[..half]), max(&energy[half..]))
}

#[test]
fn implicit_euler_loses_nearly_all_the_available_energy_on_network_b() {
    let run = run_homework_b(Method::ImplicitEuler, |_| {});
    let lost = run.summary.energy_lost_fraction.unwrap();
    // Issue #3: "Implicit Euler loses more than 95 % of E₀ − E_eq".
    assert!(lost > 0.95, "lost {lost}");
    assert!(lost < 1.0 + 1e-6, "it cannot lose more than it has: {lost}");
}

#[test]
fn newmark_keeps_the_energy_of_network_b_without_drift() {
    let run = run_homework_b(Method::Newmark, |_| {});
    let lost = run.summary.energy_lost_fraction.unwrap();
    // Issue #3: "Newmark loses less than 3 % of it, and its total energy shows no drift".
    assert!(lost.abs() < 0.03, "lost {lost}");
    let available = run.summary.energy.as_ref().unwrap().available.unwrap();
    let energy = total_energy(&run);
    // The energy error oscillates (about ±1.5 %) but does not grow: its trend over the
    // 100 s is below 0.1 % of the available energy, and both halves peak alike.
    let over_run = trend(&energy) * 100.0 / available;
    assert!(over_run.abs() < 1e-3, "trend over the run {over_run}");
    let (first, second) = drift_by_half(&energy, available);
    assert!(second < 1.1 * first + 1e-3, "{first} then {second}");
}

#[test]
fn symplectic_euler_and_verlet_keep_a_bounded_energy_error_at_a_stable_dt() {
    // Δt = 0.1 s is below Δt_crit = 2/√30 ≈ 0.365 s of network (b).
    for (method, bound) in [(Method::SymplecticEuler, 0.25), (Method::Verlet, 0.05)] {
        let run = run_homework_b(method, |_| {});
        assert_eq!(
            run.summary.status,
            springnet::RunStatus::Completed,
            "{method}"
        );
        let available = run.summary.energy.as_ref().unwrap().available.unwrap();
        let energy = total_energy(&run);
        let (first, second) = drift_by_half(&energy, available);
        assert!(
            first < bound && second < bound,
            "{method}: {first}, {second}"
        );
        assert!(second < 1.1 * first, "{method}: growing {first} → {second}");
        let over_run = trend(&energy) * 100.0 / available;
        assert!(over_run.abs() < 1e-2, "{method}: trend {over_run}");
    }
}

#[test]
fn static_equilibrium_of_network_b_agrees_with_the_end_of_the_implicit_run() {
    let equilibrium = run_homework_b(Method::Static, |_| {});
    let eq = equilibrium.summary.equilibrium.as_ref().unwrap();
    // Issue #3 asked for "positions whose residual is below 1e-10"; issue 12 made that
    // 1e-10 of the force scale, here the stiffest spring's 20 N.
    assert!(eq.residual_norm <= 2e-9, "{}", eq.residual_norm);
    let settled = run_homework_b(Method::ImplicitEuler, |_| {});
    for (a, b) in eq
        .positions
        .iter()
        .flatten()
        .zip(settled.summary.final_state.positions.iter().flatten())
    {
        // After 100 s implicit Euler is at rest to within 1e-6 m.
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
    // ... and its energy is the one both runs measure their losses against.
    let e_eq = settled
        .summary
        .energy
        .as_ref()
        .unwrap()
        .equilibrium
        .unwrap();
    assert_eq!(e_eq, eq.potential_energy);
}

#[test]
fn plain_newton_fails_on_network_b_at_rest_and_the_regularised_solve_does_not() {
    let scenario =
        Scenario::from_file(&common::example("homework-b").join("scenario.toml")).unwrap();
    let network = springnet::io::load_network(&scenario).unwrap();
    let phi = IncrementalPotential::new(&network, network.initial_positions(), 0.0);
    let settings = NewtonSettings {
        tolerance: 1e-10,
        max_iterations: 200,
        ..Default::default()
    };
    // Node 1 sits between two horizontal springs at their rest length: no stiffness
    // across them, a singular Hessian.
    let mut x = network.initial_positions().to_vec();
    let plain = NewtonSolver::try_new(&network, settings)
        .unwrap()
        .solve(&phi, &mut x);
    assert!(
        matches!(plain, Err(NewtonError::Factorization { iteration: 0, .. })),
        "{plain:?}"
    );
    let mut x = network.initial_positions().to_vec();
    let report = NewtonSolver::try_new(&network, settings)
        .unwrap()
        .solve_regularized(&phi, &mut x)
        .unwrap();
    assert!(report.residual_norm < 1e-10);
    assert!(x[3] < -0.5, "node 1 hangs below its start: y = {}", x[3]);
}

/// Node positions of network (b) after `[0, 1]` s with `method` and `dt`.
fn network_b_at_one_second(method: Method, dt: f64) -> Vec<f64> {
    let run = run_homework_b(method, |s| {
        s.time = Some(TimeSettings { dt, end: 1.0 });
        s.output.every = 1_000_000;
        s.integrator.tolerance = 1e-10;
    });
    assert_eq!(run.summary.status, springnet::RunStatus::Completed);
    run.summary
        .final_state
        .positions
        .iter()
        .flatten()
        .copied()
        .collect()
}

#[test]
fn forward_euler_converges_on_network_b_as_dt_shrinks() {
    // Reference: Newmark (second order, checked against DOP853 in tests/convergence.rs)
    // at Δt = 1e-5, accurate to about 1e-9 m.
    let reference = network_b_at_one_second(Method::Newmark, 1e-5);
    let errors: Vec<f64> = [1e-3, 1e-4, 1e-5]
        .iter()
        .map(|&dt| {
            network_b_at_one_second(Method::ForwardEuler, dt)
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    eprintln!("forward Euler on network (b) at t = 1 s: errors {errors:?}");
    // First order: ten times smaller per decade of Δt.
    for pair in errors.windows(2) {
        let ratio = pair[0] / pair[1];
        assert!((8.0..12.5).contains(&ratio), "{errors:?}");
    }
    assert!(errors[2] < 1e-3, "{errors:?}");
}

#[test]
fn forward_euler_over_100_s_at_dt_0_01_stops_with_the_divergence_error() {
    let run = run_homework_b(Method::ForwardEuler, |s| {
        s.apply(&Overrides {
            dt: Some(0.01),
            ..Overrides::default()
        })
    });
    assert_eq!(run.summary.status, springnet::RunStatus::Failed);
    let Some(Failure::Run(RunError::Diverged(divergence))) = &run.error else {
        panic!("expected a divergence, got {:?}", run.error);
    };
    assert!(matches!(
        divergence.cause,
        DivergenceCause::Energy { .. } | DivergenceCause::NonFinite
    ));
    let limit = divergence.initial_limit.unwrap();
    // ω_max = √30 rad/s at t = 0 (node 1: 10 + 20 N/m on 1 kg).
    assert!((limit.omega_max - 30f64.sqrt()).abs() < 1e-9 * 30f64.sqrt());
    let message = run.summary.error.as_deref().unwrap();
    assert!(
        message.contains(&format!("step {}", divergence.step)),
        "{message}"
    );
    assert!(
        message.contains("Δt_crit = 2/ω_max = 0.3651 s"),
        "{message}"
    );
    // Everything up to the blow-up is on disk: the last frame is where it stopped.
    let (_, rows) = common::read_csv(&run.files[0]);
    assert_eq!(rows.len(), divergence.step + 1);
    assert_eq!(rows.last().unwrap()[0], divergence.time);
    assert!(rows.iter().flatten().all(|v| v.is_finite()));
}

/// One node hanging from a fixed one on a vertical spring (k = 100 N, l = 1 m, m = 1 kg):
/// it moves along the spring's axis, where the spring is linear, so `ω = 10 rad/s` and
/// with damping `c` the downward displacement is the damped oscillator's closed form.
fn hanging_mass() -> Network {
    Network::new(
        2,
        vec![0.0, 0.0, 0.0, -1.0],
        &[(0, 1, 100.0)],
        vec![1.0; 2],
        &[0],
        default_gravity(2),
    )
    .unwrap()
}

/// Closed form of `ü = g − ω² u − c u̇`, `u(0) = u̇(0) = 0` (underdamped): with
/// `ζ = c/(2ω)`, `ω_d = ω√(1 − ζ²)`, `u_eq = g/ω²`,
/// `u = u_eq [1 − e^{−ζωt}(cos ω_d t + ζω/ω_d sin ω_d t)]`,
/// `u̇ = u_eq (ω²/ω_d) e^{−ζωt} sin ω_d t`. Returns `(u, u̇)`.
fn damped_oscillator(omega: f64, c: f64, t: f64) -> (f64, f64) {
    let g = 9.81;
    let zeta = c / (2.0 * omega);
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    let u_eq = g / (omega * omega);
    let decay = (-zeta * omega * t).exp();
    let u =
        u_eq * (1.0 - decay * ((omega_d * t).cos() + zeta * omega / omega_d * (omega_d * t).sin()));
    let du = u_eq * omega * omega / omega_d * decay * (omega_d * t).sin();
    (u, du)
}

#[test]
fn damping_follows_the_closed_form_in_every_method_and_is_counted() {
    let network = hanging_mass();
    let c = 2.0; // ζ = 0.1
    let (u, du) = damped_oscillator(10.0, c, 1.0);
    // Energy the damper took by t = 1 s: E₀ − E(1) of the exact motion (x stays 0).
    let exact_energy = 0.5 * du * du + 0.5 * 100.0 * u * u - 9.81 * u;
    let exact_dissipated = -exact_energy;
    for (method, order) in [
        (Method::ImplicitEuler, 1.0),
        (Method::Newmark, 2.0),
        (Method::ForwardEuler, 1.0),
        (Method::SymplecticEuler, 1.0),
        (Method::Verlet, 2.0),
    ] {
        let settings = IntegratorSettings {
            newton: common::newton_tolerance(1e-12),
            damping: c,
            ..Default::default()
        };
        let run_to_one = |dt: f64| {
            let mut integrator = integrator_for(method, &network, &settings).unwrap();
            let mut state = State::at_rest(&network);
            let mut counted = 0.0;
            for _ in 0..(1.0 / dt).round() as usize {
                counted += integrator
                    .step(&network, &mut state, dt)
                    .unwrap()
                    .damping_work;
            }
            assert_eq!(counted, state.dissipated, "{method}");
            assert_eq!(state.positions[2], 0.0, "{method}: x stays on the axis");
            state
        };
        let errors: Vec<(f64, f64)> = [1e-3, 1e-4]
            .iter()
            .map(|&dt| {
                let state = run_to_one(dt);
                let position = (state.positions[3] - (-1.0 - u)).abs();
                let dissipated = (state.dissipated - exact_dissipated).abs();
                (position, dissipated)
            })
            .collect();
        let observed = (errors[0].0 / errors[1].0).log10();
        assert!(
            (observed - order).abs() < 0.1,
            "{method}: position errors {errors:?}, order {observed}"
        );
        // The dissipated energy converges too, to within 1 % at Δt = 1e-4 for the first-
        // order methods and far closer for the second-order ones.
        let relative = errors[1].1 / exact_dissipated;
        let bound = if order == 1.0 { 1e-2 } else { 1e-5 };
        assert!(relative < bound, "{method}: dissipated off by {relative}");
    }
}

#[test]
fn newmark_conserves_the_energy_of_a_linear_network_at_any_dt() {
    // Δt = 0.5 s is 2.5× the explicit limit 2/ω = 0.2 s; the average-acceleration rule
    // is unconditionally stable and conserves a linear system's energy exactly.
    let network = hanging_mass();
    let settings = IntegratorSettings {
        newton: common::newton_tolerance(1e-12),
        ..Default::default()
    };
    let mut newmark = integrator_for(Method::Newmark, &network, &settings).unwrap();
    let mut state = State::at_rest(&network);
    let start = springnet::analysis::Energies::of(&network, &state).total();
    let available = 0.5 * 9.81 * 9.81 / 100.0; // ½ m g²/ω² above the equilibrium
    for _ in 0..1000 {
        newmark.step(&network, &mut state, 0.5).unwrap();
        let energy = springnet::analysis::Energies::of(&network, &state).total();
        assert!(
            (energy - start).abs() < 1e-9 * available,
            "{energy} vs {start}"
        );
    }
}

/// A scenario of [`hanging_mass`] run with `method` at `dt` for 20 s.
fn hanging_mass_run(method: Method, dt: f64) -> ScenarioRun {
    let path = common::write_case(
        &format!("stability-{method}-{dt}"),
        "0 0\n0 -1\n",
        "0 1 100\n",
        &format!("fixed = [0]\n[integrator]\nmethod = \"{method}\""),
        &format!("dt = {dt}\nend = 20"),
    );
    let scenario = Scenario::from_file(&path).unwrap();
    run_scenario(&scenario, &path.parent().unwrap().join("out")).unwrap()
}

#[test]
fn explicit_methods_are_stable_just_below_dt_crit_and_diverge_just_above() {
    // ω = 10 rad/s, so Δt_crit = 2/ω = 0.2 s exactly.
    for method in [Method::SymplecticEuler, Method::Verlet] {
        let below = hanging_mass_run(method, 0.19);
        assert_eq!(
            below.summary.status,
            springnet::RunStatus::Completed,
            "{method}"
        );
        let limit = below.summary.stability_limit.unwrap();
        assert!((limit.dt_crit - 0.2).abs() < 1e-12, "{limit:?}");
        let above = hanging_mass_run(method, 0.21);
        assert_eq!(
            above.summary.status,
            springnet::RunStatus::Failed,
            "{method}"
        );
        assert!(
            matches!(above.error, Some(Failure::Run(RunError::Diverged(_)))),
            "{method}: {:?}",
            above.error
        );
    }
}

#[test]
fn reusing_the_factorization_reaches_the_same_converged_steps_with_fewer_factorizations() {
    use springnet::integrate::{ImplicitEuler, Integrator};
    use springnet::solve::Reuse;
    // A 30 × 30 hanging sheet (1,740 free DOFs), 10 implicit steps of 0.01 s.
    let network = springnet::generate::hanging_sheet(30, 30, 0.01, 1e3).unwrap();
    let mut finals = Vec::new();
    let mut factorizations = Vec::new();
    let mut iterations = Vec::new();
    for reuse in [Reuse::Never, Reuse::Always] {
        let settings = NewtonSettings {
            tolerance: 1e-8,
            reuse_factorization: reuse,
            ..Default::default()
        };
        let mut euler = ImplicitEuler::try_new(&network, settings).unwrap();
        let mut state = State::at_rest(&network);
        let mut total = 0;
        for _ in 0..10 {
            total += euler
                .step(&network, &mut state, 0.01)
                .unwrap()
                .newton_iterations;
        }
        finals.push(state.positions);
        factorizations.push(euler.newton().factorizations());
        iterations.push(total);
    }
    // Never: one factorisation per iteration; Always: far fewer.
    assert_eq!(factorizations[0], iterations[0]);
    assert!(
        3 * factorizations[1] < factorizations[0],
        "{factorizations:?}"
    );
    // Both meet the 1e-8 N tolerance each step: with M/Δt² = 1e4 N/m per kg, positions
    // agree to about 1e-12 m.
    let difference = finals[0]
        .iter()
        .zip(&finals[1])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(difference < 1e-10, "{difference}");
}

#[test]
fn conjugate_gradients_reach_the_steps_cholesky_reaches() {
    use springnet::integrate::{ImplicitEuler, Integrator};
    use springnet::solve::LinearSolver;
    let network = springnet::generate::hanging_sheet(30, 30, 0.01, 1e3).unwrap();
    let mut finals = Vec::new();
    for linear_solver in [LinearSolver::Cholesky, LinearSolver::Cg] {
        let settings = NewtonSettings {
            tolerance: 1e-8,
            linear_solver,
            ..Default::default()
        };
        let mut euler = ImplicitEuler::try_new(&network, settings).unwrap();
        let mut state = State::at_rest(&network);
        for _ in 0..10 {
            euler.step(&network, &mut state, 1e-3).unwrap();
        }
        if linear_solver == LinearSolver::Cg {
            assert!(euler.newton().cholesky().is_none());
            assert!(euler.newton().cg_iterations() > 0);
        }
        finals.push(state.positions);
    }
    // Both meet 1e-8 N per step; M/Δt² = 1e6 N/m per kg: positions agree to ~1e-14 m.
    let difference = finals[0]
        .iter()
        .zip(&finals[1])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(difference < 1e-11, "{difference}");
}
