//! The scenario's `[[obstacle]]` and `[contact]` tables, their checks, and the
//! [`Contact`] terms they make for a network.

use super::scenario::Scenario;
use super::InputError;
use crate::integrate::Method;
use crate::network::{Network, FIXED_DOF};
use crate::physics::contact::{
    Contact, ContactParameters, Obstacle, Shape, DEFAULT_DISTANCE_FRACTION,
};
use crate::physics::loads::When;
use serde::{Deserialize, Serialize};

/// One `[[obstacle]]`: a half-space (`kind = "plane"`, with `point` and `normal`) or the
/// outside of a sphere (`kind = "sphere"`, or `"circle"` in 2D, with `center` and
/// `radius`), with Coulomb friction `friction`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// `"plane"`, `"sphere"` or `"circle"`.
    pub kind: String,
    /// A point on the plane (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<Vec<f64>>,
    /// The plane's normal, towards the side the network stays on; normalised on reading.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Vec<f64>>,
    /// The sphere's centre (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<Vec<f64>>,
    /// The sphere's radius (m), > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Coulomb coefficient μ ≥ 0 [default: 0].
    #[serde(default)]
    pub friction: f64,
}

/// `[contact]`: how the obstacles push back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactSection {
    /// `d̂` (m): the barrier acts closer than this [default: 1e-3 of the network's
    /// bounding-box diagonal].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<f64>,
    /// `κ` (J/m²); 0 chooses it from the force scale [default: 0].
    pub stiffness: f64,
    /// `ε_v` (m/s): below this sliding speed friction is smoothed [default: 1e-3].
    pub friction_velocity: f64,
}

impl Default for ContactSection {
    fn default() -> Self {
        Self {
            distance: None,
            stiffness: 0.0,
            friction_velocity: 1e-3,
        }
    }
}

/// The largest size of an obstacle's point, centre or radius component (m): squared
/// distances of nodes from it stay finite.
pub const COORDINATE_BOUND: f64 = 1e100;

/// The accepted range of `[contact] friction_velocity` ε_v (m/s): ε_v·Δt stays a normal
/// number for any Δt above 1e-200 s, and below the top friction is not already
/// meaningless.
pub const FRICTION_VELOCITY_RANGE: (f64, f64) = (1e-100, 1e100);

/// The key of field `field` of obstacle `index`.
fn key(index: usize, field: &str) -> String {
    format!("obstacle[{index}].{field}")
}

/// Checks the `[[obstacle]]` and `[contact]` tables on their own (the network is
/// [`contact_for`]'s): kinds, dimensions, normals, radii, friction, the method.
pub fn validate(scenario: &Scenario) -> Result<(), InputError> {
    let fail = |key: String, message: String| scenario.setting_error(&key, message);
    let mut dim = None;
    for (index, o) in scenario.obstacle.iter().enumerate() {
        let need = |field: &str, value: &Option<Vec<f64>>| -> Result<usize, InputError> {
            match value {
                None => Err(fail(
                    key(index, field),
                    format!("a {} needs `{field}`", o.kind),
                )),
                Some(v) if v.len() != 2 && v.len() != 3 => Err(fail(
                    key(index, field),
                    format!("{field} has {} coordinates: give 2 (2D) or 3 (3D)", v.len()),
                )),
                Some(v) if v.iter().any(|c| !c.is_finite()) => Err(fail(
                    key(index, field),
                    format!("{field} = {v:?}: coordinates must be finite numbers (m)"),
                )),
                // |p − c|² of a node stays finite: coordinates up to 1e100 m.
                Some(v) if field != "normal" && v.iter().any(|c| c.abs() > COORDINATE_BOUND) => {
                    Err(fail(
                        key(index, field),
                        format!(
                            "{field} = {v:?}: coordinates must be at most {COORDINATE_BOUND:e} m \
                             in size (squared distances overflow beyond)"
                        ),
                    ))
                }
                Some(v) => Ok(v.len()),
            }
        };
        let refuse = |field: &str, given: bool| -> Result<(), InputError> {
            if given {
                Err(fail(
                    key(index, field),
                    format!("a {} takes no `{field}`", o.kind),
                ))
            } else {
                Ok(())
            }
        };
        let d = match o.kind.as_str() {
            "plane" => {
                refuse("center", o.center.is_some())?;
                refuse("radius", o.radius.is_some())?;
                let d = need("point", &o.point)?;
                if need("normal", &o.normal)? != d {
                    return Err(fail(
                        key(index, "normal"),
                        "point and normal must have the same number of coordinates".into(),
                    ));
                }
                let normal = o.normal.as_deref().unwrap_or_default();
                if normal.iter().all(|&c| c == 0.0) {
                    return Err(fail(
                        key(index, "normal"),
                        format!(
                            "normal = {normal:?} is zero: give the direction the network \
                             stays on, e.g. [0.0, 1.0]"
                        ),
                    ));
                }
                d
            }
            "sphere" | "circle" => {
                refuse("point", o.point.is_some())?;
                refuse("normal", o.normal.is_some())?;
                let d = need("center", &o.center)?;
                match o.radius {
                    None => {
                        return Err(fail(
                            key(index, "radius"),
                            format!("a {} needs `radius`", o.kind),
                        ))
                    }
                    Some(r) if !(r.is_finite() && r > 0.0 && r <= COORDINATE_BOUND) => {
                        return Err(fail(
                            key(index, "radius"),
                            format!(
                                "radius = {r}: it must be a number > 0 and at most \
                                 {COORDINATE_BOUND:e} (m)"
                            ),
                        ))
                    }
                    Some(_) => {}
                }
                d
            }
            other => {
                return Err(fail(
                    key(index, "kind"),
                    format!(
                        "unknown obstacle kind `{}`: expected \"plane\", \"sphere\" or \
                         \"circle\"",
                        crate::limits::quote(other)
                    ),
                ))
            }
        };
        if !(o.friction.is_finite() && o.friction >= 0.0) {
            return Err(fail(
                key(index, "friction"),
                format!(
                    "friction = {}: the Coulomb coefficient μ must be a finite number ≥ 0",
                    o.friction
                ),
            ));
        }
        if let Some(first) = dim.replace(d) {
            if first != d {
                return Err(fail(
                    key(index, "kind"),
                    format!("obstacle {index} is {d}D but obstacle 0 is {first}D"),
                ));
            }
        }
    }
    let section = scenario.contact.unwrap_or_default();
    if let Some(d) = section.distance {
        if !(d.is_finite() && d > 0.0) {
            return Err(fail(
                "contact.distance".into(),
                format!("distance = {d}: d̂ must be a finite number > 0 (m)"),
            ));
        }
    }
    if !(section.stiffness.is_finite() && section.stiffness >= 0.0) {
        return Err(fail(
            "contact.stiffness".into(),
            format!(
                "stiffness = {}: κ must be a finite number ≥ 0 (0 chooses it)",
                section.stiffness
            ),
        ));
    }
    let v = section.friction_velocity;
    if !(v.is_finite() && (FRICTION_VELOCITY_RANGE.0..=FRICTION_VELOCITY_RANGE.1).contains(&v)) {
        let (low, high) = FRICTION_VELOCITY_RANGE;
        return Err(fail(
            "contact.friction_velocity".into(),
            format!(
                "friction_velocity = {v}: ε_v must be between {low:e} and {high:e} m/s (a \
                 smaller one makes ε_v·Δt underflow to 0, which would switch friction off)"
            ),
        ));
    }
    let method = scenario.method();
    if !scenario.obstacle.is_empty() && method.is_explicit() {
        return Err(fail(
            "integrator.method".into(),
            format!(
                "method = \"{method}\" cannot take obstacles (contact needs the Newton solve \
                 of an implicit step): use \"implicit-euler\", \"newmark\" or \"static\""
            ),
        ));
    }
    let gamma = scenario.integrator.gamma;
    if method == Method::Newmark
        && gamma == 0.0
        && scenario.obstacle.iter().any(|o| o.friction > 0.0)
    {
        return Err(fail(
            "integrator.gamma".into(),
            "gamma = 0 with friction: Newmark applies the friction impulse through γ aₙ₊₁, \
             so γ must be > 0 (0.5 is usual)"
                .into(),
        ));
    }
    Ok(())
}

/// Whether `scenario`'s barrier stiffness adapts: it has obstacles and `[contact]
/// stiffness` is 0 (the default), so κ is chosen and raised where contacts get very close
/// ([`Contact::adapt`]).
pub fn adapts_stiffness(scenario: &Scenario) -> bool {
    !scenario.obstacle.is_empty() && scenario.contact.unwrap_or_default().stiffness == 0.0
}

/// The contact terms of `scenario` for `network`: `None` without obstacles. Errors name
/// an obstacle whose dimension is not the network's and a node that starts on or inside an
/// obstacle.
pub fn contact_for(scenario: &Scenario, network: &Network) -> Result<Option<Contact>, InputError> {
    if scenario.obstacle.is_empty() {
        return Ok(None);
    }
    // The tables' own settings first: an unknown kind was read as a unit sphere, and
    // `check` said "node 1 starts inside obstacle 0" instead (hostile trial 12).
    validate(scenario)?;
    let dim = network.dim();
    let mut obstacles = Vec::with_capacity(scenario.obstacle.len());
    for (index, o) in scenario.obstacle.iter().enumerate() {
        let coordinates = o.point.as_ref().or(o.center.as_ref()).map_or(dim, Vec::len);
        if coordinates != dim {
            let field = if o.kind == "plane" { "point" } else { "center" };
            return Err(scenario.setting_error(
                &key(index, field),
                format!("obstacle {index} has {coordinates} coordinates but the network is {dim}D"),
            ));
        }
        let shape = match o.kind.as_str() {
            "plane" => {
                // Scaled by its largest component first: a normal of 1e200s or 1e-200s
                // normalises without overflow or underflow.
                let normal = o.normal.clone().unwrap_or_default();
                let largest = normal.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
                let normal: Vec<f64> = normal.iter().map(|c| c / largest).collect();
                let length = normal.iter().map(|c| c * c).sum::<f64>().sqrt();
                Shape::Plane {
                    point: o.point.clone().unwrap_or_default(),
                    normal: normal.iter().map(|c| c / length).collect(),
                }
            }
            _ => Shape::Sphere {
                center: o.center.clone().unwrap_or_default(),
                radius: o.radius.unwrap_or(1.0),
            },
        };
        obstacles.push(Obstacle {
            shape,
            friction: o.friction,
        });
    }
    let section = scenario.contact.unwrap_or_default();
    if let Some(d) = section.distance {
        let (low, high) = distance_range(network);
        if !(low..=high).contains(&d) {
            return Err(scenario.setting_error(
                "contact.distance",
                format!(
                    "distance = {d:e} m does not fit this network: d̂ must be between {low:.3e} \
                     m ({DISTANCE_RESOLUTION:e} of its largest coordinate or size: closer, a \
                     coordinate's rounding moves a node a visible part of d̂ and the barrier's \
                     force jumps by more than Newton's tolerance) and {high:.3e} m (its \
                     bounding-box diagonal: beyond, the barrier reaches across the whole \
                     network and κ d̂² outgrows every spring); the default is \
                     {DEFAULT_DISTANCE_FRACTION:e} of the diagonal"
                ),
            ));
        }
    }
    let distance = section
        .distance
        .unwrap_or_else(|| DEFAULT_DISTANCE_FRACTION * bounding_diagonal(network));
    let stiffness = match section.stiffness {
        0.0 => Contact::default_stiffness(network, distance),
        k => k,
    };
    let contact = Contact::new(
        network,
        obstacles,
        ContactParameters {
            distance,
            stiffness,
            friction_velocity: section.friction_velocity,
        },
    );
    let contact = match adapts_stiffness(scenario) {
        true => contact.with_adaptive_stiffness(),
        false => contact,
    };
    let start = network.initial_positions();
    for index in 0..contact.obstacles().len() {
        if let Some((node, d)) = contact.nearest_to(index, start) {
            if d <= 0.0 {
                return Err(scenario.setting_error(
                    &format!("obstacle[{index}]"),
                    format!(
                        "node {node} starts {} obstacle {index} ({} {:.3e} m): move the \
                         obstacle or the node; every free node must start outside",
                        if d == 0.0 { "on" } else { "inside" },
                        if d == 0.0 { "distance" } else { "depth" },
                        d.abs(),
                    ),
                ));
            }
        }
    }
    // A static solve holds each motion at its end (a table's last row): a prescribed
    // node put on or through an obstacle there cannot be held off it.
    let loading = network.loading();
    if scenario.method() == Method::Static && loading.has_moving() {
        let mut target = start.to_vec();
        let _ = loading.prescribe(network.dim(), When::End, start, &mut target, None);
        if let Some((node, motion, obstacle)) =
            contact.prescribed_crossing(loading.moving_dofs(), start, &target)
        {
            return Err(scenario.setting_error(
                &format!("motion[{motion}]"),
                format!(
                    "motion {motion} puts node {node} onto or through obstacle {obstacle} at \
                     its end (the static target): a prescribed node cannot be held off an \
                     obstacle; change the motion or the obstacle"
                ),
            ));
        }
    }
    // In time, each motion's path up to the end of the run (straight between a table's
    // rows): a node it prescribes whole (no free DOF to make way) driven onto or through
    // an obstacle would stop the run at that step.
    if scenario.method() != Method::Static && loading.has_moving() {
        if let Ok(grid) = scenario.time_grid() {
            let dim = network.dim();
            // Against each obstacle, the nodes the barrier cannot lift out of a prescribed
            // path: one held on every axis, or, against a plane, one with no free DOF
            // along its normal. The motion named: the one moving the node most along it.
            let pick = |node: usize, dofs: &[(usize, usize)], k: usize| match &contact.obstacles()
                [k]
                .shape
            {
                Shape::Plane { normal, .. } => (!network.free_along(node, normal)).then(|| {
                    dofs.iter()
                        .max_by(|x, y| normal[x.0 % dim].abs().total_cmp(&normal[y.0 % dim].abs()))
                        .map_or(0, |d| d.1)
                }),
                _ => (0..dim)
                    .all(|a| network.free_index()[node * dim + a] == FIXED_DOF)
                    .then(|| dofs[0].1),
            };
            let mut times = vec![0.0, grid.end()];
            for motion in loading.motions() {
                if let crate::physics::loads::MotionKind::Table(table) = &motion.kind {
                    times.extend(table.times().iter().filter(|&&t| t > 0.0 && t < grid.end()));
                }
            }
            times.sort_by(f64::total_cmp);
            times.dedup();
            // `prescribe` writes every moving DOF: two buffers serve every window.
            let (mut from, mut to) = (start.to_vec(), start.to_vec());
            for pair in times.windows(2) {
                let (a, t) = (pair[0], pair[1]);
                let _ = loading.prescribe(dim, When::At(a), start, &mut from, None);
                let _ = loading.prescribe(dim, When::At(t), start, &mut to, None);
                if let Some((node, motion, obstacle)) =
                    contact.prescribed_crossing_where(loading.moving_dofs(), &from, &to, pick)
                {
                    return Err(scenario.setting_error(
                        &format!("motion[{motion}]"),
                        format!(
                            "motion {motion} drives node {node} onto or through obstacle \
                             {obstacle} between t = {a} s and {t} s (the run ends at {} s): a \
                             node whose free DOFs cannot lift it off the obstacle cannot be \
                             held off it, so the run would stop at that step; change the \
                             motion or the obstacle, or end the run sooner",
                            grid.end()
                        ),
                    ));
                }
            }
        }
    }
    Ok(Some(contact))
}

/// The smallest `[contact] distance` d̂, as a fraction of the network's largest
/// coordinate or size ([`distance_range`]).
pub const DISTANCE_RESOLUTION: f64 = 1e-10;

/// The `[contact] distance` d̂ (m) that fits `network`: from [`DISTANCE_RESOLUTION`] of
/// the larger of its largest coordinate and its bounding-box diagonal (a node resting at
/// d̂/2 is then resolved to ~1e-6 of d̂, a coordinate's rounding being 2.2e-16 of it) up
/// to that diagonal.
pub fn distance_range(network: &Network) -> (f64, f64) {
    let diagonal = bounding_diagonal(network);
    let largest = network
        .initial_positions()
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    (DISTANCE_RESOLUTION * largest.max(diagonal), diagonal)
}

/// The diagonal of the network's initial bounding box (m); 1 m for a single point.
fn bounding_diagonal(network: &Network) -> f64 {
    let dim = network.dim();
    let x = network.initial_positions();
    let diagonal = (0..dim)
        .map(|a| {
            let (lo, hi) = x
                .iter()
                .skip(a)
                .step_by(dim)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            (hi - lo).powi(2)
        })
        .sum::<f64>()
        .sqrt();
    if diagonal > 0.0 {
        diagonal
    } else {
        1.0
    }
}
