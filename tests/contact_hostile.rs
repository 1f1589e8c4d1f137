//! The hostile trial's contact defects (/work/notes/hostile-report.md), each reproduced
//! through the binary.

mod common;

use common::{fresh_dir, read_csv, s, springnet, summary, write_case};

/// §1 of the report: node 0 thrown at 20 m/s, Δt = 0.1 s, from 0.5 m above a ball of
/// radius 0.5 at the origin. Before the fix one step took it to the free-fall predictor
/// below the ball (y = −1.098): each Newton iterate was outside, the step's straight path
/// went through the middle. Now the step is retaken in halves (each sub-step's straight
/// path checked; a frame-to-frame chord of several sub-steps may cut the ball); returns the trajectory
/// rows and the output folder.
fn thrown_at_ball(name: &str, three_d: bool, method: &str) -> (Vec<Vec<f64>>, std::path::PathBuf) {
    let (nodes, velocity, shape, center) = if three_d {
        (
            "0.2 1 0.1\n3 1 0\n",
            "[0.0, -20.0, 0.0]",
            "sphere",
            "[0.0, 0.0, 0.0]",
        )
    } else {
        ("0 1\n3 1\n", "[0.0, -20.0]", "circle", "[0.0, 0.0]")
    };
    let scenario = write_case(
        name,
        nodes,
        "0 1 100\n",
        &format!(
            "velocity = {velocity}\n[integrator]\nmethod = \"{method}\"\n[output]\nplots = false\n\
             [[obstacle]]\nkind = \"{shape}\"\ncenter = {center}\nradius = 0.5\n"
        ),
        "dt = 0.1\nend = 1.0",
    );
    let out = fresh_dir(&format!("{name}-out"));
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    assert_eq!(summary(&out)["status"], "completed");
    let (_, rows) = read_csv(&out.join("trajectory.csv"));
    assert_eq!(rows.len(), 11);
    let dim = if three_d { 3 } else { 2 };
    for row in &rows {
        let r: f64 = row[1..1 + dim].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(
            r > 0.5,
            "t = {}: node 0 at {:?}, inside the ball",
            row[0],
            &row[1..1 + dim]
        );
    }
    // The bug's first step ended at the free-fall predictor (0, −1.098), in the ball's
    // shadow: below its centre and within its radius of the vertical axis, a place one
    // straight step from above can reach only through the ball. Now the node is above
    // the centre or off to the side.
    let first = &rows[1][1..1 + dim];
    let off_axis = (first[0].powi(2) + if three_d { first[2].powi(2) } else { 0.0 }).sqrt();
    assert!(
        first[1] > 0.0 || off_axis > 0.5,
        "node 0 passed through the ball: {first:?}"
    );
    // The retaken steps show in the summary's counts.
    let halved = summary(&out)["halving"]["steps_halved"].as_u64().unwrap();
    assert!(halved >= 1, "no step was retaken: {halved}");
    (rows, out)
}

#[test]
fn a_fast_node_lands_on_a_circle_with_implicit_euler() {
    let (rows, out) = thrown_at_ball("hostile-ball-2d-euler", false, "implicit-euler");
    // Implicit Euler's hit is inelastic: at t = 0.1 node 0 rests on the top, within the
    // barrier's reach d̂ = 1e-3 × the bounding-box diagonal (3 m) of it.
    assert!(
        rows[1][2] > 0.5 && rows[1][2] < 0.5 + 3e-3,
        "y₀(0.1) = {}",
        rows[1][2]
    );
    let (_, contacts) = read_csv(&out.join("contacts.csv"));
    assert_eq!(
        contacts[1][1], 1.0,
        "no contact recorded at t = 0.1: {:?}",
        contacts[1]
    );
    assert!(contacts[1][2] > 0.0);
}

#[test]
fn a_fast_node_does_not_pass_a_circle_with_newmark() {
    thrown_at_ball("hostile-ball-2d-newmark", false, "newmark");
}

#[test]
fn a_fast_node_off_the_axis_does_not_pass_a_sphere_with_implicit_euler() {
    thrown_at_ball("hostile-ball-3d-euler", true, "implicit-euler");
}

#[test]
fn a_fast_node_off_the_axis_does_not_pass_a_sphere_with_newmark() {
    thrown_at_ball("hostile-ball-3d-newmark", true, "newmark");
}
