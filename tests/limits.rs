//! No abort and no backtrace on any input, through the real binary: every size from the
//! user is checked before it is allocated (a clear error, exit 2), a run that cannot fit
//! in memory or on disk is refused with what would fit, the readers bound lines and
//! fields, messages quote at most about 80 characters, and warnings are grouped.

mod common;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn springnet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_springnet"))
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Runs `springnet ARGS` (with `env`), expects exit 2 within `seconds` and a short
/// message mentioning every one of `needles`; returns the message.
fn refused_with(args: &[&str], env: &[(&str, &str)], needles: &[&str]) -> String {
    let start = Instant::now();
    let output = springnet()
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("run springnet");
    let took = start.elapsed();
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {message}");
    for bad in [
        "panicked",
        "backtrace",
        "memory allocation",
        "RUST_BACKTRACE",
    ] {
        assert!(!message.contains(bad), "{args:?}: {message}");
    }
    for needle in needles {
        assert!(
            message.contains(needle),
            "{args:?}: no `{needle}` in: {message}"
        );
    }
    assert!(
        message.len() < 1200,
        "{args:?}: a {}-byte message",
        message.len()
    );
    assert!(took < Duration::from_secs(20), "{args:?} took {took:?}");
    message
}

fn homework_b() -> String {
    common::example("homework-b")
        .join("scenario.toml")
        .to_string_lossy()
        .into_owned()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_huge_max_iterations_is_refused_before_it_is_allocated() {
    let out = common::fresh_dir("limits-max-iterations");
    let o = out.join("out");
    let o = o.to_str().unwrap();
    let b = homework_b();
    // An 8 TB residual history, today an abort.
    refused_with(
        &["run", &b, "--max-iterations", "1000000000000", "--out", o],
        &[],
        &["max_iterations = 1000000000000", "at most 1000000"],
    );
    refused_with(
        &[
            "run",
            &b,
            "--max-iterations",
            "18446744073709551615",
            "--out",
            o,
        ],
        &[],
        &["max_iterations"],
    );
    assert!(!Path::new(o).exists(), "a refused run writes nothing");
    // In a scenario file, and through `check`.
    let scenario = common::write_case(
        "limits-max-iterations-file",
        "0 0\n1 0\n",
        "0 1 10\n",
        "fixed = [0]\n[integrator]\nmax_iterations = 9000000000000000000",
        "dt = 0.1\nend = 1",
    );
    let s = scenario.to_str().unwrap();
    refused_with(&["check", s], &[], &["`integrator.max_iterations`"]);
    refused_with(
        &["run", s, "--out", o],
        &[],
        &["`integrator.max_iterations`"],
    );
    // The limit itself runs.
    let ok = springnet()
        .args(["run", &b, "--max-iterations", "1000000", "--t-end", "1"])
        .args(["--no-plots", "--out", o])
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", stderr(&ok));
}

#[test]
fn generate_refuses_sizes_it_cannot_make_and_says_what_would_fit() {
    let dir = common::fresh_dir("limits-generate");
    let o = dir.join("sheet");
    let o = o.to_str().unwrap();
    // 10¹⁰ nodes: more than 32-bit node indices number, let alone 160 GB.
    refused_with(
        &[
            "generate", "sheet", "--nx", "100000", "--ny", "100000", "--out", o,
        ],
        &[],
        &["--nx 100000 --ny 100000", "more than 4294967295 nodes"],
    );
    // An overflowing product.
    refused_with(
        &[
            "generate",
            "lattice",
            "--nx",
            "4294967296",
            "--ny",
            "4294967296",
            "--nz",
            "2",
            "--out",
            o,
        ],
        &[],
        &["more than 4294967295 nodes"],
    );
    // 4·10⁸ nodes fit the index but not the memory (about 200 GB): the message says
    // what would fit, and that suggestion is accepted.
    let message = refused_with(
        &[
            "generate", "cloth", "--nx", "20000", "--ny", "20000", "--out", o,
        ],
        &[],
        &[
            "--nx 20000 --ny 20000",
            "of memory",
            "available",
            "would fit",
        ],
    );
    let suggestion: Vec<&str> = message
        .split("e.g. ")
        .nth(1)
        .unwrap()
        .split(" would fit")
        .next()
        .unwrap()
        .split(' ')
        .collect();
    assert_eq!(suggestion[0], "--nx", "{message}");
    let nx: usize = suggestion[1].parse().unwrap();
    assert!((2..20000).contains(&nx), "{message}");
    assert!(!Path::new(o).exists(), "nothing written");
    // With a memory cap, a modest sheet is refused, and fits without it.
    refused_with(
        &[
            "generate", "sheet", "--nx", "300", "--ny", "300", "--out", o,
        ],
        &[("SPRINGNET_MEMORY_LIMIT", "10M")],
        &["capped by SPRINGNET_MEMORY_LIMIT", "would fit"],
    );
    let ok = springnet()
        .args([
            "generate", "sheet", "--nx", "300", "--ny", "300", "--out", o,
        ])
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", stderr(&ok));
}

/// A generated `nx × ny` shear sheet in a fresh folder; returns its scenario.
fn sheet(name: &str, nx: usize) -> PathBuf {
    let dir = common::fresh_dir(name);
    let n = nx.to_string();
    let output = springnet()
        .args([
            "generate", "sheet", "--nx", &n, "--ny", &n, "--shear", "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    dir.join("scenario.toml")
}

#[test]
fn a_network_that_cannot_fit_in_memory_is_refused_with_what_would_fit() {
    // 10,000 nodes and 39,402 springs.
    let scenario = sheet("limits-memory", 100);
    let s = scenario.to_str().unwrap();
    let out = scenario.parent().unwrap().join("out");
    let o = out.to_str().unwrap();
    // Both files read within 20 MiB, but the run needs more.
    let message = refused_with(
        &["run", s, "--out", o],
        &[("SPRINGNET_MEMORY_LIMIT", "20M")],
        &[
            "nodes.txt",
            "10000 nodes and 39402 springs",
            "needs at least",
            "would fit",
        ],
    );
    assert!(message.contains("20.0 MiB available"), "{message}");
    // Under 10 MiB the springs file outgrows it while it is read: the error names its
    // line, and stops reading there.
    refused_with(
        &["run", s, "--out", o],
        &[("SPRINGNET_MEMORY_LIMIT", "10M")],
        &["springs.txt:", "more than", "springs so far"],
    );
    // Under 1 MiB, the nodes file already.
    refused_with(
        &["check", s],
        &[("SPRINGNET_MEMORY_LIMIT", "1M")],
        &["nodes.txt:4096", "nodes so far"],
    );
    assert!(!out.exists(), "nothing written");
    // With room it runs.
    let ok = springnet()
        .args([
            "run",
            s,
            "--t-end",
            "0.02",
            "--no-plots",
            "--no-energy",
            "--out",
            o,
        ])
        .env("SPRINGNET_MEMORY_LIMIT", "1G")
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", stderr(&ok));
}

#[test]
fn a_run_whose_frames_cannot_fit_on_the_disk_is_refused_at_once() {
    let out = common::fresh_dir("limits-disk").join("out");
    let o = out.to_str().unwrap();
    // 10¹² steps, every one kept: petabytes.
    let message = refused_with(
        &[
            "run",
            &homework_b(),
            "--dt",
            "1e-10",
            "--t-end",
            "100",
            "--out",
            o,
        ],
        &[],
        &["`output.every`", "on disk", "free", "every = "],
    );
    assert!(message.contains("1000000000000 steps"), "{message}");
    assert!(!out.exists());
}

/// A case whose nodes file is `nodes` (bytes); returns its scenario path.
fn case_with_nodes(name: &str, nodes: &[u8], extra: &str) -> PathBuf {
    let scenario = common::write_case(name, "", "0 1 10\n", extra, "dt = 0.1\nend = 1");
    std::fs::write(scenario.parent().unwrap().join("nodes.txt"), nodes).unwrap();
    scenario
}

#[test]
fn the_readers_bound_lines_and_fields() {
    // A 100 MB line after a good one.
    let mut nodes = b"0 0\n".to_vec();
    nodes.extend(std::iter::repeat_n(b'7', 100 << 20));
    nodes.extend_from_slice(b" 0\n");
    let s = case_with_nodes("limits-long-line", &nodes, "fixed = [0]");
    refused_with(
        &["check", s.to_str().unwrap()],
        &[],
        &["nodes.txt:2", "longer than 64.0 KiB", "7777…`"],
    );
    // Endless inputs: every file of a scenario, and the scenario itself. A device is
    // no regular file: refused before a byte is read (tests/manifest.rs has FIFOs,
    // sockets and folders).
    for key in ["nodes", "springs", "masses"] {
        let extra = if key == "masses" {
            "masses = \"/dev/zero\"\nfixed = [0]".to_string()
        } else {
            "fixed = [0]".to_string()
        };
        let scenario = common::write_case(
            &format!("limits-dev-zero-{key}"),
            "0 0\n1 0\n",
            "0 1 10\n",
            &extra,
            "dt = 0.1\nend = 1",
        );
        let text = std::fs::read_to_string(&scenario).unwrap().replace(
            &format!("{key} = \"{key}.txt\""),
            &format!("{key} = \"/dev/zero\""),
        );
        std::fs::write(&scenario, text).unwrap();
        refused_with(
            &["check", scenario.to_str().unwrap()],
            &[],
            &["/dev/zero", "a character device, not a regular file"],
        );
    }
    refused_with(
        &["run", "/dev/zero", "--out", "never"],
        &[],
        &["/dev/zero", "a character device, not a regular file"],
    );
    // A regular scenario file too large to be one.
    let huge = common::fresh_dir("limits-huge-scenario").join("scenario.toml");
    std::fs::write(&huge, vec![b'#'; 17 << 20]).unwrap();
    refused_with(
        &["run", huge.to_str().unwrap(), "--out", "never"],
        &[],
        &["scenario.toml", "larger than 16.0 MiB"],
    );
    // Random bytes: not text.
    refused_with(
        &["run", "/dev/urandom", "--out", "never"],
        &[],
        &["/dev/urandom"],
    );
    assert!(!Path::new("never").exists());
    // One field of 60,000 characters in a short-enough line.
    let mut nodes = b"0 ".to_vec();
    nodes.extend(std::iter::repeat_n(b'1', 60_000));
    nodes.push(b'\n');
    let s = case_with_nodes("limits-long-field", &nodes, "");
    let message = refused_with(
        &["check", s.to_str().unwrap()],
        &[],
        &["nodes.txt:1", "60000 bytes long", "(60000 characters)"],
    );
    assert!(!message.contains(&"1".repeat(81)), "{message}");
}

#[test]
fn messages_quote_at_most_80_characters() {
    // A 200-character non-number (below the field limit) in each reader.
    let junk = "x".repeat(200);
    let s = case_with_nodes(
        "limits-quote-nodes",
        format!("0 0\n1 {junk}\n").as_bytes(),
        "",
    );
    let message = refused_with(
        &["check", s.to_str().unwrap()],
        &[],
        &["nodes.txt:2:3", "(200 characters)"],
    );
    assert!(message.contains(&"x".repeat(80)) && !message.contains(&"x".repeat(81)));
    let scenario = common::write_case(
        "limits-quote-springs",
        "0 0\n1 0\n",
        &format!("0 1 {junk}\n"),
        "fixed = [0]",
        "dt = 0.1\nend = 1",
    );
    let message = refused_with(
        &["check", scenario.to_str().unwrap()],
        &[],
        &["springs.txt:1:5", "(200 characters)"],
    );
    assert!(!message.contains(&"x".repeat(81)));
    // A megabyte-long TOML value where a number belongs.
    let scenario = common::write_case(
        "limits-quote-toml",
        "0 0\n1 0\n",
        "0 1 10\n",
        "fixed = [0]",
        &format!("dt = \"{}\"\nend = 1", "y".repeat(1 << 20)),
    );
    refused_with(
        &["check", scenario.to_str().unwrap()],
        &[],
        &["scenario.toml"],
    );
    // A name of a megabyte is refused too: it would be printed and stored.
    let scenario = common::write_case(
        "limits-long-name",
        "0 0\n1 0\n",
        "0 1 10\n",
        &format!("name = \"{}\"\nfixed = [0]", "n".repeat(1 << 20)),
        "dt = 0.1\nend = 1",
    );
    refused_with(
        &["check", scenario.to_str().unwrap()],
        &[],
        &["`name`", "at most 200"],
    );
}

#[test]
fn output_lists_are_bounded() {
    let times: Vec<String> = (0..101).map(|k| format!("{}", k as f64 * 0.01)).collect();
    let scenario = common::write_case(
        "limits-snapshots",
        "0 0\n1 0\n",
        "0 1 10\n",
        "fixed = [0]",
        &format!(
            "dt = 0.01\nend = 1\n[output]\nsnapshots = [{}]",
            times.join(", ")
        ),
    );
    refused_with(
        &["check", scenario.to_str().unwrap()],
        &[],
        &["`output.snapshots`", "101 snapshot times", "at most 100"],
    );
    let nodes: Vec<String> = (0..1001).map(|k| (k % 2).to_string()).collect();
    let scenario = common::write_case(
        "limits-plot-nodes",
        "0 0\n1 0\n",
        "0 1 10\n",
        "fixed = [0]",
        &format!(
            "dt = 0.01\nend = 1\n[output]\nplot_nodes = [{}]",
            nodes.join(", ")
        ),
    );
    refused_with(
        &["check", scenario.to_str().unwrap()],
        &[],
        &["`output.plot_nodes`", "1001 nodes"],
    );
}

#[test]
fn warnings_are_grouped_on_the_console_and_in_the_summary() {
    // 100,000 springs joining nodes 0 and 1, allowed.
    let springs = "0 1 10\n".repeat(100_000);
    let scenario = common::write_case(
        "limits-warnings",
        "0 0\n1 0\n",
        &springs,
        "fixed = [0]\nallow_duplicate_springs = true",
        "dt = 0.1\nend = 0.2",
    );
    let out = scenario.parent().unwrap().join("out");
    let output = springnet()
        .args(["run", scenario.to_str().unwrap(), "--no-plots", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    let console = stderr(&output);
    let warnings: Vec<&str> = console
        .lines()
        .filter(|l| l.starts_with("warning:"))
        .collect();
    // 5 listed duplicates, the group, and node 1 (no spring holds it vertically).
    assert_eq!(warnings.len(), 7, "{console}");
    assert!(
        warnings[5].contains("springs.txt:7") && warnings[5].contains("and 99994 more springs"),
        "{}",
        warnings[5]
    );
    let s = summary(&out);
    let stored = s["warnings"].as_array().unwrap();
    assert_eq!(stored.len(), 7);
    assert!(stored[5].as_str().unwrap().contains("99994 more"));
    assert!(std::fs::metadata(out.join("summary.json")).unwrap().len() < 20_000);
}

#[test]
fn long_command_line_lists_are_quoted_short() {
    // 20,000 gravity components, 20,000 fixed nodes, 20,000 output nodes.
    let dir = common::fresh_dir("limits-flags");
    std::fs::write(dir.join("n.txt"), "0 0\n1 0\n").unwrap();
    std::fs::write(dir.join("s.txt"), "0 1 10\n").unwrap();
    let (n, s) = (dir.join("n.txt"), dir.join("s.txt"));
    let out = dir.join("out");
    let many = (0..20_000)
        .map(|k| k.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let base = [
        "run",
        "--nodes",
        n.to_str().unwrap(),
        "--springs",
        s.to_str().unwrap(),
        "--dt",
        "0.1",
        "--t-end",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    for (flag, needle) in [
        ("--gravity", "gravity must be 2"),
        ("--fixed", "fixed"),
        ("--output-nodes", "`--output-nodes 0,1,2,"),
    ] {
        let mut args = base.to_vec();
        args.extend_from_slice(&[flag, &many]);
        if flag != "--fixed" {
            args.extend_from_slice(&["--fixed", "0"]);
        }
        refused_with(&args, &[], &[needle]);
    }
}

#[test]
fn huge_and_tiny_snapshot_times_make_short_picture_names() {
    // Hostile trial 3, D2: `snapshots = [0, 1e300]` (or 1e-300) made a 300-digit file
    // name at plotting: no picture drawn, exit 1 after a "completed" run.
    for (tag, time, stem) in [
        ("huge", "1e300", "shape_t1e300"),
        ("tiny", "1e-300", "shape_t1e-300"),
    ] {
        let scenario = common::write_case(
            &format!("limits-snapshot-{tag}"),
            "0 0\n1 0\n",
            "0 1 10\n",
            "fixed = [0]",
            &format!("dt = 0.1\nend = 0.5\n[output]\nsnapshots = [0, {time}]"),
        );
        let out = scenario.parent().unwrap().join("out");
        let output = springnet()
            .args([
                "run",
                scenario.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(output.status.success(), "{}", stderr(&output));
        let plots = out.join("plots");
        assert!(plots.join("shape_t0.png").exists(), "{tag}");
        assert!(plots.join("y_free_nodes.png").exists(), "{tag}");
        let names: Vec<String> = std::fs::read_dir(&plots)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| n.len() < 40), "{names:?}");
        assert!(names.contains(&format!("{stem}.png")), "{names:?}");
    }
}

/// Hostile trial 4, D10: `generate --spacing 1e-320` wrote a network that `check` then
/// refused ("start at the same position"), since the squares of its lengths underflow.
/// `generate` refuses such a spacing itself, with the range that works, and writes
/// nothing.
#[test]
fn generate_refuses_a_spacing_whose_squares_double_precision_cannot_hold() {
    for spacing in ["1e-320", "1e-160", "1e200"] {
        let out = common::fresh_dir(&format!("limits-spacing-{spacing}"));
        let output = common::generate_small_sheet(&["--spacing", spacing], &out);
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "{spacing}: {message}");
        assert!(
            message.contains("--spacing") && message.contains("e.g. between 1e-150"),
            "{spacing}: {message}"
        );
        assert!(!out.join("nodes.txt").exists(), "{spacing}");
    }
    let out = common::fresh_dir("limits-spacing-ok");
    let made = common::generate_small_sheet(&["--spacing", "1e-100"], &out);
    assert!(made.status.success(), "{}", stderr(&made));
    let checked = common::springnet(&["check", common::s(&out.join("scenario.toml"))]);
    assert!(checked.status.success(), "{}", stderr(&checked));
}

#[test]
fn a_memory_limit_that_is_not_a_size_is_refused_and_an_empty_one_is_no_limit() {
    // (Hostile trial 11: `abc`, `-5` and `8X` were ignored without a word.)
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/homework-b/scenario.toml"
    );
    for bad in ["abc", "-5", "8X"] {
        refused_with(
            &["check", example],
            &[("SPRINGNET_MEMORY_LIMIT", bad)],
            &[&format!("SPRINGNET_MEMORY_LIMIT={bad}: not a size"), "8G"],
        );
    }
    for fine in ["", "8G", "512M", "123456789"] {
        let output = springnet()
            .args(["check", example])
            .env("SPRINGNET_MEMORY_LIMIT", fine)
            .output()
            .unwrap();
        assert!(output.status.success(), "[{fine}]: {}", stderr(&output));
    }
}

#[test]
#[cfg(target_os = "linux")]
fn a_run_that_cannot_fit_under_ulimit_v_is_refused_with_a_message_never_aborted() {
    // (Hostile trial 11: a 200 × 200 sheet under `ulimit -v 200000` aborted with
    // "memory allocation of 40726432 bytes failed", exit 134, its folder half made.)
    let dir = std::env::temp_dir().join(format!("springnet-ulimit-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sheet = dir.join("sheet");
    let generated = springnet()
        .args(["generate", "sheet", "--nx", "200", "--ny", "200", "--out"])
        .arg(&sheet)
        .output()
        .unwrap();
    assert!(generated.status.success(), "{}", stderr(&generated));
    for kib in [150_000, 100_000] {
        let output = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v {kib} && exec \"$0\" run \"$1\" --t-end 0.1 --no-plots --out \"$2\""
            ))
            .arg(env!("CARGO_BIN_EXE_springnet"))
            .arg(sheet.join("scenario.toml"))
            .arg(dir.join(format!("out-{kib}")))
            .output()
            .unwrap();
        let message = stderr(&output);
        assert_eq!(output.status.code(), Some(2), "ulimit -v {kib}: {message}");
        assert!(
            message.contains("capped by a third of the address space left under ulimit -v")
                && !message.contains("memory allocation"),
            "ulimit -v {kib}: {message}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
