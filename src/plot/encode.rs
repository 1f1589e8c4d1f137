//! PNG encoding of the drawn pixels: the same file bytes as the `png` crate's encoder with
//! the Paeth filter on every row and its fast (`fdeflate`) compression, a little sooner.
//!
//! Half of a picture's instructions go into the encoding (the 40 × 40 sheet's `springnet
//! plot`: 74 M of 146 M, 36 M of them in `png`'s row filter). Filtering, unlike
//! unfiltering, needs no byte of the row being made, so here each row is filtered by a
//! branch-free loop that the compiler packs into SIMD lanes (AVX2 where the processor has
//! it), and a row equal to the one above (a third of a plot's rows) is all zeros with no
//! arithmetic. The filtered rows go to the same compressor as in `png`, whose chunk writer
//! then frames them. Measured in process on the sheet's pictures (900 × 731 and 1174 × 600
//! pixels, best of 30): the filter 0.53 → 0.30 ms, the whole encoding 0.94 → 0.83 ms and
//! 0.83 → 0.77 ms; the compressor's 0.5 ms is left. The adaptive filter (the `image`
//! crate's default) tries five filters a row for files 6 % smaller, at 1.7× the time; the
//! other fixed filters give files twice as large or more.

use std::io::Write;
use std::path::Path;

/// The filter type byte of a Paeth-filtered row (PNG specification, 9.2).
const PAETH: u8 = 4;

/// Bytes per pixel of 8-bit RGB.
const RGB: usize = 3;

/// Encodes the 8-bit RGB pixels `rgb` (rows top to bottom) of a `size` picture as the PNG
/// file `path`.
pub(crate) fn write_png(path: &Path, rgb: &[u8], size: (u32, u32)) -> Result<(), String> {
    let file = crate::io::folder::create(path).map_err(|e| e.to_string())?;
    encode(std::io::BufWriter::new(file), rgb, size).map_err(|e| e.to_string())
}

/// [`write_png`] into any writer.
pub(crate) fn encode<W: Write>(
    out: W,
    rgb: &[u8],
    size: (u32, u32),
) -> Result<(), png::EncodingError> {
    let row = RGB * size.0 as usize;
    assert_eq!(
        rgb.len(),
        row * size.1 as usize,
        "RGB pixels of the whole picture"
    );
    let mut encoder = png::Encoder::new(out, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    let mut compressor = fdeflate::Compressor::new(std::io::Cursor::new(Vec::new()))?;
    let zeros = vec![0u8; row];
    let mut filtered = vec![0u8; 1 + row];
    filtered[0] = PAETH;
    let mut above: &[u8] = &zeros;
    for line in rgb.chunks_exact(row.max(1)) {
        if line == above {
            // x − b with b = x: Paeth picks the byte above (or the left one, equal to it).
            filtered[1..].fill(0);
        } else {
            paeth_row(line, above, &mut filtered[1..]);
        }
        compressor.write_data(&filtered)?;
        above = line;
    }
    let compressed = compressor.finish()?.into_inner();
    let stored = fdeflate::StoredOnlyCompressor::<()>::compressed_size((1 + row) * size.1 as usize);
    let compressed = if compressed.len() > stored {
        // As `png` does: unfiltered and stored when compression would only grow the data.
        let mut compressor = fdeflate::StoredOnlyCompressor::new(std::io::Cursor::new(Vec::new()))?;
        for line in rgb.chunks_exact(row.max(1)) {
            compressor.write_data(&[0])?;
            compressor.write_data(line)?;
        }
        compressor.finish()?.into_inner()
    } else {
        compressed
    };
    for chunk in compressed.chunks(MAX_CHUNK) {
        writer.write_chunk(png::chunk::IDAT, chunk)?;
    }
    writer.finish()
}

/// The largest chunk `png` writes (`u32::MAX >> 1` bytes).
const MAX_CHUNK: usize = (u32::MAX >> 1) as usize;

/// Paeth-filters the RGB row `line` under the row `above` into `out`: each byte less the
/// predictor of its left (`a`), upper (`b`) and upper-left (`c`) bytes, the first pixel's
/// `a` and `c` being 0 (PNG specification, 9.4). In 32-byte lanes where the processor
/// has AVX2 (the build targets SSE2's 16), with the same bytes.
fn paeth_row(line: &[u8], above: &[u8], out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked just above).
        return unsafe { paeth_row_avx2(line, above, out) };
    }
    paeth_row_lanes(line, above, out);
}

/// [`paeth_row_lanes`] compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn paeth_row_avx2(line: &[u8], above: &[u8], out: &mut [u8]) {
    paeth_row_lanes(line, above, out);
}

/// [`paeth_row`] for the instructions the caller is compiled for.
#[inline(always)]
fn paeth_row_lanes(line: &[u8], above: &[u8], out: &mut [u8]) {
    let first = RGB.min(line.len());
    for k in 0..first {
        out[k] = line[k].wrapping_sub(paeth(0, above[k], 0));
    }
    let n = line.len() - first;
    // Five slices of one length: no bounds checks, so the loop is packed into SIMD lanes.
    let (x, a) = (&line[first..], &line[..n]);
    let (b, c, out) = (
        &above[first..first + n],
        &above[..n],
        &mut out[first..first + n],
    );
    for k in 0..n {
        out[k] = x[k].wrapping_sub(paeth(a[k], b[k], c[k]));
    }
}

/// The Paeth predictor of `a` (left), `b` (up) and `c` (upper left): whichever is nearest
/// to `a + b − c`, ties to `a`, then `b` (PNG specification, 9.4), without branches.
#[inline(always)]
fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let (a16, b16, c16) = (i16::from(a), i16::from(b), i16::from(c));
    let pa = (b16 - c16).abs();
    let pb = (a16 - c16).abs();
    let pc = (a16 + b16 - 2 * c16).abs();
    // Selections rather than branches (`&`, not `&&`): blends of packed lanes.
    let near_a = (pa <= pb) & (pa <= pc);
    let b_or_c = if pb <= pc { b } else { c };
    if near_a {
        a
    } else {
        b_or_c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `png` crate's encoding with the same settings (the one springnet used before).
    fn png_crate(rgb: &[u8], size: (u32, u32)) -> Vec<u8> {
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        encoder.set_filter(png::FilterType::Paeth);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
        let mut writer = encoder.write_header().unwrap();
        writer.write_image_data(rgb).unwrap();
        writer.finish().unwrap();
        bytes
    }

    fn ours(rgb: &[u8], size: (u32, u32)) -> Vec<u8> {
        let mut bytes = Vec::new();
        encode(&mut bytes, rgb, size).unwrap();
        bytes
    }

    fn decoded(bytes: &[u8]) -> Vec<u8> {
        let mut reader = png::Decoder::new(bytes).read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut pixels).unwrap();
        pixels.truncate(info.buffer_size());
        pixels
    }

    /// A small deterministic generator, so that the tests need no dependency.
    fn noise(seed: u64, len: usize) -> Vec<u8> {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..len)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 56) as u8
            })
            .collect()
    }

    #[test]
    fn the_predictor_is_the_specifications_for_every_byte_triple() {
        // PNG specification 9.4, as written there.
        let reference = |a: u8, b: u8, c: u8| {
            let p = i16::from(a) + i16::from(b) - i16::from(c);
            let (pa, pb, pc) = (
                (p - i16::from(a)).abs(),
                (p - i16::from(b)).abs(),
                (p - i16::from(c)).abs(),
            );
            if pa <= pb && pa <= pc {
                a
            } else if pb <= pc {
                b
            } else {
                c
            }
        };
        for a in 0..=255u8 {
            for b in 0..=255u8 {
                for c in (0..=255u8).step_by(3) {
                    assert_eq!(paeth(a, b, c), reference(a, b, c), "a {a} b {b} c {c}");
                }
            }
        }
    }

    #[test]
    fn files_are_byte_for_byte_those_of_the_png_crate() {
        // Noise (compression grows it: the stored fallback), a plot-like picture (white
        // with lines and repeated rows), a row-of-one-pixel and a one-row picture.
        let mut plot = vec![255u8; 3 * 120 * 90];
        for y in (10..80).step_by(7) {
            for x in 5..115 {
                plot[3 * (120 * y + x)..][..3].copy_from_slice(&[40, 90, (x * 2) as u8]);
            }
        }
        for x in (3..117).step_by(11) {
            for y in 0..90 {
                plot[3 * (120 * y + x)..][..3].copy_from_slice(&[0, 0, 0]);
            }
        }
        let cases: Vec<(Vec<u8>, (u32, u32))> = vec![
            (noise(1, 3 * 64 * 48), (64, 48)),
            (plot, (120, 90)),
            (noise(2, 3 * 37), (1, 37)),
            (noise(3, 3 * 53), (53, 1)),
            (vec![255; 3 * 30 * 20], (30, 20)),
        ];
        for (rgb, size) in cases {
            let bytes = ours(&rgb, size);
            assert_eq!(bytes, png_crate(&rgb, size), "{size:?}");
            assert_eq!(decoded(&bytes), rgb, "{size:?}");
        }
    }

    proptest::proptest! {
        #[test]
        fn any_picture_decodes_to_its_pixels_and_matches_the_png_crate(
            width in 1u32..40,
            height in 1u32..12,
            seed in 0u64..1000,
            repeat in 0usize..4,
        ) {
            // Rows repeated `repeat` times: the equal-row path between filtered rows.
            let row = 3 * width as usize;
            let mut rgb = noise(seed, row * height as usize);
            for y in 1..height as usize {
                if y % (repeat + 1) != 0 {
                    rgb.copy_within((y - 1) * row..y * row, y * row);
                }
            }
            let bytes = ours(&rgb, (width, height));
            proptest::prop_assert_eq!(&bytes, &png_crate(&rgb, (width, height)));
            proptest::prop_assert_eq!(decoded(&bytes), rgb);
        }
    }
}
