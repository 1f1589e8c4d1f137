//! A small scenario builder for input and run tests, and the run-and-read helpers that
//! go with it (shared by tests/loads.rs, tests/motion.rs, tests/velocities.rs,
//! tests/actuators.rs and tests/rest_lengths.rs).

use springnet::io::{load_network, scenario::Scenario};
use std::path::{Path, PathBuf};

/// A scenario written into a fresh folder: `nodes.txt`, `springs.txt`, a `scenario.toml`
/// with `toml` lines before its `[time]` table, and side files (tables, velocities).
pub struct Case {
    name: String,
    nodes: String,
    springs: String,
    toml: String,
    time: String,
    files: Vec<(String, String)>,
}

impl Case {
    /// Folder `name`, the given nodes and springs, `[time] dt = 0.1, end = 1`.
    pub fn new(name: &str, nodes: &str, springs: &str) -> Self {
        Self {
            name: name.into(),
            nodes: nodes.into(),
            springs: springs.into(),
            toml: String::new(),
            time: "dt = 0.1\nend = 1".into(),
            files: Vec::new(),
        }
    }

    /// Adds scenario lines (before `[time]`).
    pub fn toml(mut self, lines: &str) -> Self {
        self.toml.push_str(lines);
        self.toml.push('\n');
        self
    }

    /// The `[time]` table's lines.
    pub fn time(mut self, lines: &str) -> Self {
        self.time = lines.into();
        self
    }

    /// A side file `name` with `contents`, beside the scenario.
    pub fn file(mut self, name: &str, contents: &str) -> Self {
        self.files.push((name.into(), contents.into()));
        self
    }

    /// Writes the folder; the scenario's path.
    pub fn write(&self) -> PathBuf {
        let path = super::write_case(
            &self.name,
            &self.nodes,
            &self.springs,
            &self.toml,
            &self.time,
        );
        for (name, contents) in &self.files {
            std::fs::write(path.with_file_name(name), contents).unwrap();
        }
        path
    }

    /// Writes it and loads its network, expecting an input error: the message.
    pub fn load_error(&self) -> String {
        load_error(&self.write())
    }
}

/// Loads the scenario at `path` and its network (and spring schedule: actuators),
/// expecting an input error; the message.
pub fn load_error(path: &Path) -> String {
    let loaded = Scenario::from_file(path).and_then(|scenario| {
        let mut network = load_network(&scenario)?;
        springnet::io::spring_schedule(&scenario, &mut network)
    });
    match loaded {
        Ok(_) => panic!("{}: expected an error", path.display()),
        Err(e) => e.to_string(),
    }
}

/// Insists that `message` mentions every one of `parts`.
pub fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(
            message.contains(part),
            "`{message}` should mention `{part}`"
        );
    }
}

/// Runs `springnet run SCENARIO --no-plots EXTRA` into a fresh folder `name`, insisting
/// on success; the folder.
pub fn run(name: &str, scenario: &Path, extra: &[&str]) -> PathBuf {
    let out = super::fresh_dir(name);
    let mut args = vec![
        "run",
        super::s(scenario),
        "--no-plots",
        "--out",
        super::s(&out),
    ];
    args.extend_from_slice(extra);
    super::ok(super::springnet(&args));
    out
}

/// `summary.json`'s static equilibrium positions, flat.
pub fn equilibrium(out: &Path) -> Vec<f64> {
    super::summary(out)["equilibrium"]["positions"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| p.as_array().unwrap().iter().map(|c| c.as_f64().unwrap()))
        .collect()
}

/// The reaction along `dof` ("x", "y", "z") of `node` in `summary.json`.
pub fn reaction(out: &Path, node: u64, dof: &str) -> f64 {
    super::summary(out)["reactions"]["forces"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["node"] == node && r["dof"] == dof)
        .unwrap_or_else(|| panic!("no reaction {dof}{node}"))["force"]
        .as_f64()
        .unwrap()
}
