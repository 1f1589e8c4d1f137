//! Robustness with the real binary: step halving, kill -9 and SIGINT followed by
//! `--resume` (byte-identical to an uninterrupted run), overwrite protection and
//! determinism.

mod common;

use common::{
    homework_b_scenario, lines, springnet as run, springnet_command as springnet,
    start_and_wait_for_rows, summary,
};

use springnet::io::scenario::Scenario;
use springnet::runner::run_scenario;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const RESULTS: [&str; 3] = ["trajectory.csv", "velocity.csv", "energy.csv"];

/// Runs `args` uninterrupted into one folder and, into another, kills it with SIGKILL
/// after `rows` rows, tears the last line, resumes, and checks the files are identical.
fn kill_and_resume_matches_an_uninterrupted_run(name: &str, args: &[&str], rows: usize) {
    let whole = common::fresh_dir(&format!("whole-{name}"));
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", whole.to_str().unwrap()]);
    let output = run(&all);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );

    let killed = common::fresh_dir(&format!("killed-{name}"));
    let mut child = start_and_wait_for_rows(args, &killed, rows, Stdio::null());
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert_eq!(
        summary(&killed)["status"],
        "running",
        "{name}: killed mid-run"
    );
    // Whatever the kill left, add a torn line as a crash mid-write would.
    let trajectory = killed.join("trajectory.csv");
    let mut torn = std::fs::read(&trajectory).unwrap();
    torn.extend_from_slice(b"3.14159,0.0,0.");
    std::fs::write(&trajectory, torn).unwrap();

    let mut resume = vec!["run"];
    resume.extend_from_slice(args);
    resume.extend_from_slice(&["--resume", killed.to_str().unwrap()]);
    let output = run(&resume);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let s = summary(&killed);
    assert_eq!(s["status"], "completed");
    assert!(
        s["resumed_from"]["bytes_cut"].as_u64().unwrap() >= 14,
        "{s}"
    );
    assert!(s["resumed_from"]["step"].as_u64().unwrap() > 0);
    for file in RESULTS {
        let (a, b) = (
            std::fs::read(whole.join(file)).unwrap(),
            std::fs::read(killed.join(file)).unwrap(),
        );
        assert!(a == b, "{name}: {file} differs after kill -9 and --resume");
    }
    assert_eq!(s["frames"], summary(&whole)["frames"]);
}

#[test]
fn implicit_euler_resumes_byte_identically_after_kill_9() {
    let args = [
        &homework_b_scenario(),
        "--dt",
        "1e-5",
        "--t-end",
        "20",
        "--every",
        "100",
    ];
    kill_and_resume_matches_an_uninterrupted_run("implicit-euler", &args, 2000);
}

#[test]
fn damped_newmark_resumes_byte_identically_after_kill_9() {
    let args = [
        &homework_b_scenario(),
        "--method",
        "newmark",
        "--damping",
        "0.3",
        "--dt",
        "1e-5",
        "--t-end",
        "20",
        "--every",
        "100",
    ];
    kill_and_resume_matches_an_uninterrupted_run("newmark", &args, 2000);
}

#[test]
fn verlet_resumes_byte_identically_after_kill_9() {
    let args = [
        &homework_b_scenario(),
        "--method",
        "verlet",
        "--dt",
        "1e-7",
        "--t-end",
        "2",
        "--every",
        "10000",
    ];
    kill_and_resume_matches_an_uninterrupted_run("verlet", &args, 200);
}

#[test]
fn sigint_finishes_the_step_records_interrupted_and_exits_130() {
    interrupted_by("INT");
}

#[test]
fn sigterm_finishes_the_step_records_interrupted_and_exits_130() {
    interrupted_by("TERM");
}

/// Sends `signal` to a run part-way, checks what it left, and resumes it to the end.
fn interrupted_by(signal: &str) {
    let out = common::fresh_dir(&format!("signal-{signal}"));
    let args = [
        &homework_b_scenario(),
        "--method",
        "symplectic-euler",
        "--dt",
        "1e-7",
        "--t-end",
        "2",
        "--every",
        "10000",
    ];
    let child = start_and_wait_for_rows(&args, &out, 100, Stdio::null());
    let status = Command::new("sh")
        .args(["-c", &format!("kill -{signal} {}", child.id())])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(130));
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    assert!(s["error"]
        .as_str()
        .unwrap()
        .starts_with("interrupted after step"));
    // Every row on disk is complete, and every file has the same frames.
    let rows = lines(&out.join("trajectory.csv"));
    for file in RESULTS {
        let bytes = std::fs::read(out.join(file)).unwrap();
        assert_eq!(bytes.last(), Some(&b'\n'), "{file}");
        assert_eq!(lines(&out.join(file)), rows, "{file}");
    }
    // ... and it resumes to the end.
    let mut resume = vec!["run"];
    resume.extend_from_slice(&args);
    resume.extend_from_slice(&["--resume", out.to_str().unwrap()]);
    assert!(run(&resume).status.success());
    assert_eq!(summary(&out)["status"], "completed");
    assert_eq!(lines(&out.join("trajectory.csv")), 2001 + 1);
}

/// A copy of network (b) whose springs file is changed.
fn other_network() -> PathBuf {
    let dir = common::fresh_dir("other-network");
    for f in ["nodes.txt", "scenario.toml"] {
        std::fs::copy(common::example("homework-b").join(f), dir.join(f)).unwrap();
    }
    std::fs::write(
        dir.join("springs.txt"),
        "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 6\n",
    )
    .unwrap();
    dir.join("scenario.toml")
}

#[test]
fn results_of_another_scenario_are_never_overwritten_without_force() {
    let out = common::fresh_dir("overwrite");
    let out_s = out.to_str().unwrap();
    let b = homework_b_scenario();
    let other = other_network();
    let other_s = other.to_str().unwrap();
    assert!(run(&["run", &b, "--out", out_s, "--t-end", "1"])
        .status
        .success());
    let before = std::fs::read(out.join("trajectory.csv")).unwrap();
    // The same scenario again: fine.
    assert!(run(&["run", &b, "--out", out_s, "--t-end", "1"])
        .status
        .success());
    // Another one: refused, nothing touched.
    let refused = run(&["run", other_s, "--out", out_s, "--t-end", "1"]);
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("different scenario") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), before);
    // A different end time is a different scenario too.
    assert_eq!(
        run(&["run", &b, "--out", out_s, "--t-end", "2"])
            .status
            .code(),
        Some(2)
    );
    // --force overwrites.
    assert!(
        run(&["run", other_s, "--out", out_s, "--t-end", "1", "--force"])
            .status
            .success()
    );
    assert_ne!(std::fs::read(out.join("trajectory.csv")).unwrap(), before);
    // A folder with files that are not springnet's results is refused as well.
    let foreign = common::fresh_dir("foreign");
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let f = foreign.to_str().unwrap();
    let refused = run(&["run", &b, "--out", f]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("not this scenario's results"));
    assert!(run(&["run", &b, "--out", f, "--force", "--t-end", "1"])
        .status
        .success());
    assert_eq!(
        std::fs::read_to_string(foreign.join("notes.txt")).unwrap(),
        "mine"
    );
}

#[test]
fn resume_refuses_another_scenario_and_an_empty_folder() {
    let out = common::fresh_dir("resume-refuses");
    let out_s = out.to_str().unwrap();
    assert!(run(&[
        "run",
        &homework_b_scenario(),
        "--out",
        out_s,
        "--t-end",
        "1"
    ])
    .status
    .success());
    let other = other_network();
    let refused = run(&[
        "run",
        other.to_str().unwrap(),
        "--t-end",
        "1",
        "--resume",
        out_s,
    ]);
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("different scenario or different input files"),
        "{stderr}"
    );
    let empty = common::fresh_dir("resume-empty");
    let refused = run(&[
        "run",
        &homework_b_scenario(),
        "--resume",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("nothing to resume"));
}

#[test]
fn output_is_byte_identical_across_runs_and_thread_counts() {
    let b = homework_b_scenario();
    for method in ["implicit-euler", "newmark", "verlet"] {
        let mut outputs = Vec::new();
        for threads in ["1", "2", "2"] {
            let out = common::fresh_dir(&format!("determinism-{method}-{}", outputs.len()));
            let status = springnet()
                .args(["run", &b, "--method", method, "--dt", "0.01", "--out"])
                .arg(&out)
                .env("RAYON_NUM_THREADS", threads)
                .output()
                .unwrap()
                .status;
            assert!(status.success());
            outputs.push(RESULTS.map(|f| std::fs::read(out.join(f)).unwrap()));
        }
        assert!(outputs.windows(2).all(|w| w[0] == w[1]), "{method}");
    }
}

#[test]
fn a_step_that_fails_is_halved_until_it_converges_and_agrees_with_small_steps() {
    // A stiff chain (k = 1e4 N, 100 kg nodes, ω = 10 rad/s) between two fixed ends,
    // released horizontally: at Δt = 10 s the first step must stretch the springs by
    // about 11 % from a start with no stiffness across them, which Newton does not
    // manage within 4 iterations.
    let case = |name: &str, dt: &str| {
        common::write_case(
            name,
            "0 0\n1 0\n2 0\n3 0\n4 0\n",
            "0 1 1e4\n1 2 1e4\n2 3 1e4\n3 4 1e4\n",
            "fixed = [0, 4]\nmass = 100.0\n[integrator]\nmax_iterations = 4\ntolerance = 1e-9",
            &format!("dt = {dt}\nend = 200"),
        )
    };
    let large = case("halving-large", "10");
    let run_of = |path: &Path| {
        let scenario = Scenario::from_file(path).unwrap();
        run_scenario(&scenario, &path.parent().unwrap().join("out")).unwrap()
    };
    let halved = run_of(&large);
    assert_eq!(
        halved.summary.status,
        springnet::RunStatus::Completed,
        "{:?}",
        halved.summary.error
    );
    let halving = halved.summary.halving.clone().unwrap();
    assert!(halving.steps_halved >= 1, "{halving:?}");
    let smallest = halving.smallest_dt.unwrap();
    assert!((10.0 / 256.0..10.0).contains(&smallest), "{smallest}");
    // Without halving the same scenario stops at step 1.
    let mut strict = Scenario::from_file(&large).unwrap();
    strict.integrator.max_halvings = 0;
    let stopped = run_scenario(&strict, &common::fresh_dir("halving-none")).unwrap();
    assert_eq!(stopped.summary.status, springnet::RunStatus::Failed);
    let message = stopped.summary.error.unwrap();
    assert!(message.contains("residual history"), "{message}");
    assert!(message.contains("likely cause"), "{message}");
    // The halved run settles where a run at Δt = 0.1 s settles (the static equilibrium).
    let small = run_of(&case("halving-small", "0.1"));
    for (a, b) in halved
        .summary
        .final_state
        .positions
        .iter()
        .flatten()
        .zip(small.summary.final_state.positions.iter().flatten())
    {
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
}

#[test]
fn resuming_a_finished_run_on_an_uneven_grid_changes_nothing() {
    // dt = 0.3 s to 1 s: the shortened last step ends at t = 1, off the k·dt grid.
    let out = common::fresh_dir("resume-uneven");
    let o = out.to_str().unwrap();
    let b = homework_b_scenario();
    assert!(run(&["run", &b, "--dt", "0.3", "--t-end", "1", "--out", o])
        .status
        .success());
    let before = RESULTS.map(|f| std::fs::read(out.join(f)).unwrap());
    let resumed = run(&["run", &b, "--dt", "0.3", "--t-end", "1", "--resume", o]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(summary(&out)["resumed_from"]["step"], 4);
    assert_eq!(summary(&out)["status"], "completed");
    assert!(RESULTS.map(|f| std::fs::read(out.join(f)).unwrap()) == before);
    // And it says so (newcomer trial 4: it "resumed" in silence).
    let said = String::from_utf8_lossy(&resumed.stdout);
    assert!(
        said.contains("the run was already complete: no step was left to take"),
        "{said}"
    );
}

#[test]
fn parallel_spring_forces_are_bit_identical_for_any_thread_count() {
    use springnet::physics::assembly::{add_elastic_gradient, ParallelGradient};
    let network = springnet::generate::hanging_sheet(120, 120, 0.01, 1e3).unwrap();
    // A stretched, irregular state.
    let x: Vec<f64> = network
        .initial_positions()
        .iter()
        .enumerate()
        .map(|(k, v)| v + 1e-3 * ((k * 7919) % 13) as f64)
        .collect();
    let mut serial = vec![0.0; network.dof_count()];
    add_elastic_gradient(&network, &x, &mut serial);
    let mut results = Vec::new();
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let mut parallel = vec![f64::NAN; network.dof_count()];
        let mut forces = ParallelGradient::new(&network);
        pool.install(|| forces.compute(&network, &x, &mut parallel));
        results.push(parallel);
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&results[0]), bits(&results[1]), "1 vs 2 threads");
    assert_eq!(bits(&results[0]), bits(&results[2]), "1 vs 3 threads");
    // The same gradient as the serial sum, up to the order of the additions.
    for (p, s) in results[0].iter().zip(&serial) {
        assert!((p - s).abs() <= 1e-9 * (1.0 + s.abs()), "{p} vs {s}");
    }
}

/// Hostile trial 5, N3: `--resume` of a run that had diverged carried on from its last
/// frame, appended frames and diverged again (each `--resume` added more). A failed run
/// is refused, naming its error.
#[test]
fn a_run_that_failed_is_not_resumed() {
    let out = common::fresh_dir("resume-failed");
    let o = out.to_str().unwrap();
    let b = homework_b_scenario();
    let failed = run(&["run", &b, "--method", "verlet", "--dt", "0.4", "--out", o]);
    assert_eq!(failed.status.code(), Some(1));
    assert_eq!(summary(&out)["status"], "failed");
    let before = std::fs::read(out.join("trajectory.csv")).unwrap();
    let resumed = run(&["run", "--resume", o]);
    let message = String::from_utf8_lossy(&resumed.stderr);
    assert_eq!(resumed.status.code(), Some(2), "{message}");
    assert!(
        message.contains("the run here failed") && message.contains("diverged"),
        "{message}"
    );
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), before);
}
