//! Regression tests for the defects of the hostile trial (/tmp/hostile/REPORT.md), one
//! test per defect, each named after the bug.

mod common;

use std::process::Output;

const NODES: &str = "0, 0\n1, 0\n2, 0\n1, 1\n";

/// Writes a case of `NODES` and `springs` with `extra` scenario TOML; returns its path.
fn case(name: &str, springs: &str, extra: &str) -> std::path::PathBuf {
    common::write_case(
        name,
        NODES,
        springs,
        &format!("fixed = [0, 2]\n{extra}\n[output]\nplots = false\n"),
        "dt = 0.1\nend = 1.0",
    )
}

/// Asserts `output` is an input error (exit 2, no panic) whose stderr has every one of
/// `needles`.
fn input_error(output: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "no `{needle}` in: {stderr}");
    }
}

#[test]
fn actuator_on_a_huge_or_tiny_rest_length_is_an_input_error_not_a_panic() {
    let actuator = "[[actuator]]\nsprings = [0]\namplitude = 0.5\nfrequency = 1.0\n\
                    phase = -1.5707963267948966\n";
    for (name, first) in [
        ("hostile-act-inf", "0, 1, 10, 1.5e308"),
        ("hostile-act-zero", "0, 1, 10, 5e-324"),
        // A normal rest length that passes the springs file's bounds, whose l₀ (1 − a)
        // does not.
        ("hostile-act-small", "0, 1, 1, 3e-308"),
    ] {
        let springs = format!("{first}\n1, 2, 20, 1\n0, 3, 5, 1.4\n2, 3, 5, 1.4\n");
        let path = case(name, &springs, actuator);
        let out = common::fresh_dir(&format!("{name}-out"));
        let run =
            common::springnet(&["run", common::s(&path), "--out", common::s(&out), "--quiet"]);
        let check = common::springnet(&["check", common::s(&path)]);
        for output in [&run, &check] {
            input_error(output, &[]);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(
                (stderr.contains("actuator[0]")
                    && stderr.contains("l₀(1±amplitude)")
                    && stderr.contains("range of rest lengths"))
                    || stderr.contains("springs.txt:1"),
                "{name}: {stderr}"
            );
        }
    }
}

/// Runs `springnet run` (into a fresh folder) and `springnet check` on `path`.
fn run_and_check(path: &std::path::Path, name: &str) -> [Output; 2] {
    let out = common::fresh_dir(&format!("{name}-out"));
    [
        common::springnet(&["run", common::s(path), "--out", common::s(&out), "--quiet"]),
        common::springnet(&["check", common::s(path)]),
    ]
}

#[test]
fn a_huge_rest_length_is_an_input_error_of_its_line_not_infinite_energies() {
    // E = ½ k l ε² with l = 1e308 overflows (ε ≈ −1): refused like a spring whose length
    // overflows, with the springs file's line and the number as written (not 309 digits).
    for (name, l) in [
        ("hostile-rest-huge", "1e308"),
        ("hostile-rest-tiny", "1e-160"),
    ] {
        let springs = format!("0, 1, 10, {l}\n1, 2, 20, 1\n0, 3, 5, 1.4\n2, 3, 5, 1.4\n");
        let path = case(name, &springs, "");
        for output in run_and_check(&path, name) {
            input_error(&output, &["springs.txt:1", "rest length", "rescale"]);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(stderr.contains(l), "{name}: {stderr}");
            assert!(!stderr.contains("00000000000"), "{name}: {stderr}");
        }
    }
}

#[test]
fn a_huge_initial_velocity_is_an_input_error_not_lost_nan_percent() {
    // ½ m v² overflows for v = 1e308: the key (or the velocities file's line) is named,
    // and no "NaN %" is ever printed.
    let springs = "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n";
    let path = case("hostile-vel-key", springs, "velocity = [1e308, 1e308]");
    for output in run_and_check(&path, "hostile-vel-key") {
        input_error(&output, &["`velocity`", "1e308", "square"]);
        let all = format!(
            "{}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(!all.contains("NaN"), "{all}");
    }
    let path = case(
        "hostile-vel-file",
        springs,
        "velocities = \"velocities.txt\"",
    );
    std::fs::write(
        path.with_file_name("velocities.txt"),
        "0 0\n1 2\n0 0\n3e200 0\n",
    )
    .unwrap();
    for output in run_and_check(&path, "hostile-vel-file") {
        input_error(&output, &["velocities.txt:4", "3e200"]);
    }
}

#[test]
fn an_actuator_faster_than_the_steps_is_warned_about_with_the_dt_that_resolves_it() {
    // f = 1e300 Hz with dt = 0.1 s: l(t) is sampled at aliased points. The warning names
    // the key and a dt of 20 steps per period, 1/(20 f) = 5e-302 s.
    let springs = "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n";
    let actuator = "[[actuator]]\nsprings = [2]\namplitude = 0.1\nfrequency = 1e300\n";
    let path = case("hostile-act-alias", springs, actuator);
    for output in run_and_check(&path, "hostile-act-alias") {
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.success(), "{stderr}");
        for needle in [
            "warning:",
            "`actuator[0].frequency`",
            "aliased",
            "5.000e-302 s",
        ] {
            assert!(stderr.contains(needle), "no `{needle}` in: {stderr}");
        }
    }
    // 4 steps per period: no warning.
    let slow = actuator.replace("1e300", "2.5");
    let path = case("hostile-act-slow", springs, &slow);
    let [run, check] = run_and_check(&path, "hostile-act-slow");
    for output in [run, check] {
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(!stderr.contains("aliased"), "{stderr}");
    }
}

#[test]
fn a_static_solve_whose_springs_break_names_the_part_they_tore_off() {
    // 1 kg on a spring (k = 100 N, l = 1 m) under gravity: at the equilibrium
    // ε = m g / k = 0.098 > break_strain = 0.05, so the spring breaks and node 1 hangs by
    // nothing: there is no equilibrium, because the spring broke (not "raise
    // max_iterations").
    let path = common::write_case(
        "hostile-static-break",
        "0, 0\n0, -1\n",
        "0, 1, 100\n",
        "fixed = [0]\nmass = 1.0\nbreak_strain = 0.05\n[output]\nplots = false\n\
         [integrator]\nmethod = \"static\"",
        "dt = 0.1\nend = 1.0",
    );
    let out = common::fresh_dir("hostile-static-break-out");
    let output = common::springnet(&["run", common::s(&path), "--out", common::s(&out)]);
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(!output.status.success(), "{all}");
    assert!(!all.contains("panicked"), "{all}");
    for needle in [
        "1 spring broke past break_strain = 0.05",
        "tore 1 node (1) off",
    ] {
        assert!(all.contains(needle), "no `{needle}` in: {all}");
    }
    assert!(!all.contains("raise max_iterations"), "{all}");
}

#[test]
fn initial_velocities_under_the_static_method_are_warned_about_not_ignored_silently() {
    let springs = "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n";
    let path = case(
        "hostile-static-vel",
        springs,
        "velocity = [1.0, 0.0]\n[integrator]\nmethod = \"static\"",
    );
    for output in run_and_check(&path, "hostile-static-vel") {
        let stderr = String::from_utf8_lossy(&output.stderr);
        for needle in ["warning:", "`velocity`", "ignored: the static method"] {
            assert!(stderr.contains(needle), "no `{needle}` in: {stderr}");
        }
    }
    // The flag is named as the flag.
    let plain = case("hostile-static-vel-flag", springs, "");
    let out = common::fresh_dir("hostile-static-vel-flag-out");
    let output = common::springnet(&[
        "run",
        common::s(&plain),
        "--method",
        "static",
        "--velocity",
        "1,0",
        "--out",
        common::s(&out),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("`--velocity"), "{stderr}");
}

#[test]
fn messages_name_the_index_the_key_and_the_number_as_a_reader_would() {
    let springs = "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n";
    // A spring listed twice in one actuator.
    let path = case(
        "hostile-msg-twice",
        springs,
        "[[actuator]]\nsprings = [0, 0]\namplitude = 0.1\nfrequency = 1.0\n",
    );
    for output in run_and_check(&path, "hostile-msg-twice") {
        input_error(
            &output,
            &["spring 0 is listed twice in actuator[0].springs"],
        );
    }
    // Negative indices: what an index is, not serde's "expected usize".
    for (name, extra, needle) in [
        (
            "hostile-msg-spring-index",
            "[[actuator]]\nsprings = [-1]\namplitude = 0.1\nfrequency = 1.0\n",
            "give a spring index ≥ 0",
        ),
        (
            "hostile-msg-load-index",
            "[[load]]\nnodes = [-2]\nforce = [1.0, 0.0]\n",
            "give a node index ≥ 0",
        ),
        (
            "hostile-msg-motion-index",
            "[[motion]]\nnodes = [1.5]\n",
            "give a node index ≥ 0",
        ),
    ] {
        let path = case(name, springs, extra);
        for output in run_and_check(&path, name) {
            input_error(&output, &[needle, "scenario.toml:"]);
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert!(!stderr.contains("usize"), "{stderr}");
        }
    }
    // A missing velocities file: its key is named.
    let path = case(
        "hostile-msg-velocities",
        springs,
        "velocities = \"nope.txt\"",
    );
    for output in run_and_check(&path, "hostile-msg-velocities") {
        input_error(&output, &["`velocities`", "nope.txt"]);
    }
    // info: a huge length in scientific notation, not 151 digits.
    let path = case(
        "hostile-msg-info",
        "0, 1, 10, 1e150\n1, 2, 20, 1\n0, 3, 5, 1.4\n2, 3, 5, 1.4\n",
        "",
    );
    let info = common::ok(common::springnet(&["info", common::s(&path)]));
    assert!(info.contains("longest 1.000000e150 m (spring 0"), "{info}");
    assert!(!info.contains("0000000000"), "{info}");
}

#[test]
fn bad_output_node_indices_are_errors_of_their_key_with_line_and_column() {
    // `[output] nodes` and `plot_nodes` are node lists like `[[load]] nodes`: a negative,
    // fractional or quoted entry is refused with what a node index is, at its line and
    // column, not serde's "expected usize".
    for key in ["nodes", "plot_nodes"] {
        for (bad, shown) in [("-1", "-1"), ("2.5", "2.5"), ("\"a\"", "\"a\"")] {
            let name = format!("hostile-output-{key}-{}", shown.len());
            let path = common::write_case(
                &name,
                NODES,
                "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n",
                &format!("fixed = [0, 2]\n[output]\nplots = false\n{key} = [1, {bad}]"),
                "dt = 0.1\nend = 1.0",
            );
            for output in run_and_check(&path, &name) {
                input_error(
                    &output,
                    &[
                        "scenario.toml:6:",
                        &format!("{shown} is not a node index"),
                        "give a node index ≥ 0 (a whole number, 0-based, in nodes-file order)",
                    ],
                );
                let stderr = String::from_utf8_lossy(&output.stderr);
                assert!(!stderr.contains("usize"), "{key} = [1, {bad}]: {stderr}");
            }
        }
        // A good list is still read, and an index past the last node is still named.
        let path = common::write_case(
            &format!("hostile-output-{key}-range"),
            NODES,
            "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n",
            &format!("fixed = [0, 2]\n[output]\nplots = false\n{key} = [1, 9]"),
            "dt = 0.1\nend = 1.0",
        );
        for output in run_and_check(&path, &format!("hostile-output-{key}-range")) {
            input_error(
                &output,
                &[&format!("output.{key}"), "node 9 does not exist"],
            );
        }
    }
}
