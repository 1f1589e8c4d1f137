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

/// A triangle 0.1 m above y = 0 with `obstacle` (its lines) and `extra` lines; the
/// output of `springnet run`.
fn triangle_run(
    name: &str,
    obstacle: &str,
    extra: &str,
) -> (std::process::Output, std::path::PathBuf) {
    let scenario = write_case(
        name,
        "0 0.1\n1 0.1\n0.5 0.2\n",
        "0 1 100\n1 2 100\n0 2 100\n",
        &format!("{extra}\n[output]\nplots = false\n[[obstacle]]\n{obstacle}\n"),
        "dt = 0.01\nend = 0.2",
    );
    let out = fresh_dir(&format!("{name}-out"));
    (springnet(&["run", s(&scenario), "--out", s(&out)]), out)
}

fn refused(output: &std::process::Output, parts: &[&str]) {
    assert!(!output.status.success(), "accepted");
    let stderr = String::from_utf8_lossy(&output.stderr);
    for part in parts {
        assert!(stderr.contains(part), "`{part}` not in: {stderr}");
    }
}

#[test]
fn an_obstacle_too_large_for_squared_distances_is_refused_by_key() {
    // §3: |p − c|² overflowed to inf for r = 1e200, and the nodes fell through.
    let (output, _) = triangle_run(
        "hostile-huge-sphere",
        "kind = \"sphere\"\ncenter = [0.0, -1e200]\nradius = 1e200",
        "",
    );
    refused(&output, &["obstacle[0].center", "1e100"]);
    let (output, _) = triangle_run(
        "hostile-huge-radius",
        "kind = \"sphere\"\ncenter = [0.0, -1.0]\nradius = 1e200",
        "",
    );
    refused(&output, &["obstacle[0].radius", "1e100"]);
}

#[test]
fn a_plane_normal_of_any_size_gives_the_same_run() {
    // §3: [1e200, 1e200] overflowed (a false "starts on obstacle 0") and [1e-200, 1e-200]
    // was refused as zero; both are the direction (1, 1)/√2, as [1, 1] is.
    let plane = |n: &str| format!("kind = \"plane\"\npoint = [0.0, -0.05]\nnormal = [{n}, {n}]");
    let (output, reference) = triangle_run("hostile-normal-1", &plane("1.0"), "");
    common::ok(output);
    let expected = std::fs::read(reference.join("trajectory.csv")).unwrap();
    for (name, n) in [
        ("hostile-normal-big", "1e200"),
        ("hostile-normal-tiny", "1e-200"),
    ] {
        let (output, out) = triangle_run(name, &plane(n), "");
        common::ok(output);
        assert_eq!(
            std::fs::read(out.join("trajectory.csv")).unwrap(),
            expected,
            "normal [{n}, {n}] gave another trajectory"
        );
    }
}

#[test]
fn a_friction_velocity_that_would_underflow_is_refused_with_the_range() {
    // §4: ε_v = 5e-324 made ε_v·Δt = 0, and friction silently switched off.
    let (output, _) = triangle_run(
        "hostile-tiny-friction-velocity",
        "kind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\nfriction = 0.5",
        "[contact]\nfriction_velocity = 5e-324",
    );
    refused(
        &output,
        &["contact.friction_velocity", "1e-100", "1e100", "underflow"],
    );
}

/// §2's two nodes 0.1 m above a floor, node 0 moved by `motion` (its lines); `method`
/// and `time` lines.
fn driven_into_floor(name: &str, motion: &str, method: &str, time: &str) -> std::process::Output {
    let scenario = write_case(
        name,
        "0 0.1\n1 0.1\n",
        "0 1 100\n",
        &format!(
            "mass = 0.1\n[integrator]\nmethod = \"{method}\"\n[output]\nplots = false\n\
             [[motion]]\nnodes = [0]\n{motion}\n[[obstacle]]\nkind = \"plane\"\n\
             point = [0.0, 0.0]\nnormal = [0.0, 1.0]\nfriction = 0.3\n"
        ),
        time,
    );
    std::fs::write(scenario.with_file_name("m.csv"), "0,0,0\n1,0,-0.5\n").unwrap();
    let out = fresh_dir(&format!("{name}-out"));
    springnet(&["run", s(&scenario), "--out", s(&out)])
}

#[test]
fn a_motion_driving_a_node_through_a_floor_is_an_error_naming_it() {
    // §2: node 0 at y = 0.1 moved down at 1 m/s reaches the floor at t = 0.1 s; before,
    // the run completed with it at y = −0.9.
    for (name, motion) in [
        ("hostile-motion-all", "velocity = [0.0, -1.0]"),
        ("hostile-motion-y", "dofs = \"y\"\nvelocity = [0.0, -1.0]"),
    ] {
        let output = driven_into_floor(name, motion, "implicit-euler", "dt = 0.01\nend = 1.0");
        refused(
            &output,
            &["motion[0]", "node 0", "obstacle 0", "t = 0.11 s"],
        );
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!stderr.contains("collapsed"), "{stderr}");
    }
    // The static target (the table's last row, y = 0.1 − 0.5) is refused before solving.
    let output = driven_into_floor(
        "hostile-motion-static",
        "table = \"m.csv\"",
        "static",
        "dt = 0.01\nend = 1.0",
    );
    refused(
        &output,
        &["motion[0]", "node 0", "obstacle 0", "static target"],
    );
}
