//! `[[obstacle]]` and `[contact]`: every bad value is an error naming its key; a node
//! that starts on or inside an obstacle is named with the obstacle; explicit methods
//! refuse obstacles and say which methods take them.

mod common;

use springnet::io::{load_network, scenario::Scenario, InputError};

const NODES: &str = "0, 1\n1, 1\n";
const SPRINGS: &str = "0, 1, 10\n";
const TIME: &str = "dt = 0.01\nend = 0.1";

fn error_of(name: &str, extra: &str) -> String {
    let path = common::write_case(name, NODES, SPRINGS, extra, TIME);
    let result: Result<_, InputError> = Scenario::from_file(&path).and_then(|s| {
        s.validate()?;
        load_network(&s)
    });
    match result {
        Ok(_) => panic!("{name}: expected an error"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(
            message.contains(part),
            "`{message}` should mention `{part}`"
        );
    }
}

const FLOOR: &str = "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n";

#[test]
fn an_unknown_kind_names_the_key_and_the_kinds() {
    let m = error_of("obstacle-kind", "[[obstacle]]\nkind = \"cube\"\n");
    assert_mentions(&m, &["obstacle[0].kind", "`cube`", "plane", "sphere"]);
}

#[test]
fn a_zero_normal_is_refused() {
    let m = error_of(
        "obstacle-zero-normal",
        "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 0.0]\n",
    );
    assert_mentions(&m, &["obstacle[0].normal", "is zero"]);
}

#[test]
fn a_negative_radius_or_friction_is_refused() {
    let m = error_of(
        "obstacle-radius",
        &format!("{FLOOR}[[obstacle]]\nkind = \"sphere\"\ncenter = [0.0, 5.0]\nradius = -1.0\n"),
    );
    assert_mentions(&m, &["obstacle[1].radius", "radius = -1", "> 0"]);
    let m = error_of("obstacle-friction", &format!("{FLOOR}friction = -0.2\n"));
    assert_mentions(&m, &["obstacle[0].friction", "friction = -0.2", "≥ 0"]);
}

#[test]
fn missing_and_foreign_fields_are_named() {
    let m = error_of(
        "obstacle-no-normal",
        "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\n",
    );
    assert_mentions(&m, &["obstacle[0].normal", "needs `normal`"]);
    let m = error_of(
        "obstacle-radius-on-plane",
        &format!("{FLOOR}radius = 1.0\n"),
    );
    assert_mentions(&m, &["obstacle[0].radius", "takes no `radius`"]);
    let m = error_of(
        "obstacle-3d-in-2d",
        "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 1.0]\n",
    );
    assert_mentions(&m, &["obstacle[0].point", "3 coordinates", "2D"]);
}

#[test]
fn contact_settings_are_checked() {
    let m = error_of(
        "contact-distance",
        &format!("{FLOOR}[contact]\ndistance = 0.0\n"),
    );
    assert_mentions(&m, &["contact.distance", "> 0"]);
    let m = error_of(
        "contact-stiffness",
        &format!("{FLOOR}[contact]\nstiffness = -3.0\n"),
    );
    assert_mentions(&m, &["contact.stiffness", "≥ 0"]);
    let m = error_of(
        "contact-epsilon",
        &format!("{FLOOR}[contact]\nfriction_velocity = 0.0\n"),
    );
    assert_mentions(
        &m,
        &["contact.friction_velocity", "between 1e-100 and 1e100"],
    );
}

#[test]
fn a_node_starting_on_or_inside_an_obstacle_is_named() {
    let m = error_of(
        "obstacle-inside",
        "[[obstacle]]\nkind = \"circle\"\ncenter = [1.0, 1.5]\nradius = 0.6\n",
    );
    assert_mentions(&m, &["obstacle[0]", "node 1", "inside obstacle 0"]);
    let m = error_of(
        "obstacle-on",
        "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 1.0]\nnormal = [0.0, 1.0]\n",
    );
    assert_mentions(&m, &["node 0", "on obstacle 0"]);
}

#[test]
fn explicit_methods_refuse_obstacles_and_name_the_implicit_ones() {
    for method in ["forward-euler", "symplectic-euler", "verlet"] {
        let m = error_of(
            &format!("obstacle-{method}"),
            &format!("{FLOOR}[integrator]\nmethod = \"{method}\"\n"),
        );
        assert_mentions(
            &m,
            &["integrator.method", method, "implicit-euler", "newmark"],
        );
    }
}

#[test]
fn newmark_with_gamma_zero_refuses_friction_and_says_why() {
    let m = error_of(
        "obstacle-gamma-zero",
        &format!("{FLOOR}friction = 0.3\n[integrator]\nmethod = \"newmark\"\ngamma = 0.0\n"),
    );
    assert_mentions(&m, &["integrator.gamma", "friction", "> 0"]);
}

#[test]
fn the_cli_says_the_same_with_the_key() {
    let path = common::write_case(
        "obstacle-cli",
        NODES,
        SPRINGS,
        "[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 0.0]\n",
        TIME,
    );
    let out = common::springnet(&["check", common::s(&path)]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_mentions(&stderr, &["obstacle[0].normal", "is zero"]);
    assert!(!stderr.contains("panicked"));
}

#[test]
fn info_reports_each_obstacles_nearest_node_and_distance() {
    let path = common::write_case(
        "obstacle-info",
        "0, 1\n1, 0.5\n",
        SPRINGS,
        &format!("{FLOOR}[[obstacle]]\nkind = \"circle\"\ncenter = [3.0, 0.5]\nradius = 1.0\n"),
        TIME,
    );
    let out = common::ok(common::springnet(&["info", common::s(&path)]));
    assert_mentions(
        &out,
        &[
            "obstacle 0: nearest node 1 at 5.000000e-1 m",
            "obstacle 1: nearest node 1 at 1.000000e0 m",
        ],
    );
}
