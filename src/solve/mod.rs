//! Solvers: Newton with line search over a sparse Cholesky.

pub mod cg;
pub mod linear;
pub mod newton;

pub use linear::{LinearSolveError, SparseCholesky};
pub use newton::{
    IncrementalPotential, LinearSolver, NewtonError, NewtonFailure, NewtonReport, NewtonSettings,
    NewtonSolver, PotentialTerm, Reuse,
};
