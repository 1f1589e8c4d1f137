//! The barrier stiffness κ with `[contact] stiffness = 0` (the default): chosen from the
//! largest force a node carries, loads included, and adapted between steps as IPC does
//! (doubled where a pressed contact closes below 1 % of d̂), with the energy the raises add booked
//! (`stiffening`), κ on disk (`contacts.csv`'s `kappa`) and `--resume` exact.

mod common;

use common::{fresh_dir, read_csv, s, springnet, summary, write_case};
use springnet::analysis::Energies;
use springnet::integrate::{Integrator, Newmark, NewmarkParameters, State};
use springnet::network::Network;
use springnet::physics::contact::{
    barrier, resting_distance, Contact, ContactParameters, Obstacle, Shape,
    ADAPTIVE_CLOSE_FRACTION, ADAPTIVE_MAX_FACTOR,
};
use springnet::solve::NewtonSettings;
use std::process::{Command, Stdio};

const G: f64 = 9.81;

fn floor(friction: f64) -> Obstacle {
    Obstacle {
        shape: Shape::Plane {
            point: vec![0.0, 0.0],
            normal: vec![0.0, 1.0],
        },
        friction,
    }
}

/// `−b′(d̂/2)` per unit κ and unit d̂: the default κ is `F / (this · d̂)`.
fn half_reach_slope() -> f64 {
    -barrier(0.5, 1.0, 1.0).1
}

/// One node of 1 kg at height `y` over a floor, d̂ = `dhat`, the default κ, adaptive.
fn adaptive_node(y: f64, dhat: f64) -> (Network, Contact) {
    let network = Network::new(2, vec![0.0, y], &[], vec![1.0], &[], vec![0.0, -G]).unwrap();
    let kappa = Contact::default_stiffness(&network, dhat);
    let contact = Contact::new(
        &network,
        vec![floor(0.0)],
        ContactParameters {
            distance: dhat,
            stiffness: kappa,
            friction_velocity: 1e-3,
        },
    )
    .with_adaptive_stiffness();
    (network, contact)
}

#[test]
fn a_raise_of_kappa_is_booked_as_stiffening_and_leaves_the_balance_unchanged() {
    // κ doubles only where a contact is closer than 1 % of d̂, closing, and pressed into
    // the floor by the other forces with at least half the barrier's force. The barrier
    // energy is linear in κ, so a raise from κ to 2κ at fixed positions adds exactly the
    // barrier energy at κ: booked as `stiffening`, the balance does not move.
    let dhat = 1e-3;
    let (network, mut contact) = adaptive_node(0.5 * ADAPTIVE_CLOSE_FRACTION * dhat, dhat);
    let kappa = contact.parameters().stiffness;
    let d = 0.5 * ADAPTIVE_CLOSE_FRACTION * dhat;
    let holding = -barrier(d, dhat, kappa).1;
    let pressed = [0.0, -holding];
    let mut state = State::initial(&network);
    state.velocities[1] = -0.1;
    assert!(contact.may_raise(&state));
    let before = Energies::with_contact(&network, &state, Some(&contact));
    assert!(contact.adapt(&mut state, Some(&pressed)));
    assert_eq!(state.barrier_stiffness, 2.0 * kappa);
    assert_eq!(contact.stiffness(), 2.0 * kappa);
    let after = Energies::with_contact(&network, &state, Some(&contact));
    assert!(before.contact > 0.0);
    assert!((after.contact - 2.0 * before.contact).abs() <= 1e-15 * after.contact);
    assert!((state.stiffening - before.contact).abs() <= 1e-15 * before.contact);
    assert!(
        (after.balance() - before.balance()).abs() <= 1e-15 * after.contact,
        "{} → {}",
        before.balance(),
        after.balance()
    );

    // Not pressed (the weight alone: the barrier is stopping an impact), moving away, at
    // rest, or without the forces: no raise.
    let weight = [0.0, -G];
    let half = [0.0, -0.49 * 2.0 * holding];
    for (v, force) in [
        (-0.1, Some(&weight[..])),
        (-0.1, Some(&half[..])),
        (0.1, Some(&pressed[..])),
        (0.0, Some(&pressed[..])),
        (-0.1, None),
    ] {
        let mut other = state.clone();
        other.velocities[1] = v;
        assert!(!contact.adapt(&mut other, force), "v = {v}, {force:?}");
        assert_eq!(other.barrier_stiffness, 2.0 * kappa);
        assert_eq!(other.stiffening, state.stiffening);
    }
    // Closing and pressed, but farther than 1 % of d̂: no raise.
    let mut far = state.clone();
    far.positions[1] = 1.5 * ADAPTIVE_CLOSE_FRACTION * dhat;
    assert!(!contact.may_raise(&far));
    assert!(!contact.adapt(&mut far, Some(&[0.0, -1e9])));
    // At the cap: κ stays there.
    let mut capped = state.clone();
    capped.barrier_stiffness = ADAPTIVE_MAX_FACTOR * kappa;
    assert!(!contact.may_raise(&capped));
    contact.adapt(&mut capped, Some(&[0.0, -1e12]));
    assert_eq!(capped.barrier_stiffness, ADAPTIVE_MAX_FACTOR * kappa);
    assert_eq!(capped.stiffening, state.stiffening);
    // A fixed κ never changes.
    let mut fixed = Contact::new(&network, contact.obstacles().to_vec(), contact.parameters());
    let mut untouched = State::initial(&network);
    untouched.velocities[1] = -0.1;
    assert!(!fixed.may_raise(&untouched));
    assert!(!fixed.adapt(&mut untouched, Some(&[0.0, -1e12])));
    assert_eq!(untouched.barrier_stiffness, 0.0);
    assert_eq!(untouched.stiffening, 0.0);
}

#[test]
fn an_impact_does_not_raise_kappa_and_newmark_keeps_its_energy() {
    // A 1 kg node dropped 5 cm onto a floor with d̂ = 1 cm reaches ~3e-3 d̂ with the
    // default κ (its weight balanced at d̂/2), closer than 1 % of d̂ while closing; but
    // there the barrier is stopping the node, not holding it against a push (its weight
    // is a tiny part of the barrier's force), so κ stays: a raise would throw the node
    // back with the extra barrier energy. The trapezoidal rule keeps kinetic + gravity +
    // barrier energy to O(Δt²) (Hughes, "The Finite Element Method", §9.1.2): its largest
    // excursion is 3.7e-4 J (7.6e-4 of the drop's energy) at Δt = 20 µs.
    let (network, contact) = adaptive_node(0.05, 0.01);
    let kappa = contact.parameters().stiffness;
    let mut integrator = Newmark::try_new(
        &network,
        NewtonSettings {
            tolerance: 1e-11,
            max_iterations: 100,
            ..NewtonSettings::default()
        },
        NewmarkParameters::default(),
    )
    .unwrap()
    .with_contact(Some(contact.clone()));
    let drop_energy = G * 0.05;
    let dt = 2e-5;
    let mut state = State::initial(&network);
    let start = Energies::with_contact(&network, &state, Some(&contact)).balance();
    let mut drift: f64 = 0.0;
    let mut lowest = f64::INFINITY;
    for _ in 0..(0.3 / dt) as usize {
        integrator.step(&network, &mut state, dt).unwrap();
        let e = Energies::with_contact(&network, &state, Some(&contact));
        drift = drift.max((e.balance() - start).abs());
        lowest = lowest.min(state.positions[1]);
    }
    assert!(
        lowest > 0.0 && lowest < ADAPTIVE_CLOSE_FRACTION * 0.01,
        "deepest {lowest} m"
    );
    assert_eq!(contact.stiffness_at(&state), kappa);
    assert_eq!(state.stiffening, 0.0);
    assert!(drift < 2e-3 * drop_energy, "drift {drift} J");
}

#[test]
fn newmark_keeps_the_balance_with_the_stiffening_work_to_second_order() {
    // A 1 kg node on a floor (d̂ = 1 cm) pressed by a 10⁴ N/m spring from a support
    // lowered 2.5 cm over 1 s: the push (≈ 2.5 kN) is far above the weight the initial
    // κ balances, so κ doubles three times. Each raise puts the barrier energy at the
    // state into the barrier (booked as `stiffening`, ≈ 2.6 J in all) and sets the node
    // oscillating on the stiffer barrier. The trapezoidal rule's balance `total +
    // contact − supports − stiffening` is second order (Hughes, §9.1.2): measured 7.2e-2
    // J at Δt = 50 µs, 1.67e-2 J at 25 µs (ratio 4.3) of the supports' 22 J; without the
    // stiffening column it would be off by 2.6 J.
    let dir = fresh_dir("kappa-newmark-press-input");
    let table = dir.join("press.csv");
    std::fs::write(&table, "0,0,0\n1,0,-0.025\n10,0,-0.025\n").unwrap();
    let drift = |dt: f64| {
        let scenario = write_case(
            &format!("kappa-newmark-press-{dt:e}"),
            "0 0.005\n0 0.1\n",
            "0 1 10000\n",
            &format!(
                "mass = 1.0\n[integrator]\nmethod = \"newmark\"\ntolerance = 1e-10\n\
                 [[motion]]\nnodes = [1]\ntable = \"{}\"\n[[obstacle]]\nkind = \"plane\"\n\
                 point = [0.0, 0.0]\nnormal = [0.0, 1.0]\n[contact]\ndistance = 0.01\n\
                 [output]\nplots = false\nevery = 10",
                table.display()
            ),
            &format!("dt = {dt:e}\nend = 1.5"),
        );
        let out = fresh_dir(&format!("kappa-newmark-press-{dt:e}-out"));
        common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
        let (header, rows) = read_csv(&out.join("energy.csv"));
        let column = |name: &str| header.iter().position(|h| h == name).unwrap();
        let (total, contact, supports, stiffening) = (
            column("total"),
            column("contact"),
            column("supports"),
            column("stiffening"),
        );
        let balance = |r: &[f64]| r[total] + r[contact] - r[supports] - r[stiffening];
        let start = balance(&rows[0]);
        let drift = rows
            .iter()
            .map(|r| (balance(r) - start).abs())
            .fold(0.0, f64::max);
        let last = rows.last().unwrap();
        let (_, contacts) = read_csv(&out.join("contacts.csv"));
        let raises = (contacts.last().unwrap()[4] / contacts[0][4]).log2();
        assert!(raises >= 2.0, "κ ×2^{raises}");
        (drift, last[stiffening], last[supports])
    };
    let (coarse, _, _) = drift(5e-5);
    let (fine, stiffening, work) = drift(2.5e-5);
    assert!(fine < 2e-3 * work, "drift {fine} J of {work} J");
    assert!(stiffening > 50.0 * fine, "stiffening {stiffening} J");
    let order = (coarse / fine).log2();
    assert!(
        (1.5..2.5).contains(&order),
        "order {order} ({coarse} → {fine})"
    );
}

/// Two nodes (0.01 kg each) on a floor, node 0 with a load `load` (a `[[load]]` line's
/// force or table) and joined by a soft spring; runs 0.5 s; returns the output folder.
fn loaded_pair(name: &str, load: &str) -> std::path::PathBuf {
    let scenario = write_case(
        name,
        "0 0.01\n1 0.01\n",
        "0 1 100\n",
        &format!(
            "mass = 0.01\n[[load]]\nnodes = [0]\n{load}\n[[obstacle]]\nkind = \"plane\"\n\
             point = [0.0, 0.0]\nnormal = [0.0, 1.0]\n[contact]\ndistance = 0.001\n\
             [output]\nplots = false"
        ),
        "dt = 0.01\nend = 0.5",
    );
    let out = fresh_dir(&format!("{name}-out"));
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    out
}

#[test]
fn the_default_kappa_counts_the_loads_so_a_loaded_node_rests_at_half_the_reach() {
    // (hostile report §6: κ from the weights only left a node under 1 kN at 8.7e-6 m and
    // under 1 GN at 8e-12 m for d̂ = 1 mm.) κ is chosen so that −b′(d̂/2) is the largest
    // force on one node, |m g| + the load; that node's equilibrium −b′(d) = m g + F is
    // then d = d̂/2, and the other's −b′(d) = m g (found by bisection). The floor carries
    // both, F + 2 m g (statics).
    let dhat = 1e-3;
    let weight = 0.01 * G;
    for force in [1e3, 1e9] {
        let out = loaded_pair(
            &format!("kappa-load-{force:e}"),
            &format!("force = [0.0, -{force:?}]"),
        );
        let sum = summary(&out);
        let kappa = sum["contact"]["stiffness"].as_f64().unwrap();
        let expected = (force + weight) / (half_reach_slope() * dhat);
        assert!((kappa - expected).abs() <= 1e-12 * expected, "κ {kappa}");
        assert_eq!(sum["contact"]["adaptive"], true);
        let (_, rows) = read_csv(&out.join("trajectory.csv"));
        let last = rows.last().unwrap();
        assert!(
            (last[2] - 0.5 * dhat).abs() < 1e-6 * dhat,
            "F = {force}: node 0 rests at {} m",
            last[2]
        );
        let other = resting_distance(weight, dhat, kappa);
        assert!(
            (last[4] - other).abs() < 1e-6 * other,
            "node 1 at {}",
            last[4]
        );
        let (header, contacts) = read_csv(&out.join("contacts.csv"));
        assert_eq!(header.join(","), "t,active0,normal0,friction0,kappa");
        let normal = contacts.last().unwrap()[2];
        let total = force + 2.0 * weight;
        assert!(
            (normal - total).abs() < 1e-9 * total,
            "normal force {normal} N"
        );
    }
    // A table's largest row sets κ, not its last.
    let dir = fresh_dir("kappa-load-table-input");
    let table = dir.join("load.csv");
    std::fs::write(&table, "0,0,0\n0.2,0,-500\n0.4,0,-100\n").unwrap();
    let out = loaded_pair(
        "kappa-load-table",
        &format!("table = \"{}\"", table.display()),
    );
    let kappa = summary(&out)["contact"]["stiffness"].as_f64().unwrap();
    let expected = (500.0 + weight) / (half_reach_slope() * dhat);
    assert!((kappa - expected).abs() <= 1e-12 * expected, "κ {kappa}");
}

/// Node 0 (10 g) on a floor, pressed by a 1000 N/m spring from node 1 above, which a
/// `[[motion]]` table lowers by 2.5 cm over 0.5 s and then holds: the spring's force
/// (≈ 250 N) is no weight or load, so the initial κ does not know it. `extra`: more
/// `[contact]` lines.
fn pressed_node(name: &str, extra: &str) -> std::path::PathBuf {
    let dir = fresh_dir(&format!("{name}-input"));
    let table = dir.join("press.csv");
    std::fs::write(&table, "0,0,0\n0.5,0,-0.025\n10,0,-0.025\n").unwrap();
    let scenario = write_case(
        name,
        "0 0.0005\n0 0.1\n",
        "0 1 1000\n",
        &format!(
            "mass = 0.01\n[[motion]]\nnodes = [1]\ntable = \"{}\"\n[[obstacle]]\n\
             kind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n[contact]\n\
             distance = 0.001\n{extra}\n[output]\nplots = false",
            table.display()
        ),
        "dt = 0.01\nend = 2.0",
    );
    let out = fresh_dir(&format!("{name}-out"));
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    out
}

#[test]
fn adaptation_keeps_a_node_pressed_by_an_unforeseen_force_off_the_floor() {
    let dhat = 1e-3;
    let out = pressed_node("kappa-pressed", "");
    let (_, rows) = read_csv(&out.join("trajectory.csv"));
    let last = rows.last().unwrap();
    let (y0, y1) = (last[2], last[4]);
    // κ doubled while the node closed in, until it rests above 1 % of d̂.
    assert!(
        y0 >= ADAPTIVE_CLOSE_FRACTION * dhat && y0 < 0.5 * dhat,
        "rests at {y0} m"
    );
    let (header, contacts) = read_csv(&out.join("contacts.csv"));
    assert_eq!(header.last().unwrap(), "kappa");
    let kappas: Vec<f64> = contacts.iter().map(|r| r[4]).collect();
    assert!(kappas.windows(2).all(|w| w[1] >= w[0]), "κ fell");
    let raises = (kappas.last().unwrap() / kappas[0]).log2();
    assert!(raises >= 3.0 && raises.fract() == 0.0, "κ ×2^{raises}");
    let sum = summary(&out);
    assert_eq!(
        sum["contact"]["final_stiffness"].as_f64(),
        kappas.last().copied()
    );
    // At rest the floor carries the spring's push and the node's weight (statics): the
    // spring force is k ε, ε = 1 − |x₁ − x₀|/l, l = 0.0995 m (the initial length).
    let spring = 1000.0 * (1.0 - (y1 - y0) / 0.0995);
    let normal = contacts.last().unwrap()[2];
    let expected = spring + 0.01 * G;
    assert!(spring > 200.0);
    assert!(
        (normal - expected).abs() < 1e-6 * expected,
        "normal {normal} N, spring + weight {expected} N"
    );
    // The raises are booked: energy.csv's `stiffening` is their work.
    let (header, energy) = read_csv(&out.join("energy.csv"));
    assert_eq!(header.last().unwrap(), "stiffening");
    let stiffening = energy.last().unwrap()[header.len() - 1];
    assert!(stiffening > 0.0);
    assert_eq!(sum["energy"]["stiffening"].as_f64(), Some(stiffening));

    // The same κ fixed from the start: no `kappa` or `stiffening` column, and the node
    // ends far closer than 1 % of d̂.
    let kappa = kappas[0].to_string();
    let fixed = pressed_node("kappa-pressed-fixed", &format!("stiffness = {kappa}"));
    let (_, rows) = read_csv(&fixed.join("trajectory.csv"));
    let y_fixed = rows.last().unwrap()[2];
    assert!(
        y_fixed < 0.1 * ADAPTIVE_CLOSE_FRACTION * dhat,
        "fixed κ: {y_fixed} m"
    );
    let (header, _) = read_csv(&fixed.join("contacts.csv"));
    assert_eq!(header.join(","), "t,active0,normal0,friction0");
    let (header, _) = read_csv(&fixed.join("energy.csv"));
    assert_eq!(header.last().unwrap(), "friction");
    assert_eq!(summary(&fixed)["contact"]["adaptive"], false);
}

/// A node dragged along a floor with friction (μ = 0.5) and pressed into it ever harder
/// by a spring from a support that moves sideways and down, so κ keeps doubling through
/// the run (each time the push doubles); long enough to interrupt.
fn dragged_node(name: &str) -> std::path::PathBuf {
    write_case(
        name,
        "0 0.0005\n0 0.1\n",
        "0 1 1000\n",
        "mass = 0.01\n[[motion]]\nnodes = [1]\nvelocity = [0.0005, -0.002]\n[[obstacle]]\n\
         kind = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\nfriction = 0.5\n\
         [contact]\ndistance = 0.001\n[output]\nplots = false",
        "dt = 0.0005\nend = 30.0",
    )
}

const FILES: [&str; 5] = [
    "trajectory.csv",
    "velocity.csv",
    "energy.csv",
    "contacts.csv",
    "reactions.csv",
];

/// Checks that κ changed after `t` in `dir`'s `contacts.csv` while the node slid.
fn kappa_changes_after(dir: &std::path::Path, t: f64) {
    let (_, contacts) = read_csv(&dir.join("contacts.csv"));
    let at = contacts.iter().position(|r| r[0] >= t).unwrap();
    let (kappa, last) = (contacts[at][4], contacts.last().unwrap()[4]);
    assert!(last > kappa, "κ did not change after t = {t} s ({kappa})");
    assert!(
        contacts[at..].iter().any(|r| r[3] > 0.0),
        "no friction after t = {t} s"
    );
}

#[test]
fn a_run_whose_kappa_changes_resumes_byte_identically_after_sigint_and_kill_9() {
    let scenario = dragged_node("kappa-resume");
    let whole = fresh_dir("kappa-resume-whole");
    common::ok(springnet(&["run", s(&scenario), "--out", s(&whole)]));
    let args = [s(&scenario)];

    // SIGINT.
    let out = fresh_dir("kappa-resume-sigint");
    let child = common::start_and_wait_for_rows(&args, &out, 40, Stdio::null());
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    assert_eq!(child.wait_with_output().unwrap().status.code(), Some(130));
    common::ok(springnet(&["run", "--resume", s(&out)]));
    let after = summary(&out);
    assert_eq!(after["status"], "completed");
    kappa_changes_after(&out, after["resumed_from"]["t"].as_f64().unwrap());
    for file in FILES {
        common::resume::assert_same_file(&whole, &out, file, "SIGINT");
    }

    // kill -9, and a torn last line as a crash mid-write leaves.
    let killed = fresh_dir("kappa-resume-kill");
    // Each file is flushed on its own clock (every 0.1 s), so after a kill -9 one may hold
    // fewer whole rows than trajectory.csv: wait long enough for every file to pass the
    // first checkpoint (10 steps), and accept a restart from t = 0 if one still has not.
    let mut child = common::start_and_wait_for_rows(&args, &killed, 200, Stdio::null());
    child.kill().unwrap();
    child.wait().unwrap();
    let contacts = killed.join("contacts.csv");
    let mut torn = std::fs::read(&contacts).unwrap();
    torn.extend_from_slice(b"9.99,1.0,3.");
    std::fs::write(&contacts, torn).unwrap();
    common::ok(springnet(&["run", "--resume", s(&killed)]));
    let after = summary(&killed);
    assert_eq!(after["status"], "completed");
    let from = after["resumed_from"]["t"].as_f64().unwrap_or(0.0);
    kappa_changes_after(&killed, from);
    for file in FILES {
        common::resume::assert_same_file(&whole, &killed, file, "kill -9");
    }
}

#[test]
fn a_kappa_on_disk_that_is_not_a_stiffness_is_refused_on_resume() {
    let scenario = dragged_node("kappa-corrupt");
    let out = fresh_dir("kappa-corrupt-out");
    let child = common::start_and_wait_for_rows(&[s(&scenario)], &out, 40, Stdio::null());
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap();
    // Every row's κ set to 0: the file is read, and the last row's κ named.
    let path = out.join("contacts.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for line in lines.iter_mut().skip(1) {
        let cut = line.rfind(',').unwrap();
        line.truncate(cut);
        line.push_str(",0");
    }
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let output = springnet(&["run", "--resume", s(&out)]);
    assert!(!output.status.success());
    let message = String::from_utf8_lossy(&output.stderr);
    common::case::assert_mentions(&message, &["contacts.csv", "kappa = 0", "> 0"]);
    // Hostile trial 4, D5: a κ no run of this scenario reaches (it only doubles from its
    // initial value, up to 10⁴ times it) was taken, and the run failed later with a
    // wrong diagnosis. It is refused at once, with the range.
    for kappa in ["1e300", "1e-300"] {
        for line in lines.iter_mut().skip(1) {
            let cut = line.rfind(',').unwrap();
            line.truncate(cut);
            line.push(',');
            line.push_str(kappa);
        }
        std::fs::write(&path, lines.join("\n") + "\n").unwrap();
        let output = springnet(&["run", "--resume", s(&out)]);
        assert_eq!(output.status.code(), Some(2), "{kappa}");
        let message = String::from_utf8_lossy(&output.stderr);
        common::case::assert_mentions(
            &message,
            &[
                "contacts.csv",
                "kappa = ",
                "lies outside",
                "not written by this scenario",
            ],
        );
    }
}
