//! `animation.gif`: the network moving, the whole run spread over a chosen length at a
//! chosen frame rate, the simulated time stamped on every frame.
//!
//! Frames are drawn in parallel (rayon), a batch at a time, and mapped to one fixed
//! palette (a 6 × 6 × 6 colour cube, 22 greys and the 17 strain colours the frames draw
//! springs and colour bar in), so no per-frame colour quantisation is needed. After the first, each frame stores only the rectangle that changed, with the
//! pixels that did not change there transparent (palette entry 255), so the axes and grid
//! are encoded once.

use super::shape::{palette_strain_colors, ShapeView, StrainRange};
use super::{drawing, ensure_font, AnimationSettings, Figure, PlotError, ANIMATION_FILE};
use crate::io::output::Summary;
use crate::io::results::{nearest_row, Trajectory};
use crate::network::Network;
use crate::physics::schedule::SpringHistory;
use plotters::prelude::*;
use rayon::prelude::*;
use std::borrow::Cow;
use std::path::{Path, PathBuf};

/// Width of the animation (px).
pub const ANIMATION_WIDTH: u32 = 640;
/// Frames drawn at once.
const BATCH: usize = 32;

/// What [`animate_results`] wrote.
#[derive(Clone, Debug)]
pub struct AnimationReport {
    /// The GIF.
    pub file: PathBuf,
    /// Its frame count.
    pub frames: usize,
    /// The rate it plays at (frames/s): GIF delays are whole hundredths of a second.
    pub fps: f64,
    /// Its length (s).
    pub seconds: f64,
    /// Picture size (px).
    pub size: (u32, u32),
    /// For the user.
    pub notes: Vec<String>,
    /// Wall-clock time of the drawing (s).
    pub wall_seconds: f64,
}

impl std::fmt::Display for AnimationReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "  animation: {} ({} frames, {}×{} px, {:.2} frames/s, {:.2} s long; drawn in {:.2} s)",
            self.file.display(),
            self.frames,
            self.size.0,
            self.size.1,
            self.fps,
            self.seconds,
            self.wall_seconds
        )?;
        self.notes
            .iter()
            .try_for_each(|note| writeln!(f, "    note: {note}"))
    }
}

/// The palette entry that marks a pixel unchanged from the previous frame.
const TRANSPARENT: u8 = 255;

/// Greys in the palette (after the cube).
const GREYS: u32 = 22;

/// The palette: 216 colours of a 6-level cube, then [`GREYS`] greys, then the strain
/// colours ([`palette_strain_colors`]), then the transparent entry.
fn palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(768);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for k in 0..GREYS {
        let v = (k * 255 / (GREYS - 1)) as u8;
        p.extend_from_slice(&[v, v, v]);
    }
    for c in palette_strain_colors() {
        p.extend_from_slice(&[c.0, c.1, c.2]);
    }
    // 216 + 22 + 17 colours so far: the white entry below is the 256th.
    debug_assert_eq!(p.len(), 765);
    p.resize(765, 255);
    p.extend_from_slice(&[255, 255, 255]);
    p
}

/// Maps RGB pixels to the nearest entry of [`palette`].
struct Quantiser {
    /// For each cube cell, the strain colours that fall in it: `(entry, colour)`.
    strains_in_cell: Vec<Vec<(u8, [u8; 3])>>,
}

impl Quantiser {
    fn new() -> Self {
        let mut strains_in_cell = vec![Vec::new(); 216];
        for (k, c) in palette_strain_colors().into_iter().enumerate() {
            let entry = (216 + GREYS as usize + k) as u8;
            strains_in_cell[usize::from(cube_cell(c.0, c.1, c.2).0)].push((entry, [c.0, c.1, c.2]));
        }
        Self { strains_in_cell }
    }

    /// Index of the palette colour nearest an RGB pixel: the cube's, a grey, or a strain
    /// colour in the same cube cell (the only ones that can be nearer than the cube's).
    fn index(&self, r: u8, g: u8, b: u8) -> u8 {
        let error = |q: [i32; 3]| {
            (i32::from(r) - q[0]).pow(2)
                + (i32::from(g) - q[1]).pow(2)
                + (i32::from(b) - q[2]).pow(2)
        };
        let (cube, cube_error) = cube_cell(r, g, b);
        let mean = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        let grey = ((mean * (GREYS - 1) + 127) / 255) as u8;
        let v = (u32::from(grey) * 255 / (GREYS - 1)) as i32;
        let grey_error = error([v, v, v]);
        let (mut best, mut best_error) = if grey_error < cube_error {
            (216 + grey, grey_error)
        } else {
            (cube, cube_error)
        };
        for &(entry, c) in &self.strains_in_cell[usize::from(cube)] {
            let e = error([i32::from(c[0]), i32::from(c[1]), i32::from(c[2])]);
            if e < best_error {
                (best, best_error) = (entry, e);
            }
        }
        best
    }
}

/// The cube cell nearest an RGB pixel and its squared error.
fn cube_cell(r: u8, g: u8, b: u8) -> (u8, i32) {
    let level = |c: u8| (u16::from(c) + 25) / 51;
    let (lr, lg, lb) = (level(r), level(g), level(b));
    let error = |a: u8, q: u16| (i32::from(a) - i32::from(q * 51)).pow(2);
    (
        (lr * 36 + lg * 6 + lb) as u8,
        error(r, lr) + error(g, lg) + error(b, lb),
    )
}

/// A frame of only the rectangle where `after` differs from `before` (both `width`
/// pixels wide), unchanged pixels in it transparent; one transparent pixel when nothing
/// changed.
fn changed_part(before: &[u8], after: &[u8], width: usize, delay: u16) -> gif::Frame<'static> {
    let (mut left, mut right, mut top, mut bottom) = (usize::MAX, 0, usize::MAX, 0);
    for (k, (a, b)) in before.iter().zip(after).enumerate() {
        if a != b {
            let (x, y) = (k % width, k / width);
            left = left.min(x);
            right = right.max(x);
            top = top.min(y);
            bottom = bottom.max(y);
        }
    }
    let (left, top, w, h) = if left == usize::MAX {
        (0, 0, 1, 1)
    } else {
        (left, top, right - left + 1, bottom - top + 1)
    };
    let mut buffer = Vec::with_capacity(w * h);
    for y in top..top + h {
        let row = y * width + left..y * width + left + w;
        buffer.extend(before[row.clone()].iter().zip(&after[row]).map(|(a, b)| {
            if a == b {
                TRANSPARENT
            } else {
                *b
            }
        }));
    }
    gif::Frame {
        left: left as u16,
        top: top as u16,
        width: w as u16,
        height: h as u16,
        buffer: Cow::Owned(buffer),
        delay,
        dispose: gif::DisposalMethod::Keep,
        transparent: Some(TRANSPARENT),
        ..gif::Frame::default()
    }
}

/// Digits after the point that tell frames `spacing` seconds apart.
fn stamp_decimals(spacing: f64) -> usize {
    if spacing > 0.0 && spacing.is_finite() {
        (-spacing.log10()).ceil().clamp(0.0, 6.0) as usize
    } else {
        3
    }
}

/// Writes `out_dir/animation.gif` of the run in `out_dir` (made from `network`).
pub fn animate_results(
    out_dir: &Path,
    network: &Network,
    settings: &AnimationSettings,
) -> Result<AnimationReport, PlotError> {
    let start = std::time::Instant::now();
    crate::interrupt::enter(crate::interrupt::Phase::Animating);
    let _lock = crate::io::lock::OutputLock::acquire(out_dir)?;
    // Drawn under a staged name and swapped in whole: a failed or interrupted animation
    // leaves the earlier one in place.
    let path = out_dir.join(ANIMATION_FILE);
    let staged = super::staged(&path);
    // A process stuck in one frame after a signal drops the staged animation and ends.
    let _stuck = crate::interrupt::on_stuck({
        let staged = staged.clone();
        move || {
            if crate::io::folder::is_recorded(&staged) {
                let _ = crate::io::folder::remove_file(&staged);
            }
            "the earlier animation is kept".into()
        }
    });
    let drawn = draw_animation(out_dir, network, settings, &staged).and_then(|report| {
        crate::interrupt::check().map_err(|_| PlotError::Interrupted)?;
        if path.exists() && !crate::io::folder::is_recorded(&path) {
            return Err(PlotError::Draw {
                path: path.clone(),
                message: "not written by springnet, and springnet overwrites only its own \
                          animation: move it away"
                    .into(),
            });
        }
        crate::interrupt::critical(|| crate::io::folder::rename(&staged, &path)).map_err(|e| {
            PlotError::Draw {
                path: path.clone(),
                message: e.to_string(),
            }
        })?;
        Ok(report)
    });
    if drawn.is_err() && crate::io::folder::is_recorded(&staged) {
        let _ = crate::io::folder::remove_file(&staged);
    }
    let mut report = drawn?;
    report.wall_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

fn draw_animation(
    out_dir: &Path,
    network: &Network,
    settings: &AnimationSettings,
    staged: &Path,
) -> Result<AnimationReport, PlotError> {
    ensure_font();
    let (record, trajectory) = animated_run(out_dir, network)?;
    let history = super::spring_history(out_dir, &record, network);
    let plan = FramePlan::new(&trajectory.table.times, settings);
    let delay = plan.delay;

    // Pass 1: the axes that hold every animated frame.
    let obstacles = super::obstacles(out_dir, network);
    let view = animation_view(network, &history, &trajectory, &plan.distinct, obstacles)?;
    let (width, height) = view.size();
    let decimals = stamp_decimals(plan.spacing);

    // Pass 2: draw and encode a batch at a time.
    let path = out_dir.join(ANIMATION_FILE);
    let failed = |message: String| PlotError::Draw {
        path: path.clone(),
        message,
    };
    let file = crate::io::folder::create(staged).map_err(|e| failed(e.to_string()))?;
    let mut encoder = gif::Encoder::new(
        std::io::BufWriter::new(file),
        width as u16,
        height as u16,
        &palette(),
    )
    .map_err(|e| failed(e.to_string()))?;
    encoder
        .set_repeat(gif::Repeat::Infinite)
        .map_err(|e| failed(e.to_string()))?;
    let title = format!("{}, {}", record.name, record.method);
    let quantiser = Quantiser::new();
    let mut previous: Option<Vec<u8>> = None;
    for batch in plan.rows.chunks(BATCH) {
        crate::interrupt::check().map_err(|_| PlotError::Interrupted)?;
        let mut wanted = batch.to_vec();
        wanted.dedup();
        let mut frames: Vec<(usize, f64, Vec<f64>)> = Vec::with_capacity(wanted.len());
        trajectory.table.visit(&wanted, |row, values| {
            frames.push((row, values[0], values[1..].to_vec()));
            Ok(())
        })?;
        let pictures: Vec<Result<Vec<u8>, String>> = batch
            .par_iter()
            .map(|row| {
                crate::interrupt::check().map_err(|stop| stop.to_string())?;
                let (_, time, positions) = frames
                    .iter()
                    .find(|(r, _, _)| r == row)
                    .expect("every row of the batch was read");
                let at = history.network_at(network, *time);
                let mut figure = view.figure(&at, positions, title.clone());
                figure.stamp = Some(format!("t = {time:.decimals$} s"));
                figure.palette_strains = true;
                let mut rgb = vec![0u8; (width * height * 3) as usize];
                {
                    let root = super::canvas::Canvas::with_buffer(&mut rgb, (width, height))
                        .into_drawing_area();
                    figure.draw(&root, false)?;
                    root.present().map_err(drawing)?;
                }
                if let Some(scene) = figure.scene() {
                    scene.rasterise(&mut rgb, width);
                }
                {
                    let root = super::canvas::Canvas::with_buffer(&mut rgb, (width, height))
                        .into_drawing_area();
                    figure.draw_stamp(&root)?;
                    root.present().map_err(drawing)?;
                }
                Ok(rgb
                    .chunks_exact(3)
                    .map(|p| quantiser.index(p[0], p[1], p[2]))
                    .collect())
            })
            .collect();
        crate::interrupt::check().map_err(|_| PlotError::Interrupted)?;
        for picture in pictures {
            let indices = picture.map_err(&failed)?;
            let frame = match &previous {
                None => gif::Frame {
                    width: width as u16,
                    height: height as u16,
                    buffer: Cow::Borrowed(&indices[..]),
                    delay,
                    dispose: gif::DisposalMethod::Keep,
                    ..gif::Frame::default()
                },
                Some(before) => changed_part(before, &indices, width as usize, delay),
            };
            encoder
                .write_frame(&frame)
                .map_err(|e| failed(e.to_string()))?;
            drop(frame);
            previous = Some(indices);
        }
    }
    let mut file = encoder.into_inner().map_err(|e| failed(e.to_string()))?;
    std::io::Write::flush(&mut file).map_err(|e| failed(e.to_string()))?;
    drop(file);
    Ok(AnimationReport {
        file: path,
        frames: plan.count,
        fps: plan.fps,
        seconds: plan.count as f64 / plan.fps,
        size: (width, height),
        notes: plan.notes,
        wall_seconds: 0.0,
    })
}

/// Which kept frames an animation shows, and at what pace.
struct FramePlan {
    /// GIF delay per frame (1/100 s).
    delay: u16,
    /// The rate that delay plays at (frames/s).
    fps: f64,
    /// Animation frames.
    count: usize,
    /// Run time between animation frames (s).
    spacing: f64,
    /// The kept frame (row) of each animation frame.
    rows: Vec<usize>,
    /// `rows` without repeats.
    distinct: Vec<usize>,
    /// For the user.
    notes: Vec<String>,
}

impl FramePlan {
    /// The plan for `settings` over frames at `times` (not empty).
    fn new(times: &[f64], settings: &AnimationSettings) -> Self {
        let delay = (100.0 / settings.fps).round().max(1.0) as u16;
        let fps = 100.0 / f64::from(delay);
        let count = ((settings.seconds * fps).round() as usize).max(2);
        let (first, last) = (times[0], times[times.len() - 1]);
        let spacing = (last - first) / (count - 1) as f64;
        let rows: Vec<usize> = (0..count)
            .map(|i| nearest_row(times, first + spacing * i as f64))
            .collect();
        let mut notes = Vec::new();
        if (fps - settings.fps).abs() > 1e-9 {
            notes.push(format!(
                "GIF delays are whole hundredths of a second: {} frames/s plays at {fps:.2}",
                settings.fps
            ));
        }
        let distinct = {
            let mut d = rows.clone();
            d.dedup();
            d
        };
        if distinct.len() < count {
            notes.push(format!(
                "the run kept {} frames for {count} animation frames: some are shown more than once \
                 (keep more with a smaller [output] every)",
                distinct.len()
            ));
        }
        Self {
            delay,
            fps,
            count,
            spacing,
            rows,
            distinct,
            notes,
        }
    }
}

/// The run in `out_dir`, if it can be animated: a time integration of `network` with
/// every node in its frame files and at least one complete frame.
fn animated_run(out_dir: &Path, network: &Network) -> Result<(Summary, Trajectory), PlotError> {
    let record = Summary::read(out_dir)?;
    if record.equilibrium.is_some() {
        return Err(PlotError::Setting {
            key: "integrator.method",
            message: "a static solve has no motion to animate: `springnet plot` draws its \
                      equilibrium"
                .into(),
        });
    }
    let trajectory = Trajectory::open(out_dir, &record)?;
    super::check_network(&record, network)?;
    if !trajectory.has_every_node(network.node_count()) {
        return Err(PlotError::Setting {
            key: "output.nodes",
            message: "the frame files hold only some nodes: an animation needs every node \
                      (leave [output] nodes out)"
                .into(),
        });
    }
    if trajectory.table.times.is_empty() {
        return Err(PlotError::Setting {
            key: "output",
            message: format!(
                "no complete frame in the results in `{}`: nothing to animate (a run stopped \
                 before its first frame; run it again)",
                out_dir.display()
            ),
        });
    }
    Ok((record, trajectory))
}

/// The view whose axes hold every node in the frames `rows` and the `obstacles`, strains
/// coloured against the strains among them.
fn animation_view(
    network: &Network,
    history: &SpringHistory,
    trajectory: &Trajectory,
    rows: &[usize],
    obstacles: Vec<crate::physics::contact::Obstacle>,
) -> Result<ShapeView, PlotError> {
    let dim = network.dim();
    let (mut low, mut high) = (vec![f64::INFINITY; dim], vec![f64::NEG_INFINITY; dim]);
    let mut strain = StrainRange::default();
    trajectory.table.visit(rows, |_, values| {
        let at = history.network_at(network, values[0]);
        strain = strain.merge(StrainRange::of(&at, &values[1..]));
        for node in values[1..].chunks_exact(dim) {
            for d in 0..dim {
                low[d] = low[d].min(node[d]);
                high[d] = high[d].max(node[d]);
            }
        }
        Ok(())
    })?;
    // Every corner of the box that holds the nodes: in an oblique view any may be the
    // extreme one.
    let corners: Vec<Vec<f64>> = (0..1usize << dim)
        .map(|k| {
            (0..dim)
                .map(|d| if k >> d & 1 == 0 { low[d] } else { high[d] })
                .collect()
        })
        .collect();
    let mut view = ShapeView::fit_around(
        network,
        corners.iter().map(Vec::as_slice),
        obstacles,
        ANIMATION_WIDTH,
    );
    view.set_strains(strain);
    Ok(view)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_maps_pure_colours_to_themselves() {
        let p = palette();
        let quantiser = super::Quantiser::new();
        let palette_index = |r, g, b| quantiser.index(r, g, b);
        assert_eq!(p.len(), 768);
        // White is a cube colour, never the transparent entry.
        assert_ne!(palette_index(255, 255, 255), TRANSPARENT);
        for &(r, g, b) in &[(255, 255, 255), (0, 0, 0), (255, 0, 0), (51, 102, 153)] {
            let i = palette_index(r, g, b) as usize;
            assert_eq!((p[3 * i], p[3 * i + 1], p[3 * i + 2]), (r, g, b));
        }
        // A light grey of the plot's grid is nearer a grey than a cube colour.
        let i = palette_index(238, 238, 238) as usize;
        assert!((216..238).contains(&i) && (i32::from(p[3 * i]) - 238).abs() <= 7);
        // Newcomer3 item 12: each strain colour the frames draw (springs and colour bar)
        // is a palette entry of its own, so the GIF's bar shows the springs' colours, not
        // the cube's nearest (which made a purple band).
        for c in super::palette_strain_colors() {
            let i = palette_index(c.0, c.1, c.2) as usize;
            assert_eq!(
                (p[3 * i], p[3 * i + 1], p[3 * i + 2]),
                (c.0, c.1, c.2),
                "{c:?}"
            );
        }
    }

    #[test]
    fn a_changed_part_drawn_over_the_previous_frame_gives_the_new_frame() {
        let width = 7;
        let before: Vec<u8> = (0..42).map(|k| (k % 5) as u8).collect();
        let mut after = before.clone();
        after[9] = 200; // (2, 1)
        after[30] = 201; // (2, 4)
        after[26] = 202; // (5, 3)
        let frame = changed_part(&before, &after, width, 5);
        assert_eq!(
            (frame.left, frame.top, frame.width, frame.height),
            (2, 1, 4, 4)
        );
        let mut canvas = before.clone();
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let pixel = frame.buffer[y * frame.width as usize + x];
                if pixel != TRANSPARENT {
                    canvas[(frame.top as usize + y) * width + frame.left as usize + x] = pixel;
                }
            }
        }
        assert_eq!(canvas, after);
        let still = changed_part(&before, &before, width, 5);
        assert_eq!(
            (still.width, still.height, still.buffer[0]),
            (1, 1, TRANSPARENT)
        );
    }

    #[test]
    fn time_stamps_have_the_digits_the_frame_spacing_needs() {
        assert_eq!(stamp_decimals(0.5), 1);
        assert_eq!(stamp_decimals(0.05), 2);
        assert_eq!(stamp_decimals(2.0), 0);
    }
}
