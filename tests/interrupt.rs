//! SIGINT and SIGTERM are honoured in every phase (issue 11, part 5): a real child
//! process is signalled once it has entered the phase (it says so on stderr with
//! `SPRINGNET_PHASES=1`), and the time to its exit is bounded. One table of phases
//! ([`CASES`]) is run twice: with the default grace of the watchdog (0.5 s: a process
//! that has not reached a check by then ends itself), and with none, so that the
//! watchdog's own stop is what is checked. The bound is generous ([`BOUND`]) for a
//! loaded CI machine; the note of issue 11 gives the medians measured.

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
/// (`libc::SIGINT` or `SIGTERM`) and waits for the exit; `grace` is the watchdog's
/// (`SPRINGNET_STOP_GRACE_MS`), if given.
fn stop_in_phase(
    args: &[&str],
    phase: &str,
    delay: Duration,
    signal: i32,
    grace: Option<&str>,
) -> Stopped {
    let _alone = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let mut command = springnet_command();
    if let Some(grace) = grace {
        command.env("SPRINGNET_STOP_GRACE_MS", grace);
    }
    let mut child = command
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

fn run_args(scenario: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut args = vec!["run", s(scenario), "--out", s(out), "--quiet"];
    args.extend_from_slice(extra);
    args.into_iter().map(str::to_owned).collect()
}

/// One phase of the table: the command, where and how it is signalled, and what it
/// must have left behind.
struct Case {
    /// Also the test folder's name.
    name: &'static str,
    /// The arguments of `springnet`, given the case's fresh output folder.
    args: fn(&Path) -> Vec<String>,
    /// The phase (`SPRINGNET_PHASES=1`) in which the signal is sent, after `delay`.
    phase: &'static str,
    delay: Duration,
    signal: i32,
    /// What must hold afterwards (exit code 130 within [`BOUND`] is checked for all).
    check: fn(&Path, &Stopped),
}

/// The phases of issue 11, part 5: reading, the reference equilibrium, a Newton solve,
/// a static solve, writing frames, a run's plots, `plot`, `animate`, `info`.
const CASES: [Case; 9] = [
    Case {
        name: "reading",
        args: |out| run_args(&sheet(700), out, &[]),
        phase: "reading",
        delay: Duration::ZERO,
        signal: libc::SIGINT,
        check: |out, stopped| {
            assert!(
                stopped.stderr.contains("interrupted (SIGINT or SIGTERM)"),
                "{}",
                stopped.stderr
            );
            assert!(
                !out.join("summary.json").exists(),
                "nothing was computed, so nothing is written"
            );
        },
    },
    Case {
        // The case: SIGINT during the pre-run solve of a 250 × 250 sheet took 74 s.
        name: "reference",
        args: |out| run_args(&sheet(250), out, &[]),
        phase: "reference",
        delay: Duration::from_millis(300),
        signal: libc::SIGINT,
        check: |out, _| {
            let record = summary(out);
            assert_eq!(record["status"], "interrupted");
            // The reference is searched for beside the integrator's set-up and the first
            // steps (300 ms in, the 250 × 250 sheet's set-up is still under way here, so
            // no step is taken; a faster machine might take one or two). No frame beyond
            // the steps the summary counts: a header, t = 0 and one frame a step (an
            // orderly stop), or fewer (the watchdog ended the process in a solve, after
            // the header was written or before the file was made).
            let steps = record["steps"].as_u64().unwrap();
            assert!(steps < 10, "the run went on to step {steps}");
            let trajectory = out.join("trajectory.csv");
            if trajectory.exists() {
                let lines = common::lines(&trajectory) as u64;
                assert!(
                    (1..=steps + 2).contains(&lines),
                    "{lines} lines: a header and at most t = 0 and {steps} steps"
                );
            }
        },
    },
    Case {
        name: "newton",
        args: |out| run_args(&sheet(250), out, &["--no-energy", "--no-plots"]),
        phase: "stepping",
        delay: Duration::from_millis(1500),
        signal: libc::SIGTERM,
        check: |out, stopped| {
            let record = summary(out);
            assert_eq!(record["status"], "interrupted");
            let steps = record["steps"].as_u64().unwrap();
            assert!(steps < 100, "the run went on to step {steps}");
            // Every completed step's frame is on disk (every = 1), and `--resume` takes
            // it up.
            assert_eq!(
                common::lines(&out.join("trajectory.csv")) as u64,
                steps + 2,
                "a header, t = 0 and one frame per completed step"
            );
            assert!(stopped
                .stderr
                .contains("continue with: springnet run --resume"));
        },
    },
    Case {
        name: "static",
        args: |out| run_args(&sheet(250), out, &["--method", "static"]),
        phase: "static",
        delay: Duration::from_millis(200),
        signal: libc::SIGINT,
        check: |out, stopped| {
            assert_eq!(summary(out)["status"], "interrupted");
            assert!(
                !stopped.stderr.contains("--resume"),
                "a static solve cannot be resumed: {}",
                stopped.stderr
            );
        },
    },
    Case {
        name: "writing",
        args: |out| {
            run_args(
                &sheet(250),
                out,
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
            )
        },
        phase: "stepping",
        delay: Duration::from_millis(800),
        signal: libc::SIGTERM,
        check: |out, _| {
            let record = summary(out);
            assert_eq!(record["status"], "interrupted");
            let frames = std::fs::read_dir(out.join("vtk")).unwrap().count();
            let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
            assert_eq!(pvd.matches("<DataSet").count(), frames);
            assert_eq!(frames as u64, record["frames"].as_u64().unwrap());
        },
    },
    Case {
        name: "run-plots",
        args: |out| {
            let mut args = run_args(&sheet(250), out, &SHORT_EXPLICIT);
            args.push("--svg".into());
            args
        },
        phase: "plotting",
        // The drawing (PNG and SVG) takes about 0.2 s here (0.7 s before its y(t) lost a
        // search per node): the signal comes well inside it.
        delay: Duration::from_millis(30),
        signal: libc::SIGINT,
        check: |out, stopped| {
            // The results were complete before the drawing started.
            assert_eq!(summary(out)["status"], "completed");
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
        },
    },
    Case {
        name: "plot",
        args: |out| {
            drawn_run(out, false);
            let pictures = contents(&out.join("plots"));
            assert!(pictures.len() >= 12);
            std::fs::write(out.with_extension("before"), format!("{pictures:?}")).unwrap();
            let snapshots = "0,0.0002,0.0004,0.0006,0.0008,0.001";
            ["plot", s(out), "--snapshots", snapshots]
                .map(str::to_owned)
                .to_vec()
        },
        phase: "plotting",
        // The drawing takes about 0.2 s here.
        delay: Duration::from_millis(30),
        signal: libc::SIGTERM,
        check: |out, stopped| {
            assert!(stopped.stderr.contains("no picture was replaced"));
            // Not one picture changed, none was removed, and no staged picture is left.
            let before = std::fs::read_to_string(out.with_extension("before")).unwrap();
            assert_eq!(format!("{:?}", contents(&out.join("plots"))), before);
        },
    },
    Case {
        name: "animate",
        args: |out| {
            drawn_run(out, true);
            let gif = std::fs::read(out.join("animation.gif")).unwrap();
            std::fs::write(out.with_extension("gif-before"), gif).unwrap();
            ["animate", s(out), "--fps", "20", "--seconds", "10"]
                .map(str::to_owned)
                .to_vec()
        },
        phase: "animating",
        delay: Duration::from_millis(300),
        signal: libc::SIGTERM,
        check: |out, _| {
            let before = std::fs::read(out.with_extension("gif-before")).unwrap();
            assert_eq!(std::fs::read(out.join("animation.gif")).unwrap(), before);
            assert!(!out.join(".tmp-animation.gif").exists());
        },
    },
    Case {
        name: "info-spectrum",
        args: |_| ["info", s(&sheet(250))].map(str::to_owned).to_vec(),
        phase: "spectrum",
        delay: Duration::ZERO,
        signal: libc::SIGINT,
        check: |_, _| {},
    },
];

/// A short explicit run of the 250 × 250 sheet, with its plots.
const SHORT_EXPLICIT: [&str; 7] = [
    "--method",
    "symplectic-euler",
    "--dt",
    "1e-4",
    "--t-end",
    "1e-3",
    "--no-energy",
];

/// [`SHORT_EXPLICIT`] into `out`, with its plots as PNG and SVG (and the animation).
fn drawn_run(out: &Path, animation: bool) {
    let mut args = run_args(&sheet(250), out, &SHORT_EXPLICIT);
    args.push("--svg".into());
    if animation {
        args.push("--animate".into());
    }
    let output = springnet_command().args(&args).output().unwrap();
    assert!(output.status.success(), "{output:?}");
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

/// Where the watchdog ended the process, its message names the phase and what in that
/// phase cannot be cut short: a linear solve only where one runs (it said "one linear
/// solve cannot be cut short" while reading too).
fn assert_watchdog_says_what_the_phase_was_doing(stderr: &str, case: &str) {
    use springnet::interrupt::Phase;
    let slow_drawing = stderr.find("; the pictures in progress were still being drawn");
    let Some(at) = stderr.find("; still busy ").or(slow_drawing) else {
        return; // stopped in order, at a check
    };
    let phase = Phase::ALL
        .into_iter()
        .find(|p| stderr[..at].ends_with(&format!("while {}", p.doing())))
        .unwrap_or_else(|| panic!("{case}: no phase named: {stderr}"));
    assert!(
        stderr.contains(&format!("after the signal ({})", phase.uncut())),
        "{case}: {stderr}"
    );
    if slow_drawing.is_some() {
        assert!(
            matches!(phase, Phase::Plotting | Phase::Animating),
            "{case}: {stderr}"
        );
    }
    let solving = matches!(phase, Phase::Reference | Phase::Stepping | Phase::Static);
    assert_eq!(stderr.contains("linear solve"), solving, "{case}: {stderr}");
}

/// Each case of [`CASES`], with `SPRINGNET_STOP_GRACE_MS` set to `grace` where given.
fn run_cases(grace: Option<&str>) {
    for case in &CASES {
        let out = fresh_dir(&format!(
            "interrupt-{}-{}",
            case.name,
            grace.unwrap_or("default")
        ))
        .join("out");
        let args = (case.args)(&out);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let stopped = stop_in_phase(&args, case.phase, case.delay, case.signal, grace);
        eprintln!(
            "case {}: exit {:?} {:.3} s after the signal (grace {})",
            case.name,
            stopped.code,
            stopped.exit_after.as_secs_f64(),
            grace.unwrap_or("default")
        );
        assert_prompt_130(&stopped, case.name);
        assert_watchdog_says_what_the_phase_was_doing(&stopped.stderr, case.name);
        (case.check)(&out, &stopped);
    }
}

#[test]
fn a_signal_in_every_phase_exits_130_promptly_and_keeps_what_was_computed() {
    run_cases(None);
}

#[test]
fn the_watchdog_ending_a_stuck_process_leaves_the_same_files_in_every_phase() {
    // With no grace the watchdog acts at once wherever the process has not reached a
    // check yet: what it leaves must pass the same checks as an orderly stop.
    run_cases(Some("0"));
}

#[test]
fn a_second_signal_ends_the_process_at_once_with_a_line_and_an_interrupted_summary() {
    // Inside a step of a 250 × 250 sheet (one factorisation takes longer than the gap):
    // the first signal waits for a check, the second does not. It used to end the
    // process silently with "status": "running". A first signal that lands just before a
    // check ends the process before the second is sent (it did once in CI): then the
    // case did not happen, and it is tried again, up to three times.
    let _alone = ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let scenario = sheet(250);
    let (out, status, took, message) = (0..3)
        .find_map(|attempt| {
            let out = fresh_dir(&format!("interrupt-twice-{attempt}")).join("out");
            let mut child = springnet_command()
                .args(run_args(&scenario, &out, &["--no-energy"]))
                .env("SPRINGNET_PHASES", "1")
                .env("SPRINGNET_STOP_GRACE_MS", "60000")
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let stderr = child.stderr.take().unwrap();
            let (tell, stepping) = mpsc::channel();
            let reader = std::thread::spawn(move || {
                let mut seen = String::new();
                for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                    if line == "springnet: phase stepping" {
                        let _ = tell.send(());
                    }
                    seen.push_str(&line);
                    seen.push('\n');
                }
                seen
            });
            stepping.recv_timeout(Duration::from_secs(300)).unwrap();
            // Two frames on disk first (the header, t = 0, step 1).
            while common::lines(&out.join("trajectory.csv")) < 3 {
                std::thread::sleep(Duration::from_millis(5));
            }
            let pid = child.id() as i32;
            // SAFETY: kill(2) of our own child; apart, so that they are not merged into
            // one.
            unsafe { libc::kill(pid, libc::SIGINT) };
            std::thread::sleep(Duration::from_millis(30));
            if child.try_wait().unwrap().is_some() {
                eprintln!("attempt {attempt}: the first signal met a check at once");
                reader.join().unwrap();
                return None;
            }
            let signalled = Instant::now();
            unsafe { libc::kill(pid, libc::SIGINT) };
            let status = child.wait().unwrap();
            let took = signalled.elapsed();
            Some((out, status, took, reader.join().unwrap()))
        })
        .expect("in three attempts, a second signal while the first waited for a check");
    eprintln!(
        "second signal: exit {:?} {:.3} s after it",
        status.code(),
        took.as_secs_f64()
    );
    assert_eq!(status.code(), Some(130), "{message}");
    assert!(took < BOUND, "{took:?}");
    assert!(message.contains("springnet: a second signal"), "{message}");
    let summary = summary(&out);
    assert_eq!(summary["status"], "interrupted", "{message}");
    // The summary's last frame is the trajectory's last row.
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let last = rows.last().unwrap()[0];
    assert_eq!(summary["final"]["t"].as_f64().unwrap(), last, "{summary}");
    assert_eq!(
        summary["frames"].as_u64().unwrap() as usize,
        rows.len(),
        "{summary}"
    );
}
