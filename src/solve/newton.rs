//! Newton's method with a backtracking line search on an incremental potential.
//!
//! Every implicit integrator minimises
//!
//! ```text
//! Φ(x) = w/2 ‖x − x̃‖²_M + E(x) − f_ext·x,      w = 1 / (c Δt²)
//! ```
//!
//! over the free DOFs, the fixed DOFs staying where they are. Its gradient is the
//! residual force `r = w M (x − x̃) + ∇E(x) − f_ext` (N) and its Hessian the Newton
//! matrix `w M + ∇²E(x)` (N/m). Implicit Euler is `c = 1`, `x̃ = xₙ + Δt vₙ`; a static
//! solve is `w = 0`.
//!
//! Each iteration solves `H Δx = −r` with a sparse Cholesky whose symbolic factorisation
//! was computed once, then backtracks on `Φ` (Armijo, halving) until it decreases. The
//! iteration stops when `‖r‖₂ ≤ tolerance` on the free DOFs — or, where the tolerance is
//! below what double precision can resolve (very small Δt), when `‖r‖₂` is at its
//! rounding floor — and fails with a [`NewtonError`] after `max_iterations`. Every solve
//! makes at least one iteration, even from a start already within the tolerance:
//! otherwise a trajectory near equilibrium freezes, each step's start being accepted
//! unchanged (a step that cannot improve such a start keeps it).

use super::linear::{LinearSolveError, SparseCholesky};
use crate::network::Network;
use crate::physics::assembly::{self, HessianPattern};
use crate::physics::contact::Obstacle;
use crate::physics::HessianMode;
use thiserror::Error;

/// Armijo sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;
/// Most halvings of the step in one line search (α down to about 1e-12).
const MAX_BACKTRACKS: usize = 40;
/// Relative size below which a change of `Φ` is lost in rounding.
const ROUNDOFF: f64 = 1e-12;
/// Rounding error, in units of `f64::EPSILON`, allowed for each term of the residual.
const ROUNDING_ULPS: f64 = 8.0;

/// Convergence settings of [`NewtonSolver`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct NewtonSettings {
    /// Converged when the 2-norm of the free residual force is at most this (N).
    pub tolerance: f64,
    /// Most Newton iterations per solve.
    pub max_iterations: usize,
    /// Which spring Hessian forms the Newton matrix.
    pub hessian: HessianMode,
    /// When to reuse the last factorisation — across iterations and steps — while
    /// Newton contracts the residual at least [`CHORD_CONTRACTION`] per iteration with a
    /// full step (a lagged-Jacobian, or chord, Newton). Each solve meets the same
    /// tolerance either way.
    pub reuse_factorization: Reuse,
    /// The linear solver of each Newton iteration.
    pub linear_solver: LinearSolver,
}

/// [`NewtonSettings::linear_solver`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolver {
    /// Sparse (or, up to 24 DOFs, dense) Cholesky.
    #[default]
    Cholesky,
    /// Jacobi-preconditioned conjugate gradients to [`CG_RELATIVE_TOLERANCE`] of the
    /// residual (an inexact Newton direction; the step still converges to the tolerance
    /// on the exact residual). For small Δt, where `M/Δt²` dominates.
    Cg,
}

impl std::str::FromStr for LinearSolver {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "cholesky" => Ok(Self::Cholesky),
            "cg" => Ok(Self::Cg),
            _ => Err(format!("`{s}`: expected cholesky or cg")),
        }
    }
}

/// CG stops when its residual is this fraction of the Newton residual.
pub const CG_RELATIVE_TOLERANCE: f64 = 1e-3;

/// [`NewtonSettings::reuse_factorization`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reuse {
    /// Where the factorisation dominates an iteration: from
    /// [`SUPERNODAL_MIN_SIZE`](super::linear::SUPERNODAL_MIN_SIZE) free DOFs.
    #[default]
    Auto,
    /// Always.
    Always,
    /// Never: a fresh Newton matrix every iteration.
    Never,
}

impl std::str::FromStr for Reuse {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "auto" => Ok(Self::Auto),
            "always" => Ok(Self::Always),
            "never" => Ok(Self::Never),
            _ => Err(format!("`{s}`: expected auto, always or never")),
        }
    }
}

/// With [`NewtonSettings::reuse_factorization`], an iteration that cuts the residual by
/// less than this factor (or needs a shortened step) makes the next one refactorise.
pub const CHORD_CONTRACTION: f64 = 0.25;

impl Default for NewtonSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_iterations: 50,
            hessian: HessianMode::Projected,
            reuse_factorization: Reuse::Auto,
            linear_solver: LinearSolver::Cholesky,
        }
    }
}

/// The incremental potential `Φ` that a solve minimises.
///
/// With nodal loads `f` (besides gravity) and prescribed DOFs at `x_p`, it is
/// `Φ(x) = w/2 ‖x − x̃‖²_M + E(x) − (m g + f)·x` over the free DOFs, the prescribed ones
/// set to `x_p` first: their values enter the free residual through the springs.
#[derive(Copy, Clone, Debug)]
pub struct IncrementalPotential<'a> {
    /// The network.
    pub network: &'a Network,
    /// The predictor `x̃` (all DOFs, m).
    pub predictor: &'a [f64],
    /// The weight `w = 1 / (c Δt²)` of the inertia term (1/s²); 0 for a static solve.
    pub mass_weight: f64,
    /// Further terms of `Φ` (contact barrier, friction); `&[]` for none.
    pub terms: &'a [&'a dyn PotentialTerm],
    /// The nodal loads at the end of the step besides gravity (N, all DOFs); `None`:
    /// gravity alone.
    pub load: Option<&'a [f64]>,
    /// The positions of the moving prescribed DOFs at the end of the step (m, all DOFs;
    /// only the entries of [`Loading::moving_dofs`](crate::physics::loads::Loading::moving_dofs)
    /// are read), which a solve puts into `x` before it starts; `None`: they stay.
    pub prescribed: Option<&'a [f64]>,
}

impl<'a> IncrementalPotential<'a> {
    /// The largest fraction (at most 1) of the step `direction` (free DOFs) from `x` that
    /// every term allows: the obstacles' CCD filter, 1 without terms.
    fn max_step(&self, x: &[f64], direction: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|term| term.max_step(x, direction))
            .fold(1.0, f64::min)
    }

    /// `Φ` with gravity alone and no prescribed motion.
    pub fn new(network: &'a Network, predictor: &'a [f64], mass_weight: f64) -> Self {
        Self {
            network,
            predictor,
            mass_weight,
            load: None,
            prescribed: None,
            terms: &[],
        }
    }

    /// The external force on DOF `dof` (N): gravity plus the load.
    #[inline]
    fn external_force(&self, dof: usize) -> f64 {
        match self.load {
            None => self.network.external_force(dof),
            Some(load) => self.network.external_force(dof) + load[dof],
        }
    }

    /// Puts the prescribed DOFs of `x` at their values.
    fn prescribe(&self, x: &mut [f64]) {
        if let Some(values) = self.prescribed {
            for &(dof, _) in self.network.loading().moving_dofs() {
                x[dof] = values[dof];
            }
        }
    }
}

/// A term of `Φ` beyond inertia, springs and loads: its energy, gradient and
/// positive semi-definite Hessian, and how far a Newton step may go
/// (STYLE.md, "Adding physics: terms of Φ"). Every method sees positions of all DOFs.
pub trait PotentialTerm: std::fmt::Debug + Sync {
    /// The term's energy at `x` (J).
    fn energy(&self, x: &[f64]) -> f64;
    /// Adds its gradient at `x` (N) into `gradient` (all DOFs; entries of fixed DOFs are
    /// ignored by the solver).
    fn add_gradient(&self, x: &[f64], gradient: &mut [f64]);
    /// Adds its Hessian at `x` (N/m), projected positive semi-definite, into the values
    /// of `pattern` (lower triangle over the free DOFs).
    fn add_hessian(&self, x: &[f64], pattern: &HessianPattern, values: &mut [f64]);
    /// The largest step length in `(0, 1]` that the term allows along `direction` (over
    /// the free DOFs, in [`Network::free_dofs`] order) from `x`: the line search starts
    /// from the smallest of these.
    fn max_step(&self, _x: &[f64], _direction: &[f64]) -> f64 {
        1.0
    }
}

/// What a converged solve took.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct NewtonReport {
    /// Newton iterations (linear solves) taken.
    pub iterations: usize,
    /// Final 2-norm of the free residual force (N).
    pub residual_norm: f64,
}

/// Why a Newton solve failed. `residual_norm` is the 2-norm of the free residual (N).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NewtonError {
    /// The residual stayed above the tolerance for `max_iterations` iterations.
    #[error(
        "Newton did not converge in {}: residual {residual_norm:e} N is above the tolerance \
         {tolerance:e} N",
        crate::plural::count(*iterations, "iteration")
    )]
    MaxIterations {
        /// Iterations taken.
        iterations: usize,
        /// Residual at the end.
        residual_norm: f64,
        /// The tolerance asked for.
        tolerance: f64,
    },
    /// No step length decreased the incremental potential.
    #[error(
        "the line search found no decrease of the incremental potential in iteration \
         {iteration} (residual {residual_norm:e} N)"
    )]
    LineSearch {
        /// The iteration.
        iteration: usize,
        /// Residual at that iteration.
        residual_norm: f64,
    },
    /// The Newton matrix could not be factorised.
    #[error("iteration {iteration} (residual {residual_norm:e} N): {source}")]
    Factorization {
        /// The iteration.
        iteration: usize,
        /// Residual at that iteration.
        residual_norm: f64,
        /// The linear-solver failure.
        source: LinearSolveError,
    },
    /// The residual became NaN or infinite.
    #[error(
        "the residual force became non-finite in iteration {iteration}; a spring may have \
         collapsed to zero length"
    )]
    NonFinite {
        /// The iteration.
        iteration: usize,
    },
    /// SIGINT or SIGTERM arrived ([`crate::interrupt`]); the iterate is left as it was.
    #[error("interrupted (SIGINT or SIGTERM)")]
    Interrupted,
}

/// A failed solve with what it went through.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonFailure {
    /// What failed.
    pub error: NewtonError,
    /// The residual norm (N) at each iterate.
    pub history: Vec<f64>,
    /// What probably caused it, and what to try.
    pub likely_cause: String,
}

impl std::fmt::Display for NewtonFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.error)?;
        if !self.history.is_empty() {
            let n = self.history.len();
            let shown: Vec<String> = self
                .history
                .iter()
                .enumerate()
                .filter(|&(k, _)| k < 4 || k + 3 >= n)
                .map(|(_, r)| format!("{r:.3e}"))
                .collect();
            let shown = if n > 7 {
                format!("{}, …, {}", shown[..4].join(", "), shown[4..].join(", "))
            } else {
                shown.join(", ")
            };
            write!(
                f,
                "; residual history over {} (N): {shown}",
                crate::plural::count(n, "iterate")
            )?;
        }
        write!(f, "; likely cause: {}", self.likely_cause)
    }
}

impl std::error::Error for NewtonFailure {}

impl From<NewtonError> for NewtonFailure {
    fn from(error: NewtonError) -> Self {
        let likely_cause = likely_cause(&error, None, &[], &[]);
        Self {
            error,
            history: Vec::new(),
            likely_cause,
        }
    }
}

/// Relative length `L/l` below which a spring counts as collapsing.
const COLLAPSED: f64 = 0.05;

/// A likely cause of a failed static solve (no inertia: a part no fixed node holds
/// has no equilibrium at all, unless its weight rests it on one of `obstacles`, and then
/// only where no slope slides it off, a static solve having no friction), and what to
/// do; never "lower dt", which a static solve has not.
pub fn likely_static_cause(
    error: &NewtonError,
    network: &Network,
    obstacles: &[Obstacle],
) -> String {
    let (resting, unheld): (Vec<_>, Vec<_>) = crate::warnings::unheld_parts(network)
        .into_iter()
        .map(|part| {
            let below = crate::warnings::obstacle_below(network, &part, obstacles);
            (part, below)
        })
        .partition(|(_, below)| below.is_some());
    let unheld: Vec<Vec<usize>> = unheld.into_iter().map(|(part, _)| part).collect();
    if let (None, Some((part, Some(obstacle)))) = (unheld.first(), resting.first()) {
        let first = part.first().copied().unwrap_or_default();
        return format!(
            "the part with node {first} is held by no fixed node, only by obstacle {obstacle}, \
             which pushes along its normal alone: a static solve has no friction, so where \
             its weight does not push straight into the surface (the side of a ball) it \
             slides off and has no equilibrium; fix one of its nodes, or let friction hold \
             it with a time method (e.g. --method implicit-euler)"
        );
    }
    if let Some(first) = unheld.first() {
        let shown: Vec<String> = first.iter().take(8).map(ToString::to_string).collect();
        let nodes = match first.len() {
            1 => format!("node {}", shown[0]),
            n if n <= 8 => format!("the part of nodes {}", shown.join(", ")),
            n => format!("the part of {n} nodes {}, …", shown.join(", ")),
        };
        let others = match unheld.len() {
            1 => String::new(),
            n => format!(" ({} more such parts)", n - 1),
        };
        return format!(
            "{nodes}{others} is held by no fixed node and no spring to one: it floats freely, \
             so it has no static equilibrium (under gravity it falls forever); fix one of its \
             nodes, or join it to the held part by a spring"
        );
    }
    match error {
        NewtonError::Interrupted => "a stop was asked for (SIGINT or SIGTERM)".into(),
        NewtonError::MaxIterations { .. } => {
            "the equilibrium is far from the start or the network is very soft: raise \
             max_iterations, or start nearer to it"
                .into()
        }
        NewtonError::Factorization { .. } | NewtonError::LineSearch { .. } => {
            "the stiffness matrix is singular or the potential has no minimum near the start \
             (a mechanism: a node or part that can move without stretching a spring); \
             check the fixed nodes and the springs"
                .into()
        }
        NewtonError::NonFinite { .. } => {
            "a value overflowed or a spring reached zero length: check the stiffnesses, the \
             masses and the loads"
                .into()
        }
    }
}

/// A likely cause of `error`, judged from the iterate `x` and the residual `history`.
fn likely_cause(
    error: &NewtonError,
    network: Option<&Network>,
    x: &[f64],
    history: &[f64],
) -> String {
    if let Some(network) = network {
        let dim = network.dim();
        let shortest = network
            .springs()
            .iter()
            .enumerate()
            .map(|(index, s)| {
                let length = (0..dim)
                    .map(|a| (x[s.i * dim + a] - x[s.j * dim + a]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                (index, s, length / s.rest_length)
            })
            .min_by(|a, b| a.2.total_cmp(&b.2));
        if let Some((index, s, ratio)) = shortest {
            if ratio < COLLAPSED || ratio.is_nan() {
                return format!(
                    "spring {index} (nodes {}–{}) is compressed to {ratio:.2e} of its rest \
                     length: the network is collapsing or inverting in this step; lower dt, \
                     or check the spring's stiffness and the loads",
                    s.i, s.j
                );
            }
        }
    }
    match error {
        NewtonError::Interrupted => "a stop was asked for (SIGINT or SIGTERM)".into(),
        NewtonError::NonFinite { .. } => {
            "a value overflowed or a spring reached zero length; lower dt".into()
        }
        NewtonError::Factorization { .. } => {
            "the Newton matrix is not positive definite (a node with no stiffness and no \
             inertia); check that every free node is held by springs"
                .into()
        }
        NewtonError::LineSearch { .. } => {
            "no step along the Newton direction lowers the incremental potential: the step \
             is too nonlinear for Newton from xₙ; lower dt"
                .into()
        }
        NewtonError::MaxIterations {
            iterations,
            tolerance,
            ..
        } => match history {
            [.., before, last] if *last < 0.5 * before => format!(
                "Newton was still converging when it reached max_iterations = {iterations} \
                 (residual {:.3e} → {last:.3e} N): the step is large for the nonlinearity; \
                 raise max_iterations or lower dt",
                history[0]
            ),
            [.., last] => format!(
                "the residual stopped falling at {last:.3e} N: if that is tiny beside the \
                 forces, the tolerance {tolerance:e} N is below what double precision \
                 resolves here (loosen it); otherwise lower dt"
            ),
            [] => "raise max_iterations or lower dt".into(),
        },
    }
}

/// Newton's method on [`IncrementalPotential`]s of one network, with every buffer
/// (pattern, symbolic factorisation, factor, vectors) allocated once.
#[derive(Debug)]
pub struct NewtonSolver {
    settings: NewtonSettings,
    pattern: HessianPattern,
    backend: LinearBackend,
    hessian_values: Vec<f64>,
    gradient: Vec<f64>,
    residual: Vec<f64>,
    direction: Vec<f64>,
    trial: Vec<f64>,
    /// Residual norms of the current (or last) solve, one per iterate.
    history: Vec<f64>,
    /// When the last factorisation may serve again.
    reuse: FactorReuse,
    /// Factorisations performed, over the solver's life.
    factorizations: usize,
    /// Parallel spring forces for large networks.
    parallel: Option<assembly::ParallelGradient>,
}

impl NewtonSolver {
    /// Builds the Hessian pattern and the symbolic factorisation for `network`.
    pub fn try_new(network: &Network, settings: NewtonSettings) -> Result<Self, LinearSolveError> {
        let pattern = HessianPattern::new(network);
        let backend = match (pattern.size(), settings.linear_solver) {
            (0, _) => LinearBackend::Nothing,
            (n, LinearSolver::Cg) => LinearBackend::Cg(super::cg::JacobiCg::new(n)),
            (_, LinearSolver::Cholesky) => {
                LinearBackend::Cholesky(Box::new(SparseCholesky::try_new(&pattern)?))
            }
        };
        let n_free = pattern.size();
        Ok(Self {
            settings,
            hessian_values: vec![0.0; pattern.nnz()],
            pattern,
            backend,
            gradient: vec![0.0; network.dof_count()],
            residual: vec![0.0; n_free],
            direction: vec![0.0; n_free],
            trial: network.initial_positions().to_vec(),
            history: Vec::with_capacity(
                settings
                    .max_iterations
                    .min(crate::limits::MAX_NEWTON_ITERATIONS)
                    + 1,
            ),
            reuse: FactorReuse::new(settings.reuse_factorization, n_free),
            factorizations: 0,
            parallel: assembly::ParallelGradient::for_network(network),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &NewtonSettings {
        &self.settings
    }

    /// The Hessian pattern.
    pub fn pattern(&self) -> &HessianPattern {
        &self.pattern
    }

    /// CG iterations over all solves (with [`LinearSolver::Cg`]).
    pub fn cg_iterations(&self) -> usize {
        match &self.backend {
            LinearBackend::Cg(cg) => cg.iterations_total,
            _ => 0,
        }
    }

    /// The sparse Cholesky factorisation; `None` when no DOF is free or CG solves.
    pub fn cholesky(&self) -> Option<&SparseCholesky> {
        match &self.backend {
            LinearBackend::Cholesky(cholesky) => Some(cholesky),
            _ => None,
        }
    }

    /// Makes the next iteration factorise afresh, whatever [`NewtonSettings::reuse_factorization`]
    /// would allow (so what follows does not depend on a factorisation made earlier).
    pub fn refactorize_next(&mut self) {
        self.reuse.invalidate();
    }

    /// Whether a factorisation may serve more than one iteration (and so more than one
    /// step): [`NewtonSettings::reuse_factorization`] allows it for this network and the
    /// linear solver factorises.
    pub fn reuses_factorizations(&self) -> bool {
        self.reuse.enabled && self.backend.factorizes()
    }

    /// The network's spring parameters changed ([`crate::physics::schedule`]): its
    /// kernels' packed copies follow. (The Hessian is refilled from the network at every
    /// factorisation; a reused one is a chord-Newton approximation as it is across steps.)
    pub fn springs_changed(&mut self, network: &Network) {
        if let Some(parallel) = &mut self.parallel {
            parallel.refresh_springs(network);
        }
    }

    /// Numeric factorisations performed so far (fewer than iterations with
    /// [`NewtonSettings::reuse_factorization`]).
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }

    /// The 2-norm of the free residual (N) at each iterate of the last solve.
    pub fn history(&self) -> &[f64] {
        &self.history
    }

    /// `error`, from the last solve, with its residual history and a likely cause judged
    /// at its last iterate `x` (all DOFs, m).
    pub fn failure(&self, error: NewtonError, network: &Network, x: &[f64]) -> NewtonFailure {
        let likely_cause = likely_cause(&error, Some(network), x, &self.history);
        NewtonFailure {
            error,
            history: self.history.clone(),
            likely_cause,
        }
    }

    /// Computes `∇E(x)` (N, all DOFs) the way the solver's residual does, and returns it
    /// (it is also [`elastic_gradient`](Self::elastic_gradient) until the next solve).
    pub fn compute_elastic_gradient(&mut self, network: &Network, x: &[f64]) -> &[f64] {
        assembly::elastic_gradient(&mut self.parallel, network, x, &mut self.gradient);
        &self.gradient
    }

    /// `∇E` (N, all DOFs) at the last iterate of the last solve — plus the gradient of
    /// [`IncrementalPotential::terms`], where it had any: after a converged solve, at its
    /// answer.
    pub fn elastic_gradient(&self) -> &[f64] {
        &self.gradient
    }

    /// Minimises `phi` over the free DOFs of `x` (all DOFs, m), starting from `x`.
    /// On error `x` holds the last iterate.
    pub fn solve(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &mut [f64],
    ) -> Result<NewtonReport, NewtonError> {
        phi.prescribe(x);
        self.iterate(phi, x, None)
    }

    /// Minimises `phi` like [`solve`](Self::solve), with Levenberg–Marquardt damping for a
    /// Newton matrix that is singular or nearly so — a static solve (`mass_weight = 0`)
    /// of a network with a direction of no stiffness, such as a node between two collinear
    /// springs. Each iteration solves `(H + μ M) Δx = −r`: μ starts at `1e-3 · max k/(l m)`
    /// (1/s²), grows ×10 when a step has to be shortened or the matrix cannot be
    /// factorised, and shrinks ÷10 after every full step, falling to 0 (plain Newton) once
    /// it is below `1e-12` of its start. The residual is the true one, so the answer is the
    /// true minimiser, reached quadratically once μ has faded.
    pub fn solve_regularized(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &mut [f64],
    ) -> Result<NewtonReport, NewtonError> {
        let levenberg = Levenberg::new(phi.network);
        phi.prescribe(x);
        self.iterate(phi, x, Some(levenberg))
    }

    /// Finds a local minimum of `phi` — for a static equilibrium, of the potential
    /// energy — from `x` (all DOFs, m), where the Newton matrix may be indefinite: a
    /// cloth released flat, a slack or compressed membrane. Unlike
    /// [`solve_regularized`](Self::solve_regularized), each iteration uses the *exact*
    /// Hessian `H` (no projection, which keeps a compressed spring's negative
    /// stiffness out and makes the convergence linear near such a minimum) and solves
    /// `(H + μ M) Δx = −r` with μ (1/s²) raised ×10 until the matrix factorises — a
    /// positive definite matrix means the step goes downhill and follows negative
    /// curvature — and after a step that had to be shortened; μ falls ÷3 after every
    /// full step, to 0 (plain Newton, quadratic convergence) once below `1e-12` of its
    /// start `1e-3 · max k/(l m)`. Each step backtracks on `phi` (Armijo).
    ///
    /// Stops, converged, when
    /// * `‖r‖₂ ≤ tolerance`, or `‖r‖₂` is at the rounding floor of its terms; or
    /// * the undamped Newton step (μ = 0, `H` positive definite, so a strict local
    ///   minimum is this close) changes no position by more than
    ///   `ROUNDING_ULPS` ulps of the largest coordinate: no representable iterate is
    ///   closer, and the residual left is what rounding leaves of the spring forces
    ///   (on a 100 × 100 sheet about 1e-9 N, where 1e-10 N cannot be reached).
    ///
    /// A start already within the tolerance is the answer (0 iterations). Otherwise the
    /// free DOFs of the start are first moved by a fixed pseudo-random pattern of
    /// [`SYMMETRY_NUDGE`] of the shortest rest length: from an exactly symmetric start
    /// (a flat cloth) Newton keeps the symmetry to rounding and heads for the symmetric
    /// saddle instead of a minimum. Every factorisation tried counts as an iteration.
    /// On error `x` holds the last iterate.
    pub fn minimize(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &mut [f64],
    ) -> Result<NewtonReport, NewtonError> {
        phi.prescribe(x);
        self.history.clear();
        if self.pattern.size() == 0 {
            return Ok(NewtonReport {
                iterations: 0,
                residual_norm: 0.0,
            });
        }
        let mut residual_norm = self.residual_at(phi, x);
        self.history.push(residual_norm);
        if residual_norm <= self.settings.tolerance {
            return Ok(NewtonReport {
                iterations: 0,
                residual_norm,
            });
        }
        nudge(phi, x, &mut self.direction);
        residual_norm = self.residual_at(phi, x);
        self.history[0] = residual_norm;
        let mut levenberg = Levenberg::new(phi.network);
        // Whether the last direction was undamped Newton on a positive definite `H`: only
        // near such a minimum is a residual at the rounding floor converged (a part that
        // falls forever reaches any floor once far enough away).
        let mut undamped = false;
        for iteration in 0..self.settings.max_iterations {
            crate::interrupt::check()?;
            if !residual_norm.is_finite() {
                return Err(NewtonError::NonFinite { iteration });
            }
            if iteration > 0
                && (residual_norm <= self.settings.tolerance
                    || residual_norm <= rounding_floor(phi, x, &self.gradient)
                    || (undamped && residual_norm <= stiffness_floor(phi, x, &mut self.trial)))
            {
                return Ok(NewtonReport {
                    iterations: iteration,
                    residual_norm,
                });
            }
            let weight = phi.mass_weight + levenberg.mu;
            undamped = false;
            if self.exact_direction(phi, x, weight).is_err() {
                levenberg.stiffen();
                continue;
            }
            undamped = levenberg.mu == 0.0;
            if levenberg.mu == 0.0 && below_rounding(x, &self.direction) {
                return Ok(NewtonReport {
                    iterations: iteration + 1,
                    residual_norm,
                });
            }
            match self.line_search(phi, x, residual_norm) {
                Some((how, full_step)) => {
                    residual_norm = match how {
                        Accepted::Decrease => self.residual_at(phi, x),
                        Accepted::Residual(norm) => norm,
                    };
                    match full_step {
                        true => levenberg.relax_by(3.0),
                        false => levenberg.stiffen(),
                    }
                }
                None => {
                    // The search may have left a trial's residual behind.
                    residual_norm = self.residual_at(phi, x);
                    levenberg.stiffen();
                }
            }
            self.history.push(residual_norm);
        }
        Err(NewtonError::MaxIterations {
            iterations: self.settings.max_iterations,
            residual_norm,
            tolerance: self.settings.tolerance,
        })
    }

    fn iterate(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &mut [f64],
        mut levenberg: Option<Levenberg>,
    ) -> Result<NewtonReport, NewtonError> {
        if self.pattern.size() == 0 {
            // No free DOF: nothing moves and nothing is left over.
            return Ok(NewtonReport {
                iterations: 0,
                residual_norm: 0.0,
            });
        }
        let mut residual_norm = self.residual_at(phi, x);
        self.history.clear();
        for iteration in 0..=self.settings.max_iterations {
            crate::interrupt::check()?;
            // Within the capacity reserved in `try_new`: no allocation.
            self.history.push(residual_norm);
            if !residual_norm.is_finite() {
                return Err(NewtonError::NonFinite { iteration });
            }
            let converged = residual_norm <= self.settings.tolerance
                || residual_norm <= rounding_floor(phi, x, &self.gradient);
            if converged && (iteration > 0 || self.settings.max_iterations == 0) {
                return Ok(NewtonReport {
                    iterations: iteration,
                    residual_norm,
                });
            }
            if iteration == self.settings.max_iterations {
                break;
            }
            // From here `converged` means a start within the tolerance: it still gets one
            // iteration, and if that iteration cannot improve it, the start is the answer.
            let mu = levenberg.as_ref().map_or(0.0, |l| l.mu);
            let weight = phi.mass_weight + mu;
            let reuse = levenberg.is_none() && self.reuse.allows(weight);
            if let Err(source) = self.newton_direction(phi, x, weight, reuse) {
                match levenberg.as_mut() {
                    Some(l) => {
                        l.stiffen();
                        continue;
                    }
                    None if converged => {
                        return Ok(NewtonReport {
                            iterations: 0,
                            residual_norm,
                        })
                    }
                    None => {
                        return Err(NewtonError::Factorization {
                            iteration,
                            residual_norm,
                            source,
                        })
                    }
                }
            }
            let accepted = self.line_search(phi, x, residual_norm);
            let before = residual_norm;
            if let Some(l) = levenberg.as_mut() {
                match accepted {
                    Some((_, full_step)) if full_step => l.relax(),
                    Some(_) => l.stiffen(),
                    None => {
                        // The search may have left a trial's residual behind.
                        l.stiffen();
                        residual_norm = self.residual_at(phi, x);
                        continue;
                    }
                }
            }
            residual_norm = match accepted {
                Some((Accepted::Decrease, _)) => self.residual_at(phi, x),
                Some((Accepted::Residual(norm), _)) => norm,
                None if reuse => {
                    // A stale factor gave a poor direction: refactorise and try again.
                    self.reuse.distrust();
                    continue;
                }
                None if converged => {
                    // `x` is the start; the search may have left a trial's gradient behind.
                    self.residual_at(phi, x);
                    return Ok(NewtonReport {
                        iterations: iteration + 1,
                        residual_norm,
                    });
                }
                None => {
                    return Err(NewtonError::LineSearch {
                        iteration,
                        residual_norm,
                    })
                }
            };
            self.reuse
                .observe(matches!(accepted, Some((_, true))), before, residual_norm);
        }
        Err(NewtonError::MaxIterations {
            iterations: self.settings.max_iterations,
            residual_norm,
            tolerance: self.settings.tolerance,
        })
    }
}

/// The linear solver of the Newton iterations, chosen once per network.
#[derive(Debug)]
enum LinearBackend {
    /// No free DOF: nothing to solve.
    Nothing,
    /// Sparse (or dense) Cholesky, refactorised only when [`FactorReuse`] says so.
    Cholesky(Box<SparseCholesky>),
    /// Jacobi-preconditioned conjugate gradients on the matrix values.
    Cg(super::cg::JacobiCg),
}

impl LinearBackend {
    /// Whether it keeps a factorisation that can serve more than one iteration.
    fn factorizes(&self) -> bool {
        matches!(self, Self::Cholesky(_))
    }

    /// Takes in new matrix `values` (Cholesky: factorises them).
    fn update(&mut self, pattern: &HessianPattern, values: &[f64]) -> Result<(), LinearSolveError> {
        match self {
            Self::Cholesky(cholesky) => cholesky.factorize(pattern, values),
            Self::Nothing | Self::Cg(_) => Ok(()),
        }
    }

    /// Solves `A·direction = −residual` with the matrix last taken in.
    fn solve(
        &mut self,
        pattern: &HessianPattern,
        values: &[f64],
        residual: &[f64],
        direction: &mut [f64],
    ) -> Result<(), LinearSolveError> {
        match self {
            Self::Nothing => Ok(()),
            Self::Cholesky(cholesky) => {
                for (d, r) in direction.iter_mut().zip(residual) {
                    *d = -r;
                }
                cholesky.solve_in_place(direction);
                Ok(())
            }
            Self::Cg(cg) => {
                // CG from zero is odd in its right-hand side: solve for −direction.
                cg.solve(pattern, values, residual, direction, CG_RELATIVE_TOLERANCE)?;
                direction.iter_mut().for_each(|d| *d = -*d);
                Ok(())
            }
        }
    }
}

/// When the last factorisation may serve again (chord Newton,
/// [`NewtonSettings::reuse_factorization`]): while Newton contracts the residual at least
/// [`CHORD_CONTRACTION`] per full step, and only for a matrix of the same mass weight.
#[derive(Debug)]
struct FactorReuse {
    /// The setting, decided for this network.
    enabled: bool,
    /// The mass weight of the matrix last factorised, if its factor is usable.
    factored_weight: Option<f64>,
    /// Whether the last iteration contracted well enough to reuse its factorisation.
    contracting: bool,
}

impl FactorReuse {
    fn new(setting: Reuse, free_dofs: usize) -> Self {
        Self {
            enabled: match setting {
                Reuse::Always => true,
                Reuse::Never => false,
                Reuse::Auto => free_dofs >= super::linear::SUPERNODAL_MIN_SIZE,
            },
            factored_weight: None,
            contracting: false,
        }
    }

    /// Whether an iteration with matrix weight `weight` may use the last factorisation.
    fn allows(&self, weight: f64) -> bool {
        self.enabled && self.contracting && self.factored_weight == Some(weight)
    }

    /// A matrix of weight `weight` was factorised (`None` while it is being replaced).
    fn factored(&mut self, weight: Option<f64>) {
        self.factored_weight = weight;
    }

    /// The last factorisation must not serve again.
    fn invalidate(&mut self) {
        self.factored_weight = None;
    }

    /// A reused factorisation gave a poor direction: the next iteration factorises.
    fn distrust(&mut self) {
        self.contracting = false;
    }

    /// An iteration moved the residual norm from `before` to `after`, by a full step or not.
    fn observe(&mut self, full_step: bool, before: f64, after: f64) {
        self.contracting = full_step && after <= CHORD_CONTRACTION * before;
    }
}

/// The Levenberg–Marquardt parameter of [`NewtonSolver::solve_regularized`].
struct Levenberg {
    /// The weight μ (1/s²) of the mass matrix added to the Newton matrix.
    mu: f64,
    /// Its starting value.
    initial: f64,
}

impl Levenberg {
    fn new(network: &Network) -> Self {
        let masses = network.node_masses();
        let stiffest = network
            .springs()
            .iter()
            .map(|s| s.stiffness / (s.rest_length * masses[s.i].min(masses[s.j])))
            .fold(0.0, f64::max);
        let initial = 1e-3 * stiffest;
        Self {
            mu: initial,
            initial,
        }
    }

    /// More damping: the last step was too long or the matrix singular.
    fn stiffen(&mut self) {
        self.mu = if self.mu == 0.0 {
            1e-9 * self.initial
        } else {
            10.0 * self.mu
        };
    }

    /// Less damping after a full Newton step.
    fn relax(&mut self) {
        self.relax_by(10.0);
    }

    /// Damping divided by `factor`, and 0 once below `1e-12` of its start.
    fn relax_by(&mut self, factor: f64) {
        self.mu /= factor;
        if self.mu < 1e-12 * self.initial {
            self.mu = 0.0;
        }
    }
}

/// [`NewtonSolver::minimize`] moves each free DOF of its start by up to this fraction of
/// the shortest rest length, in a fixed pseudo-random pattern, to break a symmetry.
pub const SYMMETRY_NUDGE: f64 = 1e-6;

/// Moves the free DOFs of `x` by a fixed pseudo-random pattern (xorshift) of amplitude
/// [`SYMMETRY_NUDGE`] × the shortest rest length, shortened as the terms'
/// [`max_step`](PotentialTerm::max_step) ask (a node resting closer than the nudge to an
/// obstacle stays outside it); `scratch` holds the pattern (free DOFs).
fn nudge(phi: &IncrementalPotential<'_>, x: &mut [f64], scratch: &mut [f64]) {
    let network = phi.network;
    let shortest = network
        .springs()
        .iter()
        .map(|s| s.rest_length)
        .fold(f64::INFINITY, f64::min);
    if !shortest.is_finite() {
        return;
    }
    let amplitude = SYMMETRY_NUDGE * shortest;
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for shift in scratch.iter_mut() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let unit = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        *shift = 2.0 * amplitude * unit;
    }
    let length = phi.max_step(x, scratch);
    for (&dof, shift) in network.free_dofs().iter().zip(scratch.iter()) {
        x[dof] += length * shift;
    }
}

/// Whether the step `direction` (free DOFs) moves no coordinate of `x` (all DOFs) by
/// more than [`ROUNDING_ULPS`] ulps of its largest coordinate.
fn below_rounding(x: &[f64], direction: &[f64]) -> bool {
    let largest = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let step = direction.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    step <= ROUNDING_ULPS * f64::EPSILON * largest
}

/// How the line search accepted a step.
enum Accepted {
    /// `Φ` decreased enough (Armijo).
    Decrease,
    /// The change of `Φ` was within rounding and the residual, whose norm this is, fell.
    Residual(f64),
}

impl NewtonSolver {
    /// Computes the free residual at `x` into `self.residual` (and `∇E` into
    /// `self.gradient`); its 2-norm (N).
    fn residual_at(&mut self, phi: &IncrementalPotential<'_>, x: &[f64]) -> f64 {
        residual_into(
            phi,
            x,
            &mut self.parallel,
            &mut self.gradient,
            &mut self.residual,
        )
    }

    /// Solves `(∇²E(x) + weight·M) Δx = −r` into `self.direction`, `r` being
    /// `self.residual` — with the last factorisation instead when `reuse`.
    fn newton_direction(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &[f64],
        weight: f64,
        reuse: bool,
    ) -> Result<(), LinearSolveError> {
        if !(reuse && self.backend.factorizes()) {
            self.reuse.factored(None);
            self.pattern.fill(
                phi.network,
                x,
                weight,
                self.settings.hessian,
                &mut self.hessian_values,
            );
            for term in phi.terms {
                term.add_hessian(x, &self.pattern, &mut self.hessian_values);
            }
            self.backend.update(&self.pattern, &self.hessian_values)?;
            if self.backend.factorizes() {
                self.factorizations += 1;
                self.reuse.factored(Some(weight));
            }
        }
        self.backend.solve(
            &self.pattern,
            &self.hessian_values,
            &self.residual,
            &mut self.direction,
        )
    }

    /// Solves `(∇²E(x) + weight·M) Δx = −r` into `self.direction` with the exact spring
    /// Hessian, `r` being `self.residual`; an error where that matrix is not positive
    /// definite.
    fn exact_direction(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &[f64],
        weight: f64,
    ) -> Result<(), LinearSolveError> {
        self.reuse.factored(None);
        self.pattern.fill(
            phi.network,
            x,
            weight,
            HessianMode::Exact,
            &mut self.hessian_values,
        );
        for term in phi.terms {
            term.add_hessian(x, &self.pattern, &mut self.hessian_values);
        }
        self.backend.update(&self.pattern, &self.hessian_values)?;
        if self.backend.factorizes() {
            self.factorizations += 1;
        }
        self.backend.solve(
            &self.pattern,
            &self.hessian_values,
            &self.residual,
            &mut self.direction,
        )
    }

    /// Backtracks along `self.direction` from `x` — from the smallest
    /// [`PotentialTerm::max_step`], at most 1 — by halving until `Φ` decreases enough,
    /// and moves `x` there; says how, and whether the full step was taken. `None` if no
    /// step length down to `2^-MAX_BACKTRACKS` does.
    fn line_search(
        &mut self,
        phi: &IncrementalPotential<'_>,
        x: &mut [f64],
        residual_norm: f64,
    ) -> Option<(Accepted, bool)> {
        let free = phi.network.free_dofs();
        let slope: f64 = self
            .direction
            .iter()
            .zip(&self.residual)
            .map(|(d, r)| d * r)
            .sum();
        let (phi_now, phi_scale) = potential(phi, x);
        self.trial.copy_from_slice(x);
        let mut step = phi.max_step(x, &self.direction);
        for _ in 0..MAX_BACKTRACKS {
            for (&dof, d) in free.iter().zip(&self.direction) {
                self.trial[dof] = x[dof] + step * d;
            }
            let (phi_trial, _) = potential(phi, &self.trial);
            let mut accepted =
                (phi_trial <= phi_now + ARMIJO * step * slope).then_some(Accepted::Decrease);
            // Near the minimum the decrease of Φ is below its rounding error: judge the
            // step by the residual instead. (Overwriting the residual is harmless: from
            // here on only its norm is used, or it is recomputed.)
            if accepted.is_none() && (phi_trial - phi_now).abs() <= ROUNDOFF * phi_scale {
                let trial_norm = residual_into(
                    phi,
                    &self.trial,
                    &mut self.parallel,
                    &mut self.gradient,
                    &mut self.residual,
                );
                accepted = (trial_norm < residual_norm).then_some(Accepted::Residual(trial_norm));
            }
            if let Some(how) = accepted {
                x.copy_from_slice(&self.trial);
                return Some((how, step == 1.0));
            }
            step *= 0.5;
        }
        None
    }
}

/// The smallest free residual norm (N) that double precision resolves at `x`: each term
/// of `w m (x − x̃) + ∇E − f` is known to a few ulps of its size, and the inertia term
/// cannot change by less than `w m` times one ulp of `x`. At very small Δt
/// (`w = 1/(cΔt²)` large) this floor can exceed a requested tolerance, which then cannot
/// be met by any iterate; the solve accepts the floor instead of failing. `gradient`
/// holds `∇E(x)` (all DOFs).
fn rounding_floor(phi: &IncrementalPotential<'_>, x: &[f64], gradient: &[f64]) -> f64 {
    let network = phi.network;
    let masses = network.dof_masses();
    let sum_squared: f64 = network
        .free_dofs()
        .iter()
        .map(|&dof| {
            let size = phi.mass_weight * masses[dof] * x[dof].abs()
                + gradient[dof].abs()
                + phi.external_force(dof).abs();
            (ROUNDING_ULPS * f64::EPSILON * size).powi(2)
        })
        .sum();
    sum_squared.sqrt()
}

/// The smallest free residual norm (N) reachable at `x` when the spring forces dominate
/// (a static solve): besides the rounding of each spring force `k ε` summed at a node,
/// a coordinate can move by no less than one ulp, which changes the residual by the
/// springs' stiffness `k/l + |k ε|/L` times that ulp. On a 100 × 100 sheet hanging
/// under its weight that is about 1e-8 N, where its iterates stall near 1e-9 N.
/// `scratch` (all DOFs, dimension ≥ 2) is overwritten.
fn stiffness_floor(phi: &IncrementalPotential<'_>, x: &[f64], scratch: &mut [f64]) -> f64 {
    let network = phi.network;
    let dim = network.dim();
    let (force_sum, rest) = scratch.split_at_mut(network.node_count());
    let stiffness_sum = &mut rest[..network.node_count()];
    force_sum.fill(0.0);
    stiffness_sum.fill(0.0);
    for s in network.springs() {
        let length = (0..dim)
            .map(|a| (x[s.i * dim + a] - x[s.j * dim + a]).powi(2))
            .sum::<f64>()
            .sqrt();
        let force = (s.stiffness * (length / s.rest_length - 1.0)).abs();
        let stiffness = s.stiffness / s.rest_length + force / length;
        for node in [s.i, s.j] {
            force_sum[node] += force;
            stiffness_sum[node] += stiffness;
        }
    }
    let masses = network.dof_masses();
    let sum_squared: f64 = network
        .free_dofs()
        .iter()
        .map(|&dof| {
            let node = dof / dim;
            let size = force_sum[node]
                + stiffness_sum[node] * x[dof].abs()
                + phi.mass_weight * masses[dof] * x[dof].abs()
                + phi.external_force(dof).abs();
            (ROUNDING_ULPS * f64::EPSILON * size).powi(2)
        })
        .sum();
    sum_squared.sqrt()
}

/// Writes the free residual force `w M (x − x̃) + ∇E(x) + ∇(terms) − f_ext` (`f_ext`:
/// gravity and the loads) at `x` into `residual` (using `gradient`, all DOFs, for
/// `∇E + ∇(terms)`) and returns its 2-norm (N).
fn residual_into(
    phi: &IncrementalPotential<'_>,
    x: &[f64],
    parallel: &mut Option<assembly::ParallelGradient>,
    gradient: &mut [f64],
    residual: &mut [f64],
) -> f64 {
    let network = phi.network;
    assembly::elastic_gradient(parallel, network, x, gradient);
    for term in phi.terms {
        term.add_gradient(x, gradient);
    }
    let masses = network.dof_masses();
    let mut norm_squared = 0.0;
    // Two loops, so that the run with gravity alone does exactly what it did before loads.
    match phi.load {
        None => {
            for (r, &dof) in residual.iter_mut().zip(network.free_dofs()) {
                *r = phi.mass_weight * masses[dof] * (x[dof] - phi.predictor[dof]) + gradient[dof]
                    - network.external_force(dof);
                norm_squared += *r * *r;
            }
        }
        Some(load) => {
            for (r, &dof) in residual.iter_mut().zip(network.free_dofs()) {
                *r = phi.mass_weight * masses[dof] * (x[dof] - phi.predictor[dof]) + gradient[dof]
                    - (network.external_force(dof) + load[dof]);
                norm_squared += *r * *r;
            }
        }
    }
    norm_squared.sqrt()
}

/// `Φ(x)` and the sum of the magnitudes of its terms (J), the scale of its rounding error.
fn potential(phi: &IncrementalPotential<'_>, x: &[f64]) -> (f64, f64) {
    let network = phi.network;
    let masses = network.dof_masses();
    let mut inertia = 0.0;
    let mut work = 0.0;
    let mut work_magnitude = 0.0;
    for &dof in network.free_dofs() {
        let dx = x[dof] - phi.predictor[dof];
        inertia += masses[dof] * dx * dx;
        let w = phi.external_force(dof) * x[dof];
        work += w;
        work_magnitude += w.abs();
    }
    let inertia = 0.5 * phi.mass_weight * inertia;
    let elastic = assembly::elastic_energy(network, x);
    let (terms, terms_magnitude) = phi.terms.iter().fold((0.0, 0.0), |(sum, size), term| {
        let e = term.energy(x);
        (sum + e, size + e.abs())
    });
    (
        inertia + elastic + terms - work,
        inertia + elastic + terms_magnitude + work_magnitude,
    )
}
