//! `springnet info`'s report: the [`NetworkInfo`] of a scenario's network, printable.

use super::NetworkInfo;
use crate::io::scenario::Scenario;
use crate::io::{load, InputError};
use crate::network::Network;
use std::fmt;

/// A scenario's network, its [`NetworkInfo`] and the input warnings: what
/// `springnet info` prints (`Display`) or writes as JSON (`info`).
#[derive(Debug)]
pub struct InfoReport {
    /// The scenario's name.
    pub name: String,
    /// The scenario's time step (s).
    pub dt: f64,
    /// The network.
    pub network: Network,
    /// Its frequencies, limits and structural warnings.
    pub info: NetworkInfo,
    /// The warnings of reading it (duplicate springs, nodes with no spring).
    pub input_warnings: Vec<String>,
}

impl InfoReport {
    /// Loads `scenario`'s network and analyses it.
    pub fn of(scenario: &Scenario) -> Result<Self, InputError> {
        Self::with(scenario, false)
    }

    /// [`Self::of`], with ω_min also on large networks when `full_spectrum`
    /// ([`super::info_with`]).
    pub fn with(scenario: &Scenario, full_spectrum: bool) -> Result<Self, InputError> {
        let loaded = load(scenario)?;
        let info = super::info_with(&loaded.network, full_spectrum);
        Ok(Self {
            name: scenario.name.clone(),
            dt: scenario.dt(),
            info,
            input_warnings: loaded.warnings.iter().map(ToString::to_string).collect(),
            network: loaded.network,
        })
    }
}

impl fmt::Display for InfoReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let info = &self.info;
        let spring = |s: Option<(usize, f64)>| match s {
            Some((k, l)) => {
                let sp = &self.network.springs()[k];
                format!("{l:.6} m (spring {k}, nodes {}–{})", sp.i, sp.j)
            }
            None => "–".into(),
        };
        let seconds = |t: Option<f64>| t.map_or("–".into(), |t| format!("{t:.6} s"));
        let frequency = |w: Option<f64>| w.map_or("–".into(), |w| format!("{w:.6} rad/s"));
        writeln!(
            f,
            "{}: {}D, {} nodes ({} fixed), {} springs, {} free DOFs, total mass {} kg",
            self.name,
            info.dim,
            info.nodes,
            info.fixed_nodes,
            info.springs,
            info.free_dofs,
            info.total_mass
        )?;
        writeln!(
            f,
            "  springs: shortest {}, longest {}",
            spring(info.shortest_spring),
            spring(info.longest_spring)
        )?;
        writeln!(
            f,
            "  natural frequencies at t = 0 ({}): ω_min = {}, ω_max = {}",
            info.frequencies_by,
            frequency(info.omega_min),
            frequency(info.omega_max)
        )?;
        writeln!(
            f,
            "  periods: T_min = 2π/ω_max = {}, T_max = 2π/ω_min = {}",
            seconds(info.period_min),
            seconds(info.period_max)
        )?;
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
        writeln!(
            f,
            "  suggested Δt for accuracy: T_min/20 = {} (now {} s)",
            seconds(info.dt_suggested),
            self.dt
        )?;
        for warning in self.input_warnings.iter().chain(&info.warnings) {
            writeln!(f, "  warning: {warning}")?;
        }
        Ok(())
    }
}
