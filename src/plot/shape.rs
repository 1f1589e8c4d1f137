//! The network's shape: springs as lines, free and fixed nodes with their own markers, in
//! metres on both axes at an equal scale (3D networks in side view, x against z).

use super::chart::{padded, Chart, KEY_BORDER};
use super::{drawing, Figure};
use crate::network::Network;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// An SVG draws at most this many springs (every n-th beyond it), so that a snapshot of a
/// large network stays a file a browser opens; the PNG draws every spring.
pub const SVG_MAX_SPRINGS: usize = 20_000;
/// Free nodes get markers up to this many (beyond it the springs show them).
pub const MAX_FREE_MARKERS: usize = 2_000;

const TITLE_HEIGHT: u32 = 40;
const MARGIN: u32 = 12;
const X_LABELS: u32 = 45;
const Y_LABELS: u32 = 75;
/// Width of the column right of the plot that holds the key: the strain colour bar and
/// the node markers (px). Outside the plot, it never covers the network.
const KEY_WIDTH: u32 = 180;
/// Font size of the key's text.
const KEY_FONT: u32 = 14;

/// Axes shared by every snapshot of a run, at an equal scale.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeView {
    /// The coordinates drawn across and up: (x, y) in 2D, (x, z) in 3D.
    pub axes: (usize, usize),
    /// Range across (m).
    pub across: (f64, f64),
    /// Range up (m).
    pub up: (f64, f64),
    /// Picture width (px).
    pub width: u32,
    /// Plot area size (px).
    area: (u32, u32),
    /// The strain `|ε|` drawn fully blue (compressed) or red (stretched); springs at
    /// `ε = 0` are grey. 0 when no spring is strained.
    pub strain_scale: f64,
}

/// The largest `|ε|` of any spring of `network` at `positions` (broken springs, of
/// stiffness 0, left out).
pub fn max_strain(network: &Network, positions: &[f64]) -> f64 {
    let dim = network.dim();
    network
        .springs()
        .iter()
        .filter(|s| s.stiffness > 0.0)
        .map(|s| s.strain_at(positions, dim).abs())
        .filter(|e| e.is_finite())
        .fold(0.0, f64::max)
}

/// A strain for a legend: `0.012`, `3.4e-5`.
fn format_strain(e: f64) -> String {
    if (1e-3..1e3).contains(&e) {
        format!("{e:.3}")
    } else {
        format!("{e:.2e}")
    }
}

/// Grey at 0, through to blue at `−1` and red at `+1` (a diverging map, as in ColorBrewer's
/// RdBu).
fn strain_color(relative: f64) -> RGBColor {
    let grey = (110.0, 115.0, 125.0);
    let (end, w) = if relative < 0.0 {
        ((33.0, 102.0, 172.0), (-relative).min(1.0))
    } else {
        ((202.0, 0.0, 32.0), relative.min(1.0))
    };
    let mix = |a: f64, b: f64| (a + w * (b - a)).round() as u8;
    RGBColor(mix(grey.0, end.0), mix(grey.1, end.1), mix(grey.2, end.2))
}

impl ShapeView {
    /// Axes that hold every node of every frame in `frames` (full position vectors),
    /// 900 px wide.
    pub fn fit<'a>(network: &Network, frames: impl IntoIterator<Item = &'a [f64]>) -> Self {
        Self::fit_width(network, frames, 900)
    }

    /// [`fit`](Self::fit) for a picture `width` pixels wide.
    pub fn fit_width<'a>(
        network: &Network,
        frames: impl IntoIterator<Item = &'a [f64]>,
        width: u32,
    ) -> Self {
        let dim = network.dim();
        let axes = (0, dim - 1);
        let (mut a0, mut a1, mut u0, mut u1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let mut strain_scale: f64 = 0.0;
        for positions in frames {
            if positions.len() == network.dof_count() {
                strain_scale = strain_scale.max(max_strain(network, positions));
            }
            for node in positions.chunks_exact(dim) {
                let (a, u) = (node[axes.0], node[axes.1]);
                if a.is_finite() && u.is_finite() {
                    a0 = a0.min(a);
                    a1 = a1.max(a);
                    u0 = u0.min(u);
                    u1 = u1.max(u);
                }
            }
        }
        // The same margin on both axes keeps the scale equal.
        let span = (a1 - a0).max(u1 - u0);
        let (mut across, mut up) = if span > 0.0 {
            let pad = 0.06 * span;
            ((a0 - pad, a1 + pad), (u0 - pad, u1 + pad))
        } else {
            (padded(a0, a1), padded(u0, u1))
        };
        let plot_width = width
            .saturating_sub(2 * MARGIN + Y_LABELS + KEY_WIDTH)
            .max(100);
        let ratio = (up.1 - up.0) / (across.1 - across.0);
        let plot_height =
            ((plot_width as f64 * ratio).round() as u32).clamp(plot_width / 4, plot_width * 5 / 4);
        // Widen the range on the clamped axis so metres per pixel agree.
        let wanted = plot_height as f64 / plot_width as f64;
        if ratio > wanted {
            let half = 0.5 * (up.1 - up.0) / wanted;
            let centre = 0.5 * (across.0 + across.1);
            across = (centre - half, centre + half);
        } else {
            let half = 0.5 * (across.1 - across.0) * wanted;
            let centre = 0.5 * (up.0 + up.1);
            up = (centre - half, centre + half);
        }
        Self {
            axes,
            across,
            up,
            width,
            area: (plot_width, plot_height),
            strain_scale,
        }
    }

    /// The figure of `positions` (a full position vector, m) titled `title`.
    pub fn figure<'a>(
        &'a self,
        network: &'a Network,
        positions: &'a [f64],
        title: String,
    ) -> ShapeFigure<'a> {
        ShapeFigure {
            view: self,
            network,
            positions,
            title,
            stamp: None,
        }
    }

    /// Metres per pixel across and up (equal by construction).
    pub fn scale(&self) -> (f64, f64) {
        (
            (self.across.1 - self.across.0) / self.area.0 as f64,
            (self.up.1 - self.up.0) / self.area.1 as f64,
        )
    }

    /// The picture's size (px).
    pub fn size(&self) -> (u32, u32) {
        (
            self.width,
            self.area.1 + TITLE_HEIGHT + 2 * MARGIN + X_LABELS,
        )
    }
}

/// One drawn shape.
pub struct ShapeFigure<'a> {
    view: &'a ShapeView,
    network: &'a Network,
    positions: &'a [f64],
    title: String,
    /// Large text in the plot's top-left corner (the animation's time stamp).
    pub stamp: Option<String>,
}

impl ShapeFigure<'_> {
    /// Every n-th spring drawn in SVG.
    fn svg_stride(&self) -> usize {
        self.network
            .springs()
            .len()
            .div_ceil(SVG_MAX_SPRINGS)
            .max(1)
    }

    /// What the SVG leaves out, if anything.
    pub fn svg_note(&self) -> Option<String> {
        let stride = self.svg_stride();
        (stride > 1).then(|| {
            format!(
                "shape SVGs draw every {stride}th of the {} springs (the PNGs draw all)",
                self.network.springs().len()
            )
        })
    }
}

/// Colour of the free nodes' markers.
const FREE_COLOR: RGBColor = RGBColor(31, 119, 180);
/// Colour of the fixed nodes' markers.
const FIXED_COLOR: RGBColor = RGBColor(214, 39, 40);

impl ShapeFigure<'_> {
    /// The key in `area`, the column right of the plot, in a framed box: the strain
    /// colour bar with its values (`−scale`, 0, `+scale`, and halfway when there is room)
    /// and the node markers drawn.
    fn draw_key<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        stride: usize,
    ) -> Result<(), String> {
        let (width, height) = area.dim_in_pixel();
        let (left, top) = (0, MARGIN as i32);
        let (right, bottom) = (width as i32 - MARGIN as i32, height as i32 - MARGIN as i32);
        area.draw(&Rectangle::new(
            [(left, top), (right, bottom)],
            KEY_BORDER.stroke_width(1),
        ))
        .map_err(drawing)?;
        let text = |label: &str, (x, y): (i32, i32)| {
            let style = ("sans-serif", KEY_FONT)
                .into_font()
                .into_text_style(area)
                .pos(Pos::new(HPos::Left, VPos::Center));
            area.draw(&Text::new(label.to_string(), (x, y), style))
                .map_err(drawing)
        };
        let row = 20;
        let fixed = self.network.fixed_nodes();
        let fixed_count = fixed.iter().filter(|f| **f).count();
        let free_count = fixed.len() - fixed_count;
        let broken = self.network.springs().iter().filter(|s| s.stiffness == 0.0);
        let broken_label = match broken.count() {
            0 => None,
            1 => Some("1 broken, not drawn".to_string()),
            n => Some(format!("{n} broken, not drawn")),
        };
        let markers: Vec<&str> = [
            (free_count > 0 && free_count <= MAX_FREE_MARKERS).then_some("free nodes"),
            (fixed_count > 0).then_some("fixed nodes"),
            broken_label.as_deref(),
        ]
        .into_iter()
        .flatten()
        .collect();
        let x = left + 10;
        let mut y = top + 14;
        let every = if stride > 1 {
            format!(" (SVG: every {stride}th)")
        } else {
            String::new()
        };
        let scale = self.view.strain_scale;
        if scale > 0.0 {
            text(&format!("spring strain ε{every}"), (x, y))?;
            let bar_top = y + 18;
            let bar_bottom = (bottom - 10 - row * markers.len() as i32 - 8).max(bar_top + 20);
            let bar_height = bar_bottom - bar_top;
            let steps = (bar_height / 3).clamp(8, 64);
            for k in 0..steps {
                let (y0, y1) = (
                    bar_top + bar_height * k / steps,
                    bar_top + bar_height * (k + 1) / steps,
                );
                let relative = 1.0 - 2.0 * (f64::from(k) + 0.5) / f64::from(steps);
                area.draw(&Rectangle::new(
                    [(x, y0), (x + 16, y1)],
                    strain_color(relative).filled(),
                ))
                .map_err(drawing)?;
            }
            let e = format_strain(scale);
            let half = format_strain(0.5 * scale);
            let mut ticks = vec![
                (1.0, format!("+{e} stretched")),
                (0.0, "0".to_string()),
                (-1.0, format!("−{e} compressed")),
            ];
            if bar_height >= 120 {
                ticks.push((0.5, format!("+{half}")));
                ticks.push((-0.5, format!("−{half}")));
            }
            for (relative, label) in ticks {
                let ty = bar_top + ((1.0 - relative) * 0.5 * f64::from(bar_height)).round() as i32;
                area.draw(&PathElement::new(
                    vec![(x + 16, ty), (x + 21, ty)],
                    BLACK.stroke_width(1),
                ))
                .map_err(drawing)?;
                text(&label, (x + 25, ty))?;
            }
            y = bar_bottom + 8 + row / 2;
        } else {
            area.draw(&PathElement::new(
                vec![(x, y), (x + 18, y)],
                strain_color(0.0).stroke_width(2),
            ))
            .map_err(drawing)?;
            text(&format!("springs{every}, unstrained"), (x + 25, y))?;
            y += row;
        }
        for label in markers {
            match label {
                "free nodes" => area.draw(&Circle::new((x + 9, y), 5, FREE_COLOR.filled())),
                "fixed nodes" => {
                    area.draw(&TriangleMarker::new((x + 9, y), 7, FIXED_COLOR.filled()))
                }
                _ => Ok(()), // the broken springs: words only, nothing drawn
            }
            .map_err(drawing)?;
            text(label, (x + 25, y))?;
            y += row;
        }
        Ok(())
    }
}

impl Figure for ShapeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.view.size()
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        vector: bool,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(drawing)?;
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        self.draw_title(&top)?;
        let (plot, key) = body.split_horizontally(self.view.width.saturating_sub(KEY_WIDTH));
        let mut chart = self.chart_on(&plot)?;
        let point = |node: usize| self.point(node);
        let stride = if vector { self.svg_stride() } else { 1 };
        self.draw_springs(&mut chart, stride)?;

        let fixed = self.network.fixed_nodes();
        let free_count = fixed.iter().filter(|f| !**f).count();
        let free_color = FREE_COLOR;
        if free_count <= MAX_FREE_MARKERS && free_count > 0 {
            let radius = if free_count <= 200 { 5 } else { 2 };
            chart
                .draw_series(
                    (0..self.network.node_count())
                        .filter(|&n| !fixed[n])
                        .map(|n| Circle::new(point(n), radius, free_color.filled())),
                )
                .map_err(drawing)?;
        }
        let fixed_color = FIXED_COLOR;
        if free_count < fixed.len() {
            let size = if fixed.len() - free_count <= 200 {
                8
            } else {
                4
            };
            chart
                .draw_series(
                    (0..self.network.node_count())
                        .filter(|&n| fixed[n])
                        .map(|n| TriangleMarker::new(point(n), size, fixed_color.filled())),
                )
                .map_err(drawing)?;
        }
        self.draw_key(&key, stride)?;
        self.draw_stamp(&body)
    }
}

/// The steps of [`ShapeFigure`]'s drawing.
impl ShapeFigure<'_> {
    /// The title, centred in the strip `top`.
    fn draw_title<DB: DrawingBackend>(&self, top: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let centre = (self.view.width as i32 / 2, TITLE_HEIGHT as i32 / 2 + 4);
        top.draw(&Text::new(
            self.title.as_str(),
            centre,
            ("sans-serif", 20)
                .into_font()
                .into_text_style(top)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(drawing)
    }

    /// The chart on `area`: the view's ranges at an equal scale, the mesh and the axis
    /// names.
    fn chart_on<'a, DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Chart<'a, DB>, String> {
        let view = self.view;
        let mut chart = ChartBuilder::on(area)
            .margin(MARGIN)
            .x_label_area_size(X_LABELS)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(view.across.0..view.across.1, view.up.0..view.up.1)
            .map_err(drawing)?;
        let names = ["x (m)", "y (m)", "z (m)"];
        chart
            .configure_mesh()
            .x_desc(names[view.axes.0])
            .y_desc(names[view.axes.1])
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(drawing)?;
        Ok(chart)
    }

    /// Node `node` in the view's two axes (m).
    fn point(&self, node: usize) -> (f64, f64) {
        let dim = self.network.dim();
        let p = &self.positions[node * dim..(node + 1) * dim];
        (p[self.view.axes.0], p[self.view.axes.1])
    }

    /// Every `stride`-th spring as a line coloured by its strain, but broken ones.
    fn draw_springs<DB: DrawingBackend>(
        &self,
        chart: &mut Chart<'_, DB>,
        stride: usize,
    ) -> Result<(), String> {
        let dim = self.network.dim();
        let springs = self.network.springs();
        let scale = self.view.strain_scale;
        let width = if springs.len() <= 1_000 { 2 } else { 1 };
        let color = |s: &crate::network::Spring| {
            if scale > 0.0 {
                strain_color(s.strain_at(self.positions, dim) / scale)
            } else {
                strain_color(0.0)
            }
        };
        // Broken springs (stiffness 0) are left out; the key says how many.
        chart
            .draw_series(
                springs
                    .iter()
                    .step_by(stride)
                    .filter(|s| s.stiffness > 0.0)
                    .map(|s| {
                        PathElement::new(
                            vec![self.point(s.i), self.point(s.j)],
                            color(s).stroke_width(width),
                        )
                    }),
            )
            .map_err(drawing)?;
        Ok(())
    }

    /// The time stamp, large, in the plot's top-left corner of `body`.
    fn draw_stamp<DB: DrawingBackend>(&self, body: &DrawingArea<DB, Shift>) -> Result<(), String> {
        if let Some(stamp) = &self.stamp {
            body.draw(&Text::new(
                stamp.as_str(),
                ((MARGIN + Y_LABELS + 10) as i32, (MARGIN + 8) as i32),
                ("sans-serif", 26).into_font().color(&BLACK),
            ))
            .map_err(drawing)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::network::default_gravity;

    fn chain(dim: usize, positions: Vec<f64>) -> Network {
        let nodes = positions.len() / dim;
        let springs: Vec<(usize, usize, f64)> = (0..nodes - 1).map(|i| (i, i + 1, 1.0)).collect();
        Network::new(
            dim,
            positions,
            &springs,
            vec![1.0; nodes],
            &[0],
            default_gravity(dim),
        )
        .unwrap()
    }

    #[test]
    fn metres_per_pixel_are_equal_across_and_up_for_any_shape() {
        for positions in [
            vec![0.0, 0.0, 10.0, 0.1, 20.0, 0.0], // wide: the height is clamped
            vec![0.0, 0.0, 0.1, -10.0, 0.0, -30.0], // tall: clamped the other way
            vec![0.0, 0.0, 1.0, 0.0, 2.0, 0.0],   // flat: no height at all
            vec![0.0, 0.0, 1.0, -1.0, 2.0, 0.0],
        ] {
            let network = chain(2, positions.clone());
            let view = ShapeView::fit(&network, [positions.as_slice()]);
            let (across, up) = view.scale();
            assert!(
                (across / up - 1.0).abs() < 1e-12,
                "{positions:?}: {across} vs {up}"
            );
            // Every node is inside the axes.
            for node in positions.chunks_exact(2) {
                assert!(view.across.0 < node[0] && node[0] < view.across.1);
                assert!(view.up.0 < node[1] && node[1] < view.up.1);
            }
        }
    }

    #[test]
    fn a_3d_network_is_seen_side_on_and_strain_sets_the_colour_scale() {
        let start = vec![0.0, 0.0, 0.0, 1.0, 5.0, -2.0];
        let network = chain(3, start.clone());
        let stretched = vec![0.0, 0.0, 0.0, 2.0, 10.0, -4.0];
        let view = ShapeView::fit(&network, [start.as_slice(), stretched.as_slice()]);
        assert_eq!(view.axes, (0, 2));
        assert!((view.strain_scale - 1.0).abs() < 1e-12); // twice as long: ε = 1
        assert!(view.up.0 < -4.0 && view.up.1 > 0.0);
        assert_eq!(strain_color(0.0), RGBColor(110, 115, 125));
        assert_eq!(strain_color(1.0), RGBColor(202, 0, 32));
        assert_eq!(strain_color(-3.0), RGBColor(33, 102, 172));
    }
}
