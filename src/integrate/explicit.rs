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
//! The forces come from the gather kernel ([`ParallelGradient`], on rayon's threads at any
//! size, bit-identical for any thread count). Forward and symplectic Euler fuse the gather
//! with the update: one pass over the nodes sums each node's spring forces and moves it
//! (the positions are double-buffered), so the gradient is never stored.

use super::{
    account_work, force_per_mass, prescribe, Integrator, Method, State, StepError, StepLoading,
    StepStats,
};
use crate::network::Network;
use crate::physics::assembly::{elastic_gradient, ParallelGradient};
use rayon::prelude::*;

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
    /// The gather kernel (`None` only for networks too large for its `u32` indices).
    parallel: Option<ParallelGradient>,
    /// Per node chunk of the fused step: its damping work and its finite check, summed
    /// in chunk order afterwards.
    partials: Vec<[f64; 2]>,
    /// The loads of a step (empty without loads).
    loading: StepLoading,
}

impl Explicit {
    /// An explicit integrator for `network` with damping `c` (1/s).
    pub fn new(network: &Network, scheme: ExplicitScheme, damping: f64) -> Self {
        let n = network.dof_count();
        let parallel = ParallelGradient::for_network(network);
        let blocks = parallel
            .as_ref()
            .map_or(0, |p| network.node_count().div_ceil(p.block_nodes()));
        Self {
            scheme,
            damping,
            gradient: vec![0.0; n],
            next_gradient: vec![0.0; n],
            positions: vec![0.0; n],
            velocities: vec![0.0; n],
            ready: false,
            parallel,
            partials: vec![[0.0; 2]; blocks],
            loading: StepLoading::new(network),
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
        let c = self.damping;
        let t0 = state.time;
        // Loads and prescribed motion take the plain loops below (the fused kernel knows
        // gravity and whole fixed nodes only).
        let plain = !network.loading().is_empty();
        if self.scheme != ExplicitScheme::Verlet {
            if let Some(kernel) = self.parallel.as_mut().filter(|_| !plain) {
                let symplectic = self.scheme == ExplicitScheme::SymplecticEuler;
                let buffers = EulerBuffers {
                    x: &state.positions,
                    v: &state.velocities,
                    x_new: &mut self.positions,
                    v_new: &mut self.velocities,
                    gradient: &mut self.gradient,
                    partials: &mut self.partials,
                };
                let (damping_work, finite_check) = match network.dim() {
                    2 => fused_euler::<2>(kernel, network, buffers, dt, c, symplectic),
                    _ => fused_euler::<3>(kernel, network, buffers, dt, c, symplectic),
                };
                return self.finish(state, dt, damping_work, finite_check);
            }
            elastic_gradient(
                &mut self.parallel,
                network,
                &state.positions,
                &mut self.gradient,
            );
        }
        let masses = network.dof_masses();
        let load = self.loading.load_at(network, t0);
        let (x, v) = (&state.positions, &state.velocities);
        let mut damping_work = 0.0;
        // NaN and infinity propagate into this sum: one test covers the whole state.
        let mut finite_check = 0.0;
        match self.scheme {
            ExplicitScheme::ForwardEuler | ExplicitScheme::SymplecticEuler => {
                let symplectic = self.scheme == ExplicitScheme::SymplecticEuler;
                for &dof in network.free_dofs() {
                    let a = force_per_mass(network, &self.gradient, load, dof) - c * v[dof];
                    let v_new = v[dof] + dt * a;
                    let moved_with = if symplectic { v_new } else { v[dof] };
                    let x_new = x[dof] + dt * moved_with;
                    damping_work += c * masses[dof] * v[dof] * (x_new - x[dof]);
                    self.positions[dof] = x_new;
                    self.velocities[dof] = v_new;
                    finite_check += x_new + v_new;
                }
                prescribe(network, t0 + dt, &mut self.positions, &mut self.velocities);
            }
            ExplicitScheme::Verlet => {
                for &dof in network.free_dofs() {
                    let a = force_per_mass(network, &self.gradient, load, dof) - c * v[dof];
                    let v_half = v[dof] + 0.5 * dt * a;
                    self.velocities[dof] = v_half;
                    self.positions[dof] = x[dof] + dt * v_half;
                }
                prescribe(network, t0 + dt, &mut self.positions, &mut self.velocities);
                elastic_gradient(
                    &mut self.parallel,
                    network,
                    &self.positions,
                    &mut self.next_gradient,
                );
                let load = self.loading.load_at(network, t0 + dt);
                for &dof in network.free_dofs() {
                    let v_half = self.velocities[dof];
                    let v_new = (v_half
                        + 0.5 * dt * force_per_mass(network, &self.next_gradient, load, dof))
                        / (1.0 + 0.5 * dt * c);
                    let x_new = self.positions[dof];
                    // Half the step under −c m vₙ, half under −c m vₙ₊₁.
                    damping_work += c * masses[dof] * 0.5 * (v[dof] + v_new) * (x_new - x[dof]);
                    self.velocities[dof] = v_new;
                    finite_check += x_new + v_new;
                }
            }
        }
        self.finish(state, dt, damping_work, finite_check)?;
        // After the swap the buffers hold the state before the step.
        account_work(network, t0, dt, &self.positions, state);
        Ok(StepStats {
            newton_iterations: 0,
            damping_work,
        })
    }
}

impl Explicit {
    /// Swaps the new state in if `finite_check` (a sum over it) is finite.
    fn finish(
        &mut self,
        state: &mut State,
        dt: f64,
        damping_work: f64,
        finite_check: f64,
    ) -> Result<StepStats, StepError> {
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

/// The state a fused Euler step reads and the buffers it writes.
struct EulerBuffers<'a> {
    x: &'a [f64],
    v: &'a [f64],
    x_new: &'a mut [f64],
    v_new: &'a mut [f64],
    gradient: &'a mut [f64],
    partials: &'a mut [[f64; 2]],
}

/// One node block of the fused step: its index, its new positions, new velocities,
/// gradient and partial sums.
type BlockItem<'a> = (
    usize,
    (
        ((&'a mut [f64], &'a mut [f64]), &'a mut [f64]),
        &'a mut [f64; 2],
    ),
);

/// Forward or symplectic Euler in one parallel pass over the node blocks of `kernel`: each
/// block's gradient, then its free nodes' update (fixed nodes keep the values the buffers
/// hold, the state's). Returns the damping work and the finite check, each summed per
/// block and then over the blocks in order, so the same for any thread count.
fn fused_euler<const D: usize>(
    kernel: &mut ParallelGradient,
    network: &Network,
    buffers: EulerBuffers<'_>,
    dt: f64,
    c: f64,
    symplectic: bool,
) -> (f64, f64) {
    let EulerBuffers {
        x,
        v,
        x_new,
        v_new,
        gradient,
        partials,
    } = buffers;
    let kernel = &*kernel;
    let masses = network.dof_masses();
    let fixed = network.fixed_nodes();
    // `external_force(dof)` is `m g[dof % D]`: the same product, without the modulo.
    let gravity: [f64; D] = network.gravity().try_into().expect("D components");
    let chunk = kernel.block_nodes() * D;
    let one_block = |(block, (((x_out, v_out), g_out), partial)): BlockItem<'_>| {
        kernel.block_gradient::<D>(block, x, g_out);
        let mut damping_work = 0.0;
        let mut finite_check = 0.0;
        let range = block * chunk..block * chunk + x_out.len();
        let (x, v, m) = (&x[range.clone()], &v[range.clone()], &masses[range]);
        let first = block * kernel.block_nodes();
        for (k, ((((xo, vo), (xn, vn)), mn), g)) in x_out
            .chunks_exact_mut(D)
            .zip(v_out.chunks_exact_mut(D))
            .zip(x.chunks_exact(D).zip(v.chunks_exact(D)))
            .zip(m.chunks_exact(D))
            .zip(g_out.chunks_exact(D))
            .enumerate()
        {
            if fixed[first + k] {
                continue;
            }
            for a in 0..D {
                let acc = (mn[a] * gravity[a] - g[a]) / mn[a] - c * vn[a];
                let v_next = vn[a] + dt * acc;
                let moved_with = if symplectic { v_next } else { vn[a] };
                let x_next = xn[a] + dt * moved_with;
                damping_work += c * mn[a] * vn[a] * (x_next - xn[a]);
                xo[a] = x_next;
                vo[a] = v_next;
                finite_check += x_next + v_next;
            }
        }
        *partial = [damping_work, finite_check];
    };
    if kernel.runs_in_parallel() {
        x_new
            .par_chunks_mut(chunk)
            .zip(v_new.par_chunks_mut(chunk))
            .zip(gradient.par_chunks_mut(chunk))
            .zip(partials.par_iter_mut())
            .enumerate()
            .for_each(one_block);
    } else {
        x_new
            .chunks_mut(chunk)
            .zip(v_new.chunks_mut(chunk))
            .zip(gradient.chunks_mut(chunk))
            .zip(partials.iter_mut())
            .enumerate()
            .for_each(one_block);
    }
    partials
        .iter()
        .fold((0.0, 0.0), |(w, f), p| (w + p[0], f + p[1]))
}
