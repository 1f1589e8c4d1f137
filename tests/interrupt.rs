//! SIGINT and SIGTERM are honoured in every phase (issue 11, part 5): a real child
//! process is signalled once it has entered the phase (it says so on stderr with
//! `SPRINGNET_PHASES=1`), and the time to its exit is bounded. The bound is generous
//! ([`BOUND`]): the target is one second on an idle machine, and one Newton iteration
//! (a sparse Cholesky of the 250² sheet) cannot be cut short; the note of issue 11
//! gives the times measured on the shared, loaded machine.

mod common;

use common::{fresh_dir, s, springnet_command, summary};
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long after the signal the process may take to exit.
const BOUND: Duration = Duration::from_secs(10);

/// One signalled child at a time: on a loaded 2-core machine parallel children would
/// time each other.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// A generated shear sheet of `n` × `n` nodes (once per size and test binary).
fn sheet(n: usize) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("interrupt-sheet-{n}"));
    let scenario = dir.join("scenario.toml");
    // The tests of this binary run in parallel: one makes each sheet.
    static MAKING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = MAKING
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if !scenario.exists() {
        let staging = fresh_dir(&format!("interrupt-sheet-{n}-staging"));
        let size = n.to_string();
        let out = springnet_command()
            .args(["generate", "sheet", "--nx", &size, "--ny", &size, "--shear"])
            .args(["--out", s(&staging)])
            .output()
            .unwrap();
        assert!(out.status.success(), "{out:?}");
        std::fs::rename(&staging, &dir).unwrap();
    }
    scenario
}

/// What a signalled child did.
struct Stopped {
    code: Option<i32>,
    /// From the signal to the exit.
    exit_after: Duration,
    stderr: String,
}

/// Runs `springnet ARGS`, waits until it enters `phase`, then `delay`, sends `signal`
/// (`libc::SIGINT` or `SIGTERM`) and waits for the exit.
fn stop_in_phase(args: &[&str], phase: &str, delay: Duration, signal: i32) -> Stopped {
    let _alone = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let mut child = springnet_command()
        .args(args)
        .env("SPRINGNET_PHASES", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (lines, received) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines() {
            let Ok(line) = line else { break };
            if lines.send(line).is_err() {
                break;
            }
        }
    });
    let wanted = format!("springnet: phase {phase}");
    let mut seen = String::new();
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let line = received
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
            .unwrap_or_else(|_| panic!("no phase {phase} in 300 s; stderr so far:\n{seen}"));
        seen.push_str(&line);
        seen.push('\n');
        if line == wanted {
            break;
        }
    }
    std::thread::sleep(delay);
    // SAFETY: a plain kill(2) of our own child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    let signalled = Instant::now();
    let status = child.wait().unwrap();
    let exit_after = signalled.elapsed();
    reader.join().unwrap();
    seen.extend(received.try_iter().map(|line| line + "\n"));
    eprintln!(
        "phase {phase}: exit {:?} {exit_after:?} after the signal",
        status.code()
    );
    Stopped {
        code: status.code(),
        exit_after,
        stderr: seen,
    }
}

/// Exit code 130 within [`BOUND`] of the signal.
fn assert_prompt_130(stopped: &Stopped, what: &str) {
    assert_eq!(stopped.code, Some(130), "{what}:\n{}", stopped.stderr);
    assert!(
        stopped.exit_after < BOUND,
        "{what}: exited {:?} after the signal:\n{}",
        stopped.exit_after,
        stopped.stderr
    );
}

fn run_args<'a>(scenario: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run", s(scenario), "--out", s(out), "--quiet"];
    args.extend_from_slice(extra);
    args
}

#[test]
fn sigint_while_reading_a_large_input_stops_at_once_and_writes_nothing() {
    let scenario = sheet(700);
    let out = fresh_dir("interrupt-reading").join("out");
    let stopped = stop_in_phase(
        &run_args(&scenario, &out, &[]),
        "reading",
        Duration::ZERO,
        libc::SIGINT,
    );
    assert_prompt_130(&stopped, "reading");
    assert!(
        stopped.stderr.contains("interrupted (SIGINT or SIGTERM)"),
        "{}",
        stopped.stderr
    );
    assert!(
        !out.join("summary.json").exists(),
        "nothing was computed, so nothing is written"
    );
}

#[test]
fn sigint_in_the_reference_equilibrium_stops_before_the_first_step() {
    // The case: SIGINT during the pre-run solve of a 250 × 250 sheet took 74 s.
    let scenario = sheet(250);
    let out = fresh_dir("interrupt-reference").join("out");
    let stopped = stop_in_phase(
        &run_args(&scenario, &out, &[]),
        "reference",
        Duration::from_millis(300),
        libc::SIGINT,
    );
    assert_prompt_130(&stopped, "reference equilibrium");
    let record = summary(&out);
    assert_eq!(record["status"], "interrupted");
    assert_eq!(record["steps"], 0);
    // The initial frame is kept, and no step was taken after the signal.
    assert_eq!(common::lines(&out.join("trajectory.csv")), 2);
}

#[test]
fn sigterm_inside_a_newton_solve_of_a_big_sheet_keeps_the_frames_and_resumes() {
    let scenario = sheet(250);
    let out = fresh_dir("interrupt-newton").join("out");
    let stopped = stop_in_phase(
        &run_args(&scenario, &out, &["--no-energy", "--no-plots"]),
        "stepping",
        Duration::from_millis(1500),
        libc::SIGTERM,
    );
    assert_prompt_130(&stopped, "Newton iterations");
    let record = summary(&out);
    assert_eq!(record["status"], "interrupted");
    let steps = record["steps"].as_u64().unwrap();
    assert!(steps < 100, "the run went on to step {steps}");
    // Every completed step's frame is on disk (every = 1), and `--resume` takes it up.
    assert_eq!(
        common::lines(&out.join("trajectory.csv")) as u64,
        steps + 2,
        "a header, t = 0 and one frame per completed step"
    );
    assert!(stopped
        .stderr
        .contains("continue with: springnet run --resume"));
}

#[test]
fn sigint_in_a_static_solve_stops_it() {
    let scenario = sheet(250);
    let out = fresh_dir("interrupt-static").join("out");
    let stopped = stop_in_phase(
        &run_args(&scenario, &out, &["--method", "static"]),
        "static",
        Duration::from_millis(200),
        libc::SIGINT,
    );
    assert_prompt_130(&stopped, "static solve");
    assert_eq!(summary(&out)["status"], "interrupted");
    assert!(
        !stopped.stderr.contains("--resume"),
        "a static solve cannot be resumed: {}",
        stopped.stderr
    );
}

#[test]
fn sigterm_while_writing_vtk_frames_leaves_a_collection_of_the_frames_on_disk() {
    let scenario = sheet(250);
    let out = fresh_dir("interrupt-writing").join("out");
    let stopped = stop_in_phase(
        &run_args(
            &scenario,
            &out,
            &[
                "--method",
                "symplectic-euler",
                "--dt",
                "1e-5",
                "--t-end",
                "0.05",
                "--every",
                "100",
                "--vtk",
                "--no-plots",
            ],
        ),
        "stepping",
        Duration::from_millis(800),
        libc::SIGTERM,
    );
    assert_prompt_130(&stopped, "writing frames");
    let record = summary(&out);
    assert_eq!(record["status"], "interrupted");
    let frames = std::fs::read_dir(out.join("vtk")).unwrap().count();
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), frames);
    assert_eq!(frames as u64, record["frames"].as_u64().unwrap());
}

/// A short explicit run of the 250 × 250 sheet, with its plots (and the animation).
fn drawn_run(name: &str, animation: bool) -> PathBuf {
    let scenario = sheet(250);
    let out = fresh_dir(name).join("out");
    let mut args = run_args(
        &scenario,
        &out,
        &[
            "--method",
            "symplectic-euler",
            "--dt",
            "1e-4",
            "--t-end",
            "1e-3",
            "--no-energy",
            "--svg",
        ],
    );
    if animation {
        args.push("--animate");
    }
    let output = springnet_command().args(&args).output().unwrap();
    assert!(output.status.success(), "{output:?}");
    out
}

/// Every file in `dir` with its bytes.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

#[test]
fn sigterm_while_plotting_keeps_every_earlier_picture() {
    let out = drawn_run("interrupt-plot", false);
    let before = contents(&out.join("plots"));
    assert!(before.len() >= 12);
    let stopped = stop_in_phase(
        &[
            "plot",
            s(&out),
            "--snapshots",
            "0,0.0002,0.0004,0.0006,0.0008,0.001",
        ],
        "plotting",
        Duration::from_millis(300),
        libc::SIGTERM,
    );
    assert_prompt_130(&stopped, "plotting");
    assert!(stopped.stderr.contains("earlier pictures are kept"));
    // Not one picture changed, none was removed, and no staged picture is left.
    assert_eq!(contents(&out.join("plots")), before);
}

#[test]
fn sigint_while_a_run_draws_its_plots_exits_130_with_complete_results() {
    let scenario = sheet(250);
    let out = fresh_dir("interrupt-run-plots").join("out");
    let stopped = stop_in_phase(
        &run_args(
            &scenario,
            &out,
            &[
                "--method",
                "symplectic-euler",
                "--dt",
                "1e-4",
                "--t-end",
                "1e-3",
                "--no-energy",
            ],
        ),
        "plotting",
        Duration::from_millis(200),
        libc::SIGINT,
    );
    assert_prompt_130(&stopped, "a run's plots");
    // The results were complete before the drawing started.
    assert_eq!(summary(&out)["status"], "completed");
    assert!(
        stopped.stderr.contains("springnet plot"),
        "{}",
        stopped.stderr
    );
    let staged = std::fs::read_dir(out.join("plots"))
        .map(|entries| {
            entries
                .flatten()
                .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp-"))
                .count()
        })
        .unwrap_or(0);
    assert_eq!(staged, 0, "no staged picture is left behind");
}

#[test]
fn sigterm_while_animating_keeps_the_earlier_animation() {
    let out = drawn_run("interrupt-animate", true);
    let before = std::fs::read(out.join("animation.gif")).unwrap();
    let stopped = stop_in_phase(
        &["animate", s(&out), "--fps", "20", "--seconds", "10"],
        "animating",
        Duration::from_millis(300),
        libc::SIGTERM,
    );
    assert_prompt_130(&stopped, "animating");
    assert_eq!(std::fs::read(out.join("animation.gif")).unwrap(), before);
    assert!(!out.join(".tmp-animation.gif").exists());
}

#[test]
fn sigint_in_infos_spectrum_exits_at_once() {
    let scenario = sheet(250);
    let stopped = stop_in_phase(
        &["info", s(&scenario)],
        "spectrum",
        Duration::ZERO,
        libc::SIGINT,
    );
    assert_prompt_130(&stopped, "info's spectrum");
}

#[test]
fn a_second_signal_ends_the_process_at_once() {
    let scenario = sheet(250);
    let out = fresh_dir("interrupt-twice").join("out");
    let mut child = springnet_command()
        .args(run_args(&scenario, &out, &["--no-energy"]))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let pid = child.id() as i32;
    // SAFETY: kill(2) of our own child.
    unsafe {
        libc::kill(pid, libc::SIGINT);
        libc::kill(pid, libc::SIGINT);
    }
    let signalled = Instant::now();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(signalled.elapsed() < BOUND);
}
