//! Node renumbering for locality: an order of the nodes along a space-filling (Morton,
//! Z-order) curve through their initial positions, built once, so that the node blocks of
//! [`super::gather`] are compact patches of the network and a block's springs read
//! positions that lie close together in memory.
//!
//! The explicit integrators step in this order and write every state back in the user's
//! numbering ([`crate::integrate::Explicit`]); a node still sums its springs' forces in
//! the user's spring order, so the results are bit-identical to an unrenumbered run.
//! Networks numbered well already (generated sheets, row by row) keep their numbering:
//! [`NodeOrder::Auto`] renumbers only when the user's numbering would make the blocks
//! recompute many springs twice ([`Renumbering::if_it_pays`]).

use crate::network::Network;

/// Which node order an explicit integrator steps in.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub enum NodeOrder {
    /// The Morton order where it pays ([`Renumbering::if_it_pays`]), else the user's.
    #[default]
    Auto,
    /// Always the user's numbering.
    AsGiven,
    /// Always the Morton order.
    Spatial,
}

/// A renumbering of the nodes: `new_of[user] = internal`, `old_of[internal] = user`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Renumbering {
    /// Internal index of each user node.
    pub new_of: Vec<u32>,
    /// User index of each internal node.
    pub old_of: Vec<u32>,
}

/// Spring records per spring (the springs counted in two blocks, plus one) above which
/// [`NodeOrder::Auto`] tries the Morton order: a row-numbered sheet has 1.05–1.15, a
/// randomly numbered network nearly 2.
pub const RENUMBER_ABOVE_RECORDS_PER_SPRING: f64 = 1.3;

impl Renumbering {
    /// The order of `network`'s nodes along the Morton curve through their initial
    /// positions (ties, such as coincident nodes, in user order); `None` when its node
    /// indices do not fit `u32`.
    pub fn spatial(network: &Network) -> Option<Self> {
        let nodes = network.node_count();
        u32::try_from(nodes).ok()?;
        let dim = network.dim();
        let x = network.initial_positions();
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        for p in x.chunks_exact(dim) {
            for a in 0..dim {
                low[a] = low[a].min(p[a]);
                high[a] = high[a].max(p[a]);
            }
        }
        // 31 bits per axis in 2D, 21 in 3D: the key fits a u64.
        let bits = if dim == 2 { 31 } else { 21 };
        let cells = ((1u64 << bits) - 1) as f64;
        let mut keyed: Vec<(u64, u32)> = x
            .chunks_exact(dim)
            .enumerate()
            .map(|(n, p)| {
                let mut key = 0u64;
                for a in 0..dim {
                    let extent = high[a] - low[a];
                    let cell = if extent > 0.0 && extent.is_finite() {
                        ((p[a] - low[a]) / extent * cells).clamp(0.0, cells) as u64
                    } else {
                        0
                    };
                    key |= spread(cell, dim) << a;
                }
                (key, n as u32)
            })
            .collect();
        keyed.sort_unstable();
        let old_of: Vec<u32> = keyed.into_iter().map(|(_, n)| n).collect();
        let mut new_of = vec![0u32; nodes];
        for (new, &old) in old_of.iter().enumerate() {
            new_of[old as usize] = new as u32;
        }
        Some(Self { new_of, old_of })
    }

    /// The renumbering `order` asks for on `network`: `Auto` computes the Morton order
    /// only when the user's numbering gives more than
    /// [`RENUMBER_ABOVE_RECORDS_PER_SPRING`] records per spring in blocks of
    /// `block_nodes`, and keeps it only if it needs at most 80 % of those records.
    pub fn for_order(network: &Network, order: NodeOrder, block_nodes: usize) -> Option<Self> {
        match order {
            NodeOrder::AsGiven => None,
            NodeOrder::Spatial => Self::spatial(network),
            NodeOrder::Auto => Self::if_it_pays(network, block_nodes),
        }
    }

    /// See [`Self::for_order`] (`Auto`).
    pub fn if_it_pays(network: &Network, block_nodes: usize) -> Option<Self> {
        let springs = network.springs().len().max(1) as f64;
        let given = block_records(network, block_nodes, None);
        if (given as f64) / springs <= RENUMBER_ABOVE_RECORDS_PER_SPRING {
            return None;
        }
        let spatial = Self::spatial(network)?;
        let renumbered = block_records(network, block_nodes, Some(&spatial.new_of));
        (renumbered as f64 <= 0.8 * given as f64).then_some(spatial)
    }
}

/// Spring records that node blocks of `block_nodes` consecutive nodes hold (a spring
/// whose ends lie in two blocks counts twice), with the nodes numbered by `new_of`.
pub fn block_records(network: &Network, block_nodes: usize, new_of: Option<&[u32]>) -> usize {
    let block = |n: usize| new_of.map_or(n, |m| m[n] as usize) / block_nodes;
    network
        .springs()
        .iter()
        .map(|s| 1 + usize::from(block(s.i) != block(s.j)))
        .sum()
}

/// The bits of `cell` spread `dim` apart (bit `b` to bit `dim · b`).
fn spread(cell: u64, dim: usize) -> u64 {
    let mut out = 0u64;
    for b in 0..(64 / dim) {
        out |= ((cell >> b) & 1) << (dim * b);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_order_of_a_two_by_two_square_is_the_z() {
        // Nodes numbered 0 (1,1), 1 (0,0), 2 (1,0), 3 (0,1): Z order is (0,0) (1,0) (0,1) (1,1).
        let network = Network::new(
            2,
            vec![1.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
            &[(0, 1, 1.0), (2, 3, 1.0)],
            vec![1.0; 4],
            &[],
            vec![0.0, 0.0],
        )
        .unwrap();
        let order = Renumbering::spatial(&network).unwrap();
        assert_eq!(order.old_of, vec![1, 2, 3, 0]);
        assert_eq!(order.new_of, vec![3, 0, 1, 2]);
    }
}
