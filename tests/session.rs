//! `session::Session`, the stepping API under the Python package: a run through it equals
//! `springnet run` bit for bit (for every shipped example, so that a scenario key added
//! to the runner but not to the session shows up here), steps in chunks equal one run,
//! and a state set between steps is the state stepped.

use springnet::io::scenario::Scenario;
use springnet::runner::run_scenario;
use springnet::session::{Hooks, Session, SessionError};
use std::path::{Path, PathBuf};

/// The rows of a CSV result file, header dropped, each as its numbers.
fn rows(path: &Path) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// Every shipped example's scenario that steps in time.
fn example_scenarios() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let mut found: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|entry| {
            let path = entry.ok()?.path().join("scenario.toml");
            path.is_file().then_some(path)
        })
        .filter(|path| Scenario::from_file(path).unwrap().method() != springnet::Method::Static)
        .collect();
    found.sort();
    found
}

fn no_plots(path: &Path) -> Scenario {
    let mut scenario = Scenario::from_file(path).unwrap();
    scenario.output.plots = false;
    scenario.output.animation = false;
    scenario.output.vtk = false;
    scenario
}

#[test]
fn a_session_run_equals_the_cli_run_for_every_example() {
    let examples = example_scenarios();
    assert!(examples.len() >= 2, "{examples:?}");
    for path in examples {
        let scenario = no_plots(&path);
        let out = tempdir(&format!("session-{}", scenario.name));
        let cli = run_scenario(&scenario, &out).unwrap();
        assert!(cli.error.is_none(), "{path:?}: {:?}", cli.error);

        let mut session = Session::new(&scenario).unwrap();
        let run = session
            .run(scenario.t_end(), scenario.output.every, &Hooks::default())
            .unwrap();
        assert!(run.error.is_none());
        let frames = &run.frames;
        let dofs = session.network().dof_count();
        let trajectory = rows(&out.join("trajectory.csv"));
        let velocity = rows(&out.join("velocity.csv"));
        assert_eq!(trajectory.len(), frames.times.len(), "{path:?}");
        for (k, (x, v)) in trajectory.iter().zip(&velocity).enumerate() {
            assert_eq!(x[0].to_bits(), frames.times[k].to_bits());
            let (px, pv) = (
                &frames.positions[k * dofs..][..dofs],
                &frames.velocities[k * dofs..][..dofs],
            );
            assert!(
                x[1..]
                    .iter()
                    .zip(px)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{path:?} frame {k}"
            );
            assert!(
                v[1..]
                    .iter()
                    .zip(pv)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{path:?} frame {k}"
            );
        }
        if scenario.output.energy {
            let energy = rows(&out.join("energy.csv"));
            for (c, (_, column)) in frames.energies.iter().enumerate() {
                assert!(energy
                    .iter()
                    .zip(column)
                    .all(|(row, value)| row[c + 1].to_bits() == value.to_bits()));
            }
        }
        // The summary's figures are the CLI's (wall time and file lists aside).
        let (a, b) = (&cli.summary, &run.summary);
        assert_eq!(a.steps, b.steps);
        assert_eq!(a.frames, b.frames);
        assert_eq!(a.newton_iterations, b.newton_iterations);
        assert_eq!(a.energy_lost_fraction, b.energy_lost_fraction);
        assert_eq!(a.energy_drift, b.energy_drift);
        assert_eq!(a.energy, b.energy);
        assert_eq!(a.final_state, b.final_state);
        assert_eq!(a.scenario_hash, b.scenario_hash);
        let _ = std::fs::remove_dir_all(&out);
    }
}

fn homework_b() -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    no_plots(&root.join("examples/homework-b/scenario.toml"))
}

fn tempdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("springnet-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn steps_in_chunks_equal_one_run() {
    for method in [springnet::Method::ImplicitEuler, springnet::Method::Newmark] {
        let mut scenario = homework_b();
        scenario.integrator.method = method;
        let mut whole = Session::new(&scenario).unwrap();
        let run = whole.run(20.0, 1, &Hooks::default()).unwrap();
        let mut stepped = Session::new(&scenario).unwrap();
        for _ in 0..100 {
            stepped.step(1, &Hooks::default()).unwrap();
        }
        stepped.step(50, &Hooks::default()).unwrap();
        let rest = stepped.run(20.0, 1, &Hooks::default()).unwrap();
        assert_eq!(stepped.state(), whole.state(), "{method}");
        assert_eq!(stepped.state().time, 20.0);
        // The second run starts with the state it was called at (t = 15).
        assert_eq!(rest.frames.times.len(), 51);
        assert_eq!(rest.frames.times[0], 150.0 * 0.1);
        let dofs = whole.network().dof_count();
        assert_eq!(
            rest.frames.positions[..],
            run.frames.positions[150 * dofs..],
            "{method}"
        );
    }
}

#[test]
fn a_state_set_between_steps_is_the_state_stepped() {
    // Newmark, whose acceleration from the old state must be forgotten.
    let mut scenario = homework_b();
    scenario.integrator.method = springnet::Method::Newmark;
    let mut controlled = Session::new(&scenario).unwrap();
    controlled.step(5, &Hooks::default()).unwrap();
    let mut x = controlled.state().positions.clone();
    x[3] += 0.1; // node 1 lifted by 0.1 m
    let v = vec![0.0; x.len()];
    controlled.set_positions(&x).unwrap();
    controlled.set_velocities(&v).unwrap();
    assert_eq!(controlled.state().positions, x);

    // A session that starts from that state at that time steps to the same numbers.
    let mut fresh = Session::new(&scenario).unwrap();
    fresh.set_time(5.0 * 0.1).unwrap();
    fresh.set_positions(&x).unwrap();
    fresh.set_velocities(&v).unwrap();
    let mut untouched = Session::new(&scenario).unwrap();
    untouched.step(5, &Hooks::default()).unwrap();
    for _ in 0..3 {
        controlled.step(1, &Hooks::default()).unwrap();
        fresh.step(1, &Hooks::default()).unwrap();
        untouched.step(1, &Hooks::default()).unwrap();
    }
    assert_eq!(controlled.state(), fresh.state());
    assert_ne!(controlled.state().positions, untouched.state().positions);

    assert!(matches!(
        controlled.set_positions(&[0.0; 3]),
        Err(SessionError::Request(_))
    ));
    assert!(matches!(
        controlled.set_time(0.15),
        Err(SessionError::Request(_))
    ));
    controlled.set_time(2.0 * 0.1).unwrap();
    assert_eq!(controlled.step_index(), 2);
}

#[test]
fn a_run_to_an_end_off_the_grid_shortens_its_last_step_as_the_cli_does() {
    let mut scenario = homework_b();
    scenario.time = Some(springnet::io::scenario::TimeSettings { dt: 0.1, end: 1.05 });
    let out = tempdir("session-offgrid");
    let cli = run_scenario(&scenario, &out).unwrap();
    let mut session = Session::new(&scenario).unwrap();
    let run = session.run(1.05, 1, &Hooks::default()).unwrap();
    assert_eq!(run.summary.final_state, cli.summary.final_state);
    assert_eq!(session.state().time, 1.05);
    assert!(matches!(
        session.step(1, &Hooks::default()),
        Err(SessionError::Request(_))
    ));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn initial_velocities_from_the_scenario_start_the_session_as_they_start_the_cli() {
    let mut scenario = homework_b();
    scenario.velocity = Some(vec![0.5, -0.25]);
    scenario.time = Some(springnet::io::scenario::TimeSettings { dt: 0.1, end: 5.0 });
    let out = tempdir("session-velocity");
    let cli = run_scenario(&scenario, &out).unwrap();
    let mut session = Session::new(&scenario).unwrap();
    assert_eq!(session.state().velocities[2..4], [0.5, -0.25]);
    let run = session.run(5.0, 1, &Hooks::default()).unwrap();
    assert_eq!(run.summary.final_state, cli.summary.final_state);
    assert_eq!(run.summary.energy, cli.summary.energy);
    let _ = std::fs::remove_dir_all(&out);
}
