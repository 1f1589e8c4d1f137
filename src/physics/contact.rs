//! Contact with rigid obstacles, free of penetration by construction: Incremental
//! Potential Contact (Li et al. 2020, "Incremental Potential Contact"; the course
//! "Physics-Based Simulation", Li, Lan, Jiang et al., chapters on the barrier, its
//! line-search filter and friction).
//!
//! Every free node `i` and obstacle `k` at signed distance `d = dₖ(xᵢ)` closer than `d̂`
//! add the barrier
//!
//! ```text
//! b(d) = −κ (d − d̂)² ln(d/d̂),            0 < d < d̂   (0 beyond d̂)
//! b′(d) = −κ [2 (d − d̂) ln(d/d̂) + (d − d̂)²/d]                 (≤ 0: it pushes out)
//! b″(d) = −κ [2 ln(d/d̂) + 4 (d − d̂)/d − (d − d̂)²/d²]          (≥ 0)
//! ```
//!
//! to the incremental potential. Its gradient is `b′ ∇d` and its Hessian
//! `b″ ∇d ∇dᵀ + b′ ∇²d`. A plane has `∇²d = 0`; a sphere's curvature term
//! `b′ (I − n nᵀ)/|x − c|` is negative semi-definite (`b′ ≤ 0`) and is clamped to zero,
//! so each node's block is `b″ n nᵀ`, positive semi-definite. The blocks are diagonal node
//! blocks, which the Hessian pattern already holds.
//!
//! The line search never leaves the feasible set: [`Contact::max_step`] is the largest
//! `α ≤ 1` with `d(x + α Δx) ≥ s d(x)` for every node and obstacle (`s = 0.1`), in closed
//! form for a plane and from a quadratic for a sphere. Since every Newton solve starts
//! from a feasible `xₙ`, no iterate ever has a node on or beyond a surface.
//!
//! Friction is IPC's lagged smoothed Coulomb potential. At the start of each step
//! ([`Contact::begin_step`]) every contact within `d̂` at `xₙ` fixes its normal force
//! `λ = −b′(d(xₙ))` and its tangent projector `T = I − n nᵀ` (with `n = ∇d(xₙ)`). Over the
//! step the node's tangential displacement is `u = T (x − xₙ)` and the friction term is
//!
//! ```text
//! D(x) = μ λ f₀(‖u‖),   f₀(y) = −y³/(3ε²) + y²/ε + ε/3  (y < ε),   f₀(y) = y  (y ≥ ε)
//! ```
//!
//! with `ε = ε_v Δt`: the Coulomb force `μ λ` once the node slides faster than `ε_v`, a
//! stiff spring (static friction, approximated) below. `∇D = μ λ f₁(y)/y · u` with
//! `f₁ = f₀′`, and its Hessian `μ λ [f₁/y · T − c u uᵀ]` (`c = 1/(ε² y)` below `ε`,
//! `1/y³` above) is positive semi-definite as it stands (its eigenvalues are
//! `μ λ (2/ε − 2y/ε²)`, `μ λ f₁/y` and 0 below `ε`; 0 and `μ λ/y` above). The lagging
//! makes `λ` and `T` one step late: see docs/contact.md for the error it makes.
//!
//! `κ` is chosen ([`Contact::default_stiffness`]) so that the barrier balances the largest
//! force a node carries (its weight and its `[[load]]`s) at `d̂/2`, and, when chosen so,
//! adapted between steps as IPC does ([`Contact::adapt`]): where a contact is closer than
//! [`ADAPTIVE_CLOSE_FRACTION`]` · d̂`, still closing and pressed into the obstacle by the
//! other forces at the start of a step, `κ` doubles, up to [`ADAPTIVE_MAX_FACTOR`] times
//! its initial value. `κ` only grows, so it
//! cannot switch back and forth; it is part of the run's state
//! ([`State::barrier_stiffness`]), and the barrier energy a raise adds at the fixed state
//! is booked as work ([`State::stiffening`]).

#![allow(clippy::needless_range_loop)] // small dense node blocks read best by index

use crate::integrate::State;
use crate::network::{Network, FIXED_DOF};
use crate::physics::assembly::HessianPattern;
use crate::physics::loads::LoadProfile;
use crate::solve::PotentialTerm;

/// The fraction of its distance a node may close in one line-search step (IPC's `s`).
pub const CCD_FRACTION: f64 = 0.1;

/// An adaptive `κ` doubles at the start of a step where a contact is closer than this
/// fraction of `d̂` and closing (IPC's "barrier having difficulty pushing apart" test,
/// Li et al. 2020, supplement: there `d < 10⁻⁹` of the bounding box, about `10⁻⁶ d̂`;
/// here a resting contact is to stay resolvable, so the threshold is higher).
pub const ADAPTIVE_CLOSE_FRACTION: f64 = 1e-2;

/// An adaptive `κ` stays at most this factor above its initial value (IPC caps it at
/// 100 times its smallest value; here the initial value already balances the known
/// forces, and the cap only bounds a runaway).
pub const ADAPTIVE_MAX_FACTOR: f64 = 1e4;

/// The default `d̂` as a fraction of the network's bounding-box diagonal.
pub const DEFAULT_DISTANCE_FRACTION: f64 = 1e-3;

/// The shape of an obstacle, in the network's dimension (2 or 3 coordinates).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// The half-space `n·(x − p) ≥ 0`, `n` unit length.
    Plane {
        /// A point on the plane (m).
        point: Vec<f64>,
        /// The unit normal, pointing to the side the network stays on.
        normal: Vec<f64>,
    },
    /// The outside of a sphere (a circle in 2D).
    Sphere {
        /// The centre (m).
        center: Vec<f64>,
        /// The radius (m), > 0.
        radius: f64,
    },
}

/// A rigid, fixed obstacle with its Coulomb friction coefficient.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Where it is.
    pub shape: Shape,
    /// Coulomb coefficient `μ ≥ 0`.
    pub friction: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

impl Obstacle {
    /// The signed distance of point `p` from the surface (m): positive on the side the
    /// network stays on.
    pub fn distance(&self, p: &[f64]) -> f64 {
        match &self.shape {
            Shape::Plane { point, normal } => p
                .iter()
                .zip(point)
                .zip(normal)
                .map(|((p, q), n)| (p - q) * n)
                .sum(),
            Shape::Sphere { center, radius } => sphere_distance(p, center, *radius),
        }
    }

    /// `∇d` at `p`: the unit outward normal (written into `n`).
    pub fn normal_at(&self, p: &[f64], n: &mut [f64]) {
        match &self.shape {
            Shape::Plane { normal, .. } => n.copy_from_slice(normal),
            Shape::Sphere { center, .. } => {
                for ((n, p), c) in n.iter_mut().zip(p).zip(center) {
                    *n = p - c;
                }
                let length = dot(n, n).sqrt();
                n.iter_mut().for_each(|n| *n /= length);
            }
        }
    }

    /// Whether the straight segment `p → q`, both outside, passes through the obstacle.
    /// A plane cannot be crossed so (a segment between two points on its side stays on
    /// its side); a sphere's is the quadratic `|p − c + α(q − p)|² < r²` for some
    /// `α ∈ (0, 1)`: the segment's closest point to the centre is inside.
    pub fn segment_crosses(&self, p: &[f64], q: &[f64]) -> bool {
        match &self.shape {
            Shape::Plane { .. } => false,
            Shape::Sphere { center, .. } => {
                let mut yd = 0.0;
                let mut dd = 0.0;
                for ((p, q), c) in p.iter().zip(q).zip(center) {
                    let d = q - p;
                    yd += (p - c) * d;
                    dd += d * d;
                }
                if dd == 0.0 || yd >= 0.0 || -yd >= dd {
                    // Closest point at an end, which is outside.
                    return false;
                }
                let alpha = -yd / dd;
                let mut closest = [0.0; 3];
                for ((x, p), q) in closest.iter_mut().zip(p).zip(q) {
                    *x = p + alpha * (q - p);
                }
                self.distance(&closest[..p.len()]) < 0.0
            }
        }
    }

    /// The largest `α ∈ (0, 1]` with `d(p + α dp) ≥ s·d(p)` for all smaller `α` too, from a
    /// `p` with `d(p) > 0`.
    pub fn max_step(&self, p: &[f64], dp: &[f64], s: f64) -> f64 {
        let d0 = self.distance(p);
        match &self.shape {
            Shape::Plane { normal, .. } => {
                let approach = -dot(normal, dp);
                if approach <= 0.0 {
                    1.0
                } else {
                    ((1.0 - s) * d0 / approach).min(1.0)
                }
            }
            Shape::Sphere { center, radius } => {
                // |y + α dp|² = R², R = r + s d₀, with |y| > R: the smaller root.
                let mut yd = 0.0;
                let mut dd = 0.0;
                for ((p, c), d) in p.iter().zip(center).zip(dp) {
                    let y = p - c;
                    yd += y * d;
                    dd += d * d;
                }
                // |y|² − R² with |y| = r + d₀, free of cancellation: the plain difference
                // of squares loses d₀ entirely on a large ball (r = 1e8, d₀ = 1e-8).
                let gap = d0 * (2.0 * (1.0 - s) * radius + (1.0 - s * s) * d0);
                let discriminant = yd * yd - dd * gap;
                if yd >= 0.0 || discriminant < 0.0 || gap <= 0.0 {
                    return 1.0;
                }
                // The smaller root (|y|² − R²)/(−y·dp + √D), free of cancellation.
                (gap / (-yd + discriminant.sqrt())).min(1.0)
            }
        }
    }
}

/// `(s, e)` with `s = fl(a + b)` and `a + b = s + e` exactly (Knuth's TwoSum).
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let v = s - a;
    (s, (a - (s - v)) + (b - v))
}

/// The rounding error of `a²`: `a² − fl(a²)` exactly (Dekker's product, with
/// Veltkamp's split; no fused multiply-add, which is a slow library call on baseline
/// x86-64). `|a|` up to 1e150.
fn square_error(a: f64, square: f64) -> f64 {
    let c = 134_217_729.0 * a; // 2²⁷ + 1
    let high = c - (c - a);
    let low = a - high;
    ((high * high - square) + 2.0 * high * low) + low * low
}

/// `|p − c| − r` to 1e-12 of itself, even where `r` is large beside the distance (a ball
/// of radius 1e4 m as ground). Within `1e-3 (r + |d|)` of the surface it is
/// `(|y|² − r²)/(|y| + r)` with `y = p − c` kept exact as two doubles and the squares'
/// and the difference's rounding errors kept too (TwoSum, Dekker's product): accurate to
/// the rounding of the result. There the plain `√|y|² − r` loses the rounding of `y`
/// (1.8e-12 m at 1e4 m), which the barrier's stiffness near a contact turns into a
/// residual force Newton cannot get below (hostile report §9).
fn sphere_distance(p: &[f64], center: &[f64], radius: f64) -> f64 {
    let r2: f64 = p.iter().zip(center).map(|(p, c)| (p - c) * (p - c)).sum();
    let plain = r2.sqrt() - radius;
    // Its error, a few ulp of |y| ≈ r + |d|, is below 1e-12 of |d| here: most nodes,
    // away from the surface, need no more.
    if plain.abs() * 1e3 >= radius + plain.abs() {
        return plain;
    }
    let (mut sum, mut low) = (0.0, 0.0);
    for (p, c) in p.iter().zip(center) {
        let (y, y_low) = two_sum(*p, -c);
        let y2 = y * y;
        let (s, e) = two_sum(sum, y2);
        sum = s;
        low += e + square_error(y, y2) + 2.0 * y * y_low + y_low * y_low;
    }
    let r2 = radius * radius;
    let (s, e) = two_sum(sum, -r2);
    let difference = s + (low + e - square_error(radius, r2));
    difference / (sum.sqrt() + radius)
}

/// `b(d)`, `b′(d)`, `b″(d)` of the barrier with stiffness `kappa` and reach `dhat`;
/// zero at and beyond `dhat`.
pub fn barrier(d: f64, dhat: f64, kappa: f64) -> (f64, f64, f64) {
    if d >= dhat {
        return (0.0, 0.0, 0.0);
    }
    let gap = d - dhat;
    let log = (d / dhat).ln();
    (
        -kappa * gap * gap * log,
        -kappa * (2.0 * gap * log + gap * gap / d),
        -kappa * (2.0 * log + 4.0 * gap / d - gap * gap / (d * d)),
    )
}

/// The distance `d ∈ (0, d̂)` where the barrier pushes with `force` (N, > 0):
/// `−b′(d) = force`, by bisection (`−b′` falls from ∞ at 0 to 0 at `d̂`). A node of
/// weight `force` rests there.
pub fn resting_distance(force: f64, dhat: f64, kappa: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, dhat);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if -barrier(mid, dhat, kappa).1 > force {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The largest magnitude (N) of a load's force per node over the run: a steady force, a
/// ramp's full force, a table's largest row (linear between rows, so its magnitude is
/// largest at one).
fn largest_load(profile: &LoadProfile, dim: usize) -> f64 {
    let norm = |f: &dyn Fn(usize) -> f64| (0..dim).map(|a| f(a).powi(2)).sum::<f64>().sqrt();
    match profile {
        LoadProfile::Steady(force) | LoadProfile::Ramp { force, .. } => norm(&|a| force[a]),
        LoadProfile::Table(table) => table
            .times()
            .iter()
            .map(|&t| norm(&|a| table.value(t, a)))
            .fold(0.0, f64::max),
    }
}

/// IPC's smoothed friction magnitude `f₀(y)` and `f₁(y)/y` (with `f₁ = f₀′`), `ε > 0`.
pub fn friction_profile(y: f64, epsilon: f64) -> (f64, f64) {
    if y >= epsilon {
        (y, 1.0 / y)
    } else {
        (
            -y * y * y / (3.0 * epsilon * epsilon) + y * y / epsilon + epsilon / 3.0,
            -y / (epsilon * epsilon) + 2.0 / epsilon,
        )
    }
}

/// The `[contact]` settings, resolved for a network.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ContactParameters {
    /// `d̂` (m): the barrier acts closer than this.
    pub distance: f64,
    /// `κ` (J/m²): the barrier's scale.
    pub stiffness: f64,
    /// `ε_v` (m/s): below this sliding speed friction is smoothed.
    pub friction_velocity: f64,
}

/// One contact's lagged friction data, fixed at the start of a step.
#[derive(Copy, Clone, Debug)]
struct Lagged {
    node: usize,
    obstacle: usize,
    /// `μ λ` (N).
    force: f64,
    /// `n = ∇d(xₙ)` (only the first `dim` entries).
    normal: [f64; 3],
    /// `xₙ` of the node.
    start: [f64; 3],
}

/// Per-obstacle totals at a state: active contacts, normal force, friction force.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct ObstacleLoad {
    /// Nodes within `d̂`.
    pub active: usize,
    /// Total normal force `Σ −b′(d)` (N).
    pub normal_force: f64,
    /// Total magnitude of the friction forces (N).
    pub friction_force: f64,
}

/// The contact terms of `Φ` for one network: barrier against every obstacle and (when
/// friction is on and the step is lagged) smoothed Coulomb friction.
#[derive(Clone, Debug)]
pub struct Contact {
    dim: usize,
    obstacles: Vec<Obstacle>,
    parameters: ContactParameters,
    /// Nodes with at least one free DOF.
    nodes: Vec<usize>,
    /// Free index of each DOF ([`FIXED_DOF`] where fixed).
    free_index: Vec<u32>,
    /// Friction contacts of the current step (empty when friction is off).
    lagged: Vec<Lagged>,
    /// `ε_v Δt` of the current step (m).
    epsilon: f64,
    friction_on: bool,
    /// The factor on the friction term in `Φ` (1; Newmark's `1/γ`, [`set_friction_weight`](Self::set_friction_weight)).
    friction_weight: f64,
    /// `κ` of the current step (J/m²): `parameters.stiffness` until [`adapt`](Self::adapt)
    /// sets it from a state.
    kappa: f64,
    /// Whether `κ` adapts ([`adapt`](Self::adapt)).
    adaptive: bool,
}

impl Contact {
    /// The first (node, obstacle) whose straight path from `start` to `end` (all
    /// positions) crosses the obstacle ([`Obstacle::segment_crosses`]), if any: each
    /// iterate of a step can be outside every obstacle while the step as a whole passes
    /// through a circle or sphere.
    pub fn crossing(&self, start: &[f64], end: &[f64]) -> Option<(usize, usize)> {
        let dim = self.dim;
        for &node in &self.nodes {
            let (p, q) = (
                &start[node * dim..node * dim + dim],
                &end[node * dim..node * dim + dim],
            );
            for (k, o) in self.obstacles.iter().enumerate() {
                if o.segment_crosses(p, q) {
                    return Some((node, k));
                }
            }
        }
        None
    }

    /// The first node moved by a `[[motion]]` (`moving`: `(dof, motion)` pairs) that its
    /// prescribed positions `target` (all DOFs; the moving ones read) put on or beyond an
    /// obstacle, or whose straight path from `start` crosses one; its other DOFs stay at
    /// `start`. Returns `(node, motion, obstacle)`.
    pub fn prescribed_crossing(
        &self,
        moving: &[(usize, usize)],
        start: &[f64],
        target: &[f64],
    ) -> Option<(usize, usize, usize)> {
        self.prescribed_crossing_where(moving, start, target, |_, dofs, _| Some(dofs[0].1))
    }

    /// [`prescribed_crossing`](Self::prescribed_crossing), counting only the crossings for
    /// which `pick(node, its moving (dof, motion) pairs, obstacle)` names a motion (the
    /// one returned).
    pub fn prescribed_crossing_where(
        &self,
        moving: &[(usize, usize)],
        start: &[f64],
        target: &[f64],
        pick: impl Fn(usize, &[(usize, usize)], usize) -> Option<usize>,
    ) -> Option<(usize, usize, usize)> {
        let dim = self.dim;
        let mut node_at = [0.0; 3];
        let mut i = 0;
        while i < moving.len() {
            let first = i;
            let node = moving[i].0 / dim;
            let p = &start[node * dim..node * dim + dim];
            node_at[..dim].copy_from_slice(p);
            while i < moving.len() && moving[i].0 / dim == node {
                let d = moving[i].0;
                node_at[d % dim] = target[d];
                i += 1;
            }
            let q = &node_at[..dim];
            for (k, o) in self.obstacles.iter().enumerate() {
                if o.distance(p) > 0.0 && (o.distance(q) <= 0.0 || o.segment_crosses(p, q)) {
                    if let Some(motion) = pick(node, &moving[first..i], k) {
                        return Some((node, motion, k));
                    }
                }
            }
        }
        None
    }

    /// The contact terms of `network` against `obstacles`.
    pub fn new(network: &Network, obstacles: Vec<Obstacle>, parameters: ContactParameters) -> Self {
        let dim = network.dim();
        let free_index = network.free_index().to_vec();
        let nodes = (0..network.node_count())
            .filter(|&n| (0..dim).any(|a| free_index[n * dim + a] != FIXED_DOF))
            .collect();
        let friction_on = obstacles.iter().any(|o| o.friction > 0.0);
        Self {
            dim,
            obstacles,
            parameters,
            nodes,
            free_index,
            lagged: Vec::new(),
            epsilon: 0.0,
            friction_on,
            friction_weight: 1.0,
            kappa: parameters.stiffness,
            adaptive: false,
        }
    }

    /// Lets `κ` adapt between steps ([`adapt`](Self::adapt)), from `parameters.stiffness`.
    pub fn with_adaptive_stiffness(mut self) -> Self {
        self.adaptive = true;
        self
    }

    /// Whether `κ` adapts.
    pub fn adapts(&self) -> bool {
        self.adaptive
    }

    /// `κ` of the current step (J/m²).
    pub fn stiffness(&self) -> f64 {
        self.kappa
    }

    /// The largest `κ` adaptation reaches (J/m²): [`ADAPTIVE_MAX_FACTOR`] times the initial.
    pub fn max_stiffness(&self) -> f64 {
        ADAPTIVE_MAX_FACTOR * self.parameters.stiffness
    }

    /// `κ` at `state` (J/m²): its adapted value, or the initial one where it has none
    /// (fixed `κ`, or before the first step).
    pub fn stiffness_at(&self, state: &State) -> f64 {
        if state.barrier_stiffness > 0.0 {
            state.barrier_stiffness
        } else {
            self.parameters.stiffness
        }
    }

    /// Whether an adaptive `κ` may be raised at `state` ([`adapt`](Self::adapt)): some node
    /// is closer to an obstacle than [`ADAPTIVE_CLOSE_FRACTION`]` · d̂` and approaching it
    /// (`∇d · v < 0`), and `κ` is below its cap. Only then does `adapt` need the forces.
    pub fn may_raise(&self, state: &State) -> bool {
        self.adaptive
            && self.stiffness_at(state) < self.max_stiffness()
            && self.closing(state, None, 0.0)
    }

    /// Sets `κ` for the step that starts at `state`; call before
    /// [`begin_step`](Self::begin_step). A fixed `κ` stays. An adaptive `κ` is taken from
    /// the state, and doubled (to at most [`max_stiffness`](Self::max_stiffness)) where a
    /// node closer to an obstacle than [`ADAPTIVE_CLOSE_FRACTION`]` · d̂` is approaching it
    /// and is *pressed* into it: the other forces on it, `force` (N, all DOFs: springs,
    /// gravity, loads at the state), push it towards the surface with at least half the
    /// barrier's force. That is a contact the barrier holds too close (a resting or
    /// pressed node, IPC's "barrier having difficulty pushing apart"), not an impact the
    /// barrier is stopping: a raise there would throw the node back with the extra barrier
    /// energy. The doubled value goes into [`State::barrier_stiffness`], and the barrier
    /// energy it adds at the unchanged positions into [`State::stiffening`]. Without
    /// `force` nothing is raised. Returns whether `κ` differs from the previous step's
    /// (the barrier's force at the state changed).
    pub fn adapt(&mut self, state: &mut State, force: Option<&[f64]>) -> bool {
        if !self.adaptive {
            return false;
        }
        let kappa = self.stiffness_at(state);
        let raised = match force {
            Some(force) if self.closing(state, Some(force), kappa) => {
                (2.0 * kappa).min(self.max_stiffness())
            }
            _ => kappa,
        };
        if raised != kappa {
            state.stiffening += self.barrier_energy_with(&state.positions, raised)
                - self.barrier_energy_with(&state.positions, kappa);
            state.barrier_stiffness = raised;
        }
        let changed = self.kappa != raised;
        self.kappa = raised;
        changed
    }

    /// Whether a node closer to an obstacle than [`ADAPTIVE_CLOSE_FRACTION`]` · d̂` at
    /// `state` moves towards it, and (with `force`) is pressed into it with at least half
    /// the barrier's force at stiffness `kappa`.
    fn closing(&self, state: &State, force: Option<&[f64]>, kappa: f64) -> bool {
        let dim = self.dim;
        let (x, v) = (&state.positions, &state.velocities);
        let dhat = self.parameters.distance;
        let close = ADAPTIVE_CLOSE_FRACTION * dhat;
        let mut n = [0.0; 3];
        for &node in &self.nodes {
            let at = node * dim..node * dim + dim;
            let p = &x[at.clone()];
            for o in &self.obstacles {
                let d = o.distance(p);
                if d >= close {
                    continue;
                }
                o.normal_at(p, &mut n[..dim]);
                if dot(&n[..dim], &v[at.clone()]) >= 0.0 {
                    continue;
                }
                let Some(force) = force else {
                    return true;
                };
                let push = -dot(&n[..dim], &force[at.clone()]);
                if push >= 0.5 * -barrier(d, dhat, kappa).1 {
                    return true;
                }
            }
        }
        false
    }

    /// Scales the friction term of `Φ` by `weight` (> 0). Newmark-β weighs the forces at
    /// the end of a step by γ; with `weight = 1/γ` the step's friction impulse is whole,
    /// `Δt` times the friction force, as in implicit Euler ([`crate::integrate::Newmark`]).
    /// [`friction_work`](Self::friction_work) is the unweighted force's work.
    pub fn set_friction_weight(&mut self, weight: f64) {
        self.friction_weight = weight;
    }

    /// Whether the current step has friction contacts (lagged at its start).
    pub fn has_lagged_friction(&self) -> bool {
        !self.lagged.is_empty()
    }

    /// The obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The resolved parameters.
    pub fn parameters(&self) -> ContactParameters {
        self.parameters
    }

    /// Turns friction off (a static solve), or back on where some obstacle has `μ > 0`.
    pub fn set_friction(&mut self, on: bool) {
        self.friction_on = on && self.obstacles.iter().any(|o| o.friction > 0.0);
        self.lagged.clear();
    }

    /// The default `κ`: the barrier's force at `d̂/2` (`≈ 1.19 κ d̂`) equals the largest
    /// force one node carries, its weight plus the largest magnitude of each of its
    /// `[[load]]`s over the run (a steady force, a ramp's full force, a table's largest
    /// row), so a node resting on the ground under it sits about `d̂/2` from the surface;
    /// for a network with neither weight nor loads the largest spring force scale `k·l`.
    pub fn default_stiffness(network: &Network, distance: f64) -> f64 {
        let dim = network.dim();
        let mut per_node: Vec<f64> = (0..network.node_count())
            .map(|n| {
                (0..dim)
                    .map(|a| network.external_force(n * dim + a).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        for load in network.loading().loads() {
            let largest = largest_load(&load.profile, dim);
            for &n in &load.nodes {
                per_node[n] += largest;
            }
        }
        let mut force = per_node.iter().copied().fold(0.0, f64::max);
        if force == 0.0 {
            force = network
                .springs()
                .iter()
                .map(|s| s.stiffness * s.rest_length)
                .fold(0.0, f64::max);
        }
        if force == 0.0 {
            force = 1.0;
        }
        let (_, slope, _) = barrier(0.5, 1.0, 1.0);
        force / (-slope * distance)
    }

    /// Fixes the lagged friction data (normal forces, tangent bases) at `start` for a
    /// step of `dt` (s). Call before each step's solve.
    pub fn begin_step(&mut self, start: &[f64], dt: f64) {
        self.lagged.clear();
        self.epsilon = self.parameters.friction_velocity * dt;
        if !self.friction_on || self.epsilon <= 0.0 {
            return;
        }
        let dim = self.dim;
        let p = self.parameters;
        for &node in &self.nodes {
            let x = &start[node * dim..node * dim + dim];
            for (k, obstacle) in self.obstacles.iter().enumerate() {
                if obstacle.friction == 0.0 {
                    continue;
                }
                let d = obstacle.distance(x);
                let (_, slope, _) = barrier(d, p.distance, self.kappa);
                if slope == 0.0 {
                    continue;
                }
                let mut normal = [0.0; 3];
                obstacle.normal_at(x, &mut normal[..dim]);
                let mut at = [0.0; 3];
                at[..dim].copy_from_slice(x);
                self.lagged.push(Lagged {
                    node,
                    obstacle: k,
                    force: obstacle.friction * -slope,
                    normal,
                    start: at,
                });
            }
        }
    }

    /// The barrier energy at `x` (J), with the current step's `κ`.
    pub fn barrier_energy(&self, x: &[f64]) -> f64 {
        self.barrier_energy_with(x, self.kappa)
    }

    /// The barrier energy at `state` (J), with its `κ` ([`stiffness_at`](Self::stiffness_at)).
    pub fn state_barrier_energy(&self, state: &State) -> f64 {
        self.barrier_energy_with(&state.positions, self.stiffness_at(state))
    }

    /// The barrier energy at `x` (J) with stiffness `kappa`.
    fn barrier_energy_with(&self, x: &[f64], kappa: f64) -> f64 {
        let mut sum = 0.0;
        self.for_each_contact(x, |_, _, d, _| {
            sum += barrier(d, self.parameters.distance, kappa).0;
        });
        sum
    }

    /// The lagged friction potential `Σ μ λ f₀(‖u‖)` at `x` (J).
    pub fn friction_energy(&self, x: &[f64]) -> f64 {
        let mut sum = 0.0;
        for c in &self.lagged {
            let (y, _) = self.tangential(c, x);
            sum += c.force * friction_profile(y, self.epsilon).0;
        }
        sum
    }

    /// The work friction takes out over the step from the lagged start to `x` (J, ≥ 0):
    /// `Σ μ λ f₁(‖u‖) ‖u‖`, the friction force dotted with the displacement.
    pub fn friction_work(&self, x: &[f64]) -> f64 {
        self.lagged
            .iter()
            .map(|c| {
                let (y, _) = self.tangential(c, x);
                c.force * friction_profile(y, self.epsilon).1 * y * y
            })
            .sum()
    }

    /// Per obstacle at `x`: active contacts, normal force and (with the current step's
    /// lagged data) friction force.
    pub fn loads(&self, x: &[f64]) -> Vec<ObstacleLoad> {
        let mut loads = vec![ObstacleLoad::default(); self.obstacles.len()];
        self.for_each_contact(x, |_, k, d, _| {
            let (_, slope, _) = barrier(d, self.parameters.distance, self.kappa);
            loads[k].active += 1;
            loads[k].normal_force -= slope;
        });
        for c in &self.lagged {
            let (y, _) = self.tangential(c, x);
            loads[c.obstacle].friction_force += c.force * friction_profile(y, self.epsilon).1 * y;
        }
        loads
    }

    /// Per obstacle at `state`, for output: active contacts, normal force `Σ −b′(d)`
    /// (with the state's `κ`), and the friction force `Σ μ N f₁(Δt ‖T v‖)` the smoothed
    /// law gives the tangential velocity `T v` over a step of `dt` (what the lagged step
    /// applied, up to the one-step lag of `N` and `T`).
    pub fn state_loads(&self, state: &State, dt: f64) -> Vec<ObstacleLoad> {
        let (x, v) = (&state.positions[..], &state.velocities[..]);
        let kappa = self.stiffness_at(state);
        let dim = self.dim;
        let epsilon = self.parameters.friction_velocity * dt;
        let mut loads = vec![ObstacleLoad::default(); self.obstacles.len()];
        let mut n = [0.0; 3];
        self.for_each_contact(x, |node, k, d, p| {
            let (_, slope, _) = barrier(d, self.parameters.distance, kappa);
            loads[k].active += 1;
            loads[k].normal_force -= slope;
            let mu = self.obstacles[k].friction;
            if mu > 0.0 && epsilon > 0.0 {
                self.obstacles[k].normal_at(p, &mut n[..dim]);
                let velocity = &v[node * dim..node * dim + dim];
                let along = dot(velocity, &n[..dim]);
                let tangential: f64 = (0..dim)
                    .map(|a| (velocity[a] - along * n[a]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let y = dt * tangential;
                loads[k].friction_force += mu * -slope * friction_profile(y, epsilon).1 * y;
            }
        });
        loads
    }

    /// The smallest signed distance of any contact node from any obstacle at `x`, with
    /// the node and the obstacle; `None` without nodes or obstacles.
    pub fn nearest(&self, x: &[f64]) -> Option<(usize, usize, f64)> {
        let dim = self.dim;
        let mut best: Option<(usize, usize, f64)> = None;
        for &node in &self.nodes {
            let p = &x[node * dim..node * dim + dim];
            for (k, o) in self.obstacles.iter().enumerate() {
                let d = o.distance(p);
                if best.is_none_or(|(_, _, b)| d < b) {
                    best = Some((node, k, d));
                }
            }
        }
        best
    }

    /// The nearest contact node to obstacle `k` at `x`: `(node, distance)`.
    pub fn nearest_to(&self, k: usize, x: &[f64]) -> Option<(usize, f64)> {
        let dim = self.dim;
        self.nodes
            .iter()
            .map(|&n| (n, self.obstacles[k].distance(&x[n * dim..n * dim + dim])))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Calls `f(node, obstacle, d, x_node)` for every node and obstacle closer than `d̂`.
    fn for_each_contact(&self, x: &[f64], mut f: impl FnMut(usize, usize, f64, &[f64])) {
        let dim = self.dim;
        let dhat = self.parameters.distance;
        for &node in &self.nodes {
            let p = &x[node * dim..node * dim + dim];
            for (k, o) in self.obstacles.iter().enumerate() {
                let d = o.distance(p);
                if d < dhat {
                    f(node, k, d, p);
                }
            }
        }
    }

    /// `(‖u‖, u)` of a lagged contact at `x`, `u = T (x − xₙ)`.
    fn tangential(&self, c: &Lagged, x: &[f64]) -> (f64, [f64; 3]) {
        let dim = self.dim;
        let mut u = [0.0; 3];
        for a in 0..dim {
            u[a] = x[c.node * dim + a] - c.start[a];
        }
        let along = dot(&u[..dim], &c.normal[..dim]);
        for a in 0..dim {
            u[a] -= along * c.normal[a];
        }
        (dot(&u[..dim], &u[..dim]).sqrt(), u)
    }

    /// Adds `h` (a `dim × dim` block, symmetric) into node `node`'s diagonal block.
    fn add_block(
        &self,
        node: usize,
        h: &[[f64; 3]; 3],
        pattern: &HessianPattern,
        values: &mut [f64],
    ) {
        let dim = self.dim;
        for a in 0..dim {
            let row = self.free_index[node * dim + a];
            if row == FIXED_DOF {
                continue;
            }
            for b in 0..=a {
                let col = self.free_index[node * dim + b];
                if col == FIXED_DOF {
                    continue;
                }
                // A node with no spring has only its diagonal in the pattern: its
                // off-diagonal entries are dropped, which keeps the block PSD.
                if let Some(slot) = pattern.slot(row as usize, col as usize) {
                    values[slot] += h[a][b];
                }
            }
        }
    }
}

impl Contact {
    /// Adds the barrier's gradient `Σ b′(d) ∇d` at `x` (no friction) to `gradient`.
    pub fn add_barrier_gradient(&self, x: &[f64], gradient: &mut [f64]) {
        let dim = self.dim;
        let (dhat, kappa) = (self.parameters.distance, self.kappa);
        let mut n = [0.0; 3];
        self.for_each_contact(x, |node, k, d, at| {
            let (_, slope, _) = barrier(d, dhat, kappa);
            self.obstacles[k].normal_at(at, &mut n[..dim]);
            for a in 0..dim {
                gradient[node * dim + a] += slope * n[a];
            }
        });
    }
}

impl PotentialTerm for Contact {
    fn energy(&self, x: &[f64]) -> f64 {
        self.barrier_energy(x) + self.friction_weight * self.friction_energy(x)
    }

    fn add_gradient(&self, x: &[f64], gradient: &mut [f64]) {
        self.add_barrier_gradient(x, gradient);
        let dim = self.dim;
        for c in &self.lagged {
            let (y, u) = self.tangential(c, x);
            let scale = self.friction_weight * c.force * friction_profile(y, self.epsilon).1;
            for a in 0..dim {
                gradient[c.node * dim + a] += scale * u[a];
            }
        }
    }

    fn add_hessian(&self, x: &[f64], pattern: &HessianPattern, values: &mut [f64]) {
        let dim = self.dim;
        let (dhat, kappa) = (self.parameters.distance, self.kappa);
        let mut n = [0.0; 3];
        self.for_each_contact(x, |node, k, d, at| {
            let (_, _, curvature) = barrier(d, dhat, kappa);
            self.obstacles[k].normal_at(at, &mut n[..dim]);
            let mut h = [[0.0; 3]; 3];
            for a in 0..dim {
                for b in 0..dim {
                    h[a][b] = curvature * n[a] * n[b];
                }
            }
            self.add_block(node, &h, pattern, values);
        });
        for c in &self.lagged {
            let (y, u) = self.tangential(c, x);
            let (_, f1_over_y) = friction_profile(y, self.epsilon);
            let along = if y >= self.epsilon {
                1.0 / (y * y * y)
            } else if y > 0.0 {
                1.0 / (self.epsilon * self.epsilon * y)
            } else {
                0.0
            };
            let force = self.friction_weight * c.force;
            let mut h = [[0.0; 3]; 3];
            for a in 0..dim {
                for b in 0..dim {
                    let projector = f64::from(u8::from(a == b)) - c.normal[a] * c.normal[b];
                    h[a][b] = force * (f1_over_y * projector - along * u[a] * u[b]);
                }
            }
            self.add_block(c.node, &h, pattern, values);
        }
    }

    fn max_step(&self, x: &[f64], direction: &[f64]) -> f64 {
        let dim = self.dim;
        let mut step: f64 = 1.0;
        let mut dp = [0.0; 3];
        for &node in &self.nodes {
            for (a, d) in dp.iter_mut().enumerate().take(dim) {
                let f = self.free_index[node * dim + a];
                *d = if f == FIXED_DOF {
                    0.0
                } else {
                    direction[f as usize]
                };
            }
            let at = &x[node * dim..node * dim + dim];
            for o in &self.obstacles {
                step = step.min(o.max_step(at, &dp[..dim], CCD_FRACTION));
            }
        }
        step
    }
}
