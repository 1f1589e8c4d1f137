//! The reference equilibrium of the energy figures: the static equilibrium whose
//! potential energy `E_eq` measures the energy a run has available, `E₀ − E_eq`.
//!
//! It converges to [`RELATIVE_TOLERANCE`] of the network's [`force_scale`], not to a
//! fixed tolerance in newtons: that is below the rounding floor of a large network's
//! residual (a 100 × 100 sheet stalls at 1e-9 N) and needlessly tight for a small one.
//! Its cost is bounded: plain Newton first (a sheet converges in one or two iterations),
//! then the indefinite-aware minimiser of [`analysis::equilibrium`] (exact Hessian,
//! Levenberg–Marquardt shift until it factorises, line search on the energy), which
//! brings a cloth released flat to a local minimum of its energy where it hangs: 35
//! iterations for 10 × 10, 121 for 50 × 50. Limits are iteration counts rather than a
//! clock, so that the same run always reports the same figures.
//!
//! A cloth's energy has many local minima close together (folds): two starts a
//! micrometre apart can reach minima that differ by 1e-5 of the energy available,
//! which moves the energy fractions by as little.

use crate::analysis::{self, Equilibrium, EquilibriumError};
use crate::network::Network;
use crate::physics::assembly::{elastic_energy, gravity_energy};
use crate::physics::contact::Contact;
use crate::solve::{
    IncrementalPotential, NewtonError, NewtonSettings, NewtonSolver, PotentialTerm,
};

/// The reference converges to this fraction of [`force_scale`].
pub const RELATIVE_TOLERANCE: f64 = 1e-10;
/// Plain Newton iterations tried first.
pub const PLAIN_ITERATIONS: usize = 5;
/// Iterations of the indefinite-aware minimiser ([`analysis::equilibrium`]) from the
/// initial positions, before the run: a cloth released flat needs 35 (10 × 10) to 121
/// (50 × 50), each a factorisation.
pub const QUICK_ITERATIONS: usize = 150;
/// Iterations of the second try, from the run's last state, where the first failed.
pub const RETRY_ITERATIONS: usize = 50;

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

/// [`equilibrium_under`] against obstacles (`None`: none): the barrier (no friction) is
/// part of the potential, and its energy of [`Equilibrium::potential_energy`]. A free
/// network comes to rest on an obstacle, so it has an equilibrium too — unless only
/// friction held it there (a cloth over a ball), which the reference does not have
/// ([`WITHOUT_FRICTION`]).
pub fn equilibrium_against(
    network: &Network,
    run: NewtonSettings,
    start: &[f64],
    load: Option<&[f64]>,
    damped_iterations: usize,
    contact: Option<&Contact>,
) -> Result<Equilibrium, String> {
    let Some(contact) = contact else {
        return equilibrium_under(network, run, start, load, damped_iterations);
    };
    if load.is_none() && rests_only_by_friction(network, contact) {
        return Err(ONLY_FRICTION_HOLDS.into());
    }
    crate::interrupt::check().map_err(|stop| stop.to_string())?;
    let mut barrier = contact.clone();
    barrier.set_friction(false);
    let terms: [&dyn PotentialTerm; 1] = [&barrier];
    let settings = settings(network, run, damped_iterations);
    let mut eq = analysis::equilibrium_with(network, settings, start, load, &terms)
        .map_err(|error| describe(&error))?;
    eq.potential_energy += barrier.barrier_energy(&eq.positions);
    Ok(eq)
}

/// Why a reference cannot exist, known before any solve ([`rests_only_by_friction`]):
/// the whole reason, said in place of the solves' residuals.
pub const ONLY_FRICTION_HOLDS: &str = "no reference equilibrium can exist: no node is \
    fixed and the only obstacle is a ball, on which nothing rests without friction (the \
    reference has none); friction alone holds the network there";

/// Whether `network` under gravity alone, with no fixed node, has `contact`'s single
/// obstacle, a ball, to rest on: then its frictionless potential has no minimum (on one
/// convex ball a part slides off whichever way it leans, and a ball is bounded, so it
/// then falls past it), and the reference is not searched for.
pub fn rests_only_by_friction(network: &Network, contact: &Contact) -> bool {
    let gravity_pulls = network.gravity().iter().any(|g| *g != 0.0);
    let [ball] = contact.obstacles() else {
        return false;
    };
    gravity_pulls
        && network.fixed_nodes().iter().all(|fixed| !fixed)
        && matches!(ball.shape, crate::physics::contact::Shape::Sphere { .. })
}

/// Why a reference against obstacles with friction may not exist, said once after its
/// failures.
pub const WITHOUT_FRICTION: &str = "the reference rests on the obstacles without \
    friction (as a static solve does), so a part that only friction holds on one, such as \
    a cloth over a ball, has none";

/// The static equilibrium reached from `start` (all DOFs, m) within [`PLAIN_ITERATIONS`]
/// of plain Newton, or else `damped_iterations` of the minimiser of
/// [`analysis::equilibrium`]; or why there is none, in one line.
pub fn equilibrium(
    network: &Network,
    run: NewtonSettings,
    start: &[f64],
    damped_iterations: usize,
) -> Result<Equilibrium, String> {
    equilibrium_under(network, run, start, None, damped_iterations)
}

/// [`equilibrium`] under nodal loads `load` besides gravity (N, all DOFs), with the
/// prescribed DOFs where `start` has them; its potential energy counts the loads'
/// potential `−f·x` too ([`analysis::equilibrium_under`]).
pub fn equilibrium_under(
    network: &Network,
    run: NewtonSettings,
    start: &[f64],
    load: Option<&[f64]>,
    damped_iterations: usize,
) -> Result<Equilibrium, String> {
    let gravity_pulls = network.gravity().iter().any(|g| *g != 0.0);
    if gravity_pulls && network.fixed_nodes().iter().all(|fixed| !fixed) {
        return Err("no node is fixed, so the network falls forever: no equilibrium".into());
    }
    let plain = settings(network, run, PLAIN_ITERATIONS);
    if let Ok(mut solver) = NewtonSolver::try_new(network, plain) {
        let potential = IncrementalPotential {
            load,
            ..IncrementalPotential::new(network, start, 0.0)
        };
        let mut positions = start.to_vec();
        // A failure here (a singular start, too few iterations) leaves it to the damped
        // solve.
        match solver.solve(&potential, &mut positions) {
            Ok(report) => {
                let mut potential_energy =
                    elastic_energy(network, &positions) + gravity_energy(network, &positions);
                if let Some(load) = load {
                    potential_energy -=
                        load.iter().zip(&positions).map(|(f, x)| f * x).sum::<f64>();
                }
                return Ok(Equilibrium {
                    positions,
                    residual_norm: report.residual_norm,
                    iterations: report.iterations,
                    potential_energy,
                });
            }
            // A stop asked for: no second solve (its set-up alone takes seconds on a
            // large network).
            Err(NewtonError::Interrupted) => return Err(NewtonError::Interrupted.to_string()),
            Err(_) => {}
        }
    }
    crate::interrupt::check().map_err(|stop| stop.to_string())?;
    let settings = settings(network, run, damped_iterations);
    analysis::equilibrium_under(network, settings, start, load).map_err(|error| describe(&error))
}

/// Why a reference equilibrium failed, in one line.
fn describe(error: &EquilibriumError) -> String {
    match error {
        EquilibriumError::Newton(NewtonError::MaxIterations {
            iterations,
            residual_norm,
            tolerance,
        }) => format!(
            "{} left a residual of {residual_norm:.3e} N, above the tolerance \
                 {tolerance:.3e} N",
            crate::plural::count(*iterations, "Newton iteration")
        ),
        other => other.to_string(),
    }
}
