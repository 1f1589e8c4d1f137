//! What springnet writes, deletes and reads (issue 11, parts 1, 2 and 6), through the
//! real binary: the run's manifest (`.springnet-manifest`), pictures swapped in whole,
//! plotting refused while a run writes, input that is not a regular file, settings
//! checked before the run, and advice that fits the cause.

mod common;

use common::{fresh_dir, homework_b_scenario, s, springnet, springnet_command, summary};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// The names the manifest of `dir` records.
fn recorded(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join(".springnet-manifest"))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(str::to_owned)
        .collect()
}

/// Every file under `dir` (relative, `/`-separated), sorted.
fn files_under(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, into: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            if entry.file_type().unwrap().is_dir() {
                walk(root, &path, into);
            } else {
                let relative = path.strip_prefix(root).unwrap();
                into.push(relative.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut files = Vec::new();
    walk(dir, dir, &mut files);
    files.sort();
    files
}

fn run(args: &[&str]) -> std::process::Output {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    springnet(&all)
}

fn stderr(output: &std::process::Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn assert_ok(output: &std::process::Output) {
    assert!(output.status.success(), "{}", stderr(output));
}

/// A user's own files in an output folder, planted among springnet's.
fn plant_users_files(out: &Path) -> Vec<(PathBuf, &'static str)> {
    let files = vec![
        (out.join("plots/shape_t5.png"), "my own picture"),
        (out.join("plots/mine.svg"), "my own drawing"),
        (out.join("vtk/frame_999999999.vtp"), "my own frame"),
        (out.join("notes.txt"), "my notes"),
    ];
    for (path, text) in &files {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    files
}

fn assert_users_files_intact(files: &[(PathBuf, &str)]) {
    for (path, text) in files {
        assert_eq!(
            std::fs::read_to_string(path).ok().as_deref(),
            Some(*text),
            "{} was touched",
            path.display()
        );
    }
}

#[test]
fn force_keeps_a_users_plots_shape_t5_png() {
    // Hostile trial: `--force` deleted plots/shape_t5.png, a user's file named like a
    // snapshot, because `run` went by name patterns.
    let out = fresh_dir("manifest-shape-t5").join("out");
    let b = homework_b_scenario();
    assert_ok(&run(&[&b, "--out", s(&out), "--vtk", "--animate"]));
    let users = plant_users_files(&out);
    // Another scenario over it with --force, then a rerun of that one, then --force back.
    assert_ok(&run(&[&b, "--out", s(&out), "--force", "--dt", "0.05"]));
    assert_users_files_intact(&users);
    assert!(!out.join("run.pvd").exists() && !out.join("animation.gif").exists());
    assert!(
        !out.join("vtk/frame_000000000.vtp").exists(),
        "springnet's frames are gone"
    );
    assert!(
        out.join("vtk").is_dir(),
        "vtk/ holds a user's file, so it stays"
    );
    assert_ok(&run(&[&b, "--out", s(&out), "--dt", "0.05"]));
    assert_ok(&run(&[&b, "--out", s(&out), "--force", "--vtk"]));
    assert_users_files_intact(&users);
    // What is left is the user's, or recorded.
    let recorded = recorded(&out);
    let users: Vec<String> = users
        .iter()
        .map(|(p, _)| p.strip_prefix(&out).unwrap().to_string_lossy().into_owned())
        .collect();
    for file in files_under(&out) {
        assert!(
            file == ".springnet-manifest" || recorded.contains(&file) || users.contains(&file),
            "{file} is neither springnet's (recorded) nor the user's"
        );
    }
}

#[test]
fn the_manifest_names_every_file_a_run_writes_whatever_the_writer() {
    // The record is kept where files are created, so every writer is covered: results,
    // VTK frames, the pictures, the animation, the resolved scenario.
    let out = fresh_dir("manifest-every-file").join("out");
    assert_ok(&run(&[
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--vtk",
        "--animate",
    ]));
    let recorded = recorded(&out);
    let on_disk = files_under(&out);
    assert!(on_disk.len() > 1000, "{} files", on_disk.len());
    for file in &on_disk {
        assert!(
            file == ".springnet-manifest" || recorded.contains(file),
            "{file} was written but not recorded"
        );
    }
    for name in &recorded {
        assert!(!name.starts_with('/') && !name.contains(".."), "{name}");
    }
    // Removing them all leaves nothing: --force into the folder with another scenario
    // of no output at all removes every recorded file and the emptied folders.
    assert_ok(&run(&[
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--force",
        "--method",
        "static",
        "--no-plots",
    ]));
    let left = files_under(&out);
    assert!(
        left.iter().all(|f| [
            ".springnet-manifest",
            "scenario.resolved.toml",
            "summary.json"
        ]
        .contains(&f.as_str())),
        "{left:?}"
    );
    assert!(!out.join("vtk").exists() && !out.join("plots").exists());
}

/// A sheet run into `out`, stopped by SIGINT once it has written `rows` rows.
fn interrupted_sheet(out: &Path, args: &[&str]) {
    let dir = fresh_dir(&format!(
        "{}-sheet",
        out.parent().unwrap().file_name().unwrap().to_string_lossy()
    ));
    let generated = springnet(&[
        "generate",
        "sheet",
        "--nx",
        "24",
        "--ny",
        "24",
        "--out",
        s(&dir),
    ]);
    assert_ok(&generated);
    let scenario = dir.join("scenario.toml");
    let mut all = vec![s(&scenario), "--t-end", "30", "--vtk"];
    all.extend_from_slice(args);
    let mut child = common::start_and_wait_for_rows(&all, out, 40, Stdio::null());
    // SAFETY: kill(2) of our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    assert_eq!(child.wait().unwrap().code(), Some(130));
}

#[test]
fn manifest_with_resume_and_force_touches_only_recorded_files() {
    let out = fresh_dir("manifest-resume").join("out");
    interrupted_sheet(&out, &[]);
    let users = plant_users_files(&out);
    let resumed = springnet(&["run", "--resume", s(&out)]);
    assert_ok(&resumed);
    assert_users_files_intact(&users);
    let recorded = recorded(&out);
    let frames = summary(&out)["frames"].as_u64().unwrap() as usize;
    let recorded_frames = recorded.iter().filter(|f| f.starts_with("vtk/")).count();
    assert_eq!(
        recorded_frames, frames,
        "each frame recorded once, across the resume"
    );
    let mut unique = recorded.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), recorded.len(), "no name recorded twice");
    // The user's frame-like file is not in the collection.
    let pvd = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    assert!(!pvd.contains("frame_999999999"));
    // --force with other settings removes springnet's files and keeps the user's.
    let b = homework_b_scenario();
    assert_ok(&run(&[&b, "--out", s(&out), "--force"]));
    assert_users_files_intact(&users);
    assert!(!out.join("run.pvd").exists());
    assert_eq!(std::fs::read_dir(out.join("vtk")).unwrap().count(), 1);
}

#[test]
fn a_folder_of_an_older_springnet_without_a_manifest_is_cleared_by_its_names_only() {
    // springnet 0.2 wrote no manifest: its files are known by the names it wrote, and
    // nothing else in the folder is touched.
    let out = fresh_dir("manifest-legacy").join("out");
    let b = homework_b_scenario();
    assert_ok(&run(&[&b, "--out", s(&out), "--vtk"]));
    std::fs::remove_file(out.join(".springnet-manifest")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("plots/my-figure.png"), "mine").unwrap();
    std::fs::write(out.join("vtk/readme.txt"), "mine").unwrap();
    assert_ok(&run(&[&b, "--out", s(&out), "--force", "--dt", "0.05"]));
    for file in ["notes.txt", "plots/my-figure.png", "vtk/readme.txt"] {
        assert_eq!(std::fs::read_to_string(out.join(file)).unwrap(), "mine");
    }
    assert!(!out.join("run.pvd").exists());
    assert!(!out.join("vtk/frame_000000000.vtp").exists());
    assert!(out.join(".springnet-manifest").exists(), "adopted");
}

#[test]
fn a_plot_that_fails_leaves_the_earlier_pictures_in_place() {
    let out = fresh_dir("manifest-plot-fails").join("out");
    assert_ok(&run(&[&homework_b_scenario(), "--out", s(&out)]));
    let plots = out.join("plots");
    let read_all = || common::files_with_bytes(&plots);
    let before = read_all();
    // The snapshots draw first; then the energy chart meets a broken energy.csv.
    let energy = out.join("energy.csv");
    let mut text = std::fs::read_to_string(&energy).unwrap();
    text.push_str("1e9,oops\n");
    std::fs::write(&energy, text).unwrap();
    let failed = springnet(&["plot", s(&out), "--snapshots", "0,2,4,8"]);
    assert!(!failed.status.success());
    assert_eq!(
        read_all(),
        before,
        "the earlier pictures are all there, unchanged"
    );
}

#[test]
fn a_plot_never_overwrites_a_users_file_of_a_snapshots_name() {
    let out = fresh_dir("manifest-plot-user").join("out");
    assert_ok(&run(&[&homework_b_scenario(), "--out", s(&out)]));
    std::fs::write(out.join("plots/shape_t5.png"), "mine").unwrap();
    let refused = springnet(&["plot", s(&out), "--snapshots", "0,5"]);
    assert!(!refused.status.success());
    assert!(stderr(&refused).contains("not written by springnet"));
    assert_eq!(
        std::fs::read_to_string(out.join("plots/shape_t5.png")).unwrap(),
        "mine"
    );
}

#[test]
fn plot_animate_generate_and_compare_are_refused_while_a_run_writes_the_folder() {
    let dir = fresh_dir("manifest-lock-sheet");
    assert_ok(&springnet(&[
        "generate",
        "sheet",
        "--nx",
        "60",
        "--ny",
        "60",
        "--out",
        s(&dir),
    ]));
    let out = fresh_dir("manifest-lock").join("out");
    let scenario = dir.join("scenario.toml");
    let mut child = common::start_and_wait_for_rows(
        // Long (170 s here) but keeping few frames: 501 of 7,200 numbers, 58 MB by the
        // disk check's count. Every 10th frame asked for 1.2 GB, and a CI machine with
        // less free had the run refused before its first row.
        &[s(&scenario), "--t-end", "1000", "--every", "200"],
        &out,
        3,
        Stdio::null(),
    );
    let pid = child.id().to_string();
    let b = homework_b_scenario();
    for args in [
        vec!["plot", s(&out)],
        vec!["animate", s(&out)],
        vec![
            "generate",
            "sheet",
            "--nx",
            "3",
            "--ny",
            "3",
            "--out",
            s(&out),
            "--force",
        ],
        vec![
            "compare",
            &b,
            "--methods",
            "newmark",
            "--out",
            s(&out),
            "--force",
        ],
    ] {
        let start = Instant::now();
        let refused = springnet(&args);
        assert_eq!(
            refused.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr(&refused)
        );
        let message = stderr(&refused);
        assert!(
            message.contains("another springnet process") && message.contains(&pid),
            "{args:?}: {message}"
        );
        assert!(start.elapsed() < Duration::from_secs(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
}

/// `path` made a FIFO.
fn fifo(path: &Path) {
    let name = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string for the call.
    assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o644) }, 0);
}

/// Runs `springnet ARGS`, killed after 20 s (a FIFO would block forever).
fn bounded(args: &[&str]) -> (std::process::Output, Duration) {
    let start = Instant::now();
    let mut child = springnet_command()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = start + Duration::from_secs(20);
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            child.kill().unwrap();
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    (child.wait_with_output().unwrap(), start.elapsed())
}

#[test]
fn a_fifo_device_socket_or_folder_as_input_is_refused_at_once() {
    let dir = fresh_dir("manifest-fifo");
    let example = common::example("homework-b");
    let nodes = example.join("nodes.txt");
    let springs = example.join("springs.txt");
    let pipe = dir.join("pipe");
    fifo(&pipe);
    let socket = dir.join("socket");
    let _listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    let folder = dir.join("folder");
    std::fs::create_dir(&folder).unwrap();
    let cases: [(&str, &Path, &str); 5] = [
        ("nodes", &pipe, "FIFO"),
        ("springs", &pipe, "FIFO"),
        ("nodes", Path::new("/dev/null"), "character device"),
        ("springs", &socket, "socket"),
        ("nodes", &folder, "folder"),
    ];
    for (key, path, kind) in cases {
        let scenario = dir.join(format!("{key}-{kind}.toml").replace(' ', "-"));
        let (n, sp) = match key {
            "nodes" => (path, springs.as_path()),
            _ => (nodes.as_path(), path),
        };
        std::fs::write(
            &scenario,
            format!(
                "nodes = {:?}\nsprings = {:?}\nfixed = [0]\n[time]\ndt = 0.1\nend = 1\n",
                s(n),
                s(sp)
            ),
        )
        .unwrap();
        for command in ["run", "check"] {
            let out = dir.join(format!("out-{key}-{command}"));
            let mut args = vec![command, s(&scenario)];
            if command == "run" {
                args.extend(["--out", s(&out)]);
            }
            let (output, took) = bounded(&args);
            let message = stderr(&output);
            assert_eq!(
                output.status.code(),
                Some(2),
                "{args:?}: {}",
                &message[..message.len().min(2000)]
            );
            assert!(
                message.contains(kind) && message.contains("not a regular file"),
                "{args:?}: {message}"
            );
            assert!(message.contains(s(path)), "{message}");
            assert!(took < Duration::from_secs(10), "{args:?} took {took:?}");
        }
    }
    // The scenario file itself, and a masses file.
    let (output, _) = bounded(&["run", s(&pipe), "--out", s(&dir.join("o"))]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("FIFO"), "{}", stderr(&output));
    let (output, _) = bounded(&[
        "run",
        "--nodes",
        s(&nodes),
        "--springs",
        s(&springs),
        "--masses",
        s(&pipe),
        "--fixed",
        "0",
        "--dt",
        "0.1",
        "--t-end",
        "1",
        "--out",
        s(&dir.join("o2")),
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("FIFO"));
}

#[test]
fn check_and_run_reject_drawing_settings_that_cannot_be_met_before_anything_is_written() {
    let b = homework_b_scenario();
    let dir = fresh_dir("manifest-validate");
    let cases: [(&str, &str); 3] = [
        ("plot_nodes = [0, 99]", "node 99 does not exist"),
        (
            "nodes = [0, 1]\nplot_nodes = [2]",
            "node 2 is not among [output] nodes",
        ),
        (
            "snapshots = [0.1, 0.1000000000001]",
            "both make the file name shape_t0.1.png",
        ),
    ];
    let base: String = std::fs::read_to_string(&b)
        .unwrap()
        .lines()
        .filter(|line| !line.starts_with("snapshots"))
        .map(|line| format!("{line}\n"))
        .collect();
    let example = common::example("homework-b");
    for (k, (output_lines, expected)) in cases.iter().enumerate() {
        let text = base
            .replace("nodes = \"", &format!("nodes = \"{}/", s(&example)))
            .replace("springs = \"", &format!("springs = \"{}/", s(&example)));
        let text = match text.contains("[output]") {
            true => text.replace("[output]", &format!("[output]\n{output_lines}")),
            false => format!("{text}\n[output]\n{output_lines}\n"),
        };
        let scenario = dir.join(format!("case{k}.toml"));
        std::fs::write(&scenario, text).unwrap();
        let checked = springnet(&["check", s(&scenario)]);
        assert_eq!(
            checked.status.code(),
            Some(2),
            "check case {k}: {}",
            stderr(&checked)
        );
        assert!(
            stderr(&checked).contains(expected),
            "check: {}",
            stderr(&checked)
        );
        let out = dir.join(format!("out{k}"));
        let ran = run(&[s(&scenario), "--out", s(&out)]);
        assert_eq!(ran.status.code(), Some(2), "run case {k}: {}", stderr(&ran));
        assert!(stderr(&ran).contains(expected), "run: {}", stderr(&ran));
        assert!(!out.exists(), "case {k}: the refused run wrote {out:?}");
    }
}

#[test]
fn a_static_solve_of_a_network_with_a_free_floating_part_names_the_part() {
    // Nodes 0–1 hang from fixed node 0; nodes 2–3 are joined to each other only.
    let scenario = common::write_case(
        "manifest-floating",
        "0 0\n1 0\n5 0\n6 0\n",
        "0 1 100\n2 3 100\n",
        "fixed = [0]",
        "dt = 0.1\nend = 1",
    );
    let out = scenario.parent().unwrap().join("out");
    let ran = run(&[s(&scenario), "--method", "static", "--out", s(&out)]);
    assert!(!ran.status.success());
    let message = stderr(&ran);
    assert!(
        message.contains("the part of nodes 2, 3 is held by no fixed node"),
        "{message}"
    );
    assert!(!message.contains("lower dt"), "{message}");
    let error = summary(&out)["error"].as_str().unwrap().to_owned();
    assert!(error.contains("nodes 2, 3"), "{error}");
}

#[test]
fn a_fifo_socket_or_device_link_in_the_output_folder_is_refused_at_once() {
    // Hostile trial: a FIFO at a result name or at the manifest made `run --force` block
    // in open(2), where SIGTERM could not reach it.
    let b = homework_b_scenario();
    let template = fresh_dir("manifest-special-template").join("out");
    assert_ok(&run(&[&b, "--out", s(&template), "--no-plots", "--vtk"]));
    type Plant = fn(&Path);
    // Each kind with its own reason (a socket's refusal once spoke of blocking forever,
    // a FIFO's wording; a folder at summary.json was reported as the output folder).
    const FIFO_WHY: &str = "waits, possibly forever, for another process to open its other end";
    let cases: [(&str, &str, &str, Plant); 8] = [
        ("summary.json", "is a FIFO (named pipe)", FIFO_WHY, fifo),
        (
            ".springnet-manifest",
            "is a FIFO (named pipe)",
            FIFO_WHY,
            fifo,
        ),
        ("trajectory.csv", "is a FIFO (named pipe)", FIFO_WHY, fifo),
        (
            "vtk/frame_000000001.vtp",
            "is a FIFO (named pipe)",
            FIFO_WHY,
            fifo,
        ),
        (
            "velocity.csv",
            "is a socket",
            "a socket cannot be opened, read or written as a file",
            |path| {
                let listener = std::os::unix::net::UnixListener::bind(path).unwrap();
                std::mem::forget(listener);
            },
        ),
        (
            "energy.csv",
            "is a symbolic link",
            "never writes, reads or deletes through a link",
            |path| std::os::unix::fs::symlink("/dev/zero", path).unwrap(),
        ),
        (
            "summary.json",
            "is a folder",
            "springnet writes a file of that name there: move the folder away",
            |path| std::fs::create_dir(path).unwrap(),
        ),
        (
            "run.pvd",
            "is a folder",
            "springnet writes a file of that name there: move the folder away",
            |path| {
                std::fs::create_dir(path).unwrap();
                std::fs::write(path.join("mine.txt"), "mine").unwrap();
            },
        ),
    ];
    for (name, kind, why, plant) in cases {
        let out = fresh_dir(&format!("manifest-special-{}", name.replace('/', "-"))).join("out");
        std::fs::create_dir_all(out.join("vtk")).unwrap();
        for file in files_under(&template) {
            std::fs::copy(template.join(&file), out.join(&file)).unwrap();
        }
        let path = out.join(name);
        std::fs::remove_file(&path).unwrap();
        plant(&path);
        let variants = [
            ["--out", s(&out), "--force"].to_vec(),
            ["--out", s(&out)].to_vec(),
            ["--resume", s(&out)].to_vec(),
        ];
        for extra in &variants {
            let mut args = vec!["run", &b, "--no-plots", "--vtk"];
            args.extend(extra.iter().copied());
            let (output, took) = bounded(&args);
            let message = stderr(&output);
            assert_eq!(output.status.code(), Some(2), "{name} {extra:?}: {message}");
            assert!(
                took < Duration::from_secs(10),
                "{name} {extra:?} took {took:?}"
            );
            let named = format!("`{}` {kind}", s(&path));
            assert!(
                message.contains(&named) && message.contains(why),
                "{name} {extra:?}: {message}"
            );
            // Each kind is worded as itself.
            for (other, wording) in [("FIFO", FIFO_WHY), ("socket", "a socket cannot")] {
                assert!(
                    kind.contains(other) || !message.contains(wording),
                    "{name} {extra:?}: {message}"
                );
            }
        }
        // What was planted is still there, untouched: nothing was removed either.
        let planted = std::fs::symlink_metadata(&path).unwrap().file_type();
        assert!(!planted.is_file(), "{name}");
        let kept = if name == "run.pvd" {
            "trajectory.csv"
        } else {
            "run.pvd"
        };
        assert!(out.join(kept).exists(), "{name}: nothing was removed");
    }
}

#[test]
fn force_refuses_a_users_file_at_a_result_name_that_the_record_does_not_name() {
    let b = homework_b_scenario();
    // (a) A folder of the user's, with a file at exactly a result name.
    let out = fresh_dir("manifest-foreign-result").join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("trajectory.csv"), "my own data\n").unwrap();
    std::fs::write(out.join("notes.txt"), "my notes\n").unwrap();
    let refused = run(&[&b, "--out", s(&out), "--force", "--no-plots"]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let message = stderr(&refused);
    assert!(
        message.contains(s(&out.join("trajectory.csv")))
            && message.contains("not written by springnet")
            && message.contains("move it away"),
        "{message}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("trajectory.csv")).unwrap(),
        "my own data\n"
    );
    assert!(!out.join("summary.json").exists(), "nothing was written");
    // (b) A folder springnet wrote (its record names trajectory.npy, not .csv), where the
    // user then saved a trajectory.csv of their own.
    let out = fresh_dir("manifest-foreign-after-run").join("out");
    assert_ok(&run(&[
        &b,
        "--out",
        s(&out),
        "--no-plots",
        "--format",
        "npy",
    ]));
    std::fs::write(out.join("trajectory.csv"), "mine\n").unwrap();
    for extra in [&["--force"][..], &["--format", "npy"]] {
        let mut args = vec![b.as_str(), "--out", s(&out), "--no-plots"];
        args.extend_from_slice(extra);
        let refused = run(&args);
        assert_eq!(
            refused.status.code(),
            Some(2),
            "{extra:?}: {}",
            stderr(&refused)
        );
        assert!(
            stderr(&refused).contains("trajectory.csv"),
            "{}",
            stderr(&refused)
        );
    }
    assert_eq!(
        std::fs::read_to_string(out.join("trajectory.csv")).unwrap(),
        "mine\n"
    );
    // Moved away, the same command works, and removes only what springnet wrote.
    std::fs::rename(out.join("trajectory.csv"), out.with_extension("mine")).unwrap();
    assert_ok(&run(&[&b, "--out", s(&out), "--no-plots", "--force"]));
    assert!(!out.join("trajectory.npy").exists());
}

#[test]
fn a_users_file_at_a_later_result_name_is_refused_before_step_1() {
    // Hostile trial 3, D4: a user's vtk/frame_000000050.vtp or plots/shape_t5.png was
    // refused only when the run got there (exit 1, a wasted run, no pictures).
    let out = fresh_dir("manifest-later-names").join("out");
    let b = homework_b_scenario();
    assert_ok(&run(&[&b, "--out", s(&out), "--t-end", "1", "--vtk"]));
    let frame = out.join("vtk/frame_000000050.vtp");
    std::fs::write(&frame, "mine").unwrap();
    let refused = run(&[&b, "--out", s(&out), "--t-end", "6", "--vtk", "--force"]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let err = stderr(&refused);
    assert!(
        err.contains("vtk/frame_000000050.vtp") && err.contains("not written by springnet"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&frame).unwrap(), "mine");
    // Without --vtk, or with a run that ends before step 50, the frame is not in the way.
    assert_ok(&run(&[
        &b,
        "--out",
        s(&out),
        "--t-end",
        "4",
        "--vtk",
        "--force",
    ]));
    assert_eq!(std::fs::read_to_string(&frame).unwrap(), "mine");
    // A snapshot's picture.
    let scenario = std::fs::read_to_string(&b)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("snapshots") {
                "snapshots = [0, 5]".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = common::example("homework-b");
    let s5 = out.parent().unwrap().join("s5");
    std::fs::create_dir_all(&s5).unwrap();
    for file in ["nodes.txt", "springs.txt"] {
        std::fs::copy(dir.join(file), s5.join(file)).unwrap();
    }
    std::fs::write(s5.join("scenario.toml"), scenario).unwrap();
    let picture = out.join("plots/shape_t5.png");
    std::fs::write(&picture, "mine").unwrap();
    let refused = run(&[
        s(&s5.join("scenario.toml")),
        "--out",
        s(&out),
        "--t-end",
        "6",
        "--force",
    ]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let err = stderr(&refused);
    assert!(
        err.contains("plots/shape_t5.png") && err.contains("output.snapshots"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&picture).unwrap(), "mine");
}

/// Hostile trial 4, D2 and D3: a user's file at a picture's staged name
/// (`plots/.tmp-energy.png`) was drawn over and renamed away in silence, and one at
/// `plots/energy.png`, `plots/y_free_nodes.png`, `animation.gif` or its staged name was
/// refused only after the whole run (exit 1). Each is now refused before step 1 (exit 2,
/// nothing run), and `springnet plot` will not draw over a staged name either.
#[test]
fn a_users_file_at_a_picture_or_its_staged_name_is_refused_before_step_1() {
    let b = homework_b_scenario();
    for (k, name) in [
        "plots/.tmp-energy.png",
        "plots/.tmp-shape_t1.png",
        "plots/energy.png",
        "plots/y_free_nodes.png",
        "plots/shape_t1.svg",
        "plots/energy.svg",
        ".tmp-animation.gif",
        "animation.gif",
    ]
    .iter()
    .enumerate()
    {
        let out = fresh_dir(&format!("manifest-staged-{k}"));
        std::fs::create_dir_all(out.join("plots")).unwrap();
        let mine = out.join(name);
        std::fs::write(&mine, "precious").unwrap();
        let refused = run(&[&b, "--out", s(&out), "--force", "--animate", "--svg"]);
        let err = stderr(&refused);
        assert_eq!(refused.status.code(), Some(2), "{name}: {err}");
        assert!(
            err.contains(name) && err.contains("is in the way"),
            "{name}: {err}"
        );
        assert!(!out.join("trajectory.csv").exists(), "{name}: the run ran");
        assert_eq!(
            std::fs::read_to_string(&mine).unwrap(),
            "precious",
            "{name}"
        );
    }
    // `plot` on a run of springnet's, with a user's file planted at a staged name since.
    let out = fresh_dir("manifest-staged-plot");
    assert_ok(&run(&[&b, "--out", s(&out), "--no-plots"]));
    let mine = out.join("plots/.tmp-energy.png");
    std::fs::create_dir_all(out.join("plots")).unwrap();
    std::fs::write(&mine, "precious").unwrap();
    let refused = common::springnet(&["plot", s(&out)]);
    assert!(!refused.status.success(), "{}", stderr(&refused));
    assert!(
        stderr(&refused).contains("not written by springnet"),
        "{}",
        stderr(&refused)
    );
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "precious");
}

/// Hostile trial 4, D9: a `.springnet-manifest` that springnet did not write (no header
/// line) was trusted, and `--force` removed the user's files it listed. A record without
/// springnet's header is refused, and nothing is removed.
#[test]
fn a_manifest_that_springnet_did_not_write_is_not_trusted() {
    let out = fresh_dir("manifest-forged");
    std::fs::create_dir_all(out.join("docs")).unwrap();
    std::fs::write(out.join("docs/thesis.tex"), "thesis").unwrap();
    std::fs::write(out.join("notes.txt"), "notes").unwrap();
    std::fs::write(
        out.join(".springnet-manifest"),
        "docs/thesis.tex\nnotes.txt\n",
    )
    .unwrap();
    let refused = run(&[&homework_b_scenario(), "--out", s(&out), "--force"]);
    let err = stderr(&refused);
    assert_eq!(refused.status.code(), Some(2), "{err}");
    assert!(
        err.contains("does not begin with springnet's header line"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("docs/thesis.tex")).unwrap(),
        "thesis"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "notes"
    );
    assert!(!out.join("trajectory.csv").exists());
    // Hostile trial 5, N2: the same list under springnet's own header line. A rerun or
    // --force removes only names a run writes, whatever a record names.
    let header = "# Files written here by springnet; it overwrites or removes only these.\n";
    std::fs::create_dir_all(out.join("plots")).unwrap();
    std::fs::write(out.join("plots/mine.png"), "mine").unwrap();
    std::fs::write(out.join("summary.json.bak"), "bak").unwrap();
    std::fs::write(
        out.join(".springnet-manifest"),
        format!("{header}docs/thesis.tex\nnotes.txt\nplots/mine.png\nsummary.json.bak\n"),
    )
    .unwrap();
    for _ in 0..2 {
        assert_ok(&run(&[&homework_b_scenario(), "--out", s(&out), "--force"]));
        for (file, text) in [
            ("docs/thesis.tex", "thesis"),
            ("notes.txt", "notes"),
            ("plots/mine.png", "mine"),
            ("summary.json.bak", "bak"),
        ] {
            assert_eq!(
                std::fs::read_to_string(out.join(file)).unwrap(),
                text,
                "{file}"
            );
        }
    }
}
