//! One list of warnings about a network, reported the same by `springnet check`,
//! `springnet info` (text and `--json`) and `springnet run` (console and `summary.json`),
//! each warning once (issue 12 part 6, issue 13's typed warnings).

mod common;

use common::{homework_b_scenario, ok, run_ok, s, springnet, summary, write_case};
use serde_json::Value;
use std::path::Path;

/// The lines of `text` that start with `prefix`, without it.
fn prefixed(text: &str, prefix: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.strip_prefix(prefix))
        .map(str::to_owned)
        .collect()
}

fn strings(list: &Value) -> Vec<String> {
    list.as_array()
        .expect("a list of warnings")
        .iter()
        .map(|w| w.as_str().expect("a warning as text").to_owned())
        .collect()
}

/// The warnings of `scenario` as each of the five places reports them, checked equal
/// (same warnings, same order) and free of repeats; the one list.
fn warnings_everywhere(scenario: &str, name: &str) -> Vec<String> {
    let check = springnet(&["check", scenario]);
    let check_stdout = ok(check.clone());
    let from_check = prefixed(&String::from_utf8_lossy(&check.stderr), "warning: ");
    assert!(
        check_stdout.contains(&format!(
            "{})",
            springnet::plural::count(from_check.len(), "warning")
        )),
        "{check_stdout}"
    );
    let from_info = prefixed(&ok(springnet(&["info", scenario])), "  warning: ");
    let json: Value = serde_json::from_str(&ok(springnet(&["info", scenario, "--json"]))).unwrap();
    let from_json = strings(&json["warnings"]);
    let (out, run) = run_ok(
        &format!("warnings-{name}-run"),
        &[scenario, "--no-plots", "--t-end", "0.2"],
    );
    let from_console = prefixed(&String::from_utf8_lossy(&run.stderr), "warning: ");
    let from_summary = strings(&summary(&out)["warnings"]);
    for (place, list) in [
        ("info", &from_info),
        ("info --json", &from_json),
        ("run's console", &from_console),
        ("summary.json", &from_summary),
    ] {
        assert_eq!(list, &from_check, "{name}: {place} differs from check");
    }
    let mut unique = from_check.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), from_check.len(), "{name}: {from_check:#?}");
    from_check
}

#[test]
fn network_b_node_1_is_warned_about_by_check_info_and_run() {
    // Node 1 of network (b) sits between two collinear horizontal springs: no spring
    // resists its vertical motion at t = 0. `check` used to say "0 warnings".
    let warnings = warnings_everywhere(&homework_b_scenario(), "homework-b");
    assert_eq!(warnings.len(), 1, "{warnings:#?}");
    assert!(
        warnings[0].starts_with("node 1 has no stiffness along (0.000, 1.000) at t = 0"),
        "{}",
        warnings[0]
    );
    let text = ok(springnet(&["check", &homework_b_scenario()]));
    assert!(
        text.contains("valid (2D, 4 nodes, 4 springs, 4 free DOFs, 1 warning)"),
        "{text}"
    );
}

#[test]
fn a_node_with_no_spring_is_warned_about_once_with_its_line() {
    // A triangle held at node 0, and node 3 (line 4) that no spring touches.
    let scenario = write_case(
        "warnings-springless",
        "0 0\n1 0\n0.5 0.8\n5 5\n",
        "0 1 10\n1 2 10\n2 0 10\n",
        "fixed = [0]",
        "dt = 0.1\nend = 1",
    );
    let warnings = warnings_everywhere(s(&scenario), "springless");
    let springless: Vec<&String> = warnings
        .iter()
        .filter(|w| w.contains("have no spring"))
        .collect();
    assert_eq!(springless.len(), 1, "{warnings:#?}");
    let nodes_file = Path::new(s(&scenario)).with_file_name("nodes.txt");
    assert_eq!(
        springless[0],
        &format!(
            "{}:4: 1 node(s) have no spring: 3 (line 4); they fall freely under gravity",
            nodes_file.display()
        )
    );
    assert_eq!(warnings.len(), 1, "{warnings:#?}");
}

#[test]
fn disconnected_and_loose_parts_are_warned_about_everywhere() {
    // Two triangles (stiff in every direction): 0–1–2 held at node 0, 3–4–5 tied to no
    // fixed node.
    let scenario = write_case(
        "warnings-parts",
        "0 0\n1 0\n0.5 0.8\n3 0\n4 0\n3.5 0.8\n",
        "0 1 10\n1 2 10\n2 0 10\n3 4 10\n4 5 10\n5 3 10\n",
        "fixed = [0]",
        "dt = 0.1\nend = 1",
    );
    let warnings = warnings_everywhere(s(&scenario), "parts");
    assert_eq!(
        warnings,
        [
            "the springs form 2 disconnected parts (of 3, 3 nodes)",
            "1 part(s) are tied to no fixed node (the one with node 3): they fall freely, and \
             have no static equilibrium",
        ]
    );
}

#[test]
fn info_notes_a_singular_stiffness_only_where_no_warning_explains_it() {
    // Network (b): singular (node 1's vertical direction), explained by its warning.
    let text = ok(springnet(&["info", &homework_b_scenario()]));
    assert!(!text.contains("note:"), "{text}");
    let json: Value =
        serde_json::from_str(&ok(springnet(&["info", &homework_b_scenario(), "--json"]))).unwrap();
    assert_eq!(json["stiffness_singular"], true);
    assert!(json.get("note").is_none(), "{json}");
}

#[test]
fn a_mechanism_gets_info_s_note_and_no_warning() {
    // A square of four nodes with no diagonal, held at its bottom edge: every free node is
    // held in both directions by its own springs, yet the top sways sideways without
    // stretching any spring to first order (a mechanism: ω_min = 0). Only the spectrum,
    // which `info` alone computes, shows it.
    let scenario = write_case(
        "warnings-mechanism",
        "0 0\n1 0\n1 1\n0 1\n",
        "1 2 10\n2 3 10\n3 0 10\n",
        "fixed = [0, 1]",
        "dt = 0.1\nend = 1",
    );
    assert!(warnings_everywhere(s(&scenario), "mechanism").is_empty());
    let text = ok(springnet(&["info", s(&scenario)]));
    assert!(
        text.contains(
            "  note: the stiffness matrix is singular at t = 0 (ω_min = 0): a mechanism moves \
             without stretching any spring"
        ),
        "{text}"
    );
    let json: Value =
        serde_json::from_str(&ok(springnet(&["info", s(&scenario), "--json"]))).unwrap();
    assert_eq!(json["stiffness_singular"], true);
    assert!(
        json["note"].as_str().unwrap().contains("mechanism"),
        "{json}"
    );
}

#[test]
fn grouped_duplicate_springs_are_the_same_list_everywhere() {
    // A triangle held at node 0 with spring 0–1 given 8 times: 7 duplicates, the first 5
    // listed one by one, then one "and 2 more".
    let springs = format!("1 2 10\n2 0 10\n{}", "0 1 10\n".repeat(8));
    let scenario = write_case(
        "warnings-duplicates",
        "0 0\n1 0\n0.5 0.8\n",
        &springs,
        "fixed = [0]\nallow_duplicate_springs = true",
        "dt = 0.1\nend = 1",
    );
    let warnings = warnings_everywhere(s(&scenario), "duplicates");
    assert_eq!(warnings.len(), 6, "{warnings:#?}");
    assert!(warnings[..5]
        .iter()
        .all(|w| w.contains("joins nodes 0 and 1, as spring 2 on line 3 does")));
    assert!(
        warnings[5].contains("springs.txt:9: and 2 more springs"),
        "{}",
        warnings[5]
    );
}
