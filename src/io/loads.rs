//! The `[[load]]` and `[[motion]]` tables of a scenario, checked and read into a
//! [`Loading`]: every error names the key (`load[0].force`) or the table file and line.

use super::scenario::{LoadSection, MotionSection, Scenario};
use super::{open_named, text, InputError};
use crate::integrate::Method;
use crate::network::{Network, NetworkError};
use crate::physics::loads::{LoadProfile, Loading, Motion, MotionKind, NodalLoad, TimeTable};
use std::path::Path;

const AXES: [&str; 3] = ["x", "y", "z"];

/// `network` with the scenario's loads and motions (none: `network` as it is).
pub fn with_loading(scenario: &Scenario, network: Network) -> Result<Network, InputError> {
    if scenario.load.is_empty() && scenario.motion.is_empty() {
        return Ok(network);
    }
    let dim = network.dim();
    let loads = scenario
        .load
        .iter()
        .enumerate()
        .map(|(k, load)| nodal_load(scenario, k, load, dim))
        .collect::<Result<Vec<_>, _>>()?;
    let motions = scenario
        .motion
        .iter()
        .enumerate()
        .map(|(k, motion)| prescribed_motion(scenario, k, motion, dim))
        .collect::<Result<Vec<_>, _>>()?;
    network
        .with_loading(Loading::new(loads, motions))
        .map_err(|error| {
            let key = match &error {
                NetworkError::LoadNodeOutOfRange { load, .. } => format!("load[{load}].nodes"),
                NetworkError::MotionNodeOutOfRange { motion, .. }
                | NetworkError::MotionOverlap { motion, .. } => format!("motion[{motion}].nodes"),
                _ => "motion".into(),
            };
            scenario.setting_error(&key, error.to_string())
        })
}

/// `[[load]]` number `k`.
fn nodal_load(
    scenario: &Scenario,
    k: usize,
    load: &LoadSection,
    dim: usize,
) -> Result<NodalLoad, InputError> {
    let key = |leaf: &str| format!("load[{k}].{leaf}");
    let fail = |leaf: &str, message: String| Err(scenario.setting_error(&key(leaf), message));
    if load.nodes.is_empty() {
        return fail(
            "nodes",
            "no nodes: list the loaded nodes (0-based), e.g. [3, 4]".into(),
        );
    }
    let profile = match (&load.force, &load.table, load.ramp) {
        (Some(_), Some(_), _) => {
            return fail(
                "table",
                "give either `force` (with an optional `ramp`) or `table`, not both".into(),
            )
        }
        (None, None, _) => {
            return fail(
                "force",
                format!(
                    "missing: give `force = [{}]` (N per node) or a `table`",
                    names(dim, "f")
                ),
            )
        }
        (None, Some(_), Some(_)) => {
            return fail(
                "ramp",
                "`ramp` goes with `force`; a table gives the force in time".into(),
            )
        }
        (Some(force), None, ramp) => {
            vector(scenario, &key("force"), force, dim, "N")?;
            match ramp {
                None => LoadProfile::Steady(force.clone()),
                Some(duration) if duration.is_finite() && duration > 0.0 => LoadProfile::Ramp {
                    force: force.clone(),
                    duration,
                },
                Some(duration) => {
                    return fail(
                        "ramp",
                        format!(
                        "ramp = {duration}: the ramp's duration must be a finite number > 0 (s)"
                    ),
                    )
                }
            }
        }
        (None, Some(path), None) => {
            LoadProfile::Table(table(scenario, &key("table"), path, dim, "f", "N")?)
        }
    };
    Ok(NodalLoad {
        nodes: load.nodes.clone(),
        profile,
    })
}

/// `[[motion]]` number `k`.
fn prescribed_motion(
    scenario: &Scenario,
    k: usize,
    motion: &MotionSection,
    dim: usize,
) -> Result<Motion, InputError> {
    let key = |leaf: &str| format!("motion[{k}].{leaf}");
    let fail = |leaf: &str, message: String| Err(scenario.setting_error(&key(leaf), message));
    if motion.nodes.is_empty() {
        return fail(
            "nodes",
            "no nodes: list the prescribed nodes (0-based), e.g. [0, 1]".into(),
        );
    }
    let axes = match &motion.dofs {
        None => [true, dim == 2 || dim == 3, dim == 3],
        Some(text) => match dofs(text, dim) {
            Some(axes) => axes,
            None => {
                return fail(
                    "dofs",
                    format!(
                        "dofs = {text:?}: give the prescribed DOFs as letters among {}, e.g. \
                         \"x\" or \"{}\"",
                        AXES[..dim].join(", "),
                        AXES[..dim].concat()
                    ),
                )
            }
        },
    };
    let kind = match (&motion.velocity, &motion.table) {
        (Some(_), Some(_)) => {
            return fail(
                "table",
                "give either `velocity` or `table`, not both".into(),
            )
        }
        (None, None) => MotionKind::Held,
        (Some(velocity), None) => {
            vector(scenario, &key("velocity"), velocity, dim, "m/s")?;
            if let Some(a) = (0..dim).find(|&a| !axes[a] && velocity[a] != 0.0) {
                return fail(
                    "velocity",
                    format!(
                        "its {} component is {}, but {} is not prescribed (dofs): set it to 0, \
                         or add {} to dofs",
                        AXES[a], velocity[a], AXES[a], AXES[a]
                    ),
                );
            }
            if scenario.method() == Method::Static {
                return fail(
                    "velocity",
                    "a static solve has no time: give the displacement as a `table` (its last \
                     row is imposed)"
                        .into(),
                );
            }
            MotionKind::Velocity(velocity.clone())
        }
        (None, Some(path)) => {
            MotionKind::Table(table(scenario, &key("table"), path, dim, "d", "m")?)
        }
    };
    Ok(Motion {
        nodes: motion.nodes.clone(),
        axes,
        kind,
    })
}

/// `fx fy` or `fx fy fz` (`prefix` "f").
fn names(dim: usize, prefix: &str) -> String {
    AXES[..dim]
        .iter()
        .map(|a| format!("{prefix}{a}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The axes named by `text` (letters among x, y, z; commas and spaces allowed), each
/// at most once; `None` if it names none, another letter, or z in 2D.
fn dofs(text: &str, dim: usize) -> Option<[bool; 3]> {
    let mut axes = [false; 3];
    for c in text.chars().filter(|c| !c.is_whitespace() && *c != ',') {
        let axis = AXES[..dim].iter().position(|a| a.starts_with(c))?;
        if std::mem::replace(&mut axes[axis], true) {
            return None;
        }
    }
    axes.iter().any(|&a| a).then_some(axes)
}

/// Checks that `values` (the value of `key`) has `dim` finite components in `unit`.
fn vector(
    scenario: &Scenario,
    key: &str,
    values: &[f64],
    dim: usize,
    unit: &str,
) -> Result<(), InputError> {
    if values.len() != dim || values.iter().any(|v| !v.is_finite()) {
        return Err(scenario.setting_error(
            key,
            format!("{values:?}: give {dim} finite numbers ({unit}) for this {dim}D network"),
        ));
    }
    Ok(())
}

/// Reads the table file `path`: rows `t` and one column per axis (`prefix` + axis).
/// `key` is the scenario key that names it.
fn table(
    scenario: &Scenario,
    key: &str,
    path: &Path,
    dim: usize,
    prefix: &str,
    unit: &str,
) -> Result<TimeTable, InputError> {
    let columns: Vec<String> = AXES[..dim].iter().map(|a| format!("{prefix}{a}")).collect();
    let columns: Vec<&str> = columns.iter().map(String::as_str).collect();
    let file = text::read_table(open_named(scenario, key, path)?, path, &columns, unit)?;
    TimeTable::new(file.times, file.values, dim)
        .ok_or_else(|| InputError::file(path, "the rows do not make a table"))
}
