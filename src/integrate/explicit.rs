//! The explicit methods: one force evaluation per step, no linear solve, no allocation.
//!
//! With `a(x, v) = M⁻¹(f_ext − ∇E(x)) − c v` on the free DOFs:
//!
//! ```text
//! forward Euler:     xₙ₊₁ = xₙ + Δt vₙ,         vₙ₊₁ = vₙ + Δt a(xₙ, vₙ)
//! symplectic Euler:  vₙ₊₁ = vₙ + Δt a(xₙ, vₙ),   xₙ₊₁ = xₙ + Δt vₙ₊₁
//! velocity Verlet:   v½ = vₙ + ½Δt a(xₙ, vₙ),   xₙ₊₁ = xₙ + Δt v½,
//!                    vₙ₊₁ = v½ + ½Δt a(xₙ₊₁, vₙ₊₁)   (linear in vₙ₊₁, solved in closed form)
//! ```
//!
//! Symplectic Euler and Verlet are stable for `Δt < 2/ω_max`; forward Euler multiplies
//! the energy of an undamped oscillation by `1 + ω²Δt²` every step, at any Δt.
//!
//! The new state is written into buffers the integrator owns and swapped in only once it
//! is finite, so a failed step leaves the state untouched and a step allocates nothing.
//! From [`PARALLEL_MIN_SPRINGS`](crate::physics::assembly::PARALLEL_MIN_SPRINGS) springs the forces are computed on rayon's threads,
//! bit-identical for any thread count ([`ParallelGradient`]).

use super::{force_per_mass, Integrator, Method, State, StepError, StepStats};
use crate::network::Network;
use crate::physics::assembly::{elastic_gradient, ParallelGradient};

/// Which explicit update [`Explicit`] makes.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ExplicitScheme {
    /// Forward Euler.
    ForwardEuler,
    /// Symplectic (semi-implicit) Euler.
    SymplecticEuler,
    /// Velocity Verlet.
    Verlet,
}

/// An explicit integrator.
#[derive(Debug)]
pub struct Explicit {
    scheme: ExplicitScheme,
    damping: f64,
    /// `∇E(xₙ)` (all DOFs); for Verlet carried from the previous step when `ready`.
    gradient: Vec<f64>,
    /// `∇E(xₙ₊₁)`, Verlet's second evaluation.
    next_gradient: Vec<f64>,
    /// The next state, swapped with the current one when a step succeeds; its fixed
    /// DOFs equal the state's.
    positions: Vec<f64>,
    velocities: Vec<f64>,
    ready: bool,
    /// Parallel, deterministic forces for large networks.
    parallel: Option<ParallelGradient>,
}

impl Explicit {
    /// An explicit integrator for `network` with damping `c` (1/s).
    pub fn new(network: &Network, scheme: ExplicitScheme, damping: f64) -> Self {
        let n = network.dof_count();
        Self {
            scheme,
            damping,
            gradient: vec![0.0; n],
            next_gradient: vec![0.0; n],
            positions: vec![0.0; n],
            velocities: vec![0.0; n],
            ready: false,
            parallel: ParallelGradient::for_network(network),
        }
    }
}

impl Integrator for Explicit {
    fn method(&self) -> Method {
        match self.scheme {
            ExplicitScheme::ForwardEuler => Method::ForwardEuler,
            ExplicitScheme::SymplecticEuler => Method::SymplecticEuler,
            ExplicitScheme::Verlet => Method::Verlet,
        }
    }

    fn reset(&mut self) {
        self.ready = false;
    }

    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, StepError> {
        if !self.ready {
            self.positions.copy_from_slice(&state.positions);
            self.velocities.copy_from_slice(&state.velocities);
            if self.scheme == ExplicitScheme::Verlet {
                elastic_gradient(
                    &mut self.parallel,
                    network,
                    &state.positions,
                    &mut self.gradient,
                );
            }
        }
        if self.scheme != ExplicitScheme::Verlet {
            elastic_gradient(
                &mut self.parallel,
                network,
                &state.positions,
                &mut self.gradient,
            );
        }
        let c = self.damping;
        let masses = network.dof_masses();
        let (x, v) = (&state.positions, &state.velocities);
        let mut damping_work = 0.0;
        // NaN and infinity propagate into this sum: one test covers the whole state.
        let mut finite_check = 0.0;
        match self.scheme {
            ExplicitScheme::ForwardEuler | ExplicitScheme::SymplecticEuler => {
                let symplectic = self.scheme == ExplicitScheme::SymplecticEuler;
                for &dof in network.free_dofs() {
                    let a = force_per_mass(network, &self.gradient, dof) - c * v[dof];
                    let v_new = v[dof] + dt * a;
                    let moved_with = if symplectic { v_new } else { v[dof] };
                    let x_new = x[dof] + dt * moved_with;
                    damping_work += c * masses[dof] * v[dof] * (x_new - x[dof]);
                    self.positions[dof] = x_new;
                    self.velocities[dof] = v_new;
                    finite_check += x_new + v_new;
                }
            }
            ExplicitScheme::Verlet => {
                for &dof in network.free_dofs() {
                    let a = force_per_mass(network, &self.gradient, dof) - c * v[dof];
                    let v_half = v[dof] + 0.5 * dt * a;
                    self.velocities[dof] = v_half;
                    self.positions[dof] = x[dof] + dt * v_half;
                }
                elastic_gradient(
                    &mut self.parallel,
                    network,
                    &self.positions,
                    &mut self.next_gradient,
                );
                for &dof in network.free_dofs() {
                    let v_half = self.velocities[dof];
                    let v_new = (v_half
                        + 0.5 * dt * force_per_mass(network, &self.next_gradient, dof))
                        / (1.0 + 0.5 * dt * c);
                    let x_new = self.positions[dof];
                    // Half the step under −c m vₙ, half under −c m vₙ₊₁.
                    damping_work += c * masses[dof] * 0.5 * (v[dof] + v_new) * (x_new - x[dof]);
                    self.velocities[dof] = v_new;
                    finite_check += x_new + v_new;
                }
            }
        }
        if !finite_check.is_finite() {
            // The buffers hold garbage now; the next step starts from the state again.
            self.ready = false;
            return Err(StepError::NonFinite);
        }
        std::mem::swap(&mut state.positions, &mut self.positions);
        std::mem::swap(&mut state.velocities, &mut self.velocities);
        if self.scheme == ExplicitScheme::Verlet {
            std::mem::swap(&mut self.gradient, &mut self.next_gradient);
        }
        self.ready = true;
        state.time += dt;
        state.dissipated += damping_work;
        Ok(StepStats {
            newton_iterations: 0,
            damping_work,
        })
    }
}
