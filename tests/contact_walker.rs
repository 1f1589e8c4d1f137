//! examples/walker: a three-node spring robot whose actuated springs make it crawl along
//! a floor with friction, and stay where it is without friction.

mod common;

use common::{example, fresh_dir, read_csv, s, springnet};

/// The robot's node masses (examples/walker/masses.txt).
const MASSES: [f64; 3] = [0.05, 0.05, 0.2];

/// The horizontal centre of mass of each frame of `out`'s trajectory, and node 1's x.
fn centre_of_mass_x(out: &std::path::Path) -> (Vec<f64>, Vec<f64>) {
    let (_, rows) = read_csv(&out.join("trajectory.csv"));
    let total: f64 = MASSES.iter().sum();
    let com = rows
        .iter()
        .map(|r| (0..3).map(|i| MASSES[i] * r[1 + 2 * i]).sum::<f64>() / total)
        .collect();
    (com, rows.iter().map(|r| r[3]).collect())
}

/// Runs the walker with floor friction `mu` (its scenario copied, that line changed).
fn walk(name: &str, mu: f64) -> std::path::PathBuf {
    let dir = fresh_dir(name);
    for file in ["nodes.txt", "springs.txt", "masses.txt"] {
        std::fs::copy(example("walker").join(file), dir.join(file)).unwrap();
    }
    let text = std::fs::read_to_string(example("walker").join("scenario.toml")).unwrap();
    assert!(text.contains("friction = 0.5\n"));
    let scenario = dir.join("scenario.toml");
    std::fs::write(
        &scenario,
        text.replace("friction = 0.5\n", &format!("friction = {mu}\n")),
    )
    .unwrap();
    let out = dir.join("out");
    common::ok(springnet(&[
        "run",
        s(&scenario),
        "--no-plots",
        "--out",
        s(&out),
    ]));
    out
}

#[test]
fn the_walker_crawls_more_than_half_a_metre_in_10_s_on_a_floor_with_friction() {
    // Measured: 1.13 m (centre of mass, 10 s, 20 gait cycles).
    let out = walk("walker-friction", 0.5);
    let (com, _) = centre_of_mass_x(&out);
    assert_eq!(com.len(), 501);
    let distance = com.last().unwrap() - com[0];
    assert!(distance > 0.5, "crawled {distance} m in 10 s");
    // It walks, not slides once: it advances in every second of the run.
    for second in 0..10 {
        let gained = com[50 * (second + 1)] - com[50 * second];
        assert!(gained > 0.0, "went back {gained} m in second {second}");
    }
    let (header, rows) = read_csv(&out.join("energy.csv"));
    let friction = header.iter().position(|h| h == "friction").unwrap();
    assert!(rows.last().unwrap()[friction] > 0.0);
}

#[test]
fn without_friction_the_walkers_centre_of_mass_does_not_move() {
    // With μ = 0 the floor pushes only along its normal (vertical) and gravity is
    // vertical: no horizontal external force, so the total horizontal momentum stays at
    // its initial 0 and the centre of mass x stays put (Newton's second law for a system
    // of particles, e.g. Goldstein, Classical Mechanics, §1.2). Implicit Euler conserves
    // linear momentum exactly up to the Newton residual (tolerance 1e-9 N).
    let out = walk("walker-frictionless", 0.0);
    let (com, foot) = centre_of_mass_x(&out);
    let spread = com.iter().fold(0.0_f64, |m, &x| m.max((x - com[0]).abs()));
    assert!(spread < 1e-9, "the centre of mass moved {spread} m");
    // The gait still ran: the front foot swung back and forth by centimetres.
    let (lo, hi) = foot
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    assert!(hi - lo > 0.02, "the front foot moved only {} m", hi - lo);
}
