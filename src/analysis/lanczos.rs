//! The largest eigenvalue of a symmetric operator by Lanczos iteration with full
//! reorthogonalisation (Golub & Van Loan, *Matrix Computations*, 4th ed., §10.1).
//!
//! After `j` steps the largest eigenvalue of the `j × j` tridiagonal matrix `T_j` (a Ritz
//! value) approaches the operator's largest eigenvalue from below, far faster than power
//! iteration when the top of the spectrum is clustered. The iteration stops when that Ritz
//! value changes by less than [`RITZ_TOLERANCE`] (relative) over [`CHECK_EVERY`] steps,
//! when the Krylov space is invariant, or after `max_steps`.

/// Relative change of the largest Ritz value at which the iteration stops.
pub const RITZ_TOLERANCE: f64 = 1e-11;
/// Steps between two looks at the Ritz values.
const CHECK_EVERY: usize = 4;

/// The largest eigenvalue of the symmetric `n × n` operator `apply` (`apply(v, out)` sets
/// `out = A v`), from the start vector `start`, in at most `max_steps` steps; the second
/// value is the number of steps taken. `None` if a value is not finite or `start` is 0.
pub fn largest_eigenvalue(
    start: &[f64],
    max_steps: usize,
    mut apply: impl FnMut(&[f64], &mut [f64]),
) -> Option<(f64, usize)> {
    use faer::{ColRef, Mat};
    let n = start.len();
    let norm = dot(start, start).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    let max_steps = max_steps.clamp(1, n.max(1));
    // The orthonormal Krylov basis, one column per step (faer's matrix-vector products
    // do the reorthogonalisation, the bulk of the work).
    let mut basis = Mat::<f64>::zeros(n, max_steps);
    let column =
        |basis: &Mat<f64>, j: usize| -> Vec<f64> { (0..n).map(|i| basis[(i, j)]).collect() };
    for (i, v) in start.iter().enumerate() {
        basis[(i, 0)] = v / norm;
    }
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut q = column(&basis, 0);
    let mut w = vec![0.0; n];
    let mut previous = f64::NAN;
    for step in 1..=max_steps {
        apply(&q, &mut w);
        let a = dot(&q, &w);
        alpha.push(a);
        // The three-term recurrence, then one classical Gram–Schmidt pass against every
        // earlier vector: the recurrence removes the large components, the pass the
        // rounding that would otherwise make Ritz values repeat.
        w.iter_mut().zip(&q).for_each(|(wi, qi)| *wi -= a * qi);
        if let Some(&b) = beta.last() {
            let before = basis.col(step - 2);
            for (i, wi) in w.iter_mut().enumerate() {
                *wi -= b * before[i];
            }
        }
        let filled = basis.as_ref().subcols(0, step);
        let coefficients = filled.transpose() * ColRef::from_slice(&w);
        let projection = filled * &coefficients;
        for (i, wi) in w.iter_mut().enumerate() {
            *wi -= projection[i];
        }
        let b = dot(&w, &w).sqrt();
        if !(a.is_finite() && b.is_finite()) {
            return None;
        }
        let invariant = b <= 1e-14 * a.abs().max(f64::MIN_POSITIVE);
        if step % CHECK_EVERY == 0 || step == max_steps || invariant {
            let ritz = largest_ritz_value(&alpha, &beta)?;
            if invariant || (ritz - previous).abs() <= RITZ_TOLERANCE * ritz.abs() {
                return Some((ritz, step));
            }
            previous = ritz;
            if step == max_steps {
                return Some((ritz, step));
            }
        }
        beta.push(b);
        for (i, (qi, wi)) in q.iter_mut().zip(&w).enumerate() {
            *qi = wi / b;
            basis[(i, step)] = *qi;
        }
    }
    largest_ritz_value(&alpha, &beta).map(|r| (r, max_steps))
}

/// The largest eigenvalue of the symmetric tridiagonal matrix with diagonal `alpha` and
/// off-diagonal `beta` (one shorter, or as long: the extra entry is ignored).
fn largest_ritz_value(alpha: &[f64], beta: &[f64]) -> Option<f64> {
    let k = alpha.len();
    let mut t = faer::Mat::<f64>::zeros(k, k);
    for i in 0..k {
        t[(i, i)] = alpha[i];
        if i + 1 < k {
            t[(i + 1, i)] = beta[i];
            t[(i, i + 1)] = beta[i];
        }
    }
    t.self_adjoint_eigenvalues(faer::Side::Lower)
        .ok()
        .and_then(|values| values.last().copied())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_top_of_a_clustered_spectrum() {
        // Diagonal operator with eigenvalues 1, 2, …, 400 and a cluster 999.9, 1000 at the
        // top: power iteration needs ~10⁵ steps to tell 1000 from 999.9; Lanczos does not.
        let mut diagonal: Vec<f64> = (1..=400).map(f64::from).collect();
        diagonal.extend([999.9, 1000.0]);
        let start: Vec<f64> = (0..diagonal.len()).map(|k| 1.0 + (k % 7) as f64).collect();
        let (largest, steps) = largest_eigenvalue(&start, 120, |v, out| {
            for ((o, d), x) in out.iter_mut().zip(&diagonal).zip(v) {
                *o = d * x;
            }
        })
        .unwrap();
        assert!(
            (largest - 1000.0).abs() < 1e-9,
            "{largest} after {steps} steps"
        );
        assert!(steps < 120, "{steps}");
    }

    #[test]
    fn a_small_operator_is_solved_exactly_when_the_space_is_invariant() {
        let (largest, steps) = largest_eigenvalue(&[1.0, 1.0], 10, |v, out| {
            out[0] = 2.0 * v[0] + v[1];
            out[1] = v[0] + 2.0 * v[1];
        })
        .unwrap();
        assert!((largest - 3.0).abs() < 1e-14);
        assert!(steps <= 2);
        assert!(largest_eigenvalue(&[0.0, 0.0], 10, |_, _| {}).is_none());
    }
}
