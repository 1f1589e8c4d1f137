//! Interrupt a run with SIGINT, resume it, and compare its files with the uninterrupted
//! run's, byte for byte.

use std::path::{Path, PathBuf};
use std::process::Stdio;

/// Runs `springnet run ARGS` uninterrupted into `NAME-whole`, then into `NAME-resumed`
/// interrupted by SIGINT once `trajectory.csv` has `rows` lines and resumed with
/// `--resume`; insists that every file in `files` is the same in both, byte for byte.
/// Returns both folders.
pub fn interrupt_resume_and_compare(
    name: &str,
    args: &[&str],
    rows: usize,
    files: &[&str],
) -> (PathBuf, PathBuf) {
    stop_resume_and_compare(name, args, "INT", rows, files)
}

/// [`interrupt_resume_and_compare`] with `signal` (`INT`, `TERM` or `KILL`). A killed run
/// leaves `summary.json` at `"running"`; a torn line is added to its `trajectory.csv`, as
/// a crash in the middle of a write would leave.
pub fn stop_resume_and_compare(
    name: &str,
    args: &[&str],
    signal: &str,
    rows: usize,
    files: &[&str],
) -> (PathBuf, PathBuf) {
    let whole = super::fresh_dir(&format!("{name}-whole"));
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", super::s(&whole)]);
    super::ok(super::springnet(&all));

    let out = super::fresh_dir(&format!("{name}-resumed"));
    let mut child = super::start_and_wait_for_rows(args, &out, rows, Stdio::piped());
    if signal == "KILL" {
        // What a kill -9 keeps is what reached the disk: wait until every file has the
        // rows, so that the resume starts past step 0 (a CI run once killed it with
        // work.csv still at its initial row, and the resume rightly started afresh).
        super::wait_for_rows_in_every_file(&mut child, &out, rows);
    }
    let sent = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    if signal == "KILL" {
        assert_eq!(output.status.code(), None, "{name}: killed by the signal");
        assert_eq!(super::summary(&out)["status"], "running", "{name}");
        let trajectory = out.join("trajectory.csv");
        let mut torn = std::fs::read(&trajectory).unwrap();
        torn.extend_from_slice(b"0.25,1.0,-0.");
        std::fs::write(&trajectory, torn).unwrap();
    } else {
        assert_eq!(output.status.code(), Some(130), "{name}: {stderr}");
        assert_eq!(super::summary(&out)["status"], "interrupted", "{name}");
    }
    let mut resume = vec!["run"];
    resume.extend_from_slice(args);
    resume.extend_from_slice(&["--resume", super::s(&out)]);
    super::ok(super::springnet(&resume));
    let summary = super::summary(&out);
    assert_eq!(summary["status"], "completed", "{name}");
    assert!(
        summary["resumed_from"]["step"].as_u64().unwrap() > 0,
        "{name}: {summary}"
    );
    for file in files {
        assert_same_file(&whole, &out, file, &format!("{name} after SIG{signal}"));
    }
    (whole, out)
}

/// `cmp` of `dir/file` in `a` and `b`.
pub fn assert_same_file(a: &Path, b: &Path, file: &str, what: &str) {
    let (x, y) = (
        std::fs::read(a.join(file)).unwrap(),
        std::fs::read(b.join(file)).unwrap(),
    );
    if let Some(at) = x.iter().zip(&y).position(|(p, q)| p != q) {
        let line = x[..at].iter().filter(|&&c| c == b'\n').count() + 1;
        panic!("{what}: {file} differs from the uninterrupted run at byte {at}, line {line}");
    }
    assert_eq!(x.len(), y.len(), "{what}: {file} has another length");
}

/// The generated 24 × 24 shear sheet (`springnet generate sheet --nx 24 --ny 24 --shear
/// --t-end 3`: 576 nodes, 2,162 springs, the top row fixed) with `extra` appended to its
/// scenario, in a fresh folder `name`; returns the scenario's path.
pub fn sheet_with(name: &str, extra: &str) -> String {
    let dir = super::fresh_dir(name);
    super::ok(super::springnet(&[
        "generate",
        "sheet",
        "--nx",
        "24",
        "--ny",
        "24",
        "--shear",
        "--t-end",
        "3",
        "--out",
        super::s(&dir),
    ]));
    let path = dir.join("scenario.toml");
    let mut scenario = std::fs::read_to_string(&path).unwrap();
    scenario.push_str(extra);
    std::fs::write(&path, scenario).unwrap();
    path.to_string_lossy().into_owned()
}

/// An `[[actuator]]` table for the sheet of [`sheet_with`]: its springs 1000–1099, ±30 %
/// at 1 Hz, with `phase` (rad).
pub fn sheet_actuators(phase: f64) -> String {
    let springs: Vec<String> = (1000..1100).map(|s| s.to_string()).collect();
    format!(
        "\n[[actuator]]\nsprings = [{}]\namplitude = 0.3\nfrequency = 1.0\nphase = {phase:?}\n",
        springs.join(", ")
    )
}

/// Gives the scenario at `path` (of [`sheet_with`]) `break_strain = 0.1`.
pub fn breaking_past_10_percent(path: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.contains("mass = 1.0\n"),
        "{path}: no `mass = 1.0` line"
    );
    std::fs::write(
        path,
        text.replace("mass = 1.0\n", "mass = 1.0\nbreak_strain = 0.1\n"),
    )
    .unwrap();
}

/// Network (b) (nodes 0 and 2 fixed, 1 kg a node, no damping) with `extra` scenario lines,
/// stepped at Δt = 0.5 ms to t = 400 s keeping every 10th frame, long enough to be
/// stopped part-way; in a fresh folder `name`. Returns the scenario's path.
pub fn long_network_b(name: &str, extra: &str) -> PathBuf {
    let dir = super::fresh_dir(name);
    std::fs::write(dir.join("nodes.txt"), "0, 0\n1, 0\n2, 0\n1, -1\n").unwrap();
    std::fs::write(
        dir.join("springs.txt"),
        "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("scenario.toml"),
        format!(
            "name = \"{name}\"\nnodes = \"nodes.txt\"\nsprings = \"springs.txt\"\n\
             fixed = [0, 2]\nmass = 1.0\n{extra}\n\
             [time]\ndt = 0.0005\nend = 400.0\n[output]\nevery = 10\n"
        ),
    )
    .unwrap();
    dir.join("scenario.toml")
}
