//! Where the network comes to rest: the static equilibrium under gravity.

use super::*;
use crate::solve::PotentialTerm;

/// A static equilibrium.
#[derive(Clone, Debug, PartialEq)]
pub struct Equilibrium {
    /// Positions (all DOFs, m).
    pub positions: Vec<f64>,
    /// 2-norm of the free residual force there (N).
    pub residual_norm: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Potential energy `E + gravity` there (J).
    pub potential_energy: f64,
}

/// Why no equilibrium was found.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EquilibriumError {
    /// The linear solver could not be set up.
    #[error(transparent)]
    Setup(#[from] LinearSolveError),
    /// Newton did not converge.
    #[error("no static equilibrium found: {0}")]
    Newton(#[from] NewtonError),
}

/// The static equilibrium reached from `start` (all DOFs, m): a local minimum of the
/// potential `E(x) − f_ext·x`, where the spring forces balance gravity, found by
/// [`NewtonSolver::minimize`] (exact Hessian shifted by `μ M` until it factorises, line
/// search on the potential). It converges from a start where the stiffness matrix is
/// singular (a node between collinear springs has none across them) or indefinite (a
/// cloth released flat, whose springs buckle as it falls), to `settings.tolerance` or,
/// where rounding leaves more, to the smallest residual double precision resolves.
pub fn equilibrium(
    network: &Network,
    settings: NewtonSettings,
    start: &[f64],
) -> Result<Equilibrium, EquilibriumError> {
    equilibrium_under(network, settings, start, None)
}

/// [`equilibrium`] under nodal loads `load` besides gravity (N, all DOFs), the prescribed
/// DOFs where `start` has them. Its potential energy then counts the loads' potential
/// `−f·x` too.
pub fn equilibrium_under(
    network: &Network,
    settings: NewtonSettings,
    start: &[f64],
    load: Option<&[f64]>,
) -> Result<Equilibrium, EquilibriumError> {
    equilibrium_with(network, settings, start, load, &[])
}

/// [`equilibrium_under`] with further terms of the potential (a contact barrier): their
/// energy is not part of [`Equilibrium::potential_energy`].
pub fn equilibrium_with(
    network: &Network,
    settings: NewtonSettings,
    start: &[f64],
    load: Option<&[f64]>,
    terms: &[&dyn PotentialTerm],
) -> Result<Equilibrium, EquilibriumError> {
    let mut solver = NewtonSolver::try_new(network, settings)?;
    let mut positions = start.to_vec();
    let potential = IncrementalPotential {
        load,
        terms,
        ..IncrementalPotential::new(network, start, 0.0)
    };
    let report = solver.minimize(&potential, &mut positions)?;
    let mut potential_energy =
        elastic_energy(network, &positions) + gravity_energy(network, &positions);
    if let Some(load) = load {
        potential_energy -= load.iter().zip(&positions).map(|(f, x)| f * x).sum::<f64>();
    }
    Ok(Equilibrium {
        positions,
        residual_norm: report.residual_norm,
        iterations: report.iterations,
        potential_energy,
    })
}
