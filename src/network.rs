//! The spring network: nodes, masses, springs, fixed nodes, gravity and DOF numbering.

use crate::physics::loads::Loading;
use thiserror::Error;

/// Sentinel in [`Network::free_index`] for a fixed DOF.
pub const FIXED_DOF: u32 = u32::MAX;

/// One spring between nodes `i` and `j`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Spring {
    /// First node (0-based).
    pub i: usize,
    /// Second node (0-based).
    pub j: usize,
    /// Stiffness `k` in N: the force magnitude is `k ε`.
    pub stiffness: f64,
    /// Rest length `l` in m: the springs file's 4th column where it has one, else the
    /// initial length. During a run it is the current rest length (an actuated spring's
    /// changes in time), and a broken spring's stiffness is 0.
    pub rest_length: f64,
}

impl Spring {
    /// Strain `ε = |xᵢ − xⱼ| / l − 1` at `positions`, a DOF vector of `dim` coordinates
    /// per node (m).
    pub fn strain_at(&self, positions: &[f64], dim: usize) -> f64 {
        let (a, b) = (
            &positions[self.i * dim..][..dim],
            &positions[self.j * dim..][..dim],
        );
        let length = a
            .iter()
            .zip(b)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f64>()
            .sqrt();
        length / self.rest_length - 1.0
    }
}

/// Why a network could not be built. Indices are 0-based.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum NetworkError {
    /// Only 2D and 3D networks exist.
    #[error("dimension {0} is not supported; use 2 (x y) or 3 (x y z)")]
    Dimension(usize),
    /// The network has no node.
    #[error("the network has no nodes")]
    NoNodes,
    /// The flat position vector does not hold whole nodes.
    #[error("{len} coordinates do not make whole {dim}D nodes")]
    PositionsLength {
        /// Length of the position vector.
        len: usize,
        /// Dimension.
        dim: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("node {node} has a non-finite coordinate")]
    NonFinitePosition {
        /// The node.
        node: usize,
    },
    /// A spring names a node that does not exist.
    #[error(
        "spring {spring} names node {node}, but there are {nodes} nodes: indices run from 0 \
         to {} (0-based)", nodes - 1
    )]
    SpringNodeOutOfRange {
        /// The spring.
        spring: usize,
        /// The node it names.
        node: usize,
        /// The number of nodes.
        nodes: usize,
    },
    /// A spring joins a node to itself.
    #[error("spring {spring} joins node {node} to itself; a spring needs two different nodes")]
    SelfSpring {
        /// The spring.
        spring: usize,
        /// The node.
        node: usize,
    },
    /// The two nodes of a spring start at the same place: it has no direction, and
    /// without a given rest length, a zero one.
    #[error(
        "spring {spring} joins nodes {i} and {j}, which start at the same position: its rest \
         length would be zero (without a 4th column the rest length is the initial length), \
         and a spring of zero length has no direction; move one of the nodes"
    )]
    ZeroLengthSpring {
        /// The spring.
        spring: usize,
        /// First node.
        i: usize,
        /// Second node.
        j: usize,
    },
    /// A spring's length overflows double precision.
    #[error(
        "spring {spring} joins nodes {i} and {j}, whose distance {rest_length} m overflows \
         double precision (squared lengths must stay below about 1e308): rescale the \
         coordinates, e.g. to another unit"
    )]
    SpringTooLong {
        /// The spring.
        spring: usize,
        /// First node.
        i: usize,
        /// Second node.
        j: usize,
        /// The length computed.
        rest_length: f64,
    },
    /// A stiffness is zero, negative or not finite.
    #[error("spring {spring} has stiffness {stiffness}; it must be a finite number > 0 (N)")]
    Stiffness {
        /// The spring.
        spring: usize,
        /// The stiffness given.
        stiffness: f64,
    },
    /// The number of rest lengths is not the number of springs.
    #[error("{found} rest lengths given for {expected} springs; give one per spring")]
    RestLengthCount {
        /// Number of springs.
        expected: usize,
        /// Number of rest lengths.
        found: usize,
    },
    /// A rest length is zero, negative, not finite, or or outside the range of
    /// [`is_rest_length`].
    #[error(
        "spring {spring} has rest length {rest_length:?}; it must be a number > 0 (m) whose \
         square double precision holds, between about 1.5e-154 and 1.3e154 m, as the springs' \
         lengths must (the energy squares the strain): rescale the lengths, e.g. to another \
         unit"
    )]
    RestLength {
        /// The spring.
        spring: usize,
        /// The rest length given.
        rest_length: f64,
    },
    /// The number of masses is not the number of nodes.
    #[error("{found} masses given for {expected} nodes; give one mass per node, in node order")]
    MassCount {
        /// Number of nodes.
        expected: usize,
        /// Number of masses.
        found: usize,
    },
    /// A mass is zero, negative or not finite.
    #[error("node {node} has mass {mass}; it must be a finite number > 0 (kg)")]
    Mass {
        /// The node.
        node: usize,
        /// The mass given.
        mass: f64,
    },
    /// A fixed node does not exist.
    #[error(
        "fixed node {node} does not exist: there are {nodes} nodes, indices 0 to {} (0-based)",
        nodes - 1
    )]
    FixedOutOfRange {
        /// The node.
        node: usize,
        /// The number of nodes.
        nodes: usize,
    },
    /// The initial velocities are not one vector per node.
    #[error("{found} initial velocity components given for {expected} DOFs; give one per DOF")]
    VelocitiesLength {
        /// The number of DOFs.
        expected: usize,
        /// The number of components given.
        found: usize,
    },
    /// An initial velocity is NaN or infinite, or so large that its square (the kinetic
    /// energy) overflows double precision.
    #[error(
        "node {node} has initial velocity component {component:?}; it must be a finite \
         number whose square double precision holds (|v| below about 1.3e154 m/s: the \
         kinetic energy squares it): rescale the units"
    )]
    NonFiniteVelocity {
        /// The node.
        node: usize,
        /// The component given (m/s).
        component: f64,
    },
    /// A load names a node that does not exist.
    #[error(
        "load {load} names node {node}, but there are {nodes} nodes: indices run from 0 to {} \
         (0-based)", nodes - 1
    )]
    LoadNodeOutOfRange {
        /// The load (0-based, in order).
        load: usize,
        /// The node it names.
        node: usize,
        /// The number of nodes.
        nodes: usize,
    },
    /// A motion names a node that does not exist.
    #[error(
        "motion {motion} names node {node}, but there are {nodes} nodes: indices run from 0 \
         to {} (0-based)", nodes - 1
    )]
    MotionNodeOutOfRange {
        /// The motion (0-based, in order).
        motion: usize,
        /// The node it names.
        node: usize,
        /// The number of nodes.
        nodes: usize,
    },
    /// Two motions (or a motion and `fixed`) prescribe the same DOF.
    #[error(
        "motion {motion} prescribes {} of node {node}, which {} prescribes already: a DOF \
         may have one motion", ["x", "y", "z"][*axis],
        match earlier { Some(m) => format!("motion {m}"), None => "`fixed`".to_string() }
    )]
    MotionOverlap {
        /// The later motion.
        motion: usize,
        /// The node.
        node: usize,
        /// The axis (0 = x).
        axis: usize,
        /// The earlier motion, or `None` for `fixed`.
        earlier: Option<usize>,
    },
    /// Gravity has the wrong number of components or a non-finite one.
    #[error(
        "gravity must be {expected} finite numbers (m/s²) for a {expected}D network, got {}",
        crate::limits::quote(&format!("{found:?}"))
    )]
    Gravity {
        /// The dimension.
        expected: usize,
        /// What was given.
        found: Vec<f64>,
    },
}

/// A validated spring network.
///
/// Positions are stored flat, `[x0, y0, x1, y1, …]` (3D: `x, y, z`), so DOF `n·D + a`
/// is coordinate `a` of node `n`.
#[derive(Clone, Debug)]
pub struct Network {
    dim: usize,
    initial_positions: Vec<f64>,
    node_masses: Vec<f64>,
    springs: Vec<Spring>,
    fixed_nodes: Vec<bool>,
    gravity: Vec<f64>,
    dof_masses: Vec<f64>,
    free_index: Vec<u32>,
    free_dofs: Vec<usize>,
    /// Initial velocities (m/s, all DOFs, 0 on held ones); `None`: at rest.
    initial_velocities: Option<Vec<f64>>,
    /// Nodal loads and prescribed motion ([`Network::with_loading`]).
    loading: Loading,
}

impl Network {
    /// Builds a network from flat initial positions (m), springs `(i, j, k)`, one mass per
    /// node (kg), the fixed nodes and gravity (m/s²). Rest lengths come from the initial
    /// positions.
    pub fn new(
        dim: usize,
        initial_positions: Vec<f64>,
        springs: &[(usize, usize, f64)],
        node_masses: Vec<f64>,
        fixed: &[usize],
        gravity: Vec<f64>,
    ) -> Result<Self, NetworkError> {
        let nodes = node_count(dim, &initial_positions)?;
        check_masses(nodes, &node_masses)?;
        let gravity = checked_gravity(dim, gravity)?;
        let fixed_nodes = fixed_mask(fixed, nodes)?;
        let mut built = Vec::with_capacity(springs.len()); // exact: 10⁷ springs are usual
        match dim {
            2 => build_springs::<2>(springs, &initial_positions, &mut built)?,
            3 => build_springs::<3>(springs, &initial_positions, &mut built)?,
            _ => build_springs_of_any_dimension(springs, &initial_positions, dim, &mut built)?,
        }
        let dof_masses: Vec<f64> = node_masses
            .iter()
            .flat_map(|&m| std::iter::repeat_n(m, dim))
            .collect();
        let held: Vec<bool> = fixed_nodes
            .iter()
            .flat_map(|&f| std::iter::repeat_n(f, dim))
            .collect();
        let (free_index, free_dofs) = number_free_dofs(&held);
        Ok(Self {
            dim,
            initial_positions,
            node_masses,
            springs: built,
            fixed_nodes,
            gravity,
            dof_masses,
            free_index,
            free_dofs,
            initial_velocities: None,
            loading: Loading::default(),
        })
    }

    /// The network with nodal loads and prescribed motion. Each DOF a motion prescribes
    /// leaves the free DOFs (numbered again, DOF by DOF); a node all of whose DOFs are
    /// prescribed counts among [`fixed_nodes`](Self::fixed_nodes). A DOF may have one
    /// motion, and may not be both fixed and moved. Give the initial velocities after
    /// this.
    pub fn with_loading(mut self, mut loading: Loading) -> Result<Self, NetworkError> {
        let (dim, nodes) = (self.dim, self.node_count());
        for (load, l) in loading.loads().iter().enumerate() {
            if let Some(&node) = l.nodes.iter().find(|&&n| n >= nodes) {
                return Err(NetworkError::LoadNodeOutOfRange { load, node, nodes });
            }
        }
        // Which motion holds each DOF (usize::MAX: `fixed`).
        let mut owner: Vec<Option<usize>> = vec![None; self.dof_count()];
        for (node, _) in self.fixed_nodes.iter().enumerate().filter(|(_, f)| **f) {
            owner[node * dim..(node + 1) * dim].fill(Some(usize::MAX));
        }
        for (motion, m) in loading.motions().iter().enumerate() {
            for &node in &m.nodes {
                if node >= nodes {
                    return Err(NetworkError::MotionNodeOutOfRange {
                        motion,
                        node,
                        nodes,
                    });
                }
                for axis in (0..dim).filter(|&a| m.axes[a]) {
                    let dof = node * dim + axis;
                    if let Some(earlier) = owner[dof] {
                        return Err(NetworkError::MotionOverlap {
                            motion,
                            node,
                            axis,
                            earlier: (earlier != usize::MAX).then_some(earlier),
                        });
                    }
                    owner[dof] = Some(motion);
                }
            }
        }
        let held: Vec<bool> = owner.iter().map(Option::is_some).collect();
        self.fixed_nodes = held
            .chunks_exact(dim)
            .map(|h| h.iter().all(|&h| h))
            .collect();
        (self.free_index, self.free_dofs) = number_free_dofs(&held);
        loading.complete(&self, &held);
        self.loading = loading;
        Ok(self)
    }

    /// The nodal loads and prescribed motion.
    pub fn loading(&self) -> &Loading {
        &self.loading
    }

    /// Whether some node has some DOFs prescribed and others free.
    pub fn has_partial_holds(&self) -> bool {
        self.free_index
            .chunks_exact(self.dim)
            .zip(&self.fixed_nodes)
            .any(|(dofs, &fixed)| !fixed && dofs.contains(&FIXED_DOF))
    }

    /// The network with the given rest lengths `l` (m, one per spring, in spring order)
    /// instead of the initial lengths: springs may start stretched or compressed.
    pub fn with_rest_lengths(mut self, rest_lengths: &[f64]) -> Result<Self, NetworkError> {
        if rest_lengths.len() != self.springs.len() {
            return Err(NetworkError::RestLengthCount {
                expected: self.springs.len(),
                found: rest_lengths.len(),
            });
        }
        for (spring, &rest_length) in rest_lengths.iter().enumerate() {
            self.set_rest_length(spring, rest_length)?;
        }
        Ok(self)
    }

    /// Sets the rest length of spring `spring` to `rest_length` (m, > 0, its square a
    /// normal float: [`is_rest_length`]): a spring parameter that changes in time (an
    /// actuator). Panics if there is no such spring.
    pub fn set_rest_length(&mut self, spring: usize, rest_length: f64) -> Result<(), NetworkError> {
        if !is_rest_length(rest_length) {
            return Err(NetworkError::RestLength {
                spring,
                rest_length,
            });
        }
        self.springs[spring].rest_length = rest_length;
        Ok(())
    }

    /// Sets the stiffness of spring `spring` to `stiffness` (N, finite and ≥ 0; 0 is a
    /// broken spring, which keeps its place in every pattern). Panics if there is no such
    /// spring.
    pub fn set_stiffness(&mut self, spring: usize, stiffness: f64) -> Result<(), NetworkError> {
        if !(stiffness.is_finite() && stiffness >= 0.0) {
            return Err(NetworkError::Stiffness { spring, stiffness });
        }
        self.springs[spring].stiffness = stiffness;
        Ok(())
    }

    /// The network starting with `velocities` (m/s, flat like the positions) instead of
    /// at rest. Held DOFs do not move: their components are set to 0.
    pub fn with_initial_velocities(
        mut self,
        mut velocities: Vec<f64>,
    ) -> Result<Self, NetworkError> {
        if velocities.len() != self.dof_count() {
            return Err(NetworkError::VelocitiesLength {
                expected: self.dof_count(),
                found: velocities.len(),
            });
        }
        if let Some(at) = velocities.iter().position(|v| !(v * v).is_finite()) {
            return Err(NetworkError::NonFiniteVelocity {
                node: at / self.dim,
                component: velocities[at],
            });
        }
        for (v, &index) in velocities.iter_mut().zip(&self.free_index) {
            if index == FIXED_DOF {
                *v = 0.0;
            }
        }
        self.initial_velocities = Some(velocities);
        Ok(self)
    }

    /// Spatial dimension, 2 or 3.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.node_masses.len()
    }
    /// Number of DOFs, `D · nodes`.
    pub fn dof_count(&self) -> usize {
        self.initial_positions.len()
    }
    /// Initial positions in m, flat.
    pub fn initial_positions(&self) -> &[f64] {
        &self.initial_positions
    }
    /// The springs, with rest lengths.
    pub fn springs(&self) -> &[Spring] {
        &self.springs
    }
    /// The parts that the springs for which `joins` holds connect the nodes into: each
    /// node's part, named by the part's smallest node (a union–find over the springs).
    pub fn parts(&self, joins: impl Fn(&Spring) -> bool) -> Vec<usize> {
        let mut parent: Vec<usize> = (0..self.node_count()).collect();
        fn root(parent: &mut [usize], mut a: usize) -> usize {
            while parent[a] != a {
                parent[a] = parent[parent[a]];
                a = parent[a];
            }
            a
        }
        for s in self.springs.iter().filter(|s| joins(s)) {
            let (a, b) = (root(&mut parent, s.i), root(&mut parent, s.j));
            parent[a.max(b)] = a.min(b);
        }
        (0..parent.len())
            .map(|node| root(&mut parent, node))
            .collect()
    }
    /// Mass of each node in kg.
    pub fn node_masses(&self) -> &[f64] {
        &self.node_masses
    }
    /// Mass of each DOF in kg (the diagonal of the mass matrix `M`).
    pub fn dof_masses(&self) -> &[f64] {
        &self.dof_masses
    }
    /// Whether each node is fixed: every DOF of it held (by `fixed` or motions).
    pub fn fixed_nodes(&self) -> &[bool] {
        &self.fixed_nodes
    }
    /// The initial velocities (m/s, all DOFs), if the network does not start at rest.
    pub fn initial_velocities(&self) -> Option<&[f64]> {
        self.initial_velocities.as_deref()
    }
    /// Gravity in m/s².
    pub fn gravity(&self) -> &[f64] {
        &self.gravity
    }
    /// For each DOF, its index among the free DOFs, or [`FIXED_DOF`].
    pub fn free_index(&self) -> &[u32] {
        &self.free_index
    }
    /// Whether node `node` has a free DOF along `direction` (a vector of `dim`
    /// components): one that can move it that way.
    pub fn free_along(&self, node: usize, direction: &[f64]) -> bool {
        let dim = self.dim();
        (0..dim).any(|a| self.free_index[node * dim + a] != FIXED_DOF && direction[a] != 0.0)
    }
    /// The free DOFs in increasing order.
    pub fn free_dofs(&self) -> &[usize] {
        &self.free_dofs
    }
    /// External force on DOF `dof` in N: `m g` (gravity).
    #[inline]
    pub fn external_force(&self, dof: usize) -> f64 {
        self.dof_masses[dof] * self.gravity[dof % self.dim]
    }
}

/// The node count of flat positions in `dim` dimensions, which must be 2 or 3, and
/// finite, whole nodes.
fn node_count(dim: usize, positions: &[f64]) -> Result<usize, NetworkError> {
    if dim != 2 && dim != 3 {
        return Err(NetworkError::Dimension(dim));
    }
    if positions.is_empty() {
        return Err(NetworkError::NoNodes);
    }
    if positions.len() % dim != 0 {
        return Err(NetworkError::PositionsLength {
            len: positions.len(),
            dim,
        });
    }
    if let Some(at) = positions.iter().position(|x| !x.is_finite()) {
        return Err(NetworkError::NonFinitePosition { node: at / dim });
    }
    Ok(positions.len() / dim)
}

/// One finite, positive mass per node.
fn check_masses(nodes: usize, masses: &[f64]) -> Result<(), NetworkError> {
    if masses.len() != nodes {
        return Err(NetworkError::MassCount {
            expected: nodes,
            found: masses.len(),
        });
    }
    match masses
        .iter()
        .enumerate()
        .find(|(_, m)| !(m.is_finite() && **m > 0.0))
    {
        Some((node, &mass)) => Err(NetworkError::Mass { node, mass }),
        None => Ok(()),
    }
}

/// `gravity` if it has `dim` finite components.
fn checked_gravity(dim: usize, gravity: Vec<f64>) -> Result<Vec<f64>, NetworkError> {
    if gravity.len() != dim || gravity.iter().any(|g| !g.is_finite()) {
        return Err(NetworkError::Gravity {
            expected: dim,
            found: gravity,
        });
    }
    Ok(gravity)
}

/// Which of `nodes` nodes are fixed.
fn fixed_mask(fixed: &[usize], nodes: usize) -> Result<Vec<bool>, NetworkError> {
    let mut mask = vec![false; nodes];
    for &node in fixed {
        if node >= nodes {
            return Err(NetworkError::FixedOutOfRange { node, nodes });
        }
        mask[node] = true;
    }
    Ok(mask)
}

/// Spring number `spring`, `(i, j, k)`, checked, with its rest length from the
/// positions.
/// Whether `length` (m) can be a rest length: > 0, with a square that is a normal
/// float (about 1.5e-154 to 1.3e154 m), as every spring's initial length must be, since
/// the energy `½ k l ε²` and the solver square lengths and strains.
pub fn is_rest_length(length: f64) -> bool {
    let square = length * length;
    length > 0.0 && square.is_finite() && square >= f64::MIN_POSITIVE
}

/// [`build_spring`] of every spring, one after the other.
fn build_springs_of_any_dimension(
    springs: &[(usize, usize, f64)],
    positions: &[f64],
    dim: usize,
    built: &mut Vec<Spring>,
) -> Result<(), NetworkError> {
    for (index, &spring) in springs.iter().enumerate() {
        built.push(build_spring(index, spring, positions, dim)?);
    }
    Ok(())
}

/// [`build_spring`] of every spring, for `D`-dimensional nodes: the same springs and
/// errors, with each node's coordinates read as one `[f64; D]`.
fn build_springs<const D: usize>(
    springs: &[(usize, usize, f64)],
    positions: &[f64],
    built: &mut Vec<Spring>,
) -> Result<(), NetworkError> {
    let nodes = positions.len() / D;
    let node = |n: usize| -> &[f64; D] { positions[n * D..][..D].try_into().expect("D numbers") };
    for (index, &(i, j, stiffness)) in springs.iter().enumerate() {
        if i >= nodes || j >= nodes {
            return Err(build_spring(index, (i, j, stiffness), positions, D)
                .expect_err("a node out of range"));
        }
        let (xi, xj) = (node(i), node(j));
        if i == j || !(stiffness.is_finite() && stiffness > 0.0) {
            return Err(build_spring(index, (i, j, stiffness), positions, D)
                .expect_err("a self-spring or a bad stiffness"));
        }
        // The squares summed in axis order from zero, as `build_spring` sums them.
        let mut square = 0.0;
        for a in 0..D {
            square += (xi[a] - xj[a]) * (xi[a] - xj[a]);
        }
        let rest_length = square.sqrt();
        if rest_length == 0.0 || !(rest_length * rest_length).is_finite() {
            return Err(build_spring(index, (i, j, stiffness), positions, D)
                .expect_err("a zero or too long spring"));
        }
        built.push(Spring {
            i,
            j,
            stiffness,
            rest_length,
        });
    }
    Ok(())
}

fn build_spring(
    spring: usize,
    (i, j, stiffness): (usize, usize, f64),
    positions: &[f64],
    dim: usize,
) -> Result<Spring, NetworkError> {
    let nodes = positions.len() / dim;
    for node in [i, j] {
        if node >= nodes {
            return Err(NetworkError::SpringNodeOutOfRange {
                spring,
                node,
                nodes,
            });
        }
    }
    if i == j {
        return Err(NetworkError::SelfSpring { spring, node: i });
    }
    if !(stiffness.is_finite() && stiffness > 0.0) {
        return Err(NetworkError::Stiffness { spring, stiffness });
    }
    let xi = &positions[i * dim..(i + 1) * dim];
    let xj = &positions[j * dim..(j + 1) * dim];
    let rest_length = xi
        .iter()
        .zip(xj)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    if rest_length == 0.0 {
        return Err(NetworkError::ZeroLengthSpring { spring, i, j });
    }
    // The energy squares the strain and the solver squares forces: keep the length's
    // square finite.
    if !(rest_length * rest_length).is_finite() {
        return Err(NetworkError::SpringTooLong {
            spring,
            i,
            j,
            rest_length,
        });
    }
    Ok(Spring {
        i,
        j,
        stiffness,
        rest_length,
    })
}

/// Each DOF's index among the free DOFs ([`FIXED_DOF`] for a `held` one), and the free
/// DOFs in order.
fn number_free_dofs(held: &[bool]) -> (Vec<u32>, Vec<usize>) {
    let dofs = held.len();
    let mut free_index = vec![FIXED_DOF; dofs];
    let mut free_dofs = Vec::new();
    for dof in 0..dofs {
        if !held[dof] {
            free_index[dof] = free_dofs.len() as u32;
            free_dofs.push(dof);
        }
    }
    (free_index, free_dofs)
}

/// The default gravity, `[0, −9.81]` in 2D and `[0, 0, −9.81]` in 3D (m/s²).
pub fn default_gravity(dim: usize) -> Vec<f64> {
    let mut g = vec![0.0; dim];
    if let Some(last) = g.last_mut() {
        *last = -9.81;
    }
    g
}

#[cfg(test)]
mod tests {
    use super::{build_springs, build_springs_of_any_dimension};

    /// The `D`-dimensional loop builds what [`super::build_spring`] builds spring by
    /// spring: the same springs to the bit, or the same first error (a node out of range,
    /// a self-spring, a bad stiffness, a zero or too long length).
    #[test]
    fn springs_built_for_a_dimension_are_those_built_one_by_one() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut built, mut refused) = (0, 0);
        for case in 0..4_000 {
            let dim = 2 + case % 2;
            let nodes = 1 + (next() % 6) as usize;
            let positions: Vec<f64> = (0..nodes * dim)
                .map(|_| match next() % 8 {
                    0 => 0.0,
                    1 => 1e200,
                    2 => -1e-170,
                    _ => (next() % 5) as f64 * 0.5,
                })
                .collect();
            let count = (next() % 5) as usize;
            let springs: Vec<(usize, usize, f64)> = (0..count)
                .map(|_| {
                    let node = |r: u64| (r % (nodes as u64 + 1)) as usize;
                    let stiffness = match next() % 12 {
                        0 => f64::NAN,
                        1 => 0.0,
                        2 => -1.0,
                        3 => f64::INFINITY,
                        _ => 1.0 + (next() % 1000) as f64,
                    };
                    (node(next()), node(next()), stiffness)
                })
                .collect();
            let (mut fast, mut plain) = (Vec::new(), Vec::new());
            let fast_result = match dim {
                2 => build_springs::<2>(&springs, &positions, &mut fast),
                _ => build_springs::<3>(&springs, &positions, &mut fast),
            };
            let plain_result =
                build_springs_of_any_dimension(&springs, &positions, dim, &mut plain);
            // As text: a NaN stiffness in an error is not equal to itself.
            assert_eq!(
                format!("{fast_result:?}"),
                format!("{plain_result:?}"),
                "{springs:?} {positions:?}"
            );
            if fast_result.is_ok() {
                assert_eq!(format!("{fast:?}"), format!("{plain:?}"));
                assert!(fast
                    .iter()
                    .zip(&plain)
                    .all(|(a, b)| a.rest_length.to_bits() == b.rest_length.to_bits()));
                built += 1;
            } else {
                refused += 1;
            }
        }
        assert!(built > 500 && refused > 500, "{built} {refused}");
    }
}
