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

/// Draws `plots/force_displacement.png` and `.svg` from `reactions.csv` in `out_dir`,
/// when the network has a moving motion and the file is there.
pub(crate) fn draw(
    out_dir: &Path,
    network: &Network,
    record: &Summary,
    dir: &Path,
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
    // One line per (motion, axis) that moves: the columns it sums, and a DOF of it.
    let mut curves: Vec<(usize, usize, Vec<usize>, usize)> = Vec::new();
    for &(dof, motion) in loading.moving_dofs() {
        let axis = dof % dim;
        let column = 1 + supports
            .binary_search(&dof)
            .expect("a moving DOF is a support");
        match curves.iter_mut().find(|c| c.0 == motion && c.1 == axis) {
            Some(curve) => curve.2.push(column),
            None => curves.push((motion, axis, vec![column], dof)),
        }
    }
    let rows = series_rows(table.rows(), table.columns.len(), report);
    let mut lines: Vec<Line> = curves
        .iter()
        .enumerate()
        .map(|(k, (motion, axis, columns, _))| Line {
            label: Some(format!(
                "motion {motion}, {}: {} node{}",
                AXES[*axis],
                columns.len(),
                if columns.len() == 1 { "" } else { "s" }
            )),
            color: PALETTE[k % PALETTE.len()],
            points: Vec::with_capacity(rows.len()),
            dashed: false,
            clipped: None,
        })
        .collect();
    table.visit(&rows, |_, values| {
        for (line, (motion, _, columns, dof)) in lines.iter_mut().zip(&curves) {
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
        .extend(save(&chart, dir, "force_displacement")?);
    Ok(())
}
