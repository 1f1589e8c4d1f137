//! Pictures a user can read (issue 12, part 5): keys beside what they explain, never
//! over it; the strain colours' scale with its values; `compare`'s axes set by the runs
//! that did not diverge.

mod common;

use common::pictures::{number, points, svg, Rect, Svg, FIXED, FREE};
use common::{homework_b_scenario, ok, s, springnet};
use std::path::Path;

/// The one key box of a picture.
fn key_box(picture: &Svg, name: &str) -> Rect {
    let boxes = picture.key_boxes();
    assert_eq!(boxes.len(), 1, "{name}: key boxes {boxes:?}");
    boxes[0]
}

/// Centre of a marker: a circle's centre or a polygon's centroid.
fn centre(tag: &str, a: &std::collections::HashMap<String, String>) -> (f64, f64) {
    if tag == "circle" {
        (a["cx"].parse().unwrap(), a["cy"].parse().unwrap())
    } else {
        let p = points(&a["points"]);
        let n = p.len() as f64;
        (
            p.iter().map(|q| q.0).sum::<f64>() / n,
            p.iter().map(|q| q.1).sum::<f64>() / n,
        )
    }
}

/// Checks one shape snapshot: the key box does not meet the network (its springs, with a
/// marker's size around them), each marker kind has exactly its one sample in the key,
/// and the key holds a colour bar, red at the top, blue at the bottom, with the tick
/// labels `+scale`, `0`, `−scale` from top to bottom. The scale it shows is returned.
fn check_shape_key(picture: &Svg, name: &str) -> f64 {
    let key = key_box(picture, name);
    let springs: Vec<(f64, f64)> = picture
        .segments("springs")
        .into_iter()
        .flat_map(|(_, a, b)| [a, b])
        .collect();
    assert!(!springs.is_empty(), "{name}: no springs drawn");
    let network = Rect::around(springs, 8.0);
    assert!(
        !network.intersects(&key),
        "{name}: the key {key:?} covers the network {network:?}"
    );
    for (tag, fill, class) in [
        ("circle", FREE, "free-nodes"),
        ("polygon", FIXED, "fixed-nodes"),
    ] {
        // One sample in the key (drawn by plotters), the markers beside it.
        let samples: Vec<(f64, f64)> = picture
            .with(tag, "fill", fill)
            .iter()
            .map(|a| centre(tag, a))
            .collect();
        assert_eq!(samples.len(), 1, "{name}: {tag} samples");
        assert!(
            key.contains(samples[0]),
            "{name}: the {tag} sample is not in the key"
        );
        let markers = picture.marks(class);
        assert!(!markers.is_empty(), "{name}: no {class}");
        assert!(
            markers
                .iter()
                .all(|&m| network.contains(m) && !key.contains(m)),
            "{name}: a {class} marker outside the network's extent or in the key"
        );
    }

    // The colour bar: filled rectangles inside the key, top to bottom.
    let mut bar: Vec<(f64, [u8; 3])> = picture
        .elements
        .iter()
        .filter(|(tag, a)| tag == "rect" && a.get("fill").is_some_and(|f| f.starts_with('#')))
        .filter_map(|(_, a)| {
            let (x, y): (f64, f64) = (a["x"].parse().unwrap(), a["y"].parse().unwrap());
            let fill = &a["fill"];
            let channel = |c: usize| u8::from_str_radix(&fill[1 + 2 * c..3 + 2 * c], 16).unwrap();
            let rgb = [channel(0), channel(1), channel(2)];
            (key.contains((x, y)) && rgb != [255, 255, 255]).then_some((y, rgb))
        })
        .collect();
    bar.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(bar.len() >= 8, "{name}: colour bar of {} boxes", bar.len());
    let (top, bottom) = (bar[0].1, bar[bar.len() - 1].1);
    assert!(
        top[0] > 180 && top[2] < 60,
        "{name}: top of the bar {top:?}"
    );
    assert!(
        bottom[2] > 150 && bottom[0] < 60,
        "{name}: bottom of the bar {bottom:?}"
    );

    // Tick labels: the first number of each label in the key, with its height.
    let ticks: Vec<(f64, f64)> = picture
        .labels_in(&key)
        .iter()
        .filter_map(|(_, y, t)| number(t.split_whitespace().next()?).map(|v| (*y, v)))
        .collect();
    let value_at = |wanted: &str| {
        picture
            .labels_in(&key)
            .iter()
            .find(|(_, _, t)| t.contains(wanted))
            .map(|(_, y, t)| (*y, number(t.split_whitespace().next().unwrap()).unwrap()))
            .unwrap_or_else(|| {
                panic!(
                    "{name}: no `{wanted}` label in {:?}",
                    picture.labels_in(&key)
                )
            })
    };
    let (y_high, high) = value_at("stretched");
    let (y_low, low) = value_at("compressed");
    let zero = ticks
        .iter()
        .find(|(_, v)| *v == 0.0)
        .unwrap_or_else(|| panic!("{name}: no 0 tick in {ticks:?}"));
    assert!(high > 0.0 && low == -high, "{name}: ticks {high}, {low}");
    assert!(
        y_high < zero.0 && zero.0 < y_low,
        "{name}: tick order {y_high}, {}, {y_low}",
        zero.0
    );
    // Every tick label lies between the extremes, in order of value.
    let mut ordered = ticks.clone();
    ordered.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!(
        ordered.windows(2).all(|w| w[0].1 > w[1].1),
        "{name}: ticks not descending: {ordered:?}"
    );
    assert!(picture
        .labels_in(&key)
        .iter()
        .any(|(_, _, t)| t.contains("strain ε")));
    high
}

#[test]
fn shape_plots_keep_their_key_beside_the_network_with_a_strain_colour_bar() {
    let out = common::fresh_dir("pictures-homework-b");
    ok(springnet(&[
        "run",
        &homework_b_scenario(),
        "--out",
        s(&out),
        "--svg",
    ]));
    // Network (b): springs 0–1, 1–2, 0–3, 2–3; rest lengths from the initial positions.
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let strain = |r: &[f64], i: usize, j: usize| {
        let length = |r: &[f64]| (r[1 + 2 * i] - r[1 + 2 * j]).hypot(r[2 + 2 * i] - r[2 + 2 * j]);
        length(r) / length(&rows[0]) - 1.0
    };
    // The snapshots (t = 0, 0.1, 1, 10, 100 s: frames 0, 1, 10, 100, 1000) share one scale,
    // the largest |ε| among them.
    let scale = [0, 1, 10, 100, 1000]
        .iter()
        .flat_map(|&f| [(0, 1), (1, 2), (0, 3), (2, 3)].map(|(i, j)| strain(&rows[f], i, j).abs()))
        .fold(0.0, f64::max);
    assert!(scale > 0.01, "{scale}");
    for t in ["0", "0.1", "1", "10", "100"] {
        let name = format!("shape_t{t}");
        let shown = check_shape_key(&svg(&out.join(format!("plots/{name}.svg"))), &name);
        // Printed to three decimals.
        assert!(
            (shown - scale).abs() <= 5e-4 + 1e-12,
            "{name}: colour bar to {shown}, largest strain {scale}"
        );
    }
}

#[test]
fn a_generated_sheet_fills_its_plot_and_the_key_stays_beside_it() {
    let dir = common::fresh_dir("pictures-sheet");
    ok(springnet(&[
        "generate",
        "sheet",
        "--nx",
        "8",
        "--ny",
        "8",
        "--shear",
        "--out",
        s(&dir),
    ]));
    let out = dir.join("out");
    ok(springnet(&[
        "run",
        s(&dir.join("scenario.toml")),
        "--t-end",
        "0.1",
        "--out",
        s(&out),
        "--svg",
    ]));
    let mut checked = 0;
    for entry in std::fs::read_dir(out.join("plots")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("shape_t") && name.ends_with(".svg") {
            assert!(check_shape_key(&svg(&path), &name) > 0.0);
            checked += 1;
        }
    }
    assert_eq!(checked, 5);
}

/// The plot area of a line chart: the extent of its light grid lines.
fn plot_area(picture: &Svg) -> Rect {
    let ends = picture
        .with("line", "stroke", "#EBEBEB")
        .iter()
        .flat_map(|a| {
            let v = |k: &str| a[k].parse::<f64>().unwrap();
            [(v("x1"), v("y1")), (v("x2"), v("y2"))]
        })
        .collect::<Vec<_>>();
    assert!(!ends.is_empty(), "no grid");
    Rect::around(ends, 0.0)
}

/// The y-axis tick values of a line chart (right-aligned numbers left of the plot).
fn y_ticks(picture: &Svg, area: &Rect) -> Vec<f64> {
    picture
        .labels
        .iter()
        .filter(|(a, _)| a.get("text-anchor").map(String::as_str) == Some("end"))
        .filter(|(a, _)| a["x"].parse::<f64>().unwrap() < area.left)
        .filter_map(|(_, t)| number(t))
        .collect()
}

/// `column` of the CSV file `path` (its header names the columns).
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().trim().parse().unwrap())
        .collect()
}

#[test]
fn compare_axes_come_from_the_runs_that_did_not_diverge() {
    let out = common::fresh_dir("pictures-compare-diverged");
    // Forward Euler diverges on network (b) at Δt = 0.1 s (t = 3.2 s, energy 3.3e3 J);
    // compare still succeeds: the divergence is a result.
    let stdout = ok(springnet(&[
        "compare",
        &homework_b_scenario(),
        "--methods",
        "implicit-euler,newmark,forward-euler,verlet",
        "--dt",
        "0.1",
        "--t-end",
        "10",
        "--out",
        s(&out),
    ]));
    assert!(stdout.contains("diverged at t = 3.2 s"), "{stdout}");
    let kept = ["implicit-euler_dt0.1", "newmark_dt0.1", "verlet_dt0.1"];
    let diverged_color = "#2CA02C"; // third run: PALETTE[2]
    let charts = [
        ("compare_energy", "energy.csv", "total"),
        ("compare_y_node1", "trajectory.csv", "y1"),
        ("compare_y_node3", "trajectory.csv", "y3"),
    ];
    for (stem, file, name) in charts {
        let picture = svg(&out.join(format!("plots/{stem}.svg")));
        let range = |dir: &str| {
            let values = column(&out.join(dir).join(file), name);
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let (lo, hi) = kept
            .iter()
            .map(|d| range(d))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (c, d)| {
                (a.min(c), b.max(d))
            });
        let (bad_lo, bad_hi) = range("forward-euler_dt0.1");
        let span = hi - lo;
        assert!(
            bad_hi > hi + 0.2 * span || bad_lo < lo - 0.2 * span,
            "{stem}: forward Euler {bad_lo}..{bad_hi} within {lo}..{hi}"
        );
        // The axes: the kept runs' range, padded by 5 %, and no more.
        let area = plot_area(&picture);
        let ticks = y_ticks(&picture, &area);
        assert!(ticks.len() >= 3, "{stem}: ticks {ticks:?}");
        for tick in &ticks {
            assert!(
                lo - 0.06 * span <= *tick && *tick <= hi + 0.06 * span,
                "{stem}: tick {tick} outside {lo}..{hi}"
            );
        }
        // The diverged run is drawn clipped to the plot area and marked (×: two lines)
        // where it leaves, in the plot and beside its key entry.
        let key = key_box(&picture, stem);
        let drawn: Vec<(f64, f64)> = picture
            .with("polyline", "stroke", diverged_color)
            .iter()
            .flat_map(|a| points(&a["points"]))
            .filter(|&p| !key.contains(p))
            .collect();
        let crosses = picture.with("line", "stroke", diverged_color).len();
        assert!(
            crosses >= 4 && crosses % 2 == 0,
            "{stem}: {crosses} cross strokes"
        );
        assert!(!drawn.is_empty(), "{stem}: forward Euler not drawn");
        let slack = Rect {
            left: area.left - 1.0,
            top: area.top - 1.0,
            right: area.right + 1.0,
            bottom: area.bottom + 1.0,
        };
        assert!(
            drawn.iter().all(|&p| slack.contains(p)),
            "{stem}: forward Euler drawn outside {area:?}"
        );
        // The key, right of the plot, says so.
        assert!(
            key.left > area.right,
            "{stem}: key {key:?} over the plot {area:?}"
        );
        let texts: Vec<String> = picture.labels_in(&key).into_iter().map(|l| l.2).collect();
        assert!(
            texts.iter().any(|t| t == "forward-euler Δt = 0.1 s"),
            "{texts:?}"
        );
        assert!(
            texts
                .iter()
                .any(|t| t.starts_with("diverged at t = 3.2 s") && t.contains("clipped")),
            "{stem}: {texts:?}"
        );
        // The reference (smallest Δt, then highest order: newmark) says it is
        // (newcomer3 item 9).
        assert!(
            texts.iter().any(|t| t == "newmark Δt = 0.1 s (reference)"),
            "{texts:?}"
        );
        assert!(texts.iter().any(|t| t == "verlet Δt = 0.1 s"), "{texts:?}");
    }
}

/// Issue 12 part 8: a shape SVG is well-formed XML in which every spring is one segment
/// of a `springs` path (coloured by strain class), each broken spring one dashed segment,
/// the free and fixed nodes one mark each, and the colour bar's ends the largest strain
/// among the springs drawn (computed here from trajectory.csv).
#[test]
fn a_shape_svg_draws_every_spring_once_broken_ones_dashed_with_the_colour_bar_of_its_strains() {
    // A chain 0–1–2–3 along x, 0 held, 3 pulled at 1 m/s; the weak middle spring (k = 1
    // against 100) takes nearly all the stretch and breaks past ε = 0.2 (at t ≈ 0.2 s),
    // while the long spring 0–3 beside the chain stays whole (ε = 0.5/3 at t = 0.5 s).
    let scenario = common::write_case(
        "pictures-broken-chain",
        "0, 0\n1, 0\n2, 0\n3, 0\n",
        "0, 1, 100\n1, 2, 1\n2, 3, 100\n0, 3, 10\n",
        "fixed = [0]\nmass = 0.01\ngravity = [0.0, 0.0]\nbreak_strain = 0.2\n\
         [output]\nsnapshots = [0.5]\n\
         [[motion]]\nnodes = [3]\ndofs = \"x\"\nvelocity = [1.0, 0.0]\n",
        "dt = 0.01\nend = 0.5",
    );
    let out = common::fresh_dir("pictures-broken-chain-out");
    ok(springnet(&["run", s(&scenario), "--out", s(&out), "--svg"]));
    let broken = std::fs::read_to_string(out.join("broken.csv")).unwrap();
    assert_eq!(broken.lines().count(), 2, "one break: {broken}");
    let picture = svg(&out.join("plots/shape_t0.5.svg"));
    let springs = picture.segments("springs");
    let dashed = picture.paths("broken-springs");
    assert_eq!(springs.len(), 3, "{springs:?}");
    assert_eq!(dashed.len(), 1);
    assert_eq!(dashed[0].1.len(), 1, "one broken spring");
    assert!(dashed[0].0.contains_key("stroke-dasharray"));
    // Node 0 held; node 3, moved by a [[motion]], has its own marker (newcomer3 item 14).
    assert_eq!(picture.marks("free-nodes").len(), 2);
    assert_eq!(picture.marks("fixed-nodes").len(), 1);
    assert_eq!(picture.marks("moved-nodes").len(), 1);
    assert!(picture.has_text("moved (motion[0])"));
    assert!(
        picture.has_text("broken (dashed): 1"),
        "{:?}",
        picture.texts
    );
    // The colour bar's end: the largest |ε| of springs 0–1, 2–3 and 0–3 at t = 0.5 s
    // (the broken one left out), printed to three decimals.
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let last = rows.last().unwrap();
    assert!((last[0] - 0.5).abs() < 1e-9);
    let strain = |i: usize, j: usize, rest: f64| {
        ((last[1 + 2 * i] - last[1 + 2 * j]).hypot(last[2 + 2 * i] - last[2 + 2 * j]) / rest - 1.0)
            .abs()
    };
    let largest = strain(0, 1, 1.0)
        .max(strain(2, 3, 1.0))
        .max(strain(0, 3, 3.0));
    assert!((largest - 0.5 / 3.0).abs() < 0.01, "{largest}");
    let shown = check_shape_key(&picture, "broken chain");
    assert!(
        (shown - largest).abs() <= 5e-4 + 1e-12,
        "colour bar to {shown}, largest strain {largest}"
    );
}

/// Issue 15 part 6: the drop example's ground (the plane y = 0) is drawn as a line across
/// the plot at y = 0, with hatching below it (the solid side), and named in the key.
#[test]
fn the_drop_examples_ground_line_is_drawn_at_y_0_with_hatching_below() {
    let out = common::fresh_dir("pictures-drop");
    ok(springnet(&[
        "run",
        s(&common::example("drop").join("scenario.toml")),
        "--t-end",
        "0.05",
        "--out",
        s(&out),
        "--svg",
    ]));
    let picture = svg(&out.join("plots/shape_t0.svg"));
    // Pixels from metres, fitted on two free nodes at different heights at t = 0 (node
    // markers are in node order).
    let (_, rows) = common::read_csv(&out.join("trajectory.csv"));
    let first = &rows[0];
    let marks = picture.marks("free-nodes");
    let (low, high) = (0, marks.len() - 1);
    let (y_low, y_high) = (first[2 + 2 * low], first[2 + 2 * high]);
    assert!((y_high - y_low).abs() > 0.05);
    let per_metre = (marks[high].1 - marks[low].1) / (y_high - y_low);
    let ground_pixel = marks[low].1 - per_metre * y_low;
    let segments = picture.segments("obstacle");
    let (_, a, b) = &segments[0];
    assert!(
        (a.1 - ground_pixel).abs() < 1.0 && (b.1 - ground_pixel).abs() < 1.0,
        "ground at {a:?}–{b:?}, y = 0 is pixel row {ground_pixel}"
    );
    // Across the plot: at least as wide as the sheet.
    let xs: Vec<f64> = marks.iter().map(|m| m.0).collect();
    let (left, right) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    assert!(a.0.min(b.0) < left && a.0.max(b.0) > right, "{a:?}–{b:?}");
    // Hatches: short strokes starting on the line and going down (pixels grow down).
    let hatches = &segments[1..];
    assert!(hatches.len() > 10, "{} hatches", hatches.len());
    for (_, p, q) in hatches {
        assert!((p.1 - ground_pixel).abs() < 1.0, "{p:?}");
        assert!(q.1 > p.1 + 3.0, "hatch {p:?}–{q:?} not below the line");
    }
    assert!(picture.has_text("ground, μ 0.3"), "{:?}", picture.texts);
}

/// The range band of `y_free_nodes` (many free nodes): opaque, in a quarter of the mean
/// line's colour over white (`(31, 119, 180)` → `(199, 221, 236)`), over the grid and under
/// the mean line. In the PNG it covers the pixels of its polygon in the SVG: no grid line
/// shows through it, and the mean line over it (2 px) takes only a few per cent.
#[test]
fn the_range_band_is_opaque_over_the_grid_where_its_polygon_is() {
    let net = common::fresh_dir("pictures-band");
    ok(springnet(&[
        "generate",
        "sheet",
        "--nx",
        "6",
        "--ny",
        "6",
        "--fix",
        "top",
        "--dt",
        "0.01",
        "--t-end",
        "0.5",
        "--out",
        s(&net),
    ]));
    let out = common::fresh_dir("pictures-band-out");
    ok(springnet(&[
        "run",
        s(&net.join("scenario.toml")),
        "--out",
        s(&out),
        "--svg",
    ]));
    let picture = svg(&out.join("plots/y_free_nodes.svg"));
    let bands = picture.with("polygon", "fill", "#C7DDEC");
    assert_eq!(bands.len(), 1, "one band polygon");
    let corners = points(&bands[0]["points"]);
    let twice_area: f64 = (0..corners.len())
        .map(|k| {
            let ((x0, y0), (x1, y1)) = (corners[k], corners[(k + 1) % corners.len()]);
            x0 * y1 - x1 * y0
        })
        .sum();
    let area = twice_area.abs() / 2.0;
    assert!(area > 10_000.0, "a band of {area} px²");
    let png = image::open(out.join("plots/y_free_nodes.png"))
        .unwrap()
        .to_rgb8();
    let band_pixels = png.pixels().filter(|p| p.0 == [199, 221, 236]).count() as f64;
    let ratio = band_pixels / area;
    assert!(
        (0.9..1.02).contains(&ratio),
        "{band_pixels} band pixels, polygon {area} px²"
    );
}

/// A chain of four springs, node 4 held, node 0 pulled along −x at 1 cm/s (its y held
/// too, so the motion prescribes a component that never moves); tiny masses, no gravity.
fn chain_pulled_left(name: &str) -> std::path::PathBuf {
    let case = common::write_case(
        name,
        "0 0\n1 0\n2 0\n3 0\n4 0\n",
        "0 1 10\n1 2 10\n2 3 10\n3 4 10\n",
        "gravity = [0.0, 0.0]\nmass = 1e-6\n[[motion]]\nnodes = [4]\n\
         [[motion]]\nnodes = [0]\nvelocity = [-0.01, 0.0]",
        "dt = 0.01\nend = 1",
    );
    let out = common::fresh_dir(&format!("{name}-out"));
    ok(springnet(&["run", s(&case), "--out", s(&out), "--svg"]));
    out
}

/// Issue newcomer3 item 2: a grip pulled left reads as a pull, rising to the right along
/// −x (so says the axis label), and the y it holds, which never moves, is not drawn.
#[test]
fn force_displacement_is_along_the_direction_of_travel_and_leaves_out_held_components() {
    let out = chain_pulled_left("pictures-pull-left");
    let picture = svg(&out.join("plots/force_displacement.svg"));
    assert!(
        picture.has_text("displacement of the moving support along −x (m)"),
        "{:?}",
        picture.texts
    );
    assert!(picture.has_text("total reaction along −x (N)"));
    assert!(picture.has_text("node 0 (motion[1]), along −x"));
    assert!(
        !picture.texts.iter().any(|t| t.starts_with("y of")),
        "the held y is drawn: {:?}",
        picture.texts
    );
    // The curve, not the key's two-point sample of it.
    let curves: Vec<_> = picture
        .with("polyline", "stroke", FREE)
        .into_iter()
        .filter(|a| points(&a["points"]).len() > 10)
        .collect();
    assert_eq!(curves.len(), 1, "one curve");
    let curve = points(&curves[0]["points"]);
    let (first, last) = (curve[0], curve[curve.len() - 1]);
    // Pixels: x to the right, y down. Rising to the right: up (smaller y) as x grows.
    assert!(
        last.0 > first.0 + 500.0 && last.1 < first.1 - 300.0,
        "{first:?} → {last:?}"
    );
}

/// Issue newcomer3 item 14: the pulled node has its own marker and key entry, not a free
/// node's; no axis reads "-0.0".
#[test]
fn nodes_of_a_motion_have_their_own_marker_and_no_tick_reads_minus_zero() {
    let out = chain_pulled_left("pictures-moved-marker");
    let mut shapes = 0;
    for entry in std::fs::read_dir(out.join("plots")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.ends_with(".svg") {
            continue;
        }
        let picture = svg(&path);
        for (_, label) in &picture.labels {
            assert!(
                !(label.starts_with('-') && label[1..].chars().all(|c| c == '0' || c == '.')),
                "{name}: a tick reads {label}"
            );
        }
        if name.starts_with("shape_t") {
            shapes += 1;
            assert_eq!(picture.marks("moved-nodes").len(), 1, "{name}: node 0");
            assert_eq!(picture.marks("free-nodes").len(), 3, "{name}: nodes 1–3");
            assert!(picture.has_text("moved (motion[1])"), "{name}");
            assert_eq!(
                picture.with("polygon", "fill", "#2CA02C").len(),
                1,
                "{name}: one key sample"
            );
        }
    }
    assert!(shapes >= 2, "{shapes} shape pictures");
}

/// Newcomer3 item 9: over network (b)'s 100 s the methods oscillate too densely to draw
/// as lines and their envelopes overlap; `compare` then also draws the last 10 s, where
/// each run is a line again and the phase error shows.
#[test]
fn a_dense_compare_also_draws_its_last_tenth_as_lines() {
    let out = common::fresh_dir("pictures-compare-end");
    ok(springnet(&[
        "compare",
        &homework_b_scenario(),
        "--methods",
        "newmark,verlet",
        "--dt",
        "0.1",
        "--out",
        s(&out),
    ]));
    let whole = svg(&out.join("plots/compare_y_node3.svg"));
    assert!(whole.has_text("dense oscillation"), "{:?}", whole.texts);
    let end = svg(&out.join("plots/compare_y_node3_end.svg"));
    assert!(
        end.has_text("y(t) of node 3, the last 10 s"),
        "{:?}",
        end.texts
    );
    assert!(!end.has_text("dense oscillation"), "{:?}", end.texts);
    assert!(end.has_text("newmark Δt = 0.1 s (reference)"));
    assert!(end.has_text("verlet Δt = 0.1 s"));
    assert!(out.join("plots/compare_y_node3_end.png").exists());
}

/// Newcomer trial 4: the tensegrity's start (cables at ε = 0.25) was coloured on the
/// equilibrium's scale (±0.009), saturated, with nothing to say so. Each static picture
/// now has the scale of its own strains: the bar of `shape_t0` ends at the largest |ε|
/// at the initial positions, that of `shape_equilibrium` at the largest at the
/// equilibrium (strains from the springs file's rest lengths, `ε = |xi − xj|/l − 1`).
#[test]
fn a_static_runs_start_and_equilibrium_each_show_the_scale_of_their_own_strains() {
    let example = common::example("tensegrity");
    let out = common::fresh_dir("pictures-tensegrity");
    ok(springnet(&[
        "run",
        s(&example.join("scenario.toml")),
        "--out",
        s(&out),
        "--svg",
    ]));
    let numbers = |file: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(example.join(file))
            .unwrap()
            .lines()
            .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
            .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    let springs = numbers("springs.txt");
    let initial: Vec<f64> = numbers("nodes.txt").concat();
    let summary = common::summary(&out);
    let equilibrium: Vec<f64> = summary["equilibrium"]["positions"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| p.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()))
        .collect();
    let largest = |x: &[f64]| {
        springs
            .iter()
            .map(|sp| {
                let (i, j, l) = (sp[0] as usize, sp[1] as usize, sp[3]);
                let d: f64 = (0..3).map(|c| (x[3 * i + c] - x[3 * j + c]).powi(2)).sum();
                (d.sqrt() / l - 1.0).abs()
            })
            .fold(0.0, f64::max)
    };
    let (start, end) = (largest(&initial), largest(&equilibrium));
    assert!((start - 0.25).abs() < 1e-6, "cables at the start: {start}");
    assert!(end < 0.01, "largest strain at the equilibrium: {end}");
    for (name, scale) in [("shape_t0", start), ("shape_equilibrium", end)] {
        let shown = check_shape_key(&svg(&out.join(format!("plots/{name}.svg"))), name);
        // Printed to three decimals.
        assert!(
            (shown - scale).abs() <= 5e-4 + 1e-12,
            "{name}: colour bar to {shown}, largest strain {scale}"
        );
    }
}
