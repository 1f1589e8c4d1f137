//! Reading the pictures springnet draws: PNG ink, SVG elements and texts.

use std::collections::HashMap;
use std::path::Path;

/// Size of a PNG and how many of its pixels are not white.
pub fn png_ink(path: &Path) -> (u32, u32, usize) {
    let image = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let ink = image.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    (image.width(), image.height(), ink)
}

/// An SVG file, parsed.
pub struct Svg {
    pub width: u32,
    pub height: u32,
    /// Element count by tag name.
    pub tags: HashMap<String, usize>,
    /// Every text element's content.
    pub texts: Vec<String>,
    /// `(tag, attributes)` of every element.
    pub elements: Vec<(String, HashMap<String, String>)>,
    /// Every text element: its attributes and its content, trimmed.
    pub labels: Vec<(HashMap<String, String>, String)>,
}

pub fn svg(path: &Path) -> Svg {
    let text = std::fs::read_to_string(path).unwrap();
    let doc =
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let size = |name: &str| root.attribute(name).unwrap().parse::<u32>().unwrap();
    let mut tags = HashMap::new();
    let mut texts = Vec::new();
    let mut elements = Vec::new();
    let mut labels = Vec::new();
    for node in doc.descendants().filter(|n| n.is_element()) {
        let tag = node.tag_name().name().to_string();
        *tags.entry(tag.clone()).or_insert(0) += 1;
        if tag == "text" {
            texts.push(node.text().unwrap_or("").to_string());
        }
        let attributes: HashMap<String, String> = node
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect();
        if tag == "text" {
            let content = node.text().unwrap_or("").trim().to_string();
            labels.push((attributes.clone(), content));
        }
        elements.push((tag, attributes));
    }
    Svg {
        width: size("width"),
        height: size("height"),
        tags,
        texts,
        elements,
        labels,
    }
}

/// A rectangle in pixels: left, top, right, bottom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

impl Rect {
    /// The smallest rectangle holding `points`, grown by `pad` on every side.
    pub fn around(points: impl IntoIterator<Item = (f64, f64)>, pad: f64) -> Rect {
        let mut r = Rect {
            left: f64::INFINITY,
            top: f64::INFINITY,
            right: f64::NEG_INFINITY,
            bottom: f64::NEG_INFINITY,
        };
        for (x, y) in points {
            r.left = r.left.min(x - pad);
            r.right = r.right.max(x + pad);
            r.top = r.top.min(y - pad);
            r.bottom = r.bottom.max(y + pad);
        }
        r
    }

    pub fn intersects(&self, other: &Rect) -> bool {
        self.left < other.right
            && other.left < self.right
            && self.top < other.bottom
            && other.top < self.bottom
    }

    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        self.left <= x && x <= self.right && self.top <= y && y <= self.bottom
    }
}

/// The numbers in a `points` attribute, as `(x, y)` pairs.
pub fn points(attribute: &str) -> Vec<(f64, f64)> {
    let v: Vec<f64> = attribute
        .split([' ', ','])
        .filter(|v| !v.is_empty())
        .map(|v| v.parse().unwrap())
        .collect();
    v.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

impl Svg {
    pub fn has_text(&self, wanted: &str) -> bool {
        self.texts.iter().any(|t| t.contains(wanted))
    }

    /// The frame of the key (legend, colour bar): the rectangles springnet outlines in
    /// its key colour.
    pub fn key_boxes(&self) -> Vec<Rect> {
        self.with("rect", "stroke", KEY_BORDER)
            .iter()
            .filter(|a| a.get("fill").map(String::as_str) == Some("none"))
            .map(|a| {
                let v = |k: &str| a[k].parse::<f64>().unwrap();
                Rect {
                    left: v("x"),
                    top: v("y"),
                    right: v("x") + v("width"),
                    bottom: v("y") + v("height"),
                }
            })
            .collect()
    }

    /// Text elements whose anchor point lies in `area`: `(x, y, text)`.
    pub fn labels_in(&self, area: &Rect) -> Vec<(f64, f64, String)> {
        self.labels
            .iter()
            .map(|(a, t)| (a["x"].parse().unwrap(), a["y"].parse().unwrap(), t.clone()))
            .filter(|&(x, y, _)| area.contains((x, y)))
            .collect()
    }

    /// Elements of `tag` whose `attribute` is `value`.
    pub fn with(&self, tag: &str, attribute: &str, value: &str) -> Vec<&HashMap<String, String>> {
        self.elements
            .iter()
            .filter(|(t, a)| t == tag && a.get(attribute).map(String::as_str) == Some(value))
            .map(|(_, a)| a)
            .collect()
    }
}

/// Checks that `stem`.png and `stem`.svg in `dir` agree in size and both show something.
pub fn check_pair(dir: &Path, stem: &str) -> Svg {
    let (w, h, ink) = png_ink(&dir.join(format!("{stem}.png")));
    assert!(
        ink > (w * h) as usize / 100,
        "{stem}.png: only {ink} non-white pixels"
    );
    let svg = svg(&dir.join(format!("{stem}.svg")));
    assert_eq!((svg.width, svg.height), (w, h), "{stem}");
    assert!(
        svg.tags.get("polyline").copied().unwrap_or(0) > 0,
        "{stem}.svg draws no lines"
    );
    assert!(
        svg.tags.get("text").copied().unwrap_or(0) > 5,
        "{stem}.svg has no labels"
    );
    svg
}

pub const FREE: &str = "#1F77B4";

pub const FIXED: &str = "#D62728";

/// The outline colour of the key's box.
pub const KEY_BORDER: &str = "#A0A0A0";

/// A number as springnet's labels write it (`−0.5` with a minus sign, `+1.682`).
pub fn number(text: &str) -> Option<f64> {
    text.replace('−', "-").trim_start_matches('+').parse().ok()
}

/// The subpaths of an SVG path's `d` as springnet writes it (`M`, `L`, `Z`, and the
/// relative arcs `a` of its discs): the points each visits, absolute.
pub fn subpaths(d: &str) -> Vec<Vec<(f64, f64)>> {
    let mut tokens: Vec<String> = Vec::new();
    let mut number = String::new();
    for c in d.chars() {
        if c.is_ascii_alphabetic() {
            if !number.is_empty() {
                tokens.push(std::mem::take(&mut number));
            }
            tokens.push(c.to_string());
        } else if c == ',' || c == ' ' {
            if !number.is_empty() {
                tokens.push(std::mem::take(&mut number));
            }
        } else {
            number.push(c);
        }
    }
    if !number.is_empty() {
        tokens.push(number);
    }
    let mut paths: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut k = 0;
    let value = |k: usize| -> f64 { tokens[k].parse().unwrap_or_else(|_| panic!("{d}")) };
    while k < tokens.len() {
        match tokens[k].as_str() {
            "M" => {
                paths.push(vec![(value(k + 1), value(k + 2))]);
                k += 3;
            }
            "L" => {
                paths.last_mut().unwrap().push((value(k + 1), value(k + 2)));
                k += 3;
            }
            "a" => {
                let path = paths.last_mut().unwrap();
                let (x, y) = *path.last().unwrap();
                path.push((x + value(k + 6), y + value(k + 7)));
                k += 8;
            }
            "Z" => k += 1,
            other => panic!("unexpected `{other}` in {d}"),
        }
    }
    paths
}

/// A point in pixels.
pub type Point = (f64, f64);
/// A path element's attributes and its subpaths.
pub type PathElement<'a> = (&'a HashMap<String, String>, Vec<Vec<Point>>);

impl Svg {
    /// The `<path class="…">` elements of a class: their attributes and subpaths.
    pub fn paths(&self, class: &str) -> Vec<PathElement<'_>> {
        self.with("path", "class", class)
            .into_iter()
            .map(|a| (a, subpaths(&a["d"])))
            .collect()
    }

    /// The segments of the paths of `class` (springs, obstacles), with their stroke.
    pub fn segments(&self, class: &str) -> Vec<(String, Point, Point)> {
        self.paths(class)
            .into_iter()
            .flat_map(|(a, subpaths)| {
                let stroke = a["stroke"].clone();
                subpaths
                    .into_iter()
                    .map(move |p| (stroke.clone(), p[0], p[p.len() - 1]))
            })
            .collect()
    }

    /// The centres of the marks (discs, triangles) of the paths of `class`.
    pub fn marks(&self, class: &str) -> Vec<(f64, f64)> {
        self.paths(class)
            .into_iter()
            .flat_map(|(_, subpaths)| subpaths)
            .map(|p| {
                if p.len() == 3 && (p[0].0 - p[2].0).abs() < 1e-9 && (p[0].1 - p[2].1).abs() < 1e-9
                {
                    // A disc: two half-circle arcs from its leftmost point.
                    (0.5 * (p[0].0 + p[1].0), 0.5 * (p[0].1 + p[1].1))
                } else {
                    let n = p.len() as f64;
                    (
                        p.iter().map(|q| q.0).sum::<f64>() / n,
                        p.iter().map(|q| q.1).sum::<f64>() / n,
                    )
                }
            })
            .collect()
    }
}
