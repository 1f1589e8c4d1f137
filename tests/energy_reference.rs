//! The reference equilibrium of the energy figures on the generated networks: a
//! tolerance relative to the network's force scale (issue 12, part 3), met on sheets,
//! lattices and cloths (tests/reference_cloth.rs), and said in one line where there is
//! none.

use springnet::analysis;
use springnet::generate::{self, Fix, Sheet};
use springnet::network::Network;
use springnet::reference::{self, force_scale, QUICK_ITERATIONS, RELATIVE_TOLERANCE};
use springnet::solve::NewtonSettings;

fn sheet(n: usize, shear: bool) -> Network {
    Sheet {
        nx: n,
        ny: n,
        spacing: 0.1,
        stiffness: 1000.0,
        total_mass: (n * n) as f64,
        shear,
        bend: false,
        fix: Fix::Top,
    }
    .generate()
    .network()
    .expect("a sheet")
}

/// The reference from the initial positions, as a run computes it before its first step,
/// checked against an independent solve: the Levenberg-damped static solve to a
/// tolerance 100 times tighter.
fn check_reference(network: &Network) {
    let tolerance = RELATIVE_TOLERANCE * force_scale(network);
    let start = network.initial_positions();
    let eq = reference::equilibrium(network, NewtonSettings::default(), start, QUICK_ITERATIONS)
        .expect("the reference equilibrium");
    assert!(
        eq.residual_norm <= tolerance,
        "{} > {tolerance}",
        eq.residual_norm
    );
    let tight = NewtonSettings {
        tolerance: 0.01 * tolerance,
        max_iterations: 200,
        ..Default::default()
    };
    let exact = analysis::equilibrium(network, tight, start).expect("the tight solve");
    let gap = eq
        .positions
        .iter()
        .zip(&exact.positions)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // Positions agree to far below a spacing (0.1 m), energies to 1e-10 of their size.
    assert!(gap < 1e-6, "positions {gap:e} m apart");
    let energy_gap = (eq.potential_energy - exact.potential_energy).abs();
    assert!(
        energy_gap <= 1e-10 * exact.potential_energy.abs(),
        "energies {} and {} J",
        eq.potential_energy,
        exact.potential_energy
    );
}

#[test]
fn the_force_scale_is_the_weight_or_the_stiffest_spring() {
    // 100 nodes of 1 kg, 10 of them fixed: 90 · 9.81 N of weight against k = 1000 N.
    assert_eq!(force_scale(&sheet(10, false)), 1000.0);
    // 900 free nodes: 8,829 N.
    let large = sheet(31, false);
    assert!((force_scale(&large) - 930.0 * 9.81).abs() < 1e-9);
}

#[test]
fn sheets_and_lattices_reach_their_reference() {
    for network in [sheet(30, false), sheet(30, true)] {
        check_reference(&network);
    }
    let lattice = generate::lattice([6, 6, 6], 0.1, 1000.0, 216.0)
        .network()
        .expect("a lattice");
    check_reference(&lattice);
}

/// `springnet generate KIND ARGS` then `springnet run` on it; returns the run's stdout.
fn generate_and_run(name: &str, kind_and_size: &[&str]) -> String {
    let binary = env!("CARGO_BIN_EXE_springnet");
    let dir = std::env::temp_dir().join(format!(
        "springnet-energy-reference-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let input = dir.join("input");
    let generated = std::process::Command::new(binary)
        .arg("generate")
        .args(kind_and_size)
        .arg("--out")
        .arg(&input)
        .output()
        .expect("springnet generate");
    assert!(generated.status.success(), "{generated:?}");
    let run = std::process::Command::new(binary)
        .arg("run")
        .arg(input.join("scenario.toml"))
        .args(["--t-end", "0.1", "--no-plots", "--out"])
        .arg(dir.join("out"))
        .output()
        .expect("springnet run");
    assert!(run.status.success(), "{run:?}");
    let _ = std::fs::remove_dir_all(&dir);
    String::from_utf8(run.stdout).expect("UTF-8")
}

#[test]
fn generated_sheets_lattices_and_cloths_print_their_energy_line() {
    for (name, args) in [
        ("sheet", &["sheet", "--nx", "40", "--ny", "40"][..]),
        (
            "shear-sheet",
            &["sheet", "--nx", "30", "--ny", "30", "--shear"][..],
        ),
        (
            "lattice",
            &["lattice", "--nx", "5", "--ny", "5", "--nz", "5"][..],
        ),
        ("cloth", &["cloth", "--nx", "10", "--ny", "10"][..]),
    ] {
        let stdout = generate_and_run(name, args);
        assert!(
            stdout.contains("  energy: lost "),
            "{name}: no energy line in\n{stdout}"
        );
    }
}

#[test]
fn a_network_without_a_reference_says_why_in_one_line() {
    // A sheet with no fixed node falls forever under gravity: it has no equilibrium, and
    // the run says so, once, with the reason of each try.
    let stdout = generate_and_run(
        "free-sheet",
        &["sheet", "--nx", "6", "--ny", "6", "--fix", "none"],
    );
    let lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("energy:"))
        .collect();
    assert_eq!(lines.len(), 1, "{stdout}");
    assert_eq!(
        lines[0],
        "  energy: no drift or lost fraction (measured against a reference equilibrium; none \
         was found): from the initial positions: no node \
         is fixed, so the network falls forever: no equilibrium; from the last state: no node \
         is fixed, so the network falls forever: no equilibrium"
    );
}
