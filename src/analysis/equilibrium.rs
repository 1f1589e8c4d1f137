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

/// The static equilibrium reached from `start` (all DOFs, m): the positions where the
/// spring forces balance gravity, found by Levenberg-damped Newton with line search on
/// the potential `E(x) − f_ext·x`. It converges from a start where the stiffness matrix
/// is singular (a node between collinear springs has none across them).
pub fn equilibrium(
    network: &Network,
    settings: NewtonSettings,
    start: &[f64],
) -> Result<Equilibrium, EquilibriumError> {
    equilibrium_with(network, settings, start, &[])
}

/// [`equilibrium`] with further terms of the potential (a contact barrier): their energy
/// is not part of [`Equilibrium::potential_energy`].
pub fn equilibrium_with(
    network: &Network,
    settings: NewtonSettings,
    start: &[f64],
    terms: &[&dyn PotentialTerm],
) -> Result<Equilibrium, EquilibriumError> {
    let mut solver = NewtonSolver::try_new(network, settings)?;
    let mut positions = start.to_vec();
    let potential = IncrementalPotential {
        network,
        predictor: start,
        mass_weight: 0.0,
        terms,
    };
    let report = solver.solve_regularized(&potential, &mut positions)?;
    let potential_energy =
        elastic_energy(network, &positions) + gravity_energy(network, &positions);
    Ok(Equilibrium {
        positions,
        residual_norm: report.residual_norm,
        iterations: report.iterations,
        potential_energy,
    })
}
