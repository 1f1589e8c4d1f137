//! Sparse Cholesky with a symbolic factorisation computed once and reused.
//!
//! The Newton matrix of an implicit step keeps its sparsity pattern for the whole run,
//! so [`SparseCholesky::try_new`] orders (AMD) and analyses it once; every Newton
//! iteration then only refactorises the values ([`SparseCholesky::factorize`]) into a
//! buffer that was sized up front, with scratch memory that was sized up front.
//!
//! Two choices are made by size, from measurements on this project's networks (release,
//! 2-core machine; `springnet run … --no-energy`):
//! * up to [`DENSE_MAX_SIZE`] rows the matrix is factorised as a dense copy, which beats
//!   the sparse machinery there (network (b), 4 DOFs, 100,000 steps: 80 ms sparse);
//! * from [`SUPERNODAL_MIN_SIZE`] rows faer's supernodal factorisation is forced: its own
//!   flop-ratio heuristic picks the simplicial one for a 30 × 30 cloth (2,694 DOFs), which
//!   is 3× slower there (0.18 s against 0.06 s for 10 steps) and 2× on a 30 × 30 sheet,
//!   while below a few hundred rows the simplicial one is as fast or faster.

use crate::physics::assembly::HessianPattern;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Side};
use thiserror::Error;

/// A failure of the sparse linear solve.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LinearSolveError {
    /// The symbolic analysis failed (out of memory or index overflow).
    #[error("symbolic Cholesky analysis failed: {0}")]
    Symbolic(String),
    /// The matrix is not numerically positive definite.
    #[error(
        "Cholesky factorisation failed: the Newton matrix is not positive definite (pivot {pivot})"
    )]
    NotPositiveDefinite {
        /// The pivot (in the fill-reducing order) that was not positive.
        pivot: usize,
    },
}

/// Matrices of at most this many rows are factorised densely.
pub const DENSE_MAX_SIZE: usize = 24;
/// Matrices of at least this many rows are factorised by supernodes.
pub const SUPERNODAL_MIN_SIZE: usize = 200;

/// A sparse `L Lᵀ` factorisation of a matrix with the pattern of a [`HessianPattern`]
/// (dense for the smallest ones).
pub struct SparseCholesky {
    symbolic: SymbolicCholesky<usize>,
    factor_values: Vec<f64>,
    scratch: MemBuffer,
    factored: bool,
    /// The dense `L` (row-major, `n × n`) when the matrix is at most [`DENSE_MAX_SIZE`].
    dense: Option<Vec<f64>>,
}

impl std::fmt::Debug for SparseCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseCholesky")
            .field("size", &self.symbolic.nrows())
            .field("factor_nnz", &self.factor_values.len())
            .finish()
    }
}

impl SparseCholesky {
    /// Orders and analyses `pattern` once, and sizes the factor and all scratch memory.
    pub fn try_new(pattern: &HessianPattern) -> Result<Self, LinearSolveError> {
        Self::build(pattern, true)
    }

    fn build(pattern: &HessianPattern, allow_dense: bool) -> Result<Self, LinearSolveError> {
        let n = pattern.size();
        let supernodal_flop_ratio_threshold = if n >= SUPERNODAL_MIN_SIZE {
            SupernodalThreshold::FORCE_SUPERNODAL
        } else {
            SupernodalThreshold::AUTO
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold,
                ..Default::default()
            },
        )
        .map_err(|e| LinearSolveError::Symbolic(format!("{e:?}")))?;
        let par = Par::Seq;
        let scratch = MemBuffer::new(
            symbolic
                .factorize_numeric_llt_scratch::<f64>(par, Default::default())
                .or(symbolic.solve_in_place_scratch::<f64>(1, par)),
        );
        Ok(Self {
            factor_values: vec![0.0; symbolic.len_val()],
            symbolic,
            scratch,
            factored: false,
            dense: (allow_dense && n <= DENSE_MAX_SIZE).then(|| vec![0.0; n * n]),
        })
    }

    /// Whether the factorisation is supernodal (blocked) rather than simplicial.
    pub fn is_supernodal(&self) -> bool {
        matches!(
            self.symbolic.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        )
    }

    /// Whether the factorisation is dense (at most [`DENSE_MAX_SIZE`] rows).
    pub fn is_dense(&self) -> bool {
        self.dense.is_some()
    }

    /// Number of stored entries of the factor `L`.
    pub fn factor_nnz(&self) -> usize {
        self.factor_values.len()
    }

    /// Factorises the matrix whose lower triangle holds `values` in `pattern`'s layout.
    pub fn factorize(
        &mut self,
        pattern: &HessianPattern,
        values: &[f64],
    ) -> Result<(), LinearSolveError> {
        self.factored = false;
        if let Some(l) = self.dense.as_mut() {
            dense_factorize(pattern, values, l)?;
            self.factored = true;
            return Ok(());
        }
        let matrix = SparseColMatRef::new(pattern.symbolic(), values);
        self.symbolic
            .factorize_numeric_llt(
                &mut self.factor_values,
                matrix,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.scratch),
                Default::default(),
            )
            .map_err(|e| match e {
                faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
                    LinearSolveError::NotPositiveDefinite { pivot: index }
                }
            })?;
        self.factored = true;
        Ok(())
    }

    /// Overwrites `rhs` with the solution of `A x = rhs` for the last factorised `A`.
    ///
    /// # Panics
    /// If no factorisation succeeded yet, or `rhs` has the wrong length.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        assert!(self.factored, "solve_in_place needs a successful factorize");
        let n = rhs.len();
        if let Some(l) = &self.dense {
            dense_solve(l, rhs);
            return;
        }
        LltRef::new(&self.symbolic, &self.factor_values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}

/// `A = L Lᵀ` into `l` (row-major `n × n`, lower triangle) from the lower triangle of `A`
/// in `pattern`'s CSC layout.
fn dense_factorize(
    pattern: &HessianPattern,
    values: &[f64],
    l: &mut [f64],
) -> Result<(), LinearSolveError> {
    let n = pattern.size();
    let symbolic = pattern.symbolic();
    let (col_ptr, row_idx) = (symbolic.col_ptr(), symbolic.row_idx());
    l.fill(0.0);
    for j in 0..n {
        for p in col_ptr[j]..col_ptr[j + 1] {
            l[row_idx[p] * n + j] = values[p];
        }
    }
    for j in 0..n {
        let (done, rest) = l.split_at_mut(j * n);
        let row_j = &mut rest[..n];
        for k in 0..j {
            let row_k = &done[k * n..k * n + k];
            let dot: f64 = row_j[..k].iter().zip(row_k).map(|(a, b)| a * b).sum();
            row_j[k] = (row_j[k] - dot) / done[k * n + k];
        }
        let diagonal = row_j[j] - row_j[..j].iter().map(|v| v * v).sum::<f64>();
        if !(diagonal > 0.0 && diagonal.is_finite()) {
            return Err(LinearSolveError::NotPositiveDefinite { pivot: j });
        }
        row_j[j] = diagonal.sqrt();
    }
    Ok(())
}

/// Solves `L Lᵀ x = rhs` in place, `l` as [`dense_factorize`] left it.
fn dense_solve(l: &[f64], rhs: &mut [f64]) {
    let n = rhs.len();
    for i in 0..n {
        let dot: f64 = (0..i).map(|k| l[i * n + k] * rhs[k]).sum();
        rhs[i] = (rhs[i] - dot) / l[i * n + i];
    }
    for i in (0..n).rev() {
        let dot: f64 = (i + 1..n).map(|k| l[k * n + i] * rhs[k]).sum();
        rhs[i] = (rhs[i] - dot) / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::hanging_sheet;
    use crate::physics::HessianMode;

    /// `y = A x` for the symmetric matrix whose lower triangle `values` holds.
    fn multiply(pattern: &HessianPattern, values: &[f64], x: &[f64]) -> Vec<f64> {
        let symbolic = pattern.symbolic();
        let mut y = vec![0.0; x.len()];
        for j in 0..pattern.size() {
            let column = symbolic.col_ptr()[j]..symbolic.col_ptr()[j + 1];
            for (&i, &a) in symbolic.row_idx()[column.clone()]
                .iter()
                .zip(&values[column])
            {
                y[i] += a * x[j];
                if i != j {
                    y[j] += a * x[i];
                }
            }
        }
        y
    }

    #[test]
    fn dense_and_sparse_factorisations_solve_alike() {
        // A 4 × 4 sheet hanging from its top row: 24 free DOFs, the dense limit.
        let network = hanging_sheet(4, 4, 0.1, 50.0).unwrap();
        let pattern = HessianPattern::new(&network);
        assert_eq!(pattern.size(), DENSE_MAX_SIZE);
        // A stretched state, so that the geometric stiffness is in the matrix.
        let x: Vec<f64> = network
            .initial_positions()
            .iter()
            .enumerate()
            .map(|(k, v)| v * (1.0 + 0.01 * (k % 7) as f64))
            .collect();
        let mut values = vec![0.0; pattern.nnz()];
        pattern.fill(&network, &x, 1e2, HessianMode::Projected, &mut values);
        let rhs: Vec<f64> = (0..pattern.size()).map(|k| (k as f64).sin()).collect();
        let mut solutions = Vec::new();
        for allow_dense in [true, false] {
            let mut cholesky = SparseCholesky::build(&pattern, allow_dense).unwrap();
            assert_eq!(cholesky.is_dense(), allow_dense);
            cholesky.factorize(&pattern, &values).unwrap();
            let mut solution = rhs.clone();
            cholesky.solve_in_place(&mut solution);
            let residual = multiply(&pattern, &values, &solution)
                .iter()
                .zip(&rhs)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(residual < 1e-12, "dense {allow_dense}: residual {residual}");
            solutions.push(solution);
        }
        for (a, b) in solutions[0].iter().zip(&solutions[1]) {
            assert!((a - b).abs() <= 1e-13 * a.abs().max(1e-3), "{a} vs {b}");
        }
    }

    #[test]
    fn dense_factorisation_reports_a_matrix_that_is_not_positive_definite() {
        let network = hanging_sheet(3, 2, 0.1, 50.0).unwrap();
        let pattern = HessianPattern::new(&network);
        let mut values = vec![0.0; pattern.nnz()];
        // Static (no mass term) at rest: no stiffness across the horizontal springs.
        pattern.fill(
            &network,
            network.initial_positions(),
            0.0,
            HessianMode::Projected,
            &mut values,
        );
        values.iter_mut().for_each(|v| *v = -v.abs());
        let mut cholesky = SparseCholesky::try_new(&pattern).unwrap();
        assert!(cholesky.is_dense());
        assert!(matches!(
            cholesky.factorize(&pattern, &values),
            Err(LinearSolveError::NotPositiveDefinite { pivot: 0 })
        ));
    }
}
