//! Input and output: the text readers, the scenario file and the result writers.

pub mod broken;
pub mod folder;
pub mod loads;
pub mod lock;
pub mod obstacles;
pub mod output;
pub mod results;
pub mod resume;
pub mod run_dir;
pub mod scenario;
pub mod text;
pub mod vtk;

use crate::network::{default_gravity, Network, NetworkError};
use crate::physics::schedule::SpringSchedule;
pub use crate::warnings::Warning;
use scenario::{MassSpec, Scenario};
use std::fmt;
use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Where a problem is: a file with an optional line and column, or a scenario setting.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// A file, a 1-based line and a 1-based column.
    File {
        /// The file.
        path: PathBuf,
        /// The line.
        line: Option<usize>,
        /// The column.
        column: Option<usize>,
    },
    /// A scenario setting (TOML key or command-line flag).
    Setting {
        /// The scenario file, or `None` for the command line.
        scenario: Option<PathBuf>,
        /// The key, e.g. `time.dt`.
        key: String,
        /// The 1-based line of the scenario file where the key is written, where known.
        line: Option<usize>,
    },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File { path, line, column } => {
                write!(f, "{}", path.display())?;
                if let Some(line) = line {
                    write!(f, ":{line}")?;
                    if let Some(column) = column {
                        write!(f, ":{column}")?;
                    }
                }
                Ok(())
            }
            Location::Setting {
                scenario: Some(path),
                key,
                line: Some(line),
            } => write!(f, "{}:{line}: `{key}`", path.display()),
            Location::Setting {
                scenario: Some(path),
                key,
                line: None,
            } => write!(f, "{}: `{key}`", path.display()),
            Location::Setting {
                scenario: None,
                key,
                ..
            } => write!(f, "command line: `{key}`"),
        }
    }
}

/// Bad or unreadable input: where, and what is wrong.
#[derive(Debug, Error)]
pub enum InputError {
    /// A file could not be opened or read.
    #[error("cannot read `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The content is wrong at `location`.
    #[error("{location}: {message}")]
    Invalid {
        /// Where.
        location: Location,
        /// What is wrong and what would be right.
        message: String,
    },
}

impl InputError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
    pub(crate) fn at(path: &Path, line: usize, column: Option<usize>, message: String) -> Self {
        Self::Invalid {
            location: Location::File {
                path: path.to_path_buf(),
                line: Some(line),
                column,
            },
            message,
        }
    }
    pub(crate) fn file(path: &Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            location: Location::File {
                path: path.to_path_buf(),
                line: None,
                column: None,
            },
            message: message.into(),
        }
    }
    pub(crate) fn setting(scenario: Option<&Path>, key: &str, message: impl Into<String>) -> Self {
        Self::Invalid {
            location: Location::Setting {
                scenario: scenario.map(Path::to_path_buf),
                key: key.to_string(),
                line: None,
            },
            message: message.into(),
        }
    }

    /// Where the problem is, if it is in the content.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::Invalid { location, .. } => Some(location),
            Self::Io { .. } => None,
        }
    }
}

fn open(path: &Path) -> Result<BufReader<File>, InputError> {
    open_input(path).map(BufReader::new)
}

/// [`open`] for the file that scenario key `key` names: an unreadable file's error names
/// the key too.
fn open_named(scenario: &Scenario, key: &str, path: &Path) -> Result<BufReader<File>, InputError> {
    open(path).map_err(|error| named_unreadable(scenario, key, error))
}

/// `error`, where it is a file that cannot be read, as an error of the scenario key (or
/// flag) `key` that names the file.
pub(crate) fn named_unreadable(scenario: &Scenario, key: &str, error: InputError) -> InputError {
    match error {
        InputError::Io { path, source } => {
            scenario.setting_error(key, format!("cannot read `{}`: {source}", path.display()))
        }
        other => other,
    }
}

/// Opens the input file `path` for reading; refused unless it is a regular file (a
/// link to one is fine). A FIFO, a device, a socket or a folder would block forever,
/// never end, or not be text: the error says which it is. The file is opened without
/// blocking (`O_NONBLOCK`, which regular files ignore), so a FIFO is refused at once.
pub fn open_input(path: &Path) -> Result<File, InputError> {
    // A socket cannot be opened at all: look first (the check after opening closes the
    // race with a FIFO put there meanwhile).
    if let Ok(meta) = std::fs::metadata(path) {
        refuse_special(path, &meta.file_type())?;
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options
        .open(path)
        .map_err(|source| InputError::io(path, source))?;
    let kind = file
        .metadata()
        .map_err(|source| InputError::io(path, source))?
        .file_type();
    refuse_special(path, &kind)?;
    Ok(file)
}

/// `Err` unless `kind` is a regular file's, naming what `path` is.
fn refuse_special(path: &Path, kind: &std::fs::FileType) -> Result<(), InputError> {
    if kind.is_file() {
        return Ok(());
    }
    if kind.is_dir() {
        // `springnet info out/` meant the run's folder (newcomer trial 5).
        let run = path.join(output::SUMMARY_FILE).exists();
        let message = match run {
            true => format!(
                "it is the output folder of a run, not a file: give its scenario (`{}`), draw \
                 it with `springnet plot {1}`, or continue it with `springnet run --resume {1}`",
                path.join(run_dir::RESOLVED_FILE).display(),
                path.display()
            ),
            false => "it is a folder, not a regular file: give a scenario file \
                      (scenario.toml) or an input file in it"
                .into(),
        };
        return Err(InputError::file(path, message));
    }
    let what = special_file_kind(kind);
    Err(InputError::file(
        path,
        format!(
            "it is {what}, not a regular file: springnet reads its input from files (save \
             the data to a file and give that)"
        ),
    ))
}

#[cfg(unix)]
pub(crate) fn special_file_kind(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "a FIFO (named pipe)"
    } else if kind.is_char_device() {
        "a character device"
    } else if kind.is_block_device() {
        "a block device"
    } else if kind.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
pub(crate) fn special_file_kind(_: &std::fs::FileType) -> &'static str {
    "not a file"
}

/// Something in the input that is accepted but probably not meant.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputWarning {
    /// Where.
    pub location: Location,
    /// What, and what to do if it is not meant.
    pub message: String,
}

impl fmt::Display for InputWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.message)
    }
}

/// A network with the warnings its input raised.
#[derive(Debug)]
pub struct LoadedNetwork {
    /// The network.
    pub network: Network,
    /// Every warning about it, once: duplicate springs (when allowed), nodes with no
    /// spring, and the [structural](crate::warnings::structural) ones.
    pub warnings: Vec<Warning>,
}

/// How many node indices a warning lists before it says "and N more".
const LISTED: usize = 10;

/// Reads the files a scenario names and builds its network. Every error names the file
/// and line (or the scenario key) it comes from.
pub fn load_network(scenario: &Scenario) -> Result<Network, InputError> {
    load(scenario).map(|loaded| loaded.network)
}

/// [`load_network`], with every warning about the network (the one list `check`,
/// `info` and `run` report): springs that join the same two nodes as an earlier one (an
/// error unless `allow_duplicate_springs`), nodes that no spring touches, and the
/// [structural](crate::warnings::structural) warnings.
pub fn load(scenario: &Scenario) -> Result<LoadedNetwork, InputError> {
    load_hashing(scenario, None)
}

/// [`load`], and the scenario's [fingerprints](run_dir::Fingerprints) hashed from the
/// bytes of the files as they are parsed: what [`run_dir::fingerprint`] and
/// [`run_dir::network_fingerprint`] give, in one read of the files instead of three.
pub fn load_fingerprinted(
    scenario: &Scenario,
) -> Result<(LoadedNetwork, run_dir::Fingerprints), InputError> {
    let mut hashes = run_dir::InputHashes::new(scenario);
    let loaded = load_hashing(scenario, Some(&mut hashes))?;
    Ok((loaded, hashes.finish(scenario)?))
}

/// [`load`], handing the nodes, springs and masses files' bytes to `hashes` if given.
fn load_hashing(
    scenario: &Scenario,
    hashes: Option<&mut run_dir::InputHashes>,
) -> Result<LoadedNetwork, InputError> {
    let (network, node_lines, spring_lines) = build(scenario, hashes)?;
    // The actuators' springs must exist: `check` and `info` say so too.
    if !scenario.actuator.is_empty() {
        crate::physics::actuators::Actuation::new(&scenario.actuator, &network)
            .map_err(actuator_error(scenario))?;
    }
    let network = loads::with_loading(scenario, network)?;
    let (network, mut velocity_warnings) = initial_velocities(scenario, network)?;
    // Obstacles of the wrong dimension and nodes starting inside one are input errors.
    let contact = obstacles::contact_for(scenario, &network)?;
    let mut warnings = duplicate_springs(scenario, &network, &spring_lines)?;
    warnings.append(&mut velocity_warnings);
    warnings.extend(springless_nodes(scenario, &network, &node_lines));
    let obstacles = contact.as_ref().map_or(&[][..], |c| c.obstacles());
    warnings.extend(crate::warnings::structural_with(
        &network,
        obstacles,
        scenario.method(),
    ));
    warnings.extend(setting_warnings(scenario));
    Ok(LoadedNetwork { network, warnings })
}

/// Settings that are accepted but probably not meant: `[contact]` without obstacles,
/// initial velocities under the `static` method (which has no time, so they are
/// ignored), and an actuator whose period is shorter than two steps (the steps sample
/// `l(t)` at aliased points).
fn setting_warnings(scenario: &Scenario) -> Vec<Warning> {
    let warning = |key: &str, message: String| -> Warning {
        let location = match scenario.flag_of(key) {
            Some(flag) => Location::Setting {
                scenario: None,
                key: flag.to_string(),
                line: None,
            },
            None => Location::Setting {
                scenario: scenario.origin.clone(),
                key: key.to_string(),
                line: scenario.key_line(key),
            },
        };
        InputWarning { location, message }.into()
    };
    let mut warnings = Vec::new();
    if scenario.contact.is_some() && scenario.obstacle.is_empty() {
        warnings.push(warning(
            "contact",
            "ignored: there is no [[obstacle]] for the barrier to act against; add an \
             [[obstacle]] table (kind = \"plane\", \"sphere\" or \"circle\"), or remove \
             [contact]"
                .into(),
        ));
    }
    if scenario.method() == crate::integrate::Method::Static {
        let given = [
            ("velocity", scenario.velocity.is_some()),
            ("velocities", scenario.velocities.is_some()),
        ];
        for (key, _) in given.into_iter().filter(|(_, given)| *given) {
            warnings.push(warning(
                key,
                "ignored: the static method has no time, so no initial velocity; a time \
                 method (e.g. --method implicit-euler) starts from it"
                    .into(),
            ));
        }
        return warnings;
    }
    let dt = scenario.dt();
    for (table, actuator) in scenario.actuator.iter().enumerate() {
        let f = actuator.frequency;
        if actuator.amplitude != 0.0 && f * dt > 0.5 {
            warnings.push(warning(
                &format!("actuator[{table}].frequency"),
                format!(
                    "frequency = {f:?} Hz: its period {:.3e} s is shorter than two steps \
                     of dt = {dt:?} s, so the steps see l(t) at aliased points and the \
                     actuators' work means nothing; dt ≤ {:.3e} s (20 steps per period) \
                     resolves it",
                    1.0 / f,
                    1.0 / (20.0 * f)
                ),
            ));
        }
    }
    warnings
}

/// The spring schedule of `scenario` on its loaded `network` (its `[[actuator]]` tables
/// and `break_strain`), with the actuated rest lengths set to `l(0)`. An actuator's
/// spring that does not exist is an error of its key (`actuator[0].springs`).
pub fn spring_schedule(
    scenario: &Scenario,
    network: &mut Network,
) -> Result<SpringSchedule, InputError> {
    SpringSchedule::new(network, &scenario.actuator, scenario.break_strain)
        .map_err(actuator_error(scenario))
}

/// An actuator's problem as an error of its key (`actuator[0].springs`).
fn actuator_error(
    scenario: &Scenario,
) -> impl Fn(crate::physics::actuators::ActuatorError) -> InputError + '_ {
    |error| scenario.setting_error(&error.key(), error.to_string())
}

/// Springs that join the same two nodes as an earlier one (`spring_lines`: each
/// spring's line): an error unless `allow_duplicate_springs`, else a warning each for
/// the first few and one for the rest.
fn duplicate_springs(
    scenario: &Scenario,
    network: &Network,
    spring_lines: &[usize],
) -> Result<Vec<Warning>, InputError> {
    let mut warnings = Vec::new();
    // Springs joining the same pair of nodes, in either order: bucket the springs by
    // their smaller node (a counting sort: O(springs), file order within a bucket), sort
    // each small bucket by the larger node and compare neighbours. Cheaper than hashing,
    // or sorting all pairs, at 10⁷ springs.
    let springs = network.springs();
    let ends = |index: u32| {
        let s = &springs[index as usize];
        (s.i.min(s.j), s.i.max(s.j))
    };
    let mut bucket_start = vec![0_u32; network.node_count() + 1];
    for s in springs {
        bucket_start[s.i.min(s.j) + 1] += 1;
    }
    for node in 0..network.node_count() {
        bucket_start[node + 1] += bucket_start[node];
    }
    let mut by_node = vec![0_u32; springs.len()];
    let mut next = bucket_start.clone();
    for index in 0..springs.len() as u32 {
        let slot = &mut next[ends(index).0];
        by_node[*slot as usize] = index;
        *slot += 1;
    }
    drop(next);
    // (later spring, first spring of its pair), in file order.
    let mut duplicates: Vec<(usize, usize)> = Vec::new();
    for bucket in bucket_start.windows(2) {
        let bucket = &mut by_node[bucket[0] as usize..bucket[1] as usize];
        bucket.sort_unstable_by_key(|&index| (ends(index).1, index));
        let mut group_start = 0;
        for k in 1..bucket.len() {
            if ends(bucket[k]).1 == ends(bucket[group_start]).1 {
                duplicates.push((bucket[k] as usize, bucket[group_start] as usize));
            } else {
                group_start = k;
            }
        }
    }
    drop((bucket_start, by_node));
    duplicates.sort_unstable();
    // The first few one by one, then one warning for the rest: 10⁷ duplicates must not
    // make 10⁷ lines on the console and in summary.json.
    let unlisted = duplicates
        .len()
        .saturating_sub(crate::limits::LISTED_WARNINGS);
    for (index, earlier) in duplicates
        .iter()
        .copied()
        .take(crate::limits::LISTED_WARNINGS)
    {
        let s = &network.springs()[index];
        let (line, earlier_line) = (spring_lines[index], spring_lines[earlier]);
        let message = format!(
            "spring {index} joins nodes {} and {}, as spring {earlier} on line {earlier_line} \
             does: their stiffnesses add",
            s.i.min(s.j),
            s.i.max(s.j)
        );
        if !scenario.allow_duplicate_springs {
            return Err(InputError::at(
                &scenario.springs,
                line,
                None,
                format!(
                    "{message}; delete one, or set allow_duplicate_springs = true in the \
                     scenario if both are meant"
                ),
            ));
        }
        warnings.push(
            InputWarning {
                location: Location::File {
                    path: scenario.springs.clone(),
                    line: Some(line),
                    column: None,
                },
                message: format!("{message} (allowed by allow_duplicate_springs)"),
            }
            .into(),
        );
    }
    if unlisted > 0 {
        let first = duplicates[crate::limits::LISTED_WARNINGS].0;
        warnings.push(
            InputWarning {
                location: Location::File {
                    path: scenario.springs.clone(),
                    line: Some(spring_lines[first]),
                    column: None,
                },
                message: format!(
                    "and {unlisted} more springs, from this line on, join two nodes that an \
                     earlier spring joins: their stiffnesses add (allowed by \
                     allow_duplicate_springs)"
                ),
            }
            .into(),
        );
    }
    Ok(warnings)
}

/// Nodes that no spring touches (`node_lines`: each node's line): one warning for the
/// free ones, one for the fixed ones.
fn springless_nodes(scenario: &Scenario, network: &Network, node_lines: &[usize]) -> Vec<Warning> {
    let mut warnings = Vec::new();
    let mut touched = vec![false; network.node_count()];
    for s in network.springs() {
        touched[s.i] = true;
        touched[s.j] = true;
    }
    for fixed in [false, true] {
        let lonely: Vec<usize> = (0..network.node_count())
            .filter(|&n| !touched[n] && network.fixed_nodes()[n] == fixed)
            .collect();
        if lonely.is_empty() {
            continue;
        }
        warnings.push(Warning::SpringlessNodes {
            location: Location::File {
                path: scenario.nodes.clone(),
                line: Some(node_lines[lonely[0]]),
                column: None,
            },
            fixed,
            count: lonely.len(),
            listed: lonely
                .iter()
                .take(LISTED)
                .map(|&n| (n, node_lines[n]))
                .collect(),
        });
    }
    warnings
}

/// `network` with the scenario's initial velocities (`velocity` or `velocities`), and a
/// warning for held nodes given a velocity in the file (it is ignored: they do not move).
fn initial_velocities(
    scenario: &Scenario,
    network: Network,
) -> Result<(Network, Vec<Warning>), InputError> {
    let (dim, nodes) = (network.dim(), network.node_count());
    let (velocities, lines) = match (&scenario.velocity, &scenario.velocities) {
        (None, None) => return Ok((network, Vec::new())),
        (Some(velocity), _) => {
            if velocity.len() != dim {
                return Err(scenario.setting_error(
                    "velocity",
                    format!(
                        "{} components given for a {dim}D network: give [vx, vy{}] (m/s)",
                        velocity.len(),
                        if dim == 3 { ", vz" } else { "" }
                    ),
                ));
            }
            (velocity.repeat(nodes), None)
        }
        (None, Some(path)) => {
            let file = text::read_velocities(open_named(scenario, "velocities", path)?, path)?;
            if file.dim != dim {
                return Err(InputError::at(
                    path,
                    file.lines[0],
                    None,
                    format!(
                        "found {} components, but the network is {dim}D (`{}`): give `vx vy{}` \
                         (m/s) per line",
                        file.dim,
                        scenario.nodes.display(),
                        if dim == 3 { " vz" } else { "" }
                    ),
                ));
            }
            let rows = file.lines.len();
            if rows > nodes {
                return Err(InputError::at(
                    path,
                    file.lines[nodes],
                    None,
                    format!(
                        "row {} of a velocities file for {nodes} nodes (`{}`): give one row \
                         per node, in node order",
                        nodes + 1,
                        scenario.nodes.display()
                    ),
                ));
            }
            if rows < nodes {
                return Err(InputError::file(
                    path,
                    format!(
                        "{rows} rows for {nodes} nodes (`{}`): give one row per node, in \
                         node order",
                        scenario.nodes.display()
                    ),
                ));
            }
            (file.positions, Some((path, file.lines)))
        }
    };
    let mut warnings = Vec::new();
    if let Some((path, lines)) = &lines {
        let moving_held: Vec<usize> = (0..nodes)
            .filter(|&n| {
                (0..dim).any(|a| {
                    network.free_index()[n * dim + a] == crate::network::FIXED_DOF
                        && velocities[n * dim + a] != 0.0
                })
            })
            .collect();
        if let Some(&first) = moving_held.first() {
            let listed: Vec<String> = moving_held
                .iter()
                .take(LISTED)
                .map(usize::to_string)
                .collect();
            let more = match moving_held.len().saturating_sub(LISTED) {
                0 => String::new(),
                more => format!(" and {more} more"),
            };
            warnings.push(
                InputWarning {
                    location: Location::File {
                        path: path.to_path_buf(),
                        line: Some(lines[first]),
                        column: None,
                    },
                    message: format!(
                        "held node(s) {}{more} are given a velocity: it is ignored, held DOFs \
                         do not move",
                        listed.join(", ")
                    ),
                }
                .into(),
            );
        }
    }
    let network = network
        .with_initial_velocities(velocities)
        .map_err(|error| {
            let message = error.to_string();
            match (&error, &lines) {
                (NetworkError::NonFiniteVelocity { node, .. }, Some((path, lines))) => {
                    InputError::at(path, lines[*node], None, message)
                }
                _ => scenario.setting_error("velocity", message),
            }
        })?;
    Ok((network, warnings))
}

/// The network of a scenario with the file line of every node and spring.
/// With `hashes`, the nodes, springs and masses files' bytes go to it as they are read.
fn build(
    scenario: &Scenario,
    mut hashes: Option<&mut run_dir::InputHashes>,
) -> Result<(Network, Vec<usize>, Vec<usize>), InputError> {
    // Each file's bytes go to the hashes line by line as they are parsed.
    // A missing file names its key (or flag) too (newcomer and hostile trials 27).
    let nodes_file = open_named(scenario, "nodes", &scenario.nodes)?;
    let nodes = text::read_hashed_nodes(nodes_file, &scenario.nodes, |bytes| {
        if let Some(hashes) = hashes.as_deref_mut() {
            hashes.network_bytes(bytes);
        }
    })?;
    if let Some(hashes) = hashes.as_deref_mut() {
        hashes.network_file_end();
    }
    let springs_file = open_named(scenario, "springs", &scenario.springs)?;
    let springs = text::read_spring_columns(springs_file, &scenario.springs, |bytes| {
        if let Some(hashes) = hashes.as_deref_mut() {
            hashes.network_bytes(bytes);
        }
    })?;
    if let Some(hashes) = hashes.as_deref_mut() {
        hashes.network_file_end();
    }
    let node_count = nodes.lines.len();
    let mass_spec = scenario.mass_spec();
    let (masses, mass_lines) = match &mass_spec {
        MassSpec::Uniform(mass) => (vec![*mass; node_count], None),
        MassSpec::File(path) => {
            let file = open_named(scenario, "masses", path)?;
            let read = text::read_hashed_masses(file, path, |bytes| {
                if let Some(hashes) = hashes.as_deref_mut() {
                    hashes.masses_bytes(bytes);
                }
            })?;
            if let Some(hashes) = hashes {
                hashes.masses_file_end();
            }
            let lines: Vec<usize> = read.iter().map(|&(_, line)| line).collect();
            (
                read.into_iter().map(|(m, _)| m).collect(),
                Some((path, lines)),
            )
        }
    };
    let gravity = scenario
        .gravity
        .clone()
        .unwrap_or_else(|| default_gravity(nodes.dim));
    let text::SpringColumns {
        triples,
        rest_lengths,
        lines: spring_lines,
    } = springs;
    let network = Network::new(
        nodes.dim,
        nodes.positions,
        &triples,
        masses,
        &scenario.fixed,
        gravity,
    )
    .and_then(|network| match &rest_lengths {
        Some(lengths) => network.with_rest_lengths(lengths),
        None => Ok(network),
    })
    .map_err(|error| {
        let message = error.to_string();
        match &error {
            NetworkError::SpringNodeOutOfRange { spring, .. }
            | NetworkError::SelfSpring { spring, .. }
            | NetworkError::ZeroLengthSpring { spring, .. }
            | NetworkError::SpringTooLong { spring, .. }
            | NetworkError::Stiffness { spring, .. } => {
                InputError::at(&scenario.springs, spring_lines[*spring], None, message)
            }
            NetworkError::RestLength { spring, .. } => {
                InputError::at(&scenario.springs, spring_lines[*spring], None, message)
            }
            NetworkError::RestLengthCount { .. } => InputError::file(&scenario.springs, message),
            NetworkError::Mass { node, .. } => match &mass_lines {
                Some((path, lines)) => InputError::at(path, lines[*node], None, message),
                None => scenario.setting_error("mass", message),
            },
            NetworkError::MassCount { .. } => match &mass_lines {
                Some((path, _)) => InputError::file(
                    path,
                    format!(
                        "{message} (`{}` has {node_count})",
                        scenario.nodes.display()
                    ),
                ),
                None => scenario.setting_error("mass", message),
            },
            NetworkError::FixedOutOfRange { .. } => scenario.setting_error("fixed", message),
            NetworkError::VelocitiesLength { .. } | NetworkError::NonFiniteVelocity { .. } => {
                scenario.setting_error("velocity", message)
            }
            NetworkError::LoadNodeOutOfRange { .. }
            | NetworkError::MotionNodeOutOfRange { .. }
            | NetworkError::MotionOverlap { .. } => scenario.setting_error("motion", message),
            NetworkError::Gravity { .. } => scenario.setting_error("gravity", message),
            NetworkError::Dimension(_)
            | NetworkError::NoNodes
            | NetworkError::PositionsLength { .. }
            | NetworkError::NonFinitePosition { .. } => InputError::file(&scenario.nodes, message),
        }
    })?;
    drop((triples, rest_lengths));
    Ok((network, nodes.lines, spring_lines))
}
