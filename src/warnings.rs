//! Everything about a network that is accepted but probably not meant: one typed list,
//! computed once by [`crate::io::load`] and reported the same by `springnet check`,
//! `springnet info` (text and `--json`) and `springnet run` (console and
//! `summary.json`'s `warnings`).
//!
//! Two sources feed it: the input files ([`Warning::Input`]: duplicate springs, where
//! allowed; [`Warning::SpringlessNodes`], with their lines) and the network's structure at
//! its initial positions ([`structural`]: directions with no stiffness, disconnected
//! parts, parts that no fixed node holds).

use crate::integrate::Method;
use crate::io::{InputWarning, Location};
use crate::network::Network;
use crate::physics::contact::{Obstacle, Shape};
use crate::physics::HessianMode;
use std::fmt;

/// Free nodes with a direction of no stiffness listed one by one; more are one warning.
pub const LISTED_SOFT_NODES: usize = 5;

/// One thing about a network that is accepted but probably not meant.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A located oddity in an input file: a spring joining two nodes that an earlier
    /// spring joins (allowed by `allow_duplicate_springs`), or a group of them ("and N
    /// more").
    Input(InputWarning),
    /// Nodes that no spring touches, all free or all fixed.
    SpringlessNodes {
        /// The nodes file and the line of the first such node.
        location: Location,
        /// Whether these nodes are fixed (else they fall freely).
        fixed: bool,
        /// How many there are.
        count: usize,
        /// The first few: node and its line in the nodes file.
        listed: Vec<(usize, usize)>,
    },
    /// A free node whose own stiffness block has a zero direction at t = 0 (no spring
    /// pulls it that way, e.g. a node between two collinear springs at rest).
    NoStiffness {
        /// The node.
        node: usize,
        /// The unit direction with no stiffness.
        direction: Vec<f64>,
    },
    /// More than [`LISTED_SOFT_NODES`] such nodes: one warning for all.
    NoStiffnessNodes {
        /// How many free nodes have a direction with no stiffness.
        count: usize,
        /// The first [`LISTED_SOFT_NODES`] of them.
        first: Vec<usize>,
        /// The direction of the first.
        direction: Vec<f64>,
    },
    /// The springs form several parts with no spring between them.
    DisconnectedParts {
        /// Each part's node count, by its smallest node.
        sizes: Vec<usize>,
    },
    /// Parts that no fixed node holds: they fall freely.
    UnheldParts {
        /// How many.
        count: usize,
        /// The smallest node of the first.
        first_node: usize,
    },
    /// Under the `static` method, parts that no fixed node holds but that their weight
    /// pushes onto an obstacle: it holds them along its normal only, and a static solve
    /// has no friction to hold them along its surface.
    UnheldOnObstacle {
        /// How many.
        count: usize,
        /// The smallest node of the first.
        first_node: usize,
        /// The obstacle the first falls onto.
        obstacle: usize,
    },
}

impl From<InputWarning> for Warning {
    fn from(warning: InputWarning) -> Self {
        Self::Input(warning)
    }
}

/// What a warning about directions with no stiffness means for a run.
const NO_STIFFNESS_CONSEQUENCE: &str = "no spring resists that motion until the springs \
    turn; a static (plain Newton) solve is singular there, and the step's inertia or \
    `static`'s regularisation carries it";

fn join<T: ToString>(items: &[T]) -> String {
    items
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

fn direction_text(direction: &[f64]) -> String {
    join(
        &direction
            .iter()
            .map(|c| format!("{c:.3}"))
            .collect::<Vec<_>>(),
    )
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Input(warning) => write!(f, "{warning}"),
            Self::SpringlessNodes {
                location,
                fixed,
                count,
                listed,
            } => {
                let mut nodes: Vec<String> = listed
                    .iter()
                    .map(|(node, line)| format!("{node} (line {line})"))
                    .collect();
                if *count > listed.len() {
                    nodes.push(format!("and {} more", count - listed.len()));
                }
                let consequence = if *fixed {
                    "they are fixed and take no part"
                } else {
                    "they fall freely under gravity"
                };
                write!(
                    f,
                    "{location}: {count} node(s) have no spring: {}; {consequence}",
                    nodes.join(", ")
                )
            }
            Self::NoStiffness { node, direction } => write!(
                f,
                "node {node} has no stiffness along ({}) at t = 0: {NO_STIFFNESS_CONSEQUENCE}",
                direction_text(direction)
            ),
            Self::NoStiffnessNodes {
                count,
                first,
                direction,
            } => write!(
                f,
                "{count} free nodes have a direction with no stiffness at t = 0 (nodes {}, …; \
                 node {} along ({})): {NO_STIFFNESS_CONSEQUENCE}",
                join(first),
                first.first().copied().unwrap_or_default(),
                direction_text(direction)
            ),
            Self::DisconnectedParts { sizes } => write!(
                f,
                "the springs form {} disconnected parts (of {} nodes)",
                sizes.len(),
                join(sizes)
            ),
            Self::UnheldParts { count, first_node } => write!(
                f,
                "{count} part(s) are tied to no fixed node (the one with node {first_node}): \
                 they fall freely, and have no static equilibrium"
            ),
            Self::UnheldOnObstacle {
                count,
                first_node,
                obstacle,
            } => write!(
                f,
                "{count} part(s) are tied to no fixed node (the one with node {first_node}) and \
                 rest on obstacle {obstacle} only: it holds them along its normal, but a static \
                 solve has no friction, so they have an equilibrium only where their weight \
                 pushes straight into the surface (a level floor, not the side of a ball)"
            ),
        }
    }
}

/// The structural warnings of `network` at its initial positions: free nodes with a
/// direction of no stiffness, then disconnected parts and parts no fixed node holds.
/// Nodes with no spring at all are the loader's [`Warning::SpringlessNodes`] (with their
/// lines), not repeated here. Without obstacles: [`structural_with`] has them.
pub fn structural(network: &Network) -> Vec<Warning> {
    structural_with(network, &[], Method::ImplicitEuler)
}

/// [`structural`] with `obstacles`: a part that its weight pushes onto one is held by it,
/// so no warning for a time method (its friction holds the part along the surface), and
/// [`Warning::UnheldOnObstacle`] for `static`.
pub fn structural_with(network: &Network, obstacles: &[Obstacle], method: Method) -> Vec<Warning> {
    let mut warnings = no_stiffness(network);
    warnings.extend(parts(network, obstacles, method));
    warnings
}

/// Each free node's own stiffness block (`dim × dim`, row-major, node after node) at
/// the initial positions, projected.
fn node_stiffness_blocks(network: &Network) -> Vec<f64> {
    fn add<const D: usize>(network: &Network, blocks: &mut [f64]) {
        let x = network.initial_positions();
        for s in network.springs() {
            let xi: &[f64; D] = x[s.i * D..s.i * D + D].try_into().expect("whole nodes");
            let xj: &[f64; D] = x[s.j * D..s.j * D + D].try_into().expect("whole nodes");
            let h = crate::physics::spring::hessian_block::<D>(
                s.stiffness,
                s.rest_length,
                xi,
                xj,
                HessianMode::Projected,
            );
            for n in [s.i, s.j] {
                // One bounds check a node: the block's length is known.
                let block = &mut blocks[n * D * D..][..D * D];
                for a in 0..D {
                    for b in 0..D {
                        block[a * D + b] += h[a][b];
                    }
                }
            }
        }
    }
    let dim = network.dim();
    let mut blocks = vec![0.0; network.node_count() * dim * dim];
    match dim {
        2 => add::<2>(network, &mut blocks),
        _ => add::<3>(network, &mut blocks),
    }
    blocks
}

/// Free nodes whose own stiffness block has a zero direction at t = 0, each with it.
fn soft_nodes(network: &Network) -> Vec<(usize, Vec<f64>)> {
    let dim = network.dim();
    let blocks = node_stiffness_blocks(network);
    let mut soft = Vec::new();
    for n in 0..network.node_count() {
        if network.fixed_nodes()[n] {
            continue;
        }
        let own = &blocks[n * dim * dim..][..dim * dim];
        let trace: f64 = (0..dim).map(|a| own[a * dim + a]).sum();
        if trace == 0.0 {
            continue; // no spring at all: a springless node, warned about by the loader
        }
        if clearly_stiff(own, dim, trace) {
            continue; // most nodes: no eigen-solve needed
        }
        let block = faer::Mat::<f64>::from_fn(dim, dim, |a, b| own[a * dim + b]);
        let Ok(eigen) = block.self_adjoint_eigen(faer::Side::Lower) else {
            continue;
        };
        if eigen.S().column_vector()[0] <= 1e-12 * trace {
            let u = eigen.U();
            soft.push((n, (0..dim).map(|a| u[(a, 0)] + 0.0).collect()));
        }
    }
    soft
}

/// Whether the symmetric `dim × dim` block `own` (trace `trace`) has its smallest
/// eigenvalue clearly above `soft_nodes`' threshold `1e-12 · trace`: a lower bound of it
/// (2D: the closed form `(a + c)/2 − √(((a − c)/2)² + b²)`; 3D: Gershgorin's
/// `minᵢ (aᵢᵢ − Σⱼ≠ᵢ |aᵢⱼ|)`) above `1e-10 · trace`, a margin far beyond any rounding,
/// so the eigen-solve it saves would have found nothing.
fn clearly_stiff(own: &[f64], dim: usize, trace: f64) -> bool {
    let lower = if dim == 2 {
        let (a, b, c) = (own[0], 0.5 * (own[1] + own[2]), own[3]);
        0.5 * (a + c) - (0.5 * (a - c)).hypot(b)
    } else {
        (0..dim)
            .map(|r| {
                let off: f64 = (0..dim)
                    .filter(|&k| k != r)
                    .map(|k| own[r * dim + k].abs())
                    .sum();
                own[r * dim + r] - off
            })
            .fold(f64::INFINITY, f64::min)
    };
    lower > 1e-10 * trace
}

/// [`soft_nodes`] as warnings: one each, or one for all beyond [`LISTED_SOFT_NODES`].
fn no_stiffness(network: &Network) -> Vec<Warning> {
    let mut soft = soft_nodes(network);
    if soft.len() <= LISTED_SOFT_NODES {
        return soft
            .into_iter()
            .map(|(node, direction)| Warning::NoStiffness { node, direction })
            .collect();
    }
    let first = soft
        .iter()
        .take(LISTED_SOFT_NODES)
        .map(|(n, _)| *n)
        .collect();
    vec![Warning::NoStiffnessNodes {
        count: soft.len(),
        first,
        direction: std::mem::take(&mut soft[0].1),
    }]
}

/// The parts the springs join nodes into: each node's part (named by its smallest
/// node), whether the node has a spring, and, by part, whether a fixed node holds it.
struct Parts {
    part: Vec<usize>,
    has_spring: Vec<bool>,
    held: Vec<bool>,
    size: Vec<usize>,
}

impl Parts {
    fn of(network: &Network) -> Self {
        let n = network.node_count();
        let mut has_spring = vec![false; n];
        for s in network.springs() {
            has_spring[s.i] = true;
            has_spring[s.j] = true;
        }
        let mut size = vec![0usize; n];
        let mut held = vec![false; n];
        let part = network.parts(|_| true);
        for (node, &r) in part.iter().enumerate() {
            size[r] += 1;
            held[r] |= network.fixed_nodes()[node];
        }
        Self {
            part,
            has_spring,
            held,
            size,
        }
    }

    /// The parts with springs, by their smallest node.
    fn roots(&self) -> Vec<usize> {
        (0..self.part.len())
            .filter(|&r| self.part[r] == r && self.has_spring[r])
            .collect()
    }
}

/// The nodes of each part that no fixed node holds (free nodes with no spring are parts
/// of one node), smallest node first: they have no static equilibrium.
pub fn unheld_parts(network: &Network) -> Vec<Vec<usize>> {
    let parts = Parts::of(network);
    let mut nodes: Vec<Vec<usize>> = vec![Vec::new(); parts.part.len()];
    for (node, &r) in parts.part.iter().enumerate() {
        if !parts.held[r] {
            nodes[r].push(node);
        }
    }
    nodes.retain(|part| !part.is_empty());
    nodes
}

/// The first of `obstacles` that the part of `nodes` falls onto under its weight (the
/// sum of its external forces, gravity): a plane it falls towards, or a sphere in the path
/// of one of its nodes. `None` for a weightless part.
pub fn obstacle_below(network: &Network, nodes: &[usize], obstacles: &[Obstacle]) -> Option<usize> {
    let dim = network.dim();
    let mut weight = [0.0; 3];
    for &node in nodes {
        for (a, w) in weight.iter_mut().enumerate().take(dim) {
            *w += network.external_force(node * dim + a);
        }
    }
    let weight = &weight[..dim];
    let size = weight.iter().map(|w| w * w).sum::<f64>().sqrt();
    if !(size > 0.0 && size.is_finite()) {
        return None;
    }
    let mut down = [0.0; 3];
    for (d, w) in down.iter_mut().zip(weight) {
        *d = w / size;
    }
    let x = network.initial_positions();
    obstacles.iter().position(|o| match &o.shape {
        Shape::Plane { normal, .. } => {
            normal.iter().zip(&down).map(|(n, d)| n * d).sum::<f64>() < 0.0
        }
        Shape::Sphere { center, radius } => nodes.iter().any(|&node| {
            // The ray x + t·down, t > 0, meets the sphere: its closest approach to the
            // centre is ahead and within the radius.
            let mut y = [0.0; 3];
            for (a, y) in y.iter_mut().enumerate().take(dim) {
                *y = x[node * dim + a] - center[a];
            }
            let along: f64 = y.iter().zip(&down).map(|(y, d)| y * d).sum();
            let across = y.iter().map(|y| y * y).sum::<f64>() - along * along;
            along < 0.0 && across < radius * radius
        }),
    })
}

/// Disconnected parts and parts that no fixed node holds (nodes with no spring are no
/// part), those that fall onto one of `obstacles` apart ([`structural`]).
fn parts(network: &Network, obstacles: &[Obstacle], method: Method) -> Vec<Warning> {
    let parts = Parts::of(network);
    let roots = parts.roots();
    let mut warnings = Vec::new();
    if roots.len() > 1 {
        warnings.push(Warning::DisconnectedParts {
            sizes: roots.iter().map(|&r| parts.size[r]).collect(),
        });
    }
    let loose: Vec<usize> = roots.iter().copied().filter(|&r| !parts.held[r]).collect();
    let mut falling = Vec::new();
    let mut resting = Vec::new();
    if obstacles.is_empty() {
        falling = loose;
    } else {
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); parts.part.len()];
        for (node, &root) in parts.part.iter().enumerate() {
            if !parts.held[root] {
                members[root].push(node);
            }
        }
        for root in loose {
            match obstacle_below(network, &members[root], obstacles) {
                Some(obstacle) => resting.push((root, obstacle)),
                None => falling.push(root),
            }
        }
    }
    if let Some(&first_node) = falling.first() {
        warnings.push(Warning::UnheldParts {
            count: falling.len(),
            first_node,
        });
    }
    if let (Some(&(first_node, obstacle)), Method::Static) = (resting.first(), method) {
        warnings.push(Warning::UnheldOnObstacle {
            count: resting.len(),
            first_node,
            obstacle,
        });
    }
    warnings
}
