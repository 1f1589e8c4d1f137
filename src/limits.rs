//! Sizes springnet checks before it allocates or writes: every size that comes from the
//! user, and the memory and disk a run will need.
//!
//! A size that cannot be met is an error that says what would fit, never an abort:
//! * counts with a hard bound ([`MAX_NEWTON_ITERATIONS`], [`MAX_SNAPSHOTS`],
//!   [`MAX_PLOT_NODES`], [`MAX_NODES`]);
//! * the readers' line and field lengths ([`MAX_LINE_BYTES`], [`MAX_FIELD_BYTES`]) and
//!   the scenario file's size ([`MAX_SCENARIO_BYTES`]);
//! * the memory of a network and its run ([`RunMemory`]), against what the machine has
//!   free ([`available_memory`]: `MemAvailable` of `/proc/meminfo` on Linux, capped by
//!   the environment variable [`MEMORY_LIMIT_VAR`] and by the address space left under
//!   `ulimit -v`; elsewhere no limit);
//! * the bytes the frame files will take, against the free disk space.
//!
//! Error messages quote at most [`QUOTE_CHARS`] characters of what the user wrote
//! ([`quote`]).

use crate::io::{InputError, Location};
use std::path::{Path, PathBuf};

/// Most Newton iterations per solve (`max_iterations`): each keeps a residual norm, and
/// a million factorisations per step would not finish anyway.
pub const MAX_NEWTON_ITERATIONS: usize = 1_000_000;
/// Most shape snapshots (`[output] snapshots`): each is a panel of one figure.
pub const MAX_SNAPSHOTS: usize = 100;
/// Most nodes drawn as lines (`[output] plot_nodes`).
pub const MAX_PLOT_NODES: usize = 1_000;
/// Most nodes of a network: node indices are 32-bit in the Hessian pattern.
pub const MAX_NODES: usize = u32::MAX as usize;
/// Longest line the nodes, springs and masses readers accept (bytes).
pub const MAX_LINE_BYTES: usize = 64 * 1024;
/// Longest field (one number) the readers accept (bytes); the longest exact decimal of
/// an `f64` is 767 significant digits, but no file needs more than 40.
pub const MAX_FIELD_BYTES: usize = 256;
/// Largest scenario file (bytes).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;
/// Characters of a field or line that an error message quotes.
pub const QUOTE_CHARS: usize = 80;
/// Longest scenario `name` (characters): it is printed, stored and drawn in titles.
pub const MAX_NAME_CHARS: usize = 200;
/// Warnings of one kind listed one by one, before a count of the rest.
pub const LISTED_WARNINGS: usize = 5;
/// Environment variable that caps the memory springnet plans with, in bytes (a plain
/// number, or with a `K`, `M`, `G` or `T` suffix, powers of 1024): for a shared machine,
/// or to test the limit.
pub const MEMORY_LIMIT_VAR: &str = "SPRINGNET_MEMORY_LIMIT";

/// `text` for an error message: itself if short, else its first [`QUOTE_CHARS`]
/// characters, `…` and its length.
pub fn quote(text: &str) -> String {
    match text.char_indices().nth(QUOTE_CHARS) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}… ({} characters)", &text[..cut], text.chars().count()),
    }
}

/// `bytes` as `1.5 GiB`, `300 MiB`, `12 KiB`.
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

/// Parses `123`, `512M`, `2G`, `1.5T` (powers of 1024; a trailing `B` or `iB` is allowed).
fn parse_bytes(text: &str) -> Option<u64> {
    let text = text.trim();
    let text = text
        .strip_suffix("iB")
        .or_else(|| text.strip_suffix('B'))
        .unwrap_or(text);
    let (number, scale) = match text.chars().last()? {
        'k' | 'K' => (&text[..text.len() - 1], 1u64 << 10),
        'm' | 'M' => (&text[..text.len() - 1], 1 << 20),
        'g' | 'G' => (&text[..text.len() - 1], 1 << 30),
        't' | 'T' => (&text[..text.len() - 1], 1 << 40),
        _ => (text, 1),
    };
    let value: f64 = number.trim().parse().ok()?;
    (value.is_finite() && value >= 0.0).then(|| (value * scale as f64).min(u64::MAX as f64) as u64)
}

/// Why [`MEMORY_LIMIT_VAR`] cannot be read, where it is set to what is not a size (it
/// was ignored: `abc`, `-5` and `8X` planned with the machine's memory, hostile trial 11).
pub fn memory_limit_problem() -> Option<String> {
    let value = std::env::var_os(MEMORY_LIMIT_VAR)?;
    let text = value.to_string_lossy();
    // Set empty (`SPRINGNET_MEMORY_LIMIT= springnet …`): no limit, as unset.
    (!text.trim().is_empty() && parse_bytes(&text).is_none()).then(|| {
        format!(
            "{MEMORY_LIMIT_VAR}={}: not a size; give bytes, or a number with K, M, G or T \
             (powers of 1024), e.g. {MEMORY_LIMIT_VAR}=8G or 512M, or unset it",
            quote(&text)
        )
    })
}

/// The memory (bytes) springnet may plan with: `MemAvailable` from `/proc/meminfo` on
/// Linux, or [`MEMORY_LIMIT_VAR`], or a third of the address space the process may still
/// map (its `ulimit -v`), whichever is smallest; `None` where none is known.
pub fn available_memory() -> Option<u64> {
    memory_caps()
        .into_iter()
        .flatten()
        .map(|(bytes, _)| bytes)
        .min()
}

/// What caps [`available_memory`] where it is not the machine's free memory: ` (capped by
/// SPRINGNET_MEMORY_LIMIT)`, ` (capped by a third of the address space left under ulimit
/// -v)`, or nothing.
pub fn memory_cap_note() -> String {
    let caps = memory_caps();
    let least = caps.iter().flatten().min_by_key(|(bytes, _)| *bytes);
    match least {
        Some((_, Some(what))) => format!(" (capped by {what})"),
        _ => String::new(),
    }
}

/// The machine's free memory, [`MEMORY_LIMIT_VAR`] and the address space left, each with
/// what it is called where it is a cap.
fn memory_caps() -> [Option<(u64, Option<&'static str>)>; 3] {
    let limit = std::env::var(MEMORY_LIMIT_VAR)
        .ok()
        .and_then(|v| parse_bytes(&v));
    let meminfo = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| mem_available(&text));
    [
        meminfo.map(|b| (b, None)),
        limit.map(|b| (b, Some(MEMORY_LIMIT_VAR))),
        // An allocation past the address space aborts the process: planned with a third of
        // it (the 200 × 200 sheet, counted 54 MiB, peaked at 156 MB).
        address_space_left().map(|b| {
            (
                b / 3,
                Some("a third of the address space left under ulimit -v"),
            )
        }),
    ]
}

/// The address space (bytes) this process may still map under its `ulimit -v`
/// (`RLIMIT_AS`) beyond what it maps now (`VmSize`); `None` where no limit is set. Past it
/// an allocation fails and the process aborts (hostile trial 11: "memory allocation of
/// 40726432 bytes failed", exit 134, for a 200 × 200 sheet under `ulimit -v 200000`).
fn address_space_left() -> Option<u64> {
    let limit = address_space_limit()?;
    let mapped = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|text| kib_of(&text, "VmSize:"))
        .unwrap_or(0);
    Some(limit.saturating_sub(mapped))
}

/// The process's address-space limit (bytes, its `ulimit -v`: `RLIMIT_AS`), where one
/// is set (Linux).
pub fn address_space_limit() -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        let mut limit = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit(2) writes the limit into the struct it is given.
        let read = unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut limit) } == 0;
        (read && limit.rlim_cur != libc::RLIM_INFINITY).then_some(limit.rlim_cur)
    }
    #[cfg(not(target_os = "linux"))]
    None
}

/// The bytes of the line `key` (`MemAvailable:`, `VmSize:`) in a `/proc` file's text,
/// which gives them in kB.
fn kib_of(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|line| line.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `MemAvailable` (bytes) in the text of `/proc/meminfo`.
fn mem_available(meminfo: &str) -> Option<u64> {
    kib_of(meminfo, "MemAvailable:")
}

/// The memory a network and its run take, from its size, as a sum of what every node,
/// DOF and spring holds: positions, velocities and masses; the integrator's and Newton's
/// vectors; each spring and its Hessian slots; the Newton matrix and its Cholesky factor
/// (counted at three times the matrix, a low estimate of the fill of a sheet's or a
/// lattice's factor). A lower bound in practice: a run that exceeds it cannot fit.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct RunMemory {
    /// 2 or 3.
    pub dim: usize,
    /// Nodes.
    pub nodes: usize,
    /// Springs.
    pub springs: usize,
}

/// Bytes per DOF: about 16 vectors of `f64` (state, masses, predictors, gradient,
/// residual, direction, trial, Newmark's acceleration, the writers' rows).
const BYTES_PER_DOF: u64 = 16 * 8;
/// Bytes per node besides its DOFs: fixed flag, free-DOF numbering, incidence offsets.
const BYTES_PER_NODE: u64 = 24;

impl RunMemory {
    /// Bytes per spring: the spring (nodes, stiffness, rest length), its incidences and
    /// force, its `(2D)²` Hessian slots, and its share of the Newton matrix (values and
    /// row indices of a `D × D` off-diagonal block) and of the factor.
    fn bytes_per_spring(dim: usize) -> u64 {
        let d = dim as u64;
        let spring = 32 + 8 + 8 * d;
        let slots = 4 * d * d * 8;
        let matrix = d * d * (8 + 8);
        spring + slots + 4 * matrix
    }

    /// Bytes per node, its DOFs and its diagonal block of the matrix and factor included.
    fn bytes_per_node(dim: usize) -> u64 {
        let d = dim as u64;
        BYTES_PER_NODE + d * BYTES_PER_DOF + 4 * d * d * 16
    }

    /// The estimate (bytes).
    pub fn bytes(&self) -> u64 {
        (self.nodes as u64)
            .saturating_mul(Self::bytes_per_node(self.dim))
            .saturating_add((self.springs as u64).saturating_mul(Self::bytes_per_spring(self.dim)))
    }

    /// How many times fewer nodes (with as many springs per node) fit in `available`.
    fn shrink_factor(&self, available: u64) -> f64 {
        self.bytes() as f64 / available.max(1) as f64
    }

    /// `Err(message)` if the run cannot fit in [`available_memory`]: what it needs, what
    /// there is, and how many nodes would fit.
    pub fn check(&self) -> Result<(), String> {
        let Some(available) = available_memory() else {
            return Ok(());
        };
        let needed = self.bytes();
        if needed <= available {
            return Ok(());
        }
        let fit = (self.nodes as f64 / self.shrink_factor(available)).floor() as u64;
        Err(format!(
            "a network of {} nodes and {} springs needs at least {} of memory to run, and \
             this machine has {} available{}: at most about {fit} nodes (with as many \
             springs per node) would fit",
            self.nodes,
            self.springs,
            human_bytes(needed),
            human_bytes(available),
            memory_cap_note()
        ))
    }
}

/// Checks that the network of a scenario fits in memory before its run sets up; the
/// error names the nodes file.
pub fn check_network(network: &crate::Network, nodes_file: &Path) -> Result<(), InputError> {
    RunMemory {
        dim: network.dim(),
        nodes: network.node_count(),
        springs: network.springs().len(),
    }
    .check()
    .map_err(|message| InputError::file(nodes_file, message))
}

/// Counts records as a reader keeps them and stops it, with the file and line, once the
/// network they make could no longer fit in memory: a 100 GB springs file fails at the
/// line where it outgrows the machine, not with an out-of-memory kill.
#[derive(Debug)]
pub(crate) struct RecordBudget {
    /// Bytes a run needs per record (a node, a spring or a mass), at the smallest dim.
    per_record: u64,
    /// Records allowed; `u64::MAX` where the memory is unknown.
    allowed: u64,
    what: &'static str,
}

impl RecordBudget {
    /// A budget for records of `what` ("nodes", "springs", "masses").
    pub(crate) fn new(what: &'static str) -> Self {
        let per_record = match what {
            "springs" => RunMemory::bytes_per_spring(2),
            _ => RunMemory::bytes_per_node(2),
        };
        let allowed = available_memory().map_or(u64::MAX, |bytes| bytes / per_record);
        Self {
            per_record,
            allowed,
            what,
        }
    }

    /// `Err` once `records` exceed the budget (called with every record's count).
    pub(crate) fn check(&self, records: usize) -> Result<(), String> {
        if (records as u64) <= self.allowed {
            return Ok(());
        }
        Err(format!(
            "more than {} {} so far: they alone would need more than the {} of memory \
             this machine has available{} ({} bytes each in a run); split the network, or \
             run it on a machine with more memory",
            self.allowed,
            self.what,
            human_bytes(self.allowed.saturating_mul(self.per_record)),
            memory_cap_note(),
            self.per_record
        ))
    }
}

/// Checks `max_iterations` (the scenario key `key`).
pub fn check_max_iterations(
    max_iterations: usize,
    scenario: Option<&Path>,
    key: &str,
) -> Result<(), InputError> {
    if max_iterations > MAX_NEWTON_ITERATIONS {
        return Err(InputError::setting(
            scenario,
            key,
            format!(
                "max_iterations = {max_iterations}: at most {MAX_NEWTON_ITERATIONS} Newton \
                 iterations per step (the default is 50; a step that needs more than a few \
                 hundred wants a smaller dt)"
            ),
        ));
    }
    Ok(())
}

/// Checks the lists of a scenario's `[output]` table: `snapshots` and `plot_nodes`.
pub fn check_plot_lists(
    snapshots: Option<&[f64]>,
    plot_nodes: Option<&[usize]>,
    scenario: Option<&Path>,
) -> Result<(), InputError> {
    if let Some(snapshots) = snapshots.filter(|s| s.len() > MAX_SNAPSHOTS) {
        return Err(InputError::setting(
            scenario,
            "output.snapshots",
            format!(
                "{} snapshot times: at most {MAX_SNAPSHOTS} (each is a panel of one figure); \
                 for a film of the run use animation = true",
                snapshots.len()
            ),
        ));
    }
    if let Some(nodes) = plot_nodes.filter(|n| n.len() > MAX_PLOT_NODES) {
        return Err(InputError::setting(
            scenario,
            "output.plot_nodes",
            format!(
                "{} nodes: at most {MAX_PLOT_NODES} lines in one figure; leave plot_nodes out \
                 for the envelope of every free node",
                nodes.len()
            ),
        ));
    }
    Ok(())
}

/// Reads a text file of at most `limit` bytes (a scenario), refusing a larger one (or
/// an endless one such as `/dev/zero`) before it is read into memory.
pub fn read_text(path: &Path, limit: u64) -> Result<String, InputError> {
    use std::io::Read;
    let file = crate::io::open_input(path)?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|source| InputError::io(path, source))?;
    if bytes.len() as u64 > limit {
        return Err(InputError::file(
            path,
            format!(
                "the file is larger than {}: a scenario is a few lines of settings (list \
                 long node sets in a file, e.g. `masses`)",
                human_bytes(limit)
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| InputError::Invalid {
        location: Location::File {
            path: path.to_path_buf(),
            line: None,
            column: None,
        },
        message: format!(
            "the file is not valid UTF-8 text (at byte {}); save it as plain text",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// What a generated network of `counts` nodes per axis needs, or why it cannot be made:
/// more nodes than can be numbered, or more memory than the machine has (counted with
/// one spring per node and axis, the fewest a sheet, cloth or lattice has). Checked
/// before anything is allocated.
pub fn check_generated(counts: &[usize]) -> Result<(), String> {
    let flags = ["--nx", "--ny", "--nz"];
    let described = || {
        counts
            .iter()
            .zip(flags)
            .map(|(n, flag)| format!("{flag} {n}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let nodes = counts
        .iter()
        .try_fold(1usize, |product, &n| product.checked_mul(n))
        .filter(|&n| n <= MAX_NODES)
        .ok_or_else(|| {
            format!(
                "{} makes more than {MAX_NODES} nodes, more than springnet can number",
                described()
            )
        })?;
    let dim = counts.len().clamp(2, 3);
    let memory = RunMemory {
        dim,
        nodes,
        springs: nodes.saturating_mul(dim),
    };
    memory.check().map_err(|message| {
        let fit = memory.shrink_factor(available_memory().unwrap_or(u64::MAX));
        let per_axis = (fit.powf(1.0 / counts.len() as f64)).max(1.0);
        let smaller: Vec<String> = counts
            .iter()
            .zip(flags)
            .map(|(&n, flag)| format!("{flag} {}", ((n as f64 / per_axis).floor() as usize).max(2)))
            .collect();
        format!(
            "{}: {message}; e.g. {} would fit",
            described(),
            smaller.join(" ")
        )
    })
}

/// `text` cut to at most four quotes' length ([`QUOTE_CHARS`]), for a message that
/// embeds what the user wrote (a TOML parser's).
pub fn clip(text: &str) -> String {
    match text.char_indices().nth(4 * QUOTE_CHARS) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}… (cut)", &text[..cut]),
    }
}

/// The checks of a scenario's sizes that need no input file: its `name`,
/// `max_iterations` and the `[output]` lists.
pub fn check_scenario(scenario: &crate::io::scenario::Scenario) -> Result<(), InputError> {
    let origin = scenario.origin.as_deref();
    let name_length = scenario.name.chars().count();
    if name_length > MAX_NAME_CHARS {
        return Err(InputError::setting(
            origin,
            "name",
            format!(
                "a name of {name_length} characters (`{}`): at most {MAX_NAME_CHARS} (it \
                 heads the console report, summary.json and the plots)",
                quote(&scenario.name)
            ),
        ));
    }
    // A value from `--max-iterations` is reported as that flag.
    let (place, key) = match scenario.flag_of("integrator.max_iterations") {
        Some(flag) => (None, flag),
        None => (origin, "integrator.max_iterations"),
    };
    check_max_iterations(scenario.integrator.max_iterations, place, key)?;
    check_plot_lists(
        scenario.output.snapshots.as_deref(),
        scenario.output.plot_nodes.as_deref(),
        origin,
    )
}

/// The checks of a run before it sets up: the network's memory ([`check_network`]) and
/// the frame files' disk space ([`check_frame_disk`]).
pub fn check_run(
    scenario: &crate::io::scenario::Scenario,
    network: &crate::Network,
    out_dir: &Path,
) -> Result<(), InputError> {
    check_network(network, &scenario.nodes)?;
    if scenario.method() == crate::integrate::Method::Static {
        return Ok(());
    }
    let steps = scenario.time_grid()?.steps();
    check_later_names(scenario, out_dir, steps)?;
    let nodes = scenario
        .output
        .nodes
        .as_ref()
        .map_or(network.node_count(), Vec::len);
    check_frame_disk(
        out_dir,
        steps,
        scenario.output.every,
        nodes.saturating_mul(network.dim()),
        scenario.origin.as_deref(),
    )
}

/// Refuses, before step 1, a user's file (one the folder's manifest does not name) at a
/// name the run will write later: a VTK frame `vtk/frame_NNNNNNNNN.vtp` of a kept step,
/// or a snapshot's picture `plots/shape_t<T>.png`. springnet never overwrites a user's
/// file, and without this check it found out only when it got there.
fn check_later_names(
    scenario: &crate::io::scenario::Scenario,
    out_dir: &Path,
    steps: usize,
) -> Result<(), InputError> {
    // A folder of springnet 0.2 or older has its files adopted by name later.
    if !crate::io::folder::has_manifest(out_dir)
        && std::fs::symlink_metadata(out_dir.join(crate::io::output::SUMMARY_FILE)).is_ok()
    {
        return Ok(());
    }
    let Ok(manifest) = crate::io::folder::Manifest::read(out_dir) else {
        return Ok(());
    };
    // Looked up once per name below: a run of 10⁶ kept frames has as many entries.
    let recorded: std::collections::HashSet<&str> =
        manifest.files.iter().map(String::as_str).collect();
    // A link (the folder, or the file) is refused later, in its own words.
    let plain = |path: &Path| std::fs::symlink_metadata(path).is_ok_and(|m| !m.is_symlink());
    let plain_folders = [crate::io::vtk::VTK_DIR, crate::plot::PLOTS_DIR]
        .map(|folder| (folder, plain(&out_dir.join(folder))));
    let theirs = |folder: &str, name: &str| {
        plain_folders.iter().any(|&(f, ok)| f == folder && ok)
            && plain(&out_dir.join(folder).join(name))
            && !recorded.contains(format!("{folder}/{name}").as_str())
    };
    let refuse = |key: &str, path: PathBuf, what: &str| {
        Err(scenario.setting_error(
            key,
            format!(
                "`{}` is in the way: it was not written by springnet (the folder's manifest \
                 does not name it), and this run would write {what} there; springnet never \
                 overwrites a user's file, even with --force: move it away, or choose \
                 another --out",
                path.display()
            ),
        ))
    };
    if scenario.output.vtk {
        let every = scenario.output.every.max(1);
        if let Ok(entries) = std::fs::read_dir(out_dir.join(crate::io::vtk::VTK_DIR)) {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                let Some(step) = crate::io::vtk::frame_step(&name) else {
                    continue;
                };
                let kept = step <= steps && (step % every == 0 || step == steps);
                if kept && theirs(crate::io::vtk::VTK_DIR, &name) {
                    return refuse(
                        "output.vtk",
                        entry.path(),
                        &format!("the VTK frame of step {step}"),
                    );
                }
            }
        }
    }
    if scenario.output.plots {
        let times = scenario
            .output
            .snapshots
            .clone()
            .unwrap_or_else(|| vec![0.0]);
        let formats: &[&str] = match scenario.output.svg {
            true => &["png", "svg"],
            false => &["png"],
        };
        for t in times {
            for format in formats {
                let name = format!("shape_t{}.{format}", crate::plot::format_time(t));
                if theirs(crate::plot::PLOTS_DIR, &name) {
                    return refuse(
                        "output.snapshots",
                        out_dir.join(crate::plot::PLOTS_DIR).join(&name),
                        &format!("the snapshot at t = {} s", crate::plot::format_time(t)),
                    );
                }
            }
        }
        // The pictures every such run draws, each in PNG (and SVG on request).
        let mut stems = vec!["y_free_nodes"];
        if scenario.output.energy {
            stems.push("energy");
        }
        if !scenario.motion.is_empty() {
            stems.push("force_displacement");
        }
        for stem in stems {
            for format in formats {
                let name = format!("{stem}.{format}");
                if theirs(crate::plot::PLOTS_DIR, &name) {
                    return refuse(
                        "output.plots",
                        out_dir.join(crate::plot::PLOTS_DIR).join(&name),
                        "a picture",
                    );
                }
            }
        }
        // The names pictures are drawn under before they are put in place.
        if let Ok(entries) = std::fs::read_dir(out_dir.join(crate::plot::PLOTS_DIR)) {
            for entry in entries.flatten() {
                let name = entry.file_name().to_string_lossy().into_owned();
                if crate::plot::is_staged_plot_file(&name) && theirs(crate::plot::PLOTS_DIR, &name)
                {
                    return refuse("output.plots", entry.path(), "a picture as it draws it");
                }
            }
        }
    }
    if scenario.output.animation {
        let animation = out_dir.join(crate::plot::ANIMATION_FILE);
        for path in [animation.clone(), crate::plot::staged(&animation)] {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            if plain(out_dir) && plain(&path) && !recorded.contains(name.as_ref()) {
                return refuse("output.animation", path.clone(), "the animation");
            }
        }
    }
    Ok(())
}

/// Bytes the frame files of a run will take at least: `frames` rows of `values` numbers
/// in `trajectory` and `velocity`, each number at least `min_bytes` long.
pub fn frame_bytes(frames: u64, values: u64, min_bytes: u64) -> u64 {
    frames.saturating_mul(values).saturating_mul(2 * min_bytes)
}

/// The free space (bytes) of the file system holding `dir` (or its nearest existing
/// parent); `None` where unknown.
pub fn free_disk(dir: &Path) -> Option<u64> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let mut dir = dir;
        while !dir.exists() {
            dir = dir.parent()?;
        }
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let path = std::ffi::CString::new(dir.as_os_str().as_bytes()).ok()?;
        let mut stats = std::mem::MaybeUninit::<libc::statvfs>::uninit();
        // SAFETY: `path` is NUL-terminated and `stats` is written by the call on success.
        let status = unsafe { libc::statvfs(path.as_ptr(), stats.as_mut_ptr()) };
        if status != 0 {
            return None;
        }
        // SAFETY: statvfs succeeded, so it filled `stats`.
        let stats = unsafe { stats.assume_init() };
        #[allow(clippy::useless_conversion)]
        Some(u64::from(stats.f_bavail).saturating_mul(u64::from(stats.f_frsize)))
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        None
    }
}

/// The frames a run of `steps` steps keeping every `every`-th (≥ 1) writes: t = 0, each
/// `every`-th step, and the last where it is not one of them (a 5-step run keeping every
/// step writes 6, not the 7 counted before; the time loop's rule, `simulate`).
fn frames_kept(steps: usize, every: usize) -> u64 {
    1 + (steps / every) as u64 + u64::from(steps % every != 0)
}

/// Checks that the frame files of a run fit on the disk of `out_dir`: `steps` steps
/// keeping every `every`-th (and the first and last), `values` numbers per row. Counted
/// at 8 bytes per number, a low estimate (shortest round-trip decimals of moving
/// coordinates take 15 to 24).
pub fn check_frame_disk(
    out_dir: &Path,
    steps: usize,
    every: usize,
    values: usize,
    scenario: Option<&Path>,
) -> Result<(), InputError> {
    let Some(free) = free_disk(out_dir) else {
        return Ok(());
    };
    let every = every.max(1);
    let frames = frames_kept(steps, every);
    // Frame files already in the folder are space the run has: a resumed run appends to
    // them, and a rerun or `--force` removes them first.
    let present: u64 = [
        "trajectory.csv",
        "velocity.csv",
        "trajectory.npy",
        "velocity.npy",
    ]
    .iter()
    .filter_map(|name| std::fs::symlink_metadata(out_dir.join(name)).ok())
    .filter(|m| m.is_file())
    .map(|m| m.len())
    .sum();
    let needed = frame_bytes(frames, values as u64 + 1, 8);
    if needed <= free.saturating_add(present) {
        return Ok(());
    }
    // The advice counts 24 bytes per number, what moving coordinates take.
    let per_frame = frame_bytes(1, values as u64 + 1, 24).max(1);
    let fitting_frames = (free / per_frame).max(1);
    let every_needed = (steps as u64).div_ceil(fitting_frames).max(2);
    Err(InputError::setting(
        scenario,
        "output.every",
        format!(
            "{steps} steps keeping every {every}: {frames} frames of {values} numbers need at \
             least {} on disk, and `{}` has {} free{}; keep fewer frames (every = {every_needed} \
             or more), shorten the run, or write elsewhere",
            human_bytes(needed),
            out_dir.display(),
            human_bytes(free),
            match present {
                0 => String::new(),
                n => format!(" besides the {} its frame files hold", human_bytes(n)),
            }
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hostile trial 6, H1: a run stopped by a full disk could not be resumed until the
    /// disk had room for the whole run again; the frame files already written count as
    /// space the run has (a sparse file stands for them here, taking no disk).
    #[test]
    fn frame_files_already_written_count_toward_the_disk_a_run_needs() {
        let dir = std::env::temp_dir().join(format!("springnet-disk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let Some(free) = free_disk(&dir) else {
            return;
        };
        // 1000 numbers a frame, 16 bytes each at least: twice the free space in frames.
        let values = 999;
        let frames = 2 * free / frame_bytes(1, 1000, 8) + 1;
        let steps = (frames - 2) as usize;
        assert!(check_frame_disk(&dir, steps, 1, values, None).is_err());
        let file = std::fs::File::create(dir.join("trajectory.csv")).unwrap();
        file.set_len(frame_bytes(frames, 1000, 8)).unwrap();
        let fits = check_frame_disk(&dir, steps, 1, values, None);
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(fits.is_ok(), "{fits:?}");
    }

    #[test]
    fn the_frames_counted_are_those_the_time_loop_keeps() {
        for steps in 0..60 {
            for every in 1..12 {
                // simulate's rule: step 0, then k % every == 0 or k == steps.
                let kept = 1
                    + (1..=steps)
                        .filter(|k| k % every == 0 || *k == steps)
                        .count();
                assert_eq!(
                    frames_kept(steps, every),
                    kept as u64,
                    "{steps} steps, every {every}"
                );
            }
        }
    }

    #[test]
    fn quotes_are_cut_at_80_characters_on_a_char_boundary() {
        assert_eq!(quote("1.5x"), "1.5x");
        let long = "é".repeat(10_000);
        let quoted = quote(&long);
        assert!(quoted.starts_with(&"é".repeat(80)));
        assert!(quoted.ends_with("… (10000 characters)"), "{quoted}");
        assert!(quoted.chars().count() < 110);
    }

    #[test]
    fn memory_sizes_parse() {
        assert_eq!(parse_bytes("512M"), Some(512 << 20));
        assert_eq!(parse_bytes("2GiB"), Some(2 << 30));
        assert_eq!(parse_bytes("1000"), Some(1000));
        assert_eq!(parse_bytes("lots"), None);
        assert_eq!(
            mem_available("MemTotal: 10 kB\nMemAvailable:    2048 kB\n"),
            Some(2 << 20)
        );
    }

    #[test]
    fn the_run_estimate_grows_with_nodes_and_springs() {
        let small = RunMemory {
            dim: 2,
            nodes: 1000,
            springs: 4000,
        };
        let large = RunMemory {
            nodes: 2000,
            springs: 8000,
            ..small
        };
        assert_eq!(large.bytes(), 2 * small.bytes());
        assert!(RunMemory { dim: 3, ..small }.bytes() > small.bytes());
    }
}
