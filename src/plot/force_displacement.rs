//! `force_displacement`: for a run with a moving `[[motion]]`, the total reaction on each
//! moving motion's nodes against that motion's displacement, both along its direction of
//! travel (the tensile test's curve). Projected so, a pull reads rising to the right
//! whichever way the grip moves (down, left); the axis label names the direction
//! (`along −y`). A prescribed component that never moves (the x of a grip pulled down)
//! has no displacement to plot and is left out.

use super::chart::{Line, LineChart};
use super::{save, series_rows, PlotError, PlotReport, PALETTE};
use crate::io::output::{Summary, REACTIONS_FILE};
use crate::io::results::ResultTable;
use crate::network::Network;
use std::path::Path;

const AXES: [&str; 3] = ["x", "y", "z"];

/// One moving motion's curve: for each axis it prescribes, the reactions' columns it sums
/// and a DOF of it (for its displacement); its nodes; per row, its displacement and total
/// reaction on each axis.
struct Curve {
    motion: usize,
    axes: Vec<(usize, Vec<usize>, usize)>,
    nodes: Vec<usize>,
    rows: Vec<(Vec<f64>, Vec<f64>)>,
}

impl Curve {
    /// The unit direction of travel over the prescribed axes: that of the largest
    /// displacement recorded; `None` if the motion never leaves its start.
    fn direction(&self) -> Option<Vec<f64>> {
        let norm = |d: &[f64]| d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let (largest, size) = self
            .rows
            .iter()
            .map(|(d, _)| (d, norm(d)))
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        (size > 0.0 && size.is_finite()).then(|| largest.iter().map(|v| v / size).collect())
    }
}

/// `+x`, `−y`, or the unit vector `(0.71, −0.71)` over the axes `axes`.
fn direction_name(axes: &[usize], unit: &[f64]) -> String {
    let signed = |v: f64, text: String| {
        if v < 0.0 {
            format!("−{text}")
        } else {
            format!("+{text}")
        }
    };
    let moving: Vec<usize> = (0..unit.len()).filter(|&k| unit[k] != 0.0).collect();
    if let [k] = moving.as_slice() {
        return signed(unit[*k], AXES[axes[*k]].to_string());
    }
    let parts: Vec<String> = unit
        .iter()
        .zip(axes)
        .map(|(v, a)| format!("{}: {}", AXES[*a], format!("{v:.2}").replace('-', "−")))
        .collect();
    format!("({})", parts.join(", "))
}

/// Draws `plots/force_displacement.png` (and `.svg` with `svg`) from `reactions.csv` in `out_dir`,
/// when the network has a moving motion and the file is there.
pub(crate) fn draw(
    out_dir: &Path,
    network: &Network,
    record: &Summary,
    dir: &Path,
    svg: bool,
    report: &mut PlotReport,
) -> Result<(), PlotError> {
    let loading = network.loading();
    let path = out_dir.join(REACTIONS_FILE);
    if !loading.has_moving() || !path.exists() {
        return Ok(());
    }
    let dim = network.dim();
    let table = ResultTable::open_csv(&path)?;
    let supports = loading.support_dofs();
    let mut curves: Vec<Curve> = Vec::new();
    for &(dof, motion) in loading.moving_dofs() {
        let axis = dof % dim;
        let column = 1 + supports
            .binary_search(&dof)
            .expect("a moving DOF is a support");
        let curve = match curves.iter().position(|c| c.motion == motion) {
            Some(k) => &mut curves[k],
            None => {
                curves.push(Curve {
                    motion,
                    axes: Vec::new(),
                    nodes: Vec::new(),
                    rows: Vec::new(),
                });
                curves.last_mut().expect("just pushed")
            }
        };
        match curve.axes.iter_mut().find(|a| a.0 == axis) {
            Some(a) => a.1.push(column),
            None => curve.axes.push((axis, vec![column], dof)),
        }
        curve.nodes.push(dof / dim);
    }
    let rows = series_rows(table.rows(), table.columns.len(), report);
    table.visit(&rows, |_, values| {
        for curve in &mut curves {
            let (displacement, force) = curve
                .axes
                .iter()
                .map(|(_, columns, dof)| {
                    (
                        loading.displacement(curve.motion, *dof, dim, values[0]),
                        columns.iter().map(|&c| values[c]).sum::<f64>(),
                    )
                })
                .unzip();
            curve.rows.push((displacement, force));
        }
        Ok(())
    })?;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
    let mut directions = Vec::new();
    let lines: Vec<Line> = curves
        .iter()
        .filter_map(|curve| Some((curve, curve.direction()?)))
        .enumerate()
        .map(|(k, (curve, unit))| {
            let axes: Vec<usize> = curve.axes.iter().map(|a| a.0).collect();
            let along = direction_name(&axes, &unit);
            let line = Line {
                label: Some(format!(
                    "{} (motion[{}]), along {along}",
                    node_list(&curve.nodes),
                    curve.motion
                )),
                color: PALETTE[k % PALETTE.len()],
                points: curve
                    .rows
                    .iter()
                    .map(|(d, f)| (dot(d, &unit), dot(f, &unit)))
                    .collect(),
                dashed: false,
                clipped: None,
            };
            directions.push(along);
            line
        })
        .collect();
    if lines.is_empty() {
        return Ok(());
    }
    directions.dedup();
    let along = match directions.as_slice() {
        [one] => format!("along {one}"),
        _ => "along each motion's travel".to_string(),
    };
    let chart = LineChart {
        title: format!("{}, {}: force–displacement", record.name, record.method),
        x_label: format!("displacement of the moving support {along} (m)"),
        y_label: format!("total reaction {along} (N)"),
        lines,
        band: None,
    };
    report
        .files
        .extend(save(&chart, dir, "force_displacement", svg)?);
    Ok(())
}

/// `node 3`, `nodes 480–509` (a run), `nodes 2, 5, 9` or `nodes 2, 5, …, 40 (12)`.
fn node_list(nodes: &[usize]) -> String {
    let mut sorted = nodes.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    match sorted.as_slice() {
        [] => "no node".into(),
        [one] => format!("node {one}"),
        [first, .., last] if last - first + 1 == sorted.len() => {
            format!("nodes {first}–{last}")
        }
        few if few.len() <= 4 => format!(
            "nodes {}",
            few.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
        [first, second, .., last] => {
            format!(
                "nodes {first}, {second}, …, {last} ({} nodes)",
                sorted.len()
            )
        }
        _ => unreachable!("two or more nodes are a run or at most four"),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_direction_is_named_by_its_axis_or_its_components() {
        use super::direction_name;
        assert_eq!(direction_name(&[0, 1], &[0.0, -1.0]), "−y");
        assert_eq!(direction_name(&[0], &[1.0]), "+x");
        assert_eq!(direction_name(&[0, 1], &[0.6, -0.8]), "(x: 0.60, y: −0.80)");
    }

    #[test]
    fn nodes_are_listed_by_run_or_by_the_first_few() {
        use super::node_list;
        assert_eq!(node_list(&[3]), "node 3");
        assert_eq!(node_list(&[481, 480, 482]), "nodes 480–482");
        assert_eq!(node_list(&[2, 5, 9]), "nodes 2, 5, 9");
        assert_eq!(node_list(&[2, 5, 9, 11, 40]), "nodes 2, 5, …, 40 (5 nodes)");
    }
}
