//! An absent `gravity` or `mass` and its default given explicitly are the same run
//! (issue 12): the same fingerprint, so a folder made one way resumes and reruns the
//! other way, and no refusal names them as a difference ("no `gravity`, but … used
//! 0,-9.81" was printed before).

mod common;

use common::{example, fresh_dir, s, springnet};
use springnet::io::run_dir::{differences, fingerprint};
use springnet::io::scenario::Scenario;

/// Network (b)'s scenario with `extra` top-level lines.
fn scenario_with(name: &str, extra: &str) -> Scenario {
    let dir = fresh_dir(name);
    let b = example("homework-b");
    let text = format!(
        "name = \"b\"\nnodes = \"{}\"\nsprings = \"{}\"\nfixed = [0, 2]\n{extra}\n\
         [time]\ndt = 0.1\nend = 1.0\n",
        s(&b.join("nodes.txt")),
        s(&b.join("springs.txt")),
    );
    let path = dir.join("scenario.toml");
    std::fs::write(&path, &text).unwrap();
    Scenario::from_file(&path).expect("a valid scenario")
}

#[test]
fn an_absent_default_and_an_explicit_one_have_the_same_fingerprint() {
    let absent = scenario_with("defaults-absent", "");
    let hash = fingerprint(&absent).unwrap();
    for (name, extra) in [
        ("defaults-gravity", "gravity = [0, -9.81]"),
        ("defaults-gravity-float", "gravity = [0.0, -9.81]"),
        ("defaults-mass", "mass = 1.0"),
        ("defaults-both", "mass = 1\ngravity = [0, -9.81]"),
    ] {
        let explicit = scenario_with(name, extra);
        assert_eq!(fingerprint(&explicit).unwrap(), hash, "{extra}");
        let out = fresh_dir(&format!("{name}-out"));
        assert_eq!(differences(&explicit, &absent, &out), Vec::<String>::new());
        assert_eq!(differences(&absent, &explicit, &out), Vec::<String>::new());
    }
    // Other values are differences, and named.
    for (name, extra, named) in [
        ("defaults-other-gravity", "gravity = [0, -1.62]", "gravity"),
        ("defaults-other-mass", "mass = 2.0", "mass"),
    ] {
        let other = scenario_with(name, extra);
        assert_ne!(fingerprint(&other).unwrap(), hash, "{extra}");
        let out = fresh_dir(&format!("{name}-out"));
        let lines = differences(&other, &absent, &out);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!(lines[0].contains(named), "{lines:?}");
    }
}

#[test]
fn a_refusal_does_not_name_a_default_given_explicitly() {
    let b = example("homework-b");
    let (nodes, springs) = (b.join("nodes.txt"), b.join("springs.txt"));
    let run = |extra: &[&str], out: &std::path::Path| {
        let mut args = vec![
            "run",
            "--nodes",
            s(&nodes),
            "--springs",
            s(&springs),
            "--fixed",
            "0,2",
            "--t-end",
            "1",
            "--no-plots",
            "--out",
            s(out),
        ];
        args.extend_from_slice(extra);
        springnet(&args)
    };
    let out = fresh_dir("defaults-refusal");
    assert!(run(&["--dt", "0.1"], &out).status.success());
    // The same run with the defaults spelt out: accepted as the same scenario.
    let same = run(
        &["--dt", "0.1", "--gravity", "0,-9.81", "--mass", "1"],
        &out,
    );
    assert!(same.status.success(), "{same:?}");
    // A different Δt with the defaults spelt out: refused, naming only Δt.
    let refused = run(
        &["--dt", "0.05", "--gravity", "0,-9.81", "--mass", "1"],
        &out,
    );
    assert_eq!(refused.status.code(), Some(2));
    let text = String::from_utf8_lossy(&refused.stderr);
    assert!(text.contains("`--dt 0.05`, but the run in"), "{text}");
    assert_eq!(text.matches(", but the run in").count(), 1, "{text}");
}
