//! Actuators: springs whose rest length changes in time, the "muscles" of a soft robot.
//!
//! An `[[actuator]]` table drives its springs' rest lengths as
//!
//! ```text
//! l(t) = l₀ (1 + a sin(2π f t + φ))
//! ```
//!
//! with `l₀` the spring's rest length from the springs file (its 4th column, or its
//! initial length), amplitude `a` (`|a| < 1`, so that `l > 0`), frequency `f` (Hz) and
//! phase `φ` (rad). A change of rest length at fixed positions changes the elastic energy:
//! that is the work the actuators do, `W = Σ [E(x; l_new) − E(x; l_old)]` summed over
//! every change ([`Actuation::apply`]), which `energy.csv` reports as `actuation` so that
//! `total + dissipated − actuation` stays at its initial value up to the method's own
//! error.

use super::spring;
use crate::network::Network;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;
use thiserror::Error;

/// One `[[actuator]]` table: springs whose rest lengths follow
/// `l(t) = l₀ (1 + amplitude · sin(2π · frequency · t + phase))`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// The springs driven (0-based, in springs-file order).
    #[serde(deserialize_with = "super::loads::spring_indices")]
    pub springs: Vec<usize>,
    /// Relative amplitude `a` of the rest length, `|a| < 1` (dimensionless).
    pub amplitude: f64,
    /// Frequency `f` (Hz).
    pub frequency: f64,
    /// Phase `φ` (rad) [default: 0].
    #[serde(default)]
    pub phase: f64,
}

impl Actuator {
    /// `l(t) / l₀ = 1 + a sin(2π f t + φ)`.
    #[inline]
    pub fn factor(&self, t: f64) -> f64 {
        1.0 + self.amplitude * (TAU * self.frequency * t + self.phase).sin()
    }

    /// What is wrong with the table's numbers, if anything: `(key, value, why)` with the
    /// key of the table (`amplitude`, `frequency`, `phase`, `springs`).
    pub fn problem(&self) -> Option<(&'static str, String, &'static str)> {
        let Self {
            springs,
            amplitude,
            frequency,
            phase,
        } = self;
        if springs.is_empty() {
            return Some((
                "springs",
                "[]".into(),
                "list the springs to drive (0-based indices in springs-file order)",
            ));
        }
        if !(amplitude.is_finite() && amplitude.abs() < 1.0) {
            return Some((
                "amplitude",
                amplitude.to_string(),
                "the rest length l₀ (1 + amplitude sin(…)) must stay > 0, so |amplitude| < 1 \
                 (e.g. 0.2 for ±20 %)",
            ));
        }
        if !(frequency.is_finite() && *frequency >= 0.0) {
            return Some((
                "frequency",
                frequency.to_string(),
                "it must be a finite number ≥ 0 (Hz)",
            ));
        }
        if !phase.is_finite() {
            return Some((
                "phase",
                phase.to_string(),
                "it must be a finite number (rad)",
            ));
        }
        None
    }
}

/// Why actuators do not fit a network. `table` is the 0-based index of the
/// `[[actuator]]` table.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ActuatorError {
    /// A spring index past the end of the springs file.
    #[error(
        "spring {spring} does not exist: there are {springs} springs, indices 0 to {} \
         (0-based, in springs-file order)", springs - 1
    )]
    SpringOutOfRange {
        /// The table.
        table: usize,
        /// The index given.
        spring: usize,
        /// The number of springs.
        springs: usize,
    },
    /// A spring driven by two tables (or listed twice in one).
    #[error("{}", match first == table {
        true => format!("spring {spring} is listed twice in actuator[{table}].springs: list each \
                         spring once"),
        false => format!("spring {spring} is driven twice (also by actuator[{first}], 0-based): \
                          give each spring one actuator"),
    })]
    Twice {
        /// The table.
        table: usize,
        /// The spring.
        spring: usize,
        /// The table that drives it first.
        first: usize,
    },
    /// A driven spring's actuated rest length `l₀ (1 ± a)` leaves the range of rest
    /// lengths ([`crate::network::is_rest_length`]).
    #[error(
        "spring {spring} has rest length l₀ = {base:e} m, and its actuated rest length \
         l₀(1±amplitude) = l₀(1±{amplitude}) reaches {extreme:e} m, which leaves the range \
         of rest lengths (about 1.5e-154 to 1.3e154 m, whose squares are normal floats): \
         give that spring a rest length nearer 1 m (rescale the units) or a smaller amplitude"
    )]
    RestLengthRange {
        /// The table (0-based).
        table: usize,
        /// The spring.
        spring: usize,
        /// Its rest length `l₀` (m).
        base: f64,
        /// The table's amplitude `|a|`.
        amplitude: f64,
        /// The extreme `l₀ (1 ± a)` that leaves the range (m).
        extreme: f64,
    },
    /// Numbers that make no rest length (see [`Actuator::problem`]).
    #[error("{key} = {value}: {why}")]
    Value {
        /// The table.
        table: usize,
        /// The key in the table.
        key: &'static str,
        /// The value.
        value: String,
        /// What would be right.
        why: &'static str,
    },
}

impl ActuatorError {
    /// The scenario key of the problem, e.g. `actuator[1].springs`.
    pub fn key(&self) -> String {
        match self {
            Self::SpringOutOfRange { table, .. }
            | Self::Twice { table, .. }
            | Self::RestLengthRange { table, .. } => {
                format!("actuator[{table}].springs")
            }
            Self::Value { table, key, .. } => format!("actuator[{table}].{key}"),
        }
    }
}

/// The actuated springs of a network, built once: each with its base rest length `l₀`
/// and its actuator, in spring order.
#[derive(Clone, Debug, PartialEq)]
pub struct Actuation {
    actuators: Vec<Actuator>,
    /// `(spring, l₀, actuator)`, by spring index.
    springs: Vec<(usize, f64, usize)>,
    /// Each actuator's factor `l/l₀` at the time last applied (scratch, one per table).
    factors: Vec<f64>,
}

impl Actuation {
    /// The actuation of `network` by `actuators`, with base rest lengths `l₀` from the
    /// network as built (before any actuator has changed it).
    pub fn new(actuators: &[Actuator], network: &Network) -> Result<Self, ActuatorError> {
        let count = network.springs().len();
        let mut driver = vec![usize::MAX; count];
        for (table, actuator) in actuators.iter().enumerate() {
            if let Some((key, value, why)) = actuator.problem() {
                return Err(ActuatorError::Value {
                    table,
                    key,
                    value,
                    why,
                });
            }
            for &spring in &actuator.springs {
                if spring >= count {
                    return Err(ActuatorError::SpringOutOfRange {
                        table,
                        spring,
                        springs: count,
                    });
                }
                if driver[spring] != usize::MAX {
                    return Err(ActuatorError::Twice {
                        table,
                        spring,
                        first: driver[spring],
                    });
                }
                driver[spring] = table;
                // l(t) = l₀ (1 + a sin …) lies between l₀ (1 − |a|) and l₀ (1 + |a|)
                // (rounding is monotonic): both must be rest lengths, so that every
                // l(t) is one and `apply` cannot fail.
                let base = network.springs()[spring].rest_length;
                let amplitude = actuator.amplitude.abs();
                for extreme in [base * (1.0 - amplitude), base * (1.0 + amplitude)] {
                    if !crate::network::is_rest_length(extreme) {
                        return Err(ActuatorError::RestLengthRange {
                            table,
                            spring,
                            base,
                            amplitude,
                            extreme,
                        });
                    }
                }
            }
        }
        let springs = driver
            .iter()
            .enumerate()
            .filter(|(_, &table)| table != usize::MAX)
            .map(|(spring, &table)| (spring, network.springs()[spring].rest_length, table))
            .collect();
        Ok(Self {
            actuators: actuators.to_vec(),
            springs,
            factors: vec![1.0; actuators.len()],
        })
    }

    /// The tables.
    pub fn actuators(&self) -> &[Actuator] {
        &self.actuators
    }

    /// The actuated springs with their base rest lengths `l₀` (m), in spring order.
    pub fn springs(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.springs.iter().map(|&(spring, base, _)| (spring, base))
    }

    /// Sets every actuated spring's rest length to `l(t)` and returns the work the
    /// actuators did by it at positions `x` (all DOFs, m): `Σ E(x; l(t)) − E(x; l_before)`
    /// (J). Broken springs (stiffness 0) take the new length and no work.
    pub fn apply(&mut self, network: &mut Network, t: f64, x: &[f64]) -> f64 {
        for (factor, actuator) in self.factors.iter_mut().zip(&self.actuators) {
            *factor = actuator.factor(t);
        }
        let dim = network.dim();
        let mut work = 0.0;
        for &(index, base, table) in &self.springs {
            let s = network.springs()[index];
            let rest_length = base * self.factors[table];
            work += match dim {
                2 => energy_change::<2>(&s, rest_length, x),
                _ => energy_change::<3>(&s, rest_length, x),
            };
            // `new` checked that l₀ (1 ± |a|) are rest lengths, so this cannot fail.
            let _ = network.set_rest_length(index, rest_length);
        }
        work
    }
}

impl Actuation {
    /// Puts every actuated spring's rest length back to its `l₀`, as built.
    pub fn restore_loaded(&self, network: &mut Network) {
        for &(index, base, _) in &self.springs {
            // `l₀` was the spring's rest length: it is one.
            let _ = network.set_rest_length(index, base);
        }
    }

    /// An energy scale of the actuation (J): `Σ ½ k l₀ a²`, the energy of the actuated
    /// springs held at `l₀` when their rest lengths are at their extremes.
    pub fn energy_scale(&self, network: &Network) -> f64 {
        self.springs
            .iter()
            .map(|&(index, base, table)| {
                let a = self.actuators[table].amplitude;
                0.5 * network.springs()[index].stiffness * base * a * a
            })
            .sum()
    }

    /// Sets every actuated spring's rest length to `l(t)`, counting no work: the network
    /// of a picture at time `t` (s).
    pub fn set_rest_lengths(&self, network: &mut Network, t: f64) {
        for &(index, base, table) in &self.springs {
            let rest_length = base * self.actuators[table].factor(t);
            // `new` checked that l₀ (1 ± |a|) are rest lengths, so this cannot fail.
            let _ = network.set_rest_length(index, rest_length);
        }
    }
}

/// `E(x; rest_length) − E(x; s.rest_length)` of spring `s` (J).
#[inline]
fn energy_change<const D: usize>(s: &crate::network::Spring, rest_length: f64, x: &[f64]) -> f64 {
    if s.stiffness == 0.0 {
        return 0.0;
    }
    let node = |n: usize| -> &[f64; D] { x[n * D..][..D].try_into().expect("whole nodes") };
    let (xi, xj) = (node(s.i), node(s.j));
    spring::energy::<D>(s.stiffness, rest_length, xi, xj)
        - spring::energy::<D>(s.stiffness, s.rest_length, xi, xj)
}
