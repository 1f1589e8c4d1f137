//! Runs with obstacles through the CLI: a net thrown onto a floor with friction never
//! passes it in any frame, and resumes byte-identically after SIGINT; `static` rests it
//! on the floor.

mod common;

use common::{fresh_dir, read_csv, s, springnet, summary, write_case};

/// A 2D net of `nx × ny` nodes, spacing 0.1 m, its lowest row `lift` above a floor at
/// y = 0 with friction 0.4; `extra` more scenario lines.
fn net_on_floor(
    name: &str,
    nx: usize,
    ny: usize,
    lift: f64,
    extra: &str,
    time: &str,
) -> std::path::PathBuf {
    let mut nodes = String::new();
    let mut springs = String::new();
    for j in 0..ny {
        for i in 0..nx {
            nodes.push_str(&format!("{} {}\n", 0.1 * i as f64, lift + 0.1 * j as f64));
            let k = j * nx + i;
            if i + 1 < nx {
                springs.push_str(&format!("{k} {} 200\n", k + 1));
            }
            if j + 1 < ny {
                springs.push_str(&format!("{k} {} 200\n", k + nx));
            }
            if i + 1 < nx && j + 1 < ny {
                springs.push_str(&format!("{k} {} 100\n", k + nx + 1));
                springs.push_str(&format!("{} {} 100\n", k + 1, k + nx));
            }
        }
    }
    write_case(
        name,
        &nodes,
        &springs,
        &format!(
            "mass = 0.01\n{extra}\n[[obstacle]]\nkind = \"plane\"\npoint = [0.0, 0.0]\n\
             normal = [0.0, 2.0]\nfriction = 0.4\n"
        ),
        time,
    )
}

#[test]
fn a_thrown_net_never_passes_the_floor_in_any_frame() {
    let scenario = net_on_floor(
        "contact-thrown",
        6,
        3,
        0.05,
        "velocity = [3.0, -6.0]\n[output]\nplots = false",
        "dt = 0.01\nend = 0.5",
    );
    let out = fresh_dir("contact-thrown-out");
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    let (_, rows) = read_csv(&out.join("trajectory.csv"));
    assert_eq!(rows.len(), 51);
    let lowest = rows
        .iter()
        .flat_map(|r| r[1..].chunks(2).map(|p| p[1]))
        .fold(f64::INFINITY, f64::min);
    assert!(lowest > 0.0, "a node reached y = {lowest}");
    // It landed: the lowest row ends within the barrier's reach of the floor.
    let last = rows.last().unwrap();
    assert!(last[2] < 0.05, "never landed: y₀ = {}", last[2]);
    assert_eq!(summary(&out)["status"], "completed");
}

/// A net sliding at `speed` (m/s) on the floor with friction (its bottom row starting
/// inside the barrier's reach), run whole and (under another name) stopped by SIGINT while
/// it still slides and resumed: every file is the same. `integrator` is the
/// `[integrator]` section's lines.
fn resumes_byte_identically(name: &str, integrator: &str, speed: f64) {
    let scenario = net_on_floor(
        name,
        12,
        4,
        0.0005,
        &format!(
            "velocity = [{speed:?}, 0.0]\n[integrator]\n{integrator}\n[output]\nplots = false"
        ),
        "dt = 0.002\nend = 3.0",
    );
    let (whole, out) = common::resume::interrupt_resume_and_compare(
        name,
        &[s(&scenario), "--no-plots"],
        40,
        &[
            "trajectory.csv",
            "velocity.csv",
            "energy.csv",
            "contacts.csv",
        ],
    );
    let after = summary(&out);
    // It resumed while the net still slid (it stops after about v₀/(μ g) = 3 s), where
    // the lagged friction force is not zero: at rest a run resumes exactly anyway.
    let resumed_at = after["resumed_from"]["t"].as_f64().unwrap();
    assert!(
        resumed_at < 0.8 * speed / (0.4 * 9.81),
        "resumed at {resumed_at} s"
    );
    let (_, contacts) = read_csv(&out.join("contacts.csv"));
    assert!(
        contacts
            .iter()
            .any(|row| row[0] > resumed_at && row[0] < resumed_at + 0.1 && row[3] > 0.0),
        "no friction in the 0.1 s after the resume point"
    );
    // Friction acted: the net slid, braked, and the friction column counts its work.
    let (_, rows) = read_csv(&whole.join("trajectory.csv"));
    let travelled = rows.last().unwrap()[1] - rows[0][1];
    assert!(
        travelled > 0.05 && travelled < 0.95 * speed * 3.0,
        "slid {travelled} m"
    );
    let (header, energy) = read_csv(&whole.join("energy.csv"));
    let friction = header.iter().position(|h| h == "friction").unwrap();
    assert!(energy.last().unwrap()[friction] > 0.0);
}

#[test]
fn a_run_with_contact_and_friction_resumes_byte_identically_after_sigint() {
    resumes_byte_identically("contact-resume", "method = \"implicit-euler\"", 12.0);
}

#[test]
fn a_newmark_run_with_friction_resumes_byte_identically_after_sigint() {
    // Newmark's aₙ holds no friction (the impulse is whole within its step), so (x, v)
    // on disk is its whole state. (The binary of 89b893a, whose aₙ carried the lagged
    // friction force, wrote other trajectory and energy files after the resume here.)
    resumes_byte_identically("contact-resume-newmark", "method = \"newmark\"", 12.0);
}

#[test]
fn energy_csv_gets_the_contact_and_friction_columns_only_with_obstacles() {
    let scenario = net_on_floor(
        "contact-columns",
        4,
        2,
        0.01,
        "velocity = [1.0, -0.5]\n[output]\nplots = false",
        "dt = 0.005\nend = 0.3",
    );
    let out = fresh_dir("contact-columns-out");
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    let (header, rows) = read_csv(&out.join("energy.csv"));
    // The automatic κ adapts: its raises' work is a column too (tests/contact_stiffness.rs).
    assert_eq!(
        header.join(","),
        "t,kinetic,elastic,gravity,total,contact,friction,stiffening"
    );
    // The columns hold the run's barrier energy and friction work, and the balance with
    // them is what summary.json's energy figures report.
    let last = rows.last().unwrap();
    assert!(last[5] > 0.0 && last[6] > 0.0, "{last:?}");
    let sum = summary(&out);
    assert_eq!(sum["energy"]["contact"].as_f64(), Some(last[5]));
    assert_eq!(sum["energy"]["friction"].as_f64(), Some(last[6]));
    // The reference equilibrium rests on the floor, so the drift has a scale.
    assert!(sum["energy_drift"].is_number(), "{sum}");
    let (contacts, _) = read_csv(&out.join("contacts.csv"));
    assert_eq!(contacts.join(","), "t,active0,normal0,friction0,kappa");

    // Without the obstacle: the columns of before.
    let text = std::fs::read_to_string(&scenario).unwrap();
    let plain = scenario.with_file_name("no-obstacle.toml");
    let (obstacle, time) = (
        text.find("[[obstacle]]").unwrap(),
        text.find("[time]").unwrap(),
    );
    std::fs::write(&plain, format!("{}{}", &text[..obstacle], &text[time..])).unwrap();
    let out = fresh_dir("contact-columns-plain");
    common::ok(springnet(&["run", s(&plain), "--out", s(&out)]));
    let (header, _) = read_csv(&out.join("energy.csv"));
    assert_eq!(header.join(","), "t,kinetic,elastic,gravity,total");
    assert!(!out.join("contacts.csv").exists());
}

#[test]
fn static_rests_the_net_on_the_floor_with_the_barrier_and_no_friction() {
    let scenario = net_on_floor(
        "contact-static",
        5,
        2,
        0.0005,
        "[integrator]\nmethod = \"static\"\n[contact]\ndistance = 0.001",
        "dt = 0.01\nend = 0.1",
    );
    let out = fresh_dir("contact-static-out");
    common::ok(springnet(&["run", s(&scenario), "--out", s(&out)]));
    let sum = summary(&out);
    assert_eq!(sum["status"], "completed", "{sum}");
    let positions = sum["equilibrium"]["positions"].as_array().unwrap();
    for p in positions {
        let y = p[1].as_f64().unwrap();
        assert!(y > 0.0, "a node at y = {y}");
    }
    // The bottom row rests inside the barrier's reach.
    assert!(positions[0][1].as_f64().unwrap() < 0.001);
}
