//! Pictures of a run, drawn from its result files: the network's shape at chosen times,
//! y(t) (3D: z(t)) of the free nodes, the energies (PNG, and SVG with `svg`, under `OUT_DIR/plots/`),
//! a GIF of the network moving, and the overlays of `springnet compare`.
//!
//! Everything here reads what a run wrote ([`crate::io::results`]); nothing reaches back
//! into the simulation. Snapshots take the kept frame *nearest* the time asked for
//! ([`nearest_row`]) and say its exact time in the title, so `t = 0.1` is never missed
//! because `0.1` is not a sum of `Δt`s.
//!
//! Text is set in DejaVu Sans, compiled into the binary (plotters' `ab_glyph` backend,
//! its glyphs rasterised once per thread: `plot::canvas`), so plotting needs no system fonts
//! and no fontconfig.
//!
//! ```no_run
//! use springnet::plot::{plot_results, PlotSettings};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let network: springnet::network::Network = unimplemented!();
//! let report = plot_results(std::path::Path::new("out"), &network, &PlotSettings::default())?;
//! for file in &report.files {
//!     println!("{}", file.display());
//! }
//! # Ok(()) }
//! ```

mod animate;
mod canvas;
mod chart;
mod encode;
mod force_displacement;
mod overlay;
mod pixels;
mod scene;
mod shape;

pub use animate::{animate_results, AnimationReport};
pub use chart::{Line, LineChart};
pub use overlay::{overlay_runs, OverlayRun, DEFAULT_OVERLAY_NODES};
pub use shape::{Projection, ShapeView, StrainRange, STRAIN_QUANTILE, SVG_MAX_SPRINGS};

use crate::io::output::{KeptFrames, Summary, ENERGY_FILE};
use crate::io::results::{nearest_row, spread_rows, ResultTable, ResultsError, Trajectory};
use crate::io::scenario::OutputSection;
pub use crate::io::scenario::MAX_ANIMATION_FRAMES;
use crate::network::Network;
use crate::physics::schedule::SpringHistory;
use encode::write_png;
use pixels::Pixels;
use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The folder under the output folder that plots are written to.
pub const PLOTS_DIR: &str = "plots";
/// Name of the animation file.
pub const ANIMATION_FILE: &str = "animation.gif";
/// Above this many free nodes, `y_free_nodes` draws an envelope (or `plot_nodes`).
pub const MAX_NODE_LINES: usize = 12;
/// Number of snapshots when `snapshots` is not given.
pub const DEFAULT_SNAPSHOTS: usize = 5;
/// Time-series plots use at most this many frames, spread over the run; fewer for large
/// networks, so that at most [`SERIES_VALUE_BUDGET`] values are read.
pub const MAX_SERIES_FRAMES: usize = 4000;
/// See [`MAX_SERIES_FRAMES`].
pub const SERIES_VALUE_BUDGET: usize = 40_000_000;

/// The animation's pace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationSettings {
    /// Frames per second of the GIF. GIF delays are whole hundredths of a second, so the
    /// rate played is `100 / round(100 / fps)`.
    pub fps: f64,
    /// Length of the GIF (s); the whole run is spread over it.
    pub seconds: f64,
}

impl Default for AnimationSettings {
    fn default() -> Self {
        PlotSettings::default().animation
    }
}

/// What to draw after a run (`[output]` keys `plots`, `svg`, `snapshots`, `plot_nodes`,
/// `animation`, `animation_fps`, `animation_seconds`).
#[derive(Clone, PartialEq)]
pub struct PlotSettings {
    /// Draw the shape, y(t) and energy plots after the run.
    pub plots: bool,
    /// Times (s) of the shape snapshots; `None`: [`DEFAULT_SNAPSHOTS`] spread over the run.
    pub snapshots: Option<Vec<f64>>,
    /// Nodes whose y(t) to draw; `None`: every free node, or an envelope above
    /// [`MAX_NODE_LINES`].
    pub plot_nodes: Option<Vec<usize>>,
    /// Write `animation.gif` after the run.
    pub animate: bool,
    /// Its pace.
    pub animation: AnimationSettings,
    /// Also write each plot as SVG (beside its PNG).
    pub svg: bool,
}

/// The derived format, leaving out `svg: false`: run fingerprints print the default
/// settings, and stay those of springnet 0.1, which had no `svg`.
impl std::fmt::Debug for PlotSettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("PlotSettings");
        s.field("plots", &self.plots)
            .field("snapshots", &self.snapshots)
            .field("plot_nodes", &self.plot_nodes)
            .field("animate", &self.animate)
            .field("animation", &self.animation);
        if self.svg {
            s.field("svg", &self.svg);
        }
        s.finish()
    }
}

impl Default for PlotSettings {
    /// The `[output]` defaults.
    fn default() -> Self {
        Self::from(&OutputSection::default())
    }
}

impl From<&OutputSection> for PlotSettings {
    fn from(output: &OutputSection) -> Self {
        Self {
            plots: output.plots,
            snapshots: output.snapshots.clone(),
            plot_nodes: output.plot_nodes.clone(),
            animate: output.animation,
            animation: AnimationSettings {
                fps: output.animation_fps,
                seconds: output.animation_seconds,
            },
            svg: output.svg,
        }
    }
}

/// Why plots could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// The result files could not be read.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// A setting does not fit the network or the results.
    #[error("{key}: {message}")]
    Setting {
        /// The scenario key.
        key: &'static str,
        /// What is wrong and what would be right.
        message: String,
    },
    /// Another process is writing into the output folder.
    #[error(transparent)]
    Busy(#[from] crate::io::lock::LockError),
    /// SIGINT or SIGTERM arrived ([`crate::interrupt`]); no picture was replaced.
    #[error(
        "interrupted (SIGINT or SIGTERM) while drawing: no picture was replaced (those of an \
         earlier drawing, if any, are kept)"
    )]
    Interrupted,
    /// A picture could not be drawn or written.
    #[error("cannot draw `{}`: {message}", path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// The backend's error.
        message: String,
    },
}

/// What [`plot_results`] wrote, and what it drew differently from what was asked.
#[derive(Clone, Debug, Default)]
pub struct PlotReport {
    /// Every file written (PNG and SVG).
    pub files: Vec<PathBuf>,
    /// For the user: snapshots moved to the nearest frame, frames or springs thinned out.
    pub notes: Vec<String>,
    /// The folder drawn into.
    pub dir: PathBuf,
    /// Wall-clock time of the drawing (s).
    pub wall_seconds: f64,
}

impl std::fmt::Display for PlotReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "  plots: {} in {} ({:.2} s)",
            crate::plural::count(self.files.len(), "file"),
            self.dir.display(),
            self.wall_seconds
        )?;
        self.notes
            .iter()
            .try_for_each(|note| writeln!(f, "    note: {note}"))
    }
}

impl PlotSettings {
    /// What to draw after a run of `scenario`: its `[output]` drawing keys, with no
    /// animation of a static solve (nothing moves).
    pub fn for_scenario(scenario: &crate::io::scenario::Scenario) -> Self {
        let mut settings = Self::from(&scenario.output);
        settings.animate &= scenario.method() != crate::Method::Static;
        settings
    }
}

/// Readies the memory of the next drawing's first pictures on a thread of its own, at the
/// lowest priority, while the caller goes on: a run calls it before its steps when it
/// will draw. The thread takes only a core nothing else wants (on Linux, `SCHED_IDLE`):
/// the run's own threads (its steps, the reference equilibrium beside them) are never
/// slowed. A 40 × 40 sheet's run then draws none of its pictures into fresh memory (see
/// `pixels`). Tried instead: the same work queued behind the reference equilibrium on
/// [`crate::beside`]'s thread as the steps start, at normal priority; the sheet's run took
/// a median 21.2 ms against 20.0 ms so (6 rounds of 20 runs each, `springnet run` with
/// plots and energy).
pub fn prepare_drawing() {
    let (threads, drawing) = (rayon::current_num_threads(), pixels::next_drawing());
    let _ = std::thread::Builder::new()
        .name("springnet-prepare".into())
        .spawn(move || {
            #[cfg(target_os = "linux")]
            // SAFETY: `sched_setscheduler` on the calling thread (0) with a valid
            // parameter; it changes only when the thread runs. A refusal leaves it as it
            // was, which is harmless.
            unsafe {
                let param = libc::sched_param { sched_priority: 0 };
                libc::sched_setscheduler(0, libc::SCHED_IDLE, &param);
            }
            pixels::prepare(threads, drawing);
        });
}

/// Registers the embedded font once.
fn ensure_font() {
    static FONT: std::sync::Once = std::sync::Once::new();
    FONT.call_once(|| {
        // The font is a fixed, valid file: failing here is a build defect, caught by the
        // plot tests.
        if plotters::style::register_font(canvas::FAMILY, FontStyle::Normal, canvas::FONT_BYTES)
            .is_err()
        {
            panic!("the embedded DejaVu Sans font is not a valid font file");
        }
    });
}

/// Something drawn the same way to a bitmap and to SVG.
pub(crate) trait Figure {
    /// Size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws onto `root`; `vector` is true for SVG (which thins out very large networks).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        vector: bool,
    ) -> Result<(), String>;
    /// Draws into the 8-bit RGB pixels `rgb` of a picture of [`size`](Self::size).
    fn draw_bitmap(&self, rgb: &mut [u8]) -> Result<(), String> {
        let root = canvas::Canvas::with_buffer(rgb, self.size()).into_drawing_area();
        self.draw(&root, false)?;
        root.present().map_err(drawing)
    }
    /// What [`draw`](Self::draw) left to springnet's own drawing, in the pixels of the
    /// picture `draw` drew last ([`scene`]).
    fn scene(&self) -> Option<scene::Scene> {
        None
    }
}

/// Turns a plotters error into text.
pub(crate) fn drawing<E: std::error::Error + Send + Sync>(
    error: DrawingAreaErrorKind<E>,
) -> String {
    error.to_string()
}

/// The name a picture is drawn under before [`swap_in`] puts it in place: `.tmp-NAME`
/// in the same folder (the extension kept: plotters picks the format from it).
pub(crate) fn staged(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!("{STAGED_PREFIX}{name}"))
}

const STAGED_PREFIX: &str = ".tmp-";

/// Whether `name` (a file name in `plots/`) is a picture's [`staged`] name.
pub(crate) fn is_staged_plot_file(name: &str) -> bool {
    name.strip_prefix(STAGED_PREFIX).is_some_and(is_plot_file)
}

/// Puts the pictures `files` (drawn under their [`staged`] names) in place, after
/// removing the pictures of earlier drawings in `dir` that `stale` names and that are
/// not redrawn (only files springnet recorded: a user's own file stays).
pub(crate) fn swap_in(
    dir: &Path,
    files: &[PathBuf],
    stale: impl Fn(&str) -> bool,
) -> Result<(), PlotError> {
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |e: std::io::Error| PlotError::Draw {
            path,
            message: e.to_string(),
        }
    };
    let theirs: Vec<String> = files
        .iter()
        .filter(|f| f.exists() && !crate::io::folder::is_recorded(f))
        .map(|f| format!("`{}`", f.display()))
        .collect();
    if !theirs.is_empty() {
        return Err(PlotError::Draw {
            path: dir.to_path_buf(),
            message: format!(
                "{} not written by springnet, and springnet overwrites only its own \
                 pictures: move {} away (or ask for other snapshot times)",
                theirs.join(", "),
                if theirs.len() == 1 { "it" } else { "them" }
            ),
        });
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name().to_string_lossy().into_owned();
            let old = stale(&name) && is_plot_file(&name) && !files.contains(&path);
            if old && crate::io::folder::is_recorded(&path) {
                crate::io::folder::remove_file(&path).map_err(failed(&path))?;
            }
        }
    }
    for file in files {
        crate::io::folder::replace(&staged(file), file).map_err(failed(file))?;
    }
    Ok(())
}

/// Removes the staged pictures a failed drawing left in `dir` (only springnet's).
pub(crate) fn discard_staged(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        let ours = is_staged_plot_file(&name);
        if ours && crate::io::folder::is_recorded(&path) {
            let _ = crate::io::folder::remove_file(&path);
        }
    }
}

/// [`swap_in`] the pictures of a drawing that worked, or [`discard_staged`] those of
/// one that failed: either way the folder holds one whole drawing.
pub(crate) fn conclude<T>(
    dir: &Path,
    drawn: Result<T, PlotError>,
    files: impl Fn(&T) -> &[PathBuf],
    stale: impl Fn(&str) -> bool,
) -> Result<T, PlotError> {
    let swapped = drawn.and_then(|done| {
        crate::interrupt::check().map_err(|_| PlotError::Interrupted)?;
        crate::interrupt::critical(|| swap_in(dir, files(&done), stale)).map(|()| done)
    });
    if swapped.is_err() {
        discard_staged(dir);
    }
    swapped
}

/// Draws `figure` as `dir/stem.png` and, with `svg`, `dir/stem.svg`, under their
/// [`staged`] names: [`swap_in`] puts them in place once the whole drawing is done.
/// Returns the final names.
pub(crate) fn save(
    figure: &impl Figure,
    dir: &Path,
    stem: &str,
    svg: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    crate::interrupt::check().map_err(|_| PlotError::Interrupted)?;
    ensure_font();
    crate::io::folder::create_dir(dir).map_err(|e| PlotError::Draw {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    let with_svg = svg;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| PlotError::Draw { path, message }
    };
    let (png_staged, svg_staged) = (staged(&png), staged(&svg));
    for path in [&png, &svg, &png_staged, &svg_staged] {
        crate::io::folder::refuse_link(path).map_err(|e| failed(path)(e.to_string()))?;
    }
    let written: &[&PathBuf] = if with_svg {
        &[&png_staged, &svg_staged]
    } else {
        &[&png_staged]
    };
    for path in written {
        // Never a user's file at a staged name: it would be drawn over and renamed away.
        crate::io::folder::record_own(path).map_err(|e| failed(path)(e.to_string()))?;
    }
    let size = figure.size();
    let mut rgb = Pixels::white(3 * size.0 as usize * size.1 as usize);
    figure.draw_bitmap(&mut rgb).map_err(failed(&png))?;
    if let Some(scene) = figure.scene() {
        scene.rasterise(&mut rgb, size.0);
    }
    write_png(&png_staged, &rgb, size).map_err(failed(&png))?;
    drop(rgb);
    if !with_svg {
        return Ok(vec![png]);
    }
    crate::interrupt::check().map_err(|_| PlotError::Interrupted)?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        figure.draw(&root, true).map_err(failed(&svg))?;
        root.present().map_err(drawing).map_err(failed(&svg))?;
    }
    let mut bytes = text.into_bytes();
    if let Some(scene) = figure.scene() {
        // The scene goes last, before the closing tag: over the grid, beside the key.
        let end = bytes
            .windows(6)
            .rposition(|w| w == b"</svg>")
            .unwrap_or(bytes.len());
        let tail = bytes.split_off(end);
        scene.write_svg(&mut bytes);
        bytes.extend_from_slice(&tail);
    }
    crate::io::folder::write(&svg_staged, &bytes).map_err(|e| failed(&svg)(e.to_string()))?;
    Ok(vec![png, svg])
}

/// A time for a file name or a message, to 12 significant digits: `0.15`, not the
/// `0.15000000000000002` of `0.6 / 4`, nor the `26.240000000000002` of 2624 steps of 0.01.
/// (Titles give the exact time.)
pub fn format_time(t: f64) -> String {
    let t = format!("{t:.11e}").parse::<f64>().unwrap_or(t);
    let plain = format!("{t}");
    // Huge and tiny times (1e300, 1e-300) would print hundreds of digits, a file name
    // no file system makes: they are named in exponent form (`shape_t1e300`).
    if plain.len() > 20 {
        format!("{t:e}")
    } else {
        plain
    }
}

/// Draws every plot of the run in `out_dir` (made from `network`) into `out_dir/plots/`:
/// `shape_t<T>`, `y_free_nodes` and, when `energy.csv` is there, `energy`.
pub fn plot_results(
    out_dir: &Path,
    network: &Network,
    settings: &PlotSettings,
) -> Result<PlotReport, PlotError> {
    draw_run(out_dir, network, settings, None, None)
}

/// [`plot_results`] for the process that just wrote the run: `record` is the summary it
/// wrote into `out_dir/summary.json`, which is then not read back (the final state makes
/// it the largest file of a short run: 10 M instructions for a 40 × 40 sheet, a tenth of
/// the drawing, all before the pictures can start), and `frames` the rows of its
/// `trajectory.csv` if it kept them ([`ScenarioRun::frames`]), which the file is then not
/// read back for either.
///
/// [`ScenarioRun::frames`]: crate::runner::ScenarioRun::frames
pub fn plot_written_run(
    out_dir: &Path,
    network: &Network,
    settings: &PlotSettings,
    record: &Summary,
    frames: Option<KeptFrames>,
) -> Result<PlotReport, PlotError> {
    draw_run(out_dir, network, settings, Some(record), frames)
}

fn draw_run(
    out_dir: &Path,
    network: &Network,
    settings: &PlotSettings,
    record: Option<&Summary>,
    frames: Option<KeptFrames>,
) -> Result<PlotReport, PlotError> {
    let start = std::time::Instant::now();
    crate::interrupt::enter(crate::interrupt::Phase::Plotting);
    // Never draw from files another process is writing (this process's run shares it).
    let _lock = crate::io::lock::OutputLock::acquire(out_dir)?;
    let dir = out_dir.join(PLOTS_DIR);
    // A process stuck in one picture after a signal drops the staged ones and ends.
    let _stuck = crate::interrupt::on_stuck({
        let (dir, out) = (dir.clone(), out_dir.display().to_string());
        move || {
            discard_staged(&dir);
            format!(
                "no picture was replaced (those of an earlier drawing, if any, are kept); draw \
                 them with `springnet plot {out}`"
            )
        }
    });
    let drawn = draw_results(out_dir, network, settings, record, frames);
    Pixels::release();
    if let Ok(report) = &drawn {
        if report.files.is_empty() && report.notes == [NO_FRAME_NOTE] {
            // Nothing drawn: the earlier pictures stay as they were (hostile trial 8: a
            // folder whose frames were torn off lost its snapshots and SVGs).
            let mut report = report.clone();
            report.dir = dir;
            report.wall_seconds = start.elapsed().as_secs_f64();
            return Ok(report);
        }
    }
    // Snapshots of earlier drawings may be at other times, and their SVGs may not be
    // redrawn: they would look current.
    let mut report = conclude(
        &dir,
        drawn,
        |r| &r.files,
        |name| {
            name.starts_with("shape_t") || (name.ends_with(".svg") && !name.starts_with("compare_"))
        },
    )?;
    report.dir = dir;
    report.wall_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

/// The note of a drawing from frame files with no complete frame.
const NO_FRAME_NOTE: &str = "no complete frame in the results: nothing to plot";

fn draw_results(
    out_dir: &Path,
    network: &Network,
    settings: &PlotSettings,
    record: Option<&Summary>,
    frames: Option<KeptFrames>,
) -> Result<PlotReport, PlotError> {
    let read;
    let record = match record {
        Some(record) => record,
        None => {
            read = Summary::read(out_dir)?;
            &read
        }
    };
    check_network(record, network)?;
    let dir = out_dir.join(PLOTS_DIR);
    if let Some(equilibrium) = &record.equilibrium {
        return static_shapes(record, equilibrium, network, &dir, settings.svg);
    }
    if record.method == crate::Method::Static {
        return Err(PlotError::Setting {
            key: "integrator.method",
            message: format!(
                "the static solve did not finish (status `{}`): there is no equilibrium to draw",
                record.status
            ),
        });
    }
    // The energy picture (with force_displacement) needs no frame: it is drawn while the
    // frame file is opened, then the snapshots and y(t) as separate tasks, so that an
    // idle thread takes whichever is left. Each picture is drawn whole by one thread, so
    // the files are the same for any thread count.
    let energy_pictures = || {
        let mut part = PlotReport::default();
        let energy = out_dir.join(ENERGY_FILE);
        if energy.exists() {
            let table = ResultTable::open_csv(&energy)?;
            let chart = energy_chart(record, &table, &mut part)?;
            part.files
                .extend(save(&chart, &dir, "energy", settings.svg)?);
        }
        force_displacement::draw(out_dir, network, record, &dir, settings.svg, &mut part)?;
        Ok::<_, PlotError>(part)
    };
    let frame_pictures = || {
        let trajectory = match frames.and_then(|kept| Trajectory::from_kept(out_dir, record, kept))
        {
            Some(kept) => kept,
            None => Trajectory::open(out_dir, record)?,
        };
        if trajectory.table.rows() == 0 {
            return Ok(None);
        }
        // The snapshots and y(t) both read the frames: parse them once where y(t) reads
        // every one of them anyway, and they are few (up to 2²⁰ numbers, 8 MB). (Not
        // where y(t) reads some: homework (b)'s 100,001 frames, parsed whole, took its
        // run 23 ms longer.)
        let table = &trajectory.table;
        if table.rows() <= series_budget(table.columns.len()) {
            table.keep_small(1 << 20);
        }
        let history = spring_history(out_dir, record, network);
        let drawing = Drawing {
            record,
            trajectory: &trajectory,
            network,
            history: &history,
            settings,
            dir: &dir,
        };
        let (shapes, series) = rayon::join(
            || {
                let mut part = PlotReport::default();
                drawing.snapshots(&mut part).map(|()| part)
            },
            || {
                let mut part = PlotReport::default();
                drawing.free_node_series(&mut part).map(|()| part)
            },
        );
        Ok::<_, PlotError>(Some((shapes?, series?)))
    };
    let (frames, energy) = rayon::join(frame_pictures, energy_pictures);
    let mut report = PlotReport::default();
    let Some((shapes, series)) = frames? else {
        // Nothing is drawn from a run with no complete frame: not its energy either.
        discard_staged(&dir);
        report.notes.push(NO_FRAME_NOTE.into());
        return Ok(report);
    };
    for part in [shapes, series, energy?] {
        report.files.extend(part.files);
        for note in part.notes {
            // y(t) and the energy each thin their frames alike: one note, not two.
            if !report.notes.contains(&note) {
                report.notes.push(note);
            }
        }
    }
    Ok(report)
}

/// How the springs of the run in `out_dir` changed: its actuators (from its resolved
/// scenario) and its breaks (from its summary). A run whose actuators cannot be read back
/// is drawn with its springs as loaded.
pub(crate) fn spring_history(out_dir: &Path, record: &Summary, network: &Network) -> SpringHistory {
    let actuators = crate::io::run_dir::read_resolved(out_dir)
        .ok()
        .flatten()
        .map(|scenario| scenario.actuator)
        .unwrap_or_default();
    let broken = record.broken.clone().unwrap_or_default();
    SpringHistory::new(network, &actuators, broken.clone())
        .or_else(|_| SpringHistory::new(network, &[], broken))
        .unwrap_or_default()
}

/// The obstacles of the run in `out_dir` (from its resolved scenario), to draw with the
/// network; none when the scenario cannot be read back.
pub(crate) fn obstacles(
    out_dir: &Path,
    network: &Network,
) -> Vec<crate::physics::contact::Obstacle> {
    crate::io::run_dir::read_resolved(out_dir)
        .ok()
        .flatten()
        .and_then(|scenario| crate::io::obstacles::contact_for(&scenario, network).ok())
        .flatten()
        .map(|contact| contact.obstacles().to_vec())
        .unwrap_or_default()
}

/// The output folder of the plots folder `plots_dir`.
fn out_dir_of(plots_dir: &Path) -> &Path {
    plots_dir.parent().unwrap_or(plots_dir)
}

/// Whether `name` is a file springnet's plots write into `plots/`.
pub(crate) fn is_plot_file(name: &str) -> bool {
    let stem = match name
        .strip_suffix(".png")
        .or_else(|| name.strip_suffix(".svg"))
    {
        Some(stem) => stem,
        None => return false,
    };
    stem.starts_with("shape_t")
        || stem.starts_with("compare_")
        || stem == "shape_equilibrium"
        || stem == "y_free_nodes"
        || stem == "energy"
        || stem == "force_displacement"
}

/// A static run: `shape_t0` (the initial shape) and `shape_equilibrium`, on shared axes.
fn static_shapes(
    record: &Summary,
    equilibrium: &crate::io::output::EquilibriumSummary,
    network: &Network,
    dir: &Path,
    svg: bool,
) -> Result<PlotReport, PlotError> {
    let positions: Vec<f64> = equilibrium.positions.iter().flatten().copied().collect();
    if positions.len() != network.dof_count() {
        return Err(PlotError::Setting {
            key: "scenario",
            message: format!(
                "summary.json's equilibrium has {} coordinates, the network {}",
                positions.len(),
                network.dof_count()
            ),
        });
    }
    let initial = network.initial_positions();
    let mut view = ShapeView::fit_around(
        network,
        [initial, positions.as_slice()],
        obstacles(out_dir_of(dir), network),
        900,
    );
    // Each picture's colours on the scale of its own strains: a pre-tensioned start
    // (tensegrity cables at ε = 0.25) would saturate on the equilibrium's (±0.009), and
    // the equilibrium would grey out on the start's.
    let mut start = view.clone();
    start.set_strains(StrainRange::of(network, initial));
    view.set_strains(StrainRange::of(network, &positions));
    let mut report = PlotReport::default();
    let title = format!("{}: initial shape, t = 0", record.name);
    report.files.extend(save(
        &start.figure(network, initial, title),
        dir,
        "shape_t0",
        svg,
    )?);
    let title = format!(
        "{}: static equilibrium (residual {:.1e} N)",
        record.name, equilibrium.residual_norm
    );
    report.files.extend(save(
        &view.figure(network, &positions, title),
        dir,
        "shape_equilibrium",
        svg,
    )?);
    Ok(report)
}

/// The results must be of this network.
fn check_network(record: &Summary, network: &Network) -> Result<(), PlotError> {
    if record.nodes != network.node_count() || record.dim != network.dim() {
        return Err(PlotError::Setting {
            key: "scenario",
            message: format!(
                "the results are of a {}D network of {} nodes, the scenario's is {}D with {}: \
                 give the scenario that made them (--scenario)",
                record.dim,
                record.nodes,
                network.dim(),
                network.node_count()
            ),
        });
    }
    Ok(())
}

/// The snapshot times asked for, or [`DEFAULT_SNAPSHOTS`] spread over the kept frames.
fn snapshot_times(settings: &PlotSettings, times: &[f64]) -> Vec<f64> {
    match &settings.snapshots {
        Some(list) => list.clone(),
        None => {
            let (first, last) = (times[0], times[times.len() - 1]);
            let n = DEFAULT_SNAPSHOTS.min(times.len());
            (0..n)
                .map(|i| {
                    if n == 1 {
                        first
                    } else {
                        first + (last - first) * i as f64 / (n - 1) as f64
                    }
                })
                .collect()
        }
    }
}

/// One snapshot: the time asked for and the frame that shows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// The time asked for (s).
    pub asked: f64,
    /// The nearest kept frame.
    pub row: usize,
    /// Its exact time (s).
    pub time: f64,
}

/// The frame of each time in `asked` (nearest kept time), in the order asked.
pub fn select_snapshots(times: &[f64], asked: &[f64]) -> Vec<Snapshot> {
    asked
        .iter()
        .map(|&t| {
            let row = nearest_row(times, t);
            Snapshot {
                asked: t,
                row,
                time: times[row],
            }
        })
        .collect()
}

/// Colours of lines, one per series (Tableau 10).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The largest gap between kept times (s), 0 for one frame.
fn frame_spacing(times: &[f64]) -> f64 {
    times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
}

/// Rows for a time series of `values_per_row` values: all, or an even spread within
/// [`MAX_SERIES_FRAMES`] and [`SERIES_VALUE_BUDGET`].
pub(crate) fn series_rows_within_budget(rows: usize, values_per_row: usize) -> Vec<usize> {
    spread_rows(rows, series_budget(values_per_row))
}

fn series_budget(values_per_row: usize) -> usize {
    (SERIES_VALUE_BUDGET / values_per_row.max(1)).clamp(200, MAX_SERIES_FRAMES)
}

/// [`series_rows_within_budget`], with a note when frames are left out.
fn series_rows(rows: usize, values_per_row: usize, report: &mut PlotReport) -> Vec<usize> {
    let budget = series_budget(values_per_row);
    if rows > budget {
        report.notes.push(format!(
            "time-series plots use {budget} of the {rows} frames, spread evenly"
        ));
    }
    spread_rows(rows, budget)
}

/// What the plots of one run are drawn from.
struct Drawing<'a> {
    record: &'a Summary,
    trajectory: &'a Trajectory,
    network: &'a Network,
    /// The springs at each time (actuated rest lengths, breaks).
    history: &'a SpringHistory,
    settings: &'a PlotSettings,
    /// `plots/`.
    dir: &'a Path,
}

impl Drawing<'_> {
    fn snapshots(&self, report: &mut PlotReport) -> Result<(), PlotError> {
        let Drawing {
            record,
            trajectory,
            network,
            history,
            settings,
            dir,
        } = *self;
        if !trajectory.has_every_node(network.node_count()) {
            report.notes.push(
                "the frame files hold only some nodes ([output] nodes): no shape snapshots".into(),
            );
            return Ok(());
        }
        let times = &trajectory.table.times;
        let picked = select_snapshots(times, &snapshot_times(settings, times));
        let mut rows: Vec<usize> = picked.iter().map(|s| s.row).collect();
        rows.sort_unstable();
        rows.dedup();
        let mut frames: Vec<(usize, Vec<f64>)> = Vec::with_capacity(rows.len());
        trajectory.table.visit(&rows, |row, values| {
            frames.push((row, values[1..].to_vec()));
            Ok(())
        })?;
        let mut view = ShapeView::fit_around(
            network,
            frames.iter().map(|(_, p)| p.as_slice()),
            obstacles(out_dir_of(dir), network),
            900,
        );
        if !history.is_empty() {
            // Strains against each frame's rest lengths, its broken springs left out.
            view.set_strains(
                frames
                    .iter()
                    .map(|(row, p)| StrainRange::of(&history.network_at(network, times[*row]), p))
                    .fold(StrainRange::default(), StrainRange::merge),
            );
        }
        if view.strain_saturated {
            report.notes.push(format!(
                "strain colours: a few springs are over 2× more strained than the rest; the \
                 colour scale ends at the {}th percentile of |ε| ({:.3e}), beyond it the end \
                 colours (the key says ≥)",
                (100.0 * STRAIN_QUANTILE).round(),
                view.strain_scale
            ));
        }
        let spacing = frame_spacing(times);
        let mut pictures = Vec::with_capacity(picked.len());
        for snapshot in &picked {
            let off_by = (snapshot.time - snapshot.asked).abs();
            let (first, last) = (times[0], times[times.len() - 1]);
            let outside = off_by > 0.5 * spacing * (1.0 + 1e-9);
            if outside {
                // Times to 12 digits, as the stems: 1.4, not 1.4000000000000001.
                report.notes.push(format!(
                    "snapshot t = {} s is outside the run's kept times [{}, {}] s: drew the \
                     nearest frame, t = {} s",
                    format_time(snapshot.asked),
                    format_time(first),
                    format_time(last),
                    format_time(snapshot.time)
                ));
            } else if record.dt > 0.0 && off_by > 0.5 * record.dt * (1.0 + 1e-9) {
                report.notes.push(format!(
                    "snapshot t = {} s: the nearest kept frame is t = {} s, since the run kept \
                     one step in {} (a smaller [output] every keeps the step at {} s)",
                    format_time(snapshot.asked),
                    format_time(snapshot.time),
                    record.output_every,
                    format_time(snapshot.asked)
                ));
            }
            // Frames are counted from 0, as the rows of the frame files: "frame 1000 of
            // 1000" read as the 1000th of 1000.
            // A time outside the run says so in the picture too, not only on the console
            // (newcomer trial 26: `shape_t10` and `shape_t100` showed the same last frame).
            let beyond = match (outside, snapshot.asked > last) {
                (false, _) => String::new(),
                (true, true) => format!(
                    ", after the run's end (t = {} s asked)",
                    format_time(snapshot.asked)
                ),
                (true, false) => format!(
                    ", before the run's first frame (t = {} s asked)",
                    format_time(snapshot.asked)
                ),
            };
            let title = format!(
                "{}, {}: t = {} s (frame {} of frames 0–{}){beyond}",
                record.name,
                record.method,
                snapshot.time,
                snapshot.row,
                times.len() - 1
            );
            let stem = format!("shape_t{}", format_time(snapshot.asked));
            pictures.push((snapshot, title, stem));
        }
        if settings.svg {
            if let Some(note) = view
                .figure(network, network.initial_positions(), String::new())
                .svg_note()
            {
                report.notes.push(note);
            }
        }
        // The snapshots share their axes and key: one frame, drawn once, under each title.
        let cache = shape::FrameCache::default();
        let drawn: Vec<Vec<PathBuf>> = pictures
            .par_iter()
            .map(|(snapshot, title, stem)| {
                let positions = &frames
                    .iter()
                    .find(|(row, _)| *row == snapshot.row)
                    .expect("every picked row was read")
                    .1;
                let at = history.network_at(network, snapshot.time);
                let figure = view
                    .figure(&at, positions, title.clone())
                    .with_cache(&cache);
                save(&figure, dir, stem, settings.svg)
            })
            .collect::<Result<_, _>>()?;
        report.files.extend(drawn.into_iter().flatten());
        Ok(())
    }

    fn free_node_series(&self, report: &mut PlotReport) -> Result<(), PlotError> {
        let Drawing {
            record,
            trajectory,
            network,
            dir,
            ..
        } = *self;
        let dim = trajectory.dim;
        let axis = dim - 1; // y in 2D, z in 3D
        let axis_name = ["x", "y", "z"][axis];
        let fixed = network.fixed_nodes();
        // Column of each node's vertical coordinate.
        let chosen = self.chosen_nodes(axis)?;
        let rows = series_rows(
            trajectory.table.rows(),
            trajectory.table.columns.len(),
            report,
        );
        let chart = match chosen {
            Some(nodes) => self.node_lines(&nodes, &rows, axis)?,
            None => {
                // Many nodes span the whole network in y; their displacements from the
                // initial positions show the motion.
                let initial = network.initial_positions();
                // The `k`-th node of the file is in its `k`-th group of columns (a search
                // per node was quadratic: 0.5 ms for 1,600 nodes, seconds for 10⁵).
                let (columns, start): (Vec<usize>, Vec<f64>) = (trajectory.nodes.iter())
                    .enumerate()
                    .filter(|&(_, &n)| !fixed[n])
                    .map(|(k, &n)| (1 + k * dim + axis, initial[n * dim + axis]))
                    .unzip();
                let (mut lower, mut upper, mut mean) = (Vec::new(), Vec::new(), Vec::new());
                trajectory.table.visit(&rows, |_, values| {
                    let (mut lo, mut hi, mut sum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
                    for (&c, y0) in columns.iter().zip(&start) {
                        let moved = values[c] - y0;
                        lo = lo.min(moved);
                        hi = hi.max(moved);
                        sum += moved;
                    }
                    lower.push((values[0], lo));
                    upper.push((values[0], hi));
                    mean.push((values[0], sum / columns.len() as f64));
                    Ok(())
                })?;
                report.notes.push(format!(
                    "{} free nodes: y_free_nodes shows the range and mean of their displacement \
                     {axis_name} − {axis_name}(0); name up to {MAX_NODE_LINES} with [output] \
                     plot_nodes = [...] to see single nodes",
                    columns.len()
                ));
                LineChart {
                    title: format!(
                        "{}, {}: {axis_name}(t) − {axis_name}(0) of {} free nodes",
                        record.name,
                        record.method,
                        columns.len()
                    ),
                    x_label: "t (s)".into(),
                    y_label: format!("{axis_name} − {axis_name}(0) (m)"),
                    lines: vec![Line {
                        label: Some("mean".into()),
                        color: PALETTE[0],
                        points: mean,
                        dashed: false,
                        clipped: None,
                    }],
                    band: Some(chart::Band {
                        label: "lowest to highest".into(),
                        color: PALETTE[0],
                        lower,
                        upper,
                    }),
                }
            }
        };
        report
            .files
            .extend(save(&chart, dir, "y_free_nodes", self.settings.svg)?);
        Ok(())
    }

    /// The nodes `plot_nodes` names (each must be in the results), or every free node in
    /// the results if there are at most [`MAX_NODE_LINES`]; `None`: draw their envelope.
    fn chosen_nodes(&self, axis: usize) -> Result<Option<Vec<usize>>, PlotError> {
        let Drawing {
            trajectory,
            network,
            settings,
            ..
        } = *self;
        let fixed = network.fixed_nodes();
        let column_of = |node: usize| trajectory.column(node, axis);
        Ok(match &settings.plot_nodes {
            Some(nodes) => {
                for &node in nodes {
                    if column_of(node).is_none() {
                        return Err(PlotError::Setting {
                            key: "output.plot_nodes",
                            message: format!(
                                "node {node} is not in the results (the network has {} nodes{})",
                                network.node_count(),
                                if trajectory.has_every_node(network.node_count()) {
                                    ""
                                } else {
                                    "; the frame files hold only [output] nodes"
                                }
                            ),
                        });
                    }
                }
                Some(nodes.clone())
            }
            None => {
                let free: Vec<usize> = trajectory
                    .nodes
                    .iter()
                    .copied()
                    .filter(|&n| !fixed[n])
                    .collect();
                (free.len() <= MAX_NODE_LINES).then_some(free)
            }
        })
    }

    /// One line of y(t) (3D: z(t)) per node in `nodes`, over the frames `rows`.
    fn node_lines(
        &self,
        nodes: &[usize],
        rows: &[usize],
        axis: usize,
    ) -> Result<LineChart, PlotError> {
        let Drawing {
            record, trajectory, ..
        } = *self;
        let axis_name = ["x", "y", "z"][axis];
        let column_of = |node: usize| trajectory.column(node, axis);
        let title_axis = format!("{axis_name} (m)");
        let columns: Vec<usize> = nodes.iter().filter_map(|&n| column_of(n)).collect();
        let mut lines: Vec<Line> = nodes
            .iter()
            .enumerate()
            .map(|(k, n)| Line {
                label: (nodes.len() <= MAX_NODE_LINES).then(|| format!("node {n}")),
                color: PALETTE[k % PALETTE.len()],
                points: Vec::with_capacity(rows.len()),
                dashed: false,
                clipped: None,
            })
            .collect();
        trajectory.table.visit(rows, |_, values| {
            for (line, &c) in lines.iter_mut().zip(&columns) {
                line.points.push((values[0], values[c]));
            }
            Ok(())
        })?;
        Ok(LineChart {
            title: format!(
                "{}, {}: {axis_name}(t) of {} node{}",
                record.name,
                record.method,
                nodes.len(),
                if nodes.len() == 1 { "" } else { "s" }
            ),
            x_label: "t (s)".into(),
            y_label: title_axis,
            lines,
            band: None,
        })
    }
}

fn energy_chart(
    record: &Summary,
    table: &ResultTable,
    report: &mut PlotReport,
) -> Result<LineChart, PlotError> {
    let rows = series_rows(table.rows(), table.columns.len(), report);
    let names: Vec<String> = table.columns[1..].to_vec();
    let mut lines: Vec<Line> = names
        .iter()
        .enumerate()
        .map(|(k, name)| Line {
            label: Some(if name == "dissipated" {
                "dissipated by damping".into()
            } else {
                name.clone()
            }),
            color: match name.as_str() {
                "total" => RGBColor(0, 0, 0),
                _ => PALETTE[k % PALETTE.len()],
            },
            points: Vec::with_capacity(rows.len()),
            dashed: name == "dissipated",
            clipped: None,
        })
        .collect();
    table.visit(&rows, |_, values| {
        for (line, &value) in lines.iter_mut().zip(&values[1..]) {
            line.points.push((values[0], value));
        }
        Ok(())
    })?;
    Ok(LineChart {
        title: format!("{}, {}: energy", record.name, record.method),
        x_label: "t (s)".into(),
        y_label: "energy (J)".into(),
        lines,
        band: None,
    })
}
