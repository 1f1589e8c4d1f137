//! Overlays of several runs of one network: y(t) (3D: z(t)) of a few nodes and the total
//! energy, one line per run (what `springnet compare` draws).

use super::{save, series_rows_within_budget, Line, LineChart, PlotError, PALETTE};
use crate::io::output::ENERGY_FILE;
use crate::io::results::{ResultTable, RunResults};
use crate::network::Network;
use std::path::{Path, PathBuf};

/// Nodes drawn in the y(t) overlays when `plot_nodes` is not given.
pub const DEFAULT_OVERLAY_NODES: usize = 4;

/// One run of an overlay.
#[derive(Clone, Debug, PartialEq)]
pub struct OverlayRun {
    /// Its output folder.
    pub dir: PathBuf,
    /// Its legend entry.
    pub label: String,
    /// Why it does not set the axes: `diverged at t = 3.2 s`. Its lines are clipped to
    /// the axes of the other runs, marked where they leave them, and the legend says so.
    pub diverged: Option<String>,
}

/// Draws `compare_y_node<N>` for each of `plot_nodes` (default: the first
/// [`DEFAULT_OVERLAY_NODES`] free nodes) and `compare_energy` (from the runs that wrote
/// `energy.csv`) into `plots_dir`, one line per run, titled `name`, as PNG and SVG. The
/// axes are those of the runs that did not diverge.
pub fn overlay_runs(
    runs: &[OverlayRun],
    network: &Network,
    plot_nodes: Option<&[usize]>,
    name: &str,
    plots_dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    // Drawn under staged names and swapped in whole (see `super::swap_in`).
    let drawn = draw_overlays(runs, network, plot_nodes, name, plots_dir);
    super::Pixels::release();
    super::conclude(plots_dir, drawn, |files| files, |_| false)
}

/// Fraction of the run the end window of a dense overlay shows.
const END_WINDOW: f64 = 0.1;

/// When some line of `chart` is drawn as its envelope (dense oscillation, where the
/// methods' envelopes overlap and their phase cannot be seen), the same chart over the
/// last [`END_WINDOW`] of its time: few enough periods to draw as lines, so the phase
/// error shows. `None` otherwise.
fn end_window(chart: &LineChart) -> Option<LineChart> {
    if !chart.has_dense_line() {
        return None;
    }
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let (start, end) = chart
        .lines
        .iter()
        .filter(|l| l.clipped.is_none())
        .flat_map(|l| l.points.iter().filter(finite))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    if end <= start {
        return None;
    }
    let from = end - END_WINDOW * (end - start);
    let lines: Vec<Line> = chart
        .lines
        .iter()
        .map(|line| Line {
            points: line
                .points
                .iter()
                .copied()
                .filter(|p| p.0 >= from)
                .collect(),
            label: line.label.clone(),
            color: line.color,
            dashed: line.dashed,
            clipped: line.clipped.clone(),
        })
        .filter(|line| !line.points.is_empty())
        .collect();
    Some(LineChart {
        title: format!(
            "{}, the last {} s",
            chart.title,
            super::format_time(end - from)
        ),
        lines,
        x_label: chart.x_label.clone(),
        y_label: chart.y_label.clone(),
        band: chart.band.clone(),
    })
}

fn draw_overlays(
    runs: &[OverlayRun],
    network: &Network,
    plot_nodes: Option<&[usize]>,
    name: &str,
    plots_dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let dim = network.dim();
    let axis_name = ["x", "y", "z"][dim - 1];
    let nodes: Vec<usize> = match plot_nodes {
        Some(nodes) => nodes.to_vec(),
        None => (0..network.node_count())
            .filter(|&n| !network.fixed_nodes()[n])
            .take(DEFAULT_OVERLAY_NODES)
            .collect(),
    };
    if let Some(&bad) = nodes.iter().find(|&&n| n >= network.node_count()) {
        return Err(PlotError::Setting {
            key: "output.plot_nodes",
            message: format!(
                "node {bad}, but the network has {} nodes",
                network.node_count()
            ),
        });
    }
    let mut series: Vec<Vec<Line>> = vec![Vec::new(); nodes.len()];
    let mut energy_lines = Vec::new();
    let mut files = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        let (dir, label) = (&run.dir, &run.label);
        let frames = RunResults::open(dir)?.trajectory;
        let color = PALETTE[k % PALETTE.len()];
        let picked = series_rows_within_budget(frames.table.rows(), frames.table.columns.len());
        let columns: Vec<Option<usize>> =
            nodes.iter().map(|&n| frames.column(n, dim - 1)).collect();
        let mut points: Vec<Vec<(f64, f64)>> = vec![Vec::with_capacity(picked.len()); nodes.len()];
        frames.table.visit(&picked, |_, values| {
            for (p, c) in points.iter_mut().zip(&columns) {
                if let Some(c) = c {
                    p.push((values[0], values[*c]));
                }
            }
            Ok(())
        })?;
        for (lines, points) in series.iter_mut().zip(points) {
            lines.push(Line {
                label: Some(label.clone()),
                color,
                points,
                dashed: false,
                clipped: run.diverged.clone(),
            });
        }
        let energy = dir.join(ENERGY_FILE);
        if energy.exists() {
            let table = ResultTable::open_csv(&energy)?;
            let total = table.columns.iter().position(|c| c == "total");
            if let Some(total) = total {
                let picked = series_rows_within_budget(table.rows(), table.columns.len());
                let mut points = Vec::with_capacity(picked.len());
                table.visit(&picked, |_, values| {
                    points.push((values[0], values[total]));
                    Ok(())
                })?;
                energy_lines.push(Line {
                    label: Some(label.clone()),
                    color,
                    points,
                    dashed: false,
                    clipped: run.diverged.clone(),
                });
            }
        }
    }
    for (node, lines) in nodes.iter().zip(series) {
        let chart = LineChart {
            title: format!("{name}: {axis_name}(t) of node {node}"),
            x_label: "t (s)".into(),
            y_label: format!("{axis_name} (m)"),
            lines,
            band: None,
        };
        files.extend(save(
            &chart,
            plots_dir,
            &format!("compare_y_node{node}"),
            true,
        )?);
        if let Some(end) = end_window(&chart) {
            files.extend(save(
                &end,
                plots_dir,
                &format!("compare_y_node{node}_end"),
                true,
            )?);
        }
    }
    if !energy_lines.is_empty() {
        let chart = LineChart {
            title: format!("{name}: total energy"),
            x_label: "t (s)".into(),
            y_label: "kinetic + elastic + gravity (J)".into(),
            lines: energy_lines,
            band: None,
        };
        files.extend(save(&chart, plots_dir, "compare_energy", true)?);
    }
    Ok(files)
}
