//! The bad-input corpus (`tests/corpus/*/`): every case loads or fails exactly as its
//! `expected.txt` says. See `tests/corpus/README.md`.

use springnet::io::{load, scenario::Scenario, InputError};
use std::path::Path;

/// Loads a case's scenario and network: the warnings, or the error message.
fn outcome(dir: &Path) -> Result<Vec<String>, String> {
    let loaded = Scenario::from_file(&dir.join("scenario.toml")).and_then(|s| load(&s));
    match loaded {
        Ok(l) => Ok(l.warnings.iter().map(ToString::to_string).collect()),
        Err(e @ (InputError::Io { .. } | InputError::Invalid { .. })) => Err(e.to_string()),
    }
}

#[test]
fn every_corpus_case_fails_or_loads_as_expected() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut cases: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    cases.sort();
    assert!(cases.len() >= 24, "the corpus has {} cases", cases.len());
    for case in &cases {
        let name = case.file_name().unwrap().to_string_lossy();
        let expected = std::fs::read_to_string(case.join("expected.txt")).unwrap();
        let mut lines = expected.lines();
        let kind = lines.next().unwrap();
        let parts: Vec<&str> = lines.filter(|l| *l != "warning").collect();
        match (kind, outcome(case)) {
            ("error", Err(message)) => {
                for part in &parts {
                    assert!(message.contains(part), "{name}: `{message}` lacks `{part}`");
                }
            }
            ("ok", Ok(warnings)) => {
                if expected.lines().any(|l| l == "warning") {
                    assert!(!warnings.is_empty(), "{name}: expected a warning");
                }
                let all = warnings.join("\n");
                for part in &parts {
                    assert!(all.contains(part), "{name}: warnings `{all}` lack `{part}`");
                }
            }
            (kind, got) => panic!("{name}: expected {kind}, got {got:?}"),
        }
    }
}
