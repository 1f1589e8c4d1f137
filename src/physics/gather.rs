//! The elastic gradient `∇E(x)` made for the memory system: parallel at any size, with no
//! atomics, and bit-identical for any thread count by construction.
//!
//! The nodes are cut into blocks of consecutive nodes, [`ParallelGradient::block_nodes`]
//! each, a size that depends on the network only. Each block keeps, in spring order, the
//! springs with an end among its nodes, as structure of arrays (`u32` node indices,
//! axial stiffness `k/l`, rest length `l`). One task per block computes those springs'
//! forces `fₛ = k ε u = (k/l)(1 − l/L) d` ([`spring::gradient_with_axial`], [`LANES`]
//! springs at a time in packed arithmetic: a square root and a division a spring)
//! and adds them into its own nodes only (`+fₛ` at `i`, `−fₛ` at `j`): a gather over the
//! node → spring adjacency, with the force computed in place. A spring whose ends lie in
//! two blocks is computed by both (on a row-numbered sheet 5–15 % of the springs).
//!
//! No node is written by two tasks, so the result cannot depend on the threads. Every
//! node sums its springs' forces in spring order from zero, the order in which the serial
//! scatter [`add_elastic_gradient`](super::assembly::add_elastic_gradient) adds into a
//! zeroed gradient, with the same arithmetic (the `k/l` stored here is the quotient
//! [`spring::gradient`] computes): the two are
//! bit-identical, and so are the explicit integrators' fused step (which updates each
//! block's nodes right after its gradient, [`ParallelGradient::block_gradient`]) and
//! Newton's residual.
//!
//! Spring parameters that change in time (actuated rest lengths, broken springs'
//! stiffness 0) reach the packed copies, `k/l` recomputed, through
//! [`ParallelGradient::refresh_springs`]: one pass over the records, no adjacency
//! rebuilt. The node ends of a spring must not change (that needs
//! [`ParallelGradient::new`]).

use super::spring;
use crate::network::Network;
use rayon::prelude::*;

/// Springs computed together: their lane-wise arithmetic (the division and the square
/// root that bound it) compiles to packed SSE2/AVX instructions.
pub const LANES: usize = 4;

/// Spring records (springs, plus those counted in two blocks) from which the blocks run on
/// rayon's threads ([`ParallelGradient::runs_in_parallel`]): a 50 × 50 shear sheet has
/// 9,702 springs, the 20 × 20 sheet of the allocation test 1,482.
pub const PARALLEL_MIN_RECORDS: usize = 4096;

/// The elastic gradient by node blocks (module docs): the blocks' spring data and the
/// block size, built once.
#[derive(Clone, Debug)]
pub struct ParallelGradient {
    dim: usize,
    nodes: usize,
    springs: usize,
    block_nodes: usize,
    /// Block `b`'s springs are `block_offsets[b]..block_offsets[b + 1]` of the arrays below.
    block_offsets: Vec<usize>,
    first: Vec<u32>,
    second: Vec<u32>,
    /// `k/l` (N/m), [`spring::gradient_with_axial`]'s `axial`: stored so that a gradient
    /// takes one division a spring, not two.
    axial: Vec<f64>,
    rest_length: Vec<f64>,
    /// The record's spring in [`Network::springs`] (for [`Self::refresh_springs`]).
    spring: Vec<u32>,
    /// Each spring's records (the second [`NO_RECORD`] when it has one): for
    /// [`Self::refresh_some_springs`].
    records: Vec<[u32; 2]>,
}

/// No second record (a spring within one block).
const NO_RECORD: u32 = u32::MAX;

impl ParallelGradient {
    /// A `ParallelGradient` for `network`; `None` only when its node indices do not fit
    /// `u32` (then callers use the serial scatter, which gives the same bits).
    pub fn for_network(network: &Network) -> Option<Self> {
        u32::try_from(network.node_count())
            .is_ok()
            .then(|| Self::new(network))
    }

    /// The node blocks of `network`. Panics if its node indices do not fit `u32` (see
    /// [`Self::for_network`]).
    pub fn new(network: &Network) -> Self {
        Self::renumbered(network, None)
    }

    /// The node blocks of `network` with its nodes numbered by `new_of` (internal index
    /// of each user node, [`super::renumber::Renumbering`]; `None`: as given). Positions
    /// and gradients are then in the internal numbering; the springs keep their order, so
    /// each node's gradient has the same bits in either numbering. Panics if the node
    /// indices do not fit `u32`.
    pub fn renumbered(network: &Network, new_of: Option<&[u32]>) -> Self {
        let nodes = network.node_count();
        assert!(u32::try_from(nodes).is_ok(), "node indices must fit u32");
        let block_nodes = block_size(nodes);
        let blocks = nodes.div_ceil(block_nodes);
        let springs = network.springs();
        let index = |n: usize| new_of.map_or(n, |m| m[n] as usize);
        let mut counts = vec![0usize; blocks + 1];
        for s in springs {
            let (bi, bj) = (index(s.i) / block_nodes, index(s.j) / block_nodes);
            counts[bi + 1] += 1;
            if bj != bi {
                counts[bj + 1] += 1;
            }
        }
        for b in 0..blocks {
            counts[b + 1] += counts[b];
        }
        let total = counts[blocks];
        let mut next = counts.clone();
        let (mut first, mut second) = (vec![0u32; total], vec![0u32; total]);
        let (mut axial, mut rest_length) = (vec![0.0; total], vec![0.0; total]);
        let mut spring = vec![0u32; total];
        assert!(u32::try_from(total).is_ok(), "spring records must fit u32");
        let mut records = vec![[NO_RECORD; 2]; springs.len()];
        for (number, s) in springs.iter().enumerate() {
            let (i, j) = (index(s.i), index(s.j));
            let (bi, bj) = (i / block_nodes, j / block_nodes);
            for (slot, b) in [bi, bj]
                .into_iter()
                .take(if bi == bj { 1 } else { 2 })
                .enumerate()
            {
                let at = next[b];
                records[number][slot] = at as u32;
                first[at] = i as u32;
                second[at] = j as u32;
                axial[at] = s.stiffness / s.rest_length;
                rest_length[at] = s.rest_length;
                spring[at] = u32::try_from(number).expect("spring indices fit u32");
                next[b] += 1;
            }
        }
        Self {
            dim: network.dim(),
            nodes,
            springs: springs.len(),
            block_nodes,
            block_offsets: counts,
            first,
            second,
            axial,
            rest_length,
            spring,
            records,
        }
    }

    /// Copies every spring's stiffness (N) and rest length (m) from `network` into the
    /// packed records (as `k/l` and `l`): the hook for spring parameters that change in
    /// time (actuators, broken springs). O(records), no allocation, parallel over the
    /// records from [`PARALLEL_MIN_RECORDS`]; a fraction of a gradient's cost (a
    /// division a record, as the gradient, which adds a square root). `network` must be
    /// the one this kernel was built for, with the same springs between the same nodes
    /// (only `stiffness` and `rest_length` may differ).
    pub fn refresh_springs(&mut self, network: &Network) {
        let springs = network.springs();
        assert_eq!(
            (springs.len(), network.node_count()),
            (self.springs, self.nodes),
            "the network this kernel was built for"
        );
        let copy = |((axial, l), &s): ((&mut f64, &mut f64), &u32)| {
            let s = &springs[s as usize];
            *axial = s.stiffness / s.rest_length;
            *l = s.rest_length;
        };
        if self.spring.len() >= PARALLEL_MIN_RECORDS && rayon::current_num_threads() > 1 {
            self.axial
                .par_iter_mut()
                .zip(self.rest_length.par_iter_mut())
                .zip(self.spring.par_iter())
                .for_each(copy);
        } else {
            self.axial
                .iter_mut()
                .zip(self.rest_length.iter_mut())
                .zip(self.spring.iter())
                .for_each(copy);
        }
    }

    /// Copies the stiffness (N) and rest length (m) of each spring of `springs` (indices
    /// into [`Network::springs`]) from `network` into its packed records: what
    /// [`Self::refresh_springs`] does when only these springs changed, in O(their count)
    /// (actuated springs, springs just broken). Same conditions on `network`.
    pub fn refresh_some_springs(
        &mut self,
        network: &Network,
        springs: &mut dyn Iterator<Item = usize>,
    ) {
        let all = network.springs();
        assert_eq!(
            (all.len(), network.node_count()),
            (self.springs, self.nodes),
            "the network this kernel was built for"
        );
        for index in springs {
            let s = &all[index];
            for &record in &self.records[index] {
                if record != NO_RECORD {
                    self.axial[record as usize] = s.stiffness / s.rest_length;
                    self.rest_length[record as usize] = s.rest_length;
                }
            }
        }
    }

    /// Nodes per block (the last block may hold fewer): `D ·` this many DOFs is the chunk
    /// of a DOF vector that [`Self::block_gradient`] fills.
    pub fn block_nodes(&self) -> usize {
        self.block_nodes
    }

    /// Spring records over all blocks: the springs plus those counted twice.
    pub fn spring_records(&self) -> usize {
        self.first.len()
    }

    /// Whether the blocks go to rayon's threads: from [`PARALLEL_MIN_RECORDS`] spring
    /// records and two blocks, when the pool has two threads or more. Otherwise the
    /// calling thread takes them in turn (the same bits; a hand-over to the pool would
    /// cost more than such a network's whole gradient, and a pool of one thread only
    /// adds the hand-over to its thread to every pass: −8 % CPU time a step on a
    /// 10⁴-spring sheet without it).
    pub fn runs_in_parallel(&self) -> bool {
        self.first.len() >= PARALLEL_MIN_RECORDS
            && self.block_offsets.len() > 2
            && rayon::current_num_threads() > 1
    }

    /// Writes `∇E(x)` (N) into `gradient` (all DOFs), one task per block.
    pub fn compute(&mut self, network: &Network, x: &[f64], gradient: &mut [f64]) {
        assert_eq!(network.dim(), self.dim);
        match self.dim {
            2 => self.gradient_into::<2>(x, gradient),
            _ => self.gradient_into::<3>(x, gradient),
        }
    }

    /// [`Self::compute`] in dimension `D`, with positions and gradient in this kernel's
    /// numbering.
    pub fn gradient_into<const D: usize>(&self, x: &[f64], gradient: &mut [f64]) {
        let chunk = self.block_nodes * D;
        if self.runs_in_parallel() {
            gradient
                .par_chunks_mut(chunk)
                .enumerate()
                .for_each(|(block, out)| self.block_gradient::<D>(block, x, out));
        } else {
            for (block, out) in gradient.chunks_mut(chunk).enumerate() {
                self.block_gradient::<D>(block, x, out);
            }
        }
    }

    /// Writes `∂E/∂x` (N) of block `block`'s nodes at positions `x` (all DOFs, m) into
    /// `out` (their DOFs: chunk `block` of a DOF vector cut every `D · block_nodes`).
    pub fn block_gradient<const D: usize>(&self, block: usize, x: &[f64], out: &mut [f64]) {
        assert_eq!(D, self.dim);
        assert_eq!(x.len(), self.nodes * D, "positions of every node");
        let low = block * self.block_nodes;
        assert_eq!(
            out.len(),
            self.block_nodes.min(self.nodes - low) * D,
            "the block's DOFs"
        );
        out.fill(0.0);
        let range = self.block_offsets[block]..self.block_offsets[block + 1];
        let (first, second) = (&self.first[range.clone()], &self.second[range.clone()]);
        let (axial, rest_length) = (&self.axial[range.clone()], &self.rest_length[range]);
        let x = as_nodes::<D>(x);
        let out = as_nodes_mut::<D>(out);
        // `n − low` wraps to a huge value below the block: one comparison tests both ends.
        let mut add = |n: u32, f: &[f64; D], sign: f64| {
            if let Some(node) = out.get_mut((n as usize).wrapping_sub(low)) {
                for a in 0..D {
                    // `+ (−1 · f)` is `− f` to the bit.
                    node[a] += sign * f[a];
                }
            }
        };
        let full = first.len() / LANES * LANES;
        for (((i, j), axial), l) in first[..full]
            .chunks_exact(LANES)
            .zip(second[..full].chunks_exact(LANES))
            .zip(axial[..full].chunks_exact(LANES))
            .zip(rest_length[..full].chunks_exact(LANES))
        {
            let (i, j): (&[u32; LANES], &[u32; LANES]) =
                (i.try_into().expect("LANES"), j.try_into().expect("LANES"));
            let (axial, l): (&[f64; LANES], &[f64; LANES]) = (
                axial.try_into().expect("LANES"),
                l.try_into().expect("LANES"),
            );
            let f = lane_forces::<D>(x, i, j, axial, l);
            for lane in 0..LANES {
                let f: [f64; D] = std::array::from_fn(|a| f[a][lane]);
                add(i[lane], &f, 1.0);
                add(j[lane], &f, -1.0);
            }
        }
        for (((&i, &j), &axial), &l) in first[full..]
            .iter()
            .zip(&second[full..])
            .zip(&axial[full..])
            .zip(&rest_length[full..])
        {
            let f = spring::gradient_with_axial::<D>(axial, l, &x[i as usize], &x[j as usize]);
            add(i, &f, 1.0);
            add(j, &f, -1.0);
        }
    }
}

/// [`spring::gradient_with_axial`] of `LANES` springs (axial stiffnesses `axial`),
/// lane by lane (`d = xᵢ − xⱼ`, `L = |d|`, `(k/l)(1 − l/L) d`, the same operations in the
/// same order): each line is one packed operation on all lanes, so the division and the
/// square root that bound the kernel go through the divider two (SSE2) or four (AVX) at
/// a time. Returns the force components `[a][lane]`.
#[inline(always)]
fn lane_forces<const D: usize>(
    x: &[[f64; D]],
    i: &[u32; LANES],
    j: &[u32; LANES],
    axial: &[f64; LANES],
    l: &[f64; LANES],
) -> [[f64; LANES]; D] {
    let mut d = [[0.0; LANES]; D];
    for lane in 0..LANES {
        let (xi, xj) = (&x[i[lane] as usize], &x[j[lane] as usize]);
        for a in 0..D {
            d[a][lane] = xi[a] - xj[a];
        }
    }
    let mut length = [0.0; LANES];
    for da in &d {
        for lane in 0..LANES {
            length[lane] += da[lane] * da[lane];
        }
    }
    let scale = lane_scales(&length, axial, l);
    for da in &mut d {
        for lane in 0..LANES {
            da[lane] *= scale[lane];
        }
    }
    d
}

/// [`spring::force_scale`] `(k/l)(1 − l/L)` with `L = √length_squared`,
/// for each lane: packed SSE2 two lanes at a time where LLVM's cost model would keep it
/// scalar; the packed square root and division round exactly as the scalar ones.
#[inline(always)]
fn lane_scales(
    length_squared: &[f64; LANES],
    axial: &[f64; LANES],
    l: &[f64; LANES],
) -> [f64; LANES] {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: the function only needs SSE2, which this build targets (the cfg above).
    unsafe {
        lane_scales_sse2(length_squared, axial, l)
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    std::array::from_fn(|lane| {
        spring::force_scale(axial[lane], l[lane], length_squared[lane].sqrt())
    })
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[target_feature(enable = "sse2")]
#[inline]
fn lane_scales_sse2(
    length_squared: &[f64; LANES],
    axial: &[f64; LANES],
    l: &[f64; LANES],
) -> [f64; LANES] {
    use std::arch::x86_64::{
        _mm_cvtsd_f64, _mm_div_pd, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_sqrt_pd, _mm_sub_pd,
        _mm_unpackhi_pd,
    };
    let pair = |a: usize| {
        let length = _mm_sqrt_pd(_mm_set_pd(length_squared[a + 1], length_squared[a]));
        let ratio = _mm_div_pd(_mm_set_pd(l[a + 1], l[a]), length);
        let scale = _mm_mul_pd(
            _mm_set_pd(axial[a + 1], axial[a]),
            _mm_sub_pd(_mm_set1_pd(1.0), ratio),
        );
        [
            _mm_cvtsd_f64(scale),
            _mm_cvtsd_f64(_mm_unpackhi_pd(scale, scale)),
        ]
    };
    let ([s0, s1], [s2, s3]) = (pair(0), pair(2));
    [s0, s1, s2, s3]
}

/// `values` (a DOF vector's slice, whole nodes) as one `[f64; D]` a node, so that a
/// node's coordinates cost one bounds check (what `slice::as_chunks` does from Rust
/// 1.88; this crate supports 1.85).
fn as_nodes<const D: usize>(values: &[f64]) -> &[[f64; D]] {
    assert!(D > 0 && values.len() % D == 0, "whole nodes");
    // SAFETY: `[f64; D]` has the layout of `D` consecutive `f64`s (size `D · 8`, the
    // alignment of `f64`), and `values` holds `len / D` of them exactly (asserted).
    unsafe { std::slice::from_raw_parts(values.as_ptr().cast(), values.len() / D) }
}

/// [`as_nodes`] of a mutable slice.
fn as_nodes_mut<const D: usize>(values: &mut [f64]) -> &mut [[f64; D]] {
    assert!(D > 0 && values.len() % D == 0, "whole nodes");
    // SAFETY: as in `as_nodes`; the result borrows `values` mutably, so it is the only
    // access to that memory while it lives.
    unsafe { std::slice::from_raw_parts_mut(values.as_mut_ptr().cast(), values.len() / D) }
}

/// Nodes per block for a network of `nodes` nodes: about 32 blocks (so that two or more
/// threads share the work evenly from 1e4 springs up), between 256 and 8,192 nodes (a
/// block's DOFs stay in the L2 cache, and few springs straddle two blocks).
pub fn block_size(nodes: usize) -> usize {
    nodes.div_ceil(32).clamp(256, 8192)
}
