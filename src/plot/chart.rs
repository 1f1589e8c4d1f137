//! Line charts over time: y(t) of nodes, energies, and the overlays of `compare`.

use super::{drawing, Figure};
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
    /// Why this line does not set the axes (a diverged run: `diverged at t = 3.2 s`). It
    /// is drawn clipped to the axes the other lines set, with a × where it leaves them,
    /// and the key says so.
    pub clipped: Option<String>,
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

/// The band's fill: a quarter of `color` over white.
fn band_fill(color: RGBColor) -> RGBColor {
    let over_white = |c: u8| (255.0 - 0.25 * (255.0 - f64::from(c))).round() as u8;
    RGBColor(
        over_white(color.0),
        over_white(color.1),
        over_white(color.2),
    )
}

/// An axis tick's label as plotters writes it, but zero as `0`/`0.0`, never `-0.0` (a
/// tick a rounding error below zero).
pub(crate) fn tick_label(value: &f64) -> String {
    let label = RangedCoordf64::format(value);
    match label.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => label,
    }
}

/// [`tick_label`] for an axis over `[low, high]`, in exponent form with the digits that
/// tell ticks a tenth of the span apart (`1.5e-6`, `-4.0e5`) where plotters' label
/// would read the same at such ticks (a micrometre sheet's ticks all read `0.0`), or on
/// an axis beyond 10⁵ where that is shorter (an energy axis's `-400000.0` ran into the
/// axis name: newcomer trial 5).
pub(crate) fn tick_labels(low: f64, high: f64) -> impl Fn(&f64) -> String {
    let step = (high - low).abs() / 10.0;
    let large = low.abs().max(high.abs()) >= 1e5;
    move |value: &f64| {
        let label = tick_label(value);
        if !(step > 0.0 && step.is_finite() && value.is_finite()) {
            return label;
        }
        let distinct = |a: f64, b: f64| tick_label(&a) != tick_label(&b);
        let blurred = !(distinct(*value, value + step) && distinct(*value, value - step));
        if !(blurred || large) {
            return label;
        }
        let exponent = if *value == 0.0 || value.abs() < 1e-3 * step {
            "0".to_string()
        } else {
            // Significant digits down to the step's own.
            let digits = (value.abs() / step).log10().ceil().clamp(1.0, 15.0) as usize;
            format!("{value:.digits$e}")
        };
        match blurred || exponent.len() < label.len() {
            true => exponent,
            false => label,
        }
    }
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

/// Width of a line chart's plot side: axes, labels and margins (px); the key is added
/// to the right of it.
const CHART_WIDTH: u32 = 1000;
/// Height of a line chart (px).
const CHART_HEIGHT: u32 = 600;
/// Font size of the key's text.
const KEY_FONT: u32 = 15;
/// Height of one text line of the key (px).
const KEY_LINE: i32 = 20;
/// Left of the key's text: room for the sample line (px).
const KEY_TEXT_LEFT: i32 = 40;
/// The key's border colour (the tests find the key by it).
pub(crate) const KEY_BORDER: RGBColor = RGBColor(160, 160, 160);

/// Width of `text` in the embedded font at `size` px (an estimate when the font cannot
/// measure it).
pub(crate) fn text_width(text: &str, size: u32) -> u32 {
    ("sans-serif", size)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w)
        .unwrap_or(text.chars().count() as u32 * size * 3 / 5)
}

/// Points of a polyline, in chart coordinates.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// Pixel columns of a line chart's plot area (about: the chart less its labels).
const PLOT_COLUMNS: usize = CHART_WIDTH as usize - 104;
/// A line that turns (from rising to falling or back) more often than once per this many
/// pixels across is drawn as the envelope of its peaks: its zigzags would merge into a
/// solid block.
pub(crate) const DENSE_PIXELS: usize = 16;

/// The lower and upper envelopes of `points` (x ascending): its troughs and its peaks,
/// each joined by a line from the first point to the last, when the points turn more than
/// `columns / DENSE_PIXELS` times; `None` when they can be drawn as a line.
pub(crate) fn envelope(
    points: &[(f64, f64)],
    x: (f64, f64),
    columns: usize,
) -> Option<(Polyline, Polyline)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let &first = finite.first()?;
    // Turns count only past 1 % of the line's range (rounding wiggles at rest are no
    // oscillation): `extreme` is the farthest point since the last turn.
    let (low, high) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.1), h.max(p.1))
        });
    let threshold = 0.01 * (high - low);
    let (mut lower, mut upper) = (vec![first], vec![first]);
    let mut extreme = first;
    let mut rising: Option<bool> = None;
    for &p in &finite[1..] {
        match rising {
            None => {
                if (p.1 - first.1).abs() > threshold {
                    rising = Some(p.1 > first.1);
                    extreme = p;
                }
            }
            Some(true) => {
                if p.1 >= extreme.1 {
                    extreme = p;
                } else if extreme.1 - p.1 > threshold {
                    upper.push(extreme);
                    rising = Some(false);
                    extreme = p;
                }
            }
            Some(false) => {
                if p.1 <= extreme.1 {
                    extreme = p;
                } else if p.1 - extreme.1 > threshold {
                    lower.push(extreme);
                    rising = Some(true);
                    extreme = p;
                }
            }
        }
    }
    let turns = lower.len() + upper.len() - 2;
    if turns <= columns / DENSE_PIXELS || x.1 <= x.0 {
        return None;
    }
    // Both edges run to the end of the line, each level with its last extreme or the
    // last point beyond it: closing them on the last point drew a vertical edge there,
    // which read as the motion collapsing at the end.
    let &last = finite.last()?;
    let (trough, peak) = (lower[lower.len() - 1].1, upper[upper.len() - 1].1);
    lower.push((last.0, trough.min(last.1)));
    upper.push((last.0, peak.max(last.1)));
    Some((lower, upper))
}

/// The parts of the polyline `points` inside `[x.0, x.1] × [y.0, y.1]`, and each point
/// where it leaves that box (on its edge; the last finite point when it goes non-finite).
pub(crate) fn clip_to(
    points: &[(f64, f64)],
    x: (f64, f64),
    y: (f64, f64),
) -> (Vec<Polyline>, Polyline) {
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    let inside = |p: (f64, f64)| finite(p) && x.0 <= p.0 && p.0 <= x.1 && y.0 <= p.1 && p.1 <= y.1;
    let mut pieces = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let mut exits = Vec::new();
    if let [only] = points {
        if inside(*only) {
            pieces.push(vec![*only]);
        }
    }
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if !(finite(a) && finite(b)) {
            if inside(a) {
                exits.push(a);
            }
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        // Liang–Barsky: the part t0..t1 of a→b inside the box.
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1): (f64, f64) = (0.0, 1.0);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x.0),
            (dx, x.1 - a.0),
            (-dy, a.1 - y.0),
            (dy, y.1 - a.1),
        ] {
            if p == 0.0 {
                visible &= q >= 0.0;
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        if !visible || t0 > t1 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
        if current.is_empty() || t0 > 0.0 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current = vec![at(t0)];
        }
        current.push(at(t1));
        if t1 < 1.0 {
            exits.push(at(t1));
            pieces.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    (pieces, exits)
}

/// What one entry of a line chart's key shows beside its text.
enum Sample {
    /// A short line; with a × for a clipped line that leaves the plot.
    Line {
        color: RGBColor,
        dashed: bool,
        cross: bool,
    },
    /// A filled box (a band).
    Fill(RGBColor),
}

/// One entry of the key: a sample and its text lines.
struct KeyEntry {
    sample: Sample,
    text: Vec<String>,
}

impl LineChart {
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let band_points = self
            .band
            .iter()
            .flat_map(|b| b.lower.iter().chain(&b.upper));
        // Lines that are clipped do not set the axes, unless every line is.
        let all_clipped = self.lines.iter().all(|l| l.clipped.is_some());
        let points = self
            .lines
            .iter()
            .filter(|l| all_clipped || l.clipped.is_none())
            .flat_map(|l| &l.points)
            .chain(band_points);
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

    /// For each line that oscillates too densely to draw as a line (more than one turn
    /// per [`DENSE_PIXELS`] pixels across), its lower and upper envelope. Clipped
    /// (diverged) lines are drawn as lines.
    fn envelopes(&self) -> Vec<Option<(Polyline, Polyline)>> {
        let (x, _) = self.bounds();
        self.lines
            .iter()
            .map(|line| {
                if line.clipped.is_some() {
                    None
                } else {
                    envelope(&line.points, x, PLOT_COLUMNS)
                }
            })
            .collect()
    }

    /// Whether a line is drawn as its envelope (it oscillates too densely to show as a
    /// line).
    pub(crate) fn has_dense_line(&self) -> bool {
        self.envelopes().iter().any(Option::is_some)
    }

    /// The key's entries, given which lines leave the axes and which are drawn as their
    /// envelopes.
    fn key(&self, leaves: &[bool], dense: &[bool]) -> Vec<KeyEntry> {
        let mut entries = Vec::new();
        if let Some(band) = &self.band {
            entries.push(KeyEntry {
                sample: Sample::Fill(band_fill(band.color)),
                text: vec![band.label.clone()],
            });
        }
        for ((line, &left), &dense) in self.lines.iter().zip(leaves).zip(dense) {
            let Some(label) = &line.label else { continue };
            let mut text = vec![label.clone()];
            if dense {
                text.push("dense oscillation: envelope of its peaks".into());
            }
            if let Some(why) = &line.clipped {
                text.push(if left {
                    format!("{why}: clipped, × where it leaves")
                } else {
                    why.clone()
                });
            }
            entries.push(KeyEntry {
                sample: Sample::Line {
                    color: line.color,
                    dashed: line.dashed,
                    cross: left,
                },
                text,
            });
        }
        entries
    }

    /// Width of the key column right of the plot (px); 0 without a key.
    fn key_width(&self) -> u32 {
        let leaves: Vec<bool> = self.lines.iter().map(|l| l.clipped.is_some()).collect();
        let dense: Vec<bool> = self.envelopes().iter().map(Option::is_some).collect();
        let widest = self
            .key(&leaves, &dense)
            .iter()
            .flat_map(|e| &e.text)
            .map(|t| text_width(t, KEY_FONT))
            .max();
        widest.map_or(0, |w| (w + KEY_TEXT_LEFT as u32 + 24).clamp(140, 520))
    }
}

/// Draws `entries` in a framed box at the top of `area` (the column right of the plot).
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[KeyEntry],
    top: i32,
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let (width, _) = area.dim_in_pixel();
    let lines: usize = entries.iter().map(|e| e.text.len()).sum();
    let bottom = top + 8 + KEY_LINE * lines as i32 + 4 * (entries.len() as i32 - 1) + 6;
    let right = width as i32 - 12;
    area.draw(&Rectangle::new(
        [(0, top), (right, bottom)],
        KEY_BORDER.stroke_width(1),
    ))
    .map_err(drawing)?;
    let style = ("sans-serif", KEY_FONT)
        .into_font()
        .into_text_style(area)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut y = top + 8 + KEY_LINE / 2;
    for entry in entries {
        match entry.sample {
            Sample::Line {
                color,
                dashed,
                cross,
            } => {
                let style = color.stroke_width(2);
                if dashed {
                    for x in [8, 20] {
                        area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], style))
                            .map_err(drawing)?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(8, y), (30, y)], style))
                        .map_err(drawing)?;
                }
                if cross {
                    area.draw(&Cross::new((19, y + KEY_LINE), 5, style))
                        .map_err(drawing)?;
                }
            }
            Sample::Fill(color) => {
                area.draw(&Rectangle::new([(8, y - 6), (30, y + 6)], color.filled()))
                    .map_err(drawing)?;
            }
        }
        for text in &entry.text {
            area.draw(&Text::new(text.as_str(), (KEY_TEXT_LEFT, y), style.clone()))
                .map_err(drawing)?;
            y += KEY_LINE;
        }
        y += 4;
    }
    Ok(())
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        (CHART_WIDTH + self.key_width(), CHART_HEIGHT)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        _vector: bool,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(drawing)?;
        let ((x0, x1), (y0, y1)) = self.bounds();
        // The key goes right of the plot: it never covers a curve.
        let (plot, key_area) = root.split_horizontally(CHART_WIDTH);
        let mut chart = ChartBuilder::on(&plot)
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
            .x_label_formatter(&tick_labels(x0, x1))
            .y_label_formatter(&tick_labels(y0, y1))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(drawing)?;
        // The band over the grid, in the opaque colour of a quarter of its own over
        // white: a translucent polygon blends every pixel, which took a quarter of the
        // drawing of a sheet's y_free_nodes (13 of 45 M instructions).
        if let Some(band) = &self.band {
            let outline: Vec<(f64, f64)> = band
                .lower
                .iter()
                .copied()
                .chain(band.upper.iter().rev().copied())
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    band_fill(band.color).filled(),
                )))
                .map_err(drawing)?;
        }
        let mut leaves = Vec::with_capacity(self.lines.len());
        let envelopes = self.envelopes();
        for (line, envelope) in self.lines.iter().zip(&envelopes) {
            let style = line.color.stroke_width(2);
            if let Some((lower, upper)) = envelope {
                for edge in [lower, upper] {
                    chart
                        .draw_series(LineSeries::new(edge.iter().copied(), style))
                        .map_err(drawing)?;
                }
                leaves.push(false);
                continue;
            }
            let (pieces, exits) = if line.clipped.is_some() {
                clip_to(&line.points, (x0, x1), (y0, y1))
            } else {
                (vec![line.points.clone()], Vec::new())
            };
            for piece in pieces {
                let points = piece.into_iter();
                if line.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(points, 8, 5, style))
                        .map_err(drawing)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(points, style))
                        .map_err(drawing)?;
                }
            }
            chart
                .draw_series(exits.iter().map(|&exit| Cross::new(exit, 7, style)))
                .map_err(drawing)?;
            leaves.push(!exits.is_empty());
        }
        let top = chart.plotting_area().get_base_pixel().1;
        let dense: Vec<bool> = envelopes.iter().map(Option::is_some).collect();
        draw_key(&key_area, &self.key(&leaves, &dense), top)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::envelope;

    #[test]
    fn a_tick_a_rounding_error_below_zero_reads_zero() {
        use super::tick_label;
        assert_eq!(tick_label(&-1e-17), "0.0");
        assert_eq!(tick_label(&-0.0), "0.0");
        assert_eq!(tick_label(&0.0), "0.0");
        assert_eq!(tick_label(&-0.5), "-0.5");
        assert_eq!(tick_label(&-0.02), "-0.02");
    }

    #[test]
    fn ticks_too_close_for_plotters_digits_are_labelled_in_exponent_form() {
        use super::tick_labels;
        // A micrometre sheet: plotters reads every tick `0.0`.
        let micro = tick_labels(-1e-6, 4e-6);
        let labels: Vec<String> = [-1e-6, 0.0, 5e-7, 1e-6, 1.5e-6, 4e-6]
            .iter()
            .map(&micro)
            .collect();
        assert_eq!(
            labels,
            ["-1.0e-6", "0", "5.0e-7", "1.0e-6", "1.5e-6", "4.0e-6"]
        );
        // An energy axis of -450000 … 250000 J: "-4.0e5", not "-400000.0".
        let joules = tick_labels(-450_000.0, 250_000.0);
        assert_eq!(joules(&-400_000.0), "-4.0e5");
        assert_eq!(joules(&200_000.0), "2.0e5");
        assert_eq!(joules(&0.0), "0");
        // Offset coordinates whose exponent form is no shorter keep plotters' label.
        let utm = tick_labels(4_999_980.0, 5_000_020.0);
        assert_eq!(utm(&4_999_998.5), super::tick_label(&4_999_998.5));
        // Ordinary spans keep plotters' labels.
        let metres = tick_labels(-0.2, 1.4);
        assert_eq!(metres(&0.4), super::tick_label(&0.4));
        assert_eq!(metres(&-0.0), "0.0");
    }

    #[test]
    fn only_visible_dense_oscillation_is_drawn_as_its_envelope() {
        let columns = 896;
        // 200 periods of a unit sine over 100 s: dense; its envelope is ±1.
        let sine: Vec<(f64, f64)> = (0..=40_000)
            .map(|k| {
                let t = k as f64 * 100.0 / 40_000.0;
                (t, (std::f64::consts::TAU * 2.0 * t).sin())
            })
            .collect();
        let (lower, upper) = envelope(&sine, (0.0, 100.0), columns).expect("dense");
        assert!(upper[1..upper.len() - 1]
            .iter()
            .all(|p| (p.1 - 1.0).abs() < 1e-3));
        assert!(lower[1..lower.len() - 1]
            .iter()
            .all(|p| (p.1 + 1.0).abs() < 1e-3));
        // It ends at t = 100 s on a zero crossing: the edges stay at ±1 to the end.
        for (edge, level) in [(&upper, 1.0), (&lower, -1.0)] {
            let end = edge[edge.len() - 1];
            assert_eq!(end.0, 100.0);
            assert!((end.1 - level).abs() < 1e-3, "ends at {end:?}");
        }
        // A decay to rest with wiggles of 1e-9 at the end: drawn as a line.
        let settled: Vec<(f64, f64)> = (0..=4_000)
            .map(|k| {
                let t = k as f64 * 0.025;
                let wiggle = if k % 2 == 0 { 1e-9 } else { -1e-9 };
                (t, (-t).exp() * (3.0 * t).cos() + wiggle)
            })
            .collect();
        assert!(envelope(&settled, (0.0, 100.0), columns).is_none());
    }
}
