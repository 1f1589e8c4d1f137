//! Nodal loads (`[[load]]`): closed-form statics, ramps and tables, loads on top of
//! gravity, the momentum balance of reactions and loads, and bad input with its key or
//! file and line.

mod common;

use common::case::{assert_mentions, equilibrium, reaction, run, Case};
use common::{read_csv, summary, write_case};

/// A point load `F` on the free end of one spring (k = 10 N, l = 1 m): the force in the
/// spring is `k ε` (the brief's convention, Hooke's law), so equilibrium is `ε = F/k`,
/// along the load, and the support's reaction is `−F`. In 2D and in 3D.
#[test]
fn a_point_load_on_a_single_spring_stretches_it_by_f_over_k() {
    let (k, f) = (10.0, 2.5);
    let case = write_case(
        "loads-point-2d",
        "0 0\n1 0\n",
        &format!("0 1 {k}\n"),
        &format!(
            "fixed = [0]\ngravity = [0.0, 0.0]\n[integrator]\nmethod = \"static\"\n\
             [[load]]\nnodes = [1]\nforce = [{f}, 0.0]"
        ),
        "dt = 1\nend = 1",
    );
    let out = run("loads-point-2d-out", &case, &[]);
    let x = equilibrium(&out);
    assert!((x[2] - (1.0 + f / k)).abs() < 1e-10, "{x:?}");
    assert!(x[3].abs() < 1e-10, "{x:?}");
    assert!((reaction(&out, 0, "x") + f).abs() < 1e-9);
    assert_eq!(
        summary(&out)["reactions"]["sum"][0].as_f64().unwrap(),
        reaction(&out, 0, "x")
    );

    // 3D, the spring along z with l = 2 m: ε = F/k, so the length is 2 (1 + F/k).
    let case = write_case(
        "loads-point-3d",
        "0 0 0\n0 0 2\n",
        &format!("0 1 {k}\n"),
        &format!(
            "fixed = [0]\ngravity = [0.0, 0.0, 0.0]\n[integrator]\nmethod = \"static\"\n\
             [[load]]\nnodes = [1]\nforce = [0.0, 0.0, {f}]"
        ),
        "dt = 1\nend = 1",
    );
    let out = run("loads-point-3d-out", &case, &[]);
    let x = equilibrium(&out);
    assert!((x[5] - 2.0 * (1.0 + f / k)).abs() < 1e-10, "{x:?}");
    assert!((reaction(&out, 0, "z") + f).abs() < 1e-9);
}

/// Loads add to gravity: a node hanging from a fixed one by one spring (k = 50 N, l = 1 m,
/// m = 2 kg) under a downward load F stretches by `ε = (m g + F)/k`.
#[test]
fn loads_add_to_gravity() {
    let (k, m, f) = (50.0, 2.0, 3.0);
    let case = write_case(
        "loads-gravity",
        "0 0\n0 -1\n",
        &format!("0 1 {k}\n"),
        &format!(
            "fixed = [0]\nmass = {m}\n[integrator]\nmethod = \"static\"\n\
             [[load]]\nnodes = [1]\nforce = [0.0, -{f}]"
        ),
        "dt = 1\nend = 1",
    );
    let x = equilibrium(&run("loads-gravity-out", &case, &[]));
    let expected = -(1.0 + (m * 9.81 + f) / k);
    assert!((x[3] - expected).abs() < 1e-10, "{} ≠ {expected}", x[3]);
}

/// A roller: node 1 held in y only (`[[motion]] dofs = "y"`), joined to the fixed node 0 by
/// a horizontal spring, under a horizontal load F and gravity. Statics of a two-force
/// member on a roller (the roller's reaction is normal to its track): the spring carries
/// F, so ε = F/k and node 1 slides to x = l (1 + F/k) at y = 0; the roller pushes up with
/// its node's weight m g, and the pin at node 0 takes −F along x and its own node's
/// weight.
#[test]
fn a_roller_held_in_y_slides_under_a_horizontal_load() {
    let (k, m, f) = (20.0, 0.5, 4.0);
    for method in ["static", "implicit-euler"] {
        let case = write_case(
            &format!("loads-roller-{method}"),
            "0 0\n1 0\n",
            &format!("0 1 {k}\n"),
            &format!(
                "fixed = [0]\nmass = {m}\n[integrator]\nmethod = \"{method}\"\ndamping = 5.0\n\
                 tolerance = 1e-10\n[[motion]]\nnodes = [1]\ndofs = \"y\"\n\
                 [[load]]\nnodes = [1]\nforce = [{f}, 0.0]"
            ),
            "dt = 0.01\nend = 20",
        );
        let out = run(&format!("loads-roller-{method}-out"), &case, &[]);
        let x: Vec<f64> = summary(&out)["final"]["positions"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|p| p.as_array().unwrap().iter().map(|c| c.as_f64().unwrap()))
            .collect();
        assert!((x[2] - (1.0 + f / k)).abs() < 1e-8, "{method}: {x:?}");
        assert_eq!(x[3], 0.0, "{method}: the roller keeps y");
        assert!((reaction(&out, 1, "y") - m * 9.81).abs() < 1e-8, "{method}");
        assert!((reaction(&out, 0, "x") + f).abs() < 1e-7, "{method}");
        assert!((reaction(&out, 0, "y") - m * 9.81).abs() < 1e-8, "{method}");
        let free_dofs = summary(&out)["free_dofs"].as_u64().unwrap();
        assert_eq!(free_dofs, 1, "{method}: only x of node 1 is free");
    }
}

/// A ramped load on one spring with a small mass (m = 1e-4 kg, k = 10 N, l = 1 m; the
/// period 2π √(m l/k) ≈ 0.02 s is far below the ramp's 1 s): quasi-static, so the strain
/// follows the load, ε(t) = F min(t/T, 1)/k, and after the ramp it stays at the static
/// limit F/k — which is also what `static` finds with the full load.
#[test]
fn a_ramped_load_reaches_the_static_limit_after_the_ramp() {
    let (k, f, ramp) = (10.0, 2.0, 1.0);
    let extra = |method: &str| {
        format!(
            "fixed = [0]\ngravity = [0.0, 0.0]\nmass = 1e-4\n[integrator]\nmethod = \"{method}\"\n\
             tolerance = 1e-12\n[[load]]\nnodes = [1]\nforce = [{f}, 0.0]\nramp = {ramp}"
        )
    };
    let case = write_case(
        "loads-ramp",
        "0 0\n1 0\n",
        &format!("0 1 {k}\n"),
        &extra("implicit-euler"),
        "dt = 0.01\nend = 3",
    );
    let out = run("loads-ramp-out", &case, &[]);
    let (_, rows) = read_csv(&out.join("trajectory.csv"));
    // Away from the start and the ramp's end: at a kink of the load the mass's inertia
    // (m Δv/Δt ≈ 2e-3 N here) shows for a few steps, which implicit Euler damps out.
    for row in rows.iter().filter(|r| settled(r[0], &[0.0, ramp])) {
        let t = row[0];
        let strain = row[3] - 1.0;
        let expected = f * (t / ramp).min(1.0) / k;
        assert!(
            (strain - expected).abs() < 1e-4 * f / k,
            "t = {t}: ε = {strain}, expected {expected}"
        );
    }
    let last = rows.last().unwrap();
    assert!((last[3] - 1.0 - f / k).abs() < 1e-9, "{last:?}");
    let (header, reactions) = read_csv(&out.join("reactions.csv"));
    assert_eq!(header, ["t", "rx0", "ry0"]);
    assert!((reactions.last().unwrap()[1] + f).abs() < 1e-8);

    let case = write_case(
        "loads-ramp-static",
        "0 0\n1 0\n",
        &format!("0 1 {k}\n"),
        &extra("static"),
        "dt = 0.01\nend = 3",
    );
    let x = equilibrium(&run("loads-ramp-static-out", &case, &[]));
    assert!(
        (x[2] - 1.0 - f / k).abs() < 1e-10,
        "static solves with the full load: {x:?}"
    );
}

/// Whether `t` is at least 0.1 s (ten steps) after each of the `kinks` it follows.
fn settled(t: f64, kinks: &[f64]) -> bool {
    kinks.iter().all(|&k| t < k || t >= k + 0.1)
}

/// A load from a table (with a CSV header line) on the quasi-static spring: linear
/// between rows, the last row held; `static` takes the last row.
#[test]
fn a_load_table_is_linear_between_rows_and_held_after_the_last() {
    let k = 10.0;
    let rows = "t,fx,fy\n0,0,0\n1,2,0\n2,2,0\n3,1,0\n";
    let force = |t: f64| match t {
        t if t < 1.0 => 2.0 * t,
        t if t < 2.0 => 2.0,
        t if t < 3.0 => 2.0 - (t - 2.0),
        _ => 1.0,
    };
    for method in ["implicit-euler", "static"] {
        let case = write_case(
            &format!("loads-table-{method}"),
            "0 0\n1 0\n",
            &format!("0 1 {k}\n"),
            &format!(
                "fixed = [0]\ngravity = [0.0, 0.0]\nmass = 1e-4\n[integrator]\n\
                 method = \"{method}\"\ntolerance = 1e-12\n[[load]]\nnodes = [1]\n\
                 table = \"load.csv\""
            ),
            "dt = 0.01\nend = 4",
        );
        std::fs::write(case.parent().unwrap().join("load.csv"), rows).unwrap();
        let out = run(&format!("loads-table-{method}-out"), &case, &[]);
        if method == "static" {
            assert!((equilibrium(&out)[2] - 1.0 - 1.0 / k).abs() < 1e-10);
            continue;
        }
        let (_, frames) = read_csv(&out.join("trajectory.csv"));
        for row in frames
            .iter()
            .filter(|r| settled(r[0], &[0.0, 1.0, 2.0, 3.0]))
        {
            let expected = force(row[0]) / k;
            assert!(
                (row[3] - 1.0 - expected).abs() < 1e-4,
                "t = {}: {}",
                row[0],
                row[3]
            );
        }
    }
}

/// The momentum balance of a dynamic run: the total momentum `P = Σ m v` changes by the
/// reactions plus every external force (gravity on all nodes, the loads), `dP/dt = Σ R +
/// Σ f_ext`, because the spring forces are internal (they cancel in pairs, Newton's third
/// law). In implicit Euler's discrete form, `(Pₙ₊₁ − Pₙ)/Δt = F(tₙ₊₁)`; Newmark's
/// average-acceleration rule gives `½ (F(tₙ) + F(tₙ₊₁))`. Here on a 3 × 3 lattice with a
/// pinned corner, a corner moving at constant velocity (its momentum constant), a
/// roller and two loads, to the solver's tolerance.
#[test]
fn reactions_and_external_forces_are_the_rate_of_change_of_momentum() {
    let nodes = "0 0\n1 0\n2 0\n0 -1\n1 -1\n2 -1\n0 -2\n1 -2\n2 -2\n";
    let springs = "0 1 40\n1 2 40\n3 4 40\n4 5 40\n6 7 40\n7 8 40\n0 3 40\n3 6 40\n1 4 40\n\
                   4 7 40\n2 5 40\n5 8 40\n0 4 20\n4 8 20\n2 4 20\n";
    let mass = 0.3;
    for (method, average) in [("implicit-euler", false), ("newmark", true)] {
        let case = write_case(
            &format!("loads-momentum-{method}"),
            nodes,
            springs,
            &format!(
                "mass = {mass}\n[integrator]\nmethod = \"{method}\"\ntolerance = 1e-11\n\
                 [[motion]]\nnodes = [0]\n[[motion]]\nnodes = [2]\nvelocity = [0.3, 0.1]\n\
                 [[motion]]\nnodes = [6]\ndofs = \"y\"\n\
                 [[load]]\nnodes = [8]\nforce = [2.0, -1.0]\nramp = 0.2\n\
                 [[load]]\nnodes = [4, 7]\nforce = [-0.5, 0.0]"
            ),
            "dt = 0.01\nend = 0.5",
        );
        let out = run(&format!("loads-momentum-{method}-out"), &case, &[]);
        let (_, v) = read_csv(&out.join("velocity.csv"));
        let (names, r) = read_csv(&out.join("reactions.csv"));
        assert_eq!(names, ["t", "rx0", "ry0", "rx2", "ry2", "ry6"]);
        // Σ f_ext at t: gravity on all 9 nodes, the ramped load, the steady one on 2 nodes.
        let external = |t: f64| {
            let ramp = (t / 0.2).min(1.0);
            [2.0 * ramp - 2.0 * 0.5, -ramp - 9.0 * mass * 9.81]
        };
        let force = |n: usize, a: usize| {
            let axis = ["rx", "ry"][a];
            let reactions: f64 = (1..r[n].len())
                .filter(|&c| names[c].starts_with(axis))
                .map(|c| r[n][c])
                .sum();
            reactions + external(r[n][0])[a]
        };
        let mut worst: f64 = 0.0;
        for n in 0..v.len() - 1 {
            let dt = v[n + 1][0] - v[n][0];
            for a in 0..2 {
                let momentum =
                    |row: &Vec<f64>| (0..9).map(|node| mass * row[1 + 2 * node + a]).sum::<f64>();
                let rate = (momentum(&v[n + 1]) - momentum(&v[n])) / dt;
                let expected = match average {
                    true => 0.5 * (force(n, a) + force(n + 1, a)),
                    false => force(n + 1, a),
                };
                worst = worst.max((rate - expected).abs());
            }
        }
        // The residual of each step is below 1e-11 N; the momentum of 9 nodes divided
        // by Δt carries the velocities' rounding (~1e-16 m/s × 0.3 kg / 0.01 s).
        assert!(worst < 1e-8, "{method}: the balance is off by {worst:e} N");
        assert_eq!(summary(&out)["status"], "completed");
    }
}

/// A case with two nodes on one spring, and `load` as its `[[load]]` table (and
/// `table`'s contents as `load.csv`, if any).
fn load_error(name: &str, load: &str, table: Option<&str>) -> String {
    let case =
        Case::new(name, "0 0\n1 0\n", "0 1 10\n").toml(&format!("fixed = [0]\n[[load]]\n{load}"));
    match table {
        Some(rows) => case.file("load.csv", rows),
        None => case,
    }
    .load_error()
}

#[test]
fn a_load_on_a_node_out_of_range_names_the_key() {
    let m = load_error("loads-bad-node", "nodes = [1, 7]\nforce = [1.0, 0.0]", None);
    assert_mentions(&m, &["`load[0].nodes`", "node 7", "2 nodes", "0 to 1"]);
}

#[test]
fn a_missing_load_table_is_an_error() {
    let m = load_error(
        "loads-bad-missing",
        "nodes = [1]\ntable = \"nowhere.csv\"",
        None,
    );
    assert_mentions(&m, &["cannot read", "nowhere.csv"]);
}

#[test]
fn a_load_table_unsorted_in_t_names_its_line() {
    let rows = "0 0 0\n1 1 0\n# a comment\n0.5 2 0\n";
    let m = load_error(
        "loads-bad-unsorted",
        "nodes = [1]\ntable = \"load.csv\"",
        Some(rows),
    );
    assert_mentions(
        &m,
        &[
            "load.csv:4:1",
            "t = 0.5 s is not after t = 1 s on line 2",
            "increasing t",
        ],
    );
}

#[test]
fn a_load_table_with_the_wrong_column_count_names_its_line() {
    let rows = "0 0 0\n1 1\n";
    let m = load_error(
        "loads-bad-columns",
        "nodes = [1]\ntable = \"load.csv\"",
        Some(rows),
    );
    assert_mentions(
        &m,
        &["load.csv:2", "found 2 fields", "`t fx fy` (s, then N)"],
    );
    let m = load_error(
        "loads-bad-empty",
        "nodes = [1]\ntable = \"load.csv\"",
        Some("# nothing\n"),
    );
    assert_mentions(&m, &["load.csv", "no rows"]);
}

#[test]
fn a_bad_force_ramp_or_pair_of_keys_names_the_key() {
    for (name, load, parts) in [
        (
            "loads-bad-length",
            "nodes = [1]\nforce = [1.0]",
            &["`load[0].force`", "give 2 finite numbers (N)"][..],
        ),
        (
            "loads-bad-nan",
            "nodes = [1]\nforce = [nan, 0.0]",
            &["`load[0].force`", "finite"][..],
        ),
        (
            "loads-bad-ramp",
            "nodes = [1]\nforce = [1.0, 0.0]\nramp = 0.0",
            &["`load[0].ramp`", "> 0 (s)"][..],
        ),
        (
            "loads-bad-neither",
            "nodes = [1]",
            &["`load[0].force`", "missing"][..],
        ),
        (
            "loads-bad-both",
            "nodes = [1]\nforce = [1.0, 0.0]\ntable = \"load.csv\"",
            &["`load[0].table`", "not both"][..],
        ),
        (
            "loads-bad-empty-nodes",
            "nodes = []\nforce = [1.0, 0.0]",
            &["`load[0].nodes`", "no nodes"][..],
        ),
        (
            "loads-bad-key",
            "nodes = [1]\nforces = [1.0, 0.0]",
            &["scenario.toml:", "unknown field `forces`"][..],
        ),
    ] {
        assert_mentions(&load_error(name, load, None), parts);
    }
}

/// The energy figures of a loaded run are measured against the equilibrium at the end
/// (docs/loads.md). One spring (k = 10 N, l = 1 m) and 1 kg, no gravity, pulled from rest
/// by a constant F = 2 N: the conserved energy is K + E − F x, so the energy available
/// above the loaded equilibrium (ε = F/k, E = ½ k l ε²) is
/// `F·(x_eq − x₀) − ½ k l ε² = F² l / (2k) = 0.2 J`, whatever the last state is.
/// Newmark (average acceleration) conserves the energy of this linear spring, so it
/// loses none of it; implicit Euler damps the oscillation (ω Δt = 0.32) away over 400
/// steps, so it loses nearly all.
#[test]
fn a_loaded_runs_energy_is_measured_against_the_loaded_equilibrium_at_the_end() {
    let (f, k, l) = (2.0, 10.0, 1.0);
    let available = f * f * l / (2.0 * k);
    for (method, dt, lost_range) in [
        ("newmark", "0.01", -1e-9..1e-9),
        ("implicit-euler", "0.1", 0.999..1.0 + 1e-9),
    ] {
        let path = Case::new(&format!("load-energy-{method}"), "0 0\n1 0\n", "0 1 10\n")
            .toml(&format!(
                "fixed = [0]\nmass = 1.0\ngravity = [0.0, 0.0]\n\
                 [integrator]\nmethod = \"{method}\"\n[[load]]\nnodes = [1]\nforce = [{f}, 0.0]"
            ))
            .time(&format!("dt = {dt}\nend = 40.0"))
            .write();
        let out = run(&format!("load-energy-{method}-out"), &path, &["--quiet"]);
        let s = summary(&out);
        let energy = &s["energy"];
        assert_eq!(energy["reference_at_end"], true, "{method}");
        let got = energy["available"].as_f64().unwrap();
        assert!(
            (got / available - 1.0).abs() < 1e-9,
            "{method}: available {got} J, closed form {available} J"
        );
        let lost = s["energy_lost_fraction"].as_f64().unwrap();
        assert!(lost_range.contains(&lost), "{method}: lost {lost}");
    }
}
