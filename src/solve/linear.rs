//! Sparse Cholesky with a symbolic factorisation computed once and reused.
//!
//! The Newton matrix of an implicit step keeps its sparsity pattern for the whole run,
//! so [`SparseCholesky::try_new`] orders (AMD) and analyses it once; every Newton
//! iteration then only refactorises the values ([`SparseCholesky::factorize`]) into a
//! buffer that was sized up front, with scratch memory that was sized up front.

use crate::physics::assembly::HessianPattern;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymmetricOrdering,
};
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

/// A sparse `L Lᵀ` factorisation of a matrix with the pattern of a [`HessianPattern`].
pub struct SparseCholesky {
    symbolic: SymbolicCholesky<usize>,
    factor_values: Vec<f64>,
    scratch: MemBuffer,
    factored: bool,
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
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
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
        })
    }

    /// Whether the factorisation is supernodal (blocked) rather than simplicial.
    pub fn is_supernodal(&self) -> bool {
        matches!(
            self.symbolic.raw(),
            faer::sparse::linalg::cholesky::SymbolicCholeskyRaw::Supernodal(_)
        )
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
        LltRef::new(&self.symbolic, &self.factor_values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
    }
}
