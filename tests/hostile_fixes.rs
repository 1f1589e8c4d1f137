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
                    && stderr.contains("float range"))
                    || stderr.contains("springs.txt:1"),
                "{name}: {stderr}"
            );
        }
    }
}
