//! Prescribed motion (`[[motion]]`): a chain pulled quasi-statically with its reactions,
//! every integrator on a moving support, the energy balance with the supports' work,
//! `fixed` as shorthand, bad input with its key or file and line, and a run with loads
//! and motion that resumes byte-identically after SIGINT.

mod common;

use common::case::{assert_mentions, run, Case};
use common::{read_csv, summary, write_case};
use springnet::io::{load_network, scenario::Scenario};

const CHAIN_NODES: &str = "0 0\n1 0\n2 0\n3 0\n4 0\n";
const CHAIN_SPRINGS: &str = "0 1 10\n1 2 10\n2 3 10\n3 4 10\n";

/// A chain of four springs (k = 10 N, l = 1 m, tiny masses 1e-6 kg, no gravity), node 0
/// held, node 4 pulled along x at v = 0.01 m/s. Quasi-static (the inertia forces `m a`
/// are negligible): every spring carries the same force, so with the total stretch v t
/// shared by four springs each has ε = v t / 4, and the reactions are `k ε` at the pulled
/// end and `−k ε` at the held one (series springs in equilibrium; Hooke's law with force
/// magnitude k ε).
#[test]
fn a_chain_pulled_slowly_has_reactions_k_epsilon_of_opposite_sign_at_both_ends() {
    let (k, v) = (10.0, 0.01);
    let case = write_case(
        "motion-chain",
        CHAIN_NODES,
        CHAIN_SPRINGS,
        &format!(
            "gravity = [0.0, 0.0]\nmass = 1e-6\n[integrator]\ntolerance = 1e-12\n\
             [[motion]]\nnodes = [0]\n[[motion]]\nnodes = [4]\nvelocity = [{v}, 0.0]"
        ),
        "dt = 0.01\nend = 1",
    );
    let out = run("motion-chain-out", &case, &[]);
    let (header, r) = read_csv(&out.join("reactions.csv"));
    assert_eq!(header, ["t", "rx0", "ry0", "rx4", "ry4"]);
    let (_, x) = read_csv(&out.join("trajectory.csv"));
    for (row, frame) in r.iter().zip(&x).filter(|(row, _)| row[0] >= 0.1) {
        let t = row[0];
        assert_eq!(
            frame[9],
            4.0 + v * t,
            "the pulled node is where its motion puts it"
        );
        let force = k * v * t / 4.0;
        assert!(
            (row[3] - force).abs() < 1e-6 * force.max(1e-3),
            "t = {t}: rx4 = {}",
            row[3]
        );
        assert!(
            (row[1] + force).abs() < 1e-6 * force.max(1e-3),
            "t = {t}: rx0 = {}",
            row[1]
        );
        assert_eq!((row[2], row[4]), (0.0, 0.0));
    }
    let sum = &summary(&out)["reactions"]["sum"];
    assert!(sum[0].as_f64().unwrap().abs() < 1e-9, "{sum}");
}

/// Each integrator keeps a moving support on its prescribed path exactly (a table
/// `d(t)`: up 0.1 m in 1 s, then held) and moves the free nodes toward the same answer:
/// each method within its accuracy of velocity Verlet at a 10× smaller Δt. A static solve
/// imposes the table's last row: the chain's three springs share the stretch, so the
/// free nodes sit at 1 + 0.1/3 and 2 + 0.2/3.
#[test]
fn every_method_honours_a_moving_support() {
    let nodes = "0 0\n1 0\n2 0\n3 0\n";
    let springs = "0 1 10\n1 2 10\n2 3 10\n";
    let scenario = |method: &str| {
        format!(
            "gravity = [0.0, 0.0]\nfixed = [0]\n[integrator]\nmethod = \"{method}\"\n\
             tolerance = 1e-12\n[[motion]]\nnodes = [3]\ntable = \"pull.csv\""
        )
    };
    let pull = "0 0 0\n1 0.1 0\n";
    let results = |method: &str, dt: &str| {
        let case = write_case(
            &format!("motion-methods-{method}-{dt}"),
            nodes,
            springs,
            &scenario(method),
            "dt = 0.001\nend = 2",
        );
        std::fs::write(case.parent().unwrap().join("pull.csv"), pull).unwrap();
        let out = run(
            &format!("motion-methods-{method}-{dt}-out"),
            &case,
            &["--dt", dt, "--every", "10"],
        );
        let (_, x) = read_csv(&out.join("trajectory.csv"));
        (x, out)
    };
    let (reference, _) = results("verlet", "0.0001");
    for (method, tolerance) in [
        ("verlet", 1e-5),
        ("newmark", 1e-4),
        ("symplectic-euler", 2e-3),
        ("forward-euler", 2e-3),
        ("implicit-euler", 5e-3),
    ] {
        let (x, _) = results(method, "0.001");
        let mut worst: f64 = 0.0;
        for (row, exact) in x.iter().zip(reference.iter().step_by(10)) {
            let t = row[0];
            assert!((exact[0] - t).abs() < 1e-12);
            let pulled = 3.0 + 0.1 * t.min(1.0);
            assert!(
                (row[7] - pulled).abs() < 1e-12,
                "{method}: t = {t}: x3 = {}",
                row[7]
            );
            assert_eq!(row[8], 0.0, "{method}");
            worst = worst
                .max((row[3] - exact[3]).abs())
                .max((row[5] - exact[5]).abs());
        }
        assert!(
            worst < tolerance,
            "{method}: {worst:e} m from the reference"
        );
    }
    let case = write_case(
        "motion-methods-static",
        nodes,
        springs,
        &scenario("static"),
        "dt = 1\nend = 1",
    );
    std::fs::write(case.parent().unwrap().join("pull.csv"), pull).unwrap();
    let out = run("motion-methods-static-out", &case, &[]);
    let x = &summary(&out)["equilibrium"]["positions"];
    assert!(
        (x[1][0].as_f64().unwrap() - (1.0 + 0.1 / 3.0)).abs() < 1e-10,
        "{x}"
    );
    assert!(
        (x[2][0].as_f64().unwrap() - (2.0 + 0.2 / 3.0)).abs() < 1e-10,
        "{x}"
    );
    assert!((x[3][0].as_f64().unwrap() - 3.1).abs() < 1e-15, "{x}");
}

/// The energy balance closes with moving supports and loads: `total + dissipated −
/// external − supports` stays at its start to the method's own error, which for
/// Newmark's average-acceleration rule falls as Δt² (its order): the chain pulled at
/// speed and loaded across, at Δt and Δt/2.
#[test]
fn the_energy_balance_closes_at_the_methods_order_with_moving_supports() {
    let case = write_case(
        "motion-energy",
        CHAIN_NODES,
        CHAIN_SPRINGS,
        "gravity = [0.0, 0.0]\nmass = 0.01\n[integrator]\nmethod = \"newmark\"\ntolerance = 1e-12\n\
         [[motion]]\nnodes = [0]\n[[motion]]\nnodes = [4]\nvelocity = [0.1, 0.0]\n\
         [[load]]\nnodes = [2]\nforce = [0.0, -0.1]\nramp = 0.5",
        "dt = 0.01\nend = 1",
    );
    let drift = |dt: &str| {
        let out = run(&format!("motion-energy-{dt}-out"), &case, &["--dt", dt]);
        let (header, rows) = read_csv(&out.join("energy.csv"));
        assert_eq!(
            header,
            ["t", "kinetic", "elastic", "gravity", "total", "external", "supports"]
        );
        let balance = |r: &Vec<f64>| r[4] - r[5] - r[6];
        let last = rows.last().unwrap();
        assert!(last[6] > 0.01, "the pulling support did work: {last:?}");
        let s = summary(&out);
        // (serde_json's default float parsing may miss the last bit.)
        let supports = s["energy"]["supports"].as_f64().unwrap();
        assert!(
            (supports - last[6]).abs() <= 1e-15 * last[6],
            "{supports} ≠ {}",
            last[6]
        );
        (balance(last) - balance(&rows[0])).abs()
    };
    let (coarse, fine) = (drift("0.01"), drift("0.005"));
    let order = (coarse / fine).log2();
    assert!(
        (1.8..2.2).contains(&order),
        "drift {coarse:e} → {fine:e} J: order {order}"
    );
    assert!(
        coarse < 1e-3 * 0.02,
        "drift {coarse:e} J of about 0.02 J of work"
    );
}

/// `fixed = [0]` and a `[[motion]]` holding node 0 are one thing: the same frames.
/// A zero load changes nothing either.
#[test]
fn fixed_is_shorthand_for_a_holding_motion() {
    let time = "dt = 0.01\nend = 0.5";
    let fixed = write_case(
        "motion-fixed",
        CHAIN_NODES,
        CHAIN_SPRINGS,
        "fixed = [0]",
        time,
    );
    let held = write_case(
        "motion-held",
        CHAIN_NODES,
        CHAIN_SPRINGS,
        "[[motion]]\nnodes = [0]\n[[load]]\nnodes = [3]\nforce = [0.0, 0.0]",
        time,
    );
    let (a, b) = (
        run("motion-fixed-out", &fixed, &[]),
        run("motion-held-out", &held, &[]),
    );
    for file in ["trajectory.csv", "velocity.csv"] {
        assert!(
            std::fs::read(a.join(file)).unwrap() == std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
    assert!(
        !a.join("reactions.csv").exists(),
        "no loads or motion: no reactions.csv"
    );
    let (header, _) = read_csv(&a.join("energy.csv"));
    assert_eq!(header, ["t", "kinetic", "elastic", "gravity", "total"]);
    assert_eq!(summary(&a).get("reactions"), None);
}

/// The chain with `extra` scenario lines (and `table` as `pull.csv`).
fn motion_error(name: &str, extra: &str, table: Option<&str>) -> String {
    let case = Case::new(name, CHAIN_NODES, CHAIN_SPRINGS).toml(extra);
    match table {
        Some(rows) => case.file("pull.csv", rows),
        None => case,
    }
    .load_error()
}

#[test]
fn a_node_in_two_motions_for_the_same_dof_names_the_key() {
    let m = motion_error(
        "motion-bad-twice",
        "[[motion]]\nnodes = [0, 4]\ndofs = \"x\"\n[[motion]]\nnodes = [4]\nvelocity = [0.1, 0.0]",
        None,
    );
    assert_mentions(
        &m,
        &[
            "`motion[1].nodes`",
            "motion 1 prescribes x of node 4",
            "motion 0 prescribes already",
        ],
    );
    let m = motion_error(
        "motion-bad-fixed",
        "fixed = [4]\n[[motion]]\nnodes = [4]\ndofs = \"y\"",
        None,
    );
    assert_mentions(
        &m,
        &[
            "`motion[0].nodes`",
            "y of node 4",
            "`fixed` prescribes already",
        ],
    );
    // x by one motion and y by another is fine.
    let path = write_case(
        "motion-ok-split",
        CHAIN_NODES,
        CHAIN_SPRINGS,
        "[[motion]]\nnodes = [4]\ndofs = \"x\"\n[[motion]]\nnodes = [4]\ndofs = \"y\"\nvelocity = [0.0, 1.0]",
        "dt = 0.1\nend = 1",
    );
    let network = load_network(&Scenario::from_file(&path).unwrap()).unwrap();
    assert!(network.fixed_nodes()[4]);
    assert_eq!(network.free_dofs().len(), 8);
}

#[test]
fn a_motion_on_a_node_out_of_range_names_the_key() {
    let m = motion_error("motion-bad-node", "[[motion]]\nnodes = [5]", None);
    assert_mentions(&m, &["`motion[0].nodes`", "node 5", "5 nodes", "0 to 4"]);
}

#[test]
fn a_motion_table_missing_unsorted_or_with_wrong_columns_is_an_error() {
    let extra = "[[motion]]\nnodes = [4]\ntable = \"pull.csv\"";
    assert_mentions(
        &motion_error("motion-bad-missing", extra, None),
        &["cannot read", "pull.csv"],
    );
    let m = motion_error(
        "motion-bad-unsorted",
        extra,
        Some("0 0 0\n1 0.1 0\n1 0.2 0\n"),
    );
    assert_mentions(
        &m,
        &["pull.csv:3:1", "t = 1 s is not after t = 1 s on line 2"],
    );
    let m = motion_error("motion-bad-columns", extra, Some("0 0 0\n1 0.1 0 0\n"));
    assert_mentions(
        &m,
        &["pull.csv:2", "found 4 fields", "`t dx dy` (s, then m)"],
    );
    let m = motion_error("motion-bad-number", extra, Some("0 0 0\n1 x 0\n"));
    assert_mentions(&m, &["pull.csv:2:3", "`x` is not a number"]);
}

#[test]
fn bad_motion_keys_name_the_key() {
    for (name, extra, parts) in [
        (
            "motion-bad-dofs",
            "[[motion]]\nnodes = [4]\ndofs = \"w\"",
            &["`motion[0].dofs`", "letters among x, y"][..],
        ),
        (
            "motion-bad-dofs-z",
            "[[motion]]\nnodes = [4]\ndofs = \"z\"",
            &["`motion[0].dofs`"][..],
        ),
        (
            "motion-bad-velocity-axis",
            "[[motion]]\nnodes = [4]\ndofs = \"x\"\nvelocity = [0.1, 0.2]",
            &[
                "`motion[0].velocity`",
                "y component is 0.2",
                "not prescribed",
            ][..],
        ),
        (
            "motion-bad-velocity-length",
            "[[motion]]\nnodes = [4]\nvelocity = [0.1]",
            &["`motion[0].velocity`", "give 2 finite numbers (m/s)"][..],
        ),
        (
            "motion-bad-both",
            "[[motion]]\nnodes = [4]\nvelocity = [0.1, 0.0]\ntable = \"pull.csv\"",
            &["`motion[0].table`", "not both"][..],
        ),
        (
            "motion-bad-static-velocity",
            "[integrator]\nmethod = \"static\"\n[[motion]]\nnodes = [4]\nvelocity = [0.1, 0.0]",
            &["`motion[0].velocity`", "static solve has no time"][..],
        ),
        (
            "motion-bad-empty",
            "[[motion]]\nnodes = []",
            &["`motion[0].nodes`", "no nodes"][..],
        ),
    ] {
        assert_mentions(&motion_error(name, extra, None), parts);
    }
}

/// The 24 × 24 sheet (t_end 3 s) with its bottom row pulled down at 2 cm/s, node 300
/// held in x (a roller), a load ramped over 1 s on nodes 310, 311, and `extra`; returns
/// the scenario's path.
fn pulled_sheet(name: &str, extra: &str) -> String {
    let bottom: Vec<String> = (552..576).map(|n| n.to_string()).collect();
    common::resume::sheet_with(
        name,
        &format!(
            "\n[[motion]]\nnodes = [{}]\nvelocity = [0.0, -0.02]\n[[motion]]\nnodes = [300]\n\
             dofs = \"x\"\n[[load]]\nnodes = [310, 311]\nforce = [0.5, 0.0]\nramp = 1.0\n{extra}",
            bottom.join(", ")
        ),
    )
}

/// The pulled sheet, interrupted by SIGINT and resumed: every result file —
/// reactions.csv and the energy columns of the work included — is byte-identical with
/// an uninterrupted run.
#[test]
fn a_run_with_loads_and_motion_resumes_byte_identically_after_sigint() {
    let scenario = pulled_sheet("motion-sheet", "");
    let (whole, resumed) = common::resume::interrupt_resume_and_compare(
        "motion-sheet",
        &[&scenario, "--no-plots"],
        12,
        &[
            "trajectory.csv",
            "velocity.csv",
            "energy.csv",
            "reactions.csv",
        ],
    );
    assert_eq!(summary(&resumed)["reactions"], summary(&whole)["reactions"]);
}

/// The pulled sheet with actuated springs (1000–1099, ±30 % at 1 Hz) that break past
/// 10 % strain (breaks from t = 0.06 s to past 1 s), and no energy figures: the work of
/// the loads, the supports and the actuators so far is kept in work.csv, and a run
/// stopped by SIGINT or kill -9 resumes from it byte-identically (work.csv included: the
/// work does not restart at 0, so the divergence check counts all of it).
#[test]
fn a_pulled_tearing_sheet_without_energy_figures_resumes_byte_identically() {
    let scenario = pulled_sheet("motion-tear-sheet", &common::resume::sheet_actuators(0.0));
    common::resume::breaking_past_10_percent(&scenario);
    for signal in ["INT", "KILL"] {
        let (whole, resumed) = common::resume::stop_resume_and_compare(
            &format!("motion-tear-{signal}"),
            &[&scenario, "--no-plots", "--no-energy"],
            signal,
            12,
            &[
                "trajectory.csv",
                "velocity.csv",
                "reactions.csv",
                "broken.csv",
                "work.csv",
            ],
        );
        assert!(!resumed.join("energy.csv").exists());
        let from = summary(&resumed)["resumed_from"]["t"].as_f64().unwrap();
        let (_, breaks) = read_csv(&whole.join("broken.csv"));
        assert!(
            breaks.iter().any(|b| b[1] <= from),
            "{signal}: breaks before"
        );
        assert!(breaks.iter().any(|b| b[1] > from), "{signal}: breaks after");
        let (_, work) = read_csv(&whole.join("work.csv"));
        let last = work.last().unwrap();
        // Every kind of work was done, and none of it is zero at the end.
        assert!(
            last[1] != 0.0 && last[2] != 0.0 && last[3] != 0.0,
            "{last:?}"
        );
        assert_eq!(summary(&resumed)["broken"], summary(&whole)["broken"]);
        assert_eq!(summary(&resumed)["reactions"], summary(&whole)["reactions"]);
    }
}

/// Newcomer trial 4: the tensile example printed "lost 47.13 % of the 0.000004 J
/// available": six decimals hid the figure, and nothing said that a quasi-static pull
/// has little energy available against the work its supports do. The console now gives
/// a small energy in exponent form, equal to `summary.json`'s to its printed digits,
/// and says that it is small against the work done.
#[test]
fn the_tensile_examples_energy_line_shows_its_small_figure_and_says_it_is_small() {
    let example = common::example("tensile-lattice");
    let out = common::fresh_dir("motion-tensile-example");
    let said = common::ok(common::springnet(&[
        "run",
        common::s(&example.join("scenario.toml")),
        "--out",
        common::s(&out),
        "--no-plots",
    ]));
    let energy = &common::summary(&out)["energy"];
    let available = energy["available"].as_f64().unwrap();
    let work = energy["supports"].as_f64().unwrap().abs();
    assert!(
        available > 0.0 && available < 1e-3 * work,
        "{available} of {work}"
    );
    let line = said
        .lines()
        .find(|l| l.contains("J available"))
        .unwrap_or_else(|| panic!("no energy line in {said}"));
    let printed: f64 = line
        .split(" of the ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(line.contains('e'), "not in exponent form: {line}");
    assert!(
        (printed - available).abs() <= 5e-4 * available,
        "{printed} printed, {available} in summary.json"
    );
    assert!(
        line.contains(&format!("small against the {work:.6} J of work done")),
        "{line}"
    );
}

/// Hostile trial 4, D6: `--resume` took a `work.csv` whose work was NaN or infinite (the
/// divergence check then compared NaN with NaN, or the run ended with `inf` in the
/// file). The work done so far is part of the state, and a value that is not a finite
/// number is refused.
#[test]
fn a_resume_refuses_work_on_disk_that_is_not_a_number() {
    let scenario = pulled_sheet("motion-work-corrupt", "");
    let out = common::fresh_dir("motion-work-corrupt-out");
    let args = [scenario.as_str(), "--no-plots", "--no-energy"];
    let child = common::start_and_wait_for_rows(&args, &out, 12, std::process::Stdio::null());
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap();
    let path = out.join("work.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    for bad in ["NaN", "inf"] {
        let lines: Vec<String> = text
            .lines()
            .enumerate()
            .map(|(k, line)| match k {
                0 => line.to_string(),
                _ => {
                    let mut values: Vec<&str> = line.split(',').collect();
                    values[1] = bad;
                    values.join(",")
                }
            })
            .collect();
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let output = common::springnet(&["run", "--resume", common::s(&out)]);
        let message = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{bad}: {message}");
        assert_mentions(&message, &["`external`", "must be a finite number"]);
    }
}
