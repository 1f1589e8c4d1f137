//! `springnet plot`, `springnet animate` and the drawings after `springnet run`: PNG, SVG
//! and GIF files checked by their contents.

mod common;

use common::pictures::{check_pair, svg, Svg, FIXED, FREE};
use common::{homework_b_scenario, ok, s, springnet, springnet_command};

#[test]
fn run_draws_the_homework_plots_as_png_and_svg() {
    let out = common::fresh_dir("plots-homework-b");
    let stdout = ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--svg",
    ]));
    assert!(stdout.contains("plots: 14 files"), "{stdout}");
    let plots = out.join("plots");
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));

    for (t, title) in [
        ("0", "t = 0 s (frame 0 of frames 0–1000)"),
        ("0.1", "t = 0.1 s (frame 1 of frames 0–1000)"),
        ("1", "t = 1 s (frame 10 of frames 0–1000)"),
        ("10", "t = 10 s (frame 100 of frames 0–1000)"),
        ("100", "t = 100 s (frame 1000 of frames 0–1000)"),
    ] {
        let shape = check_pair(&plots, &format!("shape_t{t}"));
        assert!(shape.has_text(title), "shape_t{t}: {:?}", shape.texts);
        assert!(shape.has_text("x (m)") && shape.has_text("y (m)"));
        // Four springs coloured by strain; two markers of each kind, and one of each in
        // the key.
        assert_eq!(shape.segments("springs").len(), 4, "t = {t}");
        assert_eq!(shape.marks("free-nodes").len(), 2, "t = {t}");
        assert_eq!(shape.marks("fixed-nodes").len(), 2, "t = {t}");
        assert_eq!(shape.with("circle", "fill", FREE).len(), 1, "t = {t}");
        assert_eq!(shape.with("polygon", "fill", FIXED).len(), 1, "t = {t}");
    }

    // Equal scale: metres per pixel across (fixed nodes 0 and 2, 2 m apart) and up (free
    // nodes 1 and 3 at t = 10 s) agree to a pixel's rounding.
    let shape = svg(&plots.join("shape_t10.svg"));
    let fixed = shape.marks("fixed-nodes");
    let free = shape.marks("free-nodes");
    // Red when stretched, blue when compressed: each spring found by its end nodes'
    // markers (markers in node order: fixed 0, 2; free 1, 3).
    let initial = &rows[0];
    let frame = &rows[100];
    let length = |r: &[f64], i: usize, j: usize| {
        (r[1 + 2 * i] - r[1 + 2 * j]).hypot(r[2 + 2 * i] - r[2 + 2 * j])
    };
    let pixel = [fixed[0], free[0], fixed[1], free[1]];
    let near = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) < 1.0;
    let segments = shape.segments("springs");
    for (i, j) in [(0, 1), (1, 2), (0, 3), (2, 3)] {
        let strain = length(frame, i, j) / length(initial, i, j) - 1.0;
        let (stroke, _, _) = segments
            .iter()
            .find(|(_, a, b)| {
                (near(*a, pixel[i]) && near(*b, pixel[j]))
                    || (near(*a, pixel[j]) && near(*b, pixel[i]))
            })
            .unwrap_or_else(|| panic!("spring {i}–{j} not drawn: {segments:?}"));
        let channel = |c: usize| u8::from_str_radix(&stroke[1 + 2 * c..3 + 2 * c], 16).unwrap();
        let (red, blue) = (channel(0), channel(2));
        assert!(
            (strain > 0.0 && red > blue) || (strain < 0.0 && blue > red),
            "spring {i}–{j}: ε = {strain}, stroke {stroke}"
        );
    }
    let across = (fixed[1].0 - fixed[0].0) / 2.0;
    let (y1, y3) = (frame[4], frame[8]);
    let up = (free[1].1 - free[0].1) / (y1 - y3);
    assert!(
        (across / up - 1.0).abs() < 0.01,
        "pixels per metre: {across} across, {up} up"
    );

    let y = check_pair(&plots, "y_free_nodes");
    assert!(
        y.has_text("node 1") && y.has_text("node 3"),
        "{:?}",
        y.texts
    );
    assert!(y.has_text("t (s)") && y.has_text("y (m)"));
    let energy = check_pair(&plots, "energy");
    for name in ["kinetic", "elastic", "gravity", "total", "energy (J)"] {
        assert!(energy.has_text(name), "energy.svg lacks {name}");
    }
}

#[test]
fn snapshots_take_the_nearest_step_when_times_are_not_multiples_of_dt() {
    // Δt = 0.3 s: 1 s falls between steps 3 (0.8999999999999999 s) and 4; 0.1 s nearest
    // step 0; 5 s lies past the end (3 s).
    let dir = common::example("homework-b");
    let scenario = common::write_case(
        "plots-uneven-snapshots",
        &std::fs::read_to_string(dir.join("nodes.txt")).unwrap(),
        &std::fs::read_to_string(dir.join("springs.txt")).unwrap(),
        "fixed = [0, 2]\n[output]\nsnapshots = [1.0, 0.1, 2.0, 5.0]",
        "dt = 0.3\nend = 3.0",
    );
    let out = common::fresh_dir("plots-uneven-snapshots-out");
    let stdout = ok(springnet(&["run", s(&scenario), "--out", s(&out), "--svg"]));
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    for asked in [1.0, 0.1, 2.0, 5.0] {
        // The nearest kept time, by brute force.
        let (index, &time) = times
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - asked).abs().total_cmp(&(b.1 - asked).abs()))
            .unwrap();
        let shape = svg(&out.join(format!("plots/shape_t{asked}.svg")));
        let title = format!("t = {time} s (frame {index} of frames 0–10)");
        assert!(
            shape.has_text(&title),
            "{asked}: want {title} in {:?}",
            shape.texts
        );
    }
    assert!(
        stdout.contains("snapshot t = 5 s is outside the run's kept times"),
        "{stdout}"
    );
    // The picture says so too.
    assert!(svg(&out.join("plots/shape_t5.svg")).has_text("after the run's end (t = 5 s asked)"));
    assert!(!svg(&out.join("plots/shape_t2.svg")).has_text("asked"));
    assert!(svg(&out.join("plots/shape_t1.svg")).has_text("t = 0.8999999999999999 s"));

    // With one step in 10 kept, t = 0.1 s is not on disk: drawn at t = 0, and said so.
    let out = common::fresh_dir("plots-every-10");
    let stdout = ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--every",
        "10",
        "--svg",
    ]));
    assert!(
        stdout.contains("snapshot t = 0.1 s: the nearest kept frame is t = 0 s, since the run kept one step in 10"),
        "{stdout}"
    );
    assert!(svg(&out.join("plots/shape_t0.1.svg")).has_text("t = 0 s (frame 0 of frames 0–100)"));
}

#[test]
fn y_free_nodes_is_an_envelope_above_a_dozen_nodes_and_single_nodes_on_request() {
    let net = common::fresh_dir("plots-sheet");
    ok(springnet(&[
        "generate",
        "sheet",
        "--nx",
        "6",
        "--ny",
        "6",
        "--fix",
        "top",
        "--dt",
        "0.01",
        "--t-end",
        "0.5",
        "--out",
        s(&net),
    ]));
    let out = common::fresh_dir("plots-sheet-out");
    let stdout = ok(springnet(&[
        "run",
        s(&net.join("scenario.toml")),
        "--out",
        s(&out),
        "--svg",
    ]));
    assert!(stdout.contains("30 free nodes"), "{stdout}");
    let y = check_pair(&out.join("plots"), "y_free_nodes");
    assert!(
        y.has_text("lowest to highest") && y.has_text("mean"),
        "{:?}",
        y.texts
    );
    assert!(y.has_text("y(t) − y(0) of 30 free nodes") && y.has_text("y − y(0) (m)"));
    // The envelope is a filled polygon.
    assert!(y.tags.get("polygon").copied().unwrap_or(0) >= 1);

    ok(springnet(&["plot", s(&out), "--plot-nodes", "7,20"]));
    let y = svg(&out.join("plots/y_free_nodes.svg"));
    assert!(
        y.has_text("node 7") && y.has_text("node 20"),
        "{:?}",
        y.texts
    );
    assert!(!y.has_text("lowest to highest"));

    let bad = springnet(&["plot", s(&out), "--plot-nodes", "99"]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr
            .contains("output.plot_nodes: node 99 is not in the results (the network has 36 nodes"),
        "{stderr}"
    );
}

#[test]
fn a_3d_cloth_is_drawn_in_an_oblique_view_with_z_of_its_free_nodes() {
    let net = common::fresh_dir("plots-cloth");
    ok(springnet(&[
        "generate",
        "cloth",
        "--nx",
        "4",
        "--ny",
        "3",
        "--dt",
        "0.01",
        "--t-end",
        "0.2",
        "--out",
        s(&net),
    ]));
    let out = common::fresh_dir("plots-cloth-out");
    ok(springnet(&[
        "run",
        s(&net.join("scenario.toml")),
        "--out",
        s(&out),
        "--svg",
    ]));
    let plots = out.join("plots");
    let shape = check_pair(&plots, "shape_t0.2");
    // Seen from 30° about z and 20° up (a side view would hide the cloth's depth), with
    // the directions of x, y and z drawn in the key.
    assert!(
        shape.has_text("seen from 30° about z, 20° up") && shape.has_text("up the view (m)"),
        "{:?}",
        shape.texts
    );
    for axis in ["x", "y", "z"] {
        assert!(
            shape.texts.iter().any(|t| t.trim() == axis),
            "{:?}",
            shape.texts
        );
    }
    let y = check_pair(&plots, "y_free_nodes");
    assert!(y.has_text("z(t) of 10 nodes"), "{:?}", y.texts);
}

#[test]
fn stale_snapshots_are_replaced_and_force_removes_the_drawings() {
    let out = common::fresh_dir("plots-stale");
    ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--animate",
        "--t-end",
        "1",
    ]));
    assert!(out.join("plots/shape_t0.1.png").exists());
    assert!(out.join("animation.gif").exists());
    ok(springnet(&["plot", s(&out), "--snapshots", "0.5"]));
    let plots: Vec<String> = std::fs::read_dir(out.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("shape_t"))
        .collect();
    assert_eq!(plots, ["shape_t0.5.png"], "{plots:?}");

    // Another scenario with --force: the old drawings go, a file of the user's stays.
    std::fs::write(out.join("plots/notes.txt"), "mine").unwrap();
    ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--force",
        "--t-end",
        "2",
        "--no-plots",
    ]));
    assert!(!out.join("animation.gif").exists());
    assert!(!out.join("plots/shape_t0.5.png").exists());
    assert!(out.join("plots/notes.txt").exists());
}

#[test]
fn animate_writes_a_gif_of_the_asked_length_and_rate() {
    use image::AnimationDecoder;
    let out = common::fresh_dir("plots-animate");
    ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--no-plots",
        "--t-end",
        "10",
    ]));
    let stdout = ok(springnet(&[
        "animate",
        s(&out),
        "--fps",
        "10",
        "--seconds",
        "2",
    ]));
    assert!(stdout.contains("20 frames"), "{stdout}");
    let file = std::io::BufReader::new(std::fs::File::open(out.join("animation.gif")).unwrap());
    let frames = image::codecs::gif::GifDecoder::new(file)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap();
    assert_eq!(frames.len(), 20);
    let ink = |f: &image::Frame| {
        f.buffer()
            .pixels()
            .filter(|p| p.0[..3] != [255, 255, 255])
            .count()
    };
    for frame in &frames {
        assert_eq!(frame.delay().numer_denom_ms(), (100, 1));
        assert_eq!(frame.buffer().width(), 640);
        assert!(ink(frame) > 5_000);
    }
    // Newcomer3 item 12: the colour bar keeps its colours (unstrained grey, the most
    // compressed blue, the most stretched red): the palette holds them exactly rather
    // than their nearest cube colours (which made a purple band).
    for colour in [[110, 115, 125], [33, 102, 172], [202, 0, 32]] {
        assert!(
            frames[0].buffer().pixels().any(|p| p.0[..3] == colour),
            "{colour:?} not in the first frame"
        );
    }
    // The network moves (and the time stamp changes) from frame to frame.
    assert_ne!(frames[0].buffer().as_raw(), frames[1].buffer().as_raw());
    assert_ne!(frames[5].buffer().as_raw(), frames[15].buffer().as_raw());

    let bad = springnet(&["animate", s(&out), "--fps", "500"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("animation_fps = 500"));
}

#[test]
fn plotting_a_run_described_by_flags_asks_for_its_scenario() {
    let dir = common::example("homework-b");
    let out = common::fresh_dir("plots-flags");
    let stdout = ok(springnet(&[
        "run",
        "--nodes",
        s(&dir.join("nodes.txt")),
        "--springs",
        s(&dir.join("springs.txt")),
        "--fixed",
        "0,2",
        "--dt",
        "0.1",
        "--t-end",
        "1",
        "--out",
        s(&out),
    ]));
    // `run` itself has the network, so it draws (PNGs: 5 snapshots, y(t), energy).
    assert!(stdout.contains("plots: 7 files"), "{stdout}");
    // A folder of springnet before 0.2 has no resolved scenario (tests/settings.rs: with it).
    std::fs::remove_file(out.join("scenario.resolved.toml")).unwrap();
    let bad = springnet(&["plot", s(&out)]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(stderr.contains("give it with --scenario"), "{stderr}");
}

#[test]
fn npy_results_and_node_subsets_are_plotted_from_what_the_files_hold() {
    let out = common::fresh_dir("plots-npy-subset");
    let stdout = ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--format",
        "npy",
        "--output-nodes",
        "3",
        "--t-end",
        "5",
        "--svg",
    ]));
    // No shapes (the springs' other ends are not in the files), y(t) of node 3 only.
    assert!(stdout.contains("no shape snapshots"), "{stdout}");
    let y = check_pair(&out.join("plots"), "y_free_nodes");
    assert!(
        y.has_text("node 3") && !y.has_text("node 1"),
        "{:?}",
        y.texts
    );
    let bad = springnet(&["animate", s(&out)]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("an animation needs every node"));

    let all = common::fresh_dir("plots-npy");
    ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&all),
        "--format",
        "npy",
        "--t-end",
        "5",
        "--svg",
    ]));
    let shape = check_pair(&all.join("plots"), "shape_t1");
    assert!(
        shape.has_text("t = 1 s (frame 10 of frames 0–50)"),
        "{:?}",
        shape.texts
    );
}

#[test]
fn a_static_run_draws_its_initial_shape_and_its_equilibrium() {
    let out = common::fresh_dir("plots-static");
    let stdout = ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--method",
        "static",
        "--out",
        s(&out),
        "--animate",
        "--svg",
    ]));
    assert!(stdout.contains("plots: 4 files"), "{stdout}");
    let plots = out.join("plots");
    let initial = check_pair(&plots, "shape_t0");
    assert!(initial.has_text("initial shape, t = 0"));
    let equilibrium = check_pair(&plots, "shape_equilibrium");
    assert!(
        equilibrium.has_text("static equilibrium (residual"),
        "{:?}",
        equilibrium.texts
    );
    // Both on the same axes: the fixed nodes sit on the same pixels.
    let fixed = |svg: &Svg| svg.marks("fixed-nodes");
    assert_eq!(fixed(&initial), fixed(&equilibrium));
    assert!(!out.join("animation.gif").exists());
    let bad = springnet(&["animate", s(&out)]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no motion to animate"));
}

#[test]
fn an_error_quotes_its_cause_once() {
    // A run's folder, drawn with a scenario file that is not there.
    let (out, _) = common::run_ok(
        "plots-error-once",
        &[&homework_b_scenario(), "--t-end", "0.3", "--no-plots"],
    );
    let bad = springnet(&["plot", s(&out), "--scenario", s(&out.join("missing.toml"))]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(stderr.matches("(os error 2)").count(), 1, "{stderr}");
}

#[test]
fn plot_refuses_a_scenario_whose_network_changed_since_the_run() {
    let dir = common::example("homework-b");
    let scenario = common::write_case(
        "plots-changed-network",
        &std::fs::read_to_string(dir.join("nodes.txt")).unwrap(),
        &std::fs::read_to_string(dir.join("springs.txt")).unwrap(),
        "fixed = [0, 2]",
        "dt = 0.1\nend = 1.0",
    );
    let out = common::fresh_dir("plots-changed-network-out");
    ok(springnet(&[
        "run",
        s(&scenario),
        "--out",
        s(&out),
        "--no-plots",
    ]));
    // Another stiffness: the same node count, so only the fingerprint tells.
    let springs = scenario.with_file_name("springs.txt");
    let text = std::fs::read_to_string(&springs)
        .unwrap()
        .replace("0, 1, 10", "0, 1, 11");
    std::fs::write(&springs, text).unwrap();
    let bad = springnet(&["plot", s(&out)]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("is not the one that made the results"),
        "{stderr}"
    );
    assert!(!out.join("plots").exists());
}

#[test]
fn pictures_are_byte_identical_across_runs_and_thread_counts() {
    let out = common::fresh_dir("plots-deterministic");
    ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--t-end",
        "5",
        "--animate",
        "--svg",
    ]));
    let read = |name: &str| std::fs::read(out.join(name)).unwrap();
    let names = [
        "plots/shape_t1.png",
        "plots/shape_t1.svg",
        "plots/energy.png",
        "animation.gif",
    ];
    let first: Vec<Vec<u8>> = names.iter().map(|n| read(n)).collect();
    for threads in ["1", "2"] {
        let status = springnet_command()
            .args(["animate", s(&out), "--seconds", "10"])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(status.status.success());
        ok(springnet(&["plot", s(&out)]));
        for (name, before) in names.iter().zip(&first) {
            assert!(
                read(name) == *before,
                "{name} differs with {threads} threads"
            );
        }
    }
}

#[test]
fn a_run_whose_plots_fail_keeps_its_results_and_exits_1() {
    // A bad plot setting (plot_nodes = [99]) is refused before the run now
    // (tests/manifest.rs); a picture that cannot be put in place still fails after it:
    // a user's own file where a snapshot would go is never overwritten.
    let dir = common::example("homework-b");
    let scenario = common::write_case(
        "plots-fail-after-run",
        &std::fs::read_to_string(dir.join("nodes.txt")).unwrap(),
        &std::fs::read_to_string(dir.join("springs.txt")).unwrap(),
        "fixed = [0, 2]",
        "dt = 0.1\nend = 1.0",
    );
    let out = common::fresh_dir("plots-fail-after-run-out");
    std::fs::create_dir_all(out.join("plots")).unwrap();
    std::fs::write(out.join("plots/shape_t0.png"), "mine").unwrap();
    // Hostile trial 3, D4: refused before step 1 (exit 2), not after the run.
    let output = springnet(&["run", s(&scenario), "--out", s(&out), "--force"]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("plots/shape_t0.png") && stderr.contains("not written by springnet"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("plots/shape_t0.png")).unwrap(),
        "mine"
    );
    assert!(!out.join("trajectory.csv").exists());
}

/// Issue newcomer3 item 5: the help says SVG comes only with `--svg`.
#[test]
fn the_help_says_svg_comes_only_with_the_svg_flag() {
    for args in [&["--help"][..], &["plot", "--help"]] {
        let help = ok(springnet(args));
        assert!(!help.contains("PNG and SVG"), "{args:?}: {help}");
        assert!(
            help.contains("PNG (and SVG with --svg)"),
            "{args:?}: {help}"
        );
    }
}

/// `animate` of a folder whose frame files hold no complete frame names the folder
/// (hostile trial 7: "no complete frame in the results" said neither which nor why).
#[test]
fn animating_a_run_without_frames_names_its_folder() {
    let (out, _) = common::run_ok(
        "animate-no-frames",
        &[
            &common::homework_b_scenario(),
            "--t-end",
            "0.3",
            "--no-plots",
        ],
    );
    keep_only_the_header(&out.join("trajectory.csv"));
    let output = common::springnet(&["animate", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "no complete frame in the results in `{}`",
            out.display()
        )),
        "{stderr}"
    );
}

/// y(t) and the energy thin 100,001 frames alike, and the run says so once (newcomer
/// trial 5: the note was printed twice).
#[test]
fn the_thinned_frames_note_is_printed_once() {
    let out = common::fresh_dir("thinned-note");
    let stdout = ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--dt",
        "1e-3",
        "--out",
        s(&out),
    ]));
    assert_eq!(
        stdout.matches("time-series plots use").count(),
        1,
        "{stdout}"
    );
}

/// `plot` and `animate` of a folder that holds no run say so, and what to give instead
/// (newcomer trial 5: "cannot read `DIR/summary.json`: No such file or directory").
#[test]
fn plotting_a_folder_without_a_run_says_it_holds_none() {
    let dir = common::fresh_dir("plot-no-run");
    for command in ["plot", "animate"] {
        let output = springnet(&[command, s(&dir)]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{command}: {stderr}");
        assert!(
            stderr.contains(
                "holds no springnet run (it has no summary.json): give the output folder of a run"
            ),
            "{command}: {stderr}"
        );
    }
}

/// `plot` of a run whose frame file holds no complete frame draws nothing, not even the
/// energy, which is drawn beside the opening of the frame file: no staged file is left
/// behind, and the earlier pictures stay as they were (hostile trial 8: its snapshots and
/// SVGs were removed as stale).
#[test]
fn plotting_a_run_without_frames_draws_nothing_and_keeps_the_earlier_pictures() {
    let (out, _) = common::run_ok(
        "plot-no-frames",
        &[&common::homework_b_scenario(), "--t-end", "0.3", "--svg"],
    );
    let pictures = common::files_with_bytes;
    let before = pictures(&out.join("plots"));
    assert!(before.len() >= 10, "{} pictures", before.len());
    keep_only_the_header(&out.join("trajectory.csv"));
    assert!(out.join("energy.csv").exists());
    for svg in [false, true] {
        let mut args = vec!["plot", s(&out)];
        if svg {
            args.push("--svg");
        }
        let output = springnet(&args);
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(output.status.success(), "{output:?}");
        assert!(
            stdout.contains("no complete frame in the results: nothing to plot"),
            "{stdout}"
        );
        let after = pictures(&out.join("plots"));
        let names = |p: &[(String, Vec<u8>)]| p.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&after), names(&before));
        assert!(after == before, "a picture changed");
    }
}

/// `plot` and `animate` of a folder that does not exist say so, and make no folder
/// (newcomer trial 5: it was said to "hold no springnet run").
#[test]
fn plotting_a_folder_that_does_not_exist_says_so() {
    let dir = common::fresh_dir("plot-missing").join("not-there");
    for command in ["plot", "animate"] {
        let output = springnet(&[command, s(&dir)]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{command}: {stderr}");
        assert!(
            stderr.contains(&format!(
                "`{}` does not exist: give the output folder of a run",
                dir.display()
            )),
            "{command}: {stderr}"
        );
        assert!(!dir.exists(), "{command} made the folder");
    }
}

/// Cuts the frame file `path` back to its header line: a run with no complete frame.
fn keep_only_the_header(path: &std::path::Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let header = text.lines().next().unwrap();
    std::fs::write(path, format!("{header}\n")).unwrap();
}

/// The pictures `springnet run` draws right after its steps take the frames it kept in
/// memory as it wrote them (`ScenarioRun::frames`); `springnet plot` draws them again
/// from the files. They are the same to the byte: homework (b) at Δt = 1 ms (100,001
/// frames, of which y(t) and the energy draw 4,000), a run that writes two of its nodes,
/// a 3D cloth, actuators (the walker, and an actuator away from 1 at t = 0, stepped and
/// static) and breaking springs.
#[test]
fn pictures_drawn_from_frames_kept_in_memory_are_those_drawn_from_the_files() {
    let dir = common::fresh_dir("plots-kept-frames");
    let b = common::example("homework-b");
    let some_nodes = dir.join("some-nodes.toml");
    std::fs::write(
        &some_nodes,
        format!(
            "nodes = {:?}\nsprings = {:?}\nfixed = [0, 2]\nmass = 1.0\n\
             [time]\ndt = 0.1\nend = 5.0\n[output]\nnodes = [1, 3]\n",
            b.join("nodes.txt"),
            b.join("springs.txt"),
        ),
    )
    .unwrap();
    // Actuators whose factor at t = 0 is not 1: the run handed the drawing its network
    // at l(0), and the pictures applied the actuators over it again (hostile trial 26).
    let actuated = dir.join("actuated.toml");
    std::fs::write(
        &actuated,
        format!(
            "nodes = {:?}\nsprings = {:?}\nfixed = [0, 2]\nmass = 1.0\n\
             [time]\ndt = 0.01\nend = 3.0\n[output]\nsnapshots = [0, 1, 2.9]\n\
             [[actuator]]\nsprings = [0, 2]\namplitude = 0.3\nfrequency = 1.0\n\
             phase = 1.5707963267948966\n",
            b.join("nodes.txt"),
            b.join("springs.txt"),
        ),
    )
    .unwrap();
    let drape = common::example("drape").join("scenario.toml");
    let walker = common::example("walker").join("scenario.toml");
    let notched = common::example("notched-sheet").join("scenario.toml");
    let homework = homework_b_scenario();
    let cases: [(&str, Vec<&str>); 7] = [
        ("b-1ms", vec![&homework, "--dt", "1e-3"]),
        ("some-nodes", vec![s(&some_nodes)]),
        ("drape", vec![s(&drape)]),
        ("walker", vec![s(&walker)]),
        ("notched", vec![s(&notched)]),
        ("actuated", vec![s(&actuated)]),
        ("actuated-static", vec![s(&actuated), "--method", "static"]),
    ];
    for (name, args) in cases {
        let out = dir.join(name);
        let mut run = vec!["run"];
        run.extend(args.iter().copied());
        run.extend(["--out", s(&out), "--quiet"]);
        ok(springnet(&run));
        let from_run = dir.join(format!("{name}-from-run"));
        std::fs::rename(out.join("plots"), &from_run).unwrap();
        ok(springnet(&["plot", s(&out)]));
        let png = |dir: &std::path::Path| {
            let mut files = common::files_with_bytes(dir);
            files.retain(|(name, _)| name.ends_with(".png"));
            files
        };
        let (drawn, redrawn) = (png(&from_run), png(&out.join("plots")));
        let names: Vec<&String> = drawn.iter().map(|(name, _)| name).collect();
        // (No shapes of a run that writes only some nodes: y(t) and the energy.)
        let least = match name {
            "some-nodes" | "actuated-static" => 2,
            _ => 4,
        };
        assert!(drawn.len() >= least, "{name}: {names:?}");
        assert_eq!(
            names,
            redrawn.iter().map(|(name, _)| name).collect::<Vec<_>>(),
            "{name}"
        );
        for ((picture, a), (_, b)) in drawn.iter().zip(&redrawn) {
            assert!(a == b, "{name}: {picture:?} differs");
        }
    }
}

/// Where kept frames meet `--resume`: a run stopped by SIGINT and resumed keeps no frames
/// in memory (it wrote only the end of its trajectory.csv), so its pictures come from the
/// file, while the run that was never stopped draws from the frames it kept. An actuated
/// network (b) with a spring that breaks, so that the pictures apply both: the same
/// pictures, byte for byte.
#[test]
fn a_resumed_runs_pictures_are_those_of_the_run_never_stopped() {
    let scenario = common::resume::long_network_b(
        "plots-resumed-net",
        "break_strain = 0.3\n[[actuator]]\nsprings = [2]\namplitude = 0.1\nfrequency = 0.5",
    );
    let (whole, resumed) = common::resume::interrupt_resume_and_compare(
        "plots-resumed",
        &[s(&scenario), "--method", "verlet"],
        200,
        &["trajectory.csv", "energy.csv"],
    );
    let pictures = |dir: &std::path::Path| {
        let mut files = common::files_with_bytes(&dir.join("plots"));
        files.retain(|(name, _)| name.ends_with(".png"));
        files
    };
    let (a, b) = (pictures(&whole), pictures(&resumed));
    assert!(
        a.len() >= 4,
        "{:?}",
        a.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after the resume");
    }
}
