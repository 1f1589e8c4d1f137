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
//! (the positions are double-buffered). Verlet takes two parallel passes: the half kick
//! and drift, then each block's new gradient with its second half kick.
//!
//! A network whose numbering scatters the blocks' springs is stepped in a Morton order of
//! its nodes ([`crate::physics::renumber`], [`NodeOrder`]), built once; every state is
//! written back in the user's numbering right after its step. A node sums its springs'
//! forces in the same spring order either way, and the damping work is summed in the
//! user's node order, so a renumbered run gives the same bits as an unrenumbered one.

use super::{
    account_work, force_per_mass, prescribe, Integrator, Method, State, StepError, StepLoading,
    StepStats,
};
use crate::network::{Network, FIXED_DOF};
use crate::physics::assembly::{elastic_gradient, refresh_springs, ParallelGradient};
use crate::physics::gather::block_size;
pub use crate::physics::renumber::NodeOrder;
use crate::physics::renumber::Renumbering;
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
    /// `∇E(xₙ)` (all DOFs, the kernel's numbering); for Verlet carried from the previous
    /// step when `ready`.
    gradient: Vec<f64>,
    /// `∇E(xₙ₊₁)`, Verlet's second evaluation.
    next_gradient: Vec<f64>,
    /// The next state (the kernel's numbering), swapped with the current one when a step
    /// succeeds; its fixed DOFs equal the state's.
    positions: Vec<f64>,
    velocities: Vec<f64>,
    ready: bool,
    /// The gather kernel (`None` only for networks too large for its `u32` indices).
    parallel: Option<ParallelGradient>,
    /// Per node block of the fused step: its damping work and its finite check, summed
    /// in block order afterwards.
    partials: Vec<[f64; 2]>,
    /// Stepping in a renumbered order, when it pays.
    renumbered: Option<Renumbered>,
    /// Whether undamped renumbered steps may leave the state behind
    /// ([`Integrator::defer_state`]).
    defer: bool,
    /// Whether the state is behind `renumbered`'s copy of it.
    stale: bool,
    /// The loads of a step (empty without loads).
    loading: StepLoading,
    /// Whether some node is held on some axes only (by a `[[motion]]`): the fused passes
    /// then skip its held DOFs one by one.
    partial_holds: bool,
}

/// The state and node data of a renumbered run, in the internal numbering.
#[derive(Debug)]
struct Renumbered {
    order: Renumbering,
    dim: usize,
    node_masses: Vec<f64>,
    fixed_nodes: Vec<bool>,
    /// The current state's positions and velocities (equal to the state's, renumbered,
    /// when `ready`).
    positions: Vec<f64>,
    velocities: Vec<f64>,
    /// Per block of the user's numbering: the damping work, summed as the unrenumbered
    /// step sums it.
    partials: Vec<f64>,
}

impl Explicit {
    /// An explicit integrator for `network` with damping `c` (1/s), renumbering the nodes
    /// where that pays ([`NodeOrder::Auto`]).
    pub fn new(network: &Network, scheme: ExplicitScheme, damping: f64) -> Self {
        Self::with_order(network, scheme, damping, NodeOrder::Auto)
    }

    /// An explicit integrator stepping the nodes in `order` (the results have the same
    /// bits in every order).
    pub fn with_order(
        network: &Network,
        scheme: ExplicitScheme,
        damping: f64,
        order: NodeOrder,
    ) -> Self {
        let n = network.dof_count();
        let nodes = network.node_count();
        let fits = u32::try_from(nodes).is_ok();
        let block_nodes = block_size(nodes);
        // Loads and prescribed motion are stepped in the user's numbering (the load
        // vector and the prescribed DOFs are in it).
        let loaded = !network.loading().is_empty();
        let renumbering = (fits && !loaded)
            .then(|| Renumbering::for_order(network, order, block_nodes))
            .flatten();
        let parallel = fits.then(|| {
            ParallelGradient::renumbered(network, renumbering.as_ref().map(|r| &r.new_of[..]))
        });
        let blocks = nodes.div_ceil(block_nodes);
        let renumbered = renumbering.map(|order| {
            let node_masses = order
                .old_of
                .iter()
                .map(|&old| network.node_masses()[old as usize])
                .collect();
            let fixed_nodes = order
                .old_of
                .iter()
                .map(|&old| network.fixed_nodes()[old as usize])
                .collect();
            Renumbered {
                order,
                dim: network.dim(),
                node_masses,
                fixed_nodes,
                positions: vec![0.0; n],
                velocities: vec![0.0; n],
                partials: vec![0.0; blocks],
            }
        });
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
            renumbered,
            defer: false,
            stale: false,
            loading: StepLoading::new(network),
            partial_holds: network.has_partial_holds(),
        }
    }

    /// Whether this integrator steps the nodes in a renumbered order.
    pub fn is_renumbered(&self) -> bool {
        self.renumbered.is_some()
    }

    /// Takes the springs' current stiffnesses and rest lengths from `network` (the one
    /// this integrator was built for) into the force kernel; call it after changing them
    /// (actuators, broken springs) and before the next step. Verlet's carried gradient
    /// `∇E(xₙ)` is recomputed with the new parameters at that step.
    pub fn refresh_springs(&mut self, network: &Network) {
        refresh_springs(&mut self.parallel, network);
        if self.scheme == ExplicitScheme::Verlet {
            self.ready = false;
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
        // The caller's state is the one to step from (it synced before replacing it).
        self.ready = false;
        self.stale = false;
    }

    fn defer_state(&mut self, defer: bool) {
        self.defer = defer;
    }

    fn sync_state(&mut self, state: &mut State) {
        if let (true, Some(r)) = (self.stale, &self.renumbered) {
            r.store(state);
        }
        self.stale = false;
    }

    fn springs_changed(&mut self, network: &Network) {
        self.refresh_springs(network);
    }

    fn some_springs_changed(
        &mut self,
        network: &Network,
        springs: &mut dyn Iterator<Item = usize>,
    ) {
        if let Some(p) = &mut self.parallel {
            p.refresh_some_springs(network, springs);
        }
        if self.scheme == ExplicitScheme::Verlet {
            self.ready = false;
        }
    }

    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, StepError> {
        if self.parallel.is_none() {
            return self.serial_step(network, state, dt);
        }
        match network.dim() {
            2 => self.kernel_step::<2>(network, state, dt),
            _ => self.kernel_step::<3>(network, state, dt),
        }
    }
}

/// What the fused passes read about the nodes (the kernel's numbering).
#[derive(Clone, Copy)]
struct Nodes<'a, const D: usize> {
    /// Node masses (kg).
    masses: &'a [f64],
    fixed: &'a [bool],
    gravity: [f64; D],
    /// The loads (N, all DOFs) at the time the pass's forces are taken, when there are
    /// loads.
    load: Option<&'a [f64]>,
    /// Each DOF's index among the free DOFs ([`FIXED_DOF`]: held), when some node is
    /// held on some axes only; `None` when every node is free or held on every axis.
    free_index: Option<&'a [u32]>,
}

impl<'a, const D: usize> Nodes<'a, D> {
    /// The same nodes under the loads `load`.
    fn with_load<'b>(&self, load: Option<&'b [f64]>) -> Nodes<'b, D>
    where
        'a: 'b,
    {
        Nodes { load, ..*self }
    }

    /// Whether a pass must look at loads or held DOFs of free nodes (the passes are
    /// compiled without either otherwise).
    fn has_extras(&self) -> bool {
        self.load.is_some() || self.free_index.is_some()
    }
}

/// Calls `$pass::<D, true>` or `$pass::<D, false>` with `$args`, as `$nodes` has loads or
/// partly held nodes or not.
macro_rules! with_extras {
    ($nodes:expr, $pass:ident::<$d:ident>($($args:expr),* $(,)?)) => {
        if $nodes.has_extras() {
            $pass::<$d, true>($($args),*)
        } else {
            $pass::<$d, false>($($args),*)
        }
    };
}

impl Explicit {
    /// A step with the gather kernel: fused passes over the node blocks, in the kernel's
    /// numbering, then (renumbered) the state written back in the user's. Loads and
    /// prescribed motion (never renumbered) enter the passes: the load vector at the
    /// force's time, the moving DOFs put at their place at `tₙ₊₁` after the (first) pass,
    /// held DOFs of partly held nodes skipped, the work of both added as `serial_step`
    /// adds it.
    fn kernel_step<const D: usize>(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, StepError> {
        let Self {
            scheme,
            damping: c,
            gradient,
            next_gradient,
            positions,
            velocities,
            ready,
            parallel,
            partials,
            renumbered,
            defer,
            stale,
            loading,
            partial_holds,
        } = self;
        let (scheme, c) = (*scheme, *c);
        let kernel = parallel.as_ref().expect("kernel_step needs the kernel");
        let gravity: [f64; D] = network.gravity().try_into().expect("D components");
        let free_index = partial_holds.then(|| network.free_index());
        let (x, v, nodes) = match renumbered {
            Some(r) => {
                // A stale state is behind `r`'s copy, which is the one to step from.
                if !*ready && !*stale {
                    r.load::<D>(state);
                }
                let nodes = Nodes::<D> {
                    masses: &r.node_masses,
                    fixed: &r.fixed_nodes,
                    gravity,
                    load: None,
                    free_index: None,
                };
                (&r.positions[..], &r.velocities[..], nodes)
            }
            None => {
                let nodes = Nodes::<D> {
                    masses: network.node_masses(),
                    fixed: network.fixed_nodes(),
                    gravity,
                    load: None,
                    free_index,
                };
                (&state.positions[..], &state.velocities[..], nodes)
            }
        };
        if !*ready {
            positions.copy_from_slice(x);
            velocities.copy_from_slice(v);
            if scheme == ExplicitScheme::Verlet {
                kernel.gradient_into::<D>(x, gradient);
            }
        }
        let t0 = state.time;
        let (mut damping_work, finite_check) = match scheme {
            ExplicitScheme::Verlet => {
                let now = nodes.with_load(loading.load_at(network, t0));
                with_extras!(
                    now,
                    verlet_drift::<D>(
                        kernel,
                        &now,
                        (x, v),
                        (positions, velocities),
                        gradient,
                        partials,
                        (dt, c)
                    )
                );
                prescribe(network, t0 + dt, positions, velocities);
                let next = nodes.with_load(loading.load_at(network, t0 + dt));
                with_extras!(
                    next,
                    verlet_kick::<D>(
                        kernel,
                        &next,
                        (x, v),
                        (positions, velocities),
                        next_gradient,
                        partials,
                        (dt, c)
                    )
                )
            }
            _ => {
                let now = nodes.with_load(loading.load_at(network, t0));
                let buffers = StepBuffers {
                    x,
                    v,
                    x_new: positions,
                    v_new: velocities,
                    partials,
                };
                let symplectic = scheme == ExplicitScheme::SymplecticEuler;
                let sums = with_extras!(
                    now,
                    fused_euler::<D>(kernel, &now, buffers, gradient, (dt, c), symplectic)
                );
                prescribe(network, t0 + dt, positions, velocities);
                sums
            }
        };
        if !finite_check.is_finite() {
            // The buffers hold garbage now; the next step starts from the state again.
            *ready = false;
            return Err(StepError::NonFinite);
        }
        match renumbered {
            // Undamped, the damping work is +0 without reading the state (see
            // `write_back`): the state can wait until it is read.
            Some(r) if *defer && c == 0.0 => {
                damping_work = 0.0;
                *stale = true;
                std::mem::swap(&mut r.positions, positions);
                std::mem::swap(&mut r.velocities, velocities);
            }
            Some(r) => {
                *stale = false;
                damping_work = r.write_back::<D>(
                    network,
                    positions,
                    velocities,
                    state,
                    kernel.block_nodes(),
                    c,
                    scheme,
                    kernel.runs_in_parallel(),
                );
                std::mem::swap(&mut r.positions, positions);
                std::mem::swap(&mut r.velocities, velocities);
            }
            None => {
                std::mem::swap(&mut state.positions, positions);
                std::mem::swap(&mut state.velocities, velocities);
                // After the swap the buffers hold the state before the step.
                account_work(network, t0, dt, positions, state);
            }
        }
        if scheme == ExplicitScheme::Verlet {
            std::mem::swap(gradient, next_gradient);
        }
        *ready = true;
        state.time += dt;
        state.dissipated += damping_work;
        Ok(StepStats {
            newton_iterations: 0,
            damping_work,
        })
    }

    /// A step without the fused kernel (networks whose node indices do not fit `u32`):
    /// plain loops over the free DOFs, the forces at tₙ (Verlet's second at tₙ₊₁, with
    /// the moving DOFs already there). The fused passes give the same positions and
    /// velocities to the bit; the damping work is the same sum in another order.
    fn serial_step(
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
        let masses = network.dof_masses();
        let load = self.loading.load_at(network, t0);
        let (x, v) = (&state.positions, &state.velocities);
        let mut damping_work = 0.0;
        // NaN and infinity propagate into this sum: one test covers the whole state.
        let mut finite_check = 0.0;
        match self.scheme {
            ExplicitScheme::ForwardEuler | ExplicitScheme::SymplecticEuler => {
                elastic_gradient(&mut self.parallel, network, x, &mut self.gradient);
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
        if !finite_check.is_finite() {
            self.ready = false;
            return Err(StepError::NonFinite);
        }
        std::mem::swap(&mut state.positions, &mut self.positions);
        std::mem::swap(&mut state.velocities, &mut self.velocities);
        if self.scheme == ExplicitScheme::Verlet {
            std::mem::swap(&mut self.gradient, &mut self.next_gradient);
        }
        self.ready = true;
        // After the swap the buffers hold the state before the step.
        account_work(network, t0, dt, &self.positions, state);
        state.time += dt;
        state.dissipated += damping_work;
        Ok(StepStats {
            newton_iterations: 0,
            damping_work,
        })
    }
}

impl Renumbered {
    /// `positions`/`velocities` into the state's, in the user's numbering.
    fn store(&self, state: &mut State) {
        let dim = self.dim;
        for (to, from) in [
            (&mut state.positions, &self.positions),
            (&mut state.velocities, &self.velocities),
        ] {
            for (to, &new) in to.chunks_exact_mut(dim).zip(&self.order.new_of) {
                to.copy_from_slice(&from[new as usize * dim..][..dim]);
            }
        }
    }

    /// The state's positions and velocities, renumbered, into `positions`/`velocities`.
    fn load<const D: usize>(&mut self, state: &State) {
        let old_of = &self.order.old_of;
        for (field, from) in [
            (&mut self.positions, &state.positions),
            (&mut self.velocities, &state.velocities),
        ] {
            for (to, &old) in field.chunks_exact_mut(D).zip(old_of) {
                to.copy_from_slice(&from[old as usize * D..][..D]);
            }
        }
    }

    /// Writes the new state (`x_new`, `v_new`, internal numbering) into `state` (user
    /// numbering) and returns the step's damping work, summed over the free DOFs per
    /// block of the user's numbering and then over the blocks in order: the sum, term
    /// and order of an unrenumbered step, so the same bits.
    #[allow(clippy::too_many_arguments)]
    fn write_back<const D: usize>(
        &mut self,
        network: &Network,
        x_new: &[f64],
        v_new: &[f64],
        state: &mut State,
        block_nodes: usize,
        c: f64,
        scheme: ExplicitScheme,
        parallel: bool,
    ) -> f64 {
        let (new_of, masses, fixed) = (
            &self.order.new_of,
            network.dof_masses(),
            network.fixed_nodes(),
        );
        let verlet = scheme == ExplicitScheme::Verlet;
        let chunk = block_nodes * D;
        let one_block = |(block, ((x, v), partial)): WriteItem<'_>| {
            let first = block * block_nodes;
            let mut damping_work = 0.0;
            for (k, (xo, vo)) in x.chunks_exact_mut(D).zip(v.chunks_exact_mut(D)).enumerate() {
                let user = first + k;
                let at = new_of[user] as usize * D;
                let (xn, vn) = (&x_new[at..][..D], &v_new[at..][..D]);
                // Undamped, every term is ±0 and the unrenumbered sum +0: no reads.
                if c != 0.0 && !fixed[user] {
                    for a in 0..D {
                        let m = masses[user * D + a];
                        damping_work += if verlet {
                            c * m * 0.5 * (vo[a] + vn[a]) * (xn[a] - xo[a])
                        } else {
                            c * m * vo[a] * (xn[a] - xo[a])
                        };
                    }
                }
                xo.copy_from_slice(xn);
                vo.copy_from_slice(vn);
            }
            *partial = damping_work;
        };
        if parallel {
            state
                .positions
                .par_chunks_mut(chunk)
                .zip(state.velocities.par_chunks_mut(chunk))
                .zip(self.partials.par_iter_mut())
                .enumerate()
                .for_each(one_block);
        } else {
            state
                .positions
                .chunks_mut(chunk)
                .zip(state.velocities.chunks_mut(chunk))
                .zip(self.partials.iter_mut())
                .enumerate()
                .for_each(one_block);
        }
        self.partials.iter().fold(0.0, |w, p| w + p)
    }
}

/// One block of the user's numbering in [`Renumbered::write_back`]: its index, its
/// positions and velocities in the state, its damping work.
type WriteItem<'a> = (usize, ((&'a mut [f64], &'a mut [f64]), &'a mut f64));

/// The state a fused step reads and the buffers it writes.
struct StepBuffers<'a> {
    x: &'a [f64],
    v: &'a [f64],
    x_new: &'a mut [f64],
    v_new: &'a mut [f64],
    partials: &'a mut [[f64; 2]],
}

/// One node block of a fused pass: its index, then its chunks of two DOF vectors, a
/// third, and its partial sums.
type BlockItem<'a> = (
    usize,
    (
        ((&'a mut [f64], &'a mut [f64]), &'a mut [f64]),
        &'a mut [f64; 2],
    ),
);

/// Runs `one_block` on every node block (chunks of `chunk` DOFs of `a`, `b`, `c`, and
/// one partial each), on rayon's threads when `parallel`.
fn for_each_block<'a>(
    parallel: bool,
    chunk: usize,
    (a, b, c): (&'a mut [f64], &'a mut [f64], &'a mut [f64]),
    partials: &'a mut [[f64; 2]],
    one_block: impl Fn(BlockItem<'_>) + Sync + Send,
) {
    if parallel {
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks_mut(chunk))
            .zip(c.par_chunks_mut(chunk))
            .zip(partials.par_iter_mut())
            .enumerate()
            .for_each(one_block);
    } else {
        a.chunks_mut(chunk)
            .zip(b.chunks_mut(chunk))
            .zip(c.chunks_mut(chunk))
            .zip(partials.iter_mut())
            .enumerate()
            .for_each(one_block);
    }
}

/// The partial sums of the blocks, summed in block order (the same for any thread count).
fn total(partials: &[[f64; 2]]) -> (f64, f64) {
    partials
        .iter()
        .fold((0.0, 0.0), |(w, f), p| (w + p[0], f + p[1]))
}

/// What one node block of a fused pass reads: its nodes' slices of the current state,
/// masses and fixed flags (the kernel's numbering), and what every block shares.
struct Block<'a, const D: usize> {
    x: &'a [f64],
    v: &'a [f64],
    /// Node masses (kg): the DOF masses are these, repeated `D` times.
    masses: &'a [f64],
    fixed: &'a [bool],
    /// `external_force(dof)` is `m g[dof % D]`: the same product, without the modulo.
    gravity: [f64; D],
    /// The block's DOFs' loads (N), when there are loads.
    load: Option<&'a [f64]>,
    /// The block's DOFs' free indices, when some node is partly held.
    free_index: Option<&'a [u32]>,
    /// Damping (1/s).
    c: f64,
}

impl<'a, const D: usize> Block<'a, D> {
    /// Block `block` of `kernel`, whose DOF chunk holds `dofs` DOFs.
    fn of(
        kernel: &ParallelGradient,
        nodes: &Nodes<'a, D>,
        (x, v): (&'a [f64], &'a [f64]),
        block: usize,
        dofs: usize,
        c: f64,
    ) -> Self {
        let first = block * kernel.block_nodes();
        let count = dofs / D;
        let dof_range = first * D..first * D + dofs;
        Self {
            x: &x[dof_range.clone()],
            v: &v[dof_range.clone()],
            masses: &nodes.masses[first..first + count],
            fixed: &nodes.fixed[first..first + count],
            gravity: nodes.gravity,
            load: nodes.load.map(|f| &f[dof_range.clone()]),
            free_index: nodes.free_index.map(|f| &f[dof_range]),
            c,
        }
    }

    /// Per node of the block: its positions and velocities, its mass, its chunk of the
    /// block's `gradient`, and whether it is fixed (zipped, so no index is checked).
    #[inline(always)]
    fn nodes<'g>(&'g self, gradient: &'g [f64]) -> impl Iterator<Item = NodeItem<'g>> + 'g {
        self.x
            .chunks_exact(D)
            .zip(self.v.chunks_exact(D))
            .zip(self.masses.iter().copied().zip(gradient.chunks_exact(D)))
            .zip(self.fixed.iter().copied())
            .map(|(((x, v), (m, g)), fixed)| (x, v, m, g, fixed))
    }

    /// Whether the block's DOF `dof` is held (on a node that is not held on every axis).
    #[inline(always)]
    fn is_held(&self, dof: usize) -> bool {
        self.free_index.is_some_and(|f| f[dof] == FIXED_DOF)
    }

    /// `(m g + f − ∂E/∂x)/m` (m/s²) of the DOFs of the block's node `k` (mass `m`,
    /// `gravity` the block's `g`, `f` its loads, none without loads, `gradient` its
    /// `∂E/∂x`), the
    /// operations of [`force_per_mass`](super::force_per_mass), the `D` divisions in packed
    /// pairs ([`quotients`]); `None` for a held DOF. `EXTRAS`: whether the block may have
    /// loads or held DOFs of free nodes (without, neither is looked at).
    #[inline(always)]
    fn forces_per_mass<const EXTRAS: bool>(
        &self,
        k: usize,
        m: f64,
        gravity: [f64; D],
        gradient: &[f64],
    ) -> [Option<f64>; D] {
        let numerators: [f64; D] = std::array::from_fn(|a| match self.load {
            Some(f) if EXTRAS => m * gravity[a] + f[k * D + a] - gradient[a],
            _ => m * gravity[a] - gradient[a],
        });
        let accelerations = quotients(numerators, m);
        std::array::from_fn(|a| (!EXTRAS || !self.is_held(k * D + a)).then_some(accelerations[a]))
    }

    /// The damping work of the step over the block's free DOFs (J), in DOF order:
    /// `c m v̄ (xₙ₊₁ − xₙ)` with `v̄ = vₙ`, or `½(vₙ + vₙ₊₁)` when `v_new` is given
    /// (Verlet). Zero without damping (every term is then ±0, and a sum of ±0 from +0 is
    /// +0, so the bits of the sum over every term).
    fn damping_work(&self, x_new: &[f64], v_new: Option<&[f64]>) -> f64 {
        let c = self.c;
        if c == 0.0 {
            return 0.0;
        }
        let mut work = 0.0;
        let v_new = v_new.unwrap_or(&[]);
        let nodes = self.x.chunks_exact(D).zip(self.v.chunks_exact(D));
        for (k, ((x, v), (&m, &fixed))) in nodes.zip(self.masses.iter().zip(self.fixed)).enumerate()
        {
            if fixed {
                continue;
            }
            for a in 0..D {
                let dof = k * D + a;
                if self.is_held(dof) {
                    continue;
                }
                let moved = x_new[dof] - x[a];
                work += match v_new.get(dof) {
                    None => c * m * v[a] * moved,
                    Some(v_next) => c * m * 0.5 * (v[a] + v_next) * moved,
                };
            }
        }
        work
    }
}

/// One node of [`Block::nodes`]: positions (m), velocities (m/s), mass (kg), gradient
/// (N), fixed.
type NodeItem<'g> = (&'g [f64], &'g [f64], f64, &'g [f64], bool);

/// `numerators / denominator`, lane by lane: packed SSE2 two at a time where LLVM keeps
/// the divisions scalar (a node's two divisions were the update pass's bound); the packed
/// division rounds exactly as the scalar one.
#[inline(always)]
fn quotients<const D: usize>(numerators: [f64; D], denominator: f64) -> [f64; D] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: the function only needs SSE2, which this build targets (the cfg above).
    unsafe {
        quotients_sse2(numerators, denominator)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    numerators.map(|n| n / denominator)
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[target_feature(enable = "sse2")]
#[inline]
fn quotients_sse2<const D: usize>(numerators: [f64; D], denominator: f64) -> [f64; D] {
    use std::arch::x86_64::{_mm_cvtsd_f64, _mm_div_pd, _mm_set1_pd, _mm_set_pd, _mm_unpackhi_pd};
    let mut out = numerators;
    for pair in out.chunks_exact_mut(2) {
        let q = _mm_div_pd(_mm_set_pd(pair[1], pair[0]), _mm_set1_pd(denominator));
        pair[0] = _mm_cvtsd_f64(q);
        pair[1] = _mm_cvtsd_f64(_mm_unpackhi_pd(q, q));
    }
    if D % 2 == 1 {
        out[D - 1] /= denominator;
    }
    out
}

/// A block's partial finite check from its sums of new values per axis: NaN or infinite
/// when a new value was (the sums of finite values stay far below overflow), and it
/// survives the sum over the blocks. One sum per axis keeps the chains of additions short.
fn finite_check<const D: usize>(sums: [f64; D]) -> f64 {
    sums.iter().fold(0.0, |total, s| total + s)
}

/// Forward or symplectic Euler in one parallel pass over the node blocks of `kernel`: each
/// block's gradient, then its free DOFs' update (fixed nodes and held DOFs keep the values
/// the buffers hold, the state's). Returns the damping work, summed per block and then
/// over the blocks in order (so the same for any thread count), and the finite check
/// (NaN when a new value is not finite). `EXTRAS`: whether `nodes` has loads or partly
/// held nodes ([`Nodes::has_extras`]; without, the pass is compiled without them).
fn fused_euler<const D: usize, const EXTRAS: bool>(
    kernel: &ParallelGradient,
    nodes: &Nodes<'_, D>,
    buffers: StepBuffers<'_>,
    gradient: &mut [f64],
    (dt, c): (f64, f64),
    symplectic: bool,
) -> (f64, f64) {
    let StepBuffers {
        x,
        v,
        x_new,
        v_new,
        partials,
    } = buffers;
    let chunk = kernel.block_nodes() * D;
    let one_block = move |(block, (((x_out, v_out), g), partial)): BlockItem<'_>| {
        kernel.block_gradient::<D>(block, x, g);
        let b = Block::of(kernel, nodes, (x, v), block, x_out.len(), c);
        let gravity = b.gravity;
        // The finite check sums per axis: two short chains of additions, not one long one.
        let mut sums = [0.0; D];
        for (k, ((xo, vo), (xn, vn, m, g, fixed))) in x_out
            .chunks_exact_mut(D)
            .zip(v_out.chunks_exact_mut(D))
            .zip(b.nodes(g))
            .enumerate()
        {
            if fixed {
                continue;
            }
            let per_mass = b.forces_per_mass::<EXTRAS>(k, m, gravity, g);
            for a in 0..D {
                let Some(force_per_mass) = per_mass[a] else {
                    continue;
                };
                let acc = force_per_mass - c * vn[a];
                let v_next = vn[a] + dt * acc;
                let x_next = xn[a] + dt * if symplectic { v_next } else { vn[a] };
                xo[a] = x_next;
                vo[a] = v_next;
                sums[a] += x_next + v_next;
            }
        }
        *partial = [b.damping_work(x_out, None), finite_check(sums)];
    };
    let parallel = kernel.runs_in_parallel();
    for_each_block(
        parallel,
        chunk,
        (x_new, v_new, gradient),
        partials,
        one_block,
    );
    total(partials)
}

/// Velocity Verlet's first pass over the node blocks of `kernel`: the half kick and drift
/// of every free DOF from the carried `gradient` (`∇E(xₙ)`) into `x_new`, `v_new`
/// (`EXTRAS` as in [`fused_euler`]).
fn verlet_drift<const D: usize, const EXTRAS: bool>(
    kernel: &ParallelGradient,
    nodes: &Nodes<'_, D>,
    (x, v): (&[f64], &[f64]),
    (x_new, v_new): (&mut [f64], &mut [f64]),
    gradient: &mut [f64],
    partials: &mut [[f64; 2]],
    (dt, c): (f64, f64),
) {
    let chunk = kernel.block_nodes() * D;
    let parallel = kernel.runs_in_parallel();
    let drift = move |(block, (((x_out, v_out), g), _)): BlockItem<'_>| {
        let b = Block::of(kernel, nodes, (x, v), block, x_out.len(), c);
        let gravity = b.gravity;
        for (k, ((xo, vo), (xn, vn, m, g, fixed))) in x_out
            .chunks_exact_mut(D)
            .zip(v_out.chunks_exact_mut(D))
            .zip(b.nodes(g))
            .enumerate()
        {
            if fixed {
                continue;
            }
            let per_mass = b.forces_per_mass::<EXTRAS>(k, m, gravity, g);
            for a in 0..D {
                let Some(force_per_mass) = per_mass[a] else {
                    continue;
                };
                let acc = force_per_mass - c * vn[a];
                let v_half = vn[a] + 0.5 * dt * acc;
                vo[a] = v_half;
                xo[a] = xn[a] + dt * v_half;
            }
        }
    };
    for_each_block(parallel, chunk, (x_new, v_new, gradient), partials, drift);
}

/// Velocity Verlet's second pass over the node blocks of `kernel`: each block's gradient
/// at the new positions `x_new` into `next_gradient` and its free DOFs' second half kick
/// of `v_new`, closed form in the damping (`nodes`' loads: those at `tₙ₊₁`). Returns the
/// damping work and the finite check as [`fused_euler`].
fn verlet_kick<const D: usize, const EXTRAS: bool>(
    kernel: &ParallelGradient,
    nodes: &Nodes<'_, D>,
    (x, v): (&[f64], &[f64]),
    (x_new, v_new): (&mut [f64], &mut [f64]),
    next_gradient: &mut [f64],
    partials: &mut [[f64; 2]],
    (dt, c): (f64, f64),
) -> (f64, f64) {
    let chunk = kernel.block_nodes() * D;
    let parallel = kernel.runs_in_parallel();
    let x_new = &*x_new;
    let kick = move |(block, ((v_out, g), partial)): KickItem<'_>| {
        kernel.block_gradient::<D>(block, x_new, g);
        let b = Block::of(kernel, nodes, (x, v), block, v_out.len(), c);
        let gravity = b.gravity;
        let xs = &x_new[block * chunk..][..v_out.len()];
        let mut sums = [0.0; D];
        for (k, ((vo, xs), (_, _, m, g, fixed))) in v_out
            .chunks_exact_mut(D)
            .zip(xs.chunks_exact(D))
            .zip(b.nodes(g))
            .enumerate()
        {
            if fixed {
                continue;
            }
            let per_mass = b.forces_per_mass::<EXTRAS>(k, m, gravity, g);
            for a in 0..D {
                let Some(force_per_mass) = per_mass[a] else {
                    continue;
                };
                let v_half = vo[a];
                let v_next = (v_half + 0.5 * dt * force_per_mass) / (1.0 + 0.5 * dt * c);
                vo[a] = v_next;
                sums[a] += xs[a] + v_next;
            }
        }
        *partial = [b.damping_work(xs, Some(v_out)), finite_check(sums)];
    };
    if parallel {
        v_new
            .par_chunks_mut(chunk)
            .zip(next_gradient.par_chunks_mut(chunk))
            .zip(partials.par_iter_mut())
            .enumerate()
            .for_each(kick);
    } else {
        v_new
            .chunks_mut(chunk)
            .zip(next_gradient.chunks_mut(chunk))
            .zip(partials.iter_mut())
            .enumerate()
            .for_each(kick);
    }
    total(partials)
}

/// One node block of Verlet's second pass: its index, its velocities, its gradient and
/// its partial sums.
type KickItem<'a> = (usize, ((&'a mut [f64], &'a mut [f64]), &'a mut [f64; 2]));
