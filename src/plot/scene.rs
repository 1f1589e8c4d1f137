//! The many-element part of a picture (a network's springs and node markers, the
//! obstacles), kept in pixel coordinates and drawn by springnet itself: rasterised
//! straight into the PNG's pixels and written to SVG as one `<path>` per style.
//!
//! plotters draws everything else (title, axes, grid, key), where the element count is
//! small. Drawing thousands of springs through it cost an SVG element, several `String`s
//! and a colour formatting per spring, which made the pictures of a 40 × 40 sheet take
//! three times as long as its simulation. Here a spring is a `M x y L x y` in its colour
//! class's path, the numbers written to one decimal of a pixel with no `String` per
//! value, and the same geometry fills the PNG, so the two files cannot disagree.

use plotters::style::RGBColor;

/// A rectangle in pixels: left, top, right, bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PixelRect {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

/// What one [`Layer`] draws at each of its places.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Mark {
    /// Line segments `[x0, y0, x1, y1]`.
    Segments(Vec<[f64; 4]>),
    /// Filled discs of this radius (px) centred on the points.
    Discs(f64, Vec<(f64, f64)>),
    /// Filled upward triangles of this half-width (px) centred on the points.
    Triangles(f64, Vec<(f64, f64)>),
}

/// Marks of one style.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layer {
    /// The SVG `class` of its path: what it is (`springs`, `broken-springs`,
    /// `free-nodes`, `fixed-nodes`, `obstacle`).
    pub class: &'static str,
    pub color: RGBColor,
    /// Line width (px) of segments.
    pub width: f64,
    /// Segments drawn dashed.
    pub dashed: bool,
    pub mark: Mark,
}

/// Layers drawn in order, clipped to `clip` (the plot area).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Scene {
    pub clip: PixelRect,
    pub layers: Vec<Layer>,
}

/// Dash pattern of dashed segments: drawn, gap (px).
const DASH: (f64, f64) = (6.0, 4.0);

impl Scene {
    /// Draws the layers into `rgb` (8-bit RGB rows, `width` pixels wide).
    pub fn rasterise(&self, rgb: &mut [u8], width: u32) {
        let height = rgb.len() / 3 / width as usize;
        let clip = PixelRect {
            left: self.clip.left.max(0.0),
            top: self.clip.top.max(0.0),
            right: self.clip.right.min(width as f64 - 1.0),
            bottom: self.clip.bottom.min(height as f64 - 1.0),
        };
        let bounds = (
            clip.left.ceil() as i64,
            clip.top.ceil() as i64,
            clip.right.floor() as i64,
            clip.bottom.floor() as i64,
        );
        let mut canvas = Canvas {
            rgb,
            width: width as usize,
            clip,
            bounds,
        };
        for layer in &self.layers {
            let c = [layer.color.0, layer.color.1, layer.color.2];
            match &layer.mark {
                Mark::Segments(segments) => {
                    for s in segments {
                        canvas.segment(s, layer.width, layer.dashed, c);
                    }
                }
                Mark::Discs(radius, centres) => {
                    for &p in centres {
                        canvas.disc(p, *radius, c);
                    }
                }
                Mark::Triangles(size, centres) => {
                    for &p in centres {
                        canvas.triangle(p, *size, c);
                    }
                }
            }
        }
    }

    /// The layers as SVG: a clip path and one `<path>` per layer.
    pub fn write_svg(&self, out: &mut Vec<u8>) {
        let r = &self.clip;
        out.extend_from_slice(b"<defs><clipPath id=\"plot-area\"><rect x=\"");
        number(out, r.left);
        out.extend_from_slice(b"\" y=\"");
        number(out, r.top);
        out.extend_from_slice(b"\" width=\"");
        number(out, r.right - r.left);
        out.extend_from_slice(b"\" height=\"");
        number(out, r.bottom - r.top);
        out.extend_from_slice(b"\"/></clipPath></defs>\n<g clip-path=\"url(#plot-area)\">\n");
        for layer in self.layers.iter().filter(|l| !l.is_empty()) {
            let color = format!(
                "#{:02X}{:02X}{:02X}",
                layer.color.0, layer.color.1, layer.color.2
            );
            out.extend_from_slice(b"<path class=\"");
            out.extend_from_slice(layer.class.as_bytes());
            out.extend_from_slice(b"\" ");
            match &layer.mark {
                Mark::Segments(segments) => {
                    out.extend_from_slice(b"fill=\"none\" stroke=\"");
                    out.extend_from_slice(color.as_bytes());
                    out.extend_from_slice(b"\" stroke-width=\"");
                    number(out, layer.width);
                    out.extend_from_slice(b"\" stroke-linecap=\"round\"");
                    if layer.dashed {
                        out.extend_from_slice(b" stroke-dasharray=\"");
                        number(out, DASH.0);
                        out.push(b' ');
                        number(out, DASH.1);
                        out.push(b'"');
                    }
                    out.extend_from_slice(b" d=\"");
                    for s in segments {
                        out.push(b'M');
                        pair(out, s[0], s[1]);
                        out.push(b'L');
                        pair(out, s[2], s[3]);
                    }
                }
                Mark::Discs(radius, centres) => {
                    out.extend_from_slice(b"fill=\"");
                    out.extend_from_slice(color.as_bytes());
                    out.extend_from_slice(b"\" stroke=\"none\" d=\"");
                    // Two half-circle arcs per disc.
                    for &(x, y) in centres {
                        out.push(b'M');
                        pair(out, x - radius, y);
                        for dx in [2.0 * radius, -2.0 * radius] {
                            out.push(b'a');
                            pair(out, *radius, *radius);
                            out.extend_from_slice(b" 0 1 0 ");
                            pair(out, dx, 0.0);
                        }
                        out.push(b'Z');
                    }
                }
                Mark::Triangles(size, centres) => {
                    out.extend_from_slice(b"fill=\"");
                    out.extend_from_slice(color.as_bytes());
                    out.extend_from_slice(b"\" stroke=\"none\" d=\"");
                    for &(x, y) in centres {
                        let [a, b, c] = triangle(x, y, *size);
                        out.push(b'M');
                        pair(out, a.0, a.1);
                        out.push(b'L');
                        pair(out, b.0, b.1);
                        out.push(b'L');
                        pair(out, c.0, c.1);
                        out.push(b'Z');
                    }
                }
            }
            out.extend_from_slice(b"\"/>\n");
        }
        out.extend_from_slice(b"</g>\n");
    }
}

impl Layer {
    fn is_empty(&self) -> bool {
        match &self.mark {
            Mark::Segments(s) => s.is_empty(),
            Mark::Discs(_, c) | Mark::Triangles(_, c) => c.is_empty(),
        }
    }
}

/// The corners of an upward triangle of half-width `size` centred (by its centroid) on
/// `(x, y)`: apex, bottom right, bottom left.
fn triangle(x: f64, y: f64, size: f64) -> [(f64, f64); 3] {
    let h = size * 3f64.sqrt();
    [
        (x, y - 2.0 * h / 3.0),
        (x + size, y + h / 3.0),
        (x - size, y + h / 3.0),
    ]
}

/// `x,y` (see [`number`]).
fn pair(out: &mut Vec<u8>, x: f64, y: f64) {
    number(out, x);
    out.push(b',');
    number(out, y);
}

/// `v` to one decimal (a tenth of a pixel), with no trailing `.0`, no `String`: `12.3`,
/// `-4`, `0`. Non-finite values are written as 0 (a point of a diverged run is never in a
/// scene: the caller leaves it out; this only keeps the file well-formed).
pub(crate) fn number(out: &mut Vec<u8>, v: f64) {
    let tenths = if v.is_finite() {
        nearest((v * 10.0).clamp(-9e17, 9e17))
    } else {
        0
    };
    if tenths < 0 {
        out.push(b'-');
    }
    let magnitude = tenths.unsigned_abs();
    let (whole, tenth) = (magnitude / 10, magnitude % 10);
    let mut digits = [0u8; 20];
    let mut k = digits.len();
    let mut rest = whole;
    loop {
        k -= 1;
        digits[k] = b'0' + (rest % 10) as u8;
        rest /= 10;
        if rest == 0 {
            break;
        }
    }
    out.extend_from_slice(&digits[k..]);
    if tenth != 0 {
        out.push(b'.');
        out.push(b'0' + tenth as u8);
    }
}

/// The integer nearest `v` (halves away from 0), without a call to `round`.
fn nearest(v: f64) -> i64 {
    (v + if v < 0.0 { -0.5 } else { 0.5 }) as i64
}

/// An RGB pixel buffer with a clip rectangle.
struct Canvas<'a> {
    rgb: &'a mut [u8],
    width: usize,
    clip: PixelRect,
    /// `clip` in whole pixels: left, top, right, bottom (inclusive).
    bounds: (i64, i64, i64, i64),
}

impl Canvas<'_> {
    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        let (left, top, right, bottom) = self.bounds;
        if x < left || x > right || y < top || y > bottom {
            return;
        }
        let at = 3 * (y as usize * self.width + x as usize);
        self.rgb[at..at + 3].copy_from_slice(&c);
    }

    /// A line `width` pixels wide: a square brush stepped along it (Bresenham), dashes
    /// counted in steps.
    fn segment(&mut self, s: &[f64; 4], width: f64, dashed: bool, c: [u8; 3]) {
        if !s.iter().all(|v| v.is_finite() && v.abs() < 1e7) {
            return;
        }
        // Skip a segment wholly outside the clip rectangle.
        let clip = self.clip;
        if s[0].max(s[2]) < clip.left - width
            || s[0].min(s[2]) > clip.right + width
            || s[1].max(s[3]) < clip.top - width
            || s[1].min(s[3]) > clip.bottom + width
        {
            return;
        }
        let (x, y) = (nearest(s[0]), nearest(s[1]));
        let (x1, y1) = (nearest(s[2]), nearest(s[3]));
        let brush = (width + 0.5) as i64;
        let offset = (brush.max(1) - 1) / 2;
        if !dashed && (x == x1 || y == y1) {
            // Level or plumb (most springs of a grid): the brush's steps cover a rectangle.
            let reach = brush.max(1) - 1 - offset;
            let low = (x.min(x1) - offset, y.min(y1) - offset);
            self.rectangle(low, (x.max(x1) + reach, y.max(y1) + reach), c);
            return;
        }
        self.stepped((x, y), (x1, y1), brush, dashed, c);
    }

    /// The segment from `start` to `end` (pixels) drawn by stepping a square `brush`
    /// along it (Bresenham), dashes counted in steps.
    fn stepped(
        &mut self,
        start: (i64, i64),
        end: (i64, i64),
        brush: i64,
        dashed: bool,
        c: [u8; 3],
    ) {
        let ((mut x, mut y), (x1, y1)) = (start, end);
        let (dx, dy) = ((x1 - x).abs(), -(y1 - y).abs());
        let (step_x, step_y) = (if x < x1 { 1 } else { -1 }, if y < y1 { 1 } else { -1 });
        let offset = (brush.max(1) - 1) / 2;
        let period = (DASH.0 + DASH.1) as i64;
        let mut error = dx + dy;
        let mut k = 0i64;
        loop {
            if !dashed || k % period < DASH.0 as i64 {
                for by in 0..brush.max(1) {
                    for bx in 0..brush.max(1) {
                        self.put(x - offset + bx, y - offset + by, c);
                    }
                }
            }
            if x == x1 && y == y1 {
                break;
            }
            let twice = 2 * error;
            if twice >= dy {
                error += dy;
                x += step_x;
            }
            if twice <= dx {
                error += dx;
                y += step_y;
            }
            k += 1;
        }
    }

    /// Every pixel from `low` to `high` (both included) inside the bounds.
    fn rectangle(&mut self, low: (i64, i64), high: (i64, i64), c: [u8; 3]) {
        let (left, top, right, bottom) = self.bounds;
        let (x0, x1) = (low.0.max(left), high.0.min(right));
        let (y0, y1) = (low.1.max(top), high.1.min(bottom));
        if x0 > x1 || y0 > y1 {
            return;
        }
        for y in y0..=y1 {
            let row = 3 * (y as usize * self.width);
            let span = &mut self.rgb[row + 3 * x0 as usize..row + 3 * (x1 as usize + 1)];
            for pixel in span.chunks_exact_mut(3) {
                pixel.copy_from_slice(&c);
            }
        }
    }

    fn disc(&mut self, (x, y): (f64, f64), radius: f64, c: [u8; 3]) {
        let r = radius.ceil() as i64;
        let (cx, cy) = (nearest(x), nearest(y));
        let limit = (radius + 0.3) * (radius + 0.3);
        for py in -r..=r {
            for px in -r..=r {
                if (px * px + py * py) as f64 <= limit {
                    self.put(cx + px, cy + py, c);
                }
            }
        }
    }

    fn triangle(&mut self, (x, y): (f64, f64), size: f64, c: [u8; 3]) {
        let [a, b, d] = triangle(x, y, size);
        let edge = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| {
            (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
        };
        let (x0, x1) = ((x - size).floor() as i64, (x + size).ceil() as i64);
        let (y0, y1) = (a.1.floor() as i64, b.1.ceil() as i64);
        for py in y0..=y1 {
            for px in x0..=x1 {
                let p = (px as f64, py as f64);
                let (e0, e1, e2) = (edge(a, b, p), edge(b, d, p), edge(d, a, p));
                if (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0) {
                    self.put(px, py, c);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written(v: f64) -> String {
        let mut out = Vec::new();
        number(&mut out, v);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn numbers_are_written_to_a_tenth_of_a_pixel() {
        for (v, text) in [
            (0.0, "0"),
            (12.34, "12.3"),
            (12.36, "12.4"),
            (-4.0, "-4"),
            (-0.04, "0"),
            (-0.06, "-0.1"),
            (999.95, "1000"),
            (123456.7, "123456.7"),
            (f64::NAN, "0"),
        ] {
            assert_eq!(written(v), text, "{v}");
            if v.is_finite() {
                let back: f64 = text.parse().unwrap();
                assert!((back - v).abs() <= 0.05 + 1e-9, "{v} → {text}");
            }
        }
    }

    #[test]
    fn level_and_plumb_segments_cover_the_pixels_of_the_stepped_brush() {
        // The rectangle drawn for an axis-aligned segment is the union of the square
        // brush's steps along it, clipped alike: brushes 1 to 4 px, both directions,
        // inside, across and beyond the clip's edges, a single point.
        let (w, h) = (32usize, 24usize);
        let clip = PixelRect {
            left: 3.0,
            top: 2.0,
            right: 27.0,
            bottom: 20.0,
        };
        let bounds = (3, 2, 27, 20);
        let cases = [
            [5.0, 6.0, 20.0, 6.0],
            [20.0, 6.0, 5.0, 6.0],
            [8.0, 1.0, 8.0, 22.0],
            [8.0, 22.0, 8.0, -4.0],
            [0.0, 2.0, 31.0, 2.0],
            [26.6, 10.0, 30.0, 10.2],
            [12.0, 12.0, 12.0, 12.0],
        ];
        for width in [0.3, 1.0, 1.5, 2.0, 3.0, 3.6] {
            for s in cases {
                let draw = |stepped: bool| {
                    let mut rgb = vec![255u8; 3 * w * h];
                    let mut canvas = Canvas {
                        rgb: &mut rgb,
                        width: w,
                        clip,
                        bounds,
                    };
                    let brush = (width + 0.5) as i64;
                    let (a, b) = (
                        (nearest(s[0]), nearest(s[1])),
                        (nearest(s[2]), nearest(s[3])),
                    );
                    match stepped {
                        true => canvas.stepped(a, b, brush, false, [9, 99, 199]),
                        false => canvas.segment(&s, width, false, [9, 99, 199]),
                    }
                    rgb
                };
                let fast = draw(false);
                assert!(
                    fast.iter().any(|&v| v != 255),
                    "{s:?} width {width}: nothing drawn"
                );
                assert!(fast == draw(true), "{s:?} width {width}");
            }
        }
    }

    #[test]
    fn a_rasterised_segment_disc_and_triangle_cover_their_pixels_within_the_clip() {
        let (w, h) = (40u32, 30u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let scene = Scene {
            clip: PixelRect {
                left: 0.0,
                top: 0.0,
                right: 20.0,
                bottom: 29.0,
            },
            layers: vec![
                Layer {
                    class: "springs",
                    color: RGBColor(255, 0, 0),
                    width: 1.0,
                    dashed: false,
                    mark: Mark::Segments(vec![[2.0, 5.0, 35.0, 5.0]]),
                },
                Layer {
                    class: "free-nodes",
                    color: RGBColor(0, 0, 255),
                    width: 1.0,
                    dashed: false,
                    mark: Mark::Discs(3.0, vec![(10.0, 15.0)]),
                },
                Layer {
                    class: "fixed-nodes",
                    color: RGBColor(0, 255, 0),
                    width: 1.0,
                    dashed: false,
                    mark: Mark::Triangles(4.0, vec![(10.0, 25.0)]),
                },
            ],
        };
        scene.rasterise(&mut rgb, w);
        let at = |x: usize, y: usize| {
            let i = 3 * (y * w as usize + x);
            [rgb[i], rgb[i + 1], rgb[i + 2]]
        };
        // The segment, cut at the clip's right edge.
        assert!((2..=20).all(|x| at(x, 5) == [255, 0, 0]));
        assert!((21..40).all(|x| at(x, 5) == [255, 255, 255]));
        assert_eq!(at(10, 15), [0, 0, 255]);
        assert_eq!(at(13, 15), [0, 0, 255]);
        assert_eq!(at(14, 15), [255, 255, 255]);
        assert_eq!(at(10, 25), [0, 255, 0]);
        assert_eq!(at(10, 20), [255, 255, 255]);
    }
}
