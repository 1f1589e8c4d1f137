//! The spring kernels and their global assembly against central finite differences and
//! the course's published test vector.
#![allow(clippy::needless_range_loop)] // dense index math reads best as written

use approx::assert_abs_diff_eq;
use proptest::prelude::*;
use springnet::network::{Network, FIXED_DOF};
use springnet::physics::assembly::{self, HessianPattern};
use springnet::physics::spring::{energy, gradient, hessian_block, HessianMode};

/// Central difference step, relative to the spring's length scale.
const H: f64 = 1e-6;

/// The full `2D` gradient `[∂E/∂xᵢ, ∂E/∂xⱼ]` from the kernel.
fn full_gradient<const D: usize>(k: f64, l: f64, x: &[f64]) -> Vec<f64> {
    let (xi, xj) = split::<D>(x);
    let g = gradient::<D>(k, l, &xi, &xj);
    g.iter().copied().chain(g.iter().map(|v| -v)).collect()
}

fn split<const D: usize>(x: &[f64]) -> ([f64; D], [f64; D]) {
    (x[..D].try_into().unwrap(), x[D..2 * D].try_into().unwrap())
}

fn check_spring<const D: usize>(k: f64, l: f64, x: Vec<f64>) {
    let scale = k / l; // N/m, the size of the Hessian entries
    let exact = {
        let (xi, xj) = split::<D>(&x);
        hessian_block::<D>(k, l, &xi, &xj, HessianMode::Exact)
    };
    let g = full_gradient::<D>(k, l, &x);
    for b in 0..2 * D {
        let mut plus = x.clone();
        let mut minus = x.clone();
        plus[b] += H;
        minus[b] -= H;
        // Gradient against the difference of the energy.
        let e = |y: &[f64]| {
            let (yi, yj) = split::<D>(y);
            energy::<D>(k, l, &yi, &yj)
        };
        let fd_gradient = (e(&plus) - e(&minus)) / (2.0 * H);
        assert_abs_diff_eq!(g[b], fd_gradient, epsilon = 1e-6 * scale.max(1.0));
        // Hessian column b against the difference of the gradient.
        let (gp, gm) = (
            full_gradient::<D>(k, l, &plus),
            full_gradient::<D>(k, l, &minus),
        );
        for a in 0..2 * D {
            let fd = (gp[a] - gm[a]) / (2.0 * H);
            let sign = if (a < D) == (b < D) { 1.0 } else { -1.0 };
            let analytic = sign * exact[a % D][b % D];
            assert_abs_diff_eq!(analytic, fd, epsilon = 1e-6 * scale.max(1.0));
        }
    }
}

fn spring_strategy(dim: usize) -> impl Strategy<Value = (f64, f64, Vec<f64>)> {
    (
        0.1f64..1e3,
        0.2f64..3.0,
        proptest::collection::vec(-1.5f64..1.5, 2 * dim),
    )
        .prop_filter("nodes at least 0.1 m apart", move |(_, _, x)| {
            (0..dim).map(|a| (x[a] - x[dim + a]).powi(2)).sum::<f64>() > 0.01
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn derivatives_match_finite_differences_2d((k, l, x) in spring_strategy(2)) {
        check_spring::<2>(k, l, x);
    }

    #[test]
    fn derivatives_match_finite_differences_3d((k, l, x) in spring_strategy(3)) {
        check_spring::<3>(k, l, x);
    }

    /// The projected block is positive semidefinite and equals the exact one when the
    /// spring is stretched.
    #[test]
    fn projected_hessian_is_positive_semidefinite((k, l, x) in spring_strategy(3)) {
        let (xi, xj) = split::<3>(&x);
        let projected = hessian_block::<3>(k, l, &xi, &xj, HessianMode::Projected);
        let exact = hessian_block::<3>(k, l, &xi, &xj, HessianMode::Exact);
        let length = (0..3).map(|a| (xi[a] - xj[a]).powi(2)).sum::<f64>().sqrt();
        if length >= l {
            prop_assert_eq!(projected, exact);
        }
        // vᵀ H v ≥ 0 for a few directions, including the transverse ones.
        for v in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, -2.0, 0.5]] {
            let q: f64 = (0..3).map(|a| (0..3).map(|b| v[a] * projected[a][b] * v[b]).sum::<f64>()).sum();
            prop_assert!(q >= -1e-9 * k / l, "vᵀHv = {q}");
        }
    }
}

/// The course's published test vector (values rounded to 4 significant digits, so the
/// tolerance is half a unit in the last digit): k = 3.1416e3, l = 0.05,
/// xᵢ = (0.0062, −0.0420), xⱼ = (0.0500, −0.0661).
#[test]
fn course_test_vector() {
    let (k, l) = (3.1416e3, 0.05);
    let x = [0.0062, -0.0420, 0.0500, -0.0661];
    let g = full_gradient::<2>(k, l, &x);
    let expected_gradient = [0.4129, -0.2272, -0.4129, 0.2272];
    for (a, e) in g.iter().zip(expected_gradient) {
        assert_abs_diff_eq!(*a, e, epsilon = 0.5e-4);
    }
    let h = hessian_block::<2>(k, l, &[x[0], x[1]], &[x[2], x[3]], HessianMode::Exact);
    let expected = [
        [4.8228, -2.6542, -4.8228, 2.6542],
        [-2.6542, 1.4595, 2.6542, -1.4595],
        [-4.8228, 2.6542, 4.8228, -2.6542],
        [2.6542, -1.4595, -2.6542, 1.4595],
    ];
    for a in 0..4 {
        for b in 0..4 {
            let sign = if (a < 2) == (b < 2) { 1.0 } else { -1.0 };
            assert_abs_diff_eq!(sign * h[a % 2][b % 2], 1e4 * expected[a][b], epsilon = 0.5);
        }
    }
}

/// A small irregular network: 7 nodes, 12 springs of varied stiffness, two fixed nodes,
/// deformed away from its rest shape so that some springs are stretched and some
/// compressed.
fn irregular_network(dim: usize) -> (Network, Vec<f64>) {
    let base: Vec<f64> = (0..7 * dim)
        .map(|i| ((i * 37 % 11) as f64) * 0.3 - 1.0 + 0.05 * i as f64)
        .collect();
    let springs: Vec<(usize, usize, f64)> = [
        (0, 1),
        (1, 2),
        (2, 3),
        (3, 4),
        (4, 5),
        (5, 6),
        (6, 0),
        (0, 3),
        (1, 4),
        (2, 5),
        (3, 6),
        (1, 5),
    ]
    .iter()
    .enumerate()
    .map(|(n, &(i, j))| (i, j, 1.0 + 3.0 * n as f64))
    .collect();
    let network = Network::new(
        dim,
        base.clone(),
        &springs,
        vec![1.5; 7],
        &[2, 6],
        vec![0.0; dim],
    )
    .unwrap();
    let deformed = base
        .iter()
        .enumerate()
        .map(|(i, x)| x + 0.2 * ((i * 7 % 5) as f64 - 2.0))
        .collect();
    (network, deformed)
}

/// The assembled gradient against the difference of the assembled energy, and the sparse
/// Hessian (pattern, slot map, lower triangle) against the difference of the gradient.
fn check_assembly(dim: usize) {
    let (network, x) = irregular_network(dim);
    let n = network.dof_count();
    let grad = |y: &[f64]| {
        let mut g = vec![0.0; n];
        assembly::add_elastic_gradient(&network, y, &mut g);
        g
    };
    let g = grad(&x);
    let pattern = HessianPattern::new(&network);
    let mut values = vec![0.0; pattern.nnz()];
    let mass_weight = 2.5;
    pattern.fill(&network, &x, mass_weight, HessianMode::Exact, &mut values);
    // Expand the lower-triangular CSC matrix to dense.
    let symbolic = pattern.symbolic();
    let free = network.free_dofs().len();
    let mut dense = vec![vec![0.0; free]; free];
    for c in 0..free {
        for idx in symbolic.col_ptr()[c]..symbolic.col_ptr()[c + 1] {
            let r = symbolic.row_idx()[idx];
            assert!(r >= c, "only the lower triangle is stored");
            dense[r][c] = values[idx];
            dense[c][r] = values[idx];
        }
    }
    let free_index = network.free_index();
    for b in 0..n {
        let mut plus = x.clone();
        let mut minus = x.clone();
        plus[b] += H;
        minus[b] -= H;
        let fd_gradient = (assembly::elastic_energy(&network, &plus)
            - assembly::elastic_energy(&network, &minus))
            / (2.0 * H);
        assert_abs_diff_eq!(g[b], fd_gradient, epsilon = 1e-6);
        if free_index[b] == FIXED_DOF {
            continue;
        }
        let (gp, gm) = (grad(&plus), grad(&minus));
        for a in 0..n {
            if free_index[a] == FIXED_DOF {
                continue;
            }
            let fd = (gp[a] - gm[a]) / (2.0 * H)
                + if a == b {
                    mass_weight * network.dof_masses()[a]
                } else {
                    0.0
                };
            let (fa, fb) = (free_index[a] as usize, free_index[b] as usize);
            assert_abs_diff_eq!(dense[fa][fb], fd, epsilon = 1e-5);
        }
    }
}

#[test]
fn assembled_gradient_and_hessian_match_finite_differences_2d() {
    check_assembly(2);
}

#[test]
fn assembled_gradient_and_hessian_match_finite_differences_3d() {
    check_assembly(3);
}

/// The sparse pattern holds, column by column with rows ascending, exactly the diagonal of
/// every free DOF and each free-free coupling of a spring's lower triangle, once: a set of
/// every (column, row) pair, built here spring by spring, against the pattern's columns.
fn check_pattern(dim: usize) {
    let (network, _) = irregular_network(dim);
    let free_index = network.free_index();
    let free = network.free_dofs().len();
    let mut expected = std::collections::BTreeSet::new();
    for f in 0..free {
        expected.insert((f, f));
    }
    for s in network.springs() {
        let dofs: Vec<usize> = (0..dim)
            .map(|a| s.i * dim + a)
            .chain((0..dim).map(|a| s.j * dim + a))
            .collect();
        for &r in &dofs {
            for &c in &dofs {
                let (r, c) = (free_index[r], free_index[c]);
                if r != FIXED_DOF && c != FIXED_DOF && r >= c {
                    expected.insert((c as usize, r as usize));
                }
            }
        }
    }
    let pattern = HessianPattern::new(&network);
    let symbolic = pattern.symbolic();
    let mut stored = Vec::new();
    for c in 0..free {
        for idx in symbolic.col_ptr()[c]..symbolic.col_ptr()[c + 1] {
            stored.push((c, symbolic.row_idx()[idx]));
        }
    }
    assert_eq!(stored, expected.into_iter().collect::<Vec<_>>());
    assert_eq!(pattern.nnz(), stored.len());
    assert!(
        network.springs().len() > free / 2,
        "a network with couplings to check"
    );
}

#[test]
fn hessian_pattern_is_every_coupling_once_in_ascending_rows_2d() {
    check_pattern(2);
}

#[test]
fn hessian_pattern_is_every_coupling_once_in_ascending_rows_3d() {
    check_pattern(3);
}
