//! Trust, through the real binary: a run interrupted by SIGINT or killed with `kill -9`
//! on a generated sheet with the default settings (factorisation reuse on) resumes to
//! files byte-identical with an uninterrupted run; one run per output folder (an OS lock
//! that dies with its process).

mod common;

use common::start_and_wait_for_rows;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

fn springnet() -> Command {
    Command::new(env!("CARGO_BIN_EXE_springnet"))
}

fn run(args: &[&str]) -> Output {
    springnet().args(args).output().expect("run springnet")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The generated sheet every test here runs: `springnet generate sheet --nx 24 --ny 24
/// --shear` (1,104 free DOFs, so `reuse_factorization = "auto"` reuses), its scenario
/// untouched but for a longer end time. Generated once per test binary.
fn sheet() -> &'static str {
    static SHEET: OnceLock<String> = OnceLock::new();
    SHEET.get_or_init(|| {
        let dir = common::fresh_dir("trust-sheet");
        let d = dir.to_str().unwrap();
        let output = run(&[
            "generate", "sheet", "--nx", "24", "--ny", "24", "--shear", "--t-end", "6", "--out", d,
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
        let scenario = std::fs::read_to_string(dir.join("scenario.toml")).unwrap();
        assert!(
            !scenario.contains("reuse") && !scenario.contains("linear_solver"),
            "the solver defaults decide: {scenario}"
        );
        dir.join("scenario.toml").to_string_lossy().into_owned()
    })
}

/// Extra arguments of each case (after the scenario); `--no-plots` keeps the tests short.
fn case_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![sheet(), "--no-plots"];
    args.extend_from_slice(extra);
    args
}

/// The uninterrupted run of `extra`, made once per test binary and set of arguments.
fn whole_run(extra: &[&str]) -> PathBuf {
    static WHOLE: Mutex<Vec<(String, PathBuf)>> = Mutex::new(Vec::new());
    let key = extra.join(" ");
    let mut done = WHOLE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, dir)) = done.iter().find(|(k, _)| *k == key) {
        return dir.clone();
    }
    let dir = common::fresh_dir(&format!("trust-whole-{}", done.len()));
    let mut args = vec!["run"];
    args.extend(case_args(extra));
    args.extend_from_slice(&["--out", dir.to_str().unwrap()]);
    let output = run(&args);
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(summary(&dir)["status"], "completed");
    done.push((key, dir.clone()));
    dir
}

const RESULTS: [&str; 3] = ["trajectory.csv", "velocity.csv", "energy.csv"];

/// `cmp` of every result file of `a` and `b`.
fn assert_same_files(a: &Path, b: &Path, what: &str) {
    for file in RESULTS {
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
    assert_eq!(summary(a)["frames"], summary(b)["frames"], "{what}");
}

/// Interrupts the run of `extra` with `signal` after `rows` rows, resumes it, and checks
/// that the files equal the uninterrupted run's byte for byte.
fn interrupt_resume_and_compare(name: &str, extra: &[&str], signal: &str, rows: usize) {
    interrupt_resume_and_compare_with(name, extra, signal, rows, None);
}

/// [`interrupt_resume_and_compare`] with the watchdog's grace (`SPRINGNET_STOP_GRACE_MS`)
/// set to `grace` where given.
fn interrupt_resume_and_compare_with(
    name: &str,
    extra: &[&str],
    signal: &str,
    rows: usize,
    grace: Option<&str>,
) {
    let whole = whole_run(extra);
    let out = common::fresh_dir(&format!("trust-{signal}-{name}"));
    let args = case_args(extra);
    let mut command = springnet();
    if let Some(grace) = grace {
        command.env("SPRINGNET_STOP_GRACE_MS", grace);
    }
    let mut child = common::wait_for_rows(command, &args, &out, rows, Stdio::piped());
    if signal == "KILL" {
        // energy.csv's small rows reach the disk at the next timed flush, after
        // trajectory.csv's: wait for them too, or the resume may start at t = 0.
        common::wait_for_rows_in_every_file(&mut child, &out, rows);
    }
    let number = match signal {
        "INT" => libc::SIGINT,
        "TERM" => libc::SIGTERM,
        _ => libc::SIGKILL,
    };
    // SAFETY: kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, number) }, 0);
    let output = child.wait_with_output().unwrap();
    if signal == "KILL" {
        assert_eq!(output.status.code(), None, "killed by the signal");
        assert_eq!(summary(&out)["status"], "running", "{name}: killed mid-run");
        // Whatever the kill left, add a torn line as a crash mid-write would.
        let trajectory = out.join("trajectory.csv");
        let mut torn = std::fs::read(&trajectory).unwrap();
        torn.extend_from_slice(b"0.25,1.0,-0.");
        std::fs::write(&trajectory, torn).unwrap();
    } else {
        assert_eq!(output.status.code(), Some(130), "{}", stderr(&output));
        assert_eq!(summary(&out)["status"], "interrupted");
    }
    let stopped_at = summary(&out)["steps"].as_u64().unwrap_or(0);
    if signal != "KILL" {
        assert_counts_are_those_of_a_run_to(&summary(&out), extra);
    }

    let mut resume = vec!["run"];
    resume.extend_from_slice(&args);
    resume.extend_from_slice(&["--resume", out.to_str().unwrap()]);
    let output = run(&resume);
    assert!(output.status.success(), "{name}: {}", stderr(&output));
    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    let from = s["resumed_from"]["step"].as_u64().unwrap();
    assert!(from > 0, "{name}: resumed from step {from}");
    // The sheet reuses its factorisation: the resume starts at a checkpoint, a kept
    // frame at least 10 steps after the last (springnet::simulate::is_checkpoint).
    let every: usize = extra
        .iter()
        .position(|a| *a == "--every")
        .map_or(1, |i| extra[i + 1].parse().unwrap());
    assert!(
        springnet::simulate::is_checkpoint(from as usize, every),
        "{name}: resumed from step {from}, which is no checkpoint"
    );
    if signal != "KILL" {
        assert!(from <= stopped_at, "{s}");
    }
    let whole_counts = s["resumed_from"]["counts_whole_run"] == true;
    if signal != "KILL" {
        assert_eq!(whole_counts, from == stopped_at, "{name}: {s}");
    }
    if whole_counts {
        // The earlier process's counts cover exactly the steps before the resume point:
        // the summary counts the whole run's, as the uninterrupted run's does.
        let straight = summary(&whole);
        for (what, key) in [
            ("newton_iterations", "total"),
            ("newton_iterations", "max"),
            ("halving", "steps_halved"),
        ] {
            assert_eq!(
                s[what][key], straight[what][key],
                "{name}: {what}.{key} after the resume: {s}\nthe uninterrupted run: {straight}"
            );
        }
    }
    assert_same_files(
        &whole,
        &out,
        &format!("{name} after SIG{signal} and --resume"),
    );
}

/// The Newton iteration and halving counts of the interrupted run `stopped` (whoever
/// wrote its summary: the time loop, or the watchdog from the writers' record) equal
/// those of an uninterrupted run of `extra` that ends at its last step: the same steps,
/// so the same iterations (the runs are deterministic).
fn assert_counts_are_those_of_a_run_to(stopped: &Value, extra: &[&str]) {
    let steps = stopped["steps"].as_u64().unwrap();
    if steps == 0 {
        return;
    }
    let dt = stopped["dt"].as_f64().unwrap();
    let to = common::fresh_dir(&format!("trust-counts-{steps}-{}", extra.join("")));
    let t_end = format!("{:?}", steps as f64 * dt);
    let mut args = vec!["run"];
    args.extend(case_args(extra));
    args.extend_from_slice(&["--t-end", &t_end, "--out", to.to_str().unwrap()]);
    let output = run(&args);
    assert!(output.status.success(), "{}", stderr(&output));
    let reference = summary(&to);
    assert_eq!(reference["steps"], steps, "{reference}");
    let total = stopped["newton_iterations"]["total"].as_u64().unwrap();
    assert!(total >= steps, "at least one iteration per step: {stopped}");
    for (what, key) in [
        ("newton_iterations", "total"),
        ("newton_iterations", "max"),
        ("halving", "steps_halved"),
    ] {
        assert_eq!(
            stopped[what][key], reference[what][key],
            "{what}.{key} of the run stopped at step {steps}: {stopped}\nthe run to that \
             step: {reference}"
        );
    }
}

#[test]
fn default_sheet_resumes_byte_identically_after_sigint() {
    interrupt_resume_and_compare("default", &[], "INT", 12);
}

#[test]
fn a_run_the_watchdog_ends_resumes_byte_identically() {
    // No grace: the watchdog flushes the writers and writes the summary itself, while
    // the time loop is inside a step.
    interrupt_resume_and_compare_with("watchdog", &[], "TERM", 12, Some("0"));
    interrupt_resume_and_compare_with("watchdog-every-7", &["--every", "7"], "INT", 4, Some("0"));
}

#[test]
fn default_sheet_resumes_byte_identically_after_kill_9() {
    interrupt_resume_and_compare("default-kill", &[], "KILL", 12);
}

#[test]
fn sheet_with_sparse_frames_resumes_byte_identically_after_sigint() {
    // Interrupted between kept frames: the resumed run recomputes the steps after the
    // last kept frame, and must make the same reuse choices the whole run made.
    interrupt_resume_and_compare("every-7", &["--every", "7"], "INT", 4);
}

#[test]
fn newmark_with_reuse_always_resumes_byte_identically_after_kill_9() {
    interrupt_resume_and_compare(
        "newmark-always",
        &[
            "--method",
            "newmark",
            "--reuse-factorization",
            "always",
            "--damping",
            "0.2",
            "--every",
            "3",
        ],
        // Killed after step 12's frame (header, steps 0, 3, …, 15): past the first
        // checkpoint, so the resume has a `resumed_from` (before it, it starts afresh).
        "KILL",
        7,
    );
}

/// A run of the sheet into `out`, already writing frames.
fn start_sheet_run(out: &Path) -> Child {
    start_and_wait_for_rows(&case_args(&[]), out, 5, Stdio::piped())
}

#[test]
fn a_second_run_into_a_busy_folder_exits_2_at_once_and_the_first_completes_intact() {
    let whole = whole_run(&[]);
    let out = common::fresh_dir("trust-lock-busy");
    let o = out.to_str().unwrap();
    let mut first = start_sheet_run(&out);
    let pid = first.id().to_string();
    // The same folder, by other spellings too: a symlink to it and a detour through `..`.
    let link = common::fresh_dir("trust-lock-link").join("to-busy");
    std::os::unix::fs::symlink(&out, &link).unwrap();
    let detour = out.join("..").join(out.file_name().unwrap());
    let sheet = sheet();
    let attempts: Vec<Vec<&str>> = vec![
        vec!["run", sheet, "--no-plots", "--out", o],
        vec!["run", sheet, "--no-plots", "--out", o, "--force"],
        vec!["run", sheet, "--no-plots", "--resume", o],
        vec!["run", sheet, "--no-plots", "--out", link.to_str().unwrap()],
        vec![
            "run",
            sheet,
            "--no-plots",
            "--out",
            detour.to_str().unwrap(),
        ],
    ];
    for (k, args) in attempts.iter().enumerate() {
        let start = Instant::now();
        let second = run(args);
        let took = start.elapsed();
        let message = stderr(&second);
        assert_eq!(second.status.code(), Some(2), "{args:?}: {message}");
        assert!(
            message.contains("another springnet process")
                && message.contains(&format!("process id {pid}")),
            "{args:?}: {message}"
        );
        assert!(!message.contains("panicked"), "{message}");
        // "At once": no loading, no solving. Generous for a loaded machine.
        assert!(took < Duration::from_secs(10), "{args:?} took {took:?}");
        if k == 0 {
            assert!(
                first.try_wait().unwrap().is_none(),
                "refused while the first run was still writing"
            );
        }
    }
    assert!(first.wait_with_output().unwrap().status.success());
    assert_eq!(summary(&out)["status"], "completed");
    assert_same_files(&whole, &out, "the first run, after the refused ones");
    // Once it is done, the folder is free again.
    let again = run(&[
        "run",
        sheet,
        "--no-plots",
        "--t-end",
        "0.05",
        "--out",
        o,
        "--force",
    ]);
    assert!(again.status.success(), "{}", stderr(&again));
}

/// The summary written as a run starts holds the fingerprints that `--resume` checks but
/// no node state: the run has completed none (the 355² sheet's initial positions made it
/// 15 MB, a fifth of the start-up). Killed there, the run resumes to the whole run's end.
#[test]
fn the_running_summary_holds_the_fingerprints_and_no_node_state() {
    let whole = whole_run(&[]);
    let out = common::fresh_dir("trust-running-summary");
    let mut first = start_sheet_run(&out);
    first.kill().unwrap();
    first.wait().unwrap();
    let running = summary(&out);
    assert_eq!(running["status"], "running");
    assert_eq!(running["scenario_hash"], summary(&whole)["scenario_hash"]);
    assert_eq!(running["network_hash"], summary(&whole)["network_hash"]);
    assert_eq!(running["final"]["t"], 0.0);
    assert_eq!(running["final"]["positions"], serde_json::json!([]));
    assert_eq!(running["final"]["velocities"], serde_json::json!([]));
    let resumed = run(&[
        "run",
        sheet(),
        "--no-plots",
        "--resume",
        out.to_str().unwrap(),
    ]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    assert_eq!(summary(&out)["final"], summary(&whole)["final"]);
}

#[test]
fn the_lock_dies_with_a_killed_process() {
    let out = common::fresh_dir("trust-lock-kill");
    let o = out.to_str().unwrap();
    let mut first = start_sheet_run(&out);
    first.kill().unwrap(); // SIGKILL: no destructor runs
    first.wait().unwrap();
    assert_eq!(summary(&out)["status"], "running");
    // Not refused as busy: the OS dropped the lock with the process.
    let resumed = run(&["run", sheet(), "--no-plots", "--resume", o]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    assert_eq!(summary(&out)["status"], "completed");
}

#[test]
fn a_refused_run_leaves_no_folder_behind() {
    // `--resume` into a folder that does not exist: refused, and the folder the lock
    // made is gone again.
    let parent = common::fresh_dir("trust-lock-nothing");
    let missing = parent.join("never-written");
    let refused = run(&["run", sheet(), "--resume", missing.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    assert!(stderr(&refused).contains("nothing to resume"));
    assert!(!missing.exists());
    // An output path that is a file is refused with a clear error.
    let file = parent.join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let refused = run(&["run", sheet(), "--out", file.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    assert!(
        stderr(&refused).contains("not a folder"),
        "{}",
        stderr(&refused)
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
}

/// Every file under `dir` (relative paths), sorted.
fn files_under(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, into: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            match entry.file_type().unwrap().is_dir() {
                true => walk(root, &path, into),
                false => into.push(path.strip_prefix(root).unwrap().display().to_string()),
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, &mut files);
    files.sort();
    files
}

/// The names the manifest of `dir` records.
fn recorded(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join(".springnet-manifest"))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(str::to_owned)
        .collect()
}

#[test]
fn a_vtk_folder_swapped_for_a_link_during_a_run_is_never_written_through() {
    let out = common::fresh_dir("trust-swap-vtk");
    let elsewhere = common::fresh_dir("trust-swap-elsewhere");
    let child = start_and_wait_for_rows(&case_args(&["--vtk"]), &out, 5, Stdio::piped());
    let moved = common::fresh_dir("trust-swap-moved").join("vtk");
    std::fs::rename(out.join("vtk"), moved).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("vtk")).unwrap();
    let output = child.wait_with_output().unwrap();
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "the run fails: {message}");
    // A frame due between the rename and the link finds no folder at all (CI, stop 24:
    // "writing the frame of step 6 failed: No such file or directory"); after the link,
    // the link is refused. Either way nothing goes through it.
    assert!(
        message.contains("symbolic link") || message.contains("No such file or directory"),
        "{message}"
    );
    assert_eq!(
        std::fs::read_dir(&elsewhere).unwrap().count(),
        0,
        "nothing was written through the link"
    );
    assert_eq!(summary(&out)["status"], "failed");
    // The link itself is refused by the next command, and left alone.
    let again = run(&[
        "run",
        sheet(),
        "--no-plots",
        "--vtk",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    assert!(out.join("vtk").is_symlink());
}

/// The files under `dir` with their sizes.
fn sizes_under(dir: &Path) -> Vec<(String, u64)> {
    files_under(dir)
        .into_iter()
        .map(|f| {
            let size = std::fs::metadata(dir.join(&f)).unwrap().len();
            (f, size)
        })
        .collect()
}

/// Makes the old run of the cleanup tests in `out`: homework (b) with 5,001 VTK frames
/// (so removing them takes a while), next to a user's files; returns its files.
fn make_old_run(out: &Path) -> Vec<(String, u64)> {
    let o = out.to_str().unwrap();
    let b = common::homework_b_scenario();
    let made = run(&[
        "run",
        &b,
        "--no-plots",
        "--vtk",
        "--dt",
        "0.01",
        "--t-end",
        "50",
        "-q",
        "--force",
        "--out",
        o,
    ]);
    assert!(made.status.success(), "{}", stderr(&made));
    assert_eq!(summary(out)["status"], "completed");
    std::fs::write(out.join("vtk/mine.txt"), "mine").unwrap();
    std::fs::write(out.join("notes.txt"), "notes").unwrap();
    sizes_under(out)
}

/// Spawns `springnet ARGS` with `SPRINGNET_PHASES=1`; its stderr lines go to the
/// returned channel's thread, which also sends `true` once `phase` is entered.
fn spawn_watching_phase(
    args: &[&str],
    grace: &str,
    phase: &'static str,
) -> (
    Child,
    std::sync::mpsc::Receiver<bool>,
    std::thread::JoinHandle<String>,
) {
    use std::io::BufRead;
    let mut child = springnet()
        .args(args)
        .env("SPRINGNET_STOP_GRACE_MS", grace)
        .env("SPRINGNET_PHASES", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tell, entered) = std::sync::mpsc::channel();
    let lines = std::io::BufReader::new(child.stderr.take().unwrap());
    let reader = std::thread::spawn(move || {
        let mut seen = String::new();
        for line in lines.lines().map_while(Result::ok) {
            if line == format!("springnet: phase {phase}") {
                let _ = tell.send(true);
            }
            seen.push_str(&line);
            seen.push('\n');
        }
        seen
    });
    (child, entered, reader)
}

#[test]
fn a_signal_during_force_cleanup_leaves_the_old_run_whole_or_clearly_no_run() {
    // A --force run of other settings is stopped while it removes an old run's 5,000
    // recorded files: at no moment may the folder look like the old complete run with
    // files missing (its summary.json went first). Signals before the cleanup, at
    // several moments inside it (after `springnet: phase clearing`), and after it; by
    // the orderly stop (a check per file) and by the watchdog (grace 0).
    let out = common::fresh_dir("trust-force-signal");
    let o = out.to_str().unwrap();
    let force: Vec<&str> = vec![
        "run",
        sheet(),
        "--no-plots",
        "--t-end",
        "0.05",
        "--force",
        "--out",
        o,
    ];
    // (wait for the phase, then ms); `None`: that many ms after the start.
    let timings: [(bool, u64); 9] = [
        (false, 0),
        (false, 5),
        (true, 0),
        (true, 0),
        (true, 1),
        (true, 3),
        (true, 10),
        (true, 30),
        (true, 2000),
    ];
    let mut mid_way = 0;
    for (k, &(after_phase, delay_ms)) in timings.iter().enumerate() {
        for grace in ["500", "0"] {
            let what = format!("case {k} (phase {after_phase}, {delay_ms} ms, grace {grace})");
            let old = make_old_run(&out);
            let old_hash = summary(&out)["scenario_hash"].clone();
            let (mut child, entered, reader) = spawn_watching_phase(&force, grace, "clearing");
            if after_phase {
                let seen = entered.recv_timeout(Duration::from_secs(120));
                assert!(seen.is_ok(), "{what}: never cleared");
            }
            std::thread::sleep(Duration::from_millis(delay_ms));
            // SAFETY: kill(2) of our own child.
            unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
            let status = child.wait().unwrap();
            let message = reader.join().unwrap();
            // At 0 ms the signal may come before the handler is installed.
            let before_handler = std::os::unix::process::ExitStatusExt::signal(&status);
            assert!(
                matches!(status.code(), Some(0) | Some(130)) || before_handler.is_some(),
                "{what}: {status:?} {message}"
            );
            assert!(!message.contains("panicked"), "{what}: {message}");
            let now = sizes_under(&out);
            match std::fs::read_to_string(out.join("summary.json")) {
                // The old run, whole: nothing of it is gone.
                Ok(_) if summary(&out)["scenario_hash"] == old_hash => {
                    assert_eq!(now, old, "{what}: the old run's summary with files gone");
                    assert_eq!(summary(&out)["status"], "completed", "{what}");
                    if message.contains("removing the old results") {
                        assert!(
                            message.contains("before any of the old results"),
                            "{message}"
                        );
                    }
                }
                // The new run's own summary: the old files are all gone.
                Ok(_) => {
                    assert!(
                        now.iter().all(|(f, _)| !f.starts_with("vtk/frame")),
                        "{what}: {now:?}"
                    );
                    assert_ne!(summary(&out)["status"], "running", "{what}");
                }
                // No summary: clearly no run, and both commands that read one say why.
                Err(_) => {
                    mid_way += 1;
                    assert!(
                        message.contains("while removing the old results")
                            && message.contains("now holds no complete run")
                            && message.contains("run the same command again"),
                        "{what}: {message}"
                    );
                    let plot = run(&["plot", o]);
                    let resume = run(&["run", "--resume", o]);
                    for (refused, command) in [(&plot, "plot"), (&resume, "--resume")] {
                        assert_eq!(refused.status.code(), Some(2), "{what}: {command}");
                        // Not the advice for a run's start: this resolved scenario is
                        // the old run's (hostile trial 27b).
                        assert!(
                            stderr(refused).contains("holds no complete run")
                                && !stderr(refused).contains("alone runs"),
                            "{what}: {command}: {}",
                            stderr(refused)
                        );
                    }
                }
            }
            // Every file left is recorded, or the user's (intact).
            let recorded = recorded(&out);
            for (file, _) in &now {
                assert!(
                    file.starts_with(".springnet-manifest")
                        || recorded.contains(file)
                        || file == "vtk/mine.txt"
                        || file == "notes.txt",
                    "{what}: {file} is neither recorded nor the user's"
                );
            }
            assert_eq!(
                std::fs::read_to_string(out.join("vtk/mine.txt")).unwrap(),
                "mine"
            );
            assert_eq!(
                std::fs::read_to_string(out.join("notes.txt")).unwrap(),
                "notes"
            );
            // The folder is still usable: the same --force clears what is left and runs.
            let again = run(&force);
            assert!(again.status.success(), "{what}: {}", stderr(&again));
            assert!(!out.join("run.pvd").exists());
            assert_eq!(summary(&out)["status"], "completed");
        }
    }
    // The cleanup takes tens of ms: some signals must have landed inside it.
    assert!(
        mid_way > 0,
        "no signal came while the old files were removed"
    );
}

#[test]
fn an_output_folder_swapped_during_a_run_is_never_written_through() {
    // The folder itself (an ancestor of vtk/frame_….vtp), not only vtk/, is swapped:
    // for a link to a folder that has a vtk/ of its own, and for a new folder.
    for swap in ["link", "folder"] {
        let base = common::fresh_dir(&format!("trust-swap-out-{swap}"));
        let out = base.join("out");
        let elsewhere = base.join("elsewhere");
        std::fs::create_dir_all(elsewhere.join("vtk")).unwrap();
        let child = start_and_wait_for_rows(&case_args(&["--vtk"]), &out, 5, Stdio::piped());
        let moved = base.join("moved");
        std::fs::rename(&out, &moved).unwrap();
        match swap {
            "link" => std::os::unix::fs::symlink(&elsewhere, &out).unwrap(),
            _ => std::fs::create_dir_all(out.join("vtk")).unwrap(),
        }
        let output = child.wait_with_output().unwrap();
        let message = stderr(&output);
        assert!(!output.status.success(), "{swap}: the run fails: {message}");
        assert!(
            message.contains("is no longer the output folder"),
            "{swap}: {message}"
        );
        assert!(!message.contains("panicked"), "{message}");
        let written_elsewhere = match swap {
            "link" => files_under(&elsewhere),
            _ => files_under(&out),
        };
        assert!(
            written_elsewhere.is_empty(),
            "{swap}: written through the swap: {written_elsewhere:?}"
        );
        // What was written before the swap is in the folder that was moved.
        assert!(moved.join("vtk").read_dir().unwrap().count() >= 4, "{swap}");
        assert!(common::lines(&moved.join("trajectory.csv")) >= 5, "{swap}");
    }
}

/// A resume whose point is the initial frame — stopped before the first step, or cut back
/// to the first checkpoint of a run that reuses factorisations — starts afresh: the files
/// equal an uninterrupted run's, with t = 0 once (it was kept twice before).
#[test]
fn a_resume_cut_back_to_the_initial_frame_keeps_it_once() {
    let dir = common::fresh_dir("resume-initial-frame");
    let b = common::homework_b_scenario();
    let whole = dir.join("whole");
    let cut = dir.join("cut");
    let args = |out: &Path| {
        vec![
            "run".to_string(),
            b.clone(),
            "--t-end".into(),
            "1".into(),
            "--no-plots".into(),
            "--reuse-factorization".into(),
            "always".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    let status = springnet().args(args(&whole)).output().unwrap();
    assert!(status.status.success(), "{status:?}");
    // The run as a kill after step 3 leaves it: frames 0..=3 on disk, "interrupted".
    std::fs::create_dir_all(&cut).unwrap();
    for name in ["trajectory.csv", "velocity.csv", "energy.csv"] {
        let text = std::fs::read_to_string(whole.join(name)).unwrap();
        let head: String = text.lines().take(5).map(|l| format!("{l}\n")).collect();
        std::fs::write(cut.join(name), head).unwrap();
    }
    for name in ["scenario.resolved.toml", ".springnet-manifest"] {
        std::fs::copy(whole.join(name), cut.join(name)).unwrap();
    }
    let summary = std::fs::read_to_string(whole.join("summary.json")).unwrap();
    std::fs::write(
        cut.join("summary.json"),
        summary.replace("\"status\": \"completed\"", "\"status\": \"interrupted\""),
    )
    .unwrap();
    let resumed = springnet()
        .args(["run", "--resume", cut.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(resumed.status.success(), "{resumed:?}");
    for name in ["trajectory.csv", "velocity.csv", "energy.csv"] {
        assert_eq!(
            std::fs::read(whole.join(name)).unwrap(),
            std::fs::read(cut.join(name)).unwrap(),
            "{name} differs from the uninterrupted run's"
        );
    }
}

#[test]
fn resume_of_a_missing_path_an_empty_folder_or_a_file_says_which() {
    // Hostile trial 3, D6: each said "without a scenario file, give --nodes …".
    let parent = common::fresh_dir("trust-resume-nothing");
    let empty = parent.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let file = parent.join("a-file");
    std::fs::write(&file, "mine").unwrap();
    for (path, says) in [
        (parent.join("missing"), "does not exist"),
        (empty, "holds no springnet run"),
        (file, "is not a folder"),
    ] {
        let refused = run(&["run", "--resume", path.to_str().unwrap()]);
        assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
        assert!(stderr(&refused).contains(says), "{}", stderr(&refused));
        assert!(
            !stderr(&refused).contains("--nodes"),
            "{}",
            stderr(&refused)
        );
    }
}

/// `--resume` of a complete run takes no step and leaves its counts as they were (they
/// were set to those of the resume, 0 Newton iterations and a wall time of microseconds).
#[test]
fn resuming_a_complete_run_keeps_its_counts() {
    let out = common::fresh_dir("trust-resume-complete");
    let b = common::homework_b_scenario();
    let output = run(&["run", &b, "--no-plots", "--out", out.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let before = summary(&out);
    assert!(before["newton_iterations"]["total"].as_u64().unwrap() >= 1000);
    let output = run(&["run", "--resume", out.to_str().unwrap(), "--no-plots"]);
    assert!(output.status.success(), "{}", stderr(&output));
    // Nothing was cut, and the line says so (it listed "torn lines" after "0 bytes cut":
    // newcomer trial 7).
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("  resumed from step 1000 (t = 100 s; 1001 frames kept, nothing cut)"),
        "{stdout}"
    );
    let after = summary(&out);
    assert_eq!(after["resumed_from"]["step"], before["steps"]);
    assert_eq!(after["newton_iterations"], before["newton_iterations"]);
    assert_eq!(after["halving"], before["halving"]);
    let (then, now) = (
        before["wall_seconds"].as_f64().unwrap(),
        after["wall_seconds"].as_f64().unwrap(),
    );
    assert!(now >= then && now < then + 0.5, "{then} s, then {now} s");
}

/// The watchdog ending a `--resume` before its first step (no grace, a signal as it sets
/// up) leaves the folder's summary as the earlier process wrote it: its steps, frames and
/// counts are what the next resume takes up (hostile trial 8: it was overwritten with 0
/// steps and 0 frames).
#[test]
fn a_resume_stopped_before_its_first_step_leaves_the_earlier_summary() {
    let dir = common::fresh_dir("trust-resume-setup");
    // Over 20,000 free DOFs: its reference is solved before the first step, a wait of
    // a good part of a second that the signal falls in.
    // 200 steps, 12 of them waited for: 201 frames of 24,200 numbers are 78 MB by the
    // disk check's count (t = 20 s asked for 775 MB, refused on a fuller disk).
    let scenario = shear_sheet_110(&dir, "2");
    let out = dir.join("out");
    let args = [scenario.to_str().unwrap(), "--no-plots"];
    let child = common::wait_for_rows(springnet(), &args, &out, 12, Stdio::piped());
    // SAFETY: kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(130), "{}", stderr(&output));
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let (mut child, entered, reader) = spawn_watching_phase(
        &["run", "--resume", out.to_str().unwrap(), "--no-plots"],
        "0",
        "reference",
    );
    entered
        .recv_timeout(Duration::from_secs(60))
        .expect("the resume enters the reference phase");
    // SAFETY: kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let status = child.wait().unwrap();
    let said = reader.join().unwrap();
    assert_eq!(status.code(), Some(130), "{said}");
    if said.contains("phase stepping") {
        return; // the set-up was over before the signal: nothing to check here
    }
    assert_eq!(
        std::fs::read(out.join("summary.json")).unwrap(),
        before,
        "{said}"
    );
}

/// Hostile trial 27: a `kill -9` in a run's set-up (here in its wait for the reference
/// equilibrium, before the first step: over 20,000 free DOFs) leaves its resolved
/// scenario and no `summary.json`, seconds long on a large network. `--resume OUT`
/// alone refused that folder, advising a scenario file that a flags-only run has not.
/// It now runs it again from t = 0 and says so; other settings are still refused.
#[test]
fn a_run_killed_in_its_set_up_is_resumed_from_the_start() {
    let dir = common::fresh_dir("trust-killed-set-up");
    let scenario = shear_sheet_110(&dir, "0.03");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    let args = |out: &Path| {
        [
            "run",
            scenario.to_str().unwrap(),
            "--no-plots",
            "--out",
            out.to_str().unwrap(),
        ]
        .map(String::from)
    };
    let done = run(&args(&whole).each_ref().map(String::as_str));
    assert!(done.status.success(), "{}", stderr(&done));

    let (mut child, entered, reader) = spawn_watching_phase(
        &args(&killed).each_ref().map(String::as_str),
        "0",
        "reference",
    );
    entered
        .recv_timeout(Duration::from_secs(60))
        .expect("the run enters the reference phase");
    child.kill().unwrap();
    child.wait().unwrap();
    let said = reader.join().unwrap();
    if said.contains("phase stepping") || killed.join("summary.json").exists() {
        return; // the set-up was over before the kill: nothing to check here
    }
    assert!(killed.join("scenario.resolved.toml").is_file(), "{said}");

    // Other settings: refused, each difference named (hostile trial 27b).
    let other = run(&["run", "--resume", killed.to_str().unwrap(), "--dt", "0.005"]);
    assert_eq!(other.status.code(), Some(2), "{}", stderr(&other));
    assert!(
        stderr(&other).contains("holds the start of another run, stopped before it saved")
            && stderr(&other).contains("`--dt 0.005`, but the run in")
            && stderr(&other).contains("alone runs that run's own scenario"),
        "{}",
        stderr(&other)
    );
    let resumed = run(&["run", "--resume", killed.to_str().unwrap(), "--no-plots"]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    let report = String::from_utf8_lossy(&resumed.stdout);
    assert!(
        report.contains("resumed from the start: the folder held nothing past t = 0"),
        "{report}"
    );
    for file in ["trajectory.csv", "velocity.csv", "energy.csv"] {
        assert_eq!(
            std::fs::read(whole.join(file)).unwrap(),
            std::fs::read(killed.join(file)).unwrap(),
            "{file} differs from the run never stopped"
        );
    }
    let after = summary(&killed);
    assert_eq!(after["status"], "completed");
    assert_eq!(after["scenario_hash"], summary(&whole)["scenario_hash"]);

    // The same command again (no --resume) takes such a start as a rerun takes its
    // results (hostile trial 27b: "files that are not this scenario's results").
    std::fs::remove_file(killed.join("summary.json")).unwrap();
    let manifest = killed.join(".springnet-manifest");
    let record = std::fs::read_to_string(&manifest).unwrap();
    let started: String = record
        .lines()
        .filter(|l| !l.contains("summary.json"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&manifest, started).unwrap();
    let again = run(&args(&killed).each_ref().map(String::as_str));
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(
        std::fs::read(whole.join("trajectory.csv")).unwrap(),
        std::fs::read(killed.join("trajectory.csv")).unwrap()
    );
}

/// A 110 × 110 shear sheet generated in `dir/sheet` to end at `t_end` (s): over 20,000
/// free DOFs, so its reference equilibrium is solved before the first step, a wait of a
/// good part of a second that a signal can fall in. Returns its scenario file.
fn shear_sheet_110(dir: &Path, t_end: &str) -> PathBuf {
    let sheet = dir.join("sheet");
    let output = run(&[
        "generate",
        "sheet",
        "--nx",
        "110",
        "--ny",
        "110",
        "--shear",
        "--t-end",
        t_end,
        "--out",
        sheet.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    sheet.join("scenario.toml")
}

/// Hostile trial 27c: a rerun (no --force) stopped while it removed its own old results
/// said "run the same command again", and the same command was then refused ("files
/// that are not this scenario's results"). It now runs.
#[test]
fn a_rerun_stopped_in_its_cleanup_runs_when_given_again() {
    let dir = common::fresh_dir("trust-rerun-cleanup");
    let sheet = dir.join("sheet");
    let output = run(&[
        "generate",
        "sheet",
        "--nx",
        "4",
        "--ny",
        "4",
        "--out",
        sheet.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let scenario = sheet.join("scenario.toml");
    let out = dir.join("out");
    // 5,001 VTK frames: a cleanup long enough for the signal to fall in.
    let args: Vec<&str> = vec![
        "run",
        scenario.to_str().unwrap(),
        "--method",
        "verlet",
        "--dt",
        "0.001",
        "--t-end",
        "5",
        "--vtk",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ];
    let first = run(&args);
    assert!(first.status.success(), "{}", stderr(&first));
    let whole = std::fs::read(out.join("trajectory.csv")).unwrap();
    let (mut child, entered, reader) = spawn_watching_phase(&args[..], "1000", "clearing");
    entered
        .recv_timeout(Duration::from_secs(60))
        .expect("the rerun enters the clearing phase");
    std::thread::sleep(Duration::from_millis(5));
    // SAFETY: kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    child.wait().unwrap();
    let said = reader.join().unwrap();
    if out.join("summary.json").exists() {
        return; // stopped before or after the removal: nothing to check here
    }
    assert!(said.contains("run the same command again"), "{said}");
    let again = run(&args);
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), whole);
    assert_eq!(summary(&out)["status"], "completed");
}

/// Where resume meets factorisation reuse: a run that reuses factorisations resumes
/// from its last checkpoint (kept frames at least 10 steps apart), so one stopped after 5
/// steps starts over from t = 0. That resume said nothing of it (hostile trial 27, item
/// 8); it now says so, and the files are those of the run never stopped.
#[test]
fn a_reusing_run_stopped_before_its_first_checkpoint_says_it_starts_over() {
    let out = common::fresh_dir("trust-reuse-start").join("out");
    let b = common::homework_b_scenario();
    let args = [
        "run",
        b.as_str(),
        "--method",
        "newmark",
        "--reuse-factorization",
        "always",
        "--t-end",
        "0.5",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ];
    let done = run(&args);
    assert!(done.status.success(), "{}", stderr(&done));
    let whole = std::fs::read(out.join("trajectory.csv")).unwrap();
    // What a SIGINT after step 5 leaves: every frame, the summary marked interrupted.
    let path = out.join("summary.json");
    let mut record = summary(&out);
    record["status"] = Value::from("interrupted");
    std::fs::write(&path, record.to_string()).unwrap();
    let resumed = run(&["run", "--resume", out.to_str().unwrap(), "--no-plots"]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));
    let report = String::from_utf8_lossy(&resumed.stdout);
    assert!(
        report.contains("resumed from the start: the folder held nothing past t = 0"),
        "{report}"
    );
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), whole);
    assert_eq!(summary(&out)["status"], "completed");
}
