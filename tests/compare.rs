//! `springnet compare`: every method measured against the finest run, its table files
//! and overlay plots.

mod common;

use common::pictures::check_pair;
use common::{homework_b_scenario, ok, s, springnet};
use std::collections::HashMap;
use std::path::Path;

fn compare_rows(path: &Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|line| {
            header
                .iter()
                .zip(line.splitn(header.len(), ','))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn compare_measures_every_method_against_the_finest_run() {
    let out = common::fresh_dir("plots-compare");
    let stdout = ok(springnet(&[
        "compare",
        &homework_b_scenario(),
        "--methods",
        "implicit-euler,newmark,verlet,newmark",
        "--dt",
        "0.1,0.1,0.1,0.05",
        "--t-end",
        "10",
        "--out",
        s(&out),
    ]));
    assert!(stdout.contains("(reference)"), "{stdout}");
    let rows = compare_rows(&out.join("compare.csv"));
    assert_eq!(rows.len(), 4);
    let value = |row: usize, key: &str| rows[row][key].parse::<f64>().unwrap();
    assert_eq!(rows[3]["method"], "newmark");
    assert_eq!(value(3, "max_deviation"), 0.0);
    for (row, fields) in rows.iter().enumerate() {
        assert_eq!(value(row, "steps"), 10.0 / value(row, "dt"));
        assert_eq!(fields["status"], "\"completed\"");
    }
    // Implicit Euler damps (it keeps a tenth of the energy at most); Newmark and Verlet
    // keep it to within a few per cent at Δt = 0.1 s (issue 3's figures).
    assert!(value(0, "energy_lost_fraction") > 0.9);
    assert!(value(1, "energy_drift").abs() < 0.02);
    assert!(value(2, "energy_drift").abs() < 0.05);
    assert_eq!(value(2, "newton_iterations"), 0.0);

    // The distance of Newmark at 0.1 s from Newmark at 0.05 s, recomputed from the files:
    // every coarse frame k is fine frame 2k.
    let (_, coarse) = common::read_csv(&out.join("newmark_dt0.1/trajectory.csv"));
    let (_, fine) = common::read_csv(&out.join("newmark_dt0.05/trajectory.csv"));
    let mut worst: f64 = 0.0;
    for (k, row) in coarse.iter().enumerate() {
        let reference = &fine[2 * k];
        assert!((row[0] - reference[0]).abs() < 1e-12);
        for node in 0..4 {
            let dx = row[1 + 2 * node] - reference[1 + 2 * node];
            let dy = row[2 + 2 * node] - reference[2 + 2 * node];
            worst = worst.max(dx.hypot(dy));
        }
    }
    assert!(worst > 0.0);
    assert!(
        (value(1, "max_deviation") - worst).abs() <= 1e-12 * worst,
        "{} vs {worst}",
        value(1, "max_deviation")
    );

    let plots = out.join("plots");
    for stem in ["compare_y_node1", "compare_y_node3", "compare_energy"] {
        let chart = check_pair(&plots, stem);
        assert!(chart.has_text("implicit-euler Δt = 0.1 s"), "{stem}");
        assert!(chart.has_text("newmark Δt = 0.05 s"), "{stem}");
    }
}

#[test]
fn compare_keeps_a_diverging_run_and_says_when_it_stopped() {
    let out = common::fresh_dir("plots-compare-diverging");
    let stdout = ok(springnet(&[
        "compare",
        &homework_b_scenario(),
        "--methods",
        "verlet,forward-euler",
        "--dt",
        "0.01,0.01",
        "--t-end",
        "30",
        "--out",
        s(&out),
    ]));
    // Forward Euler diverges at t = 26.24 s on network (b) at Δt = 0.01 s (issue 3).
    assert!(stdout.contains("diverged at t = 26.24 s"), "{stdout}");
    let rows = compare_rows(&out.join("compare.csv"));
    assert_eq!(rows[1]["steps"], "2624");
    assert!(rows[1]["max_deviation"].parse::<f64>().unwrap() > 0.1);
    let bad = springnet(&[
        "compare",
        &homework_b_scenario(),
        "--methods",
        "verlet,newmark",
        "--dt",
        "0.1,0.2,0.3",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--dt has 3 values for 2 methods"));
    // A bad step is `--dt`'s, not the file's line 11 (`dt = 0.1`), and a tiny one
    // labels its run short (hostile trial 12: `verlet_dt0.000…` of 300 characters).
    for (dt, said) in [
        ("nan,0.1", "newmark_dtNaN: command line: `--dt NaN`"),
        ("0.1,1e-300", "verlet_dt1e-300: command line: `--dt 1e-300"),
    ] {
        let bad = springnet(&[
            "compare",
            &homework_b_scenario(),
            "--methods",
            "newmark,verlet",
            "--dt",
            dt,
            "--out",
            s(&common::fresh_dir("compare-bad-dt")),
        ]);
        let text = String::from_utf8_lossy(&bad.stderr).into_owned();
        assert_eq!(bad.status.code(), Some(2), "{text}");
        assert!(
            text.contains(said) && !text.contains("toml:"),
            "{dt}: {text}"
        );
    }
}
