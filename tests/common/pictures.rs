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
    for node in doc.descendants().filter(|n| n.is_element()) {
        let tag = node.tag_name().name().to_string();
        *tags.entry(tag.clone()).or_insert(0) += 1;
        if tag == "text" {
            texts.push(node.text().unwrap_or("").to_string());
        }
        let attributes = node
            .attributes()
            .map(|a| (a.name().to_string(), a.value().to_string()))
            .collect();
        elements.push((tag, attributes));
    }
    Svg {
        width: size("width"),
        height: size("height"),
        tags,
        texts,
        elements,
    }
}

impl Svg {
    pub fn has_text(&self, wanted: &str) -> bool {
        self.texts.iter().any(|t| t.contains(wanted))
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
