//! Global energy, gradient and sparse Hessian of a network.
//!
//! The Hessian is stored as the lower triangle of a CSC matrix over the free DOFs. Its
//! pattern is built once ([`HessianPattern::new`]); every spring keeps the slots its
//! entries add into, so refilling the values ([`HessianPattern::fill`]) is a single pass
//! over the springs with no search and no allocation.

use super::spring::{self, HessianMode};
use crate::network::{Network, Spring, FIXED_DOF};
use faer::sparse::SymbolicSparseColMatRef;

/// Marks a local entry of a spring that lands in the upper triangle or on a fixed DOF.
const NO_SLOT: u32 = u32::MAX;

#[inline(always)]
fn node<const D: usize>(x: &[f64], n: usize) -> &[f64; D] {
    x[n * D..n * D + D]
        .try_into()
        .expect("position vector holds whole nodes")
}

/// Calls `f::<2>` or `f::<3>` according to the network's dimension.
macro_rules! by_dim {
    ($network:expr, $f:ident($($arg:expr),*)) => {
        match $network.dim() {
            2 => $f::<2>($($arg),*),
            _ => $f::<3>($($arg),*),
        }
    };
}

/// Elastic energy `Σ ½ k l ε²` of all springs at positions `x` (J).
pub fn elastic_energy(network: &Network, x: &[f64]) -> f64 {
    fn inner<const D: usize>(network: &Network, x: &[f64]) -> f64 {
        network
            .springs()
            .iter()
            .map(|s| spring::energy::<D>(s.stiffness, s.rest_length, node(x, s.i), node(x, s.j)))
            .sum()
    }
    by_dim!(network, inner(network, x))
}

/// Springs summed serially at the leaves of [`elastic_energy_in_chunks`].
const ENERGY_CHUNK: usize = 16_384;

/// Springs whose energies [`lane_energies`] computes together.
const LANES: usize = 4;

/// [`spring::energy`] of each of `LANES` springs at `x`, with the same operations in the
/// same order (`ε = √(Σ dₐ²) / l − 1`, `½ k l ε²`); the square roots and the divisions
/// go through the divider two at a time ([`spring::lengths_over`]), which round as the
/// scalar ones do, so the same bits.
#[inline(always)]
fn lane_energies<const D: usize>(group: &[Spring], x: &[f64]) -> [f64; LANES] {
    let group: &[Spring; LANES] = group.try_into().expect("LANES springs");
    let length_squared = group.map(|s| {
        let (xi, xj) = (node::<D>(x, s.i), node::<D>(x, s.j));
        let mut sum = 0.0;
        for a in 0..D {
            let d = xi[a] - xj[a];
            sum += d * d;
        }
        sum
    });
    let ratios = spring::lengths_over(&length_squared, &group.map(|s| s.rest_length));
    std::array::from_fn(|lane| {
        let (s, eps) = (&group[lane], ratios[lane] - 1.0);
        0.5 * s.stiffness * s.rest_length * eps * eps
    })
}

/// Springs from which [`elastic_energy_in_chunks`] sums its halves on rayon's threads
/// (when the pool has two or more).
pub const PARALLEL_ENERGY_SPRINGS: usize = 4 * ENERGY_CHUNK;

/// The elastic energy `Σ ½ k l ε²` (J) at `x` like [`elastic_energy`], on rayon's threads:
/// the springs are halved (at multiples of 16,384) down to leaves summed in spring
/// order, and each pair of halves is added left + right. The tree depends only on the
/// spring count, so the result has the same bits for any thread count (not always those
/// of `elastic_energy`'s one serial sum). No allocation.
pub fn elastic_energy_in_chunks(network: &Network, x: &[f64]) -> f64 {
    fn inner<const D: usize>(springs: &[Spring], x: &[f64], parallel: bool) -> f64 {
        if springs.len() <= ENERGY_CHUNK {
            // The energies of `LANES` springs at a time (their square roots and divisions
            // packed), summed one by one in spring order: the sum of `spring::energy`.
            let packed = springs.len() / LANES * LANES;
            let (groups, rest) = springs.split_at(packed);
            return groups
                .chunks_exact(LANES)
                .flat_map(|group| lane_energies::<D>(group, x))
                .chain(rest.iter().map(|s| {
                    spring::energy::<D>(s.stiffness, s.rest_length, node(x, s.i), node(x, s.j))
                }))
                .sum();
        }
        let middle = springs.len().div_ceil(2 * ENERGY_CHUNK) * ENERGY_CHUNK;
        let (left, right) = springs.split_at(middle);
        let (left, right) = if parallel {
            rayon::join(|| inner::<D>(left, x, true), || inner::<D>(right, x, true))
        } else {
            (inner::<D>(left, x, false), inner::<D>(right, x, false))
        };
        left + right
    }
    let springs = network.springs();
    // One thread: the same tree on the calling thread, with no hand-over to the pool.
    let parallel = springs.len() >= PARALLEL_ENERGY_SPRINGS && rayon::current_num_threads() > 1;
    by_dim!(network, inner(springs, x, parallel))
}

/// Gravitational potential energy `−Σ m g·x` of all nodes at positions `x` (J).
///
/// `0 − Σ` rather than `−Σ`: the same value, but a weightless network's `0 · x` terms
/// sum to `−0` or `0`, and `energy.csv` would print `-0` where there is no energy.
///
/// The terms are [`Network::external_force`]`(dof) · x[dof]` in DOF order, with the
/// dimension known at compile time (no division by it for every DOF).
pub fn gravity_energy(network: &Network, x: &[f64]) -> f64 {
    fn inner<const D: usize>(network: &Network, x: &[f64]) -> f64 {
        let g: [f64; D] = network.gravity().try_into().expect("D components");
        let masses = &network.dof_masses()[..x.len()];
        0.0 - (0..x.len())
            .map(|dof| masses[dof] * g[dof % D] * x[dof])
            .sum::<f64>()
    }
    by_dim!(network, inner(network, x))
}

/// Adds the gradient of the elastic energy, `∂E/∂x` (N), to `gradient` (all DOFs).
pub fn add_elastic_gradient(network: &Network, x: &[f64], gradient: &mut [f64]) {
    fn inner<const D: usize>(network: &Network, x: &[f64], gradient: &mut [f64]) {
        for s in network.springs() {
            let g = spring::gradient::<D>(s.stiffness, s.rest_length, node(x, s.i), node(x, s.j));
            for a in 0..D {
                gradient[s.i * D + a] += g[a];
                gradient[s.j * D + a] -= g[a];
            }
        }
    }
    by_dim!(network, inner(network, x, gradient))
}

pub use super::gather::ParallelGradient;

/// `∇E(x)` (N) into `gradient` (all DOFs): with `parallel` (the gather on rayon's
/// threads, [`ParallelGradient::for_network`]) when there is one, else by
/// [`add_elastic_gradient`]; the two give the same bits (see [`super::gather`]).
pub fn elastic_gradient(
    parallel: &mut Option<ParallelGradient>,
    network: &Network,
    x: &[f64],
    gradient: &mut [f64],
) {
    match parallel {
        Some(p) => p.compute(network, x, gradient),
        None => {
            gradient.fill(0.0);
            add_elastic_gradient(network, x, gradient);
        }
    }
}

/// Refreshes `parallel`'s packed spring parameters from `network` after its stiffnesses or
/// rest lengths changed ([`ParallelGradient::refresh_springs`]); the serial scatter reads
/// the network directly and needs nothing.
pub fn refresh_springs(parallel: &mut Option<ParallelGradient>, network: &Network) {
    if let Some(p) = parallel {
        p.refresh_springs(network);
    }
}

/// Adds `∇²E(x) z` (N) to `product` (all DOFs), the springs' Hessian in `mode` applied to
/// `z` (all DOFs, m) spring by spring, with no matrix formed. Entries of fixed DOFs in
/// `z` should be 0 to apply the free-DOF Hessian.
pub fn add_hessian_product(
    network: &Network,
    x: &[f64],
    mode: HessianMode,
    z: &[f64],
    product: &mut [f64],
) {
    fn inner<const D: usize>(
        network: &Network,
        x: &[f64],
        mode: HessianMode,
        z: &[f64],
        product: &mut [f64],
    ) {
        for s in network.springs() {
            let h = spring::hessian_block::<D>(
                s.stiffness,
                s.rest_length,
                node(x, s.i),
                node(x, s.j),
                mode,
            );
            let (zi, zj) = (node::<D>(z, s.i), node::<D>(z, s.j));
            for a in 0..D {
                let hd: f64 = (0..D).map(|b| h[a][b] * (zi[b] - zj[b])).sum();
                product[s.i * D + a] += hd;
                product[s.j * D + a] -= hd;
            }
        }
    }
    by_dim!(network, inner(network, x, mode, z, product))
}

/// The lower-triangular CSC pattern of the Newton matrix over the free DOFs, with the
/// slot of every spring entry and of every diagonal.
#[derive(Clone, Debug)]
pub struct HessianPattern {
    dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    diagonal_slots: Vec<u32>,
    /// `(2D)²` slots per spring, row-major over the local DOFs `[xᵢ, xⱼ]`.
    spring_slots: Vec<u32>,
}

/// Calls `visit(column, row)` for each coupling of two free DOFs by a spring with
/// row ≥ column (free-DOF indices), spring by spring, in the order of the spring's local
/// DOFs (`i`'s, then `j`'s).
fn for_each_coupling(network: &Network, mut visit: impl FnMut(u32, u32)) {
    let dim = network.dim();
    let free_index = network.free_index();
    let local_free = |s: &Spring, a: usize| -> u32 {
        let node = if a < dim { s.i } else { s.j };
        free_index[node * dim + a % dim]
    };
    for s in network.springs() {
        for a in 0..2 * dim {
            let row = local_free(s, a);
            if row == FIXED_DOF {
                continue;
            }
            for b in 0..2 * dim {
                let col = local_free(s, b);
                if col != FIXED_DOF && row >= col {
                    visit(col, row);
                }
            }
        }
    }
}

impl HessianPattern {
    /// Builds the pattern of `M·w + ∇²E` for `network`: the diagonal of every free DOF
    /// and the lower triangle of every spring's coupling between free DOFs.
    pub fn new(network: &Network) -> Self {
        let dim = network.dim();
        let free_index = network.free_index();
        let n_free = network.free_dofs().len();
        let local = 2 * dim;
        let local_free = |s: &crate::network::Spring, a: usize| -> u32 {
            let node = if a < dim { s.i } else { s.j };
            free_index[node * dim + a % dim]
        };

        // The rows of each column, bucketed by a counting sort, then sorted and made unique
        // column by column (a sort of every (column, row) pair was 8.6 M instructions for
        // the 40 × 40 sheet's 34,000 pairs, and grows as n log n).
        let mut start = vec![0usize; n_free + 1];
        for column in start[1..].iter_mut() {
            *column = 1; // the diagonal
        }
        for_each_coupling(network, |col, _| start[col as usize + 1] += 1);
        for c in 0..n_free {
            start[c + 1] += start[c];
        }
        let mut rows = vec![0u32; start[n_free]];
        let mut next = start.clone();
        for f in 0..n_free {
            rows[next[f]] = f as u32;
            next[f] += 1;
        }
        for_each_coupling(network, |col, row| {
            rows[next[col as usize]] = row;
            next[col as usize] += 1;
        });
        let mut col_ptr = vec![0usize; n_free + 1];
        let mut row_idx: Vec<usize> = Vec::with_capacity(rows.len());
        for c in 0..n_free {
            let column = &mut rows[start[c]..start[c + 1]];
            column.sort_unstable();
            let first = row_idx.len();
            for &row in column.iter() {
                if row_idx.len() == first || row_idx.last() != Some(&(row as usize)) {
                    row_idx.push(row as usize);
                }
            }
            col_ptr[c + 1] = row_idx.len();
        }
        let slot_of = |row: u32, col: u32| -> u32 {
            let start = col_ptr[col as usize];
            let rows = &row_idx[start..col_ptr[col as usize + 1]];
            let offset = rows
                .binary_search(&(row as usize))
                .expect("every spring entry is in the pattern");
            (start + offset) as u32
        };

        let diagonal_slots = (0..n_free as u32).map(|f| slot_of(f, f)).collect();
        let mut spring_slots = Vec::with_capacity(network.springs().len() * local * local);
        for s in network.springs() {
            for a in 0..local {
                let row = local_free(s, a);
                for b in 0..local {
                    let col = local_free(s, b);
                    spring_slots.push(if row == FIXED_DOF || col == FIXED_DOF || row < col {
                        NO_SLOT
                    } else {
                        slot_of(row, col)
                    });
                }
            }
        }
        Self {
            dim,
            col_ptr,
            row_idx,
            diagonal_slots,
            spring_slots,
        }
    }

    /// Number of free DOFs (rows and columns).
    pub fn size(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// The slot of entry (`row`, `col`) (free-DOF indices, `row ≥ col`), if the pattern
    /// holds it (a binary search in the column).
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let start = self.col_ptr[col];
        let rows = &self.row_idx[start..self.col_ptr[col + 1]];
        rows.binary_search(&row).ok().map(|offset| start + offset)
    }

    /// Number of stored entries (lower triangle).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// The pattern as a faer symbolic matrix (lower triangle).
    pub fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        // The rows of each column are sorted and unique by construction.
        SymbolicSparseColMatRef::new_checked(
            self.size(),
            self.size(),
            &self.col_ptr,
            None,
            &self.row_idx,
        )
    }

    /// Writes `mass_weight · M + ∇²E(x)` (N/m) into `values`, which has [`Self::nnz`]
    /// entries. `mass_weight` is `1 / (c Δt²)` for an implicit step and 0 for a static
    /// solve.
    pub fn fill(
        &self,
        network: &Network,
        x: &[f64],
        mass_weight: f64,
        mode: HessianMode,
        values: &mut [f64],
    ) {
        assert_eq!(values.len(), self.nnz());
        assert_eq!(network.dim(), self.dim);
        values.fill(0.0);
        let masses = network.dof_masses();
        for (&slot, &dof) in self.diagonal_slots.iter().zip(network.free_dofs()) {
            values[slot as usize] = mass_weight * masses[dof];
        }
        by_dim!(network, fill_springs(self, network, x, mode, values))
    }
}

fn fill_springs<const D: usize>(
    pattern: &HessianPattern,
    network: &Network,
    x: &[f64],
    mode: HessianMode,
    values: &mut [f64],
) {
    let local = 2 * D;
    for (s, slots) in network
        .springs()
        .iter()
        .zip(pattern.spring_slots.chunks_exact(local * local))
    {
        let h = spring::hessian_block::<D>(
            s.stiffness,
            s.rest_length,
            node(x, s.i),
            node(x, s.j),
            mode,
        );
        for a in 0..local {
            for b in 0..local {
                let slot = slots[a * local + b];
                if slot != NO_SLOT {
                    let value = h[a % D][b % D];
                    // [[H, −H], [−H, H]]
                    values[slot as usize] += if (a < D) == (b < D) { value } else { -value };
                }
            }
        }
    }
}
