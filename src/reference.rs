//! The reference equilibrium of the energy figures: the static equilibrium whose
//! potential energy `E_eq` measures the energy a run has available, `E₀ − E_eq`.
//!
//! It converges to [`RELATIVE_TOLERANCE`] of the network's [`force_scale`], not to a
//! fixed tolerance in newtons: that is below the rounding floor of a large network's
//! residual (a 100 × 100 sheet stalls at 1e-9 N) and needlessly tight for a small one.
//! Its cost is bounded: plain Newton first (a sheet converges in one or two iterations,
//! where the fading Levenberg–Marquardt damping of [`analysis::equilibrium`] needs six),
//! then the damped solve, with iteration limits rather than a clock, so that the same
//! run always reports the same figures.

use crate::analysis::{self, Equilibrium, EquilibriumError};
use crate::network::Network;
use crate::physics::assembly::{elastic_energy, gravity_energy};
use crate::solve::{IncrementalPotential, NewtonError, NewtonSettings, NewtonSolver};

/// The reference converges to this fraction of [`force_scale`].
pub const RELATIVE_TOLERANCE: f64 = 1e-10;
/// Plain Newton iterations tried first.
pub const PLAIN_ITERATIONS: usize = 5;
/// Levenberg-damped iterations from the initial positions, before the run. (A cloth
/// released flat needs hundreds, each a factorisation.)
pub const QUICK_ITERATIONS: usize = 30;
/// Levenberg-damped iterations of the second try, from the run's last state, where the
/// first failed: a few where the run ended near its equilibrium. More would not find one
/// where these do not (a cloth hanging from two corners is not reached in 3,000) and would
/// cost a third of the run.
pub const RETRY_ITERATIONS: usize = 30;

/// The force scale of `network` (N): the weight `|g| Σ m` of its free nodes, or its
/// largest stiffness `k` (a spring's force at strain 1), whichever is larger.
pub fn force_scale(network: &Network) -> f64 {
    let g = network.gravity().iter().map(|g| g * g).sum::<f64>().sqrt();
    let free_mass: f64 = network
        .node_masses()
        .iter()
        .zip(network.fixed_nodes())
        .filter(|(_, &fixed)| !fixed)
        .map(|(m, _)| m)
        .sum();
    let stiffest = network
        .springs()
        .iter()
        .map(|s| s.stiffness)
        .fold(0.0, f64::max);
    (g * free_mass).max(stiffest)
}

/// The Newton settings of the reference: the run's (its linear solver), with the
/// tolerance [`RELATIVE_TOLERANCE`] · [`force_scale`] and `max_iterations`.
pub fn settings(network: &Network, run: NewtonSettings, max_iterations: usize) -> NewtonSettings {
    NewtonSettings {
        tolerance: RELATIVE_TOLERANCE * force_scale(network),
        max_iterations,
        ..run
    }
}

/// The static equilibrium reached from `start` (all DOFs, m) within [`PLAIN_ITERATIONS`]
/// of plain Newton, or else `damped_iterations` of Levenberg-damped Newton
/// ([`analysis::equilibrium`]); or why there is none, in one line.
pub fn equilibrium(
    network: &Network,
    run: NewtonSettings,
    start: &[f64],
    damped_iterations: usize,
) -> Result<Equilibrium, String> {
    let gravity_pulls = network.gravity().iter().any(|g| *g != 0.0);
    if gravity_pulls && network.fixed_nodes().iter().all(|fixed| !fixed) {
        return Err("no node is fixed, so the network falls forever: no equilibrium".into());
    }
    let plain = settings(network, run, PLAIN_ITERATIONS);
    if let Ok(mut solver) = NewtonSolver::try_new(network, plain) {
        let potential = IncrementalPotential {
            network,
            predictor: start,
            mass_weight: 0.0,
            terms: &[],
        };
        let mut positions = start.to_vec();
        // A failure here (a singular start, too few iterations) leaves it to the damped
        // solve.
        if let Ok(report) = solver.solve(&potential, &mut positions) {
            let potential_energy =
                elastic_energy(network, &positions) + gravity_energy(network, &positions);
            return Ok(Equilibrium {
                positions,
                residual_norm: report.residual_norm,
                iterations: report.iterations,
                potential_energy,
            });
        }
    }
    analysis::equilibrium(network, settings(network, run, damped_iterations), start).map_err(
        |error| match error {
            EquilibriumError::Newton(NewtonError::MaxIterations {
                iterations,
                residual_norm,
                tolerance,
            }) => format!(
                "{iterations} Newton iterations left a residual of {residual_norm:.3e} N, above \
                 the tolerance {tolerance:.3e} N"
            ),
            other => other.to_string(),
        },
    )
}
