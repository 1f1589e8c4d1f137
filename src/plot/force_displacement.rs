//! `force_displacement`: for a run with a moving `[[motion]]`, the total reaction along
//! each direction a motion moves against that motion's displacement (the tensile test's
//! curve).

use super::chart::{Line, LineChart};
use super::{save, series_rows, PlotError, PlotReport, PALETTE};
use crate::io::output::{Summary, REACTIONS_FILE};
use crate::io::results::ResultTable;
use crate::network::Network;
use std::path::Path;

const AXES: [&str; 3] = ["x", "y", "z"];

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
    // One line per (motion, axis) that moves: the columns it sums, a DOF of it, and its
    // nodes.
    type Curve = (usize, usize, Vec<usize>, usize, Vec<usize>);
    let mut curves: Vec<Curve> = Vec::new();
    for &(dof, motion) in loading.moving_dofs() {
        let axis = dof % dim;
        let column = 1 + supports
            .binary_search(&dof)
            .expect("a moving DOF is a support");
        match curves.iter_mut().find(|c| c.0 == motion && c.1 == axis) {
            Some(curve) => {
                curve.2.push(column);
                curve.4.push(dof / dim);
            }
            None => curves.push((motion, axis, vec![column], dof, vec![dof / dim])),
        }
    }
    let rows = series_rows(table.rows(), table.columns.len(), report);
    let mut lines: Vec<Line> = curves
        .iter()
        .enumerate()
        .map(|(k, (motion, axis, _, _, nodes))| Line {
            label: Some(format!(
                "{} of {} (motion[{motion}])",
                AXES[*axis],
                node_list(nodes)
            )),
            color: PALETTE[k % PALETTE.len()],
            points: Vec::with_capacity(rows.len()),
            dashed: false,
            clipped: None,
        })
        .collect();
    table.visit(&rows, |_, values| {
        for (line, (motion, _, columns, dof, _)) in lines.iter_mut().zip(&curves) {
            let force: f64 = columns.iter().map(|&c| values[c]).sum();
            let displacement = loading.displacement(*motion, *dof, dim, values[0]);
            line.points.push((displacement, force));
        }
        Ok(())
    })?;
    let chart = LineChart {
        title: format!("{}, {}: force–displacement", record.name, record.method),
        x_label: "displacement of the moving support (m)".into(),
        y_label: "total reaction along it (N)".into(),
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
    fn nodes_are_listed_by_run_or_by_the_first_few() {
        use super::node_list;
        assert_eq!(node_list(&[3]), "node 3");
        assert_eq!(node_list(&[481, 480, 482]), "nodes 480–482");
        assert_eq!(node_list(&[2, 5, 9]), "nodes 2, 5, 9");
        assert_eq!(node_list(&[2, 5, 9, 11, 40]), "nodes 2, 5, …, 40 (5 nodes)");
    }
}
