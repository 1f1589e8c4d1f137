//! The bitmap every picture is drawn on: plotters' [`BitMapBackend`] with its text set from
//! glyphs rasterised once per thread.
//!
//! plotters' `ab_glyph` font backend outlines and rasterises every glyph each time it is
//! drawn: the 40 × 40 sheet's six pictures drew 642 glyphs of 60-odd distinct (character,
//! size) pairs, and the text took 19.1 M of the drawing's instructions (callgrind), 10 M of
//! them in outlining and rasterising. [`Canvas::draw_text`] does what plotters does
//! (`DrawingBackend::draw_text` over `FontDataInternal::draw`: the same layout box,
//! anchor, rotation, integer glyph offsets, coverage and colour mixing, pixel by pixel
//! through the bitmap's own `draw_pixel`), but takes each glyph's coverage from a cache,
//! so the pictures are the same to the byte. Text in any family other than the embedded
//! one goes to plotters as before.

use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontTransform,
};
use plotters_bitmap::BitMapBackendError;
use std::cell::RefCell;
use std::collections::HashMap;

/// The family the embedded font is registered under ([`super::ensure_font`]).
pub(crate) const FAMILY: &str = "sans-serif";

/// The embedded font's bytes (DejaVu Sans).
pub(crate) const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// A picture's RGB pixels, drawn by plotters.
pub(crate) struct Canvas<'a>(BitMapBackend<'a>);

impl<'a> Canvas<'a> {
    /// Draws into the 8-bit RGB pixels `rgb` of a `size` picture.
    pub(crate) fn with_buffer(rgb: &'a mut [u8], size: (u32, u32)) -> Self {
        Self(BitMapBackend::with_buffer(rgb, size))
    }
}

impl DrawingBackend for Canvas<'_> {
    type ErrorType = BitMapBackendError;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, (iw, ih), src)
    }

    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.0.estimate_text_size(text, style)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if style.family().as_str() != FAMILY {
            return self.0.draw_text(text, style, pos);
        }
        // What `DrawingBackend::draw_text` does, step for step.
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans: FontTransform = style.transform();
        let (w, h) = self.get_size();
        let backend = &mut self.0;
        each_pixel(style.size(), text, |x, y, coverage| {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                // `TextStyle::draw`: the colour mixed with the coverage.
                backend.draw_pixel((x, y), color.mix(f64::from(coverage)))
            } else {
                Ok(())
            }
        })
    }
}

/// One glyph at one size, as plotters' `FontDataInternal::draw` places it.
struct Glyph {
    /// Its advance (`h_advance`), px.
    advance: f32,
    /// The pixels it covers (`OutlinedGlyph::draw`, in its order), offset by the glyph's
    /// vertical shift (`size / 2 + px_bounds().min.y`, truncated), with their coverage;
    /// pixels of no coverage are left out (the bitmap draws nothing for them).
    pixels: Vec<(i32, i32, f32)>,
}

/// At most this many glyphs are kept per thread: a long-lived host (the Python package)
/// drawing text at ever new sizes does not grow without bound.
const MOST_GLYPHS: usize = 4096;

/// A thread's glyphs and kerning pairs, by character and size (`f64` bits).
#[derive(Default)]
struct Glyphs {
    glyphs: HashMap<(char, u64), Glyph>,
    kerns: HashMap<(char, char, u64), f32>,
}

thread_local! {
    static GLYPHS: RefCell<Glyphs> = RefCell::new(Glyphs::default());
}

/// The embedded font, parsed once.
fn font() -> &'static ab_glyph::FontRef<'static> {
    static FONT: std::sync::OnceLock<ab_glyph::FontRef<'static>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        // A fixed, valid file: failing here is a build defect, caught by the plot tests.
        ab_glyph::FontRef::try_from_slice(FONT_BYTES)
            .expect("the embedded DejaVu Sans font is a valid font file")
    })
}

/// Calls `draw` for each pixel of `text` set at `size` px in the embedded font, with its
/// coverage, relative to the text's origin: what plotters' `FontDataInternal::draw`
/// calls its drawing function with (but for pixels of no coverage), in the same order.
fn each_pixel<E>(
    size: f64,
    text: &str,
    mut draw: impl FnMut(i32, i32, f32) -> Result<(), E>,
) -> Result<(), E> {
    use ab_glyph::{Font, ScaleFont};
    let font = font().as_scaled(size as f32);
    GLYPHS.with(|cache| {
        let mut cache = cache.borrow_mut();
        if cache.glyphs.len() > MOST_GLYPHS || cache.kerns.len() > MOST_GLYPHS {
            *cache = Glyphs::default();
        }
        let Glyphs { glyphs, kerns } = &mut *cache;
        let key = size.to_bits();
        let mut x_shift = 0f32;
        let mut prev = None;
        for c in text.chars() {
            if let Some(pc) = prev {
                x_shift += *kerns
                    .entry((pc, c, key))
                    .or_insert_with(|| font.kern(font.glyph_id(pc), font.glyph_id(c)));
            }
            prev = Some(c);
            let glyph = glyphs.entry((c, key)).or_insert_with(|| {
                let mut pixels = Vec::new();
                if let Some(outlined) = font.outline_glyph(font.scaled_glyph(c)) {
                    let y_shift = ((size as f32) / 2.0 + outlined.px_bounds().min.y) as i32;
                    outlined.draw(|x, y, coverage| {
                        if coverage > 0.0 {
                            pixels.push((x as i32, y as i32 + y_shift, coverage));
                        }
                    });
                }
                Glyph {
                    advance: font.h_advance(font.glyph_id(c)),
                    pixels,
                }
            });
            let dx = x_shift as i32;
            for &(x, y, coverage) in &glyph.pixels {
                draw(x + dx, y, coverage)?;
            }
            x_shift += glyph.advance;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters_backend::text_anchor::Pos;

    /// Text drawn on a canvas, against the same text drawn by plotters' own bitmap: the
    /// same bytes, at several sizes, anchors and rotations, twice (the second time from the
    /// cache), and in colours with and without transparency.
    #[test]
    fn text_from_cached_glyphs_is_plotters_text_to_the_byte() {
        super::super::ensure_font();
        let size = (220, 160);
        let len = (size.0 * size.1 * 3) as usize;
        let cases: [(&str, f64, FontTransform, Pos, RGBAColor); 5] = [
            (
                "t = 0.015 s, ε ≥ 4.9e-3",
                15.0,
                FontTransform::None,
                Pos::new(HPos::Left, VPos::Top),
                RGBAColor(0, 0, 0, 1.0),
            ),
            (
                "y − y(0) (m)",
                13.0,
                FontTransform::Rotate270,
                Pos::new(HPos::Center, VPos::Center),
                RGBAColor(40, 90, 200, 1.0),
            ),
            (
                "AVAWTo 1234567890",
                21.5,
                FontTransform::Rotate90,
                Pos::new(HPos::Right, VPos::Bottom),
                RGBAColor(200, 30, 30, 0.6),
            ),
            (
                "kinetic + potential",
                11.0,
                FontTransform::Rotate180,
                Pos::new(HPos::Center, VPos::Top),
                RGBAColor(10, 120, 10, 1.0),
            ),
            (
                "",
                12.0,
                FontTransform::None,
                Pos::new(HPos::Left, VPos::Top),
                RGBAColor(0, 0, 0, 1.0),
            ),
        ];
        for round in 0..2 {
            for (text, px, transform, anchor, color) in &cases {
                let style = TextStyle::from((FAMILY, *px).into_font().transform(transform.clone()))
                    .pos(*anchor)
                    .color(color);
                let mut ours = vec![255u8; len];
                let mut theirs = vec![255u8; len];
                {
                    let mut canvas = Canvas::with_buffer(&mut ours, size);
                    canvas.draw_text(text, &style, (110, 80)).unwrap();
                    canvas.present().unwrap();
                }
                {
                    let mut bitmap = BitMapBackend::with_buffer(&mut theirs, size);
                    bitmap.draw_text(text, &style, (110, 80)).unwrap();
                    bitmap.present().unwrap();
                }
                assert!(ours == theirs, "{text:?} at {px} px, round {round}");
                if !text.is_empty() {
                    assert!(ours.iter().any(|&b| b != 255), "{text:?}: something drawn");
                }
            }
        }
    }
}
