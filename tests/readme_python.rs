//! The README's Python snippet ("Loading results in Python") runs against fresh results
//! and prints exactly what the README says it prints.
//!
//! It needs Python with NumPy: `SPRINGNET_PYTHON` names the interpreter (`.ci/run` sets it
//! to the virtual environment it makes, `target/py-venv`), else `python3`. Where NumPy is
//! missing the test fails if `SPRINGNET_PYTHON` or `CI` is set, and otherwise says that it
//! skipped, so that `cargo test` needs only a Rust toolchain.

use std::path::Path;
use std::process::Command;

const MARKER: &str = "<!-- The block below is run by tests/readme_python.rs";

/// The fenced block of `kind` (`python`, `text`) that comes first after `from` in `text`.
fn block_after<'a>(text: &'a str, from: usize, kind: &str) -> (&'a str, usize) {
    let fence = format!("```{kind}\n");
    let start = from + text[from..].find(&fence).expect("a fenced block") + fence.len();
    let end = start + text[start..].find("```").expect("a closing fence");
    (&text[start..end], end + 3)
}

#[test]
fn the_readme_python_snippet_runs_and_prints_what_the_readme_says() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let at = readme
        .find(MARKER)
        .expect("the snippet's marker in README.md");
    let (snippet, after) = block_after(&readme, at, "python");
    let (expected, _) = block_after(&readme, after, "text");

    let required =
        std::env::var_os("SPRINGNET_PYTHON").is_some() || std::env::var_os("CI").is_some();
    let python = std::env::var("SPRINGNET_PYTHON").unwrap_or_else(|_| "python3".into());
    let numpy = Command::new(&python).args(["-c", "import numpy"]).output();
    if !numpy.as_ref().is_ok_and(|o| o.status.success()) {
        assert!(
            !required,
            "{python} cannot import numpy ({numpy:?}): .ci/run installs it into target/py-venv"
        );
        eprintln!("skipped: {python} has no numpy (set SPRINGNET_PYTHON to one that has)");
        return;
    }

    let dir = std::env::temp_dir().join(format!("springnet-readme-python-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let scenario = root.join("examples/homework-b/scenario.toml");
    for extra in [
        &["--out", "out"][..],
        &["--format", "npy", "--out", "out-npy"][..],
    ] {
        let run = Command::new(env!("CARGO_BIN_EXE_springnet"))
            .current_dir(&dir)
            .arg("run")
            .arg(&scenario)
            .arg("--no-plots")
            .args(extra)
            .output()
            .expect("springnet run");
        assert!(run.status.success(), "{run:?}");
    }
    let output = Command::new(&python)
        .current_dir(&dir)
        .args(["-c", snippet])
        .output()
        .expect("python runs");
    let _ = std::fs::remove_dir_all(&dir);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "the snippet failed:\n{stderr}");
    assert_eq!(
        String::from_utf8_lossy(&output.stdout),
        expected,
        "{stderr}"
    );
}
