//! Implicit Euler against closed forms, symmetry and an independently computed static
//! equilibrium.
#![allow(clippy::needless_range_loop)] // dense index math reads best as written

mod common;

use approx::assert_abs_diff_eq;
use springnet::integrate::{Integrator, State};
use springnet::io::{load_network, scenario::Scenario};
use springnet::network::{default_gravity, Network};
use springnet::solve::NewtonSettings;

const G: f64 = 9.81;

/// A mass `m` on a vertical spring (stiffness `k`, rest length `l`) whose other end is a
/// fixed node at the origin, released at rest at the rest length: hanging below the node
/// (`above = false`, the spring stretches) or standing on it (`above = true`, the spring
/// is compressed and its exact Hessian has a negative transverse entry, which the
/// projected Newton matrix clamps).
///
/// Along the axis the spring is linear: `E = ½ (k/l) (L − l)²`. With `ω² = k/(m l)`, the
/// static deflection `u_eq = m g l / k` and the offset `w = u − u_eq` of the deflection
/// `u` (downwards), implicit Euler is the linear map
/// `(wₙ₊₁, vₙ₊₁) = [(1, h), (−hω², 1)] (wₙ, vₙ) / (1 + h²ω²)`. Its eigenvalues are
/// `1/(1 ∓ i hω) = ρ e^{±iφ}` with `ρ = 1/√(1 + h²ω²)` and `φ = atan(hω)`, so from
/// `w₀ = −u_eq`, `v₀ = 0`:
///
/// ```text
/// wₙ = −u_eq ρⁿ cos(nφ),    vₙ = ω u_eq ρⁿ sin(nφ),    y = ±l − u_eq − w,  dy/dt = −v
/// ```
///
/// Returns the final state.
fn vertical_spring_against_closed_form(
    k: f64,
    l: f64,
    m: f64,
    h: f64,
    steps: i32,
    above: bool,
) -> State {
    let start = if above { l } else { -l };
    let network = Network::new(
        2,
        vec![0.0, 0.0, 0.0, start],
        &[(0, 1, k)],
        vec![m, m],
        &[0],
        default_gravity(2),
    )
    .unwrap();
    let (mut euler, mut state) =
        common::implicit_euler_at_rest(&network, common::newton_tolerance(1e-10));
    let omega = (k / (m * l)).sqrt();
    let u_eq = m * G * l / k;
    let rho = 1.0 / (1.0 + h * h * omega * omega).sqrt();
    let phi = (h * omega).atan();
    for n in 1..=steps {
        let stats = euler.step(&network, &mut state, h).unwrap();
        // The axial problem is quadratic: one Newton step, and at most one more to
        // confirm the tolerance.
        assert!(
            stats.newton_iterations <= 2,
            "step {n}: {} iterations",
            stats.newton_iterations
        );
        let decay = rho.powi(n);
        let w = -u_eq * decay * (n as f64 * phi).cos();
        let v = omega * u_eq * decay * (n as f64 * phi).sin();
        assert_abs_diff_eq!(state.positions[3], start - u_eq - w, epsilon = 1e-12);
        assert_abs_diff_eq!(state.velocities[3], -v, epsilon = 1e-9);
        assert_eq!(state.positions[2], 0.0, "the mass stays on the axis");
    }
    state
}

#[test]
fn hanging_mass_matches_the_closed_form_of_implicit_euler() {
    let state = vertical_spring_against_closed_form(100.0, 1.0, 1.0, 0.01, 2000, false);
    // After 20 s (ρ²⁰⁰⁰ ≈ 4e-5) it has nearly settled at the static stretch m g l / k.
    assert_abs_diff_eq!(state.positions[3], -(1.0 + 9.81 / 100.0), epsilon = 1e-6);
}

#[test]
fn standing_mass_on_a_compressed_spring_matches_the_closed_form() {
    vertical_spring_against_closed_form(400.0, 0.5, 2.0, 0.02, 500, true);
}

fn homework_b() -> (Scenario, Network) {
    let scenario =
        Scenario::from_file(&common::example("homework-b").join("scenario.toml")).unwrap();
    let network = load_network(&scenario).unwrap();
    (scenario, network)
}

/// Node 3 hangs from nodes 0 and 2 by two springs of equal stiffness and mirror-image
/// geometry, and no spring joins it to node 1: its x stays exactly 1.
#[test]
fn network_b_node_3_stays_on_the_symmetry_axis() {
    let (scenario, network) = homework_b();
    let (mut euler, mut state) = common::implicit_euler_at_rest(&network, scenario.newton());
    let mut lowest: f64 = 0.0;
    for _ in 0..1000 {
        euler.step(&network, &mut state, scenario.dt()).unwrap();
        assert_eq!(state.positions[6], 1.0);
        lowest = lowest.min(state.positions[7]);
    }
    assert!(lowest < -2.0, "node 3 did move down (lowest y = {lowest})");
}

/// The net force `Σ k ε u + m g` (N) on the free nodes of network (b), written out here
/// from the physics, independently of springnet. `q = [x1, y1, x3, y3]`; the springs
/// are 0–1 (k = 10, l = 1), 1–2 (k = 20, l = 1), 0–3 and 2–3 (k = 5, l = √2), with
/// nodes 0 at (0, 0) and 2 at (2, 0) fixed and 1 kg per node.
fn force_b(q: &[f64; 4]) -> [f64; 4] {
    let anchors = [[0.0, 0.0], [2.0, 0.0]];
    let mut f = [0.0, -G, 0.0, -G];
    let mut pull = |free: usize, anchor: [f64; 2], k: f64, rest: f64| {
        let (dx, dy) = (q[2 * free] - anchor[0], q[2 * free + 1] - anchor[1]);
        let length = (dx * dx + dy * dy).sqrt();
        let tension = k * (length / rest - 1.0);
        f[2 * free] -= tension * dx / length;
        f[2 * free + 1] -= tension * dy / length;
    };
    pull(0, anchors[0], 10.0, 1.0);
    pull(0, anchors[1], 20.0, 1.0);
    pull(1, anchors[0], 5.0, 2f64.sqrt());
    pull(1, anchors[1], 5.0, 2f64.sqrt());
    f
}

/// Drives `residual` to zero from `guess` by a damped Newton iteration with a
/// finite-difference Jacobian and dense Gaussian elimination — a solver that shares no
/// code with springnet's.
fn solve_dense(
    residual: impl Fn(&[f64; 4]) -> [f64; 4],
    guess: [f64; 4],
    tolerance: f64,
) -> [f64; 4] {
    let norm = |f: &[f64; 4]| f.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut q = guess;
    for _ in 0..100 {
        let r = residual(&q);
        if norm(&r) < tolerance {
            return q;
        }
        // [J | −r] with J by central differences.
        let mut jac = [[0.0; 5]; 4];
        for b in 0..4 {
            let mut plus = q;
            let mut minus = q;
            plus[b] += 1e-7;
            minus[b] -= 1e-7;
            let (rp, rm) = (residual(&plus), residual(&minus));
            for a in 0..4 {
                jac[a][b] = (rp[a] - rm[a]) / 2e-7;
            }
        }
        for a in 0..4 {
            jac[a][4] = -r[a];
        }
        // Gaussian elimination with partial pivoting.
        for c in 0..4 {
            let p = (c..4)
                .max_by(|&i, &j| jac[i][c].abs().total_cmp(&jac[j][c].abs()))
                .unwrap();
            jac.swap(c, p);
            for row in c + 1..4 {
                let factor = jac[row][c] / jac[c][c];
                for cc in c..5 {
                    jac[row][cc] -= factor * jac[c][cc];
                }
            }
        }
        let mut step = [0.0; 4];
        for row in (0..4).rev() {
            step[row] = (jac[row][4] - (row + 1..4).map(|cc| jac[row][cc] * step[cc]).sum::<f64>())
                / jac[row][row];
        }
        // Halve the step until the residual decreases.
        let mut alpha = 1.0;
        loop {
            let trial: [f64; 4] = std::array::from_fn(|a| q[a] + alpha * step[a]);
            if norm(&residual(&trial)) < norm(&r) || alpha < 1e-8 {
                q = trial;
                break;
            }
            alpha *= 0.5;
        }
    }
    panic!("the reference solve did not converge");
}

/// The static equilibrium of network (b): zero net force, from a sagged guess (at rest
/// node 1 has no vertical stiffness, so the start itself is singular).
fn independent_equilibrium_b() -> [f64; 4] {
    solve_dense(|q| force_b(q).map(|f| -f), [1.0, -0.5, 1.0, -1.5], 1e-13)
}

/// springnet's implicit Euler on network (b) against an independent implementation of
/// the same scheme: each step solves `(q − qₙ − h vₙ)/h² − F(q)/m = 0` with
/// [`solve_dense`] and [`force_b`]. Over the first 20 s (the whole transient) the two
/// agree to the solver tolerances.
#[test]
fn network_b_matches_an_independent_implicit_euler() {
    let (scenario, network) = homework_b();
    let settings = NewtonSettings {
        tolerance: 1e-10,
        ..scenario.newton()
    };
    let (mut euler, mut state) = common::implicit_euler_at_rest(&network, settings);
    let h = 0.1;
    let (mut q, mut v) = ([1.0, 0.0, 1.0, -1.0], [0.0; 4]);
    for n in 1..=200 {
        euler.step(&network, &mut state, h).unwrap();
        let (q_old, v_old) = (q, v);
        q = solve_dense(
            |x| {
                let f = force_b(x);
                std::array::from_fn(|a| (x[a] - q_old[a] - h * v_old[a]) / (h * h) - f[a])
            },
            q_old,
            1e-11,
        );
        v = std::array::from_fn(|a| (q[a] - q_old[a]) / h);
        let free = [2, 3, 6, 7].map(|dof| state.positions[dof]);
        for a in 0..4 {
            // Residuals of 1e-10 N against M/h² = 100 N/m: ~1e-12 m per step. The largest
            // differences seen were 1.0e-11 m and 1.9e-11 m/s.
            assert_abs_diff_eq!(free[a], q[a], epsilon = 1e-10);
            assert_abs_diff_eq!(state.velocities[[2, 3, 6, 7][a]], v[a], epsilon = 2e-10);
        }
        assert!(n < 10 || q[1] < -0.5, "node 1 has sagged by step {n}");
    }
}

#[test]
fn network_b_settles_at_the_independent_static_equilibrium() {
    let equilibrium = independent_equilibrium_b();
    // The reference itself: node 3 on the axis and, at equilibrium, below its start.
    assert_abs_diff_eq!(equilibrium[2], 1.0, epsilon = 1e-12);
    assert!(equilibrium[1] < 0.0 && equilibrium[3] < -1.0);

    let (scenario, network) = homework_b();
    let (mut euler, mut state) = common::implicit_euler_at_rest(&network, scenario.newton());
    for _ in 0..1000 {
        euler.step(&network, &mut state, 0.1).unwrap();
    }
    assert_at_equilibrium_b(&state, &equilibrium);
}

/// The free nodes 1 and 3 of network (b) are at `equilibrium`. A residual of 1e-6 N
/// against stiffnesses of order 10 N/m leaves about 1e-7 m.
fn assert_at_equilibrium_b(state: &State, equilibrium: &[f64; 4]) {
    let free = [2, 3, 6, 7].map(|dof| state.positions[dof]);
    for (a, b) in free.iter().zip(equilibrium) {
        assert_abs_diff_eq!(*a, *b, epsilon = 1e-6);
    }
}

/// Δt = 10 s on network (b): the first Newton step from rest moves node 1 by about
/// g Δt² ≈ 1000 m, since nothing resists it transversally at t = 0. The line search on
/// Φ brings every step to convergence, and the heavily damped run ends at the same
/// equilibrium.
#[test]
fn large_time_step_converges_through_the_line_search() {
    let (scenario, network) = homework_b();
    let (mut euler, mut state) = common::implicit_euler_at_rest(&network, scenario.newton());
    let mut max_iterations = 0;
    for _ in 0..20 {
        let stats = euler.step(&network, &mut state, 10.0).unwrap();
        max_iterations = max_iterations.max(stats.newton_iterations);
    }
    assert!(max_iterations <= scenario.integrator.max_iterations);
    assert_at_equilibrium_b(&state, &independent_equilibrium_b());
}

/// A stiff chain whose middle node carries a large load at a large Δt: the springs end
/// stretched to several times their length, and every step still converges to the
/// tolerance.
#[test]
fn strongly_stretched_stiff_chain_converges() {
    let network = Network::new(
        2,
        vec![0.0, 0.0, 1.0, 0.0, 2.0, 0.0],
        &[(0, 1, 1e4), (1, 2, 1e4)],
        vec![1.0, 1e4, 1.0],
        &[0, 2],
        vec![0.0, -9.81],
    )
    .unwrap();
    let (mut euler, mut state) =
        common::implicit_euler_at_rest(&network, NewtonSettings::default());
    for _ in 0..50 {
        euler.step(&network, &mut state, 1.0).unwrap();
    }
    // Equilibrium: 2 k ε sinθ = m g with sinθ = |y| / L and ε = L − 1 (l = 1).
    let (y, length) = (
        state.positions[3],
        (1.0 + state.positions[3].powi(2)).sqrt(),
    );
    assert!(length > 3.0, "strongly stretched: L = {length}");
    assert_abs_diff_eq!(
        2.0 * 1e4 * (length - 1.0) * (-y / length),
        1e4 * 9.81,
        epsilon = 1e-5
    );
}

/// A free node with no spring falls freely. Implicit Euler gives `vₙ₊₁ = vₙ − g h` and
/// `yₙ₊₁ = yₙ + h vₙ₊₁`, so `yₙ = y₀ − g h² n(n+1)/2` and `vₙ = −g h n` exactly.
#[test]
fn free_node_falls_as_implicit_euler_predicts() {
    // Nodes 0 and 1 are fixed and joined by a spring; node 2 is free and unconnected.
    let network = Network::new(
        2,
        vec![0.0, 0.0, 1.0, 0.0, 5.0, 3.0],
        &[(0, 1, 10.0)],
        vec![1.0, 1.0, 2.5],
        &[0, 1],
        vec![0.0, -G],
    )
    .unwrap();
    let (mut euler, mut state) =
        common::implicit_euler_at_rest(&network, NewtonSettings::default());
    let h = 0.05;
    for n in 1..=200 {
        euler.step(&network, &mut state, h).unwrap();
        let n = n as f64;
        assert_abs_diff_eq!(
            state.positions[5],
            3.0 - G * h * h * n * (n + 1.0) / 2.0,
            epsilon = 1e-9
        );
        assert_abs_diff_eq!(state.velocities[5], -G * h * n, epsilon = 1e-9);
        assert_eq!(state.positions[4], 5.0);
        assert_eq!(
            &state.positions[..4],
            &[0.0, 0.0, 1.0, 0.0],
            "fixed nodes stay"
        );
    }
}

/// With every node fixed there is nothing to solve: the run completes and nothing moves.
#[test]
fn network_with_every_node_fixed_stays_put() {
    let network = Network::new(
        2,
        vec![0.0, 0.0, 1.0, 0.0],
        &[(0, 1, 10.0)],
        vec![1.0; 2],
        &[0, 1],
        vec![0.0, -G],
    )
    .unwrap();
    let (mut euler, mut state) =
        common::implicit_euler_at_rest(&network, NewtonSettings::default());
    for _ in 0..10 {
        assert_eq!(
            euler
                .step(&network, &mut state, 0.1)
                .unwrap()
                .newton_iterations,
            0
        );
    }
    assert_eq!(state.positions, network.initial_positions());
}

/// At Δt = 1e-6 s the inertia term `M/Δt²` is 1e12 N/m, so the residual cannot be
/// resolved below about 1e12 · 2.2e-16 · |x| ≈ 1e-3 N — far above the default tolerance of
/// 1e-6 N. Newton then accepts the rounding floor instead of failing every step. In the
/// first millisecond node 1 falls freely (no vertical stiffness at rest): y = −½ g t².
#[test]
fn tiny_time_step_converges_at_the_rounding_floor() {
    let (scenario, network) = homework_b();
    let (mut euler, mut state) = common::implicit_euler_at_rest(&network, scenario.newton());
    for _ in 0..1000 {
        euler.step(&network, &mut state, 1e-6).unwrap();
    }
    let free_fall = -0.5 * G * 1e-3f64.powi(2);
    assert!(
        (state.positions[3] / free_fall - 1.0).abs() < 1e-2,
        "y1 = {}",
        state.positions[3]
    );
}
