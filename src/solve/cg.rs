//! Conjugate gradients with a Jacobi (diagonal) preconditioner, on the Newton matrix in
//! its lower-triangular CSC pattern: the linear solver for small time steps, where
//! `M/Δt²` dominates the matrix, it is well conditioned, and a few iterations beat a
//! factorisation. Every buffer is sized once.

use super::linear::LinearSolveError;
use crate::physics::assembly::HessianPattern;

/// Preconditioned conjugate gradients on a symmetric positive definite matrix.
#[derive(Clone, Debug)]
pub struct JacobiCg {
    inverse_diagonal: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    /// CG iterations over all solves.
    pub iterations_total: usize,
}

impl JacobiCg {
    /// Buffers for matrices of `n` rows.
    pub fn new(n: usize) -> Self {
        Self {
            inverse_diagonal: vec![0.0; n],
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
            iterations_total: 0,
        }
    }

    /// Solves `A x = b` from `x = 0`, `A` being the symmetric matrix whose lower triangle
    /// `values` holds in `pattern`'s layout, until `‖b − A x‖ ≤ relative · ‖b‖` or `2n`
    /// iterations (then `x` is the best iterate, still a descent direction). Returns the
    /// iterations taken.
    pub fn solve(
        &mut self,
        pattern: &HessianPattern,
        values: &[f64],
        b: &[f64],
        x: &mut [f64],
        relative: f64,
    ) -> Result<usize, LinearSolveError> {
        let n = b.len();
        let symbolic = pattern.symbolic();
        let (col_ptr, row_idx) = (symbolic.col_ptr(), symbolic.row_idx());
        for (j, inverse) in self.inverse_diagonal.iter_mut().enumerate() {
            // The diagonal is the first entry of each lower-triangular column.
            let p = col_ptr[j];
            debug_assert_eq!(row_idx[p], j);
            let d = values[p];
            if d <= 0.0 || d.is_nan() {
                return Err(LinearSolveError::NotPositiveDefinite { pivot: j });
            }
            *inverse = 1.0 / d;
        }
        x.fill(0.0);
        self.r.copy_from_slice(b);
        let b_norm = norm(b);
        let target = relative * b_norm;
        for ((z, r), d) in self.z.iter_mut().zip(&self.r).zip(&self.inverse_diagonal) {
            *z = r * d;
        }
        self.p.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        for iteration in 0..2 * n.max(1) {
            if norm(&self.r) <= target {
                self.iterations_total += iteration;
                return Ok(iteration);
            }
            multiply(col_ptr, row_idx, values, &self.p, &mut self.q);
            let pq = dot(&self.p, &self.q);
            if pq <= 0.0 || pq.is_nan() {
                return Err(LinearSolveError::NotPositiveDefinite { pivot: iteration });
            }
            let alpha = rz / pq;
            for ((x, r), (p, q)) in x
                .iter_mut()
                .zip(self.r.iter_mut())
                .zip(self.p.iter().zip(&self.q))
            {
                *x += alpha * p;
                *r -= alpha * q;
            }
            for ((z, r), d) in self.z.iter_mut().zip(&self.r).zip(&self.inverse_diagonal) {
                *z = r * d;
            }
            let rz_next = dot(&self.r, &self.z);
            let beta = rz_next / rz;
            rz = rz_next;
            for (p, z) in self.p.iter_mut().zip(&self.z) {
                *p = z + beta * *p;
            }
        }
        self.iterations_total += 2 * n.max(1);
        Ok(2 * n.max(1))
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `y = A p` for the symmetric matrix with lower-triangular CSC `col_ptr`, `row_idx`,
/// `values`.
fn multiply(col_ptr: &[usize], row_idx: &[usize], values: &[f64], p: &[f64], y: &mut [f64]) {
    y.fill(0.0);
    for j in 0..p.len() {
        let column = col_ptr[j]..col_ptr[j + 1];
        let pj = p[j];
        let mut yj = 0.0;
        for (&i, &a) in row_idx[column.clone()].iter().zip(&values[column]) {
            y[i] += a * pj;
            if i != j {
                yj += a * p[i];
            }
        }
        y[j] += yj;
    }
}
