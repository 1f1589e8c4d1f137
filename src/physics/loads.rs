//! Nodal loads and prescribed motion: the external force and the prescribed DOFs of a
//! step, the reaction forces at the supports and the work both do.
//!
//! A [`NodalLoad`] adds the force `f(t)` (N) to each of its nodes, on top of gravity:
//! constant, ramped linearly from 0 over `ramp` seconds, or read from a table of rows
//! `t, fx, fy(, fz)`, linear between rows and held before the first and after the last.
//!
//! A [`Motion`] prescribes some DOFs of its nodes: held at their initial position, moved
//! at a constant velocity (`x(t) = x₀ + v t`), or displaced by a table of rows
//! `t, dx, dy(, dz)` (`x(t) = x₀ + d(t)`, linear between rows, held outside them).
//! Prescribed DOFs leave the unknowns; their values at the end of a step enter the
//! residual of the free DOFs through the springs.
//!
//! The reaction at a prescribed DOF is the force the support exerts on the network,
//!
//! ```text
//! R = M a + ∇E(x) − f_ext(t)        (N; f_ext = m g + loads)
//! ```
//!
//! with `a` the acceleration of the prescribed motion: 0 for a held or constant-velocity
//! DOF and on each segment of a table (a table's kinks are impulses, which no force
//! value holds). So here `R = ∇E(x) − f_ext(t)`, computed from the springs at the support
//! alone.
//!
//! Work, per step from `(t₀, x₀)` to `(t₁, x₁)`, by the trapezoidal rule:
//! `external = Σ ½ (f(t₀) + f(t₁))·(x₁ − x₀)` over the loaded DOFs and
//! `supports = Σ ½ (R₀ + R₁)·(x₁ − x₀)` over the moving prescribed DOFs, so that
//! `kinetic + elastic + gravity + dissipated − external − supports` stays at its start.

use super::spring;
use crate::network::Network;

/// Deserializes a list of 0-based node indices (`[[load]]`/`[[motion]]` `nodes`): a
/// negative or fractional entry is refused with what an index is, not serde's
/// "expected usize".
pub fn node_indices<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<usize>, D::Error> {
    d.deserialize_seq(Indices("node index", "0-based, in nodes-file order"))
}

/// [`node_indices`] for a list that may be absent (`[output] nodes`, `plot_nodes`; a JSON
/// `null` from Python is absent too).
pub fn optional_node_indices<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<usize>>, D::Error> {
    #[derive(serde::Deserialize)]
    struct Nodes(#[serde(deserialize_with = "node_indices")] Vec<usize>);
    let nodes: Option<Nodes> = serde::Deserialize::deserialize(d)?;
    Ok(nodes.map(|Nodes(nodes)| nodes))
}

/// [`node_indices`] for spring indices (`[[actuator]]` `springs`).
pub fn spring_indices<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<usize>, D::Error> {
    d.deserialize_seq(Indices("spring index", "0-based, in springs-file order"))
}

/// A list of indices: what one is called, and how they count.
#[derive(Clone, Copy)]
struct Indices(&'static str, &'static str);

impl<'de> serde::de::Visitor<'de> for Indices {
    type Value = Vec<usize>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a list of {}es (whole numbers ≥ 0, {})", self.0, self.1)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<usize>, A::Error> {
        let mut indices = Vec::new();
        while let Some(index) = seq.next_element_seed(self)? {
            indices.push(index);
        }
        Ok(indices)
    }
}

impl<'de> serde::de::DeserializeSeed<'de> for Indices {
    type Value = usize;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<usize, D::Error> {
        d.deserialize_any(Index(self))
    }
}

/// One entry of an [`Indices`] list.
struct Index(Indices);

impl Index {
    fn refuse<E: serde::de::Error>(&self, value: impl std::fmt::Display) -> E {
        let Indices(what, counted) = self.0;
        E::custom(format!(
            "{value} is not a {what}: give a {what} ≥ 0 (a whole number, {counted})"
        ))
    }
}

impl serde::de::Visitor<'_> for Index {
    type Value = usize;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "a {} ≥ 0 ({})", self.0 .0, self.0 .1)
    }
    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<usize, E> {
        usize::try_from(v).map_err(|_| self.refuse(v))
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<usize, E> {
        usize::try_from(v).map_err(|_| self.refuse(v))
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<usize, E> {
        Err(self.refuse(v))
    }
    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<usize, E> {
        Err(self.refuse(format!("{v:?}")))
    }
}

/// Rows `t, v₀, v₁, …` (s, then `width` values), strictly increasing in `t`; linear
/// between rows, held before the first and after the last.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeTable {
    times: Vec<f64>,
    values: Vec<f64>,
    width: usize,
}

impl TimeTable {
    /// A table of `times` (s, strictly increasing, at least one) and `width` values per
    /// row; `None` if they do not fit together.
    pub fn new(times: Vec<f64>, values: Vec<f64>, width: usize) -> Option<Self> {
        let fits = !times.is_empty()
            && values.len() == times.len() * width
            && times.windows(2).all(|w| w[0] < w[1]);
        fits.then_some(Self {
            times,
            values,
            width,
        })
    }

    /// The times of the rows (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Column `column` at the last row.
    pub fn last(&self, column: usize) -> f64 {
        self.values[(self.times.len() - 1) * self.width + column]
    }

    /// The row `k` whose segment `[t_k, t_{k+1})` holds `t`; `None` outside the table.
    fn segment(&self, t: f64) -> Option<usize> {
        let after = self.times.partition_point(|&s| s <= t);
        (after > 0 && after < self.times.len()).then(|| after - 1)
    }

    /// Column `column` at time `t`.
    pub fn value(&self, t: f64, column: usize) -> f64 {
        let w = self.width;
        match self.segment(t) {
            Some(k) => {
                let (t0, t1) = (self.times[k], self.times[k + 1]);
                let (v0, v1) = (
                    self.values[k * w + column],
                    self.values[(k + 1) * w + column],
                );
                v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
            }
            None if t < self.times[0] => self.values[column],
            None => self.last(column),
        }
    }

    /// The slope of column `column` at `t` (per s): that of the segment starting at or
    /// before `t`; 0 outside the table.
    pub fn slope(&self, t: f64, column: usize) -> f64 {
        let w = self.width;
        self.segment(t).map_or(0.0, |k| {
            (self.values[(k + 1) * w + column] - self.values[k * w + column])
                / (self.times[k + 1] - self.times[k])
        })
    }
}

/// When a load or a motion is evaluated.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum When {
    /// At time `t` (s).
    At(f64),
    /// At the end of its history: a ramp complete, a table at its last row (the static
    /// solve).
    End,
}

/// How a load's force goes with time.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadProfile {
    /// `force` (N per node, one component per axis) at every time.
    Steady(Vec<f64>),
    /// `force · min(t / duration, 1)`.
    Ramp {
        /// The full force (N per node).
        force: Vec<f64>,
        /// The ramp's duration (s, > 0).
        duration: f64,
    },
    /// The force from a table of rows `t, fx, fy(, fz)`.
    Table(TimeTable),
}

impl LoadProfile {
    /// Component `axis` of the force (N) per node.
    fn force(&self, when: When, axis: usize) -> f64 {
        match (self, when) {
            (Self::Steady(force), _) | (Self::Ramp { force, .. }, When::End) => force[axis],
            (Self::Ramp { force, duration }, When::At(t)) => {
                force[axis] * (t / duration).clamp(0.0, 1.0)
            }
            (Self::Table(table), When::At(t)) => table.value(t, axis),
            (Self::Table(table), When::End) => table.last(axis),
        }
    }
}

/// One `[[load]]`: the same force on each of its nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct NodalLoad {
    /// The loaded nodes (0-based).
    pub nodes: Vec<usize>,
    /// The force on each.
    pub profile: LoadProfile,
}

/// How a motion moves its DOFs.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionKind {
    /// Held at the initial position.
    Held,
    /// `x₀ + v t`, one velocity component per axis (m/s).
    Velocity(Vec<f64>),
    /// `x₀ + d(t)` from a table of rows `t, dx, dy(, dz)` (m).
    Table(TimeTable),
}

impl MotionKind {
    /// The displacement (m) along `axis` from the initial position; `None` for
    /// [`MotionKind::Velocity`] at [`When::End`], which has no end.
    fn displacement(&self, when: When, axis: usize) -> Option<f64> {
        match (self, when) {
            (Self::Held, _) => Some(0.0),
            (Self::Velocity(v), When::At(t)) => Some(v[axis] * t),
            (Self::Velocity(_), When::End) => None,
            (Self::Table(table), When::At(t)) => Some(table.value(t, axis)),
            (Self::Table(table), When::End) => Some(table.last(axis)),
        }
    }

    /// The velocity (m/s) along `axis` at `t`.
    fn velocity(&self, t: f64, axis: usize) -> f64 {
        match self {
            Self::Held => 0.0,
            Self::Velocity(v) => v[axis],
            Self::Table(table) => table.slope(t, axis),
        }
    }
}

/// One `[[motion]]`: some DOFs of its nodes, prescribed alike.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    /// The nodes (0-based).
    pub nodes: Vec<usize>,
    /// Which axes of each are prescribed (`[x, y, z]`).
    pub axes: [bool; 3],
    /// How they move.
    pub kind: MotionKind,
}

impl Motion {
    /// Whether it moves its DOFs (not only holds them).
    pub fn moves(&self) -> bool {
        !matches!(self.kind, MotionKind::Held)
    }
}

/// The loads and motions of a network, with the springs at its supports.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Loading {
    loads: Vec<NodalLoad>,
    motions: Vec<Motion>,
    /// Each loaded DOF once, in increasing order.
    loaded_dofs: Vec<usize>,
    /// `(dof, motion)` for each DOF a moving motion prescribes, in DOF order.
    moving: Vec<(usize, usize)>,
    /// Every prescribed DOF (fixed nodes' too) in DOF order: the reactions' order.
    supports: Vec<usize>,
    /// The springs at each node with a prescribed DOF: `incidence[offsets[k]..offsets[k + 1]]`
    /// for the `k`-th such node (`support_nodes[k]`).
    support_nodes: Vec<usize>,
    offsets: Vec<usize>,
    incidence: Vec<usize>,
    /// Whether a load acts on a prescribed DOF (then it enters the reaction there).
    loads_on_supports: bool,
}

impl Loading {
    /// Loads and motions, unchecked: [`Network::with_loading`] checks them against the
    /// network and completes the rest.
    pub fn new(loads: Vec<NodalLoad>, motions: Vec<Motion>) -> Self {
        Self {
            loads,
            motions,
            ..Self::default()
        }
    }

    /// Whether there is neither a load nor a motion: the network runs exactly as before
    /// loads existed.
    pub fn is_empty(&self) -> bool {
        self.loads.is_empty() && self.motions.is_empty()
    }

    /// The loads.
    pub fn loads(&self) -> &[NodalLoad] {
        &self.loads
    }

    /// The motions.
    pub fn motions(&self) -> &[Motion] {
        &self.motions
    }

    /// Whether any load is given.
    pub fn has_loads(&self) -> bool {
        !self.loads.is_empty()
    }

    /// Whether any DOF moves (a motion with a velocity or a table).
    pub fn has_moving(&self) -> bool {
        !self.moving.is_empty()
    }

    /// The prescribed DOFs in DOF order (those of fixed nodes included): the columns of
    /// `reactions.csv`.
    pub fn support_dofs(&self) -> &[usize] {
        &self.supports
    }

    /// `(dof, motion index)` of each moving prescribed DOF, in DOF order.
    pub fn moving_dofs(&self) -> &[(usize, usize)] {
        &self.moving
    }

    /// Completes the loading of `network`: its loaded, moving and support DOFs and the
    /// springs at the supports. `held` is the prescribed-DOF mask.
    pub(crate) fn complete(&mut self, network: &Network, held: &[bool]) {
        let dim = network.dim();
        let mut loaded: Vec<usize> = self
            .loads
            .iter()
            .flat_map(|load| load.nodes.iter().flat_map(move |&n| n * dim..(n + 1) * dim))
            .collect();
        loaded.sort_unstable();
        loaded.dedup();
        self.loaded_dofs = loaded;
        self.moving = self
            .motions
            .iter()
            .enumerate()
            .filter(|(_, m)| m.moves())
            .flat_map(|(index, m)| {
                m.nodes.iter().flat_map(move |&n| {
                    (0..dim)
                        .filter(|&a| m.axes[a])
                        .map(move |a| (n * dim + a, index))
                })
            })
            .collect();
        self.moving.sort_unstable();
        self.supports = (0..held.len()).filter(|&dof| held[dof]).collect();
        self.support_nodes = self.supports.iter().map(|dof| dof / dim).collect();
        self.support_nodes.dedup();
        let mut position = vec![usize::MAX; network.node_count()];
        for (k, &n) in self.support_nodes.iter().enumerate() {
            position[n] = k;
        }
        let mut counts = vec![0usize; self.support_nodes.len() + 1];
        for s in network.springs() {
            for n in [s.i, s.j] {
                if position[n] != usize::MAX {
                    counts[position[n] + 1] += 1;
                }
            }
        }
        for k in 1..counts.len() {
            counts[k] += counts[k - 1];
        }
        let mut fill = counts.clone();
        let mut incidence = vec![0; *counts.last().unwrap_or(&0)];
        for (index, s) in network.springs().iter().enumerate() {
            for n in [s.i, s.j] {
                if position[n] != usize::MAX {
                    incidence[fill[position[n]]] = index;
                    fill[position[n]] += 1;
                }
            }
        }
        self.offsets = counts;
        self.incidence = incidence;
        self.loads_on_supports = self.loaded_dofs.iter().any(|&dof| held[dof]);
    }

    /// The loads' force (N) at `when` into `force` (all DOFs): written on the loaded
    /// DOFs only (the others keep what they hold, zeros from the start).
    pub fn load_into(&self, dim: usize, when: When, force: &mut [f64]) {
        for &dof in &self.loaded_dofs {
            force[dof] = 0.0;
        }
        for load in &self.loads {
            for &n in &load.nodes {
                for a in 0..dim {
                    force[n * dim + a] += load.profile.force(when, a);
                }
            }
        }
    }

    /// Puts the moving prescribed DOFs of `x` (all DOFs, m) at their place at `when`,
    /// from the initial positions `initial`, and, with `v`, their velocities (m/s; 0 at
    /// [`When::End`]). `None` where a motion has no end (a velocity at [`When::End`]).
    pub fn prescribe(
        &self,
        dim: usize,
        when: When,
        initial: &[f64],
        x: &mut [f64],
        mut v: Option<&mut [f64]>,
    ) -> Option<()> {
        for &(dof, motion) in &self.moving {
            let kind = &self.motions[motion].kind;
            x[dof] = initial[dof] + kind.displacement(when, dof % dim)?;
            if let Some(v) = v.as_deref_mut() {
                v[dof] = match when {
                    When::At(t) => kind.velocity(t, dof % dim),
                    When::End => 0.0,
                };
            }
        }
        Some(())
    }

    /// The displacement (m) of moving DOF `dof` (of motion `motion`) at `t`.
    pub fn displacement(&self, motion: usize, dof: usize, dim: usize, t: f64) -> f64 {
        self.motions[motion]
            .kind
            .displacement(When::At(t), dof % dim)
            .unwrap_or(0.0)
    }

    /// The loads' force (N) on DOF `dof` at `when`.
    fn load_on(&self, dim: usize, dof: usize, when: When) -> f64 {
        if !self.loads_on_supports {
            return 0.0;
        }
        let node = dof / dim;
        self.loads
            .iter()
            .filter(|load| load.nodes.contains(&node))
            .map(|load| load.profile.force(when, dof % dim) * count(&load.nodes, node))
            .sum()
    }

    /// The reaction (N) at every prescribed DOF, in [`support_dofs`](Self::support_dofs)
    /// order, at positions `x` (all DOFs) and `when`: `R = ∇E(x) − m g − f(t)` (the
    /// prescribed acceleration being 0, see the module doc).
    pub fn reactions_into(&self, network: &Network, when: When, x: &[f64], out: &mut [f64]) {
        let dim = network.dim();
        let mut k = 0;
        for (slot, &node) in self.support_nodes.iter().enumerate() {
            let gradient = self.node_gradient(network, slot, node, x);
            while k < self.supports.len() && self.supports[k] / dim == node {
                let dof = self.supports[k];
                out[k] = gradient[dof % dim]
                    - network.external_force(dof)
                    - self.load_on(dim, dof, when);
                k += 1;
            }
        }
    }

    /// `∂E/∂x` (N) of the node `node`, the `slot`-th support node, from its springs.
    fn node_gradient(&self, network: &Network, slot: usize, node: usize, x: &[f64]) -> [f64; 3] {
        let dim = network.dim();
        let mut gradient = [0.0; 3];
        for &index in &self.incidence[self.offsets[slot]..self.offsets[slot + 1]] {
            let s = &network.springs()[index];
            let g = match dim {
                2 => pad(spring::gradient::<2>(
                    s.stiffness,
                    s.rest_length,
                    node_at(x, s.i),
                    node_at(x, s.j),
                )),
                _ => spring::gradient::<3>(
                    s.stiffness,
                    s.rest_length,
                    node_at(x, s.i),
                    node_at(x, s.j),
                ),
            };
            let sign = if s.i == node { 1.0 } else { -1.0 };
            for a in 0..dim {
                gradient[a] += sign * g[a];
            }
        }
        gradient
    }

    /// The work (J) the loads and the moving supports do over a step from `(t0, x0)` to
    /// `(t1, x1)` (all DOFs), by the trapezoidal rule: `(external, supports)`.
    pub fn step_work(
        &self,
        network: &Network,
        t0: f64,
        t1: f64,
        x0: &[f64],
        x1: &[f64],
    ) -> (f64, f64) {
        let dim = network.dim();
        let mut external = 0.0;
        for load in &self.loads {
            for &n in &load.nodes {
                for a in 0..dim {
                    let dof = n * dim + a;
                    let force = 0.5
                        * (load.profile.force(When::At(t0), a)
                            + load.profile.force(When::At(t1), a));
                    external += force * (x1[dof] - x0[dof]);
                }
            }
        }
        let mut supports = 0.0;
        if !self.moving.is_empty() {
            for (slot, &node) in self.support_nodes.iter().enumerate() {
                let first = node * dim;
                let moves = (first..first + dim)
                    .any(|dof| self.moving.binary_search_by_key(&dof, |m| m.0).is_ok());
                if !moves {
                    continue;
                }
                let g0 = self.node_gradient(network, slot, node, x0);
                let g1 = self.node_gradient(network, slot, node, x1);
                for a in 0..dim {
                    let dof = first + a;
                    if self.moving.binary_search_by_key(&dof, |m| m.0).is_err() {
                        continue;
                    }
                    let weight = network.external_force(dof);
                    let r0 = g0[a] - weight - self.load_on(dim, dof, When::At(t0));
                    let r1 = g1[a] - weight - self.load_on(dim, dof, When::At(t1));
                    supports += 0.5 * (r0 + r1) * (x1[dof] - x0[dof]);
                }
            }
        }
        (external, supports)
    }
}

/// How often `node` is listed in `nodes` (a load lists a node at most once when checked,
/// but adds as often as it lists it).
fn count(nodes: &[usize], node: usize) -> f64 {
    nodes.iter().filter(|&&n| n == node).count() as f64
}

fn pad(g: [f64; 2]) -> [f64; 3] {
    [g[0], g[1], 0.0]
}

#[inline(always)]
fn node_at<const D: usize>(x: &[f64], n: usize) -> &[f64; D] {
    x[n * D..n * D + D]
        .try_into()
        .expect("position vector holds whole nodes")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_is_linear_between_rows_and_held_outside() {
        let table =
            TimeTable::new(vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 2.0, 0.0, 6.0, 4.0], 2).unwrap();
        assert_eq!(table.value(-1.0, 0), 0.0);
        assert_eq!(table.value(0.5, 0), 1.0);
        assert_eq!(table.value(2.0, 1), 2.0);
        assert_eq!(table.value(5.0, 0), 6.0);
        assert_eq!(table.slope(0.5, 0), 2.0);
        assert_eq!(table.slope(1.0, 0), 2.0);
        assert_eq!(table.slope(3.0, 0), 0.0);
        assert_eq!(table.last(1), 4.0);
        assert!(TimeTable::new(vec![0.0, 0.0], vec![0.0; 2], 1).is_none());
    }

    #[test]
    fn a_ramp_grows_linearly_then_stays() {
        let ramp = LoadProfile::Ramp {
            force: vec![2.0, -4.0],
            duration: 2.0,
        };
        assert_eq!(ramp.force(When::At(0.5), 1), -1.0);
        assert_eq!(ramp.force(When::At(3.0), 0), 2.0);
        assert_eq!(ramp.force(When::End, 1), -4.0);
    }
}
