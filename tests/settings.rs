//! A run remembers its settings (issue 12, part 4), through the real binary: the
//! resolved scenario in the output folder, `--resume OUT_DIR` / `plot OUT_DIR` /
//! `animate OUT_DIR` with nothing else, refusals that name each difference, errors
//! that name the flag, and `--method static` without a time.

mod common;

use common::{fresh_dir, s, springnet, springnet_command, summary, write_case};
use springnet::io::run_dir::{fingerprint, RESOLVED_FILE};
use springnet::io::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

/// A folder with copies of network (b)'s nodes and springs files.
fn network_b(name: &str) -> PathBuf {
    let dir = fresh_dir(name);
    for file in ["nodes.txt", "springs.txt"] {
        std::fs::copy(common::example("homework-b").join(file), dir.join(file)).unwrap();
    }
    dir
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Complete lines in `path` (0 if it does not exist yet).
fn lines(path: &Path) -> usize {
    std::fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

/// `cmp A B` succeeds: the two files are byte for byte the same.
fn cmp(a: &Path, b: &Path) -> bool {
    std::process::Command::new("cmp")
        .args([a, b])
        .status()
        .expect("run cmp")
        .success()
}

/// A flags-only run of network (b) long enough to interrupt (500,000 steps).
const LONG_RUN: [&str; 11] = [
    "--nodes",
    "nodes.txt",
    "--springs",
    "springs.txt",
    "--fixed",
    "0,2",
    "--dt",
    "1e-5",
    "--t-end",
    "5",
    "--every=100",
];

#[test]
fn resume_needs_only_the_folder_after_a_flags_only_run_is_interrupted() {
    let inputs = network_b("settings-resume-inputs");
    // The uninterrupted run, in the inputs' folder (relative paths, as a user types them).
    let whole = fresh_dir("settings-resume-whole");
    let output = springnet_command()
        .current_dir(&inputs)
        .arg("run")
        .args(LONG_RUN)
        .args(["--no-plots", "--out", s(&whole)])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));

    for (signal, name) in [(libc::SIGINT, "sigint"), (libc::SIGKILL, "sigkill")] {
        let out = fresh_dir(&format!("settings-resume-{name}"));
        let mut child = springnet_command()
            .current_dir(&inputs)
            .arg("run")
            .args(LONG_RUN)
            .args(["--no-plots", "--out", s(&out)])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(60);
        while lines(&out.join("trajectory.csv")) < 300 {
            assert!(Instant::now() < deadline, "no 300 rows in 60 s");
            assert!(
                child.try_wait().unwrap().is_none(),
                "the run ended before it could be interrupted: make it longer"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        let pid = i32::try_from(child.id()).unwrap();
        // SAFETY: `pid` is our own child, not yet waited for.
        assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
        let status = child.wait().unwrap();
        let expected = if signal == libc::SIGINT {
            "interrupted"
        } else {
            "running"
        };
        assert_eq!(summary(&out)["status"], expected, "{name}: {status:?}");
        assert!(out.join(RESOLVED_FILE).is_file());

        // From another folder, with the output folder alone: no flag repeated.
        let resumed = springnet(&["run", "--resume", s(&out), "--no-plots"]);
        assert!(resumed.status.success(), "{name}: {}", stderr(&resumed));
        let after = summary(&out);
        assert_eq!(after["status"], "completed", "{name}");
        assert!(
            after["resumed_from"]["step"].as_u64().unwrap() > 0,
            "{name}"
        );
        for file in ["trajectory.csv", "velocity.csv", "energy.csv"] {
            assert!(
                cmp(&whole.join(file), &out.join(file)),
                "{name}: {file} differs from the uninterrupted run's"
            );
        }
        assert_eq!(after["frames"], summary(&whole)["frames"]);
    }
}

#[test]
fn the_resolved_scenario_is_a_scenario_with_the_runs_fingerprint() {
    let inputs = network_b("settings-resolved-inputs");
    let out = fresh_dir("settings-resolved-out");
    let output = springnet_command()
        .current_dir(&inputs)
        .args(["run", "--nodes", "nodes.txt", "--springs", "springs.txt"])
        .args([
            "--fixed", "0,2", "--dt", "0.1", "--t-end", "2", "--mass", "2",
        ])
        .args(["--method", "newmark", "--beta", "0.3", "--damping", "0.5"])
        .args(["--no-plots", "--out", s(&out)])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    let path = out.join(RESOLVED_FILE);
    let scenario = Scenario::from_file(&path).unwrap();
    assert!(scenario.nodes.is_absolute() && scenario.springs.is_absolute());
    assert_eq!(scenario.nodes, inputs.join("nodes.txt"));
    assert_eq!((scenario.dt(), scenario.t_end()), (0.1, 2.0));
    assert_eq!(scenario.mass, Some(2.0));
    assert_eq!(scenario.integrator.beta, 0.3);
    assert_eq!(scenario.integrator.damping, 0.5);
    assert!(!scenario.output.plots);
    assert_eq!(
        fingerprint(&scenario).unwrap(),
        summary(&out)["scenario_hash"].as_str().unwrap()
    );
    // Run again as a scenario file, into the same folder: the same run, so no refusal.
    let again = springnet(&["run", s(&path), "--out", s(&out)]);
    assert!(again.status.success(), "{}", stderr(&again));
}

#[test]
fn plot_and_animate_a_flags_only_run_from_its_folder_alone() {
    let inputs = network_b("settings-plot-inputs");
    let out = fresh_dir("settings-plot-out");
    let output = springnet_command()
        .current_dir(&inputs)
        .args(["run", "--nodes", "nodes.txt", "--springs", "springs.txt"])
        .args([
            "--fixed",
            "0,2",
            "--dt",
            "0.1",
            "--t-end",
            "2",
            "--no-plots",
        ])
        .args(["--out", s(&out)])
        .output()
        .unwrap();
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(!out.join("plots").exists());
    // From another folder, where `nodes.txt` means nothing.
    let plotted = springnet(&["plot", s(&out)]);
    assert!(plotted.status.success(), "{}", stderr(&plotted));
    assert!(String::from_utf8_lossy(&plotted.stdout).contains("plots: 7 files"));
    assert!(out.join("plots").join("y_free_nodes.png").is_file());
    let animated = springnet(&["animate", s(&out), "--seconds", "1", "--fps", "5"]);
    assert!(animated.status.success(), "{}", stderr(&animated));
    assert!(out.join("animation.gif").is_file());
    // The network is still checked: a changed springs file is refused, not drawn.
    std::fs::write(inputs.join("springs.txt"), "0, 1, 10\n1, 2, 20\n0, 3, 5\n").unwrap();
    let refused = springnet(&["plot", s(&out)]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(stderr(&refused).contains("is not the one that made the results"));
    // Inputs moved away: the error says where their path comes from (hostile trial 27).
    std::fs::remove_file(inputs.join("nodes.txt")).unwrap();
    for command in ["plot", "animate"] {
        let refused = springnet(&[command, s(&out)]);
        assert_eq!(refused.status.code(), Some(2));
        assert!(
            stderr(&refused).contains("scenario.resolved.toml:")
                && stderr(&refused).contains("`nodes`: cannot read"),
            "{command}: {}",
            stderr(&refused)
        );
    }
}

#[test]
fn a_refused_run_names_each_setting_that_differs() {
    let inputs = network_b("settings-refusal-inputs");
    let nodes = inputs.join("nodes.txt");
    let springs = inputs.join("springs.txt");
    let flags = |dt: &str, out: &Path| {
        springnet(&[
            "run",
            "--nodes",
            s(&nodes),
            "--springs",
            s(&springs),
            "--fixed",
            "0,2",
            "--dt",
            dt,
            "--t-end",
            "1",
            "--no-plots",
            "--out",
            s(out),
        ])
    };
    let out = fresh_dir("settings-refusal-flags");
    assert!(flags("0.1", &out).status.success());
    let before = std::fs::read(out.join("trajectory.csv")).unwrap();
    let refused = flags("0.05", &out);
    assert_eq!(refused.status.code(), Some(2));
    let text = stderr(&refused);
    let expected = format!("`--dt 0.05`, but the run in {} used 0.1", out.display());
    assert!(text.contains(&expected), "{text}");
    assert_eq!(text.matches(", but the run in").count(), 1, "{text}");
    assert!(text.contains("--force"), "{text}");
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), before);
    // Resuming with other settings: the same names.
    let refused = springnet(&[
        "run",
        "--resume",
        s(&out),
        "--dt",
        "0.05",
        "--method",
        "verlet",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    let text = stderr(&refused);
    assert!(text.contains(&expected), "{text}");
    assert!(
        text.contains("`--method verlet`, but the run in") && text.contains("used implicit-euler"),
        "{text}"
    );

    // Keys of a scenario file are named as keys, with the file.
    let scenario = write_case(
        "settings-refusal-file",
        &std::fs::read_to_string(&nodes).unwrap(),
        &std::fs::read_to_string(&springs).unwrap(),
        "fixed = [0, 2]",
        "dt = 0.1\nend = 1.0",
    );
    let out = fresh_dir("settings-refusal-file-out");
    let run = |out: &Path| springnet(&["run", s(&scenario), "--no-plots", "--out", s(out)]);
    assert!(run(&out).status.success());
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(&scenario, text.replace("dt = 0.1", "dt = 0.05")).unwrap();
    let refused = run(&out);
    assert_eq!(refused.status.code(), Some(2));
    let text = stderr(&refused);
    let expected = format!(
        "`time.dt = 0.05` in {}, but the run in {} used 0.1",
        scenario.display(),
        out.display()
    );
    assert!(text.contains(&expected), "{text}");
    assert_eq!(text.matches(", but the run in").count(), 1, "{text}");

    // Same settings, other input contents: said so.
    std::fs::write(&scenario, text_with_dt(&scenario, "0.1")).unwrap();
    let springs_file = scenario.with_file_name("springs.txt");
    let mut changed = std::fs::read_to_string(&springs_file).unwrap();
    changed = changed.replacen("10", "11", 1);
    std::fs::write(&springs_file, changed).unwrap();
    let refused = run(&out);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        stderr(&refused).contains("the nodes or springs file has changed"),
        "{}",
        stderr(&refused)
    );
}

/// The scenario file's text with `dt = …` set to `dt`.
fn text_with_dt(scenario: &Path, dt: &str) -> String {
    std::fs::read_to_string(scenario)
        .unwrap()
        .lines()
        .map(|line| match line.starts_with("dt = ") {
            true => format!("dt = {dt}\n"),
            false => format!("{line}\n"),
        })
        .collect()
}

#[test]
fn an_error_about_a_flag_names_the_flag() {
    let scenario = common::homework_b_scenario();
    for (flag, value, why) in [
        (
            "--dt",
            "-1",
            "the time step must be a finite number > 0 (s)",
        ),
        (
            "--t-end",
            "-2",
            "the end time must be a finite number ≥ 0 (s)",
        ),
        ("--tolerance", "0", "it must be a finite number > 0 (N)"),
        ("--mass", "-1", "it must be a finite number > 0 (kg)"),
        ("--fixed", "0,9", "fixed node 9 does not exist"),
        ("--output-nodes", "7", "node 7 does not exist"),
    ] {
        let output = springnet(&[
            "run",
            &scenario,
            flag,
            value,
            "--out",
            s(&fresh_dir("settings-unused")),
        ]);
        assert_eq!(output.status.code(), Some(2), "{flag}");
        let text = stderr(&output);
        assert!(
            text.contains(&format!("command line: `{flag} {value}`: {why}")),
            "{flag}: {text}"
        );
        assert!(!text.contains("scenario.toml"), "{flag}: {text}");
    }
    // The same value from the file names the file and its key.
    let dir = network_b("settings-error-file");
    let path = write_case(
        "settings-error-file",
        &std::fs::read_to_string(dir.join("nodes.txt")).unwrap(),
        &std::fs::read_to_string(dir.join("springs.txt")).unwrap(),
        "",
        "dt = -1.0\nend = 1.0",
    );
    let output = springnet(&["run", s(&path)]);
    assert_eq!(output.status.code(), Some(2));
    let text = stderr(&output);
    assert!(
        text.contains(&format!(
            "{}:5: `time.dt`: dt = -1: the time step must be a finite number > 0 (s)",
            path.display()
        )),
        "{text}"
    );
}

#[test]
fn a_static_solve_from_flags_needs_no_time() {
    let inputs = network_b("settings-static-inputs");
    let out = fresh_dir("settings-static-out");
    let nodes = inputs.join("nodes.txt");
    let springs = inputs.join("springs.txt");
    let network = [
        "--nodes",
        s(&nodes),
        "--springs",
        s(&springs),
        "--fixed",
        "0,2",
    ];
    let mut args = vec!["run"];
    args.extend_from_slice(&network);
    args.extend_from_slice(&["--method", "static", "--out", s(&out)]);
    let output = springnet(&args);
    assert!(output.status.success(), "{}", stderr(&output));
    let s_json = summary(&out);
    assert_eq!(s_json["status"], "completed");
    // Within 1e-10 of the force scale: the stiffest spring's 20 N (issue 12).
    assert_eq!(s_json["tolerance"].as_f64(), Some(2e-9));
    assert!(s_json["equilibrium"]["residual_norm"].as_f64().unwrap() <= 2e-9);
    let resolved = std::fs::read_to_string(out.join(RESOLVED_FILE)).unwrap();
    assert!(!resolved.contains("[time]"), "{resolved}");
    assert!(resolved.contains("method = \"static\""), "{resolved}");
    // A time given needs no use to be refused when it is wrong (hostile trial 27).
    let mut bad = args.clone();
    bad.extend_from_slice(&["--dt", "-1", "--force"]);
    let refused = springnet(&bad);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    assert!(
        stderr(&refused).contains("`--dt -1`: the time step must be a finite number > 0"),
        "{}",
        stderr(&refused)
    );
    // A time integration still needs both.
    let mut args = vec!["run"];
    args.extend_from_slice(&network);
    args.extend_from_slice(&["--out", s(&out)]);
    let refused = springnet(&args);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        stderr(&refused).contains("without a scenario file, give --dt, --t-end"),
        "{}",
        stderr(&refused)
    );
}

#[test]
fn a_folder_without_a_resolved_scenario_works_as_before() {
    let inputs = network_b("settings-old-inputs");
    let out = fresh_dir("settings-old-out");
    let (nodes, springs) = (inputs.join("nodes.txt"), inputs.join("springs.txt"));
    let args = [
        "--nodes",
        s(&nodes),
        "--springs",
        s(&springs),
        "--fixed",
        "0,2",
        "--dt",
        "0.1",
        "--t-end",
        "1",
        "--no-plots",
    ];
    let mut run = vec!["run"];
    run.extend_from_slice(&args);
    run.extend_from_slice(&["--out", s(&out)]);
    assert!(springnet(&run).status.success());
    std::fs::remove_file(out.join(RESOLVED_FILE)).unwrap();
    // Alone, resume says that the settings are not on disk and asks for them…
    let alone = springnet(&["run", "--resume", s(&out)]);
    assert_eq!(alone.status.code(), Some(2));
    assert!(
        stderr(&alone).contains("has no scenario.resolved.toml")
            && stderr(&alone).contains("the flags it was run with"),
        "{}",
        stderr(&alone)
    );
    // …and with them it goes on, as it always did.
    let mut resume = vec!["run"];
    resume.extend_from_slice(&args);
    resume.extend_from_slice(&["--resume", s(&out)]);
    let resumed = springnet(&resume);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    // A refusal without the file still refuses, naming no setting.
    let mut other = run.clone();
    other[8] = "0.05";
    let refused = springnet(&other);
    assert_eq!(refused.status.code(), Some(2));
    assert!(stderr(&refused).contains("different scenario"));
}

/// A short flags-only run of network (b) into `out` (inputs by absolute path).
fn short_run(inputs: &Path, out: &Path) {
    let mut run: Vec<String> = [
        "run",
        "--nodes",
        s(&inputs.join("nodes.txt")),
        "--springs",
        s(&inputs.join("springs.txt")),
        "--fixed",
        "0,2",
        "--dt",
        "0.1",
        "--t-end",
        "2",
        "--no-plots",
    ]
    .map(String::from)
    .to_vec();
    run.extend(["--out".to_string(), s(out).to_string()]);
    let output = springnet(&run.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(output.status.success(), "{}", stderr(&output));
}

/// Hostile trial 27: `--resume A --out B` continued the run in A and said nothing of B.
#[test]
fn resume_refuses_an_out_that_is_not_the_runs_folder() {
    let inputs = network_b("settings-resume-out-inputs");
    let dir = fresh_dir("settings-resume-out");
    let (a, b) = (dir.join("a"), dir.join("b"));
    short_run(&inputs, &a);
    let before = std::fs::read(a.join("summary.json")).unwrap();
    let message = refusal(&["run", "--resume", s(&a), "--out", s(&b)]);
    assert!(
        message.contains("`--out")
            && message.contains(s(&b))
            && message.contains(&format!("`--resume {}` alone", s(&a))),
        "{message}"
    );
    assert!(!b.exists(), "nothing is made at --out");
    assert_eq!(std::fs::read(a.join("summary.json")).unwrap(), before);
    // The same folder, in other words, is the run's.
    let same = format!("{}/./", s(&a));
    let resumed = springnet(&["run", "--resume", s(&a), "--out", &same, "--no-plots"]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
}

/// Newcomer trial 27 and hostile trials 27, 27b: when the input files changed, the
/// refusal advised `springnet run --resume OUT` alone, the very command refused, with or
/// without other settings.
#[test]
fn a_resume_refused_for_changed_files_does_not_advise_itself() {
    let inputs = network_b("settings-changed-inputs");
    let out = fresh_dir("settings-changed").join("out");
    short_run(&inputs, &out);
    std::fs::write(
        inputs.join("springs.txt"),
        "0 1 11\n1 2 11\n1 3 11\n0 3 11\n",
    )
    .unwrap();
    let message = refusal(&["run", "--resume", s(&out)]);
    assert!(
        message.contains("the nodes or springs file has changed since")
            && message.contains("put the files back as they were")
            && message.contains(&format!(
                "springnet run {} --out {} --force",
                s(&out.join(RESOLVED_FILE)),
                s(&out)
            ))
            && !message.contains("alone"),
        "{message}"
    );
    // Other settings as well (hostile trial 27b): `--resume OUT` alone would be refused
    // too, so the advice is the fresh run.
    let message = refusal(&["run", "--resume", s(&out), "--dt", "0.05"]);
    assert!(
        message.contains("`--dt 0.05`, but the run in")
            && message.contains("and the nodes or springs file has changed since")
            && message.contains("--force")
            && !message.contains("alone"),
        "{message}"
    );
    // The command it gives runs.
    let again = springnet(&[
        "run",
        s(&out.join(RESOLVED_FILE)),
        "--out",
        s(&out),
        "--force",
        "--no-plots",
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
}

/// Newcomer trial 27: `springnet run scenario.toml` from the scenario's folder named the
/// run `scenario` (the path has no folder in it), and the same file run from the folder
/// above, named after the folder, was refused as a different scenario.
#[test]
fn the_default_name_is_the_scenario_folders_from_any_working_folder() {
    let inputs = network_b("settings-name-case");
    write_unnamed_scenario(&inputs);
    let from_inside = springnet_command()
        .current_dir(&inputs)
        .args(["run", "scenario.toml", "--no-plots", "--out", "out"])
        .output()
        .unwrap();
    assert!(from_inside.status.success(), "{}", stderr(&from_inside));
    assert_eq!(summary(&inputs.join("out"))["name"], "settings-name-case");
    let sub = inputs.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    let from_below = springnet_command()
        .current_dir(&sub)
        .args(["run", "../scenario.toml", "--no-plots", "--out", "../out"])
        .output()
        .unwrap();
    assert!(from_below.status.success(), "{}", stderr(&from_below));
    let from_above = springnet_command()
        .current_dir(inputs.parent().unwrap())
        .args(["run", "settings-name-case/scenario.toml", "--no-plots"])
        .args(["--out", "settings-name-case/out"])
        .output()
        .unwrap();
    assert!(from_above.status.success(), "{}", stderr(&from_above));
    assert_eq!(summary(&inputs.join("out"))["name"], "settings-name-case");
}

/// Hostile trial 27: `--resume F --nodes OTHER` failed loading the other network and
/// blamed the run's springs file; the flag is now refused by name before it is read.
#[test]
fn resume_names_an_input_file_flag_that_is_not_the_runs() {
    let inputs = network_b("settings-resume-nodes-inputs");
    let out = fresh_dir("settings-resume-nodes").join("out");
    short_run(&inputs, &out);
    let other = fresh_dir("settings-resume-nodes-other").join("nodes.txt");
    std::fs::copy(common::example("homework-a").join("nodes.txt"), &other).unwrap();
    let message = refusal(&["run", "--resume", s(&out), "--nodes", s(&other)]);
    assert!(
        message.contains(&format!("`--nodes {}`, but the run in", s(&other)))
            && !message.contains("springs.txt:"),
        "{message}"
    );
    // The run's own file, named again, is no difference.
    let same = inputs.join("nodes.txt");
    let resumed = springnet(&[
        "run",
        "--resume",
        s(&out),
        "--nodes",
        s(&same),
        "--no-plots",
    ]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
}

/// Hostile trial 27b: a resume of the run's own files under another name (a link)
/// wrote that name into the resolved scenario, and once the link was gone a later
/// resume, `plot` and `animate` could not read the files.
#[test]
fn a_resume_given_the_runs_files_by_another_name_keeps_their_names() {
    let inputs = network_b("settings-link-inputs");
    let dir = fresh_dir("settings-link");
    let out = dir.join("out");
    short_run(&inputs, &out);
    let before = std::fs::read_to_string(out.join(RESOLVED_FILE)).unwrap();
    let link = dir.join("link");
    std::os::unix::fs::symlink(&inputs, &link).unwrap();
    resume_with_network_in(&out, &link);
    std::fs::remove_file(&link).unwrap();
    let after = std::fs::read_to_string(out.join(RESOLVED_FILE)).unwrap();
    assert!(!after.contains("/link/"), "{after}");
    assert_eq!(
        before
            .lines()
            .filter(|l| l.starts_with("nodes") || l.starts_with("springs"))
            .collect::<Vec<_>>(),
        after
            .lines()
            .filter(|l| l.starts_with("nodes") || l.starts_with("springs"))
            .collect::<Vec<_>>()
    );
    let plotted = springnet(&["plot", s(&out)]);
    assert!(plotted.status.success(), "{}", stderr(&plotted));
}

/// Hostile trial 27b: through a link to its folder a scenario was named after the link,
/// from inside it after the folder, and the two runs refused each other.
#[test]
fn the_default_name_is_the_folders_own_through_a_link() {
    let inputs = network_b("settings-name-real");
    write_unnamed_scenario(&inputs);
    let dir = fresh_dir("settings-name-link");
    let link = dir.join("alias");
    std::os::unix::fs::symlink(&inputs, &link).unwrap();
    let out = dir.join("out");
    for scenario in [inputs.join("scenario.toml"), link.join("scenario.toml")] {
        let output = springnet(&["run", s(&scenario), "--no-plots", "--out", s(&out)]);
        assert!(output.status.success(), "{}", stderr(&output));
        assert_eq!(summary(&out)["name"], "settings-name-real");
    }
}

/// Hostile trial 27b: `--t-end` alone beside a static solve (a time it does not use)
/// was refused for the `dt = 0` it left.
#[test]
fn a_static_solve_takes_an_unused_end_time_alone() {
    let inputs = network_b("settings-static-end");
    let out = fresh_dir("settings-static-end-out");
    let output = springnet(&[
        "run",
        "--nodes",
        s(&inputs.join("nodes.txt")),
        "--springs",
        s(&inputs.join("springs.txt")),
        "--fixed",
        "0,2",
        "--method",
        "static",
        "--t-end",
        "5",
        "--out",
        s(&out),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(summary(&out)["status"], "completed");
}

/// A copy of the example `name` in a fresh folder `dir` (its scenario file returned).
fn example_copy(name: &str, dir: &str) -> PathBuf {
    let to = fresh_dir(dir);
    for entry in std::fs::read_dir(common::example(name)).unwrap().flatten() {
        if entry.path().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
    to.join("scenario.toml")
}

/// Hostile trial 27c: what a refusal says when settings differ, beside a changed file
/// other than the nodes and springs (the masses), beside a different `fixed` alone (the
/// network fingerprint holds it: it was called a changed file), and when the run's input
/// files moved and are given where they are now.
#[test]
fn resume_refusals_tell_settings_from_changed_files() {
    let walker = example_copy("walker", "settings-27c-walker");
    let out = walker.with_file_name("out");
    let run = [
        "run",
        s(&walker),
        "--t-end",
        "0.1",
        "--no-plots",
        "--out",
        s(&out),
    ];
    assert!(springnet(&run).status.success());
    std::fs::write(walker.with_file_name("masses.txt"), "0.06\n0.05\n0.2\n").unwrap();
    let message = refusal(&["run", "--resume", s(&out), "--t-end", "0.2"]);
    assert!(
        message.contains("`--t-end 0.2`, but the run in")
            && message.contains("and another of its input files (masses")
            && message.contains("without --resume, with --out")
            && !message.contains("alone"),
        "{message}"
    );

    let a = example_copy("homework-a", "settings-27c-fixed");
    let out = a.with_file_name("out");
    assert!(springnet(&["run", s(&a), "--no-plots", "--out", s(&out)])
        .status
        .success());
    let text = std::fs::read_to_string(&a).unwrap();
    let other = a.with_file_name("fixed0.toml");
    std::fs::write(&other, text.replace("fixed = [0, 2]", "fixed = [0]")).unwrap();
    let message = refusal(&["run", s(&other), "--resume", s(&out)]);
    assert!(
        message.contains("`fixed = [0]` in")
            && message.contains("alone")
            && !message.contains("has changed since"),
        "{message}"
    );

    let b = example_copy("homework-b", "settings-27c-moved");
    let out = b.parent().unwrap().with_file_name("settings-27c-moved-out");
    let _ = std::fs::remove_dir_all(&out);
    assert!(springnet(&["run", s(&b), "--no-plots", "--out", s(&out)])
        .status
        .success());
    let moved = b
        .parent()
        .unwrap()
        .with_file_name("settings-27c-moved-here");
    let _ = std::fs::remove_dir_all(&moved);
    std::fs::rename(b.parent().unwrap(), &moved).unwrap();
    resume_with_network_in(&out, &moved);
    let plotted = springnet(&["plot", s(&out)]);
    assert!(plotted.status.success(), "{}", stderr(&plotted));
}

/// A scenario file of network (b) in `dir` (beside its nodes and springs) with no
/// `name`: named by default after its folder.
fn write_unnamed_scenario(dir: &Path) {
    let text = "nodes = \"nodes.txt\"\nsprings = \"springs.txt\"\nfixed = [0, 2]\n\n[time]\n\
                dt = 0.1\nend = 1.0\n";
    std::fs::write(dir.join("scenario.toml"), text).unwrap();
}

/// `springnet run --resume OUT --nodes DIR/nodes.txt --springs DIR/springs.txt`, which
/// must succeed.
fn resume_with_network_in(out: &Path, dir: &Path) {
    let resumed = springnet(&[
        "run",
        "--resume",
        s(out),
        "--nodes",
        s(&dir.join("nodes.txt")),
        "--springs",
        s(&dir.join("springs.txt")),
        "--no-plots",
    ]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
}

/// The stderr of `springnet ARGS`, which must be refused (exit 2).
fn refusal(args: &[&str]) -> String {
    let output = springnet(args);
    assert_eq!(
        output.status.code(),
        Some(2),
        "{args:?}: {}",
        stderr(&output)
    );
    stderr(&output)
}
