//! A renumbered explicit run, which writes its state back into the user's numbering only
//! where it is read (kept frames, energy checks, the end), stopped by SIGINT and resumed
//! with `--resume`, gives the uninterrupted run's files byte for byte.

mod common;

use common::{s, summary, write_case};
use springnet::integrate::{Explicit, ExplicitScheme};

/// A 48 × 48 shear-and-bend sheet with its nodes numbered at random and its springs
/// shuffled (xorshift, fixed seed): nearly every spring straddles two node blocks, so
/// `springnet run` steps it renumbered. Symplectic Euler, undamped, every 101st step kept.
fn scattered_sheet(name: &str) -> std::path::PathBuf {
    let sheet = springnet::generate::Sheet {
        nx: 48,
        ny: 48,
        spacing: 0.05,
        stiffness: 200.0,
        total_mass: 3.0,
        shear: true,
        bend: true,
        fix: springnet::generate::Fix::Top,
    }
    .generate();
    let nodes = sheet.positions.len() / 2;
    let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
    let mut below = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    let mut new_of: Vec<usize> = (0..nodes).collect();
    for k in (1..nodes).rev() {
        new_of.swap(k, below(k + 1));
    }
    let mut positions = vec![0.0; 2 * nodes];
    for (old, &new) in new_of.iter().enumerate() {
        positions[2 * new..][..2].copy_from_slice(&sheet.positions[2 * old..][..2]);
    }
    let mut springs: Vec<(usize, usize, f64)> = sheet
        .springs
        .iter()
        .map(|&(i, j, k)| (new_of[i], new_of[j], k))
        .collect();
    for k in (1..springs.len()).rev() {
        springs.swap(k, below(k + 1));
    }
    let nodes_text: String = positions
        .chunks(2)
        .map(|p| format!("{:?} {:?}\n", p[0], p[1]))
        .collect();
    let springs_text: String = springs
        .iter()
        .map(|(i, j, k)| format!("{i} {j} {k:?}\n"))
        .collect();
    let fixed: Vec<usize> = sheet.fixed.iter().map(|&n| new_of[n]).collect();
    write_case(
        name,
        &nodes_text,
        &springs_text,
        &format!(
            "fixed = {fixed:?}\nmass = {:?}\n[integrator]\nmethod = \"symplectic-euler\"\n\
             [output]\nevery = 101\nplots = false",
            sheet.node_mass
        ),
        "dt = 2e-4\nend = 2.0",
    )
}

#[test]
fn a_renumbered_explicit_run_resumes_byte_identically_after_sigint() {
    let scenario = scattered_sheet("explicit-resume");
    let loaded = springnet::io::scenario::Scenario::from_file(&scenario).unwrap();
    let network = springnet::io::load(&loaded).unwrap().network;
    assert!(
        Explicit::new(&network, ExplicitScheme::SymplecticEuler, 0.0).is_renumbered(),
        "the scattered sheet must be stepped renumbered"
    );
    let (whole, out) = common::resume::interrupt_resume_and_compare(
        "explicit-resume",
        &[s(&scenario)],
        12,
        &["trajectory.csv", "velocity.csv", "energy.csv"],
    );
    assert_eq!(summary(&whole)["status"], "completed");
    assert_eq!(summary(&out)["final"], summary(&whole)["final"]);
}
