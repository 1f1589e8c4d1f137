//! Every malformed input is an error that names the file, the line (or the key) and
//! what is wrong; none panics and none is skipped.

mod common;

use springnet::io::{load_network, scenario::Scenario, InputError};
use std::process::Command;

const NODES_A: &str = "0, 0\n1, 0\n2, 0\n";
const SPRINGS_A: &str = "0, 1, 10\n1, 2, 20\n";
const TIME: &str = "dt = 0.1\nend = 1.0";

/// Loads the scenario and its network, expecting failure; returns the message.
fn error_of(name: &str, nodes: &str, springs: &str, extra: &str, time: &str) -> String {
    let path = common::write_case(name, nodes, springs, extra, time);
    let result: Result<_, InputError> = Scenario::from_file(&path).and_then(|s| load_network(&s));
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

#[test]
fn wrong_column_count_in_nodes() {
    let m = error_of("cols-nodes", "0, 0\n1\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2", "found 1 field, but line 1 has 2"]);
    let m = error_of("cols-nodes-first", "0\n1, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(
        &m,
        &[
            "nodes.txt:1",
            "found 1 field;",
            "`x y` (2D) or `x y z` (3D)",
        ],
    );
    let m = error_of("cols-nodes-four", "0, 0, 0, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:1", "found 4 fields"]);
}

#[test]
fn wrong_column_count_in_springs() {
    let m = error_of("cols-springs", NODES_A, "0, 1, 10\n1, 2\n", "", TIME);
    assert_mentions(&m, &["springs.txt:2", "found 2 fields", "`i j k`"]);
}

#[test]
fn a_node_index_that_is_not_a_number_asks_for_a_whole_number() {
    // Newcomer trial 4: the hint was the coordinates' "a decimal such as 1.5 or -2e-3",
    // neither of which is a node index.
    let m = error_of("index-text", NODES_A, "0, one, 10\n", "", TIME);
    assert_mentions(
        &m,
        &[
            "springs.txt:1:4",
            "`one` is not a number",
            "a whole number ≥ 0",
        ],
    );
    assert!(!m.contains("1.5 or -2e-3"), "{m}");
}

#[test]
fn field_that_is_not_a_number() {
    let m = error_of("nan-text", "0, 0\n1, abc\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2:4", "`abc` is not a number"]);
}

#[test]
fn nan_and_infinity_are_rejected() {
    for (i, bad) in ["nan", "NaN", "inf", "-inf", "infinity"].iter().enumerate() {
        let m = error_of(
            &format!("nonfinite-{i}"),
            &format!("0, 0\n1, {bad}\n2, 0\n"),
            SPRINGS_A,
            "",
            TIME,
        );
        assert_mentions(&m, &["nodes.txt:2:4", "finite"]);
    }
    let m = error_of("nonfinite-k", NODES_A, "0, 1, nan\n1, 2, 20\n", "", TIME);
    assert_mentions(&m, &["springs.txt:1:7", "stiffness k is `nan`"]);
}

#[test]
fn overflowing_number_is_rejected() {
    let m = error_of("overflow", "0, 0\n1, 1e400\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2:4", "too large"]);
}

#[test]
fn mixed_two_and_three_column_nodes() {
    let m = error_of("mixed-dim", "0, 0\n1, 0, 0\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2", "found 3 fields, but line 1 has 2"]);
}

#[test]
fn node_index_out_of_range() {
    let m = error_of("index-range", NODES_A, "0, 1, 10\n1, 3, 20\n", "", TIME);
    assert_mentions(
        &m,
        &[
            "springs.txt:2",
            "names node 3",
            "there are 3 nodes",
            "0 to 2",
        ],
    );
}

#[test]
fn node_index_that_is_not_whole_or_is_negative() {
    let m = error_of("index-fraction", NODES_A, "0, 1.5, 10\n", "", TIME);
    assert_mentions(&m, &["springs.txt:1:4", "`1.5` is not a whole number"]);
    let m = error_of("index-negative", NODES_A, "-1, 1, 10\n", "", TIME);
    assert_mentions(&m, &["springs.txt:1:1", "negative"]);
}

#[test]
fn integral_float_index_is_accepted() {
    let path = common::write_case(
        "index-float",
        NODES_A,
        "0.0, 1.0, 10\n1, 2e0, 20\n",
        "fixed = [0, 2]",
        TIME,
    );
    let network = load_network(&Scenario::from_file(&path).unwrap()).unwrap();
    assert_eq!((network.springs()[0].j, network.springs()[1].j), (1, 2));
}

#[test]
fn spring_joining_a_node_to_itself() {
    let m = error_of("self-spring", NODES_A, "0, 1, 10\n1, 1, 20\n", "", TIME);
    assert_mentions(&m, &["springs.txt:2", "joins node 1 to itself"]);
}

#[test]
fn zero_length_spring() {
    let m = error_of(
        "zero-length",
        "0, 0\n1, 0\n1, 0\n",
        "0, 1, 10\n1, 2, 20\n",
        "",
        TIME,
    );
    assert_mentions(
        &m,
        &[
            "springs.txt:2",
            "same position",
            "rest length would be zero",
        ],
    );
}

#[test]
fn non_positive_stiffness() {
    let m = error_of("k-zero", NODES_A, "0, 1, 0\n", "", TIME);
    assert_mentions(&m, &["springs.txt:1", "stiffness 0", "> 0"]);
    let m = error_of("k-negative", NODES_A, "0, 1, 10\n1, 2, -20\n", "", TIME);
    assert_mentions(&m, &["springs.txt:2", "stiffness -20"]);
}

#[test]
fn non_positive_mass() {
    let m = error_of("mass-zero", NODES_A, SPRINGS_A, "mass = 0.0", TIME);
    assert_mentions(&m, &["scenario.toml", "`mass`", "> 0"]);
    let m = error_of("mass-negative", NODES_A, SPRINGS_A, "mass = -1.0", TIME);
    assert_mentions(&m, &["`mass`", "mass = -1"]);
    let path = common::write_case(
        "masses-file",
        NODES_A,
        SPRINGS_A,
        "masses = \"masses.txt\"",
        TIME,
    );
    std::fs::write(
        path.with_file_name("masses.txt"),
        "1.0\n# comment\n-2.0\n1.0\n",
    )
    .unwrap();
    let m = load_network(&Scenario::from_file(&path).unwrap())
        .unwrap_err()
        .to_string();
    assert_mentions(&m, &["masses.txt:3", "node 1 has mass -2"]);
}

#[test]
fn masses_file_with_the_wrong_count() {
    let path = common::write_case(
        "masses-count",
        NODES_A,
        SPRINGS_A,
        "masses = \"masses.txt\"",
        TIME,
    );
    std::fs::write(path.with_file_name("masses.txt"), "1.0\n2.0\n").unwrap();
    let m = load_network(&Scenario::from_file(&path).unwrap())
        .unwrap_err()
        .to_string();
    assert_mentions(&m, &["masses.txt", "2 masses given for 3 nodes"]);
}

#[test]
fn mass_and_masses_together() {
    let path = common::write_case(
        "mass-both",
        NODES_A,
        SPRINGS_A,
        "mass = 1.0\nmasses = \"m.txt\"",
        TIME,
    );
    let m = Scenario::from_file(&path).unwrap_err().to_string();
    assert_mentions(&m, &["`masses`", "not both"]);
}

#[test]
fn fixed_index_out_of_range() {
    let m = error_of("fixed-range", NODES_A, SPRINGS_A, "fixed = [0, 3]", TIME);
    // The key's line: `fixed` is the scenario's third line (common::write_case).
    assert_mentions(
        &m,
        &["scenario.toml:3: `fixed`", "fixed node 3 does not exist"],
    );
}

#[test]
fn a_settings_error_names_the_line_of_its_key_in_tables_arrays_and_dotted_keys() {
    // `springnet check`, whose settings and data errors both come through.
    let extra = "mass = 1.0\n\n[output]\nevery = 1\n\n[[actuator]]\nsprings = [0]\n\
                 amplitude = 0.2\nfrequency = 1.0\n\n[[actuator]]  # the second\n\
                 springs = [0]\n  amplitude = 0.5\nfrequency = 1.0\n";
    let path = common::write_case("key-lines", NODES_A, SPRINGS_A, extra, TIME);
    let output = common::springnet(&["check", common::s(&path)]);
    assert_eq!(output.status.code(), Some(2));
    let text = String::from_utf8_lossy(&output.stderr).into_owned();
    // Line 14 of the file: the second [[actuator]] table's springs key (spring 0 is
    // driven twice), said once though both the data and the settings check it.
    let expected = format!("{}:14: `actuator[1].springs`", path.display());
    assert_eq!(text.matches(&expected).count(), 1, "{text}");
    // A dotted key at the top; a key in an inline table is found at its table's line.
    let own_file = |name: &str, settings: &str| {
        let dir = common::fresh_dir(name);
        std::fs::write(dir.join("nodes.txt"), NODES_A).unwrap();
        std::fs::write(dir.join("springs.txt"), SPRINGS_A).unwrap();
        let path = dir.join("scenario.toml");
        let head = "nodes = \"nodes.txt\"\nsprings = \"springs.txt\"\n# a comment\n";
        std::fs::write(&path, format!("{head}{settings}\n")).unwrap();
        path
    };
    for (name, settings) in [
        ("key-lines-dotted", "time.end = 1.0\ntime.dt = -1.0"),
        ("key-lines-inline", "\ntime = { end = 1.0, dt = -1.0 }"),
    ] {
        let path = own_file(name, settings);
        let output = common::springnet(&["check", common::s(&path)]);
        let text = String::from_utf8_lossy(&output.stderr).into_owned();
        let expected = format!("{}:5: `time.dt`: dt = -1", path.display());
        assert!(text.contains(&expected), "{name}: {text}");
    }
    // A setting both checks fault is said once, as the setting's error (hostile trial
    // 11: `mass = -1` as a node's mass and as the setting; an obstacle of an unknown kind
    // as a node inside it, then as its kind).
    for (name, extra, said) in [
        ("check-once-mass", "mass = -1", "`mass`: mass = -1"),
        (
            "check-once-kind",
            "[[obstacle]]\nkind = \"cube\"",
            "`obstacle[0].kind`: unknown obstacle kind `cube`",
        ),
    ] {
        let case = common::write_case(name, NODES_A, SPRINGS_A, extra, TIME);
        let output = common::springnet(&["check", common::s(&case)]);
        assert_eq!(output.status.code(), Some(2));
        let text = String::from_utf8_lossy(&output.stderr).into_owned();
        assert_eq!(text.lines().count(), 1, "{name}: {text}");
        assert!(text.contains(said), "{name}: {text}");
    }
    // An obstacle of unknown kind beside another fault: both real errors, no "starts
    // inside" (hostile trial 12: the kind was read as a unit sphere).
    let case = common::write_case(
        "check-kind-and-dt",
        NODES_A,
        SPRINGS_A,
        "[[obstacle]]\nkind = \"blob\"",
        "dt = -0.1\nend = 1.0",
    );
    let output = common::springnet(&["check", common::s(&case)]);
    let text = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(
        text.contains("`obstacle[0].kind`: unknown obstacle kind `blob`")
            && text.contains("`time.dt`: dt = -0.1")
            && !text.contains("starts inside"),
        "{text}"
    );
    // A flag's error names the flag, with no line.
    let output = common::springnet(&["run", common::s(&path), "--dt", "-1", "--no-plots"]);
    let text = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(text.contains("command line: `--dt -1`"), "{text}");
    // As short as typed: not 21 digits for 1e20.
    let output = common::springnet(&["run", common::s(&path), "--t-end", "1e20"]);
    let text = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(text.contains("command line: `--t-end 1e20`"), "{text}");
}

#[test]
fn gravity_of_the_wrong_dimension() {
    let m = error_of(
        "gravity-dim",
        NODES_A,
        SPRINGS_A,
        "gravity = [0.0, 0.0, -9.81]",
        TIME,
    );
    assert_mentions(&m, &["`gravity`", "2 finite numbers"]);
}

#[test]
fn empty_files() {
    let m = error_of("empty-nodes", "", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt", "no nodes"]);
    let m = error_of(
        "comments-only-nodes",
        "# nothing\n\n   \n",
        SPRINGS_A,
        "",
        TIME,
    );
    assert_mentions(&m, &["nodes.txt", "no nodes"]);
    let m = error_of("empty-springs", NODES_A, "\n", "", TIME);
    assert_mentions(&m, &["springs.txt", "no springs"]);
}

#[test]
fn missing_files() {
    let path = common::write_case("missing", NODES_A, SPRINGS_A, "", TIME);
    std::fs::remove_file(path.with_file_name("springs.txt")).unwrap();
    let m = load_network(&Scenario::from_file(&path).unwrap())
        .unwrap_err()
        .to_string();
    // The key that names the file too (newcomer trial 27: "cannot read `bad/node.txt`"
    // named neither the key nor its line).
    assert_mentions(&m, &["cannot read", "springs.txt", "`springs`"]);
    std::fs::remove_file(path.with_file_name("nodes.txt")).unwrap();
    let m = load_network(&Scenario::from_file(&path).unwrap())
        .unwrap_err()
        .to_string();
    assert_mentions(&m, &["cannot read", "nodes.txt", "`nodes`"]);
    let m = Scenario::from_file(&path.with_file_name("absent.toml"))
        .unwrap_err()
        .to_string();
    assert_mentions(&m, &["cannot read", "absent.toml"]);
}

#[test]
fn non_positive_time_step() {
    for (i, dt) in ["0.0", "-0.1", "nan"].iter().enumerate() {
        let m = error_of(
            &format!("dt-{i}"),
            NODES_A,
            SPRINGS_A,
            "",
            &format!("dt = {dt}\nend = 1.0"),
        );
        assert_mentions(&m, &["scenario.toml", "`time.dt`", "> 0"]);
    }
    let m = error_of(
        "end-negative",
        NODES_A,
        SPRINGS_A,
        "",
        "dt = 0.1\nend = -1.0",
    );
    assert_mentions(&m, &["`time.end`"]);
}

#[test]
fn unknown_scenario_keys() {
    let m = error_of(
        "unknown-top",
        NODES_A,
        SPRINGS_A,
        "gravitty = [0.0, -9.81]",
        TIME,
    );
    assert_mentions(
        &m,
        &["scenario.toml:3:1", "unknown field `gravitty`", "gravity"],
    );
    let m = error_of(
        "unknown-nested",
        NODES_A,
        SPRINGS_A,
        "",
        "dt = 0.1\nend = 1.0\nsteps = 5",
    );
    assert_mentions(&m, &["scenario.toml:7:1", "unknown field `steps`"]);
    let m = error_of(
        "unknown-method",
        NODES_A,
        SPRINGS_A,
        "[integrator]\nmethod = \"rk4\"",
        TIME,
    );
    assert_mentions(
        &m,
        &["scenario.toml", "unknown variant `rk4`", "implicit-euler"],
    );
}

#[test]
fn missing_required_scenario_keys() {
    let dir = common::fresh_dir("missing-key");
    let path = dir.join("scenario.toml");
    std::fs::write(
        &path,
        "nodes = \"nodes.txt\"\n[time]\ndt = 0.1\nend = 1.0\n",
    )
    .unwrap();
    let m = Scenario::from_file(&path).unwrap_err().to_string();
    assert_mentions(&m, &["scenario.toml", "missing field `springs`"]);
}

#[test]
fn empty_field_between_commas() {
    let m = error_of("empty-field", "0, 0\n1,, 0\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2", "empty field at column 3"]);
}

#[test]
fn invalid_utf8() {
    let path = common::write_case("utf8", NODES_A, SPRINGS_A, "", TIME);
    std::fs::write(path.with_file_name("nodes.txt"), b"0, 0\n1, 0\xff\n2, 0\n").unwrap();
    let m = load_network(&Scenario::from_file(&path).unwrap())
        .unwrap_err()
        .to_string();
    assert_mentions(&m, &["nodes.txt:2:5", "not valid UTF-8"]);
}

/// The binary reports the same errors, exits non-zero and does not panic.
#[test]
fn cli_reports_bad_input_without_panicking() {
    let path = common::write_case(
        "cli-bad",
        NODES_A,
        "0, 1, 10\n1, 7, 20\n",
        "fixed = [0, 2]",
        TIME,
    );
    let out = common::fresh_dir("cli-bad-out");
    let output = Command::new(env!("CARGO_BIN_EXE_springnet"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_mentions(&stderr, &["error:", "springs.txt:2", "node 7"]);
    assert!(!stderr.contains("panicked"));

    let output = Command::new(env!("CARGO_BIN_EXE_springnet"))
        .args(["run", path.to_str().unwrap(), "--dt", "-1"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_mentions(&stderr, &["`--dt -1`", "> 0"]);
}

#[test]
fn stray_notebook_line_gets_a_hint() {
    let m = error_of(
        "writefile",
        "%%writefile nodes.txt\n0, 0\n1, 0\n2, 0\n",
        SPRINGS_A,
        "",
        TIME,
    );
    assert_mentions(
        &m,
        &["nodes.txt:1", "looks like text, not data", "%%writefile"],
    );
}

/// Newcomer trial 27: `1; 0` and `1.0.0, 0` were called lines of text (a header?).
#[test]
fn a_mistyped_number_is_not_called_text() {
    let m = error_of("semicolon", "0, 0\n1; 0\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2", "`;` does not separate the numbers"]);
    assert!(!m.contains("looks like text"), "{m}");
    let m = error_of("two-points", "0, 0\n1.0.0, 0\n2, 0\n", SPRINGS_A, "", TIME);
    assert_mentions(&m, &["nodes.txt:2", "`1.0.0` is not a number"]);
    assert!(!m.contains("looks like text"), "{m}");
}

#[test]
fn tolerant_formatting_is_accepted() {
    // BOM, CRLF, tabs, comments, blank lines, mixed separators and a trailing comma.
    let nodes = "\u{feff}# x, y\r\n0\t0\r\n\r\n1 ,0,\r\n  2,   0   # right end\r\n";
    let path = common::write_case(
        "tolerant",
        nodes,
        "0 1 10\n1,2,20,\n",
        "fixed = [0, 2]",
        TIME,
    );
    let network = load_network(&Scenario::from_file(&path).unwrap()).unwrap();
    assert_eq!(network.initial_positions(), &[0.0, 0.0, 1.0, 0.0, 2.0, 0.0]);
    assert_eq!(network.springs().len(), 2);
}

#[test]
fn scenario_with_bom_crlf_and_integer_values_is_accepted() {
    let dir = common::fresh_dir("scenario-tolerant");
    std::fs::write(dir.join("nodes.txt"), NODES_A).unwrap();
    std::fs::write(dir.join("springs.txt"), SPRINGS_A).unwrap();
    let path = dir.join("scenario.toml");
    std::fs::write(
        &path,
        "\u{feff}nodes = \"nodes.txt\"\r\nsprings = \"springs.txt\"\r\nfixed = [0, 2]\r\n\
         mass = 2\r\ngravity = [0, -10]\r\n[time]\r\ndt = 1\r\nend = 100\r\n",
    )
    .unwrap();
    let scenario = Scenario::from_file(&path).unwrap();
    assert_eq!((scenario.dt(), scenario.t_end()), (1.0, 100.0));
    assert_eq!(scenario.gravity, Some(vec![0.0, -10.0]));
    assert_eq!(scenario.name, "scenario-tolerant");
    load_network(&scenario).unwrap();
}

#[test]
fn bad_integrator_parameters() {
    for (i, (setting, key, hint)) in [
        (
            "method = \"newmark\"\nbeta = 0.0",
            "`integrator.beta`",
            "verlet",
        ),
        ("beta = -0.25", "`integrator.beta`", "> 0"),
        ("gamma = -0.5", "`integrator.gamma`", "≥ 0"),
        ("damping = -1.0", "`integrator.damping`", "≥ 0 (1/s"),
        ("damping = nan", "`integrator.damping`", "finite"),
    ]
    .iter()
    .enumerate()
    {
        let m = error_of(
            &format!("integrator-{i}"),
            NODES_A,
            SPRINGS_A,
            &format!("[integrator]\n{setting}"),
            TIME,
        );
        assert_mentions(&m, &["scenario.toml", key, hint]);
    }
}

#[test]
fn time_table_is_required_except_for_static() {
    let dir = common::fresh_dir("no-time-table");
    std::fs::write(dir.join("nodes.txt"), NODES_A).unwrap();
    std::fs::write(dir.join("springs.txt"), SPRINGS_A).unwrap();
    let path = dir.join("scenario.toml");
    let head = "nodes = \"nodes.txt\"\nsprings = \"springs.txt\"\nfixed = [0, 2]\n";
    std::fs::write(&path, format!("{head}[integrator]\nmethod = \"newmark\"\n")).unwrap();
    let m = Scenario::from_file(&path).unwrap_err().to_string();
    assert_mentions(&m, &["scenario.toml", "[time]", "`newmark`", "dt"]);
    std::fs::write(&path, format!("{head}[integrator]\nmethod = \"static\"\n")).unwrap();
    let scenario = Scenario::from_file(&path).unwrap();
    assert_eq!(scenario.method(), springnet::Method::Static);
}
