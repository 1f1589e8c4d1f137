//! Breaking springs: past `break_strain` a spring breaks for good (stiffness 0), each break
//! is in `summary.json` and `broken.csv`, a network that falls apart is a result, a bad
//! `break_strain` is an error of its key, and resume stays byte-identical.

mod common;

use springnet::io::scenario::Scenario;
use springnet::runner::run_scenario;

const G: f64 = 9.81;

fn run_case(
    name: &str,
    nodes: &str,
    springs: &str,
    extra: &str,
    time: &str,
) -> (std::path::PathBuf, springnet::runner::ScenarioRun) {
    let path = common::write_case(name, nodes, springs, extra, time);
    let scenario = Scenario::from_file(&path).unwrap();
    let out = common::fresh_dir(&format!("{name}-out"));
    let run = run_scenario(&scenario, &out).unwrap();
    (out, run)
}

#[test]
fn a_hanging_spring_breaks_past_its_strain_and_the_mass_then_falls_freely() {
    // 1 kg released at rest from the end of a spring at its rest length (k = 100 N,
    // l = 1 m): it would swing down to ε ≈ 2 m g / k = 0.196; past 0.15 the spring breaks,
    // and from then on the mass falls freely: each implicit Euler step adds exactly −g Δt
    // to its velocity (no force but gravity: v = vₙ + Δt g).
    let dt = 1e-3;
    let (out, run) = run_case(
        "frac-hanging",
        "0, 0\n0, -1\n",
        "0, 1, 100\n",
        "fixed = [0]\nbreak_strain = 0.15\n[output]\nplots = false",
        &format!("dt = {dt}\nend = 0.6"),
    );
    assert!(
        run.error.is_none(),
        "a break is not an error: {:?}",
        run.error
    );
    let broken = run.summary.broken.as_ref().expect("summary `broken`");
    assert_eq!(broken.len(), 1, "{broken:?}");
    let b = broken[0];
    assert_eq!(b.spring, 0);
    assert!(b.strain > 0.15 && b.strain < 0.16, "{b:?}");

    // broken.csv holds the same break, in the same digits.
    let (header, rows) = common::read_csv(&out.join("broken.csv"));
    assert_eq!(header, ["spring", "t", "strain"]);
    assert_eq!(rows, vec![vec![0.0, b.t, b.strain]]);

    // The trajectory: below the break strain before t_b, past it at t_b (the strain
    // recorded), then free fall.
    let (_, x) = common::read_csv(&out.join("trajectory.csv"));
    let (_, v) = common::read_csv(&out.join("velocity.csv"));
    let strain = |r: &Vec<f64>| ((r[1] - r[3]).powi(2) + (r[2] - r[4]).powi(2)).sqrt() - 1.0;
    let at = x
        .iter()
        .position(|r| r[0] == b.t)
        .expect("the break's frame");
    assert!(x[..at].iter().all(|r| strain(r).abs() <= 0.15));
    assert!((strain(&x[at]) - b.strain).abs() < 1e-12);
    for k in at + 1..v.len() {
        let dv = v[k][4] - v[k - 1][4];
        assert!((dv + G * dt).abs() < 1e-9, "t = {}: Δv = {dv}", v[k][0]);
    }
    // The energy the spring held leaves the network as `fracture`: ½ k l ε².
    let (header, e) = common::read_csv(&out.join("energy.csv"));
    assert_eq!(header.last().unwrap(), "fracture");
    let released = 0.5 * 100.0 * b.strain * b.strain;
    assert!((e.last().unwrap()[5] - released).abs() < 1e-12);
    assert_eq!(e[at - 1][5], 0.0);
    assert_eq!(e[at][2], 0.0, "no elastic energy left");
}

#[test]
fn static_breaks_the_overstrained_spring_and_finds_the_equilibrium_without_it() {
    // Node 1 hangs from fixed nodes 0 (spring a: l = 1 m, k = 10 N) and 2 (spring b:
    // l = 2 m, k = 100 N), straight below both. Both stretch by δ:
    // k_a δ/l_a + k_b δ/l_b = m g gives δ = 9.81/60, ε_a = 0.1635 > 0.12 > ε_b: a breaks.
    // Then b alone holds the weight, ε_b = m g/k_b = 0.0981 < 0.12, and node 1 hangs at
    // y = −1 − l_b ε_b = −1.1962.
    let (_, run) = run_case(
        "frac-static",
        "0, 0\n0, -1\n0, 1\n",
        "0, 1, 10\n2, 1, 100\n",
        "fixed = [0, 2]\nbreak_strain = 0.12\n[integrator]\nmethod = \"static\"\n[output]\nplots = false",
        "dt = 0.1\nend = 1",
    );
    assert!(run.error.is_none(), "{:?}", run.error);
    let broken = run.summary.broken.as_ref().unwrap();
    assert_eq!(broken.len(), 1);
    assert_eq!((broken[0].spring, broken[0].t), (0, 0.0));
    assert!((broken[0].strain - 9.81 / 60.0).abs() < 1e-9, "{broken:?}");
    let eq = run.summary.equilibrium.as_ref().unwrap();
    assert!(
        (eq.positions[1][1] + 1.1962).abs() < 1e-10,
        "{:?}",
        eq.positions
    );
}

#[test]
fn a_sheet_that_tears_off_is_a_result() {
    // The 24 × 24 sheet hanging from its top row, its springs breaking past 2 %: the top
    // row's springs break in the first tenth of a second and the sheet falls.
    let scenario = common::resume::sheet_with("frac-tear", "");
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(
        &scenario,
        text.replace("mass = 1.0\n", "mass = 1.0\nbreak_strain = 0.02\n"),
    )
    .unwrap();
    let out = common::fresh_dir("frac-tear-out");
    let output = common::springnet(&[
        "run",
        &scenario,
        "--t-end",
        "0.5",
        "--no-plots",
        "--out",
        common::s(&out),
    ]);
    let stdout = common::ok(output);
    let summary = common::summary(&out);
    assert_eq!(summary["status"], "completed", "{stdout}");
    let broken = summary["broken"].as_array().unwrap();
    assert!(broken.len() > 20, "{}", broken.len());
    let (_, rows) = common::read_csv(&out.join("broken.csv"));
    assert_eq!(rows.len(), broken.len());
}

#[test]
fn a_break_strain_that_is_not_positive_and_finite_is_an_error_of_its_key() {
    for value in ["-0.3", "0.0", "nan", "inf"] {
        let path = common::write_case(
            "frac-bad",
            "0, 0\n1, 0\n",
            "0, 1, 10\n",
            &format!("fixed = [0]\nbreak_strain = {value}"),
            "dt = 0.1\nend = 1.0",
        );
        let message = Scenario::from_file(&path).unwrap_err().to_string();
        for part in ["scenario.toml", "`break_strain`", "finite number > 0"] {
            assert!(
                message.contains(part),
                "{value}: `{message}` lacks `{part}`"
            );
        }
    }
}

#[test]
fn a_tearing_actuated_sheet_resumes_byte_identically_after_sigint() {
    // The sheet's springs 1000–1099 actuated (±30 % at 1 Hz), every spring breaking past
    // 10 %: breaks all through the run, before and after the interruption.
    let scenario =
        common::resume::sheet_with("frac-resume-sheet", &common::resume::sheet_actuators(0.0));
    common::resume::breaking_past_10_percent(&scenario);
    for method in ["implicit-euler", "newmark"] {
        let (whole, resumed) = common::resume::interrupt_resume_and_compare(
            &format!("frac-resume-{method}"),
            &[&scenario, "--no-plots", "--method", method],
            12,
            &["trajectory.csv", "velocity.csv", "energy.csv", "broken.csv"],
        );
        let interrupted_at = common::summary(&resumed)["resumed_from"]["t"]
            .as_f64()
            .unwrap();
        let (_, breaks) = common::read_csv(&whole.join("broken.csv"));
        assert!(
            breaks.iter().any(|b| b[1] <= interrupted_at),
            "{method}: breaks before"
        );
        assert!(
            breaks.iter().any(|b| b[1] > interrupted_at),
            "{method}: breaks after"
        );
        assert_eq!(
            common::summary(&whole)["broken"],
            common::summary(&resumed)["broken"]
        );
    }
}

#[test]
fn the_notched_sheet_example_tears_from_its_notch_and_the_grip_force_drops() {
    // examples/notched-sheet, through the binary: its bottom row is a grip pulled down at
    // 0.1 m/s (a [[motion]]). The first spring to break is at the notch's tip (node 9 of
    // row 7, x = 0.9 m, y = -0.7 m: the notch cuts the springs between rows 7 and 8 left
    // of it), where the strain concentrates. The force on the grip first grows as the
    // sheet's stiffness times the pull (linear elasticity, before any break: F ∝ v t),
    // then drops as the sheet tears: at the end it is below a tenth of its peak.
    let path = common::example("notched-sheet").join("scenario.toml");
    let (out, output) = common::run_ok(
        "frac-notched-example",
        &[common::s(&path), "--no-plots", "--quiet"],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    // The energy figures, measured against the torn sheet's equilibrium at the end.
    assert!(
        stdout.contains("energy: lost ") && stdout.contains("above the equilibrium at the end"),
        "{stdout}"
    );
    let summary = common::summary(&out);
    let lost = summary["energy_lost_fraction"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&lost), "{lost}");
    assert_eq!(summary["energy"]["reference_at_end"], true);
    let broken = summary["broken"].as_array().unwrap();
    assert!(broken.len() > 30, "{}", broken.len());
    let network =
        springnet::io::load_network(&springnet::io::scenario::Scenario::from_file(&path).unwrap())
            .unwrap();
    let x = network.initial_positions();
    let first = network.springs()[broken[0]["spring"].as_u64().unwrap() as usize];
    let tip = |n: usize| ((x[2 * n] - 0.9).abs() < 0.11) && ((x[2 * n + 1] + 0.75).abs() < 0.11);
    assert!(tip(first.i) || tip(first.j), "first break {:?}", broken[0]);
    // The total vertical reaction on the grip (nodes 450–479), from reactions.csv.
    let (header, rows) = common::read_csv(&out.join("reactions.csv"));
    let grip: Vec<usize> = (1..header.len())
        .filter(|&c| {
            header[c]
                .strip_prefix("ry")
                .is_some_and(|n| n.parse::<usize>().unwrap() >= 450)
        })
        .collect();
    assert_eq!(grip.len(), 30);
    let pull: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r[0], -grip.iter().map(|&c| r[c]).sum::<f64>()))
        .collect();
    let first_break = broken[0]["t"].as_f64().unwrap();
    let (t_peak, peak) = pull
        .iter()
        .copied()
        .fold((0.0, 0.0), |a, b| match b.1 > a.1 {
            true => b,
            false => a,
        });
    assert!(peak > 500.0, "peak {peak} N at {t_peak} s");
    // Before the first break the force grows in proportion to the pull.
    let early: Vec<(f64, f64)> = pull
        .iter()
        .copied()
        .filter(|(t, _)| *t > 0.05 && *t < 0.9 * first_break)
        .collect();
    let slope = early[0].1 / early[0].0;
    for (t, f) in &early {
        assert!(
            (f / (slope * t) - 1.0).abs() < 0.05,
            "{f} N at {t} s, slope {slope}"
        );
    }
    let last = pull.last().unwrap().1;
    assert!(
        last.abs() < 0.1 * peak,
        "{last} N at the end, peak {peak} N"
    );
}

/// Hostile trial 4: `--resume` of a run whose springs had broken before the resume point,
/// with nothing actuated, set the integrator up from the network as loaded: the broken
/// springs pulled again, and the resumed run diverged. Network (b) with `break_strain =
/// 0.3` loses all four springs by t = 0.43 s and its nodes 1 and 3 fall freely after; the
/// run is stopped past that and resumed, for an implicit and an explicit method.
#[test]
fn a_run_resumed_after_its_springs_broke_keeps_them_broken() {
    let scenario = common::resume::long_network_b("frac-resume-broken", "break_strain = 0.3");
    for method in ["implicit-euler", "symplectic-euler"] {
        let (whole, resumed) = common::resume::interrupt_resume_and_compare(
            &format!("frac-resume-broken-{method}"),
            &[common::s(&scenario), "--no-plots", "--method", method],
            200,
            &["trajectory.csv", "velocity.csv", "energy.csv", "broken.csv"],
        );
        let (_, breaks) = common::read_csv(&whole.join("broken.csv"));
        assert_eq!(breaks.len(), 4, "{method}: every spring breaks");
        let resumed_at = common::summary(&resumed)["resumed_from"]["t"]
            .as_f64()
            .unwrap();
        assert!(
            breaks.iter().all(|b| b[1] < resumed_at),
            "{method}: resumed at {resumed_at} s, before the last break"
        );
    }
}
