//! The network's shape: springs as lines coloured by strain, free and fixed nodes with
//! their own markers, the obstacles, in metres on both axes at an equal scale. A 3D
//! network is drawn in a fixed oblique view ([`Projection::OBLIQUE`]), so that its depth
//! shows: a side view (x against z) draws a tensegrity prism as a flat rectangle.
//!
//! plotters draws the title, axes and key; the springs, markers and obstacles are a
//! [`Scene`] springnet draws itself (see [`super::scene`]).

use super::chart::{padded, Chart, KEY_BORDER};
use super::scene::{Layer, Mark, PixelRect, Scene};
use super::{drawing, Figure};
use crate::network::Network;
use crate::physics::contact::{Obstacle, Shape};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::cell::Cell;

/// An SVG draws at most this many springs (every n-th beyond it), so that a snapshot of a
/// large network stays a file a browser opens; the PNG draws every spring.
pub const SVG_MAX_SPRINGS: usize = 20_000;
/// Free nodes get markers up to this many (beyond it the springs show them, and markers
/// would hide the springs' colours).
pub const MAX_FREE_MARKERS: usize = 300;
/// The share of springs whose strain sets the colour scale when a few springs are far
/// more strained than the rest (see [`StrainRange::scale`]).
pub const STRAIN_QUANTILE: f64 = 0.95;
/// Strain colours: this many classes on each side of 0 (an SVG path each).
const STRAIN_CLASSES: i32 = 32;
/// Strain colours per side in the animation ([`ShapeFigure::palette_strains`]): every
/// fourth class, so that the GIF palette holds each one exactly.
pub(crate) const PALETTE_STRAIN_LEVELS: i32 = 8;

/// The animation's strain colours, most compressed first: those of the classes
/// [`ShapeFigure::palette_strains`] draws, springs and colour bar alike.
pub(crate) fn palette_strain_colors() -> Vec<RGBColor> {
    (-PALETTE_STRAIN_LEVELS..=PALETTE_STRAIN_LEVELS)
        .map(|level| strain_color(f64::from(level) / f64::from(PALETTE_STRAIN_LEVELS)))
        .collect()
}

const TITLE_HEIGHT: u32 = 40;
const MARGIN: u32 = 12;
const X_LABELS: u32 = 45;
const Y_LABELS: u32 = 75;
/// Width of the column right of the plot that holds the key: the strain colour bar and
/// the node markers (px). Outside the plot, it never covers the network.
const KEY_WIDTH: u32 = 180;
/// Font size of the key's text.
const KEY_FONT: u32 = 14;

/// How positions are seen: two of their coordinates, or a 3D network from an angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Coordinate `across` across, coordinate `up` up (2D: x and y).
    Plane {
        /// Coordinate drawn across.
        across: usize,
        /// Coordinate drawn up.
        up: usize,
    },
    /// An orthographic view of a 3D network from `azimuth` degrees about z (0: looking
    /// along +y) and `elevation` degrees above the x–y plane; z stays up, lengths along
    /// the screen are true lengths.
    Oblique {
        /// Turn about z (degrees).
        azimuth: f64,
        /// Height of the eye (degrees).
        elevation: f64,
    },
}

impl Projection {
    /// The view of 3D networks: from 30° about z and 20° above, so that x, y and z all
    /// show (a 3-strut prism shows both triangles and its twist).
    pub const OBLIQUE: Projection = Projection::Oblique {
        azimuth: 30.0,
        elevation: 20.0,
    };

    /// The view springnet draws a `dim`-D network in.
    pub fn for_dim(dim: usize) -> Self {
        if dim == 3 {
            Self::OBLIQUE
        } else {
            Projection::Plane { across: 0, up: 1 }
        }
    }

    /// `p` (m) across and up the view (m).
    pub fn project(&self, p: &[f64]) -> (f64, f64) {
        match *self {
            Projection::Plane { across, up } => (p[across], p[up]),
            Projection::Oblique { azimuth, elevation } => {
                let (sa, ca) = azimuth.to_radians().sin_cos();
                let (se, ce) = elevation.to_radians().sin_cos();
                let across = p[0] * ca - p[1] * sa;
                let depth = p[0] * sa + p[1] * ca;
                (across, p[2] * ce + depth * se)
            }
        }
    }

    /// The axis names of the picture.
    fn axis_names(&self) -> (String, String) {
        let names = ["x (m)", "y (m)", "z (m)"];
        match *self {
            Projection::Plane { across, up } => (names[across].into(), names[up].into()),
            Projection::Oblique { azimuth, elevation } => (
                format!("across the view (m): seen from {azimuth}° about z, {elevation}° up"),
                "up the view (m)".into(),
            ),
        }
    }
}

/// Axes shared by every snapshot of a run, at an equal scale.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeView {
    /// How positions become the picture's two axes.
    pub projection: Projection,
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
    /// Some springs are more strained than `strain_scale` (drawn in the end colours; the
    /// key says `≥`).
    pub strain_saturated: bool,
    /// Obstacles drawn with the network.
    pub obstacles: Vec<Obstacle>,
}

/// The largest and a typical (the [`STRAIN_QUANTILE`]) `|ε|` of a network's springs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StrainRange {
    /// The largest `|ε|`.
    pub largest: f64,
    /// `|ε|` of the spring at [`STRAIN_QUANTILE`] in order of `|ε|`.
    pub typical: f64,
}

impl StrainRange {
    /// The strains of `network`'s springs at `positions` (broken springs, of stiffness
    /// 0, left out).
    pub fn of(network: &Network, positions: &[f64]) -> Self {
        let dim = network.dim();
        let mut strains: Vec<f64> = network
            .springs()
            .iter()
            .filter(|s| s.stiffness > 0.0)
            .map(|s| s.strain_at(positions, dim).abs())
            .filter(|e| e.is_finite())
            .collect();
        if strains.is_empty() {
            return Self::default();
        }
        let largest = strains.iter().copied().fold(0.0, f64::max);
        let k = ((strains.len() - 1) as f64 * STRAIN_QUANTILE).round() as usize;
        let (_, typical, _) = strains.select_nth_unstable_by(k, f64::total_cmp);
        Self {
            largest,
            typical: *typical,
        }
    }

    /// Both ranges together (the larger of each).
    pub fn merge(self, other: Self) -> Self {
        Self {
            largest: self.largest.max(other.largest),
            typical: self.typical.max(other.typical),
        }
    }

    /// The colour scale and whether springs beyond it are saturated: the largest `|ε|`,
    /// unless it is over 2× the typical one (a crack tip, a pulled row); then the
    /// typical, so that the rest of the network is not all grey.
    pub fn scale(&self) -> (f64, bool) {
        if self.typical > 0.0 && self.largest > 2.0 * self.typical {
            (self.typical, true)
        } else {
            (self.largest, false)
        }
    }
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
        Self::fit_around(network, frames, Vec::new(), width)
    }

    /// [`fit_width`](Self::fit_width), the axes also holding `obstacles` (drawn with the
    /// network): a sphere or circle whole, a plane where it is nearest the network's
    /// middle.
    pub fn fit_around<'a>(
        network: &Network,
        frames: impl IntoIterator<Item = &'a [f64]>,
        obstacles: Vec<Obstacle>,
        width: u32,
    ) -> Self {
        let dim = network.dim();
        let projection = Projection::for_dim(dim);
        let (mut a0, mut a1, mut u0, mut u1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        let (mut low, mut high) = (vec![f64::INFINITY; dim], vec![f64::NEG_INFINITY; dim]);
        let mut strains = StrainRange::default();
        let mut hold = |(a, u): (f64, f64)| {
            if a.is_finite() && u.is_finite() {
                a0 = a0.min(a);
                a1 = a1.max(a);
                u0 = u0.min(u);
                u1 = u1.max(u);
            }
        };
        for positions in frames {
            if positions.len() == network.dof_count() {
                strains = strains.merge(StrainRange::of(network, positions));
            }
            for node in positions.chunks_exact(dim) {
                if node.iter().all(|v| v.is_finite()) {
                    for d in 0..dim {
                        low[d] = low[d].min(node[d]);
                        high[d] = high[d].max(node[d]);
                    }
                }
                hold(projection.project(node));
            }
        }
        if low[0].is_finite() {
            let middle: Vec<f64> = (0..dim).map(|d| 0.5 * (low[d] + high[d])).collect();
            for obstacle in &obstacles {
                match &obstacle.shape {
                    Shape::Plane { point, normal } => {
                        let off: f64 = (0..dim).map(|d| (middle[d] - point[d]) * normal[d]).sum();
                        let foot: Vec<f64> =
                            (0..dim).map(|d| middle[d] - off * normal[d]).collect();
                        hold(projection.project(&foot));
                    }
                    Shape::Sphere { center, radius } => {
                        let (a, u) = projection.project(center);
                        hold((a - radius, u - radius));
                        hold((a + radius, u + radius));
                    }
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
        let mut view = Self {
            projection,
            across,
            up,
            width,
            area: (plot_width, plot_height),
            strain_scale: 0.0,
            strain_saturated: false,
            obstacles,
        };
        view.set_strains(strains);
        view
    }

    /// Colours strains against `strains` ([`StrainRange::scale`]).
    pub fn set_strains(&mut self, strains: StrainRange) {
        (self.strain_scale, self.strain_saturated) = strains.scale();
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
            palette_strains: false,
            pixels: Cell::new(None),
            cache: None,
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

/// Where the plot area's corners `(across.0, up.0)` and `(across.1, up.1)` landed (px).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlotPixels {
    low: (f64, f64),
    high: (f64, f64),
    /// Every `stride`-th spring is drawn (SVGs of very large networks).
    stride: usize,
}

/// The bitmap of a shape picture without its title, shared by the snapshots of one view
/// (they differ only in their title and, after breaks, the key): drawn once, copied.
#[derive(Debug, Default)]
pub struct FrameCache(std::sync::Mutex<Option<(usize, PlotPixels, super::pixels::Pixels)>>);

/// One drawn shape.
pub struct ShapeFigure<'a> {
    view: &'a ShapeView,
    network: &'a Network,
    positions: &'a [f64],
    title: String,
    /// Text at the right of the title (the animation's time stamp).
    pub stamp: Option<String>,
    /// Strain colours in [`PALETTE_STRAIN_LEVELS`] steps per side, the colour bar in as
    /// many bands (the animation: its palette holds exactly these colours, so the bar
    /// shows the springs' colours, not the palette's nearest).
    pub palette_strains: bool,
    /// The plot area of the last drawing, for the scene.
    pixels: Cell<Option<PlotPixels>>,
    /// Where the bitmap without the title is kept between snapshots.
    cache: Option<&'a FrameCache>,
}

impl<'a> ShapeFigure<'a> {
    /// The figure, its bitmap drawn over the copy `cache` keeps of its frame.
    pub fn with_cache(mut self, cache: &'a FrameCache) -> Self {
        self.cache = Some(cache);
        self
    }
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
/// Colour of the markers of nodes a moving `[[motion]]` prescribes (a grip).
const MOVED_COLOR: RGBColor = RGBColor(44, 160, 44);
/// Colour of broken springs (dashed).
const BROKEN_COLOR: RGBColor = RGBColor(170, 170, 170);
/// Colour of obstacles.
const OBSTACLE_COLOR: RGBColor = RGBColor(60, 60, 60);

/// What the key lists below the strain colours.
enum KeyItem {
    Free,
    Fixed,
    Moved(String),
    Broken(usize),
    Obstacle(String),
}

/// Which nodes a moving `[[motion]]` prescribes (a grip, drawn neither as free nor as
/// fixed, though [`Network::fixed_nodes`] counts those with every DOF prescribed), and
/// their key text: `moved (motion[0])`, `moved (motion[0], [2])`.
fn moved_nodes(network: &Network) -> (Vec<bool>, String) {
    let mut moved = vec![false; network.node_count()];
    let mut motions = Vec::new();
    for (k, motion) in network.loading().motions().iter().enumerate() {
        if !motion.moves() {
            continue;
        }
        motions.push(k);
        for &n in &motion.nodes {
            if n < moved.len() {
                moved[n] = true;
            }
        }
    }
    let list: Vec<String> = motions
        .iter()
        .enumerate()
        .map(|(i, k)| {
            if i == 0 {
                format!("motion[{k}]")
            } else {
                format!("[{k}]")
            }
        })
        .collect();
    (moved, format!("moved ({})", list.join(", ")))
}

impl ShapeFigure<'_> {
    /// The key in `area`, the column right of the plot, in a framed box: the strain
    /// colour bar with its values (`−scale`, 0, `+scale`, and halfway when there is room),
    /// the node markers, broken springs, obstacles and, in 3D, the directions of x, y, z.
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
        let (moved, moved_label) = moved_nodes(self.network);
        let moved_count = moved.iter().filter(|m| **m).count();
        let fixed_count = (0..fixed.len()).filter(|&n| fixed[n] && !moved[n]).count();
        let free_count = fixed.len() - fixed_count - moved_count;
        let broken = self.broken_count();
        let mut items = Vec::new();
        if free_count > 0 && free_count <= MAX_FREE_MARKERS {
            items.push(KeyItem::Free);
        }
        if fixed_count > 0 {
            items.push(KeyItem::Fixed);
        }
        if moved_count > 0 {
            items.push(KeyItem::Moved(moved_label));
        }
        if broken > 0 {
            items.push(KeyItem::Broken(broken));
        }
        for (k, o) in self.view.obstacles.iter().enumerate() {
            let kind = match (&o.shape, self.network.dim()) {
                (Shape::Plane { .. }, 2) => "ground",
                (Shape::Plane { .. }, _) => "plane",
                (Shape::Sphere { .. }, 2) => "circle",
                (Shape::Sphere { .. }, _) => "sphere",
            };
            let number = if self.view.obstacles.len() > 1 {
                format!(" {k}")
            } else {
                String::new()
            };
            items.push(KeyItem::Obstacle(format!(
                "{kind}{number}, μ {}",
                o.friction
            )));
        }
        let triad = matches!(self.view.projection, Projection::Oblique { .. });
        let below = items.len() as i32 * row + if triad { 70 } else { 0 };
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
            let bar_bottom = (bottom - 10 - below - 8).max(bar_top + 20);
            let bar_height = bar_bottom - bar_top;
            let steps = if self.palette_strains {
                2 * PALETTE_STRAIN_LEVELS + 1
            } else {
                (bar_height / 3).clamp(8, 64)
            };
            for k in 0..steps {
                let (y0, y1) = (
                    bar_top + bar_height * k / steps,
                    bar_top + bar_height * (k + 1) / steps,
                );
                let relative = if self.palette_strains {
                    f64::from(PALETTE_STRAIN_LEVELS - k) / f64::from(PALETTE_STRAIN_LEVELS)
                } else {
                    1.0 - 2.0 * (f64::from(k) + 0.5) / f64::from(steps)
                };
                area.draw(&Rectangle::new(
                    [(x, y0), (x + 16, y1)],
                    strain_color(relative).filled(),
                ))
                .map_err(drawing)?;
            }
            let e = format_strain(scale);
            let half = format_strain(0.5 * scale);
            let (over, under) = if self.view.strain_saturated {
                ("≥ ", "≤ ")
            } else {
                ("", "")
            };
            // The ends' words where the box has room for them: "≤ −2.01e-5 compressed"
            // ran past the box and off the picture (hostile trial 7); the colours and the
            // signs still tell which end is which.
            let room = (right - x - 25 - 4).max(0) as u32;
            let key_font = ("sans-serif", KEY_FONT).into_font();
            let end = |value: String, word: &str| {
                end_label(value, word, room, |t| text_width(area, t, &key_font))
            };
            let mut ticks = vec![
                (1.0, end(format!("{over}+{e}"), "stretched")),
                (0.0, "0".to_string()),
                (-1.0, end(format!("{under}−{e}"), "compressed")),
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
        for item in &items {
            let label = match item {
                KeyItem::Free => {
                    area.draw(&Circle::new((x + 9, y), 5, FREE_COLOR.filled()))
                        .map_err(drawing)?;
                    "free nodes".to_string()
                }
                KeyItem::Fixed => {
                    area.draw(&TriangleMarker::new((x + 9, y), 7, FIXED_COLOR.filled()))
                        .map_err(drawing)?;
                    "fixed nodes".to_string()
                }
                KeyItem::Moved(label) => {
                    area.draw(&TriangleMarker::new((x + 9, y), 7, MOVED_COLOR.filled()))
                        .map_err(drawing)?;
                    label.clone()
                }
                KeyItem::Broken(n) => {
                    for dx in [0, 10] {
                        area.draw(&PathElement::new(
                            vec![(x + dx, y), (x + dx + 6, y)],
                            BROKEN_COLOR.stroke_width(2),
                        ))
                        .map_err(drawing)?;
                    }
                    format!("broken (dashed): {n}")
                }
                KeyItem::Obstacle(label) => {
                    area.draw(&PathElement::new(
                        vec![(x, y), (x + 18, y)],
                        OBSTACLE_COLOR.stroke_width(2),
                    ))
                    .map_err(drawing)?;
                    label.clone()
                }
            };
            text(&label, (x + 25, y))?;
            y += row;
        }
        if triad {
            // The directions of x, y and z in the view, from one corner.
            let origin = (x + 30, y + 30);
            for (axis, name) in ["x", "y", "z"].iter().enumerate() {
                let mut unit = [0.0; 3];
                unit[axis] = 1.0;
                let (a, u) = self.view.projection.project(&unit);
                let tip = (
                    origin.0 + (24.0 * a).round() as i32,
                    origin.1 - (24.0 * u).round() as i32,
                );
                area.draw(&PathElement::new(vec![origin, tip], BLACK.stroke_width(1)))
                    .map_err(drawing)?;
                let label = (
                    origin.0 + (32.0 * a).round() as i32 - 4,
                    origin.1 - (32.0 * u).round() as i32,
                );
                text(name, label)?;
            }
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
        self.draw_frame(root, vector)?;
        self.draw_title(&root.split_vertically(TITLE_HEIGHT).0)
    }

    /// The title over a copy of the rest (axes, grid, key), drawn once per
    /// [`FrameCache`] and key.
    fn draw_bitmap(&self, rgb: &mut [u8]) -> Result<(), String> {
        let size = self.size();
        let Some(cache) = self.cache else {
            let root = super::canvas::Canvas::with_buffer(rgb, size).into_drawing_area();
            self.draw(&root, false)?;
            return root.present().map_err(drawing);
        };
        let key = self.broken_count();
        let mut cached = cache.0.lock().unwrap_or_else(|e| e.into_inner());
        match &*cached {
            Some((k, pixels, frame)) if *k == key && frame.len() == rgb.len() => {
                rgb.copy_from_slice(frame);
                self.pixels.set(Some(*pixels));
            }
            _ => {
                {
                    let root = super::canvas::Canvas::with_buffer(rgb, size).into_drawing_area();
                    self.draw_frame(&root, false)?;
                    root.present().map_err(drawing)?;
                }
                if let Some(pixels) = self.pixels.get() {
                    // In a kept buffer: a fresh 2 MB copy cost the first snapshot 0.5 ms
                    // of page faults (the 40 × 40 sheet).
                    *cached = Some((key, pixels, super::pixels::Pixels::copy_of(rgb)));
                }
            }
        }
        drop(cached);
        let root = super::canvas::Canvas::with_buffer(rgb, size).into_drawing_area();
        self.draw_title(&root.split_vertically(TITLE_HEIGHT).0)?;
        root.present().map_err(drawing)
    }

    fn scene(&self) -> Option<Scene> {
        let pixels = self.pixels.get()?;
        let view = self.view;
        let sx = (pixels.high.0 - pixels.low.0) / (view.across.1 - view.across.0);
        let sy = (pixels.high.1 - pixels.low.1) / (view.up.1 - view.up.0);
        let to_pixels = |(a, u): (f64, f64)| {
            (
                pixels.low.0 + (a - view.across.0) * sx,
                pixels.low.1 + (u - view.up.0) * sy,
            )
        };
        let dim = self.network.dim();
        let point = |node: usize| {
            to_pixels(
                view.projection
                    .project(&self.positions[node * dim..(node + 1) * dim]),
            )
        };
        let springs = self.network.springs();
        let scale = view.strain_scale;
        let width = match springs.len() {
            0..=1_000 => 2.0,
            1_001..=5_000 => 1.5,
            _ => 1.0,
        };
        // One layer per colour class, from most compressed to most stretched.
        let classes = (2 * STRAIN_CLASSES + 1) as usize;
        let mut by_class: Vec<Vec<[f64; 4]>> = vec![Vec::new(); classes];
        let mut broken = Vec::new();
        let mut lengths = Vec::with_capacity(springs.len().min(4096));
        for s in springs.iter().step_by(pixels.stride) {
            let (a, b) = (point(s.i), point(s.j));
            let segment = [a.0, a.1, b.0, b.1];
            if !segment.iter().all(|v| v.is_finite()) {
                continue;
            }
            if lengths.len() < 4096 {
                lengths.push((b.0 - a.0).hypot(b.1 - a.1));
            }
            if s.stiffness == 0.0 {
                broken.push(segment);
                continue;
            }
            let relative = if scale > 0.0 {
                (s.strain_at(self.positions, dim) / scale).clamp(-1.0, 1.0)
            } else {
                0.0
            };
            let class = if self.palette_strains {
                let level = (relative * f64::from(PALETTE_STRAIN_LEVELS)).round() as i32;
                level * (STRAIN_CLASSES / PALETTE_STRAIN_LEVELS) + STRAIN_CLASSES
            } else {
                (relative * f64::from(STRAIN_CLASSES)).round() as i32 + STRAIN_CLASSES
            };
            by_class[class.clamp(0, 2 * STRAIN_CLASSES) as usize].push(segment);
        }
        let mut layers: Vec<Layer> = by_class
            .into_iter()
            .enumerate()
            .map(|(class, segments)| Layer {
                class: "springs",
                color: strain_color(
                    (class as f64 - f64::from(STRAIN_CLASSES)) / f64::from(STRAIN_CLASSES),
                ),
                width,
                dashed: false,
                mark: Mark::Segments(segments),
            })
            .collect();
        layers.push(Layer {
            class: "broken-springs",
            color: BROKEN_COLOR,
            width,
            dashed: true,
            mark: Mark::Segments(broken),
        });
        let clip = PixelRect {
            left: pixels.low.0.min(pixels.high.0),
            right: pixels.low.0.max(pixels.high.0),
            top: pixels.low.1.min(pixels.high.1),
            bottom: pixels.low.1.max(pixels.high.1),
        };
        // The obstacles first, under the springs: a spring lying on a floor (the walker's
        // stride spring) was hidden under its ground line (newcomer trial 4).
        let obstacles = view.obstacles.iter().map(|obstacle| Layer {
            class: "obstacle",
            color: OBSTACLE_COLOR,
            width: 2.0,
            dashed: false,
            mark: Mark::Segments(self.obstacle_segments(obstacle, &to_pixels, sx)),
        });
        layers.splice(0..0, obstacles);
        // Markers no wider than about a third of a typical spring, so that they never
        // hide the springs between neighbours (a row of anchors).
        let typical = if lengths.is_empty() {
            f64::INFINITY
        } else {
            let k = lengths.len() / 2;
            *lengths.select_nth_unstable_by(k, f64::total_cmp).1
        };
        let fixed = self.network.fixed_nodes();
        let (moved, _) = moved_nodes(self.network);
        let moved_count = moved.iter().filter(|m| **m).count();
        let fixed_count = (0..fixed.len()).filter(|&n| fixed[n] && !moved[n]).count();
        let free_count = fixed.len() - fixed_count - moved_count;
        let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        if free_count > 0 && free_count <= MAX_FREE_MARKERS {
            let radius = if free_count <= 200 { 5.0 } else { 2.0 };
            layers.push(Layer {
                class: "free-nodes",
                color: FREE_COLOR,
                width: 1.0,
                dashed: false,
                mark: Mark::Discs(
                    f64::min(radius, (0.2 * typical).max(1.5)),
                    (0..fixed.len())
                        .filter(|&n| !fixed[n] && !moved[n])
                        .map(point)
                        .filter(finite)
                        .collect(),
                ),
            });
        }
        if fixed_count > 0 {
            let size = if fixed_count <= 200 { 7.0 } else { 3.5 };
            // Under the springs and free nodes: a row of nodes pulled close to its
            // anchors stays in sight.
            layers.insert(
                0,
                Layer {
                    class: "fixed-nodes",
                    color: FIXED_COLOR,
                    width: 1.0,
                    dashed: false,
                    mark: Mark::Triangles(
                        f64::min(size, (0.3 * typical).max(2.0)),
                        (0..fixed.len())
                            .filter(|&n| fixed[n] && !moved[n])
                            .map(point)
                            .filter(finite)
                            .collect(),
                    ),
                },
            );
        }
        if moved_count > 0 {
            let size = if moved_count <= 200 { 7.0 } else { 3.5 };
            layers.push(Layer {
                class: "moved-nodes",
                color: MOVED_COLOR,
                width: 1.0,
                dashed: false,
                mark: Mark::Triangles(
                    f64::min(size, (0.3 * typical).max(2.0)),
                    (0..moved.len())
                        .filter(|&n| moved[n])
                        .map(point)
                        .filter(finite)
                        .collect(),
                ),
            });
        }
        Some(Scene { clip, layers })
    }
}

/// The steps of [`ShapeFigure`]'s drawing.
impl ShapeFigure<'_> {
    /// Everything but the title: the white ground, axes, grid and key; remembers where
    /// the plot area landed for [`Figure::scene`].
    fn draw_frame<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        vector: bool,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(drawing)?;
        let body = root.split_vertically(TITLE_HEIGHT).1;
        let (plot, key) = body.split_horizontally(self.view.width.saturating_sub(KEY_WIDTH));
        let chart = self.chart_on(&plot)?;
        let view = self.view;
        let corner = |a: f64, u: f64| {
            let (px, py) = chart.backend_coord(&(a, u));
            (f64::from(px), f64::from(py))
        };
        let stride = if vector { self.svg_stride() } else { 1 };
        self.pixels.set(Some(PlotPixels {
            low: corner(view.across.0, view.up.0),
            high: corner(view.across.1, view.up.1),
            stride,
        }));
        self.draw_key(&key, stride)
    }

    /// Springs of stiffness 0 (broken), which the key counts.
    fn broken_count(&self) -> usize {
        self.network
            .springs()
            .iter()
            .filter(|s| s.stiffness == 0.0)
            .count()
    }

    /// The title, centred in the strip `top`, shortened to fit beside the time stamp.
    fn draw_title<DB: DrawingBackend>(&self, top: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let centre = (self.view.width as i32 / 2, TITLE_HEIGHT as i32 / 2 + 4);
        let font = ("sans-serif", 20).into_font();
        // A centred title keeps clear of a right-aligned stamp on both sides.
        let stamp = match &self.stamp {
            Some(stamp) => text_width(top, stamp, &("sans-serif", 22).into_font()) + 2 * MARGIN,
            None => MARGIN,
        };
        let room = self.view.width.saturating_sub(2 * stamp);
        let title = fit_text(&self.title, room, |t| text_width(top, t, &font));
        top.draw(&Text::new(
            title.as_str(),
            centre,
            font.into_text_style(top)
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
        let (across, up) = view.projection.axis_names();
        chart
            .configure_mesh()
            .x_desc(across)
            .y_desc(up)
            .x_label_formatter(&super::chart::tick_labels(view.across.0, view.across.1))
            .y_label_formatter(&super::chart::tick_labels(view.up.0, view.up.1))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(drawing)?;
        Ok(chart)
    }

    /// The outline of `obstacle` in pixels, as segments: a 2D plane's ground line across
    /// the view with hatching on its solid side; a circle or a 3D sphere's outline; a 3D
    /// plane's square patch with a grid, under the network.
    fn obstacle_segments(
        &self,
        obstacle: &Obstacle,
        to_pixels: &impl Fn((f64, f64)) -> (f64, f64),
        pixels_per_metre: f64,
    ) -> Vec<[f64; 4]> {
        let view = self.view;
        let projection = view.projection;
        let mut segments = Vec::new();
        let mut line = |a: (f64, f64), b: (f64, f64)| {
            let (a, b) = (to_pixels(a), to_pixels(b));
            segments.push([a.0, a.1, b.0, b.1]);
        };
        match (&obstacle.shape, self.network.dim()) {
            (Shape::Plane { point, normal }, 2) => {
                let tangent = (-normal[1], normal[0]);
                let Some((s0, s1)) = clip_line((point[0], point[1]), tangent, view.across, view.up)
                else {
                    return segments;
                };
                let at = |s: f64| (point[0] + s * tangent.0, point[1] + s * tangent.1);
                line(at(s0), at(s1));
                // Hatches every 12 px into the solid side (against the normal), at 45°.
                let metre = 1.0 / pixels_per_metre.abs();
                let (spacing, depth) = (12.0 * metre, 9.0 * metre);
                let mut s = (s0 / spacing).ceil() * spacing;
                let mut hatches = 0;
                while s <= s1 && hatches < 2000 {
                    hatches += 1;
                    let p = at(s);
                    let q = (
                        p.0 + depth * (-normal[0] - tangent.0) / 2f64.sqrt(),
                        p.1 + depth * (-normal[1] - tangent.1) / 2f64.sqrt(),
                    );
                    line(p, q);
                    s += spacing;
                }
            }
            (Shape::Sphere { center, radius }, _) => {
                let c = projection.project(center);
                let n = 128;
                let at = |k: usize| {
                    let angle = std::f64::consts::TAU * k as f64 / n as f64;
                    (c.0 + radius * angle.cos(), c.1 + radius * angle.sin())
                };
                for k in 0..n {
                    line(at(k), at(k + 1));
                }
            }
            (Shape::Plane { point, normal }, _) => {
                // A square of the plane under the network's middle, twice its size.
                let dim = 3;
                let nodes = self.positions.chunks_exact(dim);
                let (mut low, mut high) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
                for p in nodes.filter(|p| p.iter().all(|v| v.is_finite())) {
                    for d in 0..3 {
                        low[d] = low[d].min(p[d]);
                        high[d] = high[d].max(p[d]);
                    }
                }
                if !low[0].is_finite() {
                    return segments;
                }
                let middle: Vec<f64> = (0..3).map(|d| 0.5 * (low[d] + high[d])).collect();
                let size = (0..3)
                    .map(|d| (high[d] - low[d]).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    .max(1e-9);
                let off: f64 = (0..3).map(|d| (middle[d] - point[d]) * normal[d]).sum();
                let centre: Vec<f64> = (0..3).map(|d| middle[d] - off * normal[d]).collect();
                let least = (0..3)
                    .min_by(|&a, &b| normal[a].abs().total_cmp(&normal[b].abs()))
                    .unwrap_or(0);
                let mut e = [0.0; 3];
                e[least] = 1.0;
                let cross = |a: &[f64], b: &[f64]| {
                    [
                        a[1] * b[2] - a[2] * b[1],
                        a[2] * b[0] - a[0] * b[2],
                        a[0] * b[1] - a[1] * b[0],
                    ]
                };
                let t1 = cross(normal, &e);
                let length = t1.iter().map(|v| v * v).sum::<f64>().sqrt();
                let t1 = t1.map(|v| v / length);
                let t2 = cross(normal, &t1);
                let half = size;
                let at = |a: f64, b: f64| {
                    let p: Vec<f64> = (0..3).map(|d| centre[d] + a * t1[d] + b * t2[d]).collect();
                    projection.project(&p)
                };
                let lines = 6;
                for k in 0..=lines {
                    let s = -half + 2.0 * half * k as f64 / lines as f64;
                    line(at(s, -half), at(s, half));
                    line(at(-half, s), at(half, s));
                }
            }
        }
        segments
    }

    /// The time stamp at the right end of the title band of `root` (the whole picture),
    /// beside the title: over the plot it hid whatever part of the network moved into
    /// its corner (newcomer trial 4).
    pub(crate) fn draw_stamp<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), String> {
        if let Some(stamp) = &self.stamp {
            root.draw(&Text::new(
                stamp.as_str(),
                (
                    (self.view.width - MARGIN) as i32,
                    TITLE_HEIGHT as i32 / 2 + 4,
                ),
                ("sans-serif", 22)
                    .into_font()
                    .into_text_style(root)
                    .pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .map_err(drawing)?;
        }
        Ok(())
    }
}

/// The width in pixels of `text` set in `font` on `area` (0 where it cannot be told).
fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &FontDesc<'_>,
) -> u32 {
    area.estimate_text_size(text, &TextStyle::from(font.clone()))
        .map_or(0, |(w, _)| w)
}

/// A colour bar's end label, `value` and `word` (`+0.33 stretched`), or `value` alone
/// where both would be wider than `room` pixels by `width`.
fn end_label(value: String, word: &str, room: u32, width: impl Fn(&str) -> u32) -> String {
    let full = format!("{value} {word}");
    match width(&full) <= room {
        true => full,
        false => value,
    }
}

/// `text` within `room` pixels by `width`: a scenario name too long for the picture loses
/// its middle to `…` (the part up to the first `, `; the method and time after it stay),
/// then the text its end. A long name ran off both edges and hid the time (hostile
/// trial 7).
fn fit_text(text: &str, room: u32, width: impl Fn(&str) -> u32) -> String {
    if width(text) <= room {
        return text.to_string();
    }
    let (name, rest) = text.split_at(text.find(", ").unwrap_or(text.len()));
    let name: Vec<char> = name.chars().collect();
    // The name with all but `keep` of its characters (half from each end) cut to `…`.
    let kept = |keep: usize| -> String {
        let (head, tail) = (keep.div_ceil(2), keep / 2);
        let short: String = name[..head]
            .iter()
            .chain(['…'].iter())
            .chain(&name[name.len() - tail..])
            .collect();
        format!("{short}{rest}")
    };
    // The widest that fits, by bisection (the width grows with `keep`): a name of
    // thousands of characters costs a few dozen measurements, not thousands.
    if width(&kept(0)) <= room {
        let (mut fits, mut wide) = (0, name.len());
        while wide - fits > 1 {
            let mid = (fits + wide) / 2;
            match width(&kept(mid)) <= room {
                true => fits = mid,
                false => wide = mid,
            }
        }
        return kept(fits);
    }
    let mut chars: Vec<char> = format!("…{rest}").chars().collect();
    while chars.len() > 1 && width(&chars.iter().chain(['…'].iter()).collect::<String>()) > room {
        chars.pop();
    }
    chars.iter().chain(['…'].iter()).collect()
}

/// The part `s0..s1` of the line `p + s·t` inside `[x.0, x.1] × [y.0, y.1]`, if any.
fn clip_line(p: (f64, f64), t: (f64, f64), x: (f64, f64), y: (f64, f64)) -> Option<(f64, f64)> {
    let (mut s0, mut s1) = (f64::NEG_INFINITY, f64::INFINITY);
    for (start, direction, (low, high)) in [(p.0, t.0, x), (p.1, t.1, y)] {
        if direction == 0.0 {
            if start < low || start > high {
                return None;
            }
        } else {
            let (a, b) = ((low - start) / direction, (high - start) / direction);
            s0 = s0.max(a.min(b));
            s1 = s1.min(a.max(b));
        }
    }
    (s0 < s1 && s0.is_finite() && s1.is_finite()).then_some((s0, s1))
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_bar_end_keeps_its_word_only_where_it_fits() {
        let width = |t: &str| 7 * t.chars().count() as u32;
        let end = |value: &str, room| super::end_label(value.into(), "compressed", room, width);
        assert_eq!(end("−0.33", 140), "−0.33 compressed");
        // "≤ −2.01e-5 compressed" ran past the key's box (hostile trial 7).
        assert_eq!(end("≤ −2.01e-5", 140), "≤ −2.01e-5");
    }

    #[test]
    fn a_long_name_loses_its_middle_and_the_time_stays() {
        // Ten pixels a character.
        let width = |t: &str| 10 * t.chars().count() as u32;
        let title = "a-very-long-scenario-name, newmark: t = 1 s (frame 1 of frames 0–9)";
        assert_eq!(super::fit_text(title, 1000, width), title);
        let short = super::fit_text(title, 500, width);
        assert!(width(&short) <= 500, "{short}");
        assert!(short.starts_with("a-v") && short.contains('…'), "{short}");
        assert!(
            short.ends_with(", newmark: t = 1 s (frame 1 of frames 0–9)"),
            "{short}"
        );
        // No room even for the method and time: the end goes.
        let cut = super::fit_text(title, 200, width);
        assert!(width(&cut) <= 200 && cut.ends_with('…'), "{cut}");
        // A name of 5,000 characters takes a few dozen measurements.
        let calls = std::cell::Cell::new(0);
        let huge = format!("{}, newmark: t = 1 s", "n".repeat(5000));
        let counted = |t: &str| {
            calls.set(calls.get() + 1);
            width(t)
        };
        let short = super::fit_text(&huge, 500, counted);
        assert!(width(&short) <= 500 && width(&short) > 480, "{short}");
        assert!(calls.get() <= 20, "{} measurements", calls.get());
    }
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
    fn a_3d_network_is_seen_obliquely_and_strain_sets_the_colour_scale() {
        let start = vec![0.0, 0.0, 0.0, 1.0, 5.0, -2.0];
        let network = chain(3, start.clone());
        let stretched = vec![0.0, 0.0, 0.0, 2.0, 10.0, -4.0];
        let view = ShapeView::fit(&network, [start.as_slice(), stretched.as_slice()]);
        assert_eq!(view.projection, Projection::OBLIQUE);
        assert!((view.strain_scale - 1.0).abs() < 1e-12); // twice as long: ε = 1
        assert!(!view.strain_saturated);
        for node in stretched.chunks_exact(3).chain(start.chunks_exact(3)) {
            let (a, u) = view.projection.project(node);
            assert!(view.across.0 < a && a < view.across.1);
            assert!(view.up.0 < u && u < view.up.1);
        }
        assert_eq!(strain_color(0.0), RGBColor(110, 115, 125));
        assert_eq!(strain_color(1.0), RGBColor(202, 0, 32));
        assert_eq!(strain_color(-3.0), RGBColor(33, 102, 172));
    }

    #[test]
    fn the_oblique_view_keeps_lengths_along_the_screen_and_shows_depth() {
        let p = Projection::OBLIQUE;
        // z is straight up, shortened by cos(elevation) only.
        let (a, u) = p.project(&[0.0, 0.0, 1.0]);
        assert!(a.abs() < 1e-15 && (u - 20f64.to_radians().cos()).abs() < 1e-15);
        // A horizontal unit vector across the screen keeps its length.
        let (sa, ca) = 30f64.to_radians().sin_cos();
        let (a, u) = p.project(&[ca, -sa, 0.0]);
        assert!((a - 1.0).abs() < 1e-15 && u.abs() < 1e-15);
        // Depth (away from the eye) rises on the screen: the view is from above.
        let (_, u) = p.project(&[sa, ca, 0.0]);
        assert!((u - 20f64.to_radians().sin()).abs() < 1e-15);
    }

    #[test]
    fn a_few_very_strained_springs_do_not_grey_out_the_rest() {
        // 99 springs at ε = 0.01, one at 0.5: the scale is the typical strain (the 95th
        // percentile), saturated.
        let n = 101;
        let positions: Vec<f64> = (0..n).flat_map(|i| [i as f64, 0.0]).collect();
        let network = chain(2, positions.clone());
        let mut moved = positions.clone();
        let mut x = 0.0;
        for i in 0..n {
            moved[2 * i] = x;
            x += if i == 50 { 1.5 } else { 1.01 };
        }
        let range = StrainRange::of(&network, &moved);
        assert!((range.largest - 0.5).abs() < 1e-12);
        assert!((range.typical - 0.01).abs() < 1e-12);
        assert_eq!(range.scale(), (range.typical, true));
        // Evenly strained: the largest, not saturated.
        let even = StrainRange {
            largest: 0.02,
            typical: 0.019,
        };
        assert_eq!(even.scale(), (0.02, false));
    }

    #[test]
    fn a_line_is_clipped_to_the_view() {
        let (s0, s1) = clip_line((0.0, 0.5), (1.0, 0.0), (-2.0, 3.0), (0.0, 1.0)).unwrap();
        assert_eq!((s0, s1), (-2.0, 3.0));
        assert!(clip_line((0.0, 5.0), (1.0, 0.0), (-2.0, 3.0), (0.0, 1.0)).is_none());
        let (s0, s1) = clip_line((0.0, 0.0), (0.6, 0.8), (-3.0, 3.0), (-0.8, 0.8)).unwrap();
        assert!((s0 + 1.0).abs() < 1e-12 && (s1 - 1.0).abs() < 1e-12);
    }
}
