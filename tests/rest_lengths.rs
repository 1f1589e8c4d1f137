//! Rest lengths from the springs file's 4th column: springs that start stretched or
//! compressed, pulled to their rest length by `static`; 3-column files unchanged; every
//! bad rest length an error with its file and line.

mod common;

use common::case::{assert_mentions, Case};
use springnet::io::scenario::Scenario;
use springnet::runner::run_scenario;

/// Loads the scenario of `nodes`/`springs` (TOML `extra`), expecting failure: the message.
fn error_of(name: &str, nodes: &str, springs: &str) -> String {
    Case::new(name, nodes, springs)
        .time("dt = 0.1\nend = 1.0")
        .load_error()
}

/// The static equilibrium's positions of a scenario (flat).
fn static_positions(name: &str, nodes: &str, springs: &str, extra: &str) -> Vec<f64> {
    let path = common::write_case(name, nodes, springs, extra, "dt = 0.1\nend = 1.0");
    let mut scenario = Scenario::from_file(&path).unwrap();
    scenario.integrator.method = springnet::Method::Static;
    scenario.output.plots = false;
    let out = common::fresh_dir(&format!("{name}-out"));
    let run = run_scenario(&scenario, &out).unwrap();
    assert!(run.error.is_none(), "{:?}", run.error);
    let eq = run.summary.equilibrium.expect("an equilibrium");
    eq.positions.into_iter().flatten().collect()
}

#[test]
fn a_spring_with_a_4th_column_rest_length_is_pulled_to_it_by_static() {
    // Node 0 fixed at the origin, node 1 free at (1, 0) on a spring of rest length 1.5 m,
    // no gravity: the only equilibrium of one spring with no load is ε = 0 (force k ε = 0),
    // so `static` moves node 1 along the spring to (1.5, 0).
    let x = static_positions(
        "rest-4th-static",
        "0, 0\n1, 0\n",
        "0, 1, 10, 1.5\n",
        "fixed = [0]\ngravity = [0.0, 0.0]",
    );
    // One spring holds node 1 at a distance only: turning about node 0 costs nothing, so
    // the closed form is the length (the solver may drift along that free direction).
    assert_eq!(&x[..2], &[0.0, 0.0]);
    let length = (x[2] * x[2] + x[3] * x[3]).sqrt();
    assert!((length - 1.5).abs() < 1e-10, "{x:?}");
    assert!(x[3].abs() < 1e-3 && x[2] > 0.0, "along the spring: {x:?}");

    // A compressed start pushes out the same way: rest length 0.5 m from 1 m.
    let x = static_positions(
        "rest-4th-static-compressed",
        "0, 0\n0, -1\n",
        "0, 1, 10, 0.5\n",
        "fixed = [0]\ngravity = [0.0, 0.0]",
    );
    let length = (x[2] * x[2] + x[3] * x[3]).sqrt();
    assert!((length - 0.5).abs() < 1e-10 && x[3] < 0.0, "{x:?}");

    // Under gravity the hanging spring stretches from its rest length, not its initial
    // length: k ε = m g (the force magnitude k ε balances the weight), ε = 9.81/100,
    // so node 1 hangs at y = −l (1 + m g / k) = −2 (1.0981) with l = 2 m.
    let x = static_positions(
        "rest-4th-static-hanging",
        "0, 0\n0, -1\n",
        "0, 1, 100, 2\n",
        "fixed = [0]",
    );
    assert!((x[3] + 2.0 * 1.0981).abs() < 1e-10, "{x:?}");
}

#[test]
fn a_prestrained_spring_holds_its_energy_at_t_0() {
    // E = ½ k l ε² with l = 0.8 m and L = 1 m: ε = 0.25, E = ½ · 40 · 0.8 · 0.0625 = 1 J.
    let path = common::write_case(
        "rest-4th-energy",
        "0, 0\n1, 0\n",
        "0, 1, 40, 0.8\n",
        "fixed = [0, 1]\ngravity = [0.0, 0.0]\n[output]\nplots = false",
        "dt = 0.1\nend = 0.2",
    );
    let scenario = Scenario::from_file(&path).unwrap();
    let out = common::fresh_dir("rest-4th-energy-out");
    run_scenario(&scenario, &out).unwrap();
    let (header, rows) = common::read_csv(&out.join("energy.csv"));
    assert_eq!(header[2], "elastic");
    assert!((rows[0][2] - 1.0).abs() < 1e-14, "{rows:?}");
}

#[test]
fn a_4th_column_equal_to_the_initial_lengths_changes_no_result() {
    // Homework network (b) with each spring's initial length written out as its 4th column
    // (shortest round-trip text, so the same f64): the same network, so every result file
    // is the same, byte for byte.
    let nodes = std::fs::read_to_string(common::example("homework-b").join("nodes.txt")).unwrap();
    let springs =
        std::fs::read_to_string(common::example("homework-b").join("springs.txt")).unwrap();
    let xy: Vec<(f64, f64)> = nodes
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|f| f.trim().parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect();
    let with_lengths: String = springs
        .lines()
        .map(|l| {
            let v: Vec<&str> = l.split(',').map(str::trim).collect();
            let (i, j): (usize, usize) = (v[0].parse().unwrap(), v[1].parse().unwrap());
            let length = ((xy[i].0 - xy[j].0).powi(2) + (xy[i].1 - xy[j].1).powi(2)).sqrt();
            format!("{}, {length:?}\n", l.trim())
        })
        .collect();
    let extra = "fixed = [0, 2]\n[output]\nplots = false";
    let time = "dt = 0.1\nend = 5.0";
    let mut outs = Vec::new();
    for (name, springs) in [
        ("rest-3col", springs.as_str()),
        ("rest-4col", &with_lengths),
    ] {
        let path = common::write_case(name, &nodes, springs, extra, time);
        let scenario = Scenario::from_file(&path).unwrap();
        let out = common::fresh_dir(&format!("{name}-out"));
        run_scenario(&scenario, &out).unwrap();
        outs.push(out);
    }
    for file in ["trajectory.csv", "velocity.csv", "energy.csv"] {
        let a = std::fs::read(outs[0].join(file)).unwrap();
        let b = std::fs::read(outs[1].join(file)).unwrap();
        assert!(a == b, "{file} differs");
    }
}

#[test]
fn mixed_3_and_4_column_springs_are_an_error_with_file_and_line() {
    let m = error_of(
        "rest-mixed",
        "0, 0\n1, 0\n2, 0\n",
        "0, 1, 10, 1\n1, 2, 20\n",
    );
    assert_mentions(
        &m,
        &[
            "springs.txt:2",
            "found 3 fields, but line 1 has 4",
            "`i j k l`",
        ],
    );
    let m = error_of("rest-five", "0, 0\n1, 0\n", "0, 1, 10, 1, 2\n");
    assert_mentions(&m, &["springs.txt:1", "found 5 fields", "`i j k l`"]);
}

#[test]
fn a_rest_length_that_is_not_positive_and_finite_is_an_error_with_file_and_line() {
    let nodes = "0, 0\n1, 0\n2, 0\n";
    let m = error_of("rest-zero", nodes, "0, 1, 10, 1\n1, 2, 20, 0\n");
    assert_mentions(&m, &["springs.txt:2", "rest length 0", "a number > 0 (m)"]);
    let m = error_of("rest-negative", nodes, "0, 1, 10, -1\n1, 2, 20, 1\n");
    assert_mentions(&m, &["springs.txt:1", "rest length -1"]);
    let m = error_of("rest-nan", nodes, "0, 1, 10, nan\n1, 2, 20, 1\n");
    assert_mentions(
        &m,
        &["springs.txt:1:11", "rest length l is `nan`", "finite"],
    );
}

#[test]
fn the_tensegrity_example_finds_the_prisms_twist_of_150_degrees() {
    // examples/tensegrity: three struts and six cables with rest length 0.8 of their
    // initial length, the bottom triangle held. A 3-strut prism in self-stressed
    // equilibrium has its top triangle turned by 90° + 180°/n = 150° from its bottom one
    // (Tibert & Pellegrino, "Review of form-finding methods for tensegrity structures",
    // Int. J. Space Structures 18, 2003), which a triangle shows as 150° − 120° = 30°.
    let scenario =
        Scenario::from_file(&common::example("tensegrity").join("scenario.toml")).unwrap();
    let mut scenario = scenario;
    scenario.output.plots = false;
    let out = common::fresh_dir("rest-tensegrity");
    let run = run_scenario(&scenario, &out).unwrap();
    assert!(run.error.is_none(), "{:?}", run.error);
    let p = run.summary.equilibrium.unwrap().positions;
    for i in 0..3 {
        let bottom = p[i][1].atan2(p[i][0]).to_degrees();
        let top = p[3 + i][1].atan2(p[3 + i][0]).to_degrees();
        let twist = (top - bottom).rem_euclid(120.0);
        assert!((twist - 30.0).abs() < 1e-6, "node {i}: twist {twist}°");
    }
    // The struts push (compressed), the cables pull (stretched).
    let x: Vec<f64> = p.iter().flatten().copied().collect();
    for (index, s) in run.network.springs().iter().enumerate() {
        let strain = s.strain_at(&x, 3);
        match index {
            0..=2 => assert!(strain < 0.0, "strut {index}: ε = {strain}"),
            _ => assert!(strain > 0.0, "cable {index}: ε = {strain}"),
        }
    }
}
