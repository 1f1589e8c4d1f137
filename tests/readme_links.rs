//! Every relative link and picture in the README (and in docs/*.md) names a file that is in
//! the repository, so a newcomer never meets a broken picture or a dead link.

use std::path::{Path, PathBuf};

/// The targets of the `](target)` links in a markdown text, without `#anchors`, skipping
/// web addresses and pure anchors.
fn relative_links(text: &str) -> Vec<String> {
    let mut links = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find("](") {
        rest = &rest[start + 2..];
        let Some(end) = rest.find(')') else { break };
        let target = rest[..end].split('#').next().unwrap_or("").trim();
        let web = target.starts_with("http://") || target.starts_with("https://");
        if !target.is_empty() && !web && !target.starts_with("mailto:") && !target.contains(' ') {
            links.push(target.to_string());
        }
        rest = &rest[end..];
    }
    links
}

fn check(file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let base = file.parent().unwrap();
    relative_links(&text)
        .into_iter()
        .filter(|target| !base.join(target).exists())
        .map(|target| format!("{}: `{target}` does not exist", file.display()))
        .collect()
}

#[test]
fn every_relative_link_in_the_readme_and_docs_names_a_file_that_exists() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    for entry in std::fs::read_dir(root.join("docs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            files.push(path);
        }
    }
    let readme = std::fs::read_to_string(&files[0]).unwrap();
    assert!(
        relative_links(&readme)
            .iter()
            .filter(|l| l.ends_with(".png") || l.ends_with(".gif"))
            .count()
            >= 10,
        "the README shows its pictures"
    );
    let broken: Vec<String> = files.iter().flat_map(|f| check(f)).collect();
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_link_reader_finds_relative_targets_and_skips_web_addresses() {
    let text = "see [a](docs/a.md#x), ![p](docs/p.png) and [w](https://x.org/y) or [h](#top)";
    assert_eq!(relative_links(text), vec!["docs/a.md", "docs/p.png"]);
}
