//! The static equilibrium of a cloth pinned at two corners (issue 12, part 3): released
//! flat, its springs buckle as it falls, so the stiffness matrix is singular at the start
//! and indefinite on the way. The reference of the energy figures must still be a
//! minimum of the energy, checked here independently of the solver: the residual from
//! the spring forces summed in the test, the Hessian by central differences of that
//! force and a dense Cholesky (positive definite: a strict local minimum), and the
//! energy raised by every perturbation tried. And `static` meets its force-relative
//! tolerance on a 100 × 100 sheet, where a fixed 1e-10 N is below rounding.

mod common;

use springnet::generate;
use springnet::network::Network;
use springnet::physics::assembly::{add_elastic_gradient, elastic_energy, gravity_energy};
use springnet::reference::{self, force_scale, QUICK_ITERATIONS, RELATIVE_TOLERANCE};
use springnet::solve::NewtonSettings;

fn cloth(n: usize) -> Network {
    generate::cloth(n, n, 0.1, 1000.0, (n * n) as f64)
        .network()
        .expect("a cloth")
}

fn potential(network: &Network, x: &[f64]) -> f64 {
    elastic_energy(network, x) + gravity_energy(network, x)
}

/// `∂V/∂x` on the free DOFs: the springs' forces summed here, minus the weights.
fn free_gradient(network: &Network, x: &[f64]) -> Vec<f64> {
    let mut gradient = vec![0.0; x.len()];
    add_elastic_gradient(network, x, &mut gradient);
    network
        .free_dofs()
        .iter()
        .map(|&dof| gradient[dof] - network.external_force(dof))
        .collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// Whether the symmetric `n × n` matrix `a` (row-major) is positive definite: a dense
/// Cholesky that meets no pivot ≤ 0; the smallest pivot.
fn cholesky_smallest_pivot(mut a: Vec<f64>, n: usize) -> f64 {
    let mut smallest = f64::INFINITY;
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        smallest = smallest.min(d);
        if d <= 0.0 {
            return d;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    smallest
}

/// A fixed pseudo-random sequence in [−1, 1).
fn unit_noise(seed: u64, count: usize) -> Vec<f64> {
    let mut state = seed | 1;
    (0..count)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            2.0 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        })
        .collect()
}

#[test]
fn the_reference_of_a_pinned_cloth_is_a_minimum_of_its_energy() {
    let network = cloth(12);
    let start = network.initial_positions();
    let eq = reference::equilibrium(&network, NewtonSettings::default(), start, QUICK_ITERATIONS)
        .expect("the reference equilibrium of a 12 × 12 cloth");
    let x = &eq.positions;
    let free = network.free_dofs().to_vec();
    let n = free.len();

    // The residual, summed here, is within the relative tolerance, and is what the
    // solver reported.
    let tolerance = RELATIVE_TOLERANCE * force_scale(&network);
    let residual = norm(&free_gradient(&network, x));
    assert!(
        residual <= tolerance,
        "residual {residual:e} > {tolerance:e} N"
    );
    assert!((residual - eq.residual_norm).abs() <= 1e-3 * tolerance);
    assert!((potential(&network, x) - eq.potential_energy).abs() < 1e-9);

    // It has fallen: the energy is far below the flat start's (0 J).
    assert!(
        eq.potential_energy < -0.5 * 9.81 * 142.0 * 0.5,
        "{}",
        eq.potential_energy
    );

    // The Hessian by central differences of the force (step h), symmetrised: positive
    // definite, so a strict local minimum (not a saddle, where the flat cloth's
    // symmetric descent would lead).
    let h = 1e-6;
    let mut hessian = vec![0.0; n * n];
    let mut probe = x.clone();
    for (column, &dof) in free.iter().enumerate() {
        probe[dof] = x[dof] + h;
        let plus = free_gradient(&network, &probe);
        probe[dof] = x[dof] - h;
        let minus = free_gradient(&network, &probe);
        probe[dof] = x[dof];
        for row in 0..n {
            hessian[row * n + column] = (plus[row] - minus[row]) / (2.0 * h);
        }
    }
    let mut asymmetry = 0.0_f64;
    for i in 0..n {
        for j in 0..i {
            let (a, b) = (hessian[i * n + j], hessian[j * n + i]);
            asymmetry = asymmetry.max((a - b).abs());
            hessian[i * n + j] = 0.5 * (a + b);
            hessian[j * n + i] = 0.5 * (a + b);
        }
    }
    assert!(
        asymmetry < 1e-3,
        "finite-difference Hessian asymmetric by {asymmetry:e}"
    );
    let pivot = cholesky_smallest_pivot(hessian, n);
    assert!(
        pivot > 0.0,
        "the Hessian is not positive definite (pivot {pivot:e})"
    );

    // Every perturbation tried raises the energy: 20 random directions of every free
    // DOF, at 1 mm and 1 cm of the largest move.
    let v0 = potential(&network, x);
    for seed in 1..=20 {
        let direction = unit_noise(seed, n);
        for amplitude in [1e-3, 1e-2] {
            let mut moved = x.clone();
            for (&dof, d) in free.iter().zip(&direction) {
                moved[dof] += amplitude * d;
            }
            let raised = potential(&network, &moved) - v0;
            assert!(
                raised > 0.0,
                "seed {seed}, {amplitude} m: the energy fell by {:e} J",
                -raised
            );
        }
    }
}

#[test]
fn the_cloths_of_the_readme_reach_their_reference() {
    // 10 × 10 and 30 × 30: the bounded iterations are enough for both (50 × 50, the
    // README's size, in bench/reference.sh: 121 iterations).
    for n in [10, 30] {
        let network = cloth(n);
        let eq = reference::equilibrium(
            &network,
            NewtonSettings::default(),
            network.initial_positions(),
            QUICK_ITERATIONS,
        )
        .unwrap_or_else(|reason| panic!("{n} × {n} cloth: {reason}"));
        let tolerance = RELATIVE_TOLERANCE * force_scale(&network);
        assert!(eq.residual_norm <= tolerance, "{n}: {}", eq.residual_norm);
        assert!(eq.iterations < QUICK_ITERATIONS, "{n}: {}", eq.iterations);
    }
}

#[test]
fn static_converges_on_a_100_by_100_sheet() {
    // Its residual stalls near 1e-9 N in rounding: the old fixed 1e-10 N failed after
    // 200 iterations. The tolerance is now min(tolerance, 1e-10 × 97,119 N of weight).
    let dir = common::fresh_dir("static-sheet-100");
    let input = dir.join("input");
    common::ok(common::springnet(&[
        "generate",
        "sheet",
        "--nx",
        "100",
        "--ny",
        "100",
        "--out",
        common::s(&input),
    ]));
    let out = dir.join("out");
    let stdout = common::ok(common::springnet(&[
        "run",
        common::s(&input.join("scenario.toml")),
        "--method",
        "static",
        "--no-plots",
        "--out",
        common::s(&out),
    ]));
    assert!(stdout.contains("static equilibrium: residual"), "{stdout}");
    let summary = common::summary(&out);
    assert_eq!(summary["status"], "completed", "{summary}");
    let residual = summary["equilibrium"]["residual_norm"]
        .as_f64()
        .expect("a residual");
    // The default tolerance 1e-6 N is the smaller here.
    assert!(residual <= 1e-6, "{residual:e}");
    let _ = std::fs::remove_dir_all(&dir);
}
