//! Time integrators.
//!
//! An implicit integrator is a predictor `x̃`, a weight `w` and a velocity update around
//! one [`NewtonSolver`](crate::solve::NewtonSolver) minimising `Φ(x) = w/2 ‖x − x̃‖²_M + E(x) − f_ext·x`
//! (see [`crate::solve::newton`]): implicit Euler ([`ImplicitEuler`]) and Newmark-β
//! ([`Newmark`]). The explicit methods ([`Explicit`]: forward Euler, symplectic Euler,
//! velocity Verlet) evaluate the force only. A static equilibrium is not a time
//! integrator; it is [`crate::analysis::equilibrium`].
//!
//! Linear viscous damping `c` (1/s) adds the force `−c m v` to every free DOF in every
//! method, and each step reports the work it removed ([`StepStats::damping_work`]).

mod explicit;
mod implicit;

pub use explicit::{Explicit, ExplicitScheme, NodeOrder};
pub use implicit::{ImplicitEuler, Newmark};

use crate::network::Network;
use crate::physics::contact::Contact;
use crate::physics::loads::When;
use crate::solve::{LinearSolveError, NewtonError, NewtonFailure, NewtonSettings};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// The methods a scenario can ask for.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Backward (implicit) Euler: first order, unconditionally stable, numerically
    /// damped.
    #[default]
    ImplicitEuler,
    /// Newmark-β with parameters β, γ (default ¼, ½: the average-acceleration rule,
    /// second order and energy-conserving on linear problems).
    Newmark,
    /// Forward (explicit) Euler: `xₙ₊₁ = xₙ + Δt vₙ`, `vₙ₊₁ = vₙ + Δt a(xₙ)`. First order;
    /// it gains energy at every Δt on an undamped network.
    ForwardEuler,
    /// Symplectic (semi-implicit) Euler: velocity first, then position with the new
    /// velocity. First order, stable below `Δt_crit = 2/ω_max`.
    SymplecticEuler,
    /// Velocity Verlet: second order, symplectic, stable below `Δt_crit = 2/ω_max`.
    Verlet,
    /// The static equilibrium under gravity (no time stepping).
    Static,
}

impl Method {
    /// Every method, in the order `--help` lists them.
    pub const ALL: [Method; 6] = [
        Method::ImplicitEuler,
        Method::Newmark,
        Method::ForwardEuler,
        Method::SymplecticEuler,
        Method::Verlet,
        Method::Static,
    ];

    /// The name used in scenario files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::ImplicitEuler => "implicit-euler",
            Method::Newmark => "newmark",
            Method::ForwardEuler => "forward-euler",
            Method::SymplecticEuler => "symplectic-euler",
            Method::Verlet => "verlet",
            Method::Static => "static",
        }
    }

    /// The command-line parser: the names as possible values, so that `--help` lists them.
    pub fn value_parser() -> impl clap::builder::TypedValueParser<Value = Method> {
        use clap::builder::TypedValueParser;
        clap::builder::PossibleValuesParser::new(Method::ALL.map(Method::name))
            .map(|name| name.parse::<Method>().expect("a listed method name parses"))
    }

    /// Whether the method steps without a linear solve.
    pub fn is_explicit(self) -> bool {
        matches!(
            self,
            Method::ForwardEuler | Method::SymplecticEuler | Method::Verlet
        )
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

/// The Newmark-β parameters.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct NewmarkParameters {
    /// β > 0: the predictor is `x̃ = xₙ + Δt vₙ + Δt²(½ − β) aₙ` and the weight `c = β`.
    pub beta: f64,
    /// γ: `vₙ₊₁ = vₙ + Δt((1 − γ) aₙ + γ aₙ₊₁)`.
    pub gamma: f64,
}

impl Default for NewmarkParameters {
    /// β = ¼, γ = ½: the trapezoidal (average-acceleration) rule.
    fn default() -> Self {
        Self {
            beta: 0.25,
            gamma: 0.5,
        }
    }
}

/// Everything an integrator needs besides the network.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct IntegratorSettings {
    /// Newton settings of the implicit methods (and of a static solve).
    pub newton: NewtonSettings,
    /// Newmark's β and γ.
    pub newmark: NewmarkParameters,
    /// Linear viscous damping `c` (1/s): the force `−c m v` on every free DOF. 0 is off.
    pub damping: f64,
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
    /// Energy removed by damping since `t = 0` (J).
    pub dissipated: f64,
    /// Work done on the network by the nodal loads since `t = 0` (J).
    pub load_work: f64,
    /// Work done on the network by the moving supports since `t = 0` (J).
    pub support_work: f64,
    /// Work the actuators did on the network since `t = 0` (J): the elastic energy their
    /// changes of rest length added ([`crate::physics::actuators`]).
    pub actuation: f64,
    /// Elastic energy the broken springs held when they broke, since `t = 0` (J)
    /// ([`crate::physics::fracture`]).
    pub fracture: f64,
    /// Work friction with the obstacles took out since `t = 0` (J, ≥ 0): each step's
    /// friction force dotted with its displacement
    /// ([`Contact::friction_work`](crate::physics::contact::Contact::friction_work)).
    pub friction: f64,
    /// The contact barrier's adapted stiffness `κ` at this state (J/m²), with the
    /// obstacles' automatic `κ` ([`Contact::adapt`](crate::physics::contact::Contact::adapt));
    /// 0 where `κ` is fixed or not adapted yet (then the contact's initial `κ` holds).
    pub barrier_stiffness: f64,
    /// Work done on the network by raising the adaptive `κ` since `t = 0` (J): the barrier
    /// energy each raise added at the state it was made in.
    pub stiffening: f64,
}

impl State {
    /// The network at its initial positions, at rest, at `t = 0`.
    pub fn at_rest(network: &Network) -> Self {
        Self {
            time: 0.0,
            positions: network.initial_positions().to_vec(),
            velocities: vec![0.0; network.dof_count()],
            dissipated: 0.0,
            load_work: 0.0,
            support_work: 0.0,
            actuation: 0.0,
            fracture: 0.0,
            friction: 0.0,
            barrier_stiffness: 0.0,
            stiffening: 0.0,
        }
    }

    /// The network at `t = 0`: its initial positions and its initial velocities (at
    /// rest where it has none, [`Network::initial_velocities`]), the moving prescribed
    /// DOFs where their motion puts them at `t = 0`.
    pub fn initial(network: &Network) -> Self {
        let mut state = Self::at_rest(network);
        if let Some(velocities) = network.initial_velocities() {
            state.velocities.copy_from_slice(velocities);
        }
        // A motion at a time always has a place.
        let _ = network.loading().prescribe(
            network.dim(),
            When::At(0.0),
            network.initial_positions(),
            &mut state.positions,
            Some(&mut state.velocities),
        );
        state
    }
}

/// What one step took.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StepStats {
    /// Newton iterations (0 for explicit methods).
    pub newton_iterations: usize,
    /// Work removed by damping in this step (J, ≥ 0 in practice): the damping force as
    /// the method applies it, dotted with the step's displacement. Also added to
    /// [`State::dissipated`].
    pub damping_work: f64,
}

/// Why a step failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StepError {
    /// The Newton solve of an implicit step failed.
    #[error(transparent)]
    Newton(Box<NewtonFailure>),
    /// An explicit step produced a NaN or infinite position or velocity.
    #[error("the state became non-finite (NaN or infinite)")]
    NonFinite,
    /// A prescribed node (`[[motion]]`) would be driven onto or through an obstacle.
    /// Where the node has a free DOF along the obstacle's normal (`dofs = "x"` pushing it
    /// into a ball's side), a shorter step lets the barrier move that DOF out of the way
    /// first, and the time loop retakes the step in halves; otherwise nothing can.
    #[error(
        "motion[{motion}] drives node {node} onto or through obstacle {obstacle} at t = \
         {time} s: {}",
        if *free {
            "its free DOFs cannot make way for it in a step this long; lower time.dt, slow \
             the motion, or raise integrator.max_halvings"
        } else {
            "a prescribed node cannot be held off an obstacle; change the motion or the \
             obstacle"
        }
    )]
    PrescribedIntoObstacle {
        /// The node (0-based).
        node: usize,
        /// The `[[motion]]` table (0-based).
        motion: usize,
        /// The obstacle (0-based).
        obstacle: usize,
        /// The time the node was to reach (s).
        time: f64,
        /// Whether the node has a free DOF along the obstacle's normal at its start.
        free: bool,
    },
    /// An implicit step converged, but a node's straight path `xₙ → xₙ₊₁` crosses a
    /// circle or sphere (the solve slid the node round it): the step is not taken, and the
    /// time loop retakes it in halves ([`crate::physics::contact::Contact::crossing`]).
    #[error(
        "node {node}'s straight path in the step crosses obstacle {obstacle} (the Newton \
         iterates slid round it); lower time.dt or raise integrator.max_halvings"
    )]
    CrossesObstacle {
        /// The node (0-based).
        node: usize,
        /// The obstacle (0-based, in input order).
        obstacle: usize,
    },
}

impl StepError {
    /// Whether the step stopped because a stop was asked for ([`crate::interrupt`]).
    pub fn is_interrupt(&self) -> bool {
        matches!(self, Self::Newton(failure) if failure.error == NewtonError::Interrupted)
    }
}

impl From<NewtonError> for StepError {
    fn from(error: NewtonError) -> Self {
        Self::Newton(Box::new(error.into()))
    }
}

impl From<NewtonFailure> for StepError {
    fn from(failure: NewtonFailure) -> Self {
        Self::Newton(Box::new(failure))
    }
}

/// Advances a [`State`] by one time step.
pub trait Integrator {
    /// The method.
    fn method(&self) -> Method;

    /// The contact terms it steps with (obstacles), if any: a divergence is then blamed
    /// on the barrier, not on an explicit stability limit.
    fn contact_terms(&self) -> Option<&crate::physics::contact::Contact> {
        None
    }

    /// Forgets what the integrator derived from the state of its last step (Newmark's
    /// and Verlet's accelerations). Call it before stepping a state that did not come
    /// out of this integrator's previous step; a new integrator needs no reset.
    fn reset(&mut self) {}

    /// The state has just been kept (written out) as a checkpoint
    /// ([`crate::simulate::is_checkpoint`]): from here on depend on nothing but it, so
    /// that a run resumed from this frame repeats this one bit for bit. The implicit
    /// methods forget their factorisation ([`NewtonSolver::refactorize_next`](crate::solve::NewtonSolver::refactorize_next)).
    fn frame_kept(&mut self) {}

    /// Whether a step depends on more than the state it starts from (a factorisation
    /// reused from an earlier step): then a run resumes only from a checkpoint.
    fn carries_history(&self) -> bool {
        false
    }

    /// The network's spring parameters (rest lengths, stiffnesses) changed since the last
    /// step ([`crate::physics::schedule`]): refresh every packed copy of them, and forget
    /// what was derived from the old ones (Newmark's and Verlet's acceleration), so that
    /// the next step sees only the network as it is now.
    fn springs_changed(&mut self, network: &Network) {
        let _ = network;
        self.reset();
    }

    /// [`Self::springs_changed`] when only the springs `springs` (indices into
    /// [`Network::springs`]) changed: an integrator that keeps packed copies spring by
    /// spring refreshes only theirs (the explicit methods; the rest refresh every copy).
    fn some_springs_changed(
        &mut self,
        network: &Network,
        springs: &mut dyn Iterator<Item = usize>,
    ) {
        let _ = springs;
        self.springs_changed(network);
    }

    /// From now on (`true`), the steps may leave `state`'s positions and velocities behind
    /// the integrator's own copy of them, where that saves work, until
    /// [`Self::sync_state`]; its time and energy totals stay current. A renumbered
    /// explicit run then writes its state back in the user's numbering only when asked
    /// (undamped runs only: the damping work is summed in the user's order). `false`,
    /// every integrator's default, brings each step's state up to date.
    fn defer_state(&mut self, defer: bool) {
        let _ = defer;
    }

    /// Brings `state` up to date with the last step (see [`Self::defer_state`]). Call it
    /// before reading `state`'s positions or velocities and before replacing them.
    fn sync_state(&mut self, state: &mut State) {
        let _ = state;
    }

    /// Advances `state` by `dt` (s). On error `state` is left as it was.
    fn step(
        &mut self,
        network: &Network,
        state: &mut State,
        dt: f64,
    ) -> Result<StepStats, StepError>;
}

/// Why an integrator could not be built.
#[derive(Debug, Error)]
pub enum SetupError {
    /// The linear solver of an implicit method could not be set up.
    #[error(transparent)]
    Linear(#[from] LinearSolveError),
    /// `static` finds an equilibrium and does not step in time.
    #[error("`static` is not a time integrator: use analysis::equilibrium")]
    NotAnIntegrator,
    /// An explicit method was asked to take obstacles.
    #[error(
        "{0} cannot take obstacles (contact needs the Newton solve of an implicit step): \
         use method = \"implicit-euler\" or \"newmark\""
    )]
    ContactNeedsImplicit(Method),
}

/// Builds the integrator for `method`. It is `Send`, so that a caller (the Python
/// package) may step it with its thread's lock released.
pub fn integrator_for(
    method: Method,
    network: &Network,
    settings: &IntegratorSettings,
) -> Result<Box<dyn Integrator + Send>, SetupError> {
    integrator_with_contact(method, network, settings, None)
}

/// Builds the integrator for `method` with contact against obstacles (`None`: none). Only
/// the implicit methods take contact.
pub fn integrator_with_contact(
    method: Method,
    network: &Network,
    settings: &IntegratorSettings,
    contact: Option<Contact>,
) -> Result<Box<dyn Integrator + Send>, SetupError> {
    let damping = settings.damping;
    if contact.is_some() && method.is_explicit() {
        return Err(SetupError::ContactNeedsImplicit(method));
    }
    Ok(match method {
        Method::ImplicitEuler => Box::new(
            ImplicitEuler::try_new(network, settings.newton)?
                .with_damping(damping)
                .with_contact(contact),
        ),
        Method::Newmark => Box::new(
            Newmark::try_new(network, settings.newton, settings.newmark)?
                .with_damping(damping)
                .with_contact(contact),
        ),
        Method::ForwardEuler => Box::new(Explicit::new(
            network,
            ExplicitScheme::ForwardEuler,
            damping,
        )),
        Method::SymplecticEuler => Box::new(Explicit::new(
            network,
            ExplicitScheme::SymplecticEuler,
            damping,
        )),
        Method::Verlet => Box::new(Explicit::new(network, ExplicitScheme::Verlet, damping)),
        Method::Static => return Err(SetupError::NotAnIntegrator),
    })
}

/// The conservative force `f_ext − ∇E(x)` per unit mass on free DOF `dof` (m/s²), given
/// the elastic gradient `gradient` (all DOFs) and the nodal loads `load` besides gravity
/// (all DOFs, N; `None`: gravity alone).
#[inline]
fn force_per_mass(network: &Network, gradient: &[f64], load: Option<&[f64]>, dof: usize) -> f64 {
    match load {
        None => (network.external_force(dof) - gradient[dof]) / network.dof_masses()[dof],
        Some(load) => {
            (network.external_force(dof) + load[dof] - gradient[dof]) / network.dof_masses()[dof]
        }
    }
}

/// The loads and prescribed motion of the steps of an integrator: the load vector and
/// the prescribed positions at a time, in buffers sized once (empty when unused).
#[derive(Debug, Default)]
struct StepLoading {
    /// The loads (N, all DOFs) at the time last asked for.
    load: Vec<f64>,
    /// The prescribed positions (m, all DOFs) at the end of the step.
    prescribed: Vec<f64>,
}

impl StepLoading {
    fn new(network: &Network) -> Self {
        let loading = network.loading();
        let n = network.dof_count();
        Self {
            load: if loading.has_loads() {
                vec![0.0; n]
            } else {
                Vec::new()
            },
            prescribed: if loading.has_moving() {
                network.initial_positions().to_vec()
            } else {
                Vec::new()
            },
        }
    }

    /// The loads at `t` (s), `None` without loads.
    fn load_at(&mut self, network: &Network, t: f64) -> Option<&[f64]> {
        let loading = network.loading();
        if !loading.has_loads() {
            return None;
        }
        loading.load_into(network.dim(), When::At(t), &mut self.load);
        Some(&self.load)
    }

    /// The loads last computed by [`load_at`](Self::load_at).
    fn load(&self) -> Option<&[f64]> {
        (!self.load.is_empty()).then_some(&self.load[..])
    }

    /// The prescribed positions at `t` (s), `None` without moving DOFs.
    fn prescribed_at(&mut self, network: &Network, t: f64) -> Option<&[f64]> {
        let loading = network.loading();
        if !loading.has_moving() {
            return None;
        }
        let _ = loading.prescribe(
            network.dim(),
            When::At(t),
            network.initial_positions(),
            &mut self.prescribed,
            None,
        );
        Some(&self.prescribed)
    }
}

/// Puts the moving prescribed DOFs of `x` and `v` at their place and velocity at `t`.
fn prescribe(network: &Network, t: f64, x: &mut [f64], v: &mut [f64]) {
    let loading = network.loading();
    if loading.has_moving() {
        let _ = loading.prescribe(
            network.dim(),
            When::At(t),
            network.initial_positions(),
            x,
            Some(v),
        );
    }
}

/// Adds the work the loads and the moving supports did over the step from `(t0, x0)` to
/// the state (at `t0 + dt`).
fn account_work(network: &Network, t0: f64, dt: f64, x0: &[f64], state: &mut State) {
    let loading = network.loading();
    if !loading.is_empty() {
        let (external, supports) = loading.step_work(network, t0, t0 + dt, x0, &state.positions);
        state.load_work += external;
        state.support_work += supports;
    }
}
