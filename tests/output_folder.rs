//! Issue 11 part 1: springnet removes only the files it wrote, and never writes, reads
//! or deletes through a symbolic link found in an output folder. Every case goes
//! through the real binary.
#![cfg(unix)]

mod common;

use common::{fresh_dir, homework_b_scenario, ok, s, springnet};
use std::os::unix::fs::symlink;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A short homework (b) run into `out` with `extra` flags.
fn run(out: &Path, extra: &[&str]) -> Output {
    let scenario = homework_b_scenario();
    let mut args = vec!["run", &scenario, "--t-end", "0.5", "--out", s(out)];
    args.extend_from_slice(extra);
    springnet(&args)
}

/// Insists on exit code 2 with a message naming `link`.
fn refused_naming(output: &Output, link: &Path) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let name = link.file_name().unwrap().to_string_lossy();
    assert!(
        stderr.contains("symbolic link") && stderr.contains(name.as_ref()),
        "{stderr}"
    );
}

/// A file outside the output folder with known content, and that content.
fn precious(dir: &Path, name: &str) -> (PathBuf, &'static str) {
    let path = dir.join(name);
    let text = "my thesis data, not springnet's\n";
    std::fs::write(&path, text).unwrap();
    (path, text)
}

#[test]
fn users_files_in_vtk_survive_a_rerun_and_force() {
    let out = fresh_dir("folder-vtk-user-files").join("out");
    ok(run(&out, &["--vtk", "--no-plots"]));
    let vtk = out.join("vtk");
    assert!(vtk.join("frame_000000001.vtp").is_file());
    let mine = ["notes.txt", "frame_1.vtp", "frame_000000001.vtp.bak"];
    for name in mine {
        std::fs::write(vtk.join(name), name).unwrap();
    }
    std::fs::create_dir(vtk.join("sub")).unwrap();
    std::fs::write(vtk.join("sub/keep.txt"), "keep").unwrap();
    // Same scenario again: a rerun.
    ok(run(&out, &["--vtk", "--no-plots"]));
    // Another scenario over it with --force, first without VTK output.
    ok(run(&out, &["--dt", "0.05", "--force", "--no-plots"]));
    assert!(!vtk.join("frame_000000001.vtp").exists(), "old frames stay");
    ok(run(&out, &["--force", "--vtk", "--no-plots"]));
    for name in mine {
        assert_eq!(std::fs::read_to_string(vtk.join(name)).unwrap(), name);
    }
    assert_eq!(
        std::fs::read_to_string(vtk.join("sub/keep.txt")).unwrap(),
        "keep"
    );
    assert!(vtk.join("frame_000000005.vtp").is_file());
}

#[test]
fn force_removes_an_emptied_vtk_folder_only() {
    let out = fresh_dir("folder-vtk-emptied").join("out");
    ok(run(&out, &["--vtk", "--no-plots"]));
    ok(run(&out, &["--dt", "0.05", "--force", "--no-plots"]));
    assert!(!out.join("vtk").exists(), "an emptied vtk/ is removed");
    assert!(!out.join("run.pvd").exists());
}

#[test]
fn a_symlinked_velocity_csv_is_never_written_through() {
    let root = fresh_dir("folder-link-velocity");
    let out = root.join("out");
    ok(run(&out, &["--no-plots"]));
    let (target, text) = precious(&root, "elsewhere.csv");
    std::fs::remove_file(out.join("velocity.csv")).unwrap();
    symlink(&target, out.join("velocity.csv")).unwrap();
    for extra in [
        &["--no-plots"][..],
        &["--no-plots", "--force"],
        &["--dt", "0.05"],
    ] {
        let output = run(&out, extra);
        refused_naming(&output, &out.join("velocity.csv"));
        assert_eq!(std::fs::read_to_string(&target).unwrap(), text);
    }
    // --resume is refused too.
    let scenario = homework_b_scenario();
    let output = springnet(&["run", &scenario, "--t-end", "0.5", "--resume", s(&out)]);
    refused_naming(&output, &out.join("velocity.csv"));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), text);
    assert!(out
        .join("velocity.csv")
        .symlink_metadata()
        .unwrap()
        .is_symlink());
}

#[test]
fn a_symlinked_plots_folder_is_never_followed() {
    let root = fresh_dir("folder-link-plots");
    let out = root.join("out");
    let elsewhere = root.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let (shape, text) = precious(&elsewhere, "shape_t0.png");
    let (other, _) = precious(&elsewhere, "y_free_nodes.svg");
    std::fs::create_dir_all(&out).unwrap();
    symlink(&elsewhere, out.join("plots")).unwrap();
    let list = |dir: &Path| {
        let mut names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        names
    };
    let before = list(&elsewhere);
    // Into a folder holding only the link: refused, nothing written elsewhere.
    refused_naming(&run(&out, &[]), &out.join("plots"));
    refused_naming(&run(&out, &["--force"]), &out.join("plots"));
    // A finished run whose plots/ was replaced by a link: plot and animate refuse too.
    std::fs::remove_file(out.join("plots")).unwrap();
    ok(run(&out, &["--no-plots"]));
    symlink(&elsewhere, out.join("plots")).unwrap();
    refused_naming(&springnet(&["plot", s(&out)]), &out.join("plots"));
    refused_naming(&run(&out, &[]), &out.join("plots"));
    assert_eq!(list(&elsewhere), before);
    assert_eq!(std::fs::read_to_string(&shape).unwrap(), text);
    assert_eq!(std::fs::read_to_string(&other).unwrap(), text);
}

#[test]
fn a_link_inside_plots_is_refused() {
    let root = fresh_dir("folder-link-in-plots");
    let out = root.join("out");
    ok(run(&out, &[]));
    let (target, text) = precious(&root, "picture.png");
    let link = out.join("plots/energy.png");
    std::fs::remove_file(&link).unwrap();
    symlink(&target, &link).unwrap();
    refused_naming(&run(&out, &[]), &link);
    refused_naming(&springnet(&["plot", s(&out)]), &link);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), text);
}

#[test]
fn a_symlinked_vtk_folder_is_never_followed() {
    let root = fresh_dir("folder-link-vtk");
    let out = root.join("out");
    let elsewhere = root.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let (frame, text) = precious(&elsewhere, "frame_000000001.vtp");
    std::fs::create_dir_all(&out).unwrap();
    symlink(&elsewhere, out.join("vtk")).unwrap();
    refused_naming(&run(&out, &["--vtk", "--no-plots"]), &out.join("vtk"));
    refused_naming(
        &run(&out, &["--vtk", "--no-plots", "--force"]),
        &out.join("vtk"),
    );
    assert_eq!(std::fs::read_to_string(&frame).unwrap(), text);
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 1);
}

/// Regression (hostile trial): with `--out` a link to a folder, the run was refused, but
/// only after `scenario.resolved.toml` had been written through the link, over a file
/// of the user's.
#[test]
fn an_output_folder_that_is_a_link_is_refused_before_anything_is_written() {
    let dir = fresh_dir("folder-out-is-a-link");
    let real = dir.join("real");
    std::fs::create_dir(&real).unwrap();
    let (mine, text) = precious(&real, "scenario.resolved.toml");
    let link = dir.join("linkout");
    symlink(&real, &link).unwrap();
    for extra in [&[][..], &["--force"][..]] {
        refused_naming(&run(&link, extra), &link);
        assert_eq!(std::fs::read_to_string(&mine).unwrap(), text);
        let entries = std::fs::read_dir(&real).unwrap().count();
        assert_eq!(entries, 1, "nothing else is written into the link's folder");
    }
}

#[test]
fn a_summary_linked_to_dev_zero_is_refused_at_once() {
    let out = fresh_dir("folder-link-summary").join("out");
    std::fs::create_dir_all(&out).unwrap();
    symlink("/dev/zero", out.join("summary.json")).unwrap();
    let start = std::time::Instant::now();
    refused_naming(
        &run(&out, &["--no-plots", "--force"]),
        &out.join("summary.json"),
    );
    refused_naming(&springnet(&["plot", s(&out)]), &out.join("summary.json"));
    assert!(start.elapsed().as_secs() < 20);
}

#[test]
fn a_dangling_link_is_refused_and_its_target_not_created() {
    let root = fresh_dir("folder-link-dangling");
    let out = root.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let target = root.join("nowhere.csv");
    symlink(&target, out.join("trajectory.csv")).unwrap();
    refused_naming(
        &run(&out, &["--no-plots", "--force"]),
        &out.join("trajectory.csv"),
    );
    assert!(!target.exists());
}

fn generate(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "generate",
        "sheet",
        "--nx",
        "3",
        "--ny",
        "3",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    springnet(&args)
}

#[test]
fn generate_refuses_a_users_nodes_file_without_force() {
    let out = fresh_dir("folder-generate");
    let mine = "0 0\n1 1\n";
    std::fs::write(out.join("nodes.txt"), mine).unwrap();
    let output = generate(&out, &[]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("nodes.txt") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("nodes.txt")).unwrap(),
        mine
    );
    assert!(!out.join("springs.txt").exists());
    ok(generate(&out, &["--force"]));
    assert_eq!(
        std::fs::read_to_string(out.join("nodes.txt"))
            .unwrap()
            .lines()
            .count(),
        9
    );
    // Its own files it rewrites without --force.
    ok(generate(&out, &[]));
    // A link is refused even with --force.
    let root = fresh_dir("folder-generate-link");
    let (target, text) = precious(&root, "elsewhere.txt");
    let gen = root.join("gen");
    std::fs::create_dir_all(&gen).unwrap();
    symlink(&target, gen.join("springs.txt")).unwrap();
    let output = generate(&gen, &["--force"]);
    refused_naming(&output, &gen.join("springs.txt"));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), text);
}

fn compare(out: &Path, extra: &[&str]) -> Output {
    let scenario = homework_b_scenario();
    let mut args = vec![
        "compare",
        &scenario,
        "--methods",
        "implicit-euler,newmark",
        "--t-end",
        "0.5",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    springnet(&args)
}

#[test]
fn compare_refuses_a_foreign_compare_csv() {
    let out = fresh_dir("folder-compare");
    let mine = "my own table\n";
    std::fs::write(out.join("compare.csv"), mine).unwrap();
    let output = compare(&out, &[]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("compare.csv") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("compare.csv")).unwrap(),
        mine
    );
    ok(compare(&out, &["--force"]));
    assert!(std::fs::read_to_string(out.join("compare.csv"))
        .unwrap()
        .starts_with("method,"));
    // Its own table it rewrites without --force.
    ok(compare(&out, &[]));
    // A linked compare.json is refused even with --force.
    let root = fresh_dir("folder-compare-link");
    let (target, text) = precious(&root, "elsewhere.json");
    let cmp = root.join("cmp");
    std::fs::create_dir_all(&cmp).unwrap();
    symlink(&target, cmp.join("compare.json")).unwrap();
    refused_naming(&compare(&cmp, &["--force"]), &cmp.join("compare.json"));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), text);
}

#[test]
fn generate_stopped_by_a_signal_leaves_no_half_written_network() {
    // Hostile trial of trust's work: SIGINT while `generate` wrote a large sheet left a
    // 4 MB head of nodes.txt and no springs.txt or scenario.toml, ended by the watchdog
    // "while working". Now the files it began are removed; a whole set is never touched.
    let parent = fresh_dir("generate-signal");
    let args = |out: &Path| {
        ["generate", "sheet", "--nx", "700", "--ny", "700", "--out"]
            .iter()
            .map(|a| a.to_string())
            .chain([s(out).to_string()])
            .collect::<Vec<_>>()
    };
    let whole = parent.join("whole");
    let started = std::time::Instant::now();
    ok(springnet(
        &args(&whole).iter().map(String::as_str).collect::<Vec<_>>(),
    ));
    let took = started.elapsed();
    let mut stopped_mid_way = 0;
    for (k, fraction) in [0.3, 0.6, 0.8, 0.9, 0.95].into_iter().enumerate() {
        let out = parent.join(format!("cut-{k}"));
        let child = common::springnet_command()
            .args(args(&out))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(took.mul_f64(fraction));
        // SAFETY: kill(2) of our own child.
        unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
        let output = child.wait_with_output().unwrap();
        let message = String::from_utf8_lossy(&output.stderr).into_owned();
        assert!(
            matches!(output.status.code(), Some(0) | Some(130)),
            "{message}"
        );
        assert!(!message.contains("panicked"), "{message}");
        let present: Vec<&str> = ["nodes.txt", "springs.txt", "scenario.toml"]
            .into_iter()
            .filter(|name| out.join(name).exists())
            .collect();
        match present.len() {
            0 => {}
            3 => {
                // Whole: the same bytes as the uninterrupted generate's.
                for name in present {
                    assert_eq!(
                        std::fs::read(out.join(name)).unwrap(),
                        std::fs::read(whole.join(name)).unwrap(),
                        "{name} at {fraction}"
                    );
                }
                continue;
            }
            _ => panic!("{fraction}: half a network: {present:?}; {message}"),
        }
        if message.contains("the files begun") {
            stopped_mid_way += 1;
            assert!(
                message.contains("run `springnet generate` again"),
                "{message}"
            );
        }
        assert_eq!(output.status.code(), Some(130), "{message}");
    }
    assert!(
        stopped_mid_way > 0,
        "no signal came while the files were written"
    );
}

/// Newcomer trial 4: `plot` and `run --resume` on a healthy `compare` folder called it a
/// run stopped while its old results were removed and advised `run … --force` into it.
/// They now say it is a compare folder, how its overlays are redrawn, and name its runs,
/// each of which `plot` draws.
#[test]
fn plot_and_resume_of_a_compare_folder_say_what_it_is_and_name_its_runs() {
    let out = fresh_dir("folder-compare-plot");
    let done = compare(&out, &[]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    for args in [vec!["plot", s(&out)], vec!["run", "--resume", s(&out)]] {
        let output = springnet(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        for part in [
            "is a `springnet compare` folder, not a run",
            "springnet compare … --out",
            "implicit-euler_dt0.1",
            "newmark_dt0.1",
        ] {
            assert!(stderr.contains(part), "{args:?}: no `{part}` in {stderr}");
        }
        assert!(!stderr.contains("holds no complete run"), "{stderr}");
    }
    let run = out.join("newmark_dt0.1");
    let _ = std::fs::remove_dir_all(run.join("plots"));
    ok(springnet(&["plot", s(&run)]));
    assert!(run.join("plots/energy.png").is_file());
}
