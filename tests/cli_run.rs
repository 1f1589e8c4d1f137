//! `springnet run` end to end: the README command, the output files, flag-only runs,
//! output strides, methods and their settings, and a run that fails part-way.

mod common;

use common::{homework_b_scenario, run_into, run_ok, springnet, summary};
use std::path::Path;

#[test]
fn readme_command_writes_the_result_files() {
    let (out, output) = run_ok("cli-readme", &[&homework_b_scenario()]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains(&format!("{}/trajectory.csv", out.display())),
        "{stdout}"
    );

    let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
    assert_eq!(header.join(","), "t,x0,y0,x1,y1,x2,y2,x3,y3");
    assert_eq!(rows.len(), 1001);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], if k == 1000 { 100.0 } else { k as f64 * 0.1 });
        assert_eq!(
            (row[1], row[2], row[5], row[6]),
            (0.0, 0.0, 2.0, 0.0),
            "fixed nodes stay"
        );
    }
    let (vheader, vrows) = common::read_csv(&out.join("velocity.csv"));
    assert_eq!(vheader.join(","), "t,vx0,vy0,vx1,vy1,vx2,vy2,vx3,vy3");
    assert_eq!(vrows.len(), 1001);

    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["method"], "implicit-euler");
    assert_eq!(
        (s["dt"].as_f64(), s["t_end"].as_f64()),
        (Some(0.1), Some(100.0))
    );
    assert_eq!(s["steps"], 1000);
    let total = s["newton_iterations"]["total"].as_u64().unwrap();
    let max = s["newton_iterations"]["max"].as_u64().unwrap();
    assert!(total > 0 && (1..=50).contains(&max), "{total} {max}");
    assert!(s["wall_seconds"].as_f64().unwrap() >= 0.0);
    assert_eq!(s["final"]["t"].as_f64(), Some(100.0));
    // The summary's final positions are the last CSV row, bit for bit.
    let last = rows.last().unwrap();
    for node in 0..4 {
        for a in 0..2 {
            let json = s["final"]["positions"][node][a].as_f64().unwrap();
            assert_eq!(json.to_bits(), last[1 + 2 * node + a].to_bits());
        }
    }
}

#[test]
fn csv_floats_read_back_bit_exact() {
    let (out, _) = run_ok("cli-roundtrip", &[&homework_b_scenario(), "--t-end", "3"]);
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut checked = 0;
    for line in text.lines().skip(1) {
        for field in line.split(',') {
            let value: f64 = field.parse().unwrap();
            // The shortest text that reads back as the same bits.
            assert_eq!(format!("{value:?}"), field);
            checked += 1;
        }
    }
    assert_eq!(checked, 31 * 9);
}

#[test]
fn flags_alone_give_the_same_run_as_the_scenario_file() {
    let (a, _) = run_ok("cli-flags-file", &[&homework_b_scenario()]);
    let dir = common::example("homework-b");
    let (b, _) = run_ok(
        "cli-flags-only",
        &[
            "--nodes",
            dir.join("nodes.txt").to_str().unwrap(),
            "--springs",
            dir.join("springs.txt").to_str().unwrap(),
            "--fixed",
            "0,2",
            "--mass",
            "1",
            "--gravity",
            "0,-9.81",
            "--dt",
            "0.1",
            "--t-end",
            "100",
        ],
    );
    for file in ["trajectory.csv", "velocity.csv"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn flags_alone_must_name_the_inputs() {
    let output = springnet(&["run", "--dt", "0.1"]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--nodes, --springs, --t-end"), "{stderr}");
}

#[test]
fn every_keeps_the_first_the_last_and_each_nth_step() {
    let (out, _) = run_ok("cli-every", &[&homework_b_scenario(), "--every", "300"]);
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times, vec![0.0, 30.0, 60.0, 90.0, 100.0]);
    assert_eq!(summary(&out)["frames"], 5);
}

#[test]
fn end_time_that_is_not_a_whole_number_of_steps_is_reached_exactly() {
    let (out, _) = run_ok(
        "cli-uneven",
        &[&homework_b_scenario(), "--dt", "0.3", "--t-end", "1"],
    );
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times, vec![0.0, 0.3, 0.6, 0.8999999999999999, 1.0]);
}

/// A run that cannot converge stops with a typed error naming the step, the time and the
/// residual, exits 1, and leaves every completed frame and a "failed" summary on disk.
#[test]
fn a_failing_run_keeps_what_it_computed() {
    // Node 1 starts with no vertical stiffness and falls; one Newton iteration cannot
    // bring that first step's residual below 1e-9 N.
    let scenario = common::write_case(
        "cli-failing",
        "0, 0\n1, 0\n2, 0\n",
        "0, 1, 1e4\n1, 2, 1e4\n",
        "fixed = [0, 2]\n[integrator]\nmax_iterations = 1\ntolerance = 1e-9",
        "dt = 0.5\nend = 10.0",
    );
    let (out, output) = run_into("cli-failing-out", &[scenario.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("step 1 (t = 0 s → 0.5 s) failed"),
        "{stderr}"
    );
    assert!(
        stderr.contains("did not converge in 1 iteration:"),
        "{stderr}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    assert!(s["error"].as_str().unwrap().contains("residual"));
    assert_eq!(s["steps"], 0);
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    assert_eq!(rows.len(), 1, "the initial frame is on disk");
}

#[test]
fn help_is_useful() {
    let output = springnet(&["--help"]);
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success());
    assert!(
        text.contains("run") && text.contains("ε = L/l − 1"),
        "{text}"
    );
    let output = springnet(&["run", "--help"]);
    let text = String::from_utf8_lossy(&output.stdout);
    for flag in [
        "--out",
        "--dt",
        "--t-end",
        "--method",
        "--nodes",
        "--springs",
        "--fixed",
        "--gravity",
        "implicit-euler",
    ] {
        assert!(
            text.contains(flag),
            "run --help should mention {flag}:\n{text}"
        );
    }
}

/// A 3D network: the dimension comes from the column count, gravity defaults to
/// `[0, 0, −9.81]` and the CSV headers gain `z`.
#[test]
fn three_dimensional_run() {
    let scenario = common::write_case(
        "cli-3d",
        "0 0 0\n1 0 0\n0 1 0\n0.5 0.5 -0.5\n",
        "0 3 50\n1 3 50\n2 3 50\n",
        "fixed = [0, 1, 2]",
        "dt = 0.05\nend = 20.0",
    );
    let (out, _) = run_ok("cli-3d-out", &[scenario.to_str().unwrap()]);
    let (header, rows) = common::read_csv(&out.join("trajectory.csv"));
    assert_eq!(header[..4].join(","), "t,x0,y0,z0");
    assert_eq!(header.len(), 1 + 4 * 3);
    let last = rows.last().unwrap();
    // Node 3 sags below its start and, at rest, three equal tensions balance m g.
    assert!(last[12] < -0.5, "z3 = {}", last[12]);
    let s = summary(&out);
    assert_eq!(s["dim"], 3);
    assert_eq!(s["final"]["positions"][3].as_array().unwrap().len(), 3);
    let force_z: f64 = (0..3)
        .map(|anchor| {
            let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]][anchor];
            let d: Vec<f64> = (0..3).map(|c| last[10 + c] - a[c]).collect();
            let length = d.iter().map(|v| v * v).sum::<f64>().sqrt();
            let rest = ((0.5 - a[0]).powi(2) + (0.5 - a[1]).powi(2) + 0.25f64).sqrt();
            -50.0 * (length / rest - 1.0) * d[2] / length
        })
        .sum();
    assert!(
        (force_z - 9.81).abs() < 1e-3,
        "vertical spring force {force_z} N balances m g"
    );
}

/// `masses = "file"` gives each node its own mass: a 3 kg node on a spring of k = 100 N
/// and l = 1 m settles at the static stretch m g l / k = 0.2943 m.
#[test]
fn masses_file_sets_each_node_mass() {
    let scenario = common::write_case(
        "cli-masses",
        "0 0\n0 -1\n",
        "0 1 100\n",
        "fixed = [0]\nmasses = \"masses.txt\"",
        "dt = 0.05\nend = 60.0",
    );
    std::fs::write(scenario.with_file_name("masses.txt"), "1.0\n3.0\n").unwrap();
    let (out, _) = run_ok("cli-masses-out", &[scenario.to_str().unwrap()]);
    let y = summary(&out)["final"]["positions"][1][1].as_f64().unwrap();
    assert!((y + 1.0 + 3.0 * 9.81 / 100.0).abs() < 1e-6, "y = {y}");
}

#[test]
fn static_method_writes_the_equilibrium_to_the_summary() {
    let (out, output) = run_ok(
        "cli-static",
        &[&homework_b_scenario(), "--method", "static"],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("static equilibrium: residual"), "{stdout}");
    let s = summary(&out);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["method"], "static");
    let residual = s["equilibrium"]["residual_norm"].as_f64().unwrap();
    // Within 1e-10 of the force scale, the stiffest spring's 20 N (issue 12).
    assert!(residual <= 2e-9, "{residual}");
    // Node 1 hangs below its start; the fixed nodes stay.
    let positions = &s["equilibrium"]["positions"];
    assert!(positions[1][1].as_f64().unwrap() < -1.0);
    assert_eq!(positions[2], serde_json::json!([2.0, 0.0]));
    assert_eq!(s["final"]["positions"], *positions);
    assert!(!out.join("trajectory.csv").exists());
}

#[test]
fn diverging_explicit_run_exits_1_with_the_stability_limit() {
    let (out, output) = run_into(
        "cli-diverge",
        &[
            &homework_b_scenario(),
            "--method",
            "forward-euler",
            "--dt",
            "0.01",
        ],
    );
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("forward-euler diverged at step"),
        "{stderr}"
    );
    assert!(stderr.contains("Δt_crit = 2/ω_max = 0.3651 s"), "{stderr}");
    // The energy grew past any share of what was available: said as a gain, in times
    // (it read "lost -26508867.25 %": newcomer trial 7).
    let stdout = String::from_utf8_lossy(&output.stdout);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("  energy: "))
        .unwrap_or_else(|| panic!("no energy line: {stdout}"));
    assert!(
        line.starts_with("  energy: gained ") && line.contains(" times the 16.619413 J available"),
        "{line}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    let gained = -s["energy_lost_fraction"].as_f64().unwrap();
    let shown: f64 = line["  energy: gained ".len()..]
        .split(' ')
        .next()
        .and_then(|g| g.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(
        gained > 10.0 && (shown / gained - 1.0).abs() < 1e-3,
        "{line}: {gained}"
    );
    let steps = s["steps"].as_u64().unwrap() as usize;
    assert!(steps > 100 && steps < 10_000, "{steps}");
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    assert_eq!(
        rows.len(),
        steps + 1,
        "every step up to the blow-up is on disk"
    );
    let (_, energy) = common::read_csv(&out.join("energy.csv"));
    assert_eq!(energy.len(), steps + 1);
    let dt_crit = s["stability_limit"]["dt_crit"].as_f64().unwrap();
    assert!((dt_crit - 2.0 / 30f64.sqrt()).abs() < 1e-9, "{dt_crit}");
}

#[test]
fn newmark_parameters_and_damping_reach_the_run() {
    let (out, _) = run_ok(
        "cli-newmark-parameters",
        &[
            &homework_b_scenario(),
            "--method",
            "newmark",
            "--beta",
            "0.3",
            "--gamma",
            "0.6",
            "--damping",
            "0.5",
            "--t-end",
            "1",
        ],
    );
    let s = summary(&out);
    assert_eq!(s["damping"], 0.5);
    assert_eq!(s["newmark"], serde_json::json!({"beta": 0.3, "gamma": 0.6}));
}

#[test]
fn damped_newmark_run_counts_the_dissipated_energy() {
    let (out, _) = run_ok(
        "cli-damped",
        &[
            &homework_b_scenario(),
            "--method",
            "newmark",
            "--damping",
            "0.5",
            "--dt",
            "0.01",
            "--t-end",
            "20",
            "--every",
            "10",
        ],
    );
    let s = summary(&out);
    let (header, rows) = common::read_csv(&out.join("energy.csv"));
    assert_eq!(
        header.join(","),
        "t,kinetic,elastic,gravity,total,dissipated"
    );
    assert_eq!(rows.len(), 201);
    let last = rows.last().unwrap();
    assert_eq!(last[4], last[1] + last[2] + last[3]);
    // The damper took nearly all the available energy (e^{−c t} = e^{−10}), and the
    // balance closes: total + dissipated stays E₀ up to Newmark's O(Δt²) error, measured
    // at −1.0e-4 of the available energy here (−9.8e-3 at Δt = 0.1).
    let available = s["energy"]["available"].as_f64().unwrap();
    assert!(last[5] > 0.99 * available, "{} of {available}", last[5]);
    let drift = s["energy_drift"].as_f64().unwrap();
    assert!(drift.abs() < 1e-3, "{drift}");
}

#[test]
fn no_energy_flag_skips_the_energy_file() {
    let (out, _) = run_ok(
        "cli-no-energy",
        &[&homework_b_scenario(), "--no-energy", "--t-end", "1"],
    );
    assert!(!out.join("energy.csv").exists());
    let s = summary(&out);
    assert!(s["energy_lost_fraction"].is_null());
    assert!(s.get("energy").is_none());
}

/// Reads a 2-D little-endian float64 NPY file: its shape and values, checking the header
/// against the NPY 1.0 format (magic, version, 64-byte alignment, dictionary).
fn read_npy(path: &Path) -> ((usize, usize), Vec<f64>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + header_len) % 64, 0, "header padded to 64 bytes");
    let dict = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(dict.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': ("));
    assert!(dict.ends_with('\n'));
    let shape = dict
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap();
    let dims: Vec<usize> = shape
        .split(',')
        .map(|d| d.trim().parse().unwrap())
        .collect();
    let data: Vec<f64> = bytes[10 + header_len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len(), dims[0] * dims[1]);
    ((dims[0], dims[1]), data)
}

#[test]
fn npy_output_of_chosen_nodes_holds_the_csv_values() {
    let (csv, _) = run_ok("cli-npy-csv", &[&homework_b_scenario(), "--t-end", "5"]);
    let (npy, output) = run_ok(
        "cli-npy",
        &[
            &homework_b_scenario(),
            "--t-end",
            "5",
            "--format",
            "npy",
            "--output-nodes",
            "1,3",
        ],
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("trajectory.npy"));
    assert!(!npy.join("trajectory.csv").exists());
    let (_, rows) = common::read_csv(&csv.join("trajectory.csv"));
    let ((frames, columns), values) = read_npy(&npy.join("trajectory.npy"));
    assert_eq!((frames, columns), (51, 5)); // t, x1, y1, x3, y3
    for (k, row) in rows.iter().enumerate() {
        let expected = [row[0], row[3], row[4], row[7], row[8]];
        assert_eq!(&values[k * 5..k * 5 + 5], &expected, "frame {k}");
    }
    let ((vframes, _), _) = read_npy(&npy.join("velocity.npy"));
    assert_eq!(vframes, 51);
    // Chosen nodes in CSV too: the header names them.
    let (subset, _) = run_ok(
        "cli-subset-csv",
        &[
            &homework_b_scenario(),
            "--t-end",
            "1",
            "--output-nodes",
            "3",
        ],
    );
    let (header, _) = common::read_csv(&subset.join("trajectory.csv"));
    assert_eq!(header.join(","), "t,x3,y3");
}

#[test]
fn bad_output_nodes_and_resuming_partial_output_are_refused() {
    let (_, output) = run_into(
        "cli-bad-output-node",
        &[&homework_b_scenario(), "--output-nodes", "9"],
    );
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("`--output-nodes 9`") && stderr.contains("node 9"),
        "{stderr}"
    );
    let (out, _) = run_ok(
        "cli-npy-resume",
        &[&homework_b_scenario(), "--t-end", "1", "--format", "npy"],
    );
    let resumed = springnet(&[
        "run",
        &homework_b_scenario(),
        "--t-end",
        "1",
        "--format",
        "npy",
        "--resume",
        out.to_str().unwrap(),
    ]);
    assert_eq!(resumed.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&resumed.stderr).contains("--resume needs the full state"));
}

/// The values of the `DataArray` named `name` (or the first unnamed one) under `parent`.
fn data_array(parent: roxmltree::Node<'_, '_>, name: Option<&str>) -> Vec<f64> {
    let array = parent
        .descendants()
        .find(|n| n.has_tag_name("DataArray") && n.attribute("Name") == name)
        .unwrap_or_else(|| panic!("no DataArray {name:?}"));
    array
        .text()
        .unwrap_or("")
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

#[test]
fn vtk_export_is_valid_xml_with_every_frame_and_its_time() {
    let (out, output) = run_ok(
        "cli-vtk",
        &[&homework_b_scenario(), "--t-end", "2", "--vtk"],
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("run.pvd"));
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let (_, velocities) = common::read_csv(&out.join("velocity.csv"));
    let pvd_text = std::fs::read_to_string(out.join("run.pvd")).unwrap();
    let pvd = roxmltree::Document::parse(&pvd_text).unwrap();
    let root = pvd.root_element();
    assert_eq!(root.attribute("type"), Some("Collection"));
    let sets: Vec<_> = root
        .descendants()
        .filter(|n| n.has_tag_name("DataSet"))
        .collect();
    assert_eq!(sets.len(), rows.len());
    for (set, row) in sets.iter().zip(&rows) {
        assert_eq!(
            set.attribute("timestep").unwrap().parse::<f64>().unwrap(),
            row[0]
        );
    }
    // The last frame: points, velocities, fixed flags, springs, strain and force.
    let last = sets.last().unwrap().attribute("file").unwrap();
    let vtp_text = std::fs::read_to_string(out.join(last)).unwrap();
    let vtp = roxmltree::Document::parse(&vtp_text).unwrap();
    let piece = vtp.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    assert_eq!(piece.attribute("NumberOfPoints"), Some("4"));
    assert_eq!(piece.attribute("NumberOfLines"), Some("4"));
    let points_node = piece.children().find(|n| n.has_tag_name("Points")).unwrap();
    let points = data_array(points_node, None);
    let row = rows.last().unwrap();
    for node in 0..4 {
        assert_eq!(
            &points[3 * node..3 * node + 3],
            &[row[1 + 2 * node], row[2 + 2 * node], 0.0]
        );
    }
    let velocity = data_array(piece, Some("velocity"));
    assert_eq!(velocity[3], velocities.last().unwrap()[3], "vx of node 1");
    assert_eq!(data_array(piece, Some("fixed")), [1.0, 0.0, 1.0, 0.0]);
    assert_eq!(
        data_array(piece, Some("connectivity")),
        [0.0, 1.0, 1.0, 2.0, 0.0, 3.0, 2.0, 3.0]
    );
    assert_eq!(data_array(piece, Some("offsets")), [2.0, 4.0, 6.0, 8.0]);
    let strain = data_array(piece, Some("strain"));
    let force = data_array(piece, Some("force"));
    // Spring 0 joins nodes 0 and 1 (k = 10 N, l = 1 m).
    let length = ((row[3] - row[1]).powi(2) + (row[4] - row[2]).powi(2)).sqrt();
    assert!((strain[0] - (length - 1.0)).abs() < 1e-15);
    assert_eq!(force[0], 10.0 * strain[0]);
}

#[test]
fn no_progress_bar_when_stderr_is_not_a_terminal() {
    // About a second of implicit steps: a terminal would show the bar.
    let (_, output) = run_ok(
        "cli-no-bar",
        &[
            &homework_b_scenario(),
            "--dt",
            "1e-5",
            "--t-end",
            "15",
            "--every",
            "100000",
        ],
    );
    // Only the network's warnings (node 1 of network (b)), no bar.
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.lines().all(|l| l.starts_with("warning: node 1 ")),
        "{stderr}"
    );
}

/// A static solve that fails (stiffnesses of 1e300 overflow the residual) reports its own
/// error, and no "error: plots" line about the equilibrium it has not got (hostile trial
/// 7: that line came first).
#[test]
fn a_failed_static_solve_reports_its_error_and_no_plot_error() {
    let case = common::write_case(
        "static-overflow",
        "0 0\n1 0\n2 0\n1 -1\n",
        "0 1 1e300\n1 2 1e300\n0 3 1e300\n2 3 1e300\n",
        "fixed = [0, 2]\nmass = 1.0\n[integrator]\nmethod = \"static\"",
        "dt = 0.1\nend = 1.0", // a static solve ignores its [time] table
    );
    let (out, output) = run_into("static-overflow-out", &[case.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("error: no static equilibrium found"),
        "{stderr}"
    );
    assert!(!stderr.contains("error: plots"), "{stderr}");
    assert_eq!(summary(&out)["status"], "failed");
}

/// Forward Euler's run line gives it no stability limit: the 2/ω_max bound is symplectic
/// Euler's and Verlet's, and forward Euler gains energy at every Δt without damping (its
/// line said "Δt ≤ 0.365148 s is stable for certain", then the run diverged: newcomer
/// trial 5).
#[test]
fn forward_euler_is_never_called_stable() {
    let (_, output) = run_ok(
        "forward-euler-limit",
        &[
            &homework_b_scenario(),
            "--method",
            "forward-euler",
            "--t-end",
            "1",
            "--no-plots",
        ],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("explicit stability limit at t = 0: none for forward-euler"),
        "{stdout}"
    );
    assert!(!stdout.contains("stable for certain"), "{stdout}");
    let (_, output) = run_ok(
        "verlet-limit",
        &[
            &homework_b_scenario(),
            "--method",
            "verlet",
            "--t-end",
            "1",
            "--no-plots",
        ],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("Δt ≤ 0.365148 s is stable for certain"),
        "{stdout}"
    );
}

/// A reader that goes away (`springnet run … | head -1`) stops the printing, not the run:
/// SIGPIPE used to kill it at its first line, before any picture, with `summary.json`
/// saying it was complete (hostile trial 10, D2).
#[test]
fn a_closed_standard_output_still_gets_the_run_its_pictures() {
    let out = common::fresh_dir("cli-closed-stdout");
    let mut child = common::springnet_command()
        .args(["run", &homework_b_scenario(), "--t-end", "2", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The read end closed before the run prints anything.
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "{:?}: {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(summary(&out)["status"], "completed");
    let pictures = std::fs::read_dir(out.join("plots")).unwrap().count();
    assert_eq!(pictures, 7, "shape_t0…t2, y_free_nodes, energy");
}
