//! How much energy a state holds, and the scale a run's energy is judged by.

use super::*;
use crate::physics::contact::Contact;

/// The energies of a state (J).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize)]
pub struct Energies {
    /// `½ Σ m v²`.
    pub kinetic: f64,
    /// `Σ ½ k l ε²`.
    pub elastic: f64,
    /// `−Σ m g·x`.
    pub gravity: f64,
    /// Removed by damping since `t = 0`.
    pub dissipated: f64,
    /// Work the actuators did since `t = 0`.
    pub actuation: f64,
    /// Held by springs when they broke, since `t = 0`.
    pub fracture: f64,
    /// Done on the network by the nodal loads since `t = 0`.
    #[serde(skip_serializing_if = "is_zero")]
    pub external: f64,
    /// Done on the network by the moving supports since `t = 0`.
    #[serde(skip_serializing_if = "is_zero")]
    pub supports: f64,
    /// The contact barrier's energy `Σ b(d)` at the state (runs with obstacles).
    #[serde(skip_serializing_if = "is_zero")]
    pub contact: f64,
    /// Taken out by friction with the obstacles since `t = 0` (≥ 0).
    #[serde(skip_serializing_if = "is_zero")]
    pub friction: f64,
    /// Done on the network by raising the adaptive barrier stiffness `κ` since `t = 0`
    /// (the barrier energy each raise added at its state).
    #[serde(skip_serializing_if = "is_zero")]
    pub stiffening: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Energies {
    /// The energies of `state`, with the barrier energy of `contact` where there are
    /// obstacles.
    pub fn with_contact(network: &Network, state: &State, contact: Option<&Contact>) -> Self {
        Self {
            contact: contact.map_or(0.0, |c| c.state_barrier_energy(state)),
            ..Self::of(network, state)
        }
    }

    /// The energies of `state` (no barrier energy: see [`with_contact`](Self::with_contact)).
    pub fn of(network: &Network, state: &State) -> Self {
        Self {
            kinetic: kinetic_energy(network, &state.velocities),
            elastic: elastic_energy(network, &state.positions),
            gravity: gravity_energy(network, &state.positions),
            dissipated: state.dissipated,
            actuation: state.actuation,
            fracture: state.fracture,
            external: state.load_work,
            supports: state.support_work,
            contact: 0.0,
            friction: state.friction,
            stiffening: state.stiffening,
        }
    }

    /// `total + contact + dissipated + friction + fracture − actuation − external −
    /// supports − stiffening` (J): the mechanical energy with the barrier's, what left the
    /// network added back and what the actuators, the loads, the moving supports and the
    /// raises of an adaptive `κ` put in taken out. Every method would keep it at its
    /// initial value if it were exact; its change is the method's energy error
    /// (`energy_drift`).
    pub fn balance(&self) -> f64 {
        self.total() + self.contact + self.dissipated + self.friction + self.fracture
            - self.actuation
            - self.external
            - self.supports
            - self.stiffening
    }

    /// The work done on the network since `t = 0` by its drivers (J, ≥ 0):
    /// `|actuation| + |external| + |supports|`, as the divergence check counts it.
    pub fn work_done(&self) -> f64 {
        self.actuation.abs() + self.external.abs() + self.supports.abs()
    }

    /// The mechanical energy `kinetic + elastic + gravity` (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.elastic + self.gravity
    }
}

/// The mechanical energy of `state` (J) for the time loop's divergence check: `kinetic +
/// elastic + gravity` as [`Energies::total`], with the elastic energy on rayon's threads
/// ([`elastic_energy_in_chunks`](crate::physics::assembly::elastic_energy_in_chunks): the
/// same bits for any thread count, possibly not those of [`Energies::of`] in the last
/// place). energy.csv keeps [`Energies::of`].
///
/// The kinetic and gravity energies (serial sums over the DOFs) are summed on another
/// thread while the elastic energy's tree runs, when the network is large enough for
/// that tree to be parallel: the same values, added in the same order.
pub fn total_for_divergence_check(network: &Network, state: &State) -> f64 {
    let elastic = || crate::physics::assembly::elastic_energy_in_chunks(network, &state.positions);
    let others = || {
        (
            kinetic_energy(network, &state.velocities),
            gravity_energy(network, &state.positions),
        )
    };
    let (elastic, (kinetic, gravity)) = if network.springs().len()
        >= crate::physics::assembly::PARALLEL_ENERGY_SPRINGS
        && rayon::current_num_threads() > 1
    {
        rayon::join(elastic, others)
    } else {
        (elastic(), others())
    };
    kinetic + elastic + gravity
}

/// `½ Σ m v²` (J) for velocities `v` (all DOFs).
pub fn kinetic_energy(network: &Network, v: &[f64]) -> f64 {
    0.5 * network
        .dof_masses()
        .iter()
        .zip(v)
        .map(|(m, v)| m * v * v)
        .sum::<f64>()
}

/// A datum-free energy scale (J) of `state`, for when the static equilibrium is not
/// known: its kinetic and elastic energy plus the work gravity does on the free nodes
/// over the diagonal of the network's bounding box.
pub fn energy_scale(network: &Network, state: &State) -> f64 {
    energy_scale_with(network, state, &Energies::of(network, state))
}

/// [`energy_scale`] with `energies`, [`Energies::of`] `state` (or
/// [`Energies::with_contact`], whose kinetic and elastic energies are the same), already
/// computed: one pass over the springs fewer.
pub fn energy_scale_with(network: &Network, state: &State, energies: &Energies) -> f64 {
    let dim = network.dim();
    let mut low = vec![f64::INFINITY; dim];
    let mut high = vec![f64::NEG_INFINITY; dim];
    for point in state.positions.chunks_exact(dim) {
        for a in 0..dim {
            low[a] = low[a].min(point[a]);
            high[a] = high[a].max(point[a]);
        }
    }
    let diagonal = low
        .iter()
        .zip(&high)
        .map(|(l, h)| (h - l).powi(2))
        .sum::<f64>()
        .sqrt();
    let weight: f64 = network
        .free_dofs()
        .iter()
        .map(|&dof| network.external_force(dof).abs())
        .sum();
    energies.kinetic + energies.elastic + weight * diagonal
}
