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
    // Hostile trials 4 (D7) and 5 (N6): a node prescribed whole, or one whose free DOFs
    // lie along the floor (here x, which cannot lift it off), is refused when the scenario
    // is read (exit 2, and by `check`), from its path to the end of the run.
    for (name, motion, when, code) in [
        (
            "hostile-motion-all",
            "velocity = [0.0, -1.0]",
            "between t = 0 s and 1 s",
            2,
        ),
        (
            "hostile-motion-y",
            "dofs = \"y\"\nvelocity = [0.0, -1.0]",
            "between t = 0 s and 1 s",
            2,
        ),
    ] {
        let output = driven_into_floor(name, motion, "implicit-euler", "dt = 0.01\nend = 1.0");
        refused(&output, &["motion[0]", "node 0", "obstacle 0", when]);
        assert_eq!(output.status.code(), Some(code), "{name}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!stderr.contains("collapsed"), "{stderr}");
    }
    // `check` reads the scenario the first case wrote (`write_case`'s folder).
    let scenario = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("hostile-motion-all")
        .join("scenario.toml");
    let checked = springnet(&["check", s(&scenario)]);
    assert_eq!(checked.status.code(), Some(2), "check let it through");
    // Ended before it gets there, the same motion is no error.
    let output = driven_into_floor(
        "hostile-motion-short",
        "velocity = [0.0, -1.0]",
        "implicit-euler",
        "dt = 0.01\nend = 0.05",
    );
    common::ok(output);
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

/// `b′(d)` of IPC's barrier `b(d) = −κ (d − d̂)² ln(d/d̂)` (Li et al. 2020, "Incremental
/// Potential Contact", eq. 6), differentiated by hand: the force a node at `d` gets is
/// `−b′(d)`.
fn barrier_slope(d: f64, dhat: f64, kappa: f64) -> f64 {
    -kappa * (2.0 * (d - dhat) * (d / dhat).ln() + (d - dhat).powi(2) / d)
}

#[test]
fn a_static_solve_of_nodes_closer_to_the_floor_than_the_nudge_finds_their_rest() {
    // §5: three nodes 1e-7 m above the floor, joined by two level springs of 0.5 m. The
    // static solve's symmetry nudge (1e-6 of the shortest spring, 5e-7 m) moved nodes
    // below the floor, and the solve failed ("non-finite … collapsed"). Now the nudge is
    // shortened by the barrier's CCD step, and the nodes rise to where the barrier
    // carries each one's weight: −b′(d) = m g (Newton's first law; the level springs at
    // rest length carry nothing vertical).
    let scenario = write_case(
        "hostile-nudge-static",
        "0 1e-7\n1 1e-7\n0.5 1e-7\n",
        "0 1 100\n1 2 100\n",
        "mass = 0.1\n[integrator]\nmethod = \"static\"\ntolerance = 1e-9\n[output]\nplots = false\n\
         [contact]\ndistance = 1e-3\nstiffness = 100.0\n\
         [[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n",
        "dt = 0.01\nend = 1.0",
    );
    let out = fresh_dir("hostile-nudge-static-out");
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    let summary = summary(&out);
    assert_eq!(summary["status"], "completed");
    let positions = summary["equilibrium"]["positions"].as_array().unwrap();
    assert_eq!(positions.len(), 3);
    let weight = 0.1 * 9.81;
    for (node, p) in positions.iter().enumerate() {
        let y = p[1].as_f64().unwrap();
        assert!(y > 0.0 && y < 1e-3, "node {node} at y = {y}");
        let force = -barrier_slope(y, 1e-3, 100.0);
        assert!(
            (force - weight).abs() <= 1e-8,
            "node {node} at y = {y}: barrier force {force} N, weight {weight} N"
        );
    }
}

#[test]
fn a_failed_step_in_contact_names_the_obstacle_and_the_contact_keys() {
    // §7: a node starting 1e-30 m above a plane (the barrier's force there is ~1e27 N)
    // failed with advice about the tolerance and dt only. The message now says contact
    // was active, where, and which keys could help.
    let scenario = write_case(
        "hostile-contact-advice",
        "0 1e-30\n1 1\n2 2\n",
        "0 1 100\n1 2 100\n",
        "[output]\nplots = false\n[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\n\
         normal = [0.0, 1.0]\nfriction = 0.5\n",
        "dt = 0.01\nend = 0.1",
    );
    let out = fresh_dir("hostile-contact-advice-out");
    let output = springnet(&["run", s(&scenario), "--out", s(&out)]);
    refused(
        &output,
        &[
            "contact was active: node 0 is",
            "from obstacle 0",
            "contact.distance",
            "contact.stiffness",
            "start the node further off",
            "obstacle[0].friction = 0.5",
            "contact.friction_velocity",
        ],
    );
    // An extreme κ keeps the nodes out of the barrier's reach in every iterate (the line
    // search finds no decrease), yet the step heads into it: still named.
    let scenario = write_case(
        "hostile-contact-advice-kappa",
        "0 0.01\n1 0.01\n2 0.01\n",
        "0 1 100\n1 2 100\n",
        "[output]\nplots = false\n[contact]\nstiffness = 1e308\n[[obstacle]]\nkind = \"plane\"\n\
         point = [0.0, 0.0]\nnormal = [0.0, 1.0]\n",
        "dt = 0.01\nend = 0.5",
    );
    let out = fresh_dir("hostile-contact-advice-kappa-out");
    let output = springnet(&["run", s(&scenario), "--out", s(&out)]);
    refused(
        &output,
        &[
            "contact was active: node",
            "from obstacle 0",
            "stiffness κ = 1.000e308 J/m², contact.stiffness",
        ],
    );
}

/// `springnet ARGS` on a shipped example; its stdout and stderr together.
fn on_example(args: &[&str]) -> String {
    let output = springnet(args);
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

#[test]
fn parts_resting_on_an_obstacle_are_not_warned_about_as_falling_forever() {
    // §8: "tied to no fixed node … they fall freely, and have no static equilibrium" was
    // printed for drop, drape and walker, each held by an obstacle.
    for name in ["drop", "drape", "walker"] {
        let scenario = common::example(name).join("scenario.toml");
        let text = on_example(&["check", s(&scenario)]);
        assert!(!text.contains("tied to no fixed node"), "{name}: {text}");
        assert!(!text.contains("fall freely"), "{name}: {text}");
    }
    // A static solve has no friction: there the warning says what holds the sheet and
    // what does not.
    let drop = common::example("drop").join("scenario.toml");
    let out = fresh_dir("hostile-static-drop-out");
    let text = on_example(&[
        "run",
        s(&drop),
        "--method",
        "static",
        "--no-plots",
        "--out",
        s(&out),
    ]);
    assert_eq!(summary(&out)["status"], "completed", "{text}");
    assert!(
        text.contains("rest on obstacle 0 only: it holds them along its normal, but a static solve has no friction"),
        "{text}"
    );
    // The same sheet beside the floor's edge of a ball falls past it: still warned.
    let scenario = write_case(
        "hostile-beside-ball",
        "2 1\n3 1\n",
        "0 1 100\n",
        "[[obstacle]]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = 0.5\n",
        "dt = 0.01\nend = 0.1",
    );
    let text = on_example(&["check", s(&scenario)]);
    assert!(
        text.contains(
            "1 part(s) are tied to no fixed node (the one with node 0): they fall freely"
        ),
        "{text}"
    );
}

#[test]
fn a_static_drape_says_that_static_has_no_friction_to_hold_the_cloth() {
    // §8: `--method static` on the drape (a cloth over a ball, held by friction) failed
    // with "fix one of its nodes" as the only advice.
    let drape = common::example("drape").join("scenario.toml");
    let out = fresh_dir("hostile-static-drape-out");
    let output = springnet(&[
        "run",
        s(&drape),
        "--method",
        "static",
        "--out",
        s(&out),
        "--no-plots",
    ]);
    refused(
        &output,
        &[
            "only by obstacle 0",
            "a static solve has no friction",
            "--method implicit-euler",
        ],
    );
}

#[test]
fn the_walker_has_energy_figures_against_a_reference_resting_on_the_floor() {
    // §8: the walker printed "energy: no figures … no node is fixed": a driven run's
    // reference (the end's equilibrium) ignored the floor. It rests on it now.
    let walker = common::example("walker").join("scenario.toml");
    let out = fresh_dir("hostile-walker-energy-out");
    let text = common::ok(springnet(&[
        "run",
        s(&walker),
        "--out",
        s(&out),
        "--no-plots",
        "--t-end",
        "1",
    ]));
    assert!(!text.contains("no node is fixed"), "{text}");
    assert!(!text.contains("no reference equilibrium"), "{text}");
    let summary = summary(&out);
    assert!(summary["energy_drift"].is_number(), "{summary}");
}

#[test]
fn a_large_ball_as_ground_takes_the_landing() {
    // §9: a ball of radius 1e4 m under the triangle stalled at t = 0.14 s (residual
    // 1.4e-2 N): |p − c| − r rounded y = p − c (1.8e-12 m at 1e4 m), and the barrier's
    // stiffness there made that a force above the tolerance. Radii 1e4 to 1e8 now land.
    for radius in ["1e4", "1e6", "1e8"] {
        let (output, out) = triangle_run(
            &format!("hostile-large-ball-{radius}"),
            &format!("kind = \"sphere\"\ncenter = [0.0, -{radius}]\nradius = {radius}"),
            "",
        );
        common::ok(output);
        assert_eq!(summary(&out)["status"], "completed", "r = {radius}");
        let (_, contacts) = read_csv(&out.join("contacts.csv"));
        assert!(
            contacts.last().unwrap()[1] >= 2.0,
            "r = {radius}: not landed"
        );
    }
}

#[test]
fn the_distance_from_a_large_ball_is_accurate_to_1e_12_of_itself() {
    // §9's cause. For a ball centred at (0, −r) the distance of (x, y) is, without
    // cancellation, √(x² + (y + r)²) − r = (x² + y² + 2 y r)/(√(x² + (y + r)²) + r).
    // The plain form's error was 1.8e-12 m at r = 1e4 (6e-8 of d = 3e-5 m).
    use springnet::physics::contact::{Obstacle, Shape};
    for r in [1.0, 1e4, 1e8] {
        let ball = Obstacle {
            shape: Shape::Sphere {
                center: vec![0.0, -r],
                radius: r,
            },
            friction: 0.0,
        };
        for (x, y) in [(0.0, 3e-5), (0.3, 1e-4), (1.0, 2e-7), (0.01, 1e-9)] {
            let reference =
                (x * x + y * y + 2.0 * y * r) / ((x * x + (y + r) * (y + r)).sqrt() + r);
            let d = ball.distance(&[x, y]);
            assert!(
                (d - reference).abs() <= 1e-12 * reference.abs(),
                "r = {r}, ({x}, {y}): {d} vs {reference}"
            );
        }
    }
}

#[test]
fn contact_settings_without_an_obstacle_are_warned_about() {
    // §10: [contact] with no [[obstacle]] was silently ignored.
    let scenario = write_case(
        "hostile-contact-alone",
        "0 0\n1 0\n",
        "0 1 100\n",
        "fixed = [0]\n[contact]\ndistance = 1e-3\n",
        "dt = 0.01\nend = 0.1",
    );
    let text = on_example(&["check", s(&scenario)]);
    assert!(
        text.contains("`contact`: ignored: there is no [[obstacle]]"),
        "{text}"
    );
}

#[test]
fn compare_refuses_an_explicit_method_with_obstacles_before_running_any() {
    // §10: compare ran implicit Euler, then stopped at verlet.
    let (_, out) = triangle_run(
        "hostile-compare-src",
        "kind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]",
        "",
    );
    let scenario = out
        .parent()
        .unwrap()
        .join("hostile-compare-src/scenario.toml");
    let folder = fresh_dir("hostile-compare-out");
    let compared = folder.join("cmp");
    let output = springnet(&[
        "compare",
        s(&scenario),
        "--methods",
        "implicit-euler,verlet",
        "--out",
        s(&compared),
    ]);
    refused(&output, &["verlet", "cannot take obstacles"]);
    assert!(
        !compared.join("implicit-euler_dt0.01").exists(),
        "implicit Euler ran before the refusal"
    );
}

#[test]
fn info_with_obstacles_gives_the_barrier_not_explicit_limits() {
    // §10: info printed explicit stability limits for methods such a scenario refuses,
    // and not the resolved d̂ and κ.
    let drop = common::example("drop").join("scenario.toml");
    let text = on_example(&["info", s(&drop)]);
    assert!(!text.contains("explicit stability limit"), "{text}");
    assert!(
        text.contains(
            "explicit methods (forward-euler, symplectic-euler, verlet) refuse obstacles"
        ),
        "{text}"
    );
    assert!(text.contains("contact: barrier reach d̂ = "), "{text}");
    // The sheet, held by nothing but the floor, is not "a mechanism".
    assert!(
        text.contains("note: the stiffness matrix is singular at t = 0 (ω_min = 0): parts that only the obstacles hold move rigidly"),
        "{text}"
    );
    // Without obstacles, the limit as before.
    let text = on_example(&["info", &common::homework_b_scenario()]);
    assert!(text.contains("explicit stability limit"), "{text}");
    assert!(!text.contains("barrier reach"), "{text}");
}

#[test]
fn the_session_refuses_positions_on_or_inside_an_obstacle() {
    // P2: `sim.x` could put a node inside the floor; the next step then failed with "a
    // spring may have collapsed". The setter refuses it, as `check` refuses such a start.
    let scenario = write_case(
        "hostile-session-x",
        "0 0.1\n1 0.1\n",
        "0 1 100\n",
        "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n",
        "dt = 0.01\nend = 0.1",
    );
    let scenario = springnet::io::scenario::Scenario::from_file(&scenario).unwrap();
    let mut session = springnet::session::Session::new(&scenario).unwrap();
    let before = session.state().positions.clone();
    let error = session
        .set_positions(&[0.0, -0.5, 1.0, 0.1])
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("node 0 would be inside obstacle 0 (depth 5.000e-1 m)"),
        "{error}"
    );
    let error = session
        .set_positions(&[0.0, 0.1, 1.0, 0.0])
        .unwrap_err()
        .to_string();
    assert!(error.contains("node 1 would be on obstacle 0"), "{error}");
    assert_eq!(session.state().positions, before);
    session.set_positions(&[0.0, 0.2, 1.0, 0.2]).unwrap();
    assert_eq!(session.state().positions, [0.0, 0.2, 1.0, 0.2]);
}

#[test]
fn the_drape_says_once_why_it_has_no_energy_fractions() {
    // §8/§10: the drape printed "energy: no figures, no reference equilibrium" with two
    // bare residuals. Friction holds the cloth on the ball, and the reference (like a
    // static solve) has none: said once, and what is missing is named.
    let drape = common::example("drape").join("scenario.toml");
    let out = fresh_dir("hostile-drape-energy-out");
    let text = common::ok(springnet(&[
        "run",
        s(&drape),
        "--out",
        s(&out),
        "--no-plots",
    ]));
    let lines: Vec<&str> = text.lines().filter(|l| l.contains("energy:")).collect();
    assert_eq!(lines.len(), 1, "{text}");
    // Trials 3 (newcomer 3): the reason first and alone, known before the run; no
    // Newton residuals of two reference solves that could not succeed.
    assert_eq!(
        lines[0],
        "  energy: no drift or lost fraction: no reference equilibrium can exist: no node is \
         fixed and the only obstacle is a ball, on which nothing rests without friction (the \
         reference has none); friction alone holds the network there",
        "{text}"
    );
    assert!(!text.contains("Newton iterations left"), "{text}");
    assert_eq!(summary(&out)["status"], "completed");
}

#[test]
fn a_node_pushed_sideways_into_a_circle_rides_over_it_on_its_free_dof() {
    // `[[motion]] dofs = "x"` pushes node 0 (y free, no gravity, tied by a spring to the
    // fixed node 1) at 1 m/s into a circle of radius 0.5 at height 0.3. The step that
    // reached it stopped the run ("motion[0] drives node 0 onto or through obstacle 0"),
    // though the barrier can lift y out of the way: now such steps are retaken in
    // halves, and the node rides over the top, outside in every frame.
    let scenario = write_case(
        "hostile-sideways",
        "-1 0.3\n-2 0.3\n",
        "0 1 100\n",
        "fixed = [1]\ngravity = [0.0, 0.0]\nmass = 0.1\n[output]\nplots = false\n\
         [[motion]]\nnodes = [0]\ndofs = \"x\"\nvelocity = [1.0, 0.0]\n\
         [[obstacle]]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = 0.5\n",
        "dt = 0.01\nend = 1.5",
    );
    let out = fresh_dir("hostile-sideways-out");
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    let summary = summary(&out);
    assert_eq!(summary["status"], "completed");
    assert!(summary["halving"]["steps_halved"].as_u64().unwrap() >= 1);
    let (_, rows) = read_csv(&out.join("trajectory.csv"));
    for row in &rows {
        let (x, y) = (row[1], row[2]);
        assert!(
            (x * x + y * y).sqrt() > 0.5,
            "t = {}: node 0 at ({x}, {y})",
            row[0]
        );
    }
    // x follows the motion exactly; over the top (x = 0 at t = 1 s) y is above the ball.
    let top = rows.iter().find(|r| (r[0] - 1.0).abs() < 1e-9).unwrap();
    assert!(top[1].abs() < 1e-12, "x(1 s) = {}", top[1]);
    assert!(top[2] > 0.5, "y(1 s) = {}", top[2]);
}

#[test]
fn the_ccd_step_towards_a_large_ball_keeps_its_fraction_of_the_distance() {
    // §9: the CCD filter's quadratic took |y|² − (r + s d₀)² as a difference of squares,
    // which loses d₀ = 1e-8 m on a ball of radius 1e8 m (|y|² ≈ 1e16, ulp 2 m²) and let
    // a full step through. Straight at the centre at unit speed, d(α) = d₀ − α, so the
    // largest α with d(α) ≥ s d₀ is (1 − s) d₀ (closed form).
    use springnet::physics::contact::{Obstacle, Shape, CCD_FRACTION};
    for (r, d0) in [(1.0, 1e-3), (1e4, 1e-6), (1e8, 1e-8)] {
        let ball = Obstacle {
            shape: Shape::Sphere {
                center: vec![0.0, -r],
                radius: r,
            },
            friction: 0.0,
        };
        let alpha = ball.max_step(&[0.0, d0], &[0.0, -1.0], CCD_FRACTION);
        let expected = (1.0 - CCD_FRACTION) * d0;
        assert!(
            (alpha - expected).abs() <= 1e-9 * expected,
            "r = {r}, d₀ = {d0}: α = {alpha}, expected {expected}"
        );
    }
}

/// Trials 3, D1: the 1 m triangle 1 cm above a floor with friction, its top node pushed
/// down with 20 kN, `method`; `distance` is `contact.distance`. The run's output.
///
/// D1 pushed with 10 kN, and Newmark diverged at t = 1.2 s; but that run is chaotic (a
/// round-off difference in the spring force grows from 1e-20 m to 0.1 m by t = 0.2 s),
/// and with the force computed as `(k/l)(1 − l/L)` Newton stalls at t = 0.587 s before
/// any divergence. With 20 kN Newmark diverges at t = 0.176 s under either arithmetic
/// (their positions still within 4e-14 m there).
fn pressed_triangle(name: &str, method: &str, distance: &str, end: &str) -> std::process::Output {
    let scenario = write_case(
        name,
        "0 0.01\n1 0.01\n0.5 0.5\n",
        "0 1 1000\n1 2 1000\n0 2 1000\n",
        &format!(
            "mass = 1.0\n[integrator]\nmethod = \"{method}\"\n[output]\nplots = false\n\
             [[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n\
             friction = 0.5\n[contact]\ndistance = {distance}\n[[load]]\nnodes = [2]\n\
             force = [0.0, -2e4]\n"
        ),
        &format!("dt = 0.001\nend = {end}"),
    );
    let out = fresh_dir(&format!("{name}-out"));
    springnet(&["run", s(&scenario), "--out", s(&out), "--no-plots"])
}

#[test]
fn a_newmark_divergence_in_hard_contact_names_the_contact_not_the_explicit_limit() {
    // D1: Newmark diverged (at t ≈ 1.2 s, 10 kN) and the message quoted the explicit limit
    // Δt_crit = 0.0329 s with "Lower dt", though dt = 1 ms is 33× below it and the limit
    // is the explicit methods'. The cause is the unresolved barrier.
    let output = pressed_triangle("trials3-newmark-hard", "newmark", "1e-3", "30");
    refused(
        &output,
        &[
            "newmark diverged",
            "likely cause is contact",
            "from obstacle 0",
            "contact.distance = 1.000e-3 m",
            "contact.stiffness",
            "implicit-euler",
            "1/ω = ",
        ],
    );
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains("explicit stability limit") && !stderr.contains("Lower dt"),
        "{stderr}"
    );
}

#[test]
fn a_contact_distance_that_does_not_fit_the_network_is_refused_by_check() {
    // D3: d̂ = 1e300, 1e6 (on a 1 m triangle) and 1e-300 passed `check` and failed in the
    // first steps with causes about dt, tolerance or "start the node further off".
    for (distance, name) in [("1e300", "huge"), ("1e6", "large"), ("1e-300", "tiny")] {
        let scenario = write_case(
            &format!("trials3-distance-{name}"),
            "0 0.01\n1 0.01\n0.5 0.5\n",
            "0 1 1000\n1 2 1000\n0 2 1000\n",
            &format!(
                "[integrator]\nmethod = \"implicit-euler\"\n[[obstacle]]\nkind = \"plane\"\n\
                 point = [0.0, 0.0]\nnormal = [0.0, 1.0]\n[contact]\ndistance = {distance}\n"
            ),
            "dt = 0.001\nend = 0.01",
        );
        let output = springnet(&["check", s(&scenario)]);
        refused(
            &output,
            &[
                "contact.distance",
                "does not fit this network",
                "between 1.114e-10 m",
                "and 1.114e0 m",
            ],
        );
    }
    // The ends of the range are accepted.
    for distance in ["1.2e-10", "1.1"] {
        let scenario = write_case(
            "trials3-distance-edge",
            "0 0.01\n1 0.01\n0.5 0.5\n",
            "0 1 1000\n1 2 1000\n0 2 1000\n",
            &format!(
                "[integrator]\nmethod = \"implicit-euler\"\n[[obstacle]]\nkind = \"plane\"\n\
                 point = [0.0, 0.0]\nnormal = [0.0, 1.0]\n[contact]\ndistance = {distance}\n"
            ),
            "dt = 0.001\nend = 0.01",
        );
        common::ok(springnet(&["check", s(&scenario)]));
    }
}

#[test]
fn the_drops_energy_balance_closes_and_it_loses_at_most_what_was_available() {
    // Newcomer 8: the drop printed "lost 100.23 % of the 3.611475 J available": the
    // adaptive κ's raise put 9.5e-3 J into the barrier, counted as lost (it is put in
    // and then dissipated) but not as available. Now available = E₀ − E_eq + stiffening.
    let out = fresh_dir("trials3-drop-balance");
    let scenario = common::example("drop").join("scenario.toml");
    let text = on_example(&["run", s(&scenario), "--out", s(&out), "--no-plots"]);
    let e = &summary(&out)["energy"];
    let f = |k: &str| e[k].as_f64().unwrap_or_else(|| panic!("energy.{k}: {e}"));
    let (initial, last, contact, stiffening, equilibrium, available) = (
        f("initial"),
        f("last"),
        f("contact"),
        f("stiffening"),
        f("equilibrium"),
        f("available"),
    );
    assert!(stiffening > 0.0, "the drop's κ no longer adapts: {e}");
    // The drop starts out of contact: the barrier's energy at t = 0 is 0.
    assert!((available - (initial - equilibrium + stiffening)).abs() < 1e-12 * available);
    let lost = summary(&out)["energy_lost_fraction"].as_f64().unwrap() * available;
    // The closed balance: what was available is what was lost plus what is left above
    // the reference equilibrium (the springs', gravity's and the barrier's energy).
    let left = last + contact - equilibrium;
    assert!(
        (available - (lost + left)).abs() < 1e-9 * available,
        "available {available} ≠ lost {lost} + left {left}"
    );
    // At rest at the end: little is left, and the loss is below 100 %.
    assert!(
        left >= 0.0 && left < 1e-2 * available,
        "left {left} of {available}"
    );
    let percent = text
        .split("energy: lost ")
        .nth(1)
        .and_then(|t| t.split(" %").next())
        .and_then(|p| p.parse::<f64>().ok())
        .unwrap_or_else(|| panic!("no energy line: {text}"));
    assert!(
        percent > 99.0 && percent <= 100.0,
        "lost {percent} %: {text}"
    );
}

/// Hostile trial 6, H2: with a floor and a side wall (or a floor and a ball), a node
/// pulled down into the floor along y with x free passed `check` (the rule asked the free
/// DOFs to lie along every plane, with planes only). Each obstacle is now taken on its own:
/// x lies along the floor, so the floor is refused; it is not along the wall, whose
/// approach the free x could make way for.
#[test]
fn a_motion_into_a_floor_beside_a_wall_or_a_ball_is_refused_by_check() {
    for (name, second) in [
        (
            "hostile-floor-wall",
            "kind = \"plane\"\npoint = [5.0, 0.0]\nnormal = [-1.0, 0.0]",
        ),
        (
            "hostile-floor-ball",
            "kind = \"sphere\"\ncenter = [3.0, 3.0]\nradius = 0.5",
        ),
    ] {
        for (end, refused) in [("1.0", true), ("0.05", false)] {
            let scenario = write_case(
                &format!("{name}-{end}"),
                "0 0.1\n1 0.1\n",
                "0 1 100\n",
                &format!(
                    "mass = 0.1\n[[motion]]\nnodes = [0]\ndofs = \"y\"\nvelocity = [0.0, -1.0]\n\
                     [[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n\
                     [[obstacle]]\n{second}\n"
                ),
                &format!("dt = 0.01\nend = {end}"),
            );
            let checked = springnet(&["check", s(&scenario)]);
            let stderr = String::from_utf8_lossy(&checked.stderr);
            match refused {
                true => {
                    assert_eq!(checked.status.code(), Some(2), "{name}: {stderr}");
                    assert!(
                        stderr.contains("motion[0]") && stderr.contains("obstacle 0"),
                        "{stderr}"
                    );
                }
                false => assert!(checked.status.success(), "{name} to {end} s: {stderr}"),
            }
        }
    }
}
