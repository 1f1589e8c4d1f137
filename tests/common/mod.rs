//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod case;
pub mod pictures;
pub mod resume;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `springnet` binary, ready for arguments.
pub fn springnet_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_springnet"))
}

/// Runs `springnet ARGS` to its end.
pub fn springnet(args: &[&str]) -> Output {
    springnet_command()
        .args(args)
        .output()
        .expect("run springnet")
}

/// Insists that `output` is a success; its stdout.
pub fn ok(output: Output) -> String {
    assert!(
        output.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Runs `springnet run ARGS --out DIR` into a fresh folder `DIR` named `out_name`.
pub fn run_into(out_name: &str, args: &[&str]) -> (PathBuf, Output) {
    let out = fresh_dir(out_name);
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let output = springnet(&all);
    (out, output)
}

/// Runs like [`run_into`] and insists on success.
pub fn run_ok(out_name: &str, args: &[&str]) -> (PathBuf, Output) {
    let (out, output) = run_into(out_name, args);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    (out, output)
}

/// `DIR/summary.json`, parsed.
pub fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// The path of `examples/homework-b/scenario.toml` (homework network (b)).
pub fn homework_b_scenario() -> String {
    example("homework-b")
        .join("scenario.toml")
        .to_string_lossy()
        .into_owned()
}

/// A path as a command-line argument.
pub fn s(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// A fresh, empty folder under cargo's per-target temporary folder.
pub fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create test folder");
    dir
}

/// Every file directly in `dir` with its bytes, sorted by name: to tell that a folder's
/// pictures were left exactly as they were.
pub fn files_with_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    files.sort();
    files
}

/// Writes `nodes.txt`, `springs.txt` and a `scenario.toml` (with `extra` TOML lines
/// before the `[time]` table) into a fresh folder; returns the scenario path.
pub fn write_case(name: &str, nodes: &str, springs: &str, extra: &str, time: &str) -> PathBuf {
    let dir = fresh_dir(name);
    std::fs::write(dir.join("nodes.txt"), nodes).unwrap();
    std::fs::write(dir.join("springs.txt"), springs).unwrap();
    let scenario = dir.join("scenario.toml");
    std::fs::write(
        &scenario,
        format!("nodes = \"nodes.txt\"\nsprings = \"springs.txt\"\n{extra}\n[time]\n{time}\n"),
    )
    .unwrap();
    scenario
}

/// `springnet generate sheet --nx 3 --ny 3 FLAGS --out OUT`: a generated network small
/// enough for tests of its flags.
pub fn generate_small_sheet(flags: &[&str], out: &Path) -> Output {
    let mut args = vec!["generate", "sheet", "--nx", "3", "--ny", "3"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["--out", s(out)]);
    springnet(&args)
}

/// The shipped example folder `examples/<name>`.
pub fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

/// Reads a CSV file of floats (after its header) as rows.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("read csv");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().expect("float"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// Newton settings with the default iteration limit and `tolerance` (N).
pub fn newton_tolerance(tolerance: f64) -> springnet::solve::NewtonSettings {
    springnet::solve::NewtonSettings {
        tolerance,
        ..Default::default()
    }
}

/// Implicit Euler set up for `network`, and the network at rest at t = 0.
pub fn implicit_euler_at_rest(
    network: &springnet::Network,
    settings: springnet::solve::NewtonSettings,
) -> (springnet::integrate::ImplicitEuler, springnet::State) {
    let euler = springnet::integrate::ImplicitEuler::try_new(network, settings).expect("solver");
    (euler, springnet::State::at_rest(network))
}

/// The number of lines in `path` (0 when it does not exist yet).
pub fn lines(path: &Path) -> usize {
    std::fs::read(path).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

/// Starts `springnet run ARGS --out DIR` (its stderr to `stderr`) and waits until
/// `trajectory.csv` has `rows` lines, the header included; returns the child, still running.
pub fn start_and_wait_for_rows(
    args: &[&str],
    out: &Path,
    rows: usize,
    stderr: std::process::Stdio,
) -> std::process::Child {
    wait_for_rows(springnet_command(), args, out, rows, stderr)
}

/// [`start_and_wait_for_rows`] with `command` (a `springnet` command, its environment
/// set) instead of a plain one.
pub fn wait_for_rows(
    mut command: std::process::Command,
    args: &[&str],
    out: &Path,
    rows: usize,
    stderr: std::process::Stdio,
) -> std::process::Child {
    let mut child = command
        .arg("run")
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap();
    let trajectory = out.join("trajectory.csv");
    while_running(
        &mut child,
        || lines(&trajectory) < rows,
        || format!("{rows} rows"),
    );
    child
}

/// Polls `pending` every 2 ms until it is false, insisting that `child` (a run) is still
/// running meanwhile and that it takes under 120 s; `what` names what is waited for.
fn while_running(
    child: &mut std::process::Child,
    mut pending: impl FnMut() -> bool,
    what: impl Fn() -> String,
) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while pending() {
        assert!(
            std::time::Instant::now() < deadline,
            "no {} in 120 s",
            what()
        );
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before {}, before it could be stopped: make it \
                 longer, or, where it failed, see why (a refusal exits 2)",
                what()
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// The files a run writes one row per kept frame, the header first.
const PER_FRAME_FILES: [&str; 6] = [
    "trajectory.csv",
    "velocity.csv",
    "energy.csv",
    "work.csv",
    "reactions.csv",
    "contacts.csv",
];

/// Waits until every per-frame file of `out` that exists holds `rows` complete lines.
///
/// Large rows reach the disk as they are written, small ones (`energy.csv`, `work.csv`)
/// at the next timed flush (`springnet::io::output::FLUSH_INTERVAL`). A `kill -9` sent
/// on `trajectory.csv`'s rows alone may therefore leave the small files a frame or a
/// checkpoint behind, and `--resume` then rightly starts from an earlier frame (even
/// from t = 0). A test that needs a resume past a given frame waits for this first.
pub fn wait_for_rows_in_every_file(child: &mut std::process::Child, out: &Path, rows: usize) {
    let short = || {
        PER_FRAME_FILES.iter().find(|file| {
            let path = out.join(file);
            path.exists() && lines(&path) < rows
        })
    };
    while_running(
        child,
        || short().is_some(),
        || format!("{rows} rows in {}", short().unwrap_or(&"every file")),
    );
}
