//! Time integrators.
//!
//! An implicit integrator is a predictor `x̃`, a weight `c` and a velocity update around
//! one [`NewtonSolver`] minimising `Φ(x) = 1/(2cΔt²)‖x − x̃‖²_M + E(x) − f_ext·x`
//! (see [`crate::solve::newton`]).

use crate::network::Network;
use crate::solve::{
    IncrementalPotential, LinearSolveError, NewtonError, NewtonSettings, NewtonSolver,
};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// The integration methods.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Backward (implicit) Euler: `c = 1`, `x̃ = xₙ + Δt vₙ`, `vₙ₊₁ = (xₙ₊₁ − xₙ)/Δt`.
    #[default]
    ImplicitEuler,
}

impl Method {
    /// Every method, in the order `--help` lists them.
    pub const ALL: [Method; 1] = [Method::ImplicitEuler];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::ImplicitEuler => "implicit-euler",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Method::ALL.iter().map(|m| m.name()).collect();
                format!(
                    "unknown method `{s}`; expected one of: {}",
                    names.join(", ")
                )
            })
    }
}

/// Positions (m) and velocities (m/s) of all DOFs at time `time` (s).
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Time in s.
    pub time: f64,
    /// Positions, flat `[x0, y0, …]`, m.
    pub positions: Vec<f64>,
    /// Velocities, flat `[vx0, vy0, …]`, m/s.
    pub velocities: Vec<f64>,
}

impl State {
    /// The network at its initial positions, at rest, at `t = 0`.
    pub fn at_rest(network: &Network) -> Self {
        Self {
            time: 0.0,
            positions: network.initial_positions().to_vec(),
            velocities: vec![0.0; network.dof_count()],
        }
    }
}

/// What one step took.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StepStats {
    /// Newton iterations (0 for explicit methods).
    pub newton_iterations: usize,
}

/// Advances a [`State`] by one time step.
pub trait Integrator {
    /// The method.
    fn method(&self) -> Method;

    /// Advances `state` by `dt` (s). On error `state` is left as it was.
    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, NewtonError>;
}

/// Builds the integrator for `method`.
pub fn integrator_for(
    method: Method,
    network: &Network,
    newton: NewtonSettings,
) -> Result<Box<dyn Integrator>, LinearSolveError> {
    Ok(match method {
        Method::ImplicitEuler => Box::new(ImplicitEuler::try_new(network, newton)?),
    })
}

/// Backward Euler: solves `M/Δt² (x − xₙ − Δt vₙ) + ∇E(x) − f_ext = 0` by Newton from
/// `xₙ`, then `vₙ₊₁ = (xₙ₊₁ − xₙ)/Δt`. First order, unconditionally stable, and
/// numerically damped.
#[derive(Debug)]
pub struct ImplicitEuler {
    newton: NewtonSolver,
    previous: Vec<f64>,
    predictor: Vec<f64>,
}

impl ImplicitEuler {
    /// Sets up the Newton solver (pattern and symbolic factorisation) for `network`.
    pub fn try_new(network: &Network, newton: NewtonSettings) -> Result<Self, LinearSolveError> {
        Ok(Self {
            newton: NewtonSolver::try_new(network, newton)?,
            previous: vec![0.0; network.dof_count()],
            predictor: vec![0.0; network.dof_count()],
        })
    }
}

impl ImplicitEuler {
    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.newton
    }
}

impl Integrator for ImplicitEuler {
    fn method(&self) -> Method {
        Method::ImplicitEuler
    }

    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, NewtonError> {
        self.previous.copy_from_slice(&state.positions);
        for ((p, x), v) in self
            .predictor
            .iter_mut()
            .zip(&state.positions)
            .zip(&state.velocities)
        {
            *p = x + dt * v;
        }
        let phi = IncrementalPotential {
            network,
            predictor: &self.predictor,
            mass_weight: 1.0 / (dt * dt),
        };
        match self.newton.solve(&phi, &mut state.positions) {
            Ok(report) => {
                for ((v, x), x_old) in state
                    .velocities
                    .iter_mut()
                    .zip(&state.positions)
                    .zip(&self.previous)
                {
                    *v = (x - x_old) / dt;
                }
                state.time += dt;
                Ok(StepStats {
                    newton_iterations: report.iterations,
                })
            }
            Err(error) => {
                state.positions.copy_from_slice(&self.previous);
                Err(error)
            }
        }
    }
}
