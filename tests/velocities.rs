//! Initial velocities (`velocity = [...]`, `velocities = "file"`, `--velocity`,
//! `--velocities`): closed-form free flight for every time integrator, held nodes that do
//! not move, bad input with its file and line, and a run with velocities that resumes
//! byte-identically after SIGINT.

mod common;

use common::case::{self, assert_mentions, Case};
use common::{fresh_dir, read_csv, s, springnet, summary, write_case};

const G: f64 = 9.81;

/// A projectile: node 2 has no spring; nodes 0 and 1 are held, node 0 given a velocity
/// in the file (ignored, with a warning).
fn projectile_case(name: &str, method: &str) -> std::path::PathBuf {
    let scenario = write_case(
        name,
        "0 0\n1 0\n5 5\n",
        "0 1 10\n",
        &format!(
            "fixed = [0, 1]\nvelocities = \"velocities.txt\"\n[integrator]\nmethod = \"{method}\"\n\
             tolerance = 1e-12\n[output]\nplots = false"
        ),
        "dt = 0.01\nend = 1.0",
    );
    let dir = scenario.parent().unwrap();
    std::fs::write(dir.join("velocities.txt"), "0.5 0.5\n0 0\n2 3\n").unwrap();
    scenario
}

/// Every method integrates the constant acceleration `−g` of a free node exactly as its
/// update rule says. With `t = n Δt`, from `x₀ = (5, 5)`, `v₀ = (2, 3)`:
/// * x(t) = x₀ + vₓ t for all;
/// * velocity Verlet and Newmark's average-acceleration rule (β = ¼, γ = ½) are exact for
///   a constant force: y = y₀ + v_y t − g t²/2 (Hairer, Lubich & Wanner, *Geometric
///   Numerical Integration*, §I.1.4; Newmark 1959, "A method of computation for structural
///   dynamics", eq. 12 with constant a);
/// * symplectic and implicit Euler move with the new velocity, `vₖ = v₀ − g k Δt`, so
///   y = y₀ + Δt Σₖ₌₁ⁿ vₖ = y₀ + v_y t − g t²/2 − g Δt t/2;
/// * forward Euler moves with the old one: y = y₀ + v_y t − g t²/2 + g Δt t/2;
/// * and every method has v_y = v₀ − g t at the frames.
#[test]
fn a_thrown_node_follows_each_methods_closed_form_and_held_nodes_stay() {
    let dt = 0.01;
    for (method, offset) in [
        ("verlet", 0.0),
        ("newmark", 0.0),
        ("symplectic-euler", -0.5),
        ("implicit-euler", -0.5),
        ("forward-euler", 0.5),
    ] {
        let scenario = projectile_case(&format!("velocities-projectile-{method}"), method);
        let out = fresh_dir(&format!("velocities-projectile-{method}-out"));
        let output = springnet(&["run", s(&scenario), "--out", s(&out)]);
        let stdout = common::ok(output);
        let (header, rows) = read_csv(&out.join("trajectory.csv"));
        assert_eq!(header[6], "y2");
        let (_, velocities) = read_csv(&out.join("velocity.csv"));
        assert_eq!(rows.len(), 101, "{method}");
        for (row, v) in rows.iter().zip(&velocities) {
            let t = row[0];
            let x = 5.0 + 2.0 * t;
            let y = 5.0 + 3.0 * t - 0.5 * G * t * t + offset * G * dt * t;
            assert!((row[5] - x).abs() < 1e-9, "{method}: x2({t}) = {}", row[5]);
            assert!(
                (row[6] - y).abs() < 1e-9,
                "{method}: y2({t}) = {} ≠ {y}",
                row[6]
            );
            assert!((v[6] - (3.0 - G * t)).abs() < 1e-9, "{method}: vy2({t})");
            assert_eq!(&row[1..5], &[0.0, 0.0, 1.0, 0.0], "{method}: held nodes");
            assert_eq!(&v[1..5], &[0.0; 4], "{method}: held nodes' velocities");
        }
        let warnings = summary(&out)["warnings"].to_string();
        assert!(
            warnings.contains("velocities.txt:1") && warnings.contains("held node(s) 0 are given"),
            "{method}: {warnings}"
        );
        assert!(stdout.contains("springnet"), "{stdout}");
    }
}

/// Two free nodes on one spring, no gravity, the same initial velocity: a rigid
/// translation, x(t) = x₀ + v t, the spring never stretches and the kinetic energy stays
/// ½ (2m) |v|². The held node 2 stays. `--velocity` gives the same files as the key.
#[test]
fn velocity_moves_every_free_node_and_the_flag_equals_the_key() {
    let base = "gravity = [0.0, 0.0]\nfixed = [2]\nmass = 0.5\n[integrator]\nmethod = \"verlet\"";
    let nodes = "0 0\n1 0\n3 3\n";
    let springs = "0 1 10\n";
    let time = "dt = 0.01\nend = 0.5";
    let keyed = write_case(
        "velocities-key",
        nodes,
        springs,
        &format!("velocity = [1.0, -2.0]\n{base}\n[output]\nplots = false"),
        time,
    );
    let flagged = write_case(
        "velocities-flag",
        nodes,
        springs,
        &format!("{base}\n[output]\nplots = false"),
        time,
    );
    let (a, b) = (
        fresh_dir("velocities-key-out"),
        fresh_dir("velocities-flag-out"),
    );
    common::ok(springnet(&["run", s(&keyed), "--out", s(&a)]));
    common::ok(springnet(&[
        "run",
        s(&flagged),
        "--velocity=1,-2",
        "--out",
        s(&b),
    ]));
    let (_, rows) = read_csv(&a.join("trajectory.csv"));
    for row in &rows {
        let t = row[0];
        for (node, x0) in [(0usize, 0.0), (1, 1.0)] {
            assert!((row[1 + 2 * node] - (x0 + t)).abs() < 1e-12, "x{node}({t})");
            assert!((row[2 + 2 * node] + 2.0 * t).abs() < 1e-12, "y{node}({t})");
        }
        assert_eq!(&row[5..7], &[3.0, 3.0], "the held node");
    }
    let (header, energies) = read_csv(&a.join("energy.csv"));
    let kinetic = header.iter().position(|h| h == "kinetic").unwrap();
    for row in &energies {
        assert!((row[kinetic] - 0.5 * 1.0 * 5.0).abs() < 1e-12, "{row:?}");
    }
    for file in ["trajectory.csv", "velocity.csv", "energy.csv"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}: --velocity and the key"
        );
    }
    let flags = std::fs::read_to_string(b.join("scenario.resolved.toml")).unwrap();
    assert!(flags.contains("velocity = [1.0, -2.0]"), "{flags}");
}

/// Loads a case with a velocities file `rows` (nodes `0 0`, `1 0`, `2 0`), expecting
/// failure; the message.
fn velocities_error(name: &str, rows: &str, extra: &str) -> String {
    Case::new(name, "0 0\n1 0\n2 0\n", "0 1 10\n1 2 10\n")
        .toml(&format!("velocities = \"velocities.txt\"\n{extra}"))
        .file("velocities.txt", rows)
        .load_error()
}

#[test]
fn a_velocities_file_with_too_many_rows_names_the_first_extra_line() {
    let m = velocities_error("velocities-long", "0 0\n# a comment\n0 0\n0 0\n1 1\n", "");
    assert_mentions(
        &m,
        &["velocities.txt:5", "row 4", "3 nodes", "one row per node"],
    );
}

#[test]
fn a_velocities_file_with_too_few_rows_says_how_many() {
    let m = velocities_error("velocities-short", "0 0\n0 0\n", "");
    assert_mentions(&m, &["velocities.txt", "2 rows for 3 nodes"]);
}

#[test]
fn a_velocities_file_with_wrong_columns_names_the_line() {
    let m = velocities_error("velocities-3d", "0 0 0\n0 0 0\n0 0 0\n", "");
    assert_mentions(&m, &["velocities.txt:1", "3 components", "2D", "`vx vy`"]);
    let m = velocities_error("velocities-mixed", "0 0\n0 0 1\n0 0\n", "");
    assert_mentions(
        &m,
        &["velocities.txt:2", "found 3 fields, but line 1 has 2"],
    );
    let m = velocities_error("velocities-one", "0\n", "");
    assert_mentions(
        &m,
        &[
            "velocities.txt:1",
            "`vx vy` (2D) or `vx vy vz` (3D), in m/s",
        ],
    );
}

#[test]
fn a_non_finite_velocity_names_its_line_and_column() {
    let m = velocities_error("velocities-nan", "0 0\n1 nan\n0 0\n", "");
    assert_mentions(&m, &["velocities.txt:2:3", "vy is `nan`", "finite"]);
    let m = velocities_error("velocities-inf", "0 0\n0 0\ninf 0\n", "");
    assert_mentions(&m, &["velocities.txt:3:1", "vx is `inf`"]);
}

#[test]
fn a_missing_velocities_file_and_both_keys_are_errors() {
    let path = write_case(
        "velocities-missing",
        "0 0\n1 0\n",
        "0 1 10\n",
        "velocities = \"nowhere.txt\"",
        "dt = 0.1\nend = 1",
    );
    assert_mentions(&case::load_error(&path), &["cannot read", "nowhere.txt"]);
    let m = velocities_error(
        "velocities-both",
        "0 0\n0 0\n0 0\n",
        "velocity = [1.0, 0.0]",
    );
    assert_mentions(&m, &["`velocities`", "either `velocity`", "not both"]);
}

#[test]
fn a_velocity_of_the_wrong_length_or_not_finite_names_the_key() {
    for (name, value, parts) in [
        (
            "velocities-len",
            "[1.0]",
            &["`velocity`", "1 components", "2D"][..],
        ),
        (
            "velocities-len3",
            "[1.0, 0.0, 0.0]",
            &["`velocity`", "3 components"][..],
        ),
        (
            "velocities-keynan",
            "[nan, 0.0]",
            &["`velocity`", "finite"][..],
        ),
    ] {
        let path = write_case(
            name,
            "0 0\n1 0\n",
            "0 1 10\n",
            &format!("velocity = {value}"),
            "dt = 0.1\nend = 1",
        );
        assert_mentions(&case::load_error(&path), parts);
    }
    // And from the command line, the flag is named.
    let path = write_case(
        "velocities-flag-len",
        "0 0\n1 0\n",
        "0 1 10\n",
        "",
        "dt = 0.1\nend = 1",
    );
    let out = fresh_dir("velocities-flag-len-out");
    let output = springnet(&["run", s(&path), "--velocity", "1", "--out", s(&out)]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_mentions(&stderr, &["command line: `--velocity 1`", "1 components"]);
}

/// A sheet given a velocity field by file, interrupted by SIGINT and resumed, ends in
/// files byte-identical with an uninterrupted run.
#[test]
fn a_run_with_initial_velocities_resumes_byte_identically_after_sigint() {
    let dir = fresh_dir("velocities-sheet");
    let d = s(&dir);
    common::ok(springnet(&[
        "generate", "sheet", "--nx", "24", "--ny", "24", "--shear", "--t-end", "6", "--out", d,
    ]));
    let nodes = std::fs::read_to_string(dir.join("nodes.txt")).unwrap();
    let rows = nodes
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .count();
    let field: String = (0..rows)
        .map(|n| {
            format!(
                "{} {}\n",
                0.2 * (n as f64).sin(),
                0.1 * (n as f64 * 0.3).cos()
            )
        })
        .collect();
    let velocities = dir.join("velocities.txt");
    std::fs::write(&velocities, field).unwrap();
    let scenario = dir.join("scenario.toml");
    let (whole, _) = common::resume::interrupt_resume_and_compare(
        "velocities-sheet",
        &[s(&scenario), "--no-plots", "--velocities", s(&velocities)],
        12,
        &["trajectory.csv", "velocity.csv", "energy.csv"],
    );
    // The velocities are not at rest: the first velocity row is the file's field.
    let (_, v) = read_csv(&whole.join("velocity.csv"));
    assert!(v[0][1..].iter().any(|&c| c != 0.0));
}

/// A weightless run's gravity energy is 0, printed `0.0`: its `0 · x` terms once summed
/// to `−0`, and `energy.csv` had `-0.0` in every row (newcomer trial 4).
#[test]
fn a_weightless_runs_gravity_energy_is_printed_without_a_minus_sign() {
    let scenario = write_case(
        "weightless-energy",
        "0 0\n1 0\n-3 -3\n",
        "0 1 10\n",
        "gravity = [0.0, 0.0]\nfixed = [0]\nvelocity = [-2.0, -0.5]\n[output]\nplots = false",
        "dt = 0.01\nend = 0.1",
    );
    let out = fresh_dir("weightless-energy-out");
    let run = springnet(&["run", s(&scenario), "--out", s(&out)]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let gravity = header
        .iter()
        .position(|c| c.starts_with("gravity"))
        .unwrap_or_else(|| panic!("a gravity column: {header:?}"));
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 11, "{text}");
    for row in rows {
        assert_eq!(row.split(',').nth(gravity), Some("0.0"), "{row}");
    }
}
