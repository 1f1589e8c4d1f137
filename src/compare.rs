//! `springnet compare`: one scenario run with several methods (each at its own Δt, if
//! asked), side by side: a table of cost, energy behaviour and distance from the finest
//! run, and overlay plots of y(t) and of the total energy.
//!
//! The reference of the distances is the run with the smallest Δt; among equal Δt, the
//! higher-order method (Newmark-β with γ = ½ and Verlet are second order, the others first
//! order). A run whose times are not on the reference's grid is compared with the
//! reference interpolated linearly in time, which adds an error of order
//! `Δt_ref² · max|ẍ| / 8`.

use crate::integrate::Method;
use crate::io::output::RunStatus;
use crate::io::results::{ResultsError, RunResults, Trajectory};
use crate::io::scenario::{Scenario, TimeSettings};
use crate::plot::{self, PlotError};
use crate::runner::{run_scenario_with, Failure, RunControl, RunnerError};
use crate::simulate::RunError;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// One run of a comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// The method.
    pub method: Method,
    /// Its time step (s).
    pub dt: f64,
}

impl Entry {
    /// `method_dt<Δt>`: the run's folder and its name in the table.
    pub fn label(&self) -> String {
        // `0.001` as written, but `1e-300` short (its 300 digits named a folder).
        let plain = format!("{}", self.dt);
        match plain.len() > 20 {
            true => format!("{}_dt{:?}", self.method, self.dt),
            false => format!("{}_dt{plain}", self.method),
        }
    }

    /// Order of accuracy, to pick the reference among runs of equal Δt.
    fn order(&self, scenario: &Scenario) -> u32 {
        match self.method {
            Method::Newmark if scenario.integrator.gamma == 0.5 => 2,
            Method::Verlet => 2,
            _ => 1,
        }
    }
}

/// One row of the comparison table.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Row {
    /// The method.
    pub method: String,
    /// Time step (s).
    pub dt: f64,
    /// Steps taken.
    pub steps: usize,
    /// Newton iterations over the run (0 for explicit methods).
    pub newton_iterations: usize,
    /// Wall-clock time of the time loop (s).
    pub wall_seconds: f64,
    /// `(E_end + dissipated − E₀)/(E₀ − E_eq)`, as in `summary.json`.
    pub energy_drift: Option<f64>,
    /// `(E₀ − E_end)/(E₀ − E_eq)`, as in `summary.json`.
    pub energy_lost_fraction: Option<f64>,
    /// Largest distance of any node from where the reference run has it at the same time
    /// (m), over the frames this run kept; 0 for the reference.
    pub max_deviation: Option<f64>,
    /// `completed`, or what stopped the run and when (`diverged at t = 26.24 s`).
    pub status: String,
    /// The whole error, when the run stopped early.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The run's output folder.
    pub out_dir: PathBuf,
}

/// What [`compare`] made.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// One row per entry, in the order given.
    pub rows: Vec<Row>,
    /// The label of the reference run.
    pub reference: String,
    /// `compare.csv`, `compare.json` and the overlay plots.
    pub files: Vec<PathBuf>,
}

impl std::fmt::Display for Comparison {
    /// The table, what its columns mean, and the files written.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", table(&self.rows, &self.reference))?;
        writeln!(
            f,
            "\nmax dev: largest node distance from the reference run ({}) at the same times.",
            self.reference
        )?;
        writeln!(
            f,
            "drift: (E_end + dissipated − E₀)/(E₀ − E_eq); lost: (E₀ − E_end)/(E₀ − E_eq)."
        )?;
        let files: Vec<String> = self.files.iter().map(|f| f.display().to_string()).collect();
        writeln!(f, "wrote {}", files.join(", "))
    }
}

/// The runs of a comparison: `methods` paired with `dts` (one for all, or one per
/// method; `None`: the scenario's `default_dt` for all).
pub fn entries(
    methods: &[Method],
    dts: Option<&[f64]>,
    default_dt: f64,
) -> Result<Vec<Entry>, CompareError> {
    let dts: Vec<f64> = match dts {
        None => vec![default_dt; methods.len()],
        Some([dt]) => vec![*dt; methods.len()],
        Some(list) if list.len() == methods.len() => list.to_vec(),
        Some(list) => {
            return Err(CompareError::Invalid(format!(
                "--dt has {} values for {} methods: give one for all, or one per method",
                list.len(),
                methods.len()
            )))
        }
    };
    Ok(methods
        .iter()
        .zip(dts)
        .map(|(&method, dt)| Entry { method, dt })
        .collect())
}

/// Why a comparison could not be made.
#[derive(Debug, Error)]
pub enum CompareError {
    /// A run could not start.
    #[error("{label}: {source}")]
    Run {
        /// The entry's label.
        label: String,
        /// Why.
        source: RunnerError,
    },
    /// Results could not be read back.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// The overlay plots could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The entries do not make a comparison.
    #[error("{0}")]
    Invalid(String),
    /// A table file could not be written.
    #[error("cannot write `{}`: {source}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Runs `scenario` once per entry into `out_dir/<label>/`, then writes `compare.csv`,
/// `compare.json` and the overlays `plots/compare_y_node<N>` and `plots/compare_energy`.
/// `on_done` is told each row as its run ends.
pub fn compare(
    scenario: &Scenario,
    entries: &[Entry],
    out_dir: &Path,
    control: &RunControl<'_>,
    mut on_done: impl FnMut(&Row),
) -> Result<Comparison, CompareError> {
    if entries.is_empty() {
        return Err(CompareError::Invalid("give at least one method".into()));
    }
    if let Some(e) = entries.iter().find(|e| e.method == Method::Static) {
        return Err(CompareError::Invalid(format!(
            "`{}` has no time steps to compare; compare time integrators",
            e.method
        )));
    }
    let mut labels: Vec<String> = entries.iter().map(Entry::label).collect();
    labels.sort();
    if let Some(w) = labels.windows(2).find(|w| w[0] == w[1]) {
        return Err(CompareError::Invalid(format!(
            "`{}` is listed twice: give each method a different --dt",
            w[0]
        )));
    }
    let reference = entries
        .iter()
        .min_by(|a, b| {
            a.dt.total_cmp(&b.dt)
                .then(b.order(scenario).cmp(&a.order(scenario)))
        })
        .expect("entries is not empty");
    let runs: Vec<Scenario> = entries
        .iter()
        .map(|entry| {
            let mut run = scenario.clone();
            run.integrator.method = entry.method;
            run.time = Some(TimeSettings {
                dt: entry.dt,
                end: scenario.t_end(),
            });
            // The step is `--dt`'s: an error about it names the flag, not the file's
            // line of the `dt` it replaced (hostile trial 12).
            run.set_by_flags.retain(|set| set.key != "time.dt");
            run.set_by_flags.push(crate::io::scenario::SetByFlag {
                key: "time.dt",
                flag: format!(
                    "--dt {}",
                    crate::io::scenario::flag_value(&entry.dt).unwrap_or_default()
                ),
            });
            run.output.plots = false;
            run.output.animation = false;
            run
        })
        .collect();
    // Every run's settings are checked before any runs (an explicit method refuses
    // obstacles): a refusal does not wait for the runs before it.
    for (entry, run) in entries.iter().zip(&runs) {
        run.validate().map_err(|source| CompareError::Run {
            label: entry.label(),
            source: source.into(),
        })?;
    }
    // One writer per folder: each run also locks its own subfolder.
    let _lock = crate::io::lock::OutputLock::acquire(out_dir)
        .map_err(|e| CompareError::Invalid(e.to_string()))?;
    claim_folder(out_dir, control.force)?;
    let mut rows = Vec::with_capacity(entries.len());
    let mut network = None;
    let mut diverged = Vec::with_capacity(entries.len());
    for (entry, run) in entries.iter().zip(&runs) {
        let dir = out_dir.join(entry.label());
        let result = run_scenario_with(run, &dir, control).map_err(|source| CompareError::Run {
            label: entry.label(),
            source,
        })?;
        let s = &result.summary;
        let row = Row {
            method: s.method.to_string(),
            dt: s.dt,
            steps: s.steps,
            newton_iterations: s.newton_iterations.total,
            wall_seconds: s.wall_seconds,
            energy_drift: s.energy_drift,
            energy_lost_fraction: s.energy_lost_fraction,
            max_deviation: None,
            status: short_status(&result.error, s.status, s.final_state.t),
            error: result.error.as_ref().map(ToString::to_string),
            out_dir: dir,
        };
        on_done(&row);
        let is_diverged = matches!(result.error, Some(Failure::Run(RunError::Diverged(_))));
        diverged.push(is_diverged.then(|| row.status.clone()));
        rows.push(row);
        network = Some(result.network);
    }
    let network = network.expect("at least one run");

    let reference_dir = out_dir.join(reference.label());
    let reference_frames = RunResults::open(&reference_dir)?.trajectory;
    let all: Vec<usize> = (0..reference_frames.table.rows()).collect();
    let mut reference_rows: Vec<Vec<f64>> = Vec::with_capacity(all.len());
    reference_frames.table.visit(&all, |_, values| {
        reference_rows.push(values.to_vec());
        Ok(())
    })?;
    for row in &mut rows {
        row.max_deviation = max_deviation(&row.out_dir, &reference_frames, &reference_rows)?;
    }
    let files = write_outputs(
        scenario,
        &network,
        entries,
        &rows,
        &diverged,
        &reference.label(),
        out_dir,
    )?;
    record_written(out_dir, &files)?;
    Ok(Comparison {
        rows,
        reference: reference.label(),
        files,
    })
}

/// `completed`, or what stopped the run and when, in a few words.
fn short_status(error: &Option<Failure>, status: RunStatus, t: f64) -> String {
    match error {
        None => status.to_string(),
        Some(Failure::Run(RunError::Diverged(d))) => {
            format!("diverged at t = {} s", plot::format_time(d.time))
        }
        Some(Failure::Run(RunError::Step { time, .. })) => {
            format!("Newton failed after t = {} s", plot::format_time(*time))
        }
        Some(Failure::Run(RunError::Interrupted { time, .. })) => {
            format!("interrupted at t = {} s", plot::format_time(*time))
        }
        Some(_) => format!("{status} at t = {} s", plot::format_time(t)),
    }
}

/// Largest node distance of the run in `dir` from the reference over the times both
/// cover; `None` when they share no time.
fn max_deviation(
    dir: &Path,
    reference: &Trajectory,
    reference_rows: &[Vec<f64>],
) -> Result<Option<f64>, ResultsError> {
    let frames = RunResults::open(dir)?.trajectory;
    if frames.nodes != reference.nodes || reference_rows.is_empty() {
        return Ok(None);
    }
    let times = &reference.table.times;
    let (first, last) = (times[0], times[times.len() - 1]);
    let slack = 1e-9 * last.abs().max(1.0);
    let dim = frames.dim;
    let mut worst: Option<f64> = None;
    let all: Vec<usize> = (0..frames.table.rows()).collect();
    let mut interpolated = vec![0.0; reference_rows[0].len()];
    frames.table.visit(&all, |_, values| {
        let t = values[0];
        if t < first - slack || t > last + slack {
            return Ok(());
        }
        // The reference at t: exact on its grid, else linear between its two frames.
        let after = times
            .partition_point(|&time| time < t - slack)
            .min(times.len() - 1);
        let exact = (times[after] - t).abs() <= slack;
        let at = if exact || after == 0 {
            &reference_rows[after][..]
        } else {
            let (a, b) = (&reference_rows[after - 1], &reference_rows[after]);
            let w = (t - times[after - 1]) / (times[after] - times[after - 1]);
            for (k, v) in interpolated.iter_mut().enumerate() {
                *v = a[k] + w * (b[k] - a[k]);
            }
            &interpolated[..]
        };
        for (node, reference_node) in values[1..].chunks_exact(dim).zip(at[1..].chunks_exact(dim)) {
            let distance = node
                .iter()
                .zip(reference_node)
                .map(|(x, r)| (x - r) * (x - r))
                .sum::<f64>()
                .sqrt();
            worst = Some(worst.map_or(distance, |w: f64| w.max(distance)));
        }
        Ok(())
    })?;
    Ok(worst)
}

/// The table as text: one line per run, aligned.
pub fn table(rows: &[Row], reference: &str) -> String {
    // "-0.00 %" for a drift of -1e-14 read as a sign (hostile trial 10, D4).
    let percent = |x: Option<f64>| {
        x.map_or("—".to_string(), |v| match format!("{:.2}", 100.0 * v) {
            zero if zero == "-0.00" => "0.00 %".to_string(),
            shown => format!("{shown} %"),
        })
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<17} {:>8} {:>7} {:>7} {:>9} {:>12} {:>12} {:>12}  status",
        "method", "dt (s)", "steps", "Newton", "wall (ms)", "drift", "lost", "max dev (m)"
    );
    for r in rows {
        let label = format!("{}_dt{}", r.method, r.dt);
        let _ = writeln!(
            out,
            "{:<17} {:>8} {:>7} {:>7} {:>9.1} {:>12} {:>12} {:>12}  {}{}",
            r.method,
            r.dt,
            r.steps,
            r.newton_iterations,
            1e3 * r.wall_seconds,
            percent(r.energy_drift),
            percent(r.energy_lost_fraction),
            r.max_deviation
                .map_or("—".to_string(), |d| format!("{d:.3e}")),
            r.status,
            if label == reference {
                " (reference)"
            } else {
                ""
            }
        );
    }
    out
}

/// Refuses `out_dir` where `compare.csv`, `compare.json` or a `plots/compare_*` file is
/// there but was not written by springnet (not in the folder's manifest), unless `force`,
/// or where one of them is a symbolic link; records them in the manifest.
fn claim_folder(out_dir: &Path, force: bool) -> Result<(), CompareError> {
    let mut names = vec!["compare.csv".to_string(), "compare.json".to_string()];
    let plots = out_dir.join(plot::PLOTS_DIR);
    crate::io::folder::refuse_link(&plots).map_err(|source| CompareError::Output {
        path: plots.clone(),
        source,
    })?;
    if let Ok(entries) = std::fs::read_dir(&plots) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.starts_with("compare_") {
                names.push(format!("{}/{name}", plot::PLOTS_DIR));
            }
        }
    }
    crate::io::folder::claim(out_dir, &names, force)
        .map(drop)
        .map_err(CompareError::Invalid)
}

/// Adds the files compare wrote to `out_dir`'s manifest.
fn record_written(out_dir: &Path, files: &[PathBuf]) -> Result<(), CompareError> {
    let path = out_dir.join(crate::io::folder::MANIFEST_FILE);
    let output = |source| CompareError::Output {
        path: path.clone(),
        source,
    };
    let mut manifest = crate::io::folder::Manifest::read(out_dir).map_err(output)?;
    for file in files {
        if let Ok(relative) = file.strip_prefix(out_dir) {
            manifest.add(&relative.to_string_lossy().replace('\\', "/"));
        }
    }
    manifest.write(out_dir).map_err(output)
}

fn write_outputs(
    scenario: &Scenario,
    network: &crate::network::Network,
    entries: &[Entry],
    rows: &[Row],
    diverged: &[Option<String>],
    reference: &str,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, CompareError> {
    let write = |name: &str, text: String| -> Result<PathBuf, CompareError> {
        let path = out_dir.join(name);
        crate::io::folder::write(&path, text).map_err(|source| CompareError::Output {
            path: path.clone(),
            source,
        })?;
        Ok(path)
    };
    let mut csv = String::from(
        "method,dt,steps,newton_iterations,wall_seconds,energy_drift,energy_lost_fraction,max_deviation,status\n",
    );
    let cell = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:?}"));
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{:?},{},{},{:?},{},{},{},\"{}\"",
            r.method,
            r.dt,
            r.steps,
            r.newton_iterations,
            r.wall_seconds,
            cell(r.energy_drift),
            cell(r.energy_lost_fraction),
            cell(r.max_deviation),
            r.status.replace('"', "'")
        );
    }
    let mut files = vec![write("compare.csv", csv)?];
    let json = serde_json::json!({ "reference": reference, "rows": rows });
    files.push(write(
        "compare.json",
        serde_json::to_string_pretty(&json).unwrap_or_default() + "\n",
    )?);

    // A diverged run's blow-up does not set the axes (it would flatten the others).
    let runs: Vec<plot::OverlayRun> = entries
        .iter()
        .zip(diverged)
        .map(|(e, diverged)| plot::OverlayRun {
            dir: out_dir.join(e.label()),
            label: if e.label() == reference {
                format!("{} Δt = {} s (reference)", e.method, e.dt)
            } else {
                format!("{} Δt = {} s", e.method, e.dt)
            },
            diverged: diverged.clone(),
        })
        .collect();
    files.extend(plot::overlay_runs(
        &runs,
        network,
        scenario.output.plot_nodes.as_deref(),
        &scenario.name,
        &out_dir.join(plot::PLOTS_DIR),
    )?);
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_percentage_that_rounds_to_zero_reads_0_00_not_minus_0_00() {
        let row = |drift: f64| Row {
            method: "newmark".into(),
            dt: 0.01,
            steps: 3,
            newton_iterations: 3,
            wall_seconds: 0.001,
            energy_drift: Some(drift),
            energy_lost_fraction: Some(-drift),
            max_deviation: Some(0.0),
            status: "completed".into(),
            error: None,
            out_dir: PathBuf::from("out"),
        };
        // A drift of -1.47e-14 (hostile trial 10, D4), and a real one of -0.5 %.
        let text = table(&[row(-1.47e-14), row(-0.005)], "newmark_dt0.01");
        assert!(!text.contains("-0.00 %"), "{text}");
        assert_eq!(text.matches(" 0.00 %").count(), 2, "{text}");
        assert!(
            text.contains("-0.50 %") && text.contains(" 0.50 %"),
            "{text}"
        );
    }
}
