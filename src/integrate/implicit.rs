//! The implicit methods: each step is one Newton solve of an incremental potential.
//!
//! With linear viscous damping `c`, the residual of a step stays of the form
//! `w M (x − p) + ∇E(x) − f_ext`; only the weight `w` and the centre `p` change:
//!
//! ```text
//! implicit Euler:  w = (1 + cΔt)/Δt²,       p = x̃ − cΔt/(1 + cΔt) · Δt vₙ,   x̃ = xₙ + Δt vₙ
//! Newmark-β:       w = (1 + cγΔt)/(βΔt²),   p = x̃ − c ṽ / w,
//!                  x̃ = xₙ + Δt vₙ + Δt²(½ − β) aₙ,   ṽ = vₙ + Δt(1 − γ) aₙ
//! ```
//!
//! (for `c = 0`, `w = 1/(cΔt²)` with `c = 1` or `β`, and `p = x̃`).

use super::{
    account_work, force_per_mass, prescribe, Integrator, Method, NewmarkParameters, State,
    StepError, StepLoading, StepStats,
};
use crate::network::Network;
use crate::physics::contact::Contact;
use crate::solve::{
    IncrementalPotential, LinearSolveError, NewtonReport, NewtonSettings, NewtonSolver,
    PotentialTerm,
};

/// Backward Euler: solves `M/Δt² (x − xₙ − Δt vₙ) + c M (x − xₙ)/Δt + ∇E(x) − f_ext = 0`
/// by Newton from `xₙ`, then `vₙ₊₁ = (xₙ₊₁ − xₙ)/Δt`. First order, unconditionally
/// stable, and numerically damped.
#[derive(Debug)]
pub struct ImplicitEuler {
    newton: NewtonSolver,
    damping: f64,
    previous: Vec<f64>,
    predictor: Vec<f64>,
    contact: Option<Contact>,
    loading: StepLoading,
    /// The forces at the start of a step (N, all DOFs) for an adaptive κ
    /// ([`adapt_stiffness`]); empty until contact is added.
    force: Vec<f64>,
}

impl ImplicitEuler {
    /// Sets up the Newton solver (pattern and symbolic factorisation) for `network`.
    pub fn try_new(network: &Network, newton: NewtonSettings) -> Result<Self, LinearSolveError> {
        Ok(Self {
            newton: NewtonSolver::try_new(network, newton)?,
            damping: 0.0,
            previous: vec![0.0; network.dof_count()],
            predictor: vec![0.0; network.dof_count()],
            contact: None,
            loading: StepLoading::new(network),
            force: Vec::new(),
        })
    }

    /// Adds linear viscous damping `c` (1/s): the force `−c m v`.
    pub fn with_damping(mut self, damping: f64) -> Self {
        self.damping = damping;
        self
    }

    /// Adds contact with obstacles (barrier and friction terms of `Φ`).
    pub fn with_contact(mut self, contact: Option<Contact>) -> Self {
        if contact.as_ref().is_some_and(Contact::adapts) {
            self.force = vec![0.0; self.previous.len()];
        }
        self.contact = contact;
        self
    }

    /// The contact terms, if any.
    pub fn contact(&self) -> Option<&Contact> {
        self.contact.as_ref()
    }

    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.newton
    }
}

impl Integrator for ImplicitEuler {
    fn contact_terms(&self) -> Option<&Contact> {
        self.contact.as_ref()
    }

    fn method(&self) -> Method {
        Method::ImplicitEuler
    }

    fn frame_kept(&mut self) {
        self.newton.refactorize_next();
    }

    fn carries_history(&self) -> bool {
        self.newton.reuses_factorizations()
    }

    fn springs_changed(&mut self, network: &Network) {
        self.newton.springs_changed(network);
    }

    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, StepError> {
        let c = self.damping;
        // The share of the inertial predictor's drift that damping takes back.
        let pullback = c * dt / (1.0 + c * dt) * dt;
        self.previous.copy_from_slice(&state.positions);
        for ((p, x), v) in self
            .predictor
            .iter_mut()
            .zip(&state.positions)
            .zip(&state.velocities)
        {
            *p = x + dt * v - pullback * v;
        }
        if let Some(contact) = self.contact.as_mut() {
            let (newton, loading, force) = (&mut self.newton, &mut self.loading, &mut self.force);
            adapt_stiffness(contact, newton, loading, network, state, force);
            contact.begin_step(&state.positions, dt);
        }
        let term = self.contact.as_ref().map(|c| c as &dyn PotentialTerm);
        let t0 = state.time;
        self.loading.load_at(network, t0 + dt);
        self.loading.prescribed_at(network, t0 + dt);
        let phi = IncrementalPotential {
            terms: term.as_slice(),
            load: self.loading.load(),
            prescribed: (!self.loading.prescribed.is_empty())
                .then_some(&self.loading.prescribed[..]),
            ..IncrementalPotential::new(network, &self.predictor, (1.0 + c * dt) / (dt * dt))
        };
        let step = ContactStep {
            contact: self.contact.as_ref(),
            time: t0 + dt,
            gamma: None,
        };
        let report = step.solve(&mut self.newton, &phi, &mut state.positions, &self.previous)?;
        if let Some(contact) = &self.contact {
            state.friction += contact.friction_work(&state.positions);
        }
        let masses = network.dof_masses();
        let mut damping_work = 0.0;
        for &dof in network.free_dofs() {
            let v = (state.positions[dof] - self.previous[dof]) / dt;
            state.velocities[dof] = v;
            // The damping force −c m vₙ₊₁ acts over the displacement Δt vₙ₊₁.
            damping_work += c * masses[dof] * v * v * dt;
        }
        prescribe(
            network,
            t0 + dt,
            &mut state.positions,
            &mut state.velocities,
        );
        account_work(network, t0, dt, &self.previous, state);
        state.time += dt;
        state.dissipated += damping_work;
        Ok(StepStats {
            newton_iterations: report.iterations,
            damping_work,
        })
    }
}

/// Newmark-β on the Newton core: minimises `Φ` with `x̃ = xₙ + Δt vₙ + Δt²(½ − β) aₙ`
/// and weight `c = β` (Newton from `xₙ`), then `aₙ₊₁ = M⁻¹ f(xₙ₊₁, vₙ₊₁)` and
/// `vₙ₊₁ = vₙ + Δt((1 − γ) aₙ + γ aₙ₊₁)`. The first step takes `a₀` from the initial
/// state. With β = ¼, γ = ½ it is second order and conserves the energy of a linear
/// network exactly.
///
/// With friction, `aₙ` holds the conservative forces only (springs, gravity, loads, the
/// barrier: a function of `(xₙ, vₙ)`, so a resumed run takes up the same bits), and the
/// step's lagged friction force `F` is a whole impulse `Δt F` on `vₙ₊₁`, as in implicit
/// Euler: the friction term enters `Φ` weighted by `1/γ`
/// ([`Contact::set_friction_weight`]), so `γ aₙ₊₁` carries all of it. With β = ¼, γ = ½
/// the kinetic energy it takes is then exactly its work `F·(xₙ₊₁ − xₙ)`.
#[derive(Debug)]
pub struct Newmark {
    newton: NewtonSolver,
    parameters: NewmarkParameters,
    damping: f64,
    /// `aₙ` (all DOFs, 0 on fixed ones); valid when `ready`.
    acceleration: Vec<f64>,
    ready: bool,
    previous: Vec<f64>,
    predictor: Vec<f64>,
    /// `ṽ = vₙ + Δt(1 − γ) aₙ`.
    velocity_predictor: Vec<f64>,
    /// A gradient (all DOFs) for [`state_acceleration`](Self::state_acceleration).
    scratch: Vec<f64>,
    contact: Option<Contact>,
    loading: StepLoading,
}

impl Newmark {
    /// Sets up the Newton solver for `network` with Newmark parameters β > 0 and γ.
    pub fn try_new(
        network: &Network,
        newton: NewtonSettings,
        parameters: NewmarkParameters,
    ) -> Result<Self, LinearSolveError> {
        let n = network.dof_count();
        Ok(Self {
            newton: NewtonSolver::try_new(network, newton)?,
            parameters,
            damping: 0.0,
            acceleration: vec![0.0; n],
            ready: false,
            previous: vec![0.0; n],
            predictor: vec![0.0; n],
            velocity_predictor: vec![0.0; n],
            scratch: vec![0.0; n],
            contact: None,
            loading: StepLoading::new(network),
        })
    }

    /// Adds linear viscous damping `c` (1/s): the force `−c m v`.
    pub fn with_damping(mut self, damping: f64) -> Self {
        self.damping = damping;
        self
    }

    /// Adds contact with obstacles (barrier and friction terms of `Φ`). γ must be > 0
    /// where an obstacle has friction (the scenario checks it).
    pub fn with_contact(mut self, contact: Option<Contact>) -> Self {
        self.contact = contact.map(|mut c| {
            c.set_friction_weight(1.0 / self.parameters.gamma);
            c
        });
        self
    }

    /// The contact terms, if any.
    pub fn contact(&self) -> Option<&Contact> {
        self.contact.as_ref()
    }

    /// The Newton solver.
    pub fn newton(&self) -> &NewtonSolver {
        &self.newton
    }

    /// `aₙ = M⁻¹ f(x) − c v` on the free DOFs from the state alone: the springs, the
    /// loads at `t` and the barrier, with the solver's own gradient routine, so that a
    /// resumed run starts from the bits an uninterrupted one carries.
    fn state_acceleration(&mut self, network: &Network, t: f64, x: &[f64], v: &[f64]) {
        let load = self.loading.load_at(network, t);
        let gradient = self.newton.compute_elastic_gradient(network, x);
        self.scratch.copy_from_slice(gradient);
        if let Some(contact) = &self.contact {
            contact.add_barrier_gradient(x, &mut self.scratch);
        }
        let c = self.damping;
        for &dof in network.free_dofs() {
            self.acceleration[dof] = force_per_mass(network, &self.scratch, load, dof) - c * v[dof];
        }
    }
}

impl Integrator for Newmark {
    fn contact_terms(&self) -> Option<&Contact> {
        self.contact.as_ref()
    }

    fn method(&self) -> Method {
        Method::Newmark
    }

    fn reset(&mut self) {
        self.ready = false;
    }

    fn frame_kept(&mut self) {
        // aₙ is kept in the form a resumed run recomputes from (x, v): the factorisation
        // is the only history.
        self.newton.refactorize_next();
    }

    fn carries_history(&self) -> bool {
        self.newton.reuses_factorizations()
    }

    fn springs_changed(&mut self, network: &Network) {
        self.newton.springs_changed(network);
        // aₙ again from (xₙ, vₙ) with the springs as they are now.
        self.ready = false;
    }

    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, StepError> {
        let NewmarkParameters { beta, gamma } = self.parameters;
        let c = self.damping;
        let t0 = state.time;
        // An adaptive κ is set for the step first: where it changed, so did the barrier's
        // force at xₙ, and aₙ is found again from (xₙ, vₙ) with it (as a resumed run,
        // which reads κ back, finds it).
        if let Some(contact) = self.contact.as_mut() {
            let (newton, loading, force) = (&mut self.newton, &mut self.loading, &mut self.scratch);
            if adapt_stiffness(contact, newton, loading, network, state, force) {
                self.ready = false;
            }
        }
        if !self.ready {
            // a₀ = M⁻¹ f(x₀) − c v₀ from the state alone.
            self.state_acceleration(network, t0, &state.positions, &state.velocities);
            self.ready = true;
        }
        self.loading.load_at(network, t0 + dt);
        self.loading.prescribed_at(network, t0 + dt);
        let weight = (1.0 + c * gamma * dt) / (beta * dt * dt);
        self.previous.copy_from_slice(&state.positions);
        self.predictor.copy_from_slice(&state.positions);
        for &dof in network.free_dofs() {
            let (x, v, a) = (
                state.positions[dof],
                state.velocities[dof],
                self.acceleration[dof],
            );
            let x_tilde = x + dt * v + dt * dt * (0.5 - beta) * a;
            let v_tilde = v + dt * (1.0 - gamma) * a;
            self.velocity_predictor[dof] = v_tilde;
            self.predictor[dof] = x_tilde - c * v_tilde / weight;
        }
        if let Some(contact) = self.contact.as_mut() {
            contact.begin_step(&state.positions, dt);
        }
        let term = self.contact.as_ref().map(|c| c as &dyn PotentialTerm);
        let phi = IncrementalPotential {
            terms: term.as_slice(),
            load: self.loading.load(),
            prescribed: (!self.loading.prescribed.is_empty())
                .then_some(&self.loading.prescribed[..]),
            ..IncrementalPotential::new(network, &self.predictor, weight)
        };
        let step = ContactStep {
            contact: self.contact.as_ref(),
            time: t0 + dt,
            gamma: Some(gamma),
        };
        let report = step.solve(&mut self.newton, &phi, &mut state.positions, &self.previous)?;
        // The solver leaves ∇E (and the terms' gradient, friction's weighted by 1/γ) at
        // its last iterate, xₙ₊₁.
        let gradient = self.newton.elastic_gradient();
        let masses = network.dof_masses();
        let mut damping_work = 0.0;
        for &dof in network.free_dofs() {
            // aₙ₊₁ = f(xₙ₊₁)/m − c vₙ₊₁ with vₙ₊₁ = ṽ + γΔt aₙ₊₁, solved for aₙ₊₁.
            let force = force_per_mass(network, gradient, self.loading.load(), dof);
            let a_new = (force - c * self.velocity_predictor[dof]) / (1.0 + c * gamma * dt);
            let v_old = state.velocities[dof];
            let v_new = v_old + dt * ((1.0 - gamma) * self.acceleration[dof] + gamma * a_new);
            // Keep aₙ₊₁ in the form the first step computes it from (xₙ₊₁, vₙ₊₁), equal to
            // `a_new` up to rounding: then (x, v) is the whole state, and a resumed run
            // repeats an uninterrupted one bit for bit.
            let a_new = force - c * v_new;
            // The damping force, weighted like the accelerations, over the displacement.
            damping_work += c
                * masses[dof]
                * ((1.0 - gamma) * v_old + gamma * v_new)
                * (state.positions[dof] - self.previous[dof]);
            self.acceleration[dof] = a_new;
            state.velocities[dof] = v_new;
        }
        if let Some(contact) = self.contact.as_ref().filter(|c| c.has_lagged_friction()) {
            state.friction += contact.friction_work(&state.positions);
            // aₙ₊₁ without the friction impulse, from (xₙ₊₁, vₙ₊₁) alone.
            self.state_acceleration(network, t0 + dt, &state.positions, &state.velocities);
        }
        prescribe(
            network,
            t0 + dt,
            &mut state.positions,
            &mut state.velocities,
        );
        account_work(network, t0, dt, &self.previous, state);
        state.time += dt;
        state.dissipated += damping_work;
        Ok(StepStats {
            newton_iterations: report.iterations,
            damping_work,
        })
    }
}

/// Sets `contact`'s κ for the step that starts at `state` ([`Contact::adapt`]); where a
/// raise is possible ([`Contact::may_raise`]), with the forces at the state in `force`
/// (all DOFs, N): gravity, the loads at its time and the springs (`−∇E`, by `newton`'s
/// own gradient routine). Returns whether κ changed.
fn adapt_stiffness(
    contact: &mut Contact,
    newton: &mut NewtonSolver,
    loading: &mut StepLoading,
    network: &Network,
    state: &mut State,
    force: &mut [f64],
) -> bool {
    if !contact.may_raise(state) {
        return contact.adapt(state, None);
    }
    let load = loading.load_at(network, state.time);
    let gradient = newton.compute_elastic_gradient(network, &state.positions);
    for (dof, f) in force.iter_mut().enumerate() {
        *f = network.external_force(dof) + load.map_or(0.0, |l| l[dof]) - gradient[dof];
    }
    contact.adapt(state, Some(force))
}

/// The contact checks around an implicit step's Newton solve, one place for both
/// methods: a `[[motion]]` may not drive a node onto or through an obstacle (checked
/// before the solve), no node's straight path `xₙ → xₙ₊₁` may cross one (after it), and
/// a failed solve with contact active names the contact settings that could help.
struct ContactStep<'a> {
    /// The contact terms, if any.
    contact: Option<&'a Contact>,
    /// The end of the step (s).
    time: f64,
    /// Newmark's γ, which weighs the friction term by `1/γ`; `None` for implicit Euler.
    gamma: Option<f64>,
}

impl ContactStep<'_> {
    /// Minimises `phi` from `x = xₙ` (equal to `previous`) with the checks. On any error
    /// `x` is back at `xₙ`.
    fn solve(
        &self,
        newton: &mut NewtonSolver,
        phi: &IncrementalPotential<'_>,
        x: &mut [f64],
        previous: &[f64],
    ) -> Result<NewtonReport, StepError> {
        let network = phi.network;
        if let (Some(contact), Some(target)) = (self.contact, phi.prescribed) {
            if let Some((node, motion, obstacle)) =
                contact.prescribed_crossing(network.loading().moving_dofs(), x, target)
            {
                // Can the node's free DOFs move it off the obstacle?
                let dim = network.dim();
                let mut normal = [0.0; 3];
                let at = &x[node * dim..node * dim + dim];
                contact.obstacles()[obstacle].normal_at(at, &mut normal[..dim]);
                let free = network.free_along(node, &normal[..dim]);
                return Err(StepError::PrescribedIntoObstacle {
                    node,
                    motion,
                    obstacle,
                    time: self.time,
                    free,
                });
            }
        }
        let report = match newton.solve(phi, x) {
            Ok(report) => report,
            Err(error) => {
                let mut failure = newton.failure(error, network, x);
                if let Some(advice) = self.contact.and_then(|c| {
                    contact_advice(c, previous, x, phi.predictor, network.dim(), self.gamma)
                }) {
                    failure.likely_cause = format!("{}; {advice}", failure.likely_cause);
                }
                x.copy_from_slice(previous);
                return Err(failure.into());
            }
        };
        if let Some((node, obstacle)) = self.contact.and_then(|c| c.crossing(previous, x)) {
            x.copy_from_slice(previous);
            return Err(StepError::CrossesObstacle { node, obstacle });
        }
        Ok(report)
    }
}

/// Where the barrier acts in a failed step — at its start, its last iterate `last`, or
/// the inertial predictor `predictor` it heads for (all DOFs, `dim` per node): the
/// nearest node and obstacle, their distance against `d̂`, and the `[contact]` and
/// `[[obstacle]]` keys that make the step stiff (`gamma`: Newmark's γ, whose `1/γ` weighs
/// friction). `None` where no node is within `d̂` of an obstacle at any of the three.
fn contact_advice(
    contact: &Contact,
    start: &[f64],
    last: &[f64],
    predictor: &[f64],
    dim: usize,
    gamma: Option<f64>,
) -> Option<String> {
    let p = contact.parameters();
    let near = |x: &[f64]| contact.nearest(x).filter(|&(_, _, d)| d.is_finite());
    let nearest = [near(start), near(last)]
        .into_iter()
        .flatten()
        .min_by(|a, b| a.2.total_cmp(&b.2));
    let (node, obstacle, d) = match (nearest, near(predictor)) {
        (Some(at), _) if at.2 < p.distance => at,
        // Kept out of the barrier's reach by the barrier itself (an extreme κ): the
        // step heads there.
        (Some(_), Some((node, obstacle, ahead))) if ahead < p.distance => {
            let at = &last[node * dim..node * dim + dim];
            (node, obstacle, contact.obstacles()[obstacle].distance(at))
        }
        _ => return None,
    };
    let mut advice = format!(
        "contact was active: node {node} is {d:.3e} m from obstacle {obstacle}, the barrier \
         acting within contact.distance = {:.3e} m (stiffness κ = {:.3e} J/m², \
         contact.stiffness; 0 chooses it)",
        p.distance, p.stiffness
    );
    // A resting node sits about d̂/2 off; far closer, the barrier's force and stiffness
    // (∝ κ d̂²/d, κ d̂²/d²) dwarf everything else in the step.
    if d < 1e-6 * p.distance {
        advice.push_str(&format!(
            "; at {:.1e} of d̂ the barrier's force is enormous: start the node further \
             off, or make contact.distance smaller",
            d / p.distance
        ));
    }
    let rough: Vec<String> = contact
        .obstacles()
        .iter()
        .enumerate()
        .filter(|(_, o)| o.friction > 0.0)
        .map(|(k, o)| format!("obstacle[{k}].friction = {:?}", o.friction))
        .collect();
    if !rough.is_empty() {
        advice.push_str(&format!(
            "; friction: {}, smoothed below contact.friction_velocity = {:?} m/s",
            rough.join(", "),
            p.friction_velocity
        ));
        if let Some(gamma) = gamma {
            advice.push_str(&format!(", weighted by 1/integrator.gamma (γ = {gamma:?})"));
        }
    }
    advice.push_str(
        ": check these keys; a κ, μ or 1/ε_v far above what the loads need makes the step \
         too stiff for Newton",
    );
    Some(advice)
}
