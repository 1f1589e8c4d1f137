//! `springnet info`'s report: the [`NetworkInfo`] of a scenario's network and its
//! warnings, printable and as JSON.

use super::NetworkInfo;
use crate::io::scenario::Scenario;
use crate::io::{load, InputError, Warning};
use crate::network::Network;
use crate::physics::contact::{Contact, ContactParameters};
use serde::Serialize;
use std::fmt;

/// What `springnet info` says when the stiffness is singular and no warning explains it.
const SINGULAR_NOTE: &str = "the stiffness matrix is singular at t = 0 (ω_min = 0): a \
    mechanism moves without stretching any spring";

/// [`SINGULAR_NOTE`] where parts are held by obstacles alone.
const RESTING_NOTE: &str = "the stiffness matrix is singular at t = 0 (ω_min = 0): parts \
    that only the obstacles hold move rigidly without stretching any spring (the barrier, \
    acting only in contact, is not part of these frequencies)";

/// A scenario's network, its [`NetworkInfo`] and its warnings: what `springnet info`
/// prints (`Display`) or writes as JSON ([`InfoReport::json`]).
#[derive(Debug)]
pub struct InfoReport {
    /// The scenario's name.
    pub name: String,
    /// The scenario's time step (s).
    pub dt: f64,
    /// The network.
    pub network: Network,
    /// Its frequencies and limits.
    pub info: NetworkInfo,
    /// Its warnings: the loader's list, the one `check` and `run` report.
    pub warnings: Vec<Warning>,
    /// Each obstacle's nearest node at the initial positions.
    pub obstacles: Vec<ObstacleGap>,
    /// The barrier's resolved `d̂` and `κ` (and `ε_v`) where there are obstacles.
    pub contact: Option<ContactParameters>,
    /// The contact barrier's reach and stiffness (with obstacles).
    pub barrier: Option<Barrier>,
}

/// The contact barrier of a scenario with obstacles, as a run starts it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Barrier {
    /// `d̂` (m).
    pub distance: f64,
    /// `κ` at `t = 0` (J/m²).
    pub stiffness: f64,
    /// Whether `κ` adapts (it was chosen from the force scale: `[contact] stiffness = 0`).
    pub adaptive: bool,
}

/// An obstacle's nearest node (one with a free DOF) at the initial positions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObstacleGap {
    /// The obstacle's index in `[[obstacle]]`.
    pub obstacle: usize,
    /// The nearest node.
    pub node: usize,
    /// Its signed distance from the surface (m).
    pub distance: f64,
}

/// `springnet info --json`: the [`NetworkInfo`] fields, then `warnings` (each as
/// `check` and `run` print it) and, when the stiffness is singular with no warning to
/// explain it, `note`.
#[derive(Debug, Serialize)]
pub struct InfoJson<'a> {
    /// The frequencies and limits.
    #[serde(flatten)]
    pub info: &'a NetworkInfo,
    /// The warnings, as text.
    pub warnings: Vec<String>,
    /// The singular-stiffness note, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<&'static str>,
    /// Each obstacle's nearest node (none without obstacles).
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    pub obstacles: &'a [ObstacleGap],
    /// The contact barrier (none without obstacles).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub barrier: Option<Barrier>,
}

impl InfoReport {
    /// Loads `scenario`'s network and analyses it.
    pub fn of(scenario: &Scenario) -> Result<Self, InputError> {
        Self::with(scenario, false)
    }

    /// [`Self::of`], with ω_min also on large networks when `full_spectrum`
    /// ([`super::info_with`]).
    pub fn with(scenario: &Scenario, full_spectrum: bool) -> Result<Self, InputError> {
        crate::interrupt::enter(crate::interrupt::Phase::Reading);
        let loaded = load(scenario)?;
        crate::interrupt::enter(crate::interrupt::Phase::Spectrum);
        let info = super::info_with(&loaded.network, full_spectrum);
        let contact = crate::io::obstacles::contact_for(scenario, &loaded.network)?;
        let start = loaded.network.initial_positions();
        let barrier = contact.as_ref().map(|c| Barrier {
            distance: c.parameters().distance,
            stiffness: c.parameters().stiffness,
            adaptive: c.adapts(),
        });
        let parameters = contact.as_ref().map(Contact::parameters);
        let obstacles = contact.map_or_else(Vec::new, |c| {
            (0..c.obstacles().len())
                .filter_map(|k| {
                    c.nearest_to(k, start).map(|(node, distance)| ObstacleGap {
                        obstacle: k,
                        node,
                        distance,
                    })
                })
                .collect()
        });
        Ok(Self {
            name: scenario.name.clone(),
            // A static solve has no time step, whatever a `[time]` table says.
            dt: match scenario.method() {
                crate::integrate::Method::Static => 0.0,
                _ => scenario.dt(),
            },
            info,
            warnings: loaded.warnings,
            network: loaded.network,
            obstacles,
            barrier,
            contact: parameters,
        })
    }

    /// The singular-stiffness note: only where no warning explains it. With obstacles
    /// and parts no fixed node holds (resting on an obstacle, so not warned about), the
    /// singular directions are those parts' rigid motions, which only the barrier resists
    /// once in contact.
    pub fn note(&self) -> Option<&'static str> {
        if !(self.info.stiffness_singular && self.warnings.is_empty()) {
            return None;
        }
        let resting =
            self.contact.is_some() && !crate::warnings::unheld_parts(&self.network).is_empty();
        Some(if resting { RESTING_NOTE } else { SINGULAR_NOTE })
    }

    /// What `springnet info --json` writes.
    pub fn json(&self) -> InfoJson<'_> {
        InfoJson {
            info: &self.info,
            warnings: self.warnings.iter().map(ToString::to_string).collect(),
            note: self.note(),
            obstacles: &self.obstacles,
            barrier: self.barrier,
        }
    }
}

/// `x` with 6 decimals where that reads well (0, or 1e-4 ≤ |x| < 1e9), else in
/// scientific notation with 6 (a rest length of 1e150 m is not 151 digits).
fn decimal(x: f64) -> String {
    match x == 0.0 || (1e-4..1e9).contains(&x.abs()) {
        true => format!("{x:.6}"),
        false => format!("{x:.6e}"),
    }
}

impl fmt::Display for InfoReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let info = &self.info;
        let spring = |s: Option<(usize, f64)>| match s {
            Some((k, l)) => {
                let sp = &self.network.springs()[k];
                format!("{} m (spring {k}, nodes {}–{})", decimal(l), sp.i, sp.j)
            }
            None => "–".into(),
        };
        let seconds = |t: Option<f64>| t.map_or("–".into(), |t| format!("{} s", decimal(t)));
        let frequency =
            |w: Option<f64>| w.map_or("–".into(), |w| format!("{} rad/s", decimal(w)));
        writeln!(
            f,
            "{}: {}D, {} ({} fixed), {}, {}, total mass {} kg",
            self.name,
            info.dim,
            crate::plural::count(info.nodes, "node"),
            info.fixed_nodes,
            crate::plural::count(info.springs, "spring"),
            crate::plural::count(info.free_dofs, "free DOF"),
            // To 12 digits: 4.8, not the 4.799999999999942 of summing 0.3 kg 16 times.
            crate::plot::format_time(info.total_mass)
        )?;
        // A uniform grid's lengths differ by round-off only (0.1 and 0.10000000000000009):
        // "shortest 0.100000 m …, longest 0.100000 m" read as a contradiction.
        let twelve = |s: Option<(usize, f64)>| s.map(|(_, l)| format!("{l:.11e}"));
        match (info.shortest_spring, info.longest_spring) {
            (Some((_, l)), Some(_))
                if twelve(info.shortest_spring) == twelve(info.longest_spring) =>
            {
                writeln!(
                    f,
                    "  springs: all {} m long (to 12 digits)",
                    crate::plot::format_time(l)
                )?
            }
            _ => writeln!(
                f,
                "  springs: shortest {}, longest {}",
                spring(info.shortest_spring),
                spring(info.longest_spring)
            )?,
        }
        if let Some(p) = &info.prestrain {
            let springs = |n: usize| match n {
                1 => "1 spring".to_string(),
                n => format!("{n} springs"),
            };
            writeln!(
                f,
                "  rest lengths from the springs file: {} stretched and {} compressed at \
                 the start (largest ε = {}, spring {})",
                springs(p.stretched),
                springs(p.compressed),
                decimal(p.largest.1),
                p.largest.0
            )?;
        }
        // A mechanism's ω_min is 0; Lanczos and shift-invert give it as round-off (the
        // 40 × 40 sheet without shear springs: 3.8e-7 rad/s, then a note that it is 0).
        let omega_min = match info.omega_min {
            Some(w) if info.stiffness_singular && w > 0.0 => {
                format!("0 to round-off ({} rad/s, below 1e-6 ω_max)", decimal(w))
            }
            w => frequency(w),
        };
        writeln!(
            f,
            "  natural frequencies at t = 0 ({}): ω_min = {omega_min}, ω_max = {}",
            info.frequencies_by,
            frequency(info.omega_max)
        )?;
        writeln!(
            f,
            "  periods: T_min = 2π/ω_max = {}, T_max = 2π/ω_min = {}",
            seconds(info.period_min),
            seconds(info.period_max)
        )?;
        if self.contact.is_some() {
            // No explicit limit: such a scenario refuses those methods.
            writeln!(
                f,
                "  explicit methods (forward-euler, symplectic-euler, verlet) refuse \
                 obstacles: contact needs the Newton solve of implicit-euler, newmark or static"
            )?;
        } else {
            writeln!(
                f,
                "  explicit stability limit Δt_crit = 2/ω_max = {} (symplectic-euler, verlet; \
                 forward-euler is unstable at any Δt without damping)",
                seconds(info.dt_crit)
            )?;
            writeln!(
                f,
                "  stable for certain below Δt_safe = {} (Gershgorin bound on ω_max)",
                seconds(info.dt_safe)
            )?;
        }
        let now = if self.dt > 0.0 {
            format!("now {} s", self.dt)
        } else {
            "the scenario is static: it has no time step".to_string()
        };
        writeln!(
            f,
            "  suggested Δt for accuracy: T_min/20 = {} ({now})",
            seconds(info.dt_suggested),
        )?;
        if let (Some(p), Some(b)) = (&self.contact, &self.barrier) {
            writeln!(
                f,
                "  contact: barrier reach d̂ = {:.6e} m (contact.distance), stiffness κ = \
                 {:.6e} J/m² at t = 0 (contact.stiffness: {}), friction smoothed below ε_v = {} m/s",
                p.distance,
                p.stiffness,
                match b.adaptive {
                    true => format!(
                        "chosen from the largest weight and load on a node; doubles where a \
                         contact closes below {} d̂",
                        crate::physics::contact::ADAPTIVE_CLOSE_FRACTION
                    ),
                    false => "given, fixed".to_string(),
                },
                p.friction_velocity
            )?;
        }
        for gap in &self.obstacles {
            writeln!(
                f,
                "  obstacle {}: nearest node {} at {:.6e} m",
                gap.obstacle, gap.node, gap.distance
            )?;
        }
        for warning in &self.warnings {
            writeln!(f, "  warning: {warning}")?;
        }
        if let Some(note) = self.note() {
            writeln!(f, "  note: {note}")?;
            if note == SINGULAR_NOTE && self.name.starts_with("sheet-") {
                // The generated sheet's default has no diagonal springs (newcomer trial 5).
                writeln!(
                    f,
                    "  (a sheet made by `springnet generate sheet` resists shear only with \
                     `--shear`, which adds its diagonal springs)"
                )?;
            }
        }
        Ok(())
    }
}
