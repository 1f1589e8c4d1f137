//! The output folder's rules: what may be written where.
//!
//! * [`fingerprint`] hashes everything that shapes a run's results (settings and input
//!   file contents); `summary.json` records it, and a folder is overwritten or resumed
//!   only by the scenario that made it ([`guard`]), or with `--force` ([`clear_results`]).
//! * [`network_fingerprint`] hashes what a picture depends on; [`scenario_of_run`] checks
//!   it before anything is drawn from a run.
//! * [`RESOLVED_FILE`] is the run's resolved scenario (every setting, flags included,
//!   input paths absolute): `--resume OUT_DIR`, `plot OUT_DIR` and `animate OUT_DIR` read
//!   it ([`scenario_to_resume`], [`scenario_of_run`]), and a refusal names each setting
//!   that differs from it.

use super::output::{
    Summary, ENERGY_FILE, SUMMARY_FILE, TRAJECTORY_FILE, TRAJECTORY_NPY, VELOCITY_FILE,
    VELOCITY_NPY,
};
use super::results::ResultsError;
use super::scenario::{flag_text, MassSpec, Overrides, Scenario, ScenarioError};
use super::vtk::{PVD_FILE, VTK_DIR};
use super::{folder, InputError};
use crate::limits::quote;
use crate::network::Network;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why an output folder may not be used, or could not be prepared.
#[derive(Debug, Error)]
pub enum RunDirError {
    /// A file or folder could not be read, written or removed.
    #[error("cannot write results to `{}`: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The folder holds something this run must not overwrite, or cannot resume.
    #[error("`{}`: {message}", path.display())]
    Refused {
        /// The folder.
        path: PathBuf,
        /// What is there and what to do.
        message: String,
    },
    /// The run's summary is unreadable.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// The scenario of a run is bad, or its input files are.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The run was described by flags, so its summary names no scenario.
    #[error(
        "{}/summary.json names no scenario file (the run was described by flags): give it \
         with --scenario",
        out_dir.display()
    )]
    NoScenario {
        /// The run's folder.
        out_dir: PathBuf,
    },
    /// The scenario named for a run cannot be read.
    #[error("the scenario of {} ({}); give another with --scenario", out_dir.display(), path.display())]
    Scenario {
        /// The run's folder.
        out_dir: PathBuf,
        /// The scenario file.
        path: PathBuf,
        /// What is wrong with it.
        source: Box<InputError>,
    },
    /// The scenario's network is not the one that made the run.
    #[error(
        "the network of {} (nodes, springs, fixed nodes; fingerprint {now}) is not the one \
         that made the results in {} (fingerprint {then}): the plots would draw another \
         network. Give the scenario that made them with --scenario",
        path.display(),
        out_dir.display()
    )]
    OtherNetwork {
        /// The scenario file.
        path: PathBuf,
        /// The run's folder.
        out_dir: PathBuf,
        /// The scenario's network fingerprint.
        now: String,
        /// The run's.
        then: String,
    },
}

/// The scenario's settings as springnet 0.1 hashed them (its `Debug` form, field by
/// field): kept so that fingerprints, and so `--resume` and overwriting, carry over.
#[derive(Debug)]
#[allow(dead_code)] // read through `Debug` only
struct Scenario01<'a> {
    origin: Option<PathBuf>,
    name: &'a str,
    nodes: PathBuf,
    springs: PathBuf,
    fixed: &'a [usize],
    masses: MassSpec,
    gravity: &'a Option<Vec<f64>>,
    dt: f64,
    t_end: f64,
    method: crate::Method,
    newton: crate::solve::NewtonSettings,
    newmark: crate::integrate::NewmarkParameters,
    damping: f64,
    max_halvings: usize,
    allow_duplicate_springs: bool,
    output_every: usize,
    energy: bool,
    format: super::output::OutputFormat,
    output_nodes: &'a Option<Vec<usize>>,
    vtk: bool,
    plots: crate::plot::PlotSettings,
}

/// A 64-bit FNV-1a hash (hex) of everything that shapes a run's results: the scenario's
/// settings and the contents of its input files (not their paths). Another springnet
/// version may hash differently, and then refuses to resume.
pub fn fingerprint(scenario: &Scenario) -> Result<String, InputError> {
    let mut hash = settings_hash(scenario);
    let named = |key| move |e| super::named_unreadable(scenario, key, e);
    hash.write_file(&scenario.nodes).map_err(named("nodes"))?;
    hash.write_file(&scenario.springs)
        .map_err(named("springs"))?;
    if let MassSpec::File(path) = scenario.mass_spec() {
        hash.write_file(&path).map_err(named("masses"))?;
    }
    further_inputs_hash(hash, scenario)
}

/// The start of [`fingerprint`]: the hash of the scenario's settings, before its files.
fn settings_hash(scenario: &Scenario) -> Fnv1a {
    let mut hash = Fnv1a::default();
    let masses = match scenario.mass_spec() {
        MassSpec::File(_) => MassSpec::File(PathBuf::new()),
        uniform => uniform,
    };
    let gravity = scenario.gravity.clone().filter(|g| !is_default_gravity(g));
    let canonical = Scenario01 {
        origin: None,
        name: &scenario.name,
        nodes: PathBuf::new(),
        springs: PathBuf::new(),
        fixed: &scenario.fixed,
        masses,
        gravity: &gravity,
        dt: scenario.dt(),
        t_end: scenario.t_end(),
        method: scenario.method(),
        newton: scenario.newton(),
        newmark: scenario.integrator.newmark(),
        damping: scenario.integrator.damping,
        max_halvings: scenario.integrator.max_halvings,
        allow_duplicate_springs: scenario.allow_duplicate_springs,
        output_every: scenario.output.every,
        energy: scenario.output.energy,
        format: scenario.output.format,
        output_nodes: &scenario.output.nodes,
        vtk: scenario.output.vtk,
        plots: crate::plot::PlotSettings::default(),
    };
    hash.write(
        format!("{canonical:?}")
            .replacen("Scenario01", "Scenario", 1)
            .as_bytes(),
    );
    if let Some(newer) = settings_since_01(&scenario.without_further_input_paths()) {
        hash.write(newer.as_bytes());
    }
    hash
}

/// The end of [`fingerprint`]: `hash` (up to the masses file) with the further input
/// files', in hex.
fn further_inputs_hash(mut hash: Fnv1a, scenario: &Scenario) -> Result<String, InputError> {
    for path in scenario.further_inputs() {
        hash.write_file(path)?;
    }
    Ok(format!("{:016x}", hash.0))
}

/// Whether `gravity` is the default of its dimension: given or not, the same run (so an
/// absent `gravity` and `gravity = [0, -9.81]` hash, and compare, alike).
fn is_default_gravity(gravity: &[f64]) -> bool {
    matches!(gravity.len(), 2 | 3) && gravity == crate::network::default_gravity(gravity.len())
}

/// The keys [`Scenario01`] covers, by table (`""`: the top level).
const KEYS_OF_01: [(&str, &[&str]); 3] = [
    (
        "",
        &[
            "name",
            "nodes",
            "springs",
            "fixed",
            "mass",
            "masses",
            "gravity",
            "allow_duplicate_springs",
            "time",
        ],
    ),
    (
        "integrator",
        &[
            "method",
            "tolerance",
            "max_iterations",
            "beta",
            "gamma",
            "damping",
            "max_halvings",
            "reuse_factorization",
            "linear_solver",
        ],
    ),
    (
        "output",
        &[
            "every",
            "energy",
            "format",
            "nodes",
            "vtk",
            "plots",
            "snapshots",
            "plot_nodes",
            "animation",
            "animation_fps",
            "animation_seconds",
        ],
    ),
];

/// The settings added after springnet 0.1, as TOML, or `None` where none is set: so a
/// new setting enters the fingerprint by itself, and scenarios that do not use it keep
/// their 0.1 fingerprint.
fn settings_since_01(scenario: &Scenario) -> Option<String> {
    let mut table = toml::Table::try_from(scenario).ok()?;
    for (name, keys) in KEYS_OF_01 {
        let section = match name {
            "" => Some(&mut table),
            name => table.get_mut(name).and_then(toml::Value::as_table_mut),
        };
        if let Some(section) = section {
            keys.iter().for_each(|key| drop(section.remove(*key)));
        }
    }
    table.retain(|_, value| value.as_table().is_none_or(|t| !t.is_empty()));
    (!table.is_empty()).then(|| table.to_string())
}

/// A 64-bit FNV-1a hash (hex) of what a picture of the run depends on: the contents of
/// the nodes and springs files and the fixed nodes. [`scenario_of_run`] checks it, so
/// nothing is drawn with a network that has changed since the run.
pub fn network_fingerprint(scenario: &Scenario) -> Result<String, InputError> {
    let mut hash = Fnv1a::default();
    // Inputs moved since the run: the error names the key of the resolved scenario
    // (hostile trial 27: `plot OUT` said only "cannot read `…/nodes.txt`").
    let named = |key| move |e| super::named_unreadable(scenario, key, e);
    hash.write_file(&scenario.nodes).map_err(named("nodes"))?;
    hash.write_file(&scenario.springs)
        .map_err(named("springs"))?;
    Ok(fixed_nodes_hash(hash, scenario))
}

/// The end of [`network_fingerprint`]: `hash` (of the two files) with the fixed nodes, in
/// hex.
fn fixed_nodes_hash(mut hash: Fnv1a, scenario: &Scenario) -> String {
    hash.write(format!("{:?}", scenario.fixed).as_bytes());
    format!("{:016x}", hash.0)
}

/// A run's [`fingerprint`] and [`network_fingerprint`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprints {
    /// [`fingerprint`]: `summary.json`'s `scenario_hash`.
    pub scenario: String,
    /// [`network_fingerprint`]: `summary.json`'s `network_hash`.
    pub network: String,
}

/// Both fingerprints of a scenario, hashed from its nodes, springs and masses files as
/// they are parsed ([`crate::io::load_fingerprinted`]): the bytes hashed are the bytes
/// read, and the files are read once instead of three times (the 355² sheet's 12 MB
/// were 9 % of a run's start-up). The further input files (velocities, tables) are
/// read again, as [`fingerprint`] reads them.
pub(crate) struct InputHashes {
    /// [`fingerprint`]'s hash so far.
    scenario: Fnv1a,
    /// [`network_fingerprint`]'s hash so far.
    network: Fnv1a,
}

impl InputHashes {
    /// Before any file: the scenario's settings hashed.
    pub(crate) fn new(scenario: &Scenario) -> Self {
        Self {
            scenario: settings_hash(scenario),
            network: Fnv1a::default(),
        }
    }

    /// Bytes of the nodes or the springs file, which both fingerprints hash. The two
    /// hashes go byte by byte side by side: FNV-1a waits on each multiplication, so two
    /// cost the time of one.
    #[inline]
    pub(crate) fn network_bytes(&mut self, bytes: &[u8]) {
        let (mut scenario, mut network) = (self.scenario.0, self.network.0);
        for &b in bytes {
            scenario = (scenario ^ u64::from(b)).wrapping_mul(FNV_PRIME);
            network = (network ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
        (self.scenario.0, self.network.0) = (scenario, network);
    }

    /// The end of the nodes or the springs file.
    pub(crate) fn network_file_end(&mut self) {
        self.network_bytes(&[FILE_END]);
    }

    /// Bytes of the masses file, which only [`fingerprint`] hashes.
    #[inline]
    pub(crate) fn masses_bytes(&mut self, bytes: &[u8]) {
        self.scenario.write(bytes);
    }

    /// The end of the masses file.
    pub(crate) fn masses_file_end(&mut self) {
        self.scenario.write(&[FILE_END]);
    }

    /// The fingerprints, once the nodes, springs and masses files are read.
    pub(crate) fn finish(self, scenario: &Scenario) -> Result<Fingerprints, InputError> {
        Ok(Fingerprints {
            scenario: further_inputs_hash(self.scenario, scenario)?,
            network: fixed_nodes_hash(self.network, scenario),
        })
    }
}

/// FNV-1a's 64-bit prime.
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Hashed after each file's contents.
const FILE_END: u8 = 0xff;

/// The 64-bit Fowler–Noll–Vo hash, FNV-1a.
struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Hashes a file's contents, then a separator.
    fn write_file(&mut self, path: &Path) -> Result<(), InputError> {
        let mut file = super::open_input(path)?;
        let mut buffer = vec![0; 1 << 16];
        loop {
            crate::interrupt::check().map_err(|stop| {
                InputError::io(
                    path,
                    std::io::Error::new(std::io::ErrorKind::Interrupted, stop),
                )
            })?;
            let n =
                std::io::Read::read(&mut file, &mut buffer).map_err(|e| InputError::io(path, e))?;
            if n == 0 {
                break;
            }
            self.write(&buffer[..n]);
        }
        self.write(&[FILE_END]);
        Ok(())
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(FNV_PRIME);
        }
    }
}

/// The resolved scenario of the run in an output folder: every setting, flags included,
/// with absolute input paths; a scenario file with the run's fingerprint.
pub const RESOLVED_FILE: &str = "scenario.resolved.toml";

/// Writes `scenario` (input paths made absolute) into `out_dir` as [`RESOLVED_FILE`],
/// atomically.
pub fn write_resolved(out_dir: &Path, scenario: &Scenario) -> std::io::Result<PathBuf> {
    let path = out_dir.join(RESOLVED_FILE);
    let temporary = out_dir.join(format!(".{RESOLVED_FILE}.tmp"));
    let text = format!(
        "# The resolved scenario of the run in this folder (springnet {}): every setting, flags\n\
         # included. `springnet run --resume DIR`, `springnet plot DIR` and `springnet animate\n\
         # DIR` read it; `springnet run {RESOLVED_FILE}` runs it again.\n{}",
        env!("CARGO_PKG_VERSION"),
        scenario.with_absolute_paths().to_toml()
    );
    folder::write(&temporary, text)?;
    folder::rename(&temporary, &path)?;
    Ok(path)
}

/// The resolved scenario of the run in `out_dir` (not validated), or `None` where the
/// folder has none (a run of an older springnet, or no run).
pub fn read_resolved(out_dir: &Path) -> Result<Option<Scenario>, InputError> {
    let path = out_dir.join(RESOLVED_FILE);
    if std::fs::symlink_metadata(&path).is_err() {
        return Ok(None);
    }
    let text = crate::limits::read_text(&path, crate::limits::MAX_SCENARIO_BYTES)?;
    Scenario::from_toml(&text, &path).map(Some)
}

/// The scenario of `springnet run --resume OUT_DIR` given no scenario file: the folder's
/// resolved scenario with `overrides` applied; in a folder without one, the flags alone
/// (as [`Scenario::resolve`]).
pub fn scenario_to_resume(
    out_dir: &Path,
    overrides: &Overrides,
) -> Result<Scenario, ScenarioError> {
    match read_resolved(out_dir)? {
        Some(resolved) => {
            let mut scenario = resolved.clone();
            scenario.apply(overrides);
            // Other input files given beside `--resume` are refused before they are read:
            // a network that does not fit the run's other files failed to load and blamed
            // the springs file (hostile trial 27), where a resume of the wrong network
            // is what is wrong.
            let files_given = [
                &overrides.nodes,
                &overrides.springs,
                &overrides.masses,
                &overrides.velocities,
            ]
            .iter()
            .any(|given| given.is_some());
            let lines = match files_given {
                true => differences(&scenario, &resolved, out_dir),
                false => Vec::new(),
            };
            if lines.is_empty() {
                // The same files under other names (a link, `..`): the run's own names
                // stay in its resolved scenario, which a later resume, `plot` and
                // `animate` read (hostile trial 27b: a link named once, then removed,
                // broke them).
                // A file given where the run's has moved away is kept: it is the one
                // there is (the fingerprint checks it).
                let there = |path: &Path| std::fs::metadata(path).is_ok();
                if there(&resolved.nodes) {
                    scenario.nodes.clone_from(&resolved.nodes);
                }
                if there(&resolved.springs) {
                    scenario.springs.clone_from(&resolved.springs);
                }
                for (now, then) in [
                    (&mut scenario.masses, &resolved.masses),
                    (&mut scenario.velocities, &resolved.velocities),
                ] {
                    if then.as_deref().is_some_and(there) {
                        now.clone_from(then);
                    }
                }
            } else {
                let why: String = lines.iter().map(|line| format!("\n  {line}")).collect();
                return Err(InputError::file(
                    out_dir,
                    format!(
                        "these results come from a different scenario or different input \
                         files:{why}\nresume with `springnet run --resume {}` alone (it reads \
                         {RESOLVED_FILE}), or run without --resume into another folder",
                        out_dir.display()
                    ),
                )
                .into());
            }
            Ok(scenario)
        }
        // With the flags, the run is resumed from them, as before the resolved scenario.
        None if overrides.nodes.is_some() => Scenario::resolve(None, overrides),
        // Flags alone would be asked for a folder that has nothing to resume.
        None => {
            let message = if let Some(message) = no_run_here(out_dir) {
                format!("nothing to resume: the folder {message}")
            } else if let Some(why) = nothing_to_resume(out_dir) {
                format!(
                    "nothing to resume: `{}` {why}; give the --out folder of the run to continue",
                    out_dir.display()
                )
            } else {
                // A summary, but no resolved scenario: not springnet's, or an older
                // springnet's (or the file was removed), whose run only its scenario or
                // flags repeat.
                match Summary::read(out_dir) {
                    Err(e) => format!(
                        "nothing to resume: `{}` holds no springnet run: its {SUMMARY_FILE} \
                         is not springnet's ({}); give the --out folder of the run to continue",
                        out_dir.display(),
                        quote(&e.to_string())
                    ),
                    Ok(_) => format!(
                        "`{}` has no {RESOLVED_FILE} (an older springnet wrote none, or it \
                         was removed), so the run's settings are not on disk: give its scenario \
                         file, `springnet run SCENARIO --resume {0}`, or the flags it was run \
                         with",
                        out_dir.display()
                    ),
                }
            };
            Err(InputError::file(out_dir, message).into())
        }
    }
}

/// Why `out_dir` holds nothing `--resume` could continue, if so: it does not exist, is
/// not a folder, or has no `summary.json`. (A folder of an older springnet has a summary
/// but no resolved scenario: its run is resumed from the flags.)
fn nothing_to_resume(out_dir: &Path) -> Option<String> {
    match std::fs::metadata(out_dir) {
        Err(_) => Some("does not exist".into()),
        Ok(m) if !m.is_dir() => Some("is not a folder".into()),
        Ok(_) if std::fs::symlink_metadata(out_dir.join(SUMMARY_FILE)).is_err() => {
            Some(format!("holds no springnet run (it has no {SUMMARY_FILE})"))
        }
        Ok(_) => None,
    }
}

/// The drawing keys: they do not shape the results, so the fingerprint leaves them out.
const DRAWING_KEYS: [&str; 6] = [
    "output.plots",
    "output.snapshots",
    "output.plot_nodes",
    "output.animation",
    "output.animation_fps",
    "output.animation_seconds",
];

/// The keys of `table` and its tables, dotted (`time.dt`), with their values.
fn flatten(prefix: &str, table: &toml::Table, into: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let key = format!("{prefix}{key}");
        match value {
            toml::Value::Table(inner) => flatten(&format!("{key}."), inner, into),
            value => into.push((key, value.clone())),
        }
    }
}

/// The settings of `scenario` that shape the results, dotted, input paths absolute.
fn result_settings(scenario: &Scenario) -> Vec<(String, toml::Value)> {
    let mut settings = Vec::new();
    if let Ok(table) = toml::Table::try_from(scenario.with_absolute_paths()) {
        flatten("", &table, &mut settings);
    }
    settings.retain(|(key, _)| !DRAWING_KEYS.contains(&key.as_str()));
    // A default given explicitly is no setting of its own: compare it as absent.
    settings.retain(|(key, value)| match key.as_str() {
        "gravity" => value.as_array().is_none_or(|g| {
            let g: Option<Vec<f64>> = g.iter().map(toml::Value::as_float).collect();
            g.is_none_or(|g| !is_default_gravity(&g))
        }),
        "mass" => value.as_float() != Some(super::scenario::DEFAULT_MASS),
        _ => true,
    });
    settings
}

/// Whether two input files hold the same bytes (false if either cannot be read).
/// Whether the file named by `path` (a setting's value) cannot be read.
fn gone(path: &toml::Value) -> bool {
    path.as_str()
        .is_some_and(|path| std::fs::metadata(path).is_err())
}

fn same_contents(a: &toml::Value, b: &toml::Value) -> bool {
    match (a.as_str(), b.as_str()) {
        (Some(a), Some(b)) => match (std::fs::read(a), std::fs::read(b)) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        },
        _ => false,
    }
}

/// Each setting of `new` that differs from the run's (`old`, from its resolved file),
/// said with where it came from: "`--dt 0.05`, but the run in out used 0.1", or
/// "`time.dt = 0.05` in scenario.toml, but …". Input files at other paths with the same
/// contents are no difference.
pub fn differences(new: &Scenario, old: &Scenario, out_dir: &Path) -> Vec<String> {
    let (now, then) = (result_settings(new), result_settings(old));
    let file_keys = new.origin.as_deref().and_then(|path| {
        let text = std::fs::read_to_string(path).ok()?;
        let mut keys = Vec::new();
        flatten("", &text.parse::<toml::Table>().ok()?, &mut keys);
        Some((path.display().to_string(), keys))
    });
    let value_of = |settings: &[(String, toml::Value)], key: &str| {
        settings
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.clone())
    };
    let mut keys: Vec<&str> = now.iter().map(|(k, _)| k.as_str()).collect();
    keys.extend(
        then.iter()
            .map(|(k, _)| k.as_str())
            .filter(|k| value_of(&now, k).is_none()),
    );
    let mut lines: Vec<String> = Vec::new();
    for key in keys {
        let (value, was) = (value_of(&now, key), value_of(&then, key));
        if value == was {
            continue;
        }
        // The same file by another name is no difference; nor is a file given where the
        // run's has moved away (unreadable): the fingerprint then tells whether it is
        // the same (hostile trial 27c).
        if ["nodes", "springs", "masses", "velocities"].contains(&key)
            && value
                .as_ref()
                .zip(was.as_ref())
                .is_some_and(|(a, b)| same_contents(a, b) || gone(b))
        {
            continue;
        }
        let given = match (new.flag_of(key), &value) {
            (Some(flag), _) => format!("`{flag}`"),
            (None, None) => format!("no `{key}`"),
            (None, Some(value)) => {
                let in_file = file_keys
                    .as_ref()
                    .filter(|(_, keys)| keys.iter().any(|(k, _)| k == key));
                match in_file {
                    Some((file, _)) => format!("`{key} = {}` in {file}", quote(&value.to_string())),
                    None => format!("`{key} = {}` (the default)", quote(&value.to_string())),
                }
            }
        };
        let used = was
            .as_ref()
            .map_or_else(|| "the default".to_string(), |v| quote(&flag_text(v)));
        let line = format!("{given}, but the run in {} used {used}", out_dir.display());
        if !lines.contains(&line) {
            lines.push(line);
        }
    }
    lines
}

/// Why a folder's fingerprint is not `scenario`'s: each setting that differs, else which
/// input file changed since the run; `None` where the folder has no resolved scenario.
fn why_different(out_dir: &Path, scenario: &Scenario, summary: &Summary) -> Option<Difference> {
    let old = read_resolved(out_dir).ok()??;
    let mut lines = differences(scenario, &old, out_dir);
    // The nodes and springs files as they are now, with the run's fixed nodes (the network
    // fingerprint holds them too: a different `fixed` is a setting, not a changed file;
    // hostile trial 27c).
    let mut probe = scenario.clone();
    probe.fixed.clone_from(&old.fixed);
    let network_same = network_fingerprint(&probe).is_ok_and(|now| now == summary.network_hash);
    if !lines.is_empty() {
        // Whether `--resume OUT` alone, the run's own settings with the files as they
        // are now, would be taken: if not, the advice is to run afresh (hostile trials
        // 27b, 27c: a changed masses or velocities file too).
        let alone = fingerprint(&old).is_ok_and(|h| h == summary.scenario_hash);
        if !alone {
            lines.push(match network_same {
                false => format!(
                    "and the nodes or springs file has changed since (`{}`, `{}`)",
                    scenario.nodes.display(),
                    scenario.springs.display()
                ),
                true => format!(
                    "and another of its input files (masses, velocities, a load or motion \
                     table) has changed since, or {RESOLVED_FILE} was edited"
                ),
            });
        }
        return Some(Difference {
            why: lines.iter().map(|line| format!("\n  {line}")).collect(),
            settings: alone,
            asked: true,
        });
    }
    let others = scenario.velocities.is_some() || scenario.has_table_files();
    let why = match (network_same, &scenario.masses) {
        (false, _) => format!(
            "\n  the settings are the run's, but the nodes or springs file has changed since \
             (`{}`, `{}`)",
            scenario.nodes.display(),
            scenario.springs.display()
        ),
        // A velocities file was put down to an edited resolved scenario (hostile trial
        // 27c).
        (true, _) if others => format!(
            "\n  the settings and the nodes and springs files are the run's, but another of \
             its input files (masses, velocities, a load or motion table) has changed since, \
             or {RESOLVED_FILE} was edited"
        ),
        (true, Some(masses)) => format!(
            "\n  the settings are the run's, but the masses file has changed since (`{}`)",
            masses.display()
        ),
        // Hostile trial 27: an edited resolved scenario was put down to "another
        // springnet version" alone.
        (true, None) => format!(
            "\n  the settings are those of {RESOLVED_FILE} and the input files are the \
             run's, but the run's fingerprint differs: {RESOLVED_FILE} was edited since, or \
             the run was made by another springnet version"
        ),
    };
    Some(Difference {
        why,
        settings: false,
        asked: false,
    })
}

/// Why a folder's run is not of the scenario given ([`why_different`]).
struct Difference {
    /// One line per difference, each after a newline.
    why: String,
    /// The settings differ (flags or a scenario given beside `--resume`), and `--resume
    /// OUT` alone would continue the run; else an input file changed, or the folder's
    /// resolved scenario is not the run's.
    settings: bool,
    /// Settings that differ were named (beside a changed file, where not `settings`).
    asked: bool,
}

/// The result files springnet writes into an output folder.
pub const RESULT_FILES: [&str; 9] = [
    RESOLVED_FILE,
    PVD_FILE,
    TRAJECTORY_FILE,
    VELOCITY_FILE,
    TRAJECTORY_NPY,
    VELOCITY_NPY,
    ENERGY_FILE,
    super::broken::BROKEN_FILE,
    SUMMARY_FILE,
];

/// What a run asks of its output folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FolderUse {
    /// A new run: the folder must be empty or hold this scenario's results.
    Write {
        /// Overwrite anything else (removing only springnet's result files).
        force: bool,
    },
    /// Continue the run of this scenario in the folder.
    Resume,
}

/// Refuses an output folder this run must not write into: one that holds anything but
/// the results of this very scenario (its fingerprint `hash`), unless forced; or, to
/// resume, one that holds no run of it. With `force`, the old results are removed
/// ([`clear_results`]).
///
/// Returns whether a resume is to start from `t = 0` instead: the folder holds the start
/// of this scenario's run, stopped before its first `summary.json`, whose files were
/// removed here.
pub fn guard(
    out_dir: &Path,
    scenario: &Scenario,
    hash: &str,
    use_: FolderUse,
) -> Result<bool, RunDirError> {
    let method = scenario.method();
    let refuse = |message: String| {
        Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message,
        })
    };
    refuse_links(out_dir)?;
    adopt_legacy(out_dir)?;
    let empty = match std::fs::read_dir(out_dir) {
        Ok(mut entries) => entries.next().is_none(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
        Err(source) => {
            return Err(RunDirError::Io {
                path: out_dir.to_path_buf(),
                source,
            })
        }
    };
    let summary = Summary::read(out_dir).ok();
    let recorded = summary
        .as_ref()
        .map(|summary| summary.scenario_hash.clone());
    let same = recorded.as_deref() == Some(hash);
    let why = || {
        summary
            .as_ref()
            .and_then(|summary| why_different(out_dir, scenario, summary))
    };
    let force = match use_ {
        FolderUse::Resume => {
            if method == crate::Method::Static {
                return refuse(
                    "a static solve has nothing to resume: run it without --resume".into(),
                );
            }
            return match recorded {
                None if empty => {
                    refuse("there is nothing to resume here: run without --resume".into())
                }
                // Hostile trial 27: a `kill -9` in the set-up left a folder that only
                // `--force` with the scenario (which a flags-only run has not) would take.
                None if unsaved_start(out_dir, hash) => {
                    refuse_foreign(out_dir)?;
                    clear_results(out_dir)?;
                    Ok(true)
                }
                // Such a start, of other settings: named, as a folder with a summary
                // names them (hostile trial 27b).
                None if start_recorded(out_dir) => {
                    let lines = read_resolved(out_dir)
                        .ok()
                        .flatten()
                        .map(|old| differences(scenario, &old, out_dir))
                        .unwrap_or_default();
                    let why: String = lines.iter().map(|line| format!("\n  {line}")).collect();
                    refuse(format!(
                        "holds the start of another run, stopped before it saved any step (no \
                         {SUMMARY_FILE}){}\n`springnet run --resume {}` alone runs that run's \
                         own scenario ({RESOLVED_FILE}) again from t = 0; to run this one \
                         there instead, run it without --resume, with --force",
                        match why.is_empty() {
                            true => String::new(),
                            false => format!(":{why}"),
                        },
                        out_dir.display()
                    ))
                }
                None => refuse(no_run_here(out_dir).unwrap_or_else(|| {
                    format!(
                        "no readable {SUMMARY_FILE} with a scenario fingerprint: these are not \
                         results springnet can resume"
                    )
                })),
                Some(recorded) if !same => match why() {
                    Some(Difference {
                        why,
                        settings,
                        asked,
                    }) => {
                        let advice = match (settings, asked) {
                            (true, _) => format!(
                                "resume with `springnet run --resume {}` alone (it reads \
                                 {RESOLVED_FILE}), or run without --resume into another \
                                 folder",
                                out_dir.display()
                            ),
                            // Other settings and a changed file: the user's settings,
                            // afresh (hostile trial 27c: the advice below ran the run's
                            // old ones).
                            (false, true) => format!(
                                "a run continues only from what made it: to run these \
                                 settings, give the same command without --resume, with --out \
                                 {} --force (it removes the run's files first), or into \
                                 another folder",
                                out_dir.display()
                            ),
                            // A changed file alone: `--resume OUT` alone was what the
                            // first advice said to type, and was refused (hostile trial
                            // 27, newcomer trial 27).
                            (false, false) => format!(
                                "a run continues only from what made it: put the files back \
                                 as they were, or run afresh with `springnet run {} --out {} \
                                 --force` (or into another folder)",
                                out_dir.join(RESOLVED_FILE).display(),
                                out_dir.display()
                            ),
                        };
                        refuse(format!(
                            "these results come from a different scenario or different input \
                             files:{why}\n{advice}"
                        ))
                    }
                    None => refuse(format!(
                        "these results come from a different scenario or different input \
                         files (fingerprint {recorded}, this one is {hash}): resume with the \
                         scenario that made them, or run without --resume into another folder"
                    )),
                },
                // A run that failed (diverged, or a step that would not converge) would
                // fail the same way again from its last frame.
                Some(_)
                    if summary
                        .as_ref()
                        .is_some_and(|s| s.status == crate::RunStatus::Failed) =>
                {
                    refuse(format!(
                        "the run here failed ({}), and a resumed run would repeat the step \
                         that failed: change what the error names and run afresh with \
                         --force (springnet plot {} draws what it computed)",
                        // springnet's own message, whole (its likely cause included),
                        // within a bound for an edited file.
                        summary
                            .as_ref()
                            .and_then(|s| s.error.as_deref())
                            .map_or_else(
                                || "no error recorded".to_string(),
                                |e| e.chars().take(2000).collect::<String>()
                            ),
                        out_dir.display()
                    ))
                }
                Some(_) => Ok(false),
            };
        }
        FolderUse::Write { force } => force,
    };
    if empty {
        return Ok(false);
    }
    refuse_foreign(out_dir)?;
    // The start of this very run, stopped before its first summary, is overwritten as a
    // rerun's results are (hostile trial 27b: it was "files that are not this scenario's
    // results").
    // So is what a stopped cleanup left of this very run (hostile trial 27c: its own
    // advice, "run the same command again", was refused).
    if same || (recorded.is_none() && left_of_this_run(out_dir, hash)) {
        return clear_for_rerun(out_dir).map(|()| false);
    }
    if !force {
        let what = match (&recorded, why()) {
            (Some(_), Some(Difference { why, .. })) => {
                format!("the results of a different scenario or different input files:{why}\n")
            }
            (Some(_), None) => {
                "the results of a different scenario or different input files; ".into()
            }
            (None, _) if stopped_cleanup(out_dir) => {
                "what is left of another run whose removal was stopped (its summary.json went \
                 first); "
                    .into()
            }
            (None, _) => "files that are not this scenario's results; ".into(),
        };
        return refuse(format!(
            "the folder holds {what}pass --force to overwrite them, --resume to continue \
             a run of this scenario, or choose another --out"
        ));
    }
    clear_results(out_dir).map(|()| false)
}

/// Whether `out_dir` holds the start of a run of the scenario whose fingerprint is
/// `hash`, stopped before its first `summary.json` (a `kill -9` in the set-up of a large
/// network, seconds long, leaves a folder so): no summary, and the resolved scenario that
/// springnet wrote (named in the folder's record) has that fingerprint. No step of it
/// was saved, so a resume starts it again.
///
/// A folder whose old results were being removed when a signal came (`--force`, a rerun)
/// still has the old run's resolved scenario, removed last, and no summary, removed
/// first; but its record still names the summary (it is written again only once every
/// file is gone), so it is not taken for a start: it is no run to resume.
fn unsaved_start(out_dir: &Path, hash: &str) -> bool {
    start_recorded(out_dir) && resolved_is(out_dir, hash)
}

/// Whether `out_dir` holds what springnet left of the run of the scenario whose
/// fingerprint is `hash` with no `summary.json`: its start ([`unsaved_start`]), or what a
/// stopped cleanup of its results left (the summary removed first, the resolved scenario
/// last).
fn left_of_this_run(out_dir: &Path, hash: &str) -> bool {
    matches!(unsummarised(out_dir), Some(Record { resolved: true, .. }))
        && resolved_is(out_dir, hash)
}

/// Whether `out_dir` holds what a stopped cleanup left: its record names `summary.json`
/// (rewritten only once every file is gone), and there is none.
fn stopped_cleanup(out_dir: &Path) -> bool {
    matches!(unsummarised(out_dir), Some(Record { summary: true, .. }))
}

/// Whether `out_dir` holds the start of a run stopped before its first `summary.json`,
/// of any scenario ([`unsaved_start`] without the fingerprint).
fn start_recorded(out_dir: &Path) -> bool {
    matches!(
        unsummarised(out_dir),
        Some(Record {
            resolved: true,
            summary: false
        })
    )
}

/// What the record of a folder with no `summary.json` names.
struct Record {
    /// The resolved scenario.
    resolved: bool,
    /// The summary (gone: a stopped cleanup).
    summary: bool,
}

/// The record of `out_dir` where it has no `summary.json`; `None` where it has one, or
/// no readable record.
fn unsummarised(out_dir: &Path) -> Option<Record> {
    if std::fs::symlink_metadata(out_dir.join(SUMMARY_FILE)).is_ok() {
        return None;
    }
    let manifest = folder::Manifest::read(out_dir).ok()?;
    Some(Record {
        resolved: manifest.holds(RESOLVED_FILE),
        summary: manifest.holds(SUMMARY_FILE),
    })
}

/// Whether the folder's resolved scenario has the fingerprint `hash` (its input files as
/// they are now).
fn resolved_is(out_dir: &Path, hash: &str) -> bool {
    matches!(
        read_resolved(out_dir),
        Ok(Some(resolved)) if fingerprint(&resolved).is_ok_and(|h| h == hash)
    )
}

/// Refuses a folder in which a file at a name springnet writes (`trajectory.csv`,
/// `summary.json`, …) is not in the folder's record: `--force` and reruns overwrite or
/// remove only what springnet wrote, so the user's file must be moved away first. A
/// folder of springnet 0.2 or older has had its files adopted by name ([`adopt_legacy`]).
fn refuse_foreign(out_dir: &Path) -> Result<(), RunDirError> {
    let manifest = folder::Manifest::read(out_dir).map_err(|source| RunDirError::Io {
        path: out_dir.join(folder::MANIFEST_FILE),
        source,
    })?;
    let temporaries = TEMPORARIES.map(|name| format!(".{name}.tmp"));
    let mut names: Vec<&str> = RESULT_FILES.to_vec();
    names.extend(SIDE_FILES);
    names.extend(temporaries.iter().map(String::as_str));
    let foreign: Vec<&str> = names
        .into_iter()
        .filter(|name| std::fs::symlink_metadata(out_dir.join(name)).is_ok())
        .filter(|name| !manifest.holds(name))
        .collect();
    if foreign.is_empty() {
        return Ok(());
    }
    let files = foreign
        .iter()
        .map(|name| format!("`{}`", out_dir.join(name).display()))
        .collect::<Vec<_>>()
        .join(", ");
    Err(RunDirError::Refused {
        path: out_dir.to_path_buf(),
        message: format!(
            "{files} {} not written by springnet (the folder's {} does not name {}), and \
             springnet overwrites or removes only its own files, even with --force: move {} \
             away, or choose another --out",
            if foreign.len() == 1 { "was" } else { "were" },
            folder::MANIFEST_FILE,
            if foreign.len() == 1 { "it" } else { "them" },
            if foreign.len() == 1 { "it" } else { "them" },
        ),
    })
}

/// `--force`: removes every file springnet recorded in `out_dir`'s manifest (results,
/// VTK frames, drawings, and whatever a later writer adds), and each folder that leaves
/// empty; nothing else: no folder is removed with what it holds, no link is followed.
pub fn clear_results(out_dir: &Path) -> Result<(), RunDirError> {
    remove_recorded(out_dir, a_run_writes, "run the same command again")
}

/// Whether `name` (relative to an output folder, `/`-separated) is a file a run writes:
/// a result file or its temporary, a VTK frame, a picture (or its staged name) in
/// `plots/`, the animation. Only these are removed by a rerun or `--force`, whatever
/// else a record names (a record springnet did not write, or a user's edit of one).
fn a_run_writes(name: &str) -> bool {
    let inside = |folder: &str| name.strip_prefix(folder)?.strip_prefix('/');
    if let Some(file) = inside(VTK_DIR) {
        return super::vtk::frame_step(file).is_some();
    }
    if let Some(file) = inside(crate::plot::PLOTS_DIR) {
        return !file.contains('/')
            && (crate::plot::is_plot_file(file) || crate::plot::is_staged_plot_file(file));
    }
    let staged_animation = crate::plot::staged(Path::new(crate::plot::ANIMATION_FILE));
    RESULT_FILES.contains(&name)
        || SIDE_FILES.contains(&name)
        || Path::new(name) == staged_animation
        || name
            .strip_prefix('.')
            .and_then(|n| n.strip_suffix(".tmp"))
            .is_some_and(|n| TEMPORARIES.contains(&n))
}

/// A rerun of the scenario in `out_dir`: removes what the last run recorded but its
/// drawings (`plots/`, the animation), which the new drawing swaps out only once its
/// own pictures are made.
fn clear_for_rerun(out_dir: &Path) -> Result<(), RunDirError> {
    let keep = |name: &str| name.starts_with("plots/") || name == crate::plot::ANIMATION_FILE;
    // Once its summary is gone the folder no longer shows this scenario's run.
    let again = "run the same command again with --force";
    remove_recorded(out_dir, |name| a_run_writes(name) && !keep(name), again)
}

/// Removes the recorded files of `out_dir` that `remove` names: `summary.json` (and its
/// temporary) first, so that at every moment the folder holds either the old run, whole,
/// or no run at all (no summary: `plot` and `--resume` refuse it, and say why); the
/// resolved scenario last. A stop meanwhile (orderly, or by the watchdog) says how far
/// it got and what to do.
fn remove_recorded(
    out_dir: &Path,
    remove: impl Fn(&str) -> bool,
    again: &'static str,
) -> Result<(), RunDirError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    refuse_links(out_dir)?;
    adopt_legacy(out_dir)?;
    let io = |source| RunDirError::Io {
        path: out_dir.to_path_buf(),
        source,
    };
    let summary_temporary = format!(".{SUMMARY_FILE}.tmp");
    let rank = |name: &str| match name {
        SUMMARY_FILE => 0,
        name if name == summary_temporary => 1,
        RESOLVED_FILE => 3,
        _ => 2,
    };
    let total = folder::recorded_to_remove(out_dir, &remove, rank)
        .map_err(io)?
        .len();
    if total == 0 {
        return Ok(());
    }
    let removed = std::sync::Arc::new(AtomicUsize::new(0));
    // The last resort first: the phase's line may bring a signal at once.
    let _stuck = {
        let (removed, out_dir) = (removed.clone(), out_dir.to_path_buf());
        crate::interrupt::on_stuck(move || {
            clearing_stopped(&out_dir, removed.load(Ordering::Relaxed), total, again)
        })
    };
    let _phase = crate::interrupt::enter_for_now(crate::interrupt::Phase::Clearing);
    folder::remove_recorded(out_dir, remove, rank, &removed).map_err(|source| {
        match source.kind() == std::io::ErrorKind::Interrupted && crate::interrupt::requested() {
            true => RunDirError::Refused {
                path: out_dir.to_path_buf(),
                message: clearing_stopped(out_dir, removed.load(Ordering::Relaxed), total, again),
            },
            false => io(source),
        }
    })
}

/// What a stop while removing the old results of `out_dir` left: `removed` of `total`
/// recorded files gone (the summary first), and what to do (`again`).
fn clearing_stopped(out_dir: &Path, removed: usize, total: usize, again: &str) -> String {
    match removed {
        0 => format!(
            "interrupted (SIGINT or SIGTERM) before any of the old results was removed: the \
             run in `{}` is as it was",
            out_dir.display()
        ),
        n => format!(
            "interrupted (SIGINT or SIGTERM) while removing the old results: {n} of {total} \
             recorded files are gone ({SUMMARY_FILE} first), so `{}` now holds no complete \
             run (`springnet plot` and `--resume` refuse it); the files left are springnet's \
             and still recorded: {again} to remove them and run afresh",
            out_dir.display()
        ),
    }
}

/// Why `out_dir` holds no run to draw or resume, where it has springnet's record but no
/// `summary.json`: what leaves a folder so, and what to do. `None` where it has a
/// summary, or no record.
fn no_run_here(out_dir: &Path) -> Option<String> {
    let summary = out_dir.join(SUMMARY_FILE);
    if !folder::has_manifest(out_dir) || std::fs::symlink_metadata(summary).is_ok() {
        return None;
    }
    if std::fs::symlink_metadata(out_dir.join("compare.csv")).is_ok() {
        let mut runs: Vec<String> = std::fs::read_dir(out_dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|entry| entry.path().join(SUMMARY_FILE).is_file())
            .map(|entry| entry.file_name().to_string_lossy().into_owned())
            .collect();
        runs.sort();
        let example = runs.first().map_or("RUN", String::as_str);
        let mut listed: Vec<String> = runs.iter().take(5).map(|run| quote(run)).collect();
        if runs.len() > 5 {
            listed.push(format!("and {} more", runs.len() - 5));
        }
        return Some(format!(
            "is a `springnet compare` folder, not a run: compare draws its overlays \
             (compare_*.png) as it runs, so run the same `springnet compare … --out {0} \
             --force` again to redraw them, or draw one of its runs with `springnet plot \
             {0}/{example}` (its runs: {1})",
            out_dir.display(),
            listed.join(", "),
        ));
    }
    let again = match start_recorded(out_dir) {
        // The start of a run, its settings there: `--resume` alone starts it again. (Not
        // after a stopped cleanup, whose resolved scenario is the old run's, removed last:
        // hostile trial 27b.)
        true => format!(
            "; `springnet run --resume {0}` alone runs its scenario ({RESOLVED_FILE}) again \
             from t = 0, or run another one there with `springnet run SCENARIO --out {0} \
             --force` (it removes only springnet's recorded files)",
            out_dir.display()
        ),
        false => format!(
            "; run the scenario afresh there with `springnet run SCENARIO --out {} --force` \
             (it removes only springnet's recorded files)",
            out_dir.display()
        ),
    };
    Some(format!(
        "holds no complete run: it has no {SUMMARY_FILE} (a `springnet run` stopped while \
             it removed the old results, or killed before it began, leaves a folder so){again}"
    ))
}

/// A folder of springnet 0.2 or older has a `summary.json` but no manifest: records the
/// files there that carry the names that version wrote (its result files, temporaries,
/// `vtk/frame_*.vtp`, the plot names in `plots/`, the animation), so that they, and
/// only they, are overwritten or removed from then on. A user's file that happens to
/// carry such a name in such a folder cannot be told apart; in a folder made since, it
/// is never touched. Nothing is recorded where this process holds no lock on `out_dir`.
pub fn adopt_legacy(out_dir: &Path) -> Result<(), RunDirError> {
    if folder::has_manifest(out_dir) || Summary::read(out_dir).is_err() {
        return Ok(());
    }
    let record =
        |path: PathBuf| folder::record(&path).map_err(|source| RunDirError::Io { path, source });
    let mut names: Vec<String> = RESULT_FILES.iter().map(|n| n.to_string()).collect();
    names.extend(TEMPORARIES.iter().map(|n| format!(".{n}.tmp")));
    names.push(crate::plot::ANIMATION_FILE.to_string());
    for name in names {
        let path = out_dir.join(name);
        if std::fs::symlink_metadata(&path).is_ok() {
            record(path)?;
        }
    }
    let named = |folder: &str, ours: fn(&str) -> bool| -> Vec<PathBuf> {
        std::fs::read_dir(out_dir.join(folder))
            .map(|entries| {
                entries
                    .flatten()
                    .filter(|e| ours(&e.file_name().to_string_lossy()))
                    .map(|e| e.path())
                    .collect()
            })
            .unwrap_or_default()
    };
    let frames = named(VTK_DIR, |name| super::vtk::frame_step(name).is_some());
    let plots = named(crate::plot::PLOTS_DIR, crate::plot::is_plot_file);
    frames.into_iter().chain(plots).try_for_each(record)
}

/// The result files whose temporaries (`.NAME.tmp`) are renamed into place.
const TEMPORARIES: [&str; 3] = [SUMMARY_FILE, PVD_FILE, RESOLVED_FILE];

/// The files a run writes beside [`RESULT_FILES`] where it needs them: the animation, and
/// the contact, reaction and work tables.
const SIDE_FILES: [&str; 4] = [
    crate::plot::ANIMATION_FILE,
    super::output::CONTACTS_FILE,
    super::output::REACTIONS_FILE,
    super::output::WORK_FILE,
];

/// Refuses an output folder in which a file or folder springnet writes (a result file,
/// its record, `vtk/`, `plots/`, the animation, or anything inside `vtk/` or `plots/`)
/// is a symbolic link, a FIFO, a socket or a device (looked at with `lstat`, before
/// anything is opened): springnet never writes, reads or deletes through a link, and
/// opening a FIFO would block.
pub fn refuse_links(out_dir: &Path) -> Result<(), RunDirError> {
    // The folder itself first: every write below would go through it.
    if std::fs::symlink_metadata(out_dir).is_ok_and(|m| m.file_type().is_symlink()) {
        return Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message: format!(
                "`{}` is a symbolic link: springnet never writes, reads or deletes through a \
                 link as its output folder; give the folder it points to, or choose another --out",
                out_dir.display()
            ),
        });
    }
    let mut names: Vec<&str> = RESULT_FILES.to_vec();
    names.extend(SIDE_FILES);
    names.extend([folder::MANIFEST_FILE, folder::MANIFEST_TEMPORARY]);
    let temporaries = TEMPORARIES.map(|name| format!(".{name}.tmp"));
    names.extend(temporaries.iter().map(String::as_str));
    let message = |path: PathBuf, what: &str| match what {
        "a symbolic link" => format!(
            "`{}` is a symbolic link: springnet never writes, reads or deletes through \
             a link in its output folder; remove the link, or choose another --out",
            path.display()
        ),
        what => folder::special_message(&path, what),
    };
    let folders = [VTK_DIR, crate::plot::PLOTS_DIR];
    if let Some((path, what)) = folder::find_special(out_dir, &names, &folders) {
        return Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message: message(path, what),
        });
    }
    // A folder where springnet writes a file, or a file where it makes a folder.
    let is_dir = |name: &str| std::fs::symlink_metadata(out_dir.join(name)).map(|m| m.is_dir());
    if let Some(name) = names.iter().find(|name| matches!(is_dir(name), Ok(true))) {
        return Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message: folder::folder_message(&out_dir.join(name)),
        });
    }
    if let Some(name) = folders
        .iter()
        .find(|name| matches!(is_dir(name), Ok(false)))
    {
        return Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message: format!(
                "`{}` is a file, but springnet makes a folder of that name there: move the \
                 file away, or choose another --out",
                out_dir.join(name).display()
            ),
        });
    }
    Ok(())
}

/// The scenario and network of the run in `out_dir`: `given`, else its resolved scenario
/// ([`RESOLVED_FILE`]), else (a folder of springnet before 0.2) the scenario its summary
/// names; refused if that scenario's network (nodes, springs, fixed nodes) is not
/// the one that made the run, so a picture never shows another network.
pub fn scenario_of_run(
    out_dir: &Path,
    given: Option<&Path>,
) -> Result<(Scenario, Network), RunDirError> {
    refuse_links(out_dir)?;
    adopt_legacy(out_dir)?;
    if let Some(message) = no_run_here(out_dir) {
        return Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message,
        });
    }
    // "cannot read `DIR/summary.json`: No such file or directory" did not say that DIR is
    // not a run's folder (newcomer trial 5).
    if let Some(why) = nothing_to_resume(out_dir) {
        return Err(RunDirError::Refused {
            path: out_dir.to_path_buf(),
            message: format!(
                "{why}: give the output folder of a run (the `--out` of `springnet run`)"
            ),
        });
    }
    let summary = Summary::read(out_dir)?;
    let resolved = out_dir.join(RESOLVED_FILE);
    let path = match given {
        Some(path) => path.to_path_buf(),
        None if resolved.is_file() => resolved,
        None => summary
            .scenario
            .clone()
            .ok_or_else(|| RunDirError::NoScenario {
                out_dir: out_dir.to_path_buf(),
            })?,
    };
    let scenario = Scenario::from_file(&path).map_err(|source| RunDirError::Scenario {
        out_dir: out_dir.to_path_buf(),
        path: path.clone(),
        source: Box::new(source),
    })?;
    let now = network_fingerprint(&scenario)?;
    let then = summary.network_hash;
    if !then.is_empty() && then != now {
        return Err(RunDirError::OtherNetwork {
            path,
            out_dir: out_dir.to_path_buf(),
            now,
            then,
        });
    }
    let network = super::load(&scenario)?.network;
    Ok((scenario, network))
}
