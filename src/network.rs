//! The spring network: nodes, masses, springs, fixed nodes, gravity and DOF numbering.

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
    /// Rest length `l` in m, taken from the initial positions.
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
    /// The two nodes of a spring start at the same place, so its rest length is zero.
    #[error(
        "spring {spring} joins nodes {i} and {j}, which start at the same position: its rest \
         length would be zero; the rest length is taken from the initial positions"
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
        if dim != 2 && dim != 3 {
            return Err(NetworkError::Dimension(dim));
        }
        if initial_positions.is_empty() {
            return Err(NetworkError::NoNodes);
        }
        if initial_positions.len() % dim != 0 {
            return Err(NetworkError::PositionsLength {
                len: initial_positions.len(),
                dim,
            });
        }
        let nodes = initial_positions.len() / dim;
        if let Some(at) = initial_positions.iter().position(|x| !x.is_finite()) {
            return Err(NetworkError::NonFinitePosition { node: at / dim });
        }
        if node_masses.len() != nodes {
            return Err(NetworkError::MassCount {
                expected: nodes,
                found: node_masses.len(),
            });
        }
        if let Some((node, &mass)) = node_masses
            .iter()
            .enumerate()
            .find(|(_, m)| !(m.is_finite() && **m > 0.0))
        {
            return Err(NetworkError::Mass { node, mass });
        }
        if gravity.len() != dim || gravity.iter().any(|g| !g.is_finite()) {
            return Err(NetworkError::Gravity {
                expected: dim,
                found: gravity,
            });
        }
        let mut fixed_nodes = vec![false; nodes];
        for &node in fixed {
            if node >= nodes {
                return Err(NetworkError::FixedOutOfRange { node, nodes });
            }
            fixed_nodes[node] = true;
        }

        let mut built = Vec::with_capacity(springs.len());
        for (spring, &(i, j, stiffness)) in springs.iter().enumerate() {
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
            let xi = &initial_positions[i * dim..(i + 1) * dim];
            let xj = &initial_positions[j * dim..(j + 1) * dim];
            let rest_length = xi
                .iter()
                .zip(xj)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            if rest_length == 0.0 {
                return Err(NetworkError::ZeroLengthSpring { spring, i, j });
            }
            // The energy squares the strain and the solver squares forces: keep the
            // length's square finite.
            if !(rest_length * rest_length).is_finite() {
                return Err(NetworkError::SpringTooLong {
                    spring,
                    i,
                    j,
                    rest_length,
                });
            }
            built.push(Spring {
                i,
                j,
                stiffness,
                rest_length,
            });
        }

        let dof_masses: Vec<f64> = node_masses
            .iter()
            .flat_map(|&m| std::iter::repeat_n(m, dim))
            .collect();
        let mut free_index = vec![FIXED_DOF; nodes * dim];
        let mut free_dofs = Vec::new();
        for dof in 0..nodes * dim {
            if !fixed_nodes[dof / dim] {
                free_index[dof] = free_dofs.len() as u32;
                free_dofs.push(dof);
            }
        }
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
        })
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
    /// Mass of each node in kg.
    pub fn node_masses(&self) -> &[f64] {
        &self.node_masses
    }
    /// Mass of each DOF in kg (the diagonal of the mass matrix `M`).
    pub fn dof_masses(&self) -> &[f64] {
        &self.dof_masses
    }
    /// Whether each node is fixed.
    pub fn fixed_nodes(&self) -> &[bool] {
        &self.fixed_nodes
    }
    /// Gravity in m/s².
    pub fn gravity(&self) -> &[f64] {
        &self.gravity
    }
    /// For each DOF, its index among the free DOFs, or [`FIXED_DOF`].
    pub fn free_index(&self) -> &[u32] {
        &self.free_index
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

/// The default gravity, `[0, −9.81]` in 2D and `[0, 0, −9.81]` in 3D (m/s²).
pub fn default_gravity(dim: usize) -> Vec<f64> {
    let mut g = vec![0.0; dim];
    if let Some(last) = g.last_mut() {
        *last = -9.81;
    }
    g
}
