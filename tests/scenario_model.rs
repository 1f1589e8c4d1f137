//! The settings model: one `Scenario` read from TOML, overridden by flags, written back
//! to TOML, and fingerprinted as springnet 0.1 did.

mod common;

use springnet::io::load_fingerprinted;
use springnet::io::run_dir::{fingerprint, network_fingerprint};
use springnet::io::scenario::{Overrides, Scenario, ScenarioError};
use springnet::Method;
use std::path::Path;

/// A scenario that sets a key of every table (masses from a file, Newmark, damping, a
/// stride, chosen output nodes, an animation).
fn pin_case(name: &str) -> std::path::PathBuf {
    let dir = common::fresh_dir(&format!("scenario-model-{name}"));
    std::fs::write(dir.join("nodes.txt"), "0 0\n1 0\n2 0\n").unwrap();
    std::fs::write(dir.join("springs.txt"), "0 1 100\n1 2 100\n").unwrap();
    std::fs::write(dir.join("masses.txt"), "1\n2\n3\n").unwrap();
    let path = dir.join("scenario.toml");
    std::fs::write(
        &path,
        "name = \"pin\"\nnodes = \"nodes.txt\"\nsprings = \"springs.txt\"\nfixed = [0]\n\
         masses = \"masses.txt\"\ngravity = [0.0, -10.0]\n[integrator]\nmethod = \"newmark\"\n\
         beta = 0.3\ndamping = 0.5\n[output]\nevery = 2\nnodes = [1, 2]\nanimation = true\n\
         [time]\ndt = 0.05\nend = 0.2\n",
    )
    .unwrap();
    path
}

#[test]
fn fingerprints_are_those_of_springnet_0_1() {
    // Written by springnet at d215496 (`springnet run scenario.toml` on the same files):
    // results made then can still be resumed and overwritten now.
    let scenario = Scenario::from_file(&pin_case("fingerprint")).unwrap();
    assert_eq!(fingerprint(&scenario).unwrap(), "d21d93be2fd6f5c8");
    assert_eq!(network_fingerprint(&scenario).unwrap(), "6a69d4476c1a068e");
}

/// The fingerprints hashed as `run` parses the files (one read) are those of springnet
/// 0.1 too, and equal to the ones read from the files, for a scenario with every input
/// file: nodes, springs, masses, velocities and a load table.
#[test]
fn fingerprints_hashed_while_loading_are_those_read_from_the_files() {
    let pinned = Scenario::from_file(&pin_case("fingerprint-loaded")).unwrap();
    let (_, hashed) = load_fingerprinted(&pinned).unwrap();
    assert_eq!(hashed.scenario, "d21d93be2fd6f5c8");
    assert_eq!(hashed.network, "6a69d4476c1a068e");
    let path = pin_case("fingerprint-every-file");
    let dir = path.parent().unwrap();
    std::fs::write(dir.join("velocities.txt"), "0 0\n0.5 0\n1 0.25\n").unwrap();
    std::fs::write(dir.join("load.csv"), "t,fx,fy\n0,0,0\n1,2,0\n").unwrap();
    let mut text = std::fs::read_to_string(&path).unwrap();
    text = text.replace(
        "[integrator]",
        "velocities = \"velocities.txt\"\n[[load]]\nnodes = [2]\ntable = \"load.csv\"\n\
         [integrator]",
    );
    std::fs::write(&path, text).unwrap();
    let every_file = Scenario::from_file(&path).unwrap();
    assert_eq!(every_file.further_inputs().len(), 2);
    let (_, hashed) = load_fingerprinted(&every_file).unwrap();
    assert_eq!(hashed.scenario, fingerprint(&every_file).unwrap());
    assert_eq!(hashed.network, network_fingerprint(&every_file).unwrap());
    assert_ne!(
        hashed.scenario, "d21d93be2fd6f5c8",
        "the further files are hashed"
    );
    assert_eq!(hashed.network, "6a69d4476c1a068e", "not in the network's");
}

#[test]
fn fingerprint_follows_results_not_drawings() {
    let scenario = Scenario::from_file(&pin_case("drawings")).unwrap();
    let base = fingerprint(&scenario).unwrap();
    let mut drawn = scenario.clone();
    drawn.output.animation_fps = 5.0;
    drawn.output.snapshots = Some(vec![0.1]);
    assert_eq!(
        fingerprint(&drawn).unwrap(),
        base,
        "drawing keys do not shape results"
    );
    let mut stiffer = scenario.clone();
    stiffer.integrator.beta = 0.25;
    assert_ne!(fingerprint(&stiffer).unwrap(), base);
}

#[test]
fn resolved_scenario_round_trips_through_toml() {
    for path in [
        pin_case("round-trip"),
        common::example("homework-a").join("scenario.toml"),
        common::example("homework-b").join("scenario.toml"),
    ] {
        let scenario = Scenario::from_file(&path).unwrap();
        let text = scenario.to_toml();
        // Written next to the original, its (resolved) paths still name the same files.
        let again = Scenario::from_toml(&text, &path).unwrap();
        assert_eq!(again, scenario, "{}:\n{text}", path.display());
        assert_eq!(
            fingerprint(&again).unwrap(),
            fingerprint(&scenario).unwrap()
        );
    }
}

#[test]
fn every_default_is_written_out() {
    let scenario =
        Scenario::from_file(&common::example("homework-a").join("scenario.toml")).unwrap();
    let text = scenario.to_toml();
    for key in [
        "max_halvings = 8",
        "beta = 0.25",
        "reuse_factorization = \"auto\"",
        "linear_solver = \"cholesky\"",
        "animation_fps = 20.0",
        "[time]",
    ] {
        assert!(text.contains(key), "`{key}` missing from:\n{text}");
    }
}

#[test]
fn flags_override_the_file() {
    let path = pin_case("flags");
    let flags = Overrides {
        dt: Some(0.01),
        method: Some(Method::Verlet),
        mass: Some(2.0),
        every: Some(1),
        no_energy: true,
        ..Overrides::default()
    };
    let scenario = Scenario::resolve(Some(&path), &flags).unwrap();
    assert_eq!(scenario.dt(), 0.01);
    assert_eq!(scenario.t_end(), 0.2, "the file's end time stays");
    assert_eq!(scenario.method(), Method::Verlet);
    assert_eq!(scenario.masses, None, "--mass replaces the masses file");
    assert_eq!(scenario.mass, Some(2.0));
    assert_eq!(scenario.output.every, 1);
    assert!(!scenario.output.energy);
    assert_eq!(scenario.integrator.beta, 0.3, "what no flag names stays");
    assert!(scenario.output.animation);
}

#[test]
fn flags_alone_need_the_network_and_the_time() {
    let error = Scenario::resolve(None, &Overrides::default()).unwrap_err();
    assert!(matches!(error, ScenarioError::MissingFlags { .. }));
    assert_eq!(
        error.to_string(),
        "without a scenario file, give --nodes, --springs, --dt, --t-end (see `springnet run \
         --help`)"
    );
    let dir = common::example("homework-a");
    let flags = Overrides {
        nodes: Some(dir.join("nodes.txt")),
        springs: Some(dir.join("springs.txt")),
        dt: Some(0.1),
        t_end: Some(1.0),
        ..Overrides::default()
    };
    let scenario = Scenario::resolve(None, &flags).unwrap();
    assert_eq!(scenario.name, "command-line");
    assert_eq!((scenario.dt(), scenario.t_end()), (0.1, 1.0));
    scenario.validate().unwrap();
}

#[test]
fn unknown_keys_name_the_place_and_the_choices() {
    let text =
        "nodes = \"n\"\nsprings = \"s\"\n[time]\ndt = 0.1\nend = 1\n[integrator]\nbetaa = 1\n";
    let error = Scenario::from_toml(text, Path::new("dir/scenario.toml")).unwrap_err();
    let message = error.to_string();
    assert!(
        message
            .starts_with("dir/scenario.toml:7:1: unknown field `betaa`, expected one of `method`"),
        "{message}"
    );
    let error = Scenario::from_toml("nodes = \"n\"\n", Path::new("s.toml")).unwrap_err();
    assert!(
        error.to_string().contains("missing field `springs`"),
        "{error}"
    );
}
