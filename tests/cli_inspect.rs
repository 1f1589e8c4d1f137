//! `springnet check`, `springnet info` and `springnet generate`: reading, analysing and
//! making input files without running them.

mod common;

use common::{homework_b_scenario, ok, run_ok, s, springnet, summary};
use serde_json::Value;
use std::path::Path;

#[test]
fn check_reads_a_scenario_without_running_it() {
    let output = springnet(&["check", &homework_b_scenario()]);
    assert!(output.status.success());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("valid (2D, 4 nodes, 4 springs, 4 free DOFs, 1 warning)"),
        "{stdout}"
    );
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let duplicate = springnet(&[
        "check",
        corpus
            .join("duplicate-spring/scenario.toml")
            .to_str()
            .unwrap(),
    ]);
    assert_eq!(duplicate.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&duplicate.stderr).contains("allow_duplicate_springs"));
    let lonely = springnet(&[
        "check",
        corpus
            .join("node-without-spring/scenario.toml")
            .to_str()
            .unwrap(),
    ]);
    assert!(lonely.status.success());
    assert!(String::from_utf8_lossy(&lonely.stderr).contains("warning: "));
}

#[test]
fn generate_refuses_an_end_time_that_run_would_refuse() {
    // (Hostile trial 12: `--t-end inf` wrote `end = inf`, which `check` then refused.)
    for t_end in ["inf", "nan", "-1", "1e400"] {
        let out = common::fresh_dir("generate-bad-end");
        let output =
            common::generate_small_sheet(&[&format!("--t-end={t_end}")], &out.join("sheet"));
        let text = String::from_utf8_lossy(&output.stderr).into_owned();
        assert_eq!(output.status.code(), Some(2), "{t_end}: {text}");
        assert!(
            text.contains("the end time must be a finite number"),
            "{text}"
        );
        assert!(!out.join("sheet").exists(), "{t_end}: nothing written");
    }
}

#[test]
fn generated_networks_are_ready_to_run() {
    // Springs: sheet 16 + 15 structural, 2·12 shear, 12 + 10 bending; cloth 9 + 8
    // structural, 2·6 shear; lattice 12 + 12 + 9 edges and 2·(8 + 6 + 6) face diagonals.
    for (shape, extra, nodes, springs, dim) in [
        (
            "sheet",
            &["--nx", "5", "--ny", "4", "--shear", "--bend"][..],
            20,
            77,
            2,
        ),
        ("cloth", &["--nx", "4", "--ny", "3"][..], 12, 29, 3),
        (
            "lattice",
            &["--nx", "3", "--ny", "3", "--nz", "2"][..],
            18,
            73,
            3,
        ),
    ] {
        let dir = common::fresh_dir(&format!("generate-{shape}"));
        let mut args = vec!["generate", shape];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", dir.to_str().unwrap(), "--t-end", "0.05"]);
        let output = springnet(&args);
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        // Newcomer trial 26: the sheet's row 0 was written `-0.0` (y = −0 · spacing).
        let nodes_txt = std::fs::read_to_string(dir.join("nodes.txt")).unwrap();
        assert!(
            nodes_txt
                .split_ascii_whitespace()
                .all(|v| v.parse::<f64>().unwrap().to_bits() != (-0.0f64).to_bits()),
            "{shape}: a coordinate written as −0 in\n{nodes_txt}"
        );
        let scenario = dir.join("scenario.toml");
        let (out, _) = run_ok(
            &format!("generate-{shape}-run"),
            &[scenario.to_str().unwrap()],
        );
        let s = summary(&out);
        assert_eq!(s["status"], "completed", "{shape}");
        assert_eq!(
            (s["nodes"].as_u64(), s["springs"].as_u64()),
            (Some(nodes), Some(springs)),
            "{shape}"
        );
        assert_eq!(s["dim"], dim);
        // A flat cloth has no stiffness out of its plane at rest: its one warning says so.
        let warnings = s["warnings"].as_array().unwrap();
        match shape {
            "cloth" => assert!(
                warnings.len() == 1
                    && warnings[0]
                        .as_str()
                        .unwrap()
                        .starts_with("10 free nodes have a direction with no stiffness at t = 0"),
                "{shape}: {s}"
            ),
            _ => assert!(warnings.is_empty(), "{shape}: {s}"),
        }
    }
    let bad = springnet(&[
        "generate", "sheet", "--nx", "1", "--ny", "5", "--out", "unused",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn info_on_network_b_reports_root_30_and_warns_about_node_1() {
    // Issue #4: "info on network (b) reports ω_max = √30 rad/s (m = 1, t = 0) and
    // Δt_crit = 2/√30 ≈ 0.365 s, and it warns about node 1".
    let output = springnet(&["info", &homework_b_scenario(), "--json"]);
    assert!(output.status.success());
    let info: Value = serde_json::from_slice(&output.stdout).unwrap();
    let omega_max = info["omega_max"].as_f64().unwrap();
    assert!((omega_max - 30f64.sqrt()).abs() < 1e-9, "{omega_max}");
    assert!((info["dt_crit"].as_f64().unwrap() - 2.0 / 30f64.sqrt()).abs() < 1e-9);
    // Network (b)'s mass-scaled stiffness is diagonal at rest, so the Gershgorin bound is
    // exact: Δt_safe = Δt_crit.
    assert!((info["dt_safe"].as_f64().unwrap() - 2.0 / 30f64.sqrt()).abs() < 1e-12);
    assert_eq!(info["frequencies_by"], "dense");
    let warnings = info["warnings"].as_array().unwrap();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0]
        .as_str()
        .unwrap()
        .starts_with("node 1 has no stiffness along (0.000, 1.000)"));
    let text = String::from_utf8(springnet(&["info", &homework_b_scenario()]).stdout).unwrap();
    assert!(text.contains("Δt_crit = 2/ω_max = 0.365148 s"), "{text}");
    assert!(text.contains("warning: node 1"), "{text}");
}

#[test]
fn info_warns_about_loose_and_disconnected_parts() {
    // Two chains: 0–1–2 with node 0 fixed, and 3–4 tied to nothing; node 5 alone.
    let path = common::write_case(
        "info-parts",
        "0 0\n0 -1\n0 -2\n3 0\n3 -1\n9 9\n",
        "0 1 10\n1 2 10\n3 4 10\n",
        "fixed = [0]",
        "dt = 0.1\nend = 1",
    );
    let output = springnet(&["info", path.to_str().unwrap(), "--json"]);
    assert!(output.status.success());
    let info: Value = serde_json::from_slice(&output.stdout).unwrap();
    let warnings: Vec<&str> = info["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("2 disconnected parts (of 3, 2 nodes)")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("tied to no fixed node (the one with node 3)")),
        "{warnings:?}"
    );
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("1 node(s) have no spring")),
        "{warnings:?}"
    );
}

/// Newcomer trial 4: `info` on a static scenario ended with "(now 0 s)", as if its time
/// step were 0; a static scenario has none, and `info` says so.
#[test]
fn info_on_a_static_scenario_says_it_has_no_time_step() {
    let scenario = common::example("tensegrity").join("scenario.toml");
    let text = ok(springnet(&["info", s(&scenario)]));
    assert!(
        text.contains("(the scenario is static: it has no time step)"),
        "{text}"
    );
    assert!(!text.contains("(now 0 s)"), "{text}");
    let dynamic = ok(springnet(&["info", &homework_b_scenario()]));
    assert!(dynamic.contains("(now 0.1 s)"), "{dynamic}");
}

/// `info`, `check` and `run` given a run's output folder instead of a scenario say what
/// it is and what to do with it (newcomer trial 5: "save the data to a file").
#[test]
fn a_runs_folder_given_as_the_scenario_is_named_with_what_to_do() {
    let (out, _) = run_ok("inspect-folder", &[&homework_b_scenario(), "--no-plots"]);
    for command in ["info", "check", "run"] {
        let output = springnet(&[command, s(&out)]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{command}: {stderr}");
        for part in [
            "it is the output folder of a run, not a file".to_string(),
            format!("springnet plot {}", out.display()),
            format!("springnet run --resume {}", out.display()),
            "scenario.resolved.toml".to_string(),
        ] {
            assert!(stderr.contains(&part), "{command}: {stderr}");
        }
    }
    let plain = out.parent().unwrap();
    let output = springnet(&["info", s(plain)]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("it is a folder, not a regular file: give a scenario file"),
        "{stderr}"
    );
}

/// `info` on the default generated sheet (no diagonal springs: a mechanism) gives ω_min as
/// 0, not as the round-off value its eigen-solver finds next to a note that it is 0, and
/// says that `--shear` adds the springs that resist shear (newcomer trial 5).
#[test]
fn info_on_a_sheet_without_shear_springs_says_omega_min_is_0_and_names_shear() {
    let dir = common::fresh_dir("inspect-sheet");
    let sheet = dir.join("sheet");
    generate_sheet(&sheet, &["--nx", "40", "--ny", "40"]);
    let stdout = ok(springnet(&["info", s(&sheet.join("scenario.toml"))]));
    let frequencies = stdout
        .lines()
        .find(|l| l.contains("natural frequencies at t = 0"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(frequencies.contains("ω_min = 0"), "{frequencies}");
    assert!(
        stdout.contains("the stiffness matrix is singular"),
        "{stdout}"
    );
    assert!(stdout.contains("only with `--shear`"), "{stdout}");
    let shear = dir.join("shear");
    generate_sheet(&shear, &["--nx", "40", "--ny", "40", "--shear"]);
    let stdout = ok(springnet(&["info", s(&shear.join("scenario.toml"))]));
    assert!(
        !stdout.contains("singular") && !stdout.contains("--shear"),
        "{stdout}"
    );
}

/// A uniform sheet's springs differ in length by round-off only: `info` says they are all
/// 0.1 m long, not "shortest 0.100000 m …, longest 0.100000 m"; network (b)'s differ.
#[test]
fn info_says_springs_of_one_length_to_12_digits_are_all_that_long() {
    let dir = common::fresh_dir("info-uniform-sheet");
    generate_sheet(&dir, &["--nx", "12", "--ny", "9"]);
    let scenario = dir.join("scenario.toml");
    let text = common::ok(springnet(&["info", scenario.to_str().unwrap()]));
    assert!(
        text.contains("\n  springs: all 0.1 m long (to 12 digits)\n"),
        "{text}"
    );
    let b = common::ok(springnet(&["info", &common::homework_b_scenario()]));
    assert!(
        b.contains("  springs: shortest 1.000000 m (spring 0, nodes 0–1), longest 1.414214 m"),
        "{b}"
    );
}

/// `springnet generate sheet FLAGS --out dir`, which must succeed.
fn generate_sheet(dir: &std::path::Path, flags: &[&str]) {
    let mut args = vec!["generate", "sheet"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["--out", s(dir)]);
    ok(springnet(&args));
}
