//! Line charts over time: y(t) of nodes, energies, and the overlays of `compare`.

use super::{drawing, Figure};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a [`LineChart`].
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Legend entry; `None` draws the line without one.
    pub label: Option<String>,
    /// Colour.
    pub color: RGBColor,
    /// `(x, y)` points, x ascending.
    pub points: Vec<(f64, f64)>,
    /// Dashed rather than solid.
    pub dashed: bool,
}

/// A shaded range between two curves at the same x values.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// Legend entry.
    pub label: String,
    /// Colour (drawn translucent).
    pub color: RGBColor,
    /// Lower curve.
    pub lower: Vec<(f64, f64)>,
    /// Upper curve.
    pub upper: Vec<(f64, f64)>,
}

/// Lines (and an optional band) on shared axes, with a legend.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Title above the chart.
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// A shaded range drawn under the lines.
    pub band: Option<Band>,
}

/// `[lo, hi]` widened by 5 % on each side (by 1 or 5 % of the magnitude when flat).
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 1e-12 * lo.abs().max(hi.abs()) {
        0.05 * span
    } else if lo.abs() > 0.0 {
        0.05 * lo.abs()
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

/// A chart in metres, seconds or joules on both axes.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the legend of every labelled series of `chart` in a translucent box.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
    font_size: u32,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", font_size))
        .draw()
        .map_err(drawing)
}

impl LineChart {
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let band_points = self
            .band
            .iter()
            .flat_map(|b| b.lower.iter().chain(&b.upper));
        let points = self.lines.iter().flat_map(|l| &l.points).chain(band_points);
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let x = if x1 > x0 { (x0, x1) } else { padded(x0, x1) };
        (x, padded(y0, y1))
    }
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _vector: bool,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(drawing)?;
        let ((x0, x1), (y0, y1)) = self.bounds();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        if let Some(band) = &self.band {
            let outline: Vec<(f64, f64)> = band
                .lower
                .iter()
                .copied()
                .chain(band.upper.iter().rev().copied())
                .collect();
            let fill = band.color.mix(0.25);
            chart
                .draw_series(std::iter::once(Polygon::new(outline, fill.filled())))
                .map_err(drawing)?
                .label(&band.label)
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], fill.filled()));
        }
        let mut labelled = false;
        for line in &self.lines {
            let style = line.color.stroke_width(2);
            let points = line.points.iter().copied();
            let series = if line.dashed {
                chart
                    .draw_series(DashedLineSeries::new(points, 8, 5, style))
                    .map_err(drawing)?
            } else {
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(drawing)?
            };
            if let Some(label) = &line.label {
                labelled = true;
                let color = line.color;
                series.label(label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            }
        }
        if labelled || self.band.is_some() {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 15)?;
        }
        Ok(())
    }
}
