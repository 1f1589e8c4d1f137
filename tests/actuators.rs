//! Actuators: springs whose rest length follows `l(t) = l₀ (1 + a sin(2π f t + φ))`.
//! An actuated spring with a tiny mass follows `l(t)`; the work the actuators do closes
//! the energy bookkeeping; bad tables are errors of their key; resume stays exact.

mod common;

use common::case::{assert_mentions, Case};
use springnet::io::scenario::Scenario;
use springnet::runner::run_scenario;
use std::f64::consts::TAU;

/// The rest length of the one actuated spring of the tests (l₀ = 1 m, a = 0.2, f = 1 Hz,
/// φ = 0.5 rad).
fn rest_length(t: f64) -> f64 {
    1.0 + 0.2 * (TAU * t + 0.5).sin()
}

const ACTUATOR: &str =
    "[[actuator]]\nsprings = [0]\namplitude = 0.2\nfrequency = 1.0\nphase = 0.5\n";

/// Runs the scenario `extra` (TOML before `[time]`) of nodes `nodes` and springs `springs`
/// with `time`; returns the output folder.
fn run_case(name: &str, nodes: &str, springs: &str, extra: &str, time: &str) -> std::path::PathBuf {
    let path = common::write_case(name, nodes, springs, extra, time);
    let scenario = Scenario::from_file(&path).unwrap();
    let out = common::fresh_dir(&format!("{name}-out"));
    let run = run_scenario(&scenario, &out).unwrap();
    assert!(run.error.is_none(), "{name}: {:?}", run.error);
    out
}

#[test]
fn an_actuated_spring_with_a_tiny_mass_follows_its_rest_length() {
    // Node 0 fixed, node 1 of 10⁻⁸ kg on the actuated spring (k = 100 N, l₀ = 1 m from the
    // 4th column), no gravity. In the quasi-static limit m → 0 the free node sits where
    // the spring's force k ε vanishes, ε = 0: its length is l(t). The lag of implicit
    // Euler is (m/Δt²)/(k/l) ≈ 10⁻⁴ of a step's travel |l̇| Δt ≈ 1.3e-3 m: below 1e-6 m.
    // Node 1 starts at l(0), so the spring starts at rest. (Implicit Euler damps the
    // node's own fast oscillation, ω = √(k/(l m)) = 10⁵ rad/s, as a quasi-static limit
    // needs; Newmark's average-acceleration rule keeps it undamped, ±1 mm here.)
    let nodes = format!("0, 0\n{:?}, 0\n", rest_length(0.0));
    let method = "implicit-euler";
    let extra = format!(
        "fixed = [0]\ngravity = [0.0, 0.0]\nmass = 1e-8\n[integrator]\nmethod = \
         \"{method}\"\ntolerance = 1e-9\n[output]\nplots = false\n{ACTUATOR}"
    );
    let out = run_case(
        &format!("act-follow-{method}"),
        &nodes,
        "0, 1, 100, 1.0\n",
        &extra,
        "dt = 1e-3\nend = 1.0",
    );
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    assert_eq!(rows.len(), 1001);
    let worst = rows
        .iter()
        .map(|r| {
            let length = ((r[3] - r[1]).powi(2) + (r[4] - r[2]).powi(2)).sqrt();
            (length - rest_length(r[0])).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "{method}: |L − l(t)| up to {worst:e} m");
    // It moves: l(t) spans 0.8 to 1.2 m over the second.
    let lengths: Vec<f64> = rows.iter().map(|r| r[3]).collect();
    let span = lengths.iter().cloned().fold(f64::MIN, f64::max)
        - lengths.iter().cloned().fold(f64::MAX, f64::min);
    assert!((span - 0.4).abs() < 1e-3, "{method}: span {span}");
}

/// `max |balance − balance₀|` over the frames of `energy.csv` (J), with
/// `balance = total − actuation` (no damping, no fracture), and the largest `|actuation|`.
fn bookkeeping(out: &std::path::Path) -> (f64, f64, f64) {
    let (header, rows) = common::read_csv(&out.join("energy.csv"));
    assert_eq!(
        header,
        ["t", "kinetic", "elastic", "gravity", "total", "actuation"]
    );
    let balance = |r: &Vec<f64>| r[4] - r[5];
    let start = balance(&rows[0]);
    let error = rows
        .iter()
        .map(|r| (balance(r) - start).abs())
        .fold(0.0, f64::max);
    let actuation = rows.iter().map(|r| r[5].abs()).fold(0.0, f64::max);
    let unbooked = rows
        .iter()
        .map(|r| (r[4] - rows[0][4]).abs())
        .fold(0.0, f64::max);
    (error, actuation, unbooked)
}

/// Runs the 1 kg mass on the actuated spring (k = 100 N, ω ≈ 10 rad/s) from `start`
/// with Newmark (average acceleration) at `dt` for 3 s; returns the output folder.
fn newmark_case(name: &str, start: (f64, f64), dt: f64) -> std::path::PathBuf {
    run_case(
        name,
        &format!("0, 0\n{:?}, {:?}\n", start.0, start.1),
        "0, 1, 100, 1.0\n",
        &format!(
            "fixed = [0]\n[integrator]\nmethod = \"newmark\"\ntolerance = 1e-10\n[output]\n\
             plots = false\n{ACTUATOR}"
        ),
        &format!("dt = {dt}\nend = 3.0"),
    )
}

#[test]
fn the_actuators_work_closes_the_energy_bookkeeping_of_a_hanging_spring() {
    // The mass hangs straight down: the spring is linear along its line, and the
    // trapezoidal rule (Newmark β = ¼, γ = ½) conserves a linear system's energy exactly
    // (Newmark 1959). Each change of rest length is booked as work at the positions of
    // the moment, so `total − actuation` keeps its start to rounding, while the
    // mechanical energy alone changes by the actuators' work.
    let out = newmark_case("act-energy-line", (0.0, -rest_length(0.0)), 0.004);
    let (error, actuation, unbooked) = bookkeeping(&out);
    assert!(actuation > 1.0, "the actuators work: {actuation} J");
    assert!(unbooked > 0.5 * actuation, "{unbooked} J vs {actuation} J");
    assert!(error < 1e-10 * actuation, "{error:e} J vs {actuation} J");
    let summary = common::summary(&out);
    assert!(summary["energy_drift"].as_f64().unwrap().abs() < 1e-10);
    assert!(summary["energy"]["actuation"].as_f64().unwrap().abs() > 0.1);
}

#[test]
fn the_actuators_work_closes_the_energy_bookkeeping_at_the_methods_own_order() {
    // The mass swings as a pendulum on the actuated spring, started 0.6 m aside: now the
    // spring is nonlinear and Newmark's energy error is its own, second order in Δt;
    // with the actuators' work booked, `total − actuation` drifts by that error only.
    let (mut errors, mut relatives) = (Vec::new(), Vec::new());
    for (k, dt) in [0.004, 0.002].into_iter().enumerate() {
        let l = rest_length(0.0);
        let out = newmark_case(&format!("act-energy-swing-{k}"), (0.6 * l, -0.8 * l), dt);
        let (error, actuation, unbooked) = bookkeeping(&out);
        assert!(actuation > 1.0, "the actuators work: {actuation} J");
        assert!(unbooked > 0.5 * actuation, "{unbooked} J vs {actuation} J");
        assert!(
            error < 1e-2 * actuation,
            "dt = {dt}: {error:e} J vs {actuation} J"
        );
        errors.push(error);
        // summary.json measures the drift against the actuators' largest work (it is
        // larger than what is left above the end's equilibrium here), so its figures are
        // this error over that work: the method's own level, second order too.
        let summary = common::summary(&out);
        let relative = summary["energy"]["max_relative_drift"].as_f64().unwrap();
        let available = summary["energy"]["available"].as_f64().unwrap();
        let scale = available.max(actuation);
        assert!(
            (relative - error / scale).abs() <= 1e-12 * relative,
            "dt = {dt}: {relative:e} vs {error:e} J / {scale} J"
        );
        let drift = summary["energy_drift"].as_f64().unwrap();
        assert!(drift.abs() <= relative, "{drift:e} vs {relative:e}");
        println!(
            "dt = {dt}: energy_drift {drift:e}, max_relative_drift {relative:e}, \
             max |actuation| {actuation} J, available {available} J"
        );
        relatives.push(relative);
    }
    let order = (errors[0] / errors[1]).log2();
    assert!(
        (1.7..2.3).contains(&order),
        "observed order {order} ({errors:?})"
    );
    let order = (relatives[0] / relatives[1]).log2();
    assert!(
        (1.7..2.3).contains(&order),
        "observed order of max_relative_drift {order} ({relatives:?})"
    );
}

#[test]
fn implicit_euler_loses_energy_but_books_the_actuators_work() {
    // Implicit Euler damps numerically: with the work booked, `total − actuation` only
    // falls (its dissipation), never rises past its start by more than rounding.
    let out = run_case(
        "act-energy-euler",
        &format!("0, 0\n0, {:?}\n", -rest_length(0.0)),
        "0, 1, 100, 1.0\n",
        &format!("fixed = [0]\n[output]\nplots = false\n{ACTUATOR}"),
        "dt = 0.002\nend = 3.0",
    );
    let (_, rows) = common::read_csv(&out.join("energy.csv"));
    let start = rows[0][4] - rows[0][5];
    let highest = rows
        .iter()
        .map(|r| r[4] - r[5] - start)
        .fold(f64::MIN, f64::max);
    assert!(highest < 1e-9, "rose by {highest} J");
}

fn error_of(name: &str, springs: &str, extra: &str) -> String {
    Case::new(name, "0, 0\n1, 0\n2, 0\n", springs)
        .toml(extra)
        .time("dt = 0.1\nend = 1.0")
        .load_error()
}

#[test]
fn an_amplitude_of_1_or_more_is_an_error_of_its_key() {
    let table = |amplitude: &str| {
        format!("[[actuator]]\nsprings = [1]\namplitude = 0.1\nfrequency = 1.0\n[[actuator]]\nsprings = [0]\namplitude = {amplitude}\nfrequency = 1.0\n")
    };
    for amplitude in ["1.0", "1.5", "-1.0", "nan"] {
        let m = error_of("act-amplitude", "0, 1, 10\n1, 2, 10\n", &table(amplitude));
        assert_mentions(
            &m,
            &[
                "scenario.toml",
                "`actuator[1].amplitude`",
                "|amplitude| < 1",
                "> 0",
            ],
        );
    }
}

#[test]
fn an_actuator_spring_out_of_range_is_an_error_of_its_key() {
    let m = error_of(
        "act-range",
        "0, 1, 10\n1, 2, 10\n",
        "[[actuator]]\nsprings = [0, 2]\namplitude = 0.1\nfrequency = 1.0\n",
    );
    assert_mentions(
        &m,
        &[
            "scenario.toml",
            "`actuator[0].springs`",
            "spring 2 does not exist",
            "0 to 1",
        ],
    );
    let m = error_of(
        "act-twice",
        "0, 1, 10\n1, 2, 10\n",
        "[[actuator]]\nsprings = [1]\namplitude = 0.1\nfrequency = 1.0\n[[actuator]]\nsprings = [1]\namplitude = 0.1\nfrequency = 2.0\n",
    );
    assert_mentions(&m, &["`actuator[1].springs`", "spring 1 is driven twice"]);
    let m = error_of(
        "act-frequency",
        "0, 1, 10\n",
        "[[actuator]]\nsprings = [0]\namplitude = 0.1\nfrequency = -1.0\n",
    );
    assert_mentions(&m, &["`actuator[0].frequency`", "≥ 0 (Hz)"]);
    let m = error_of(
        "act-key",
        "0, 1, 10\n",
        "[[actuator]]\nsprings = [0]\namplitude = 0.1\nfrequency = 1.0\nphaze = 1.0\n",
    );
    assert_mentions(&m, &["scenario.toml:", "phaze"]);
}

#[test]
fn an_actuated_sheet_resumes_byte_identically_after_sigint() {
    let scenario =
        common::resume::sheet_with("act-resume-sheet", &common::resume::sheet_actuators(0.25));
    for method in ["implicit-euler", "newmark"] {
        common::resume::interrupt_resume_and_compare(
            &format!("act-resume-{method}"),
            &[&scenario, "--no-plots", "--method", method],
            12,
            &["trajectory.csv", "velocity.csv", "energy.csv"],
        );
    }
}

#[test]
fn an_actuated_sheet_without_energy_figures_resumes_byte_identically_after_sigint_and_kill_9() {
    // No energy.csv: the actuators' work so far (which the divergence check counts) is
    // kept in work.csv at each frame, and read back from there by `--resume`.
    let scenario = common::resume::sheet_with(
        "act-resume-no-energy-sheet",
        &common::resume::sheet_actuators(0.25),
    );
    let args = [&scenario[..], "--no-plots", "--no-energy"];
    for signal in ["INT", "KILL"] {
        let (whole, resumed) = common::resume::stop_resume_and_compare(
            &format!("act-resume-no-energy-{signal}"),
            &args,
            signal,
            12,
            &["trajectory.csv", "velocity.csv", "work.csv"],
        );
        assert!(!resumed.join("energy.csv").exists());
        // (The key is `final`: `final_state`, the field's name in Rust, compared two
        // absent values.)
        let (whole, resumed) = (
            common::summary(&whole)["final"].clone(),
            common::summary(&resumed)["final"].clone(),
        );
        assert_eq!(whole["positions"].as_array().map(Vec::len), Some(576));
        assert_eq!(whole, resumed);
    }
    // work.csv holds, to the bit, the work columns energy.csv has in a run with them.
    let (with_energy, _) = common::run_ok(
        "act-resume-energy-on",
        &[&scenario, "--no-plots", "--t-end", "0.5"],
    );
    let (no_energy, run) = common::run_ok(
        "act-resume-energy-off",
        &[&scenario, "--no-plots", "--no-energy", "--t-end", "0.5"],
    );
    assert!(!with_energy.join("work.csv").exists(), "energy.csv has it");
    let (header, work) = common::read_csv(&no_energy.join("work.csv"));
    assert_eq!(header, ["t", "external", "supports", "actuation"]);
    let (energy_header, energy) = common::read_csv(&with_energy.join("energy.csv"));
    let column = |name: &str| energy_header.iter().position(|h| h == name).unwrap();
    assert_eq!(work.len(), energy.len());
    assert!(work.last().unwrap()[3] > 0.0, "the actuators did work");
    for (w, e) in work.iter().zip(&energy) {
        assert_eq!(w[0].to_bits(), e[0].to_bits());
        assert_eq!(w[3].to_bits(), e[column("actuation")].to_bits());
    }
    // And the run no longer warns that it cannot be resumed.
    assert!(!String::from_utf8_lossy(&run.stderr).contains("resume"));
}

#[test]
fn the_walkers_drift_is_measured_against_the_actuators_work_and_its_loss_is_first_order() {
    // examples/walker, 2 s: three actuated legs on a floor with friction, no fixed node
    // (its reference equilibrium rests on the floor). The actuators put in far more than
    // the network ever holds (8.7 J vs 0.19 J), so `energy_drift` is measured against
    // their work (or the energy available above the end's equilibrium, which counts it,
    // where that is larger): then it is the share of that work the method lost, not 1e4
    // times it (E₀ − E_eq = 0.0026 J). Implicit Euler
    // loses it by its numerical damping, which is first order in Δt (Hairer & Wanner,
    // Solving ODEs II, §IV.3: implicit Euler is order 1): the loss halves as Δt halves.
    let scenario = common::example("walker").join("scenario.toml");
    let mut losses = Vec::new();
    for dt in ["0.002", "0.001"] {
        let (out, _) = common::run_ok(
            &format!("act-walker-{dt}"),
            &[
                common::s(&scenario),
                "--no-plots",
                "--quiet",
                "--t-end",
                "2",
                "--dt",
                dt,
            ],
        );
        let (header, rows) = common::read_csv(&out.join("energy.csv"));
        let at = |row: &[f64], name: &str| row[header.iter().position(|h| h == name).unwrap()];
        // The barrier's stiffening work counts where κ adapts (a column only then).
        let stiffening = |r: &[f64]| match header.iter().position(|h| h == "stiffening") {
            Some(k) => r[k],
            None => 0.0,
        };
        let balance = |r: &[f64]| {
            at(r, "total") + at(r, "contact") + at(r, "friction")
                - at(r, "actuation")
                - stiffening(r)
        };
        let loss = balance(&rows[0]) - balance(rows.last().unwrap());
        let work = rows
            .iter()
            .map(|r| at(r, "actuation").abs())
            .fold(0.0, f64::max);
        let summary = common::summary(&out);
        let available = summary["energy"]["available"].as_f64().unwrap_or(0.0);
        let scale = available.max(work);
        assert!(
            scale < 1.01 * work,
            "dt = {dt}: the work is the scale ({scale} J vs {work} J)"
        );
        let drift = summary["energy_drift"].as_f64().unwrap();
        assert!(
            (drift + loss / scale).abs() <= 1e-9 * drift.abs(),
            "dt = {dt}: drift {drift} vs loss {loss} J / {scale} J"
        );
        assert!(drift < 0.0 && drift > -1.0, "dt = {dt}: drift {drift}");
        losses.push(loss);
    }
    let ratio = losses[0] / losses[1];
    assert!((1.8..2.2).contains(&ratio), "losses {losses:?}");
}

/// Hostile trial 5, N1: `--resume` of an explicit run with an actuator and no break set
/// the integrator up with the rest lengths as loaded; an explicit method refreshes the
/// actuated springs only when their rest lengths move, and the resume had moved them
/// already, so the first resumed steps used `l₀` and the files differed from the
/// uninterrupted run's. Network (b), spring 2 actuated (±10 % at 0.5 Hz), stopped and
/// resumed, each explicit method and implicit Euler.
#[test]
fn an_actuated_run_resumes_byte_identically_with_every_method() {
    let scenario = common::resume::long_network_b(
        "act-resume-methods",
        "[[actuator]]\nsprings = [2]\namplitude = 0.1\nfrequency = 0.5",
    );
    for method in [
        "symplectic-euler",
        "forward-euler",
        "verlet",
        "implicit-euler",
    ] {
        let mut args = vec![common::s(&scenario), "--no-plots", "--method", method];
        if method == "forward-euler" {
            // Forward Euler gains energy without damping.
            args.extend_from_slice(&["--damping", "0.5"]);
        }
        common::resume::interrupt_resume_and_compare(
            &format!("act-resume-{method}"),
            &args,
            200,
            &["trajectory.csv", "velocity.csv", "energy.csv"],
        );
    }
}
