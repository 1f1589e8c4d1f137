//! The readers and the scenario loader never panic: on any input they return a network or
//! an error that points at a file (and a line where there is one).

use proptest::prelude::*;
use springnet::io::text::{read_masses, read_nodes, read_springs};
use springnet::io::{load, scenario::Scenario, InputError, Location};
use std::path::{Path, PathBuf};

/// Lines built from the pieces real files are made of, so that mutations reach deep
/// into the parsers rather than failing on the first byte.
fn line() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        "-?[0-9]{1,3}(\\.[0-9]{0,3})?(e-?[0-9]{1,3})?",
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("1e400".to_string()),
        Just("%%writefile".to_string()),
        "[a-z]{1,4}",
        Just("\u{feff}".to_string()),
        Just("é".to_string()),
    ];
    let separator = prop_oneof![
        Just(","),
        Just(" "),
        Just("\t"),
        Just(", "),
        Just(",,"),
        Just("")
    ];
    proptest::collection::vec((token, separator), 0..5).prop_map(|parts| {
        parts
            .into_iter()
            .map(|(t, s)| format!("{t}{s}"))
            .collect::<String>()
    })
}

fn file() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        // Structured lines with assorted endings and comments.
        proptest::collection::vec(
            (
                line(),
                prop_oneof![Just("\n"), Just("\r\n"), Just("# c\n"), Just("")]
            ),
            0..8
        )
        .prop_map(|lines| lines
            .into_iter()
            .flat_map(|(l, e)| format!("{l}{e}").into_bytes())
            .collect()),
        // Arbitrary bytes.
        proptest::collection::vec(any::<u8>(), 0..64),
    ]
}

fn points_at_a_file(error: &InputError, path: &Path) {
    match error.location() {
        Some(Location::File { path: p, .. }) => assert_eq!(p, path),
        other => panic!("unexpected location {other:?} for {error}"),
    }
    assert!(error.to_string().starts_with(&path.display().to_string()));
}

/// One edit of a file's bytes.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteByte(usize),
    InsertByte(usize, u8),
    ReplaceByte(usize, u8),
    DuplicateLine(usize),
    DeleteLine(usize),
    SwapLines(usize, usize),
    Truncate(usize),
    InsertLine(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let at = 0usize..512;
    prop_oneof![
        at.clone().prop_map(Mutation::DeleteByte),
        (at.clone(), any::<u8>()).prop_map(|(i, b)| Mutation::InsertByte(i, b)),
        (
            at.clone(),
            prop::sample::select(b"0123456789,. -e\t\r\n#".to_vec())
        )
            .prop_map(|(i, b)| Mutation::ReplaceByte(i, b)),
        at.clone().prop_map(Mutation::DuplicateLine),
        at.clone().prop_map(Mutation::DeleteLine),
        (at.clone(), at.clone()).prop_map(|(i, j)| Mutation::SwapLines(i, j)),
        at.clone().prop_map(Mutation::Truncate),
        (at, line()).prop_map(|(i, l)| Mutation::InsertLine(i, l)),
    ]
}

/// `text` with `mutations` applied in turn (positions wrap around its length).
fn mutate(text: &str, mutations: &[Mutation]) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    for m in mutations {
        let n = bytes.len().max(1);
        let mut lines: Vec<Vec<u8>> = bytes
            .split_inclusive(|&b| b == b'\n')
            .map(<[u8]>::to_vec)
            .collect();
        let count = lines.len().max(1);
        match m {
            Mutation::DeleteByte(i) if !bytes.is_empty() => {
                bytes.remove(i % n);
            }
            Mutation::InsertByte(i, b) => bytes.insert(i % (bytes.len() + 1), *b),
            Mutation::ReplaceByte(i, b) if !bytes.is_empty() => bytes[i % n] = *b,
            Mutation::DuplicateLine(i) if !lines.is_empty() => {
                let line = lines[i % count].clone();
                lines.insert(i % count, line);
                bytes = lines.concat();
            }
            Mutation::DeleteLine(i) if !lines.is_empty() => {
                lines.remove(i % count);
                bytes = lines.concat();
            }
            Mutation::SwapLines(i, j) if !lines.is_empty() => {
                lines.swap(i % count, j % count);
                bytes = lines.concat();
            }
            Mutation::Truncate(i) => bytes.truncate(i % (bytes.len() + 1)),
            Mutation::InsertLine(i, l) => {
                lines.insert(i % (lines.len() + 1), format!("{l}\n").into_bytes());
                bytes = lines.concat();
            }
            _ => {}
        }
    }
    bytes
}

/// The homework network (b) and its scenario, with every key a scenario may have.
const NODES: &str = "0, 0\n1, 0\n2, 0\n1, -1\n";
const SPRINGS: &str = "0, 1, 10\n1, 2, 20\n0, 3, 5\n2, 3, 5\n";
const MASSES: &str = "1\n1\n2\n1\n";
const SCENARIO: &str =
    "nodes = \"nodes.txt\"\nsprings = \"springs.txt\"\nmasses = \"masses.txt\"\n\
    fixed = [0, 2]\ngravity = [0.0, -9.81]\nallow_duplicate_springs = false\n[time]\ndt = 0.1\n\
    end = 1.0\n[integrator]\nmethod = \"newmark\"\nbeta = 0.25\ngamma = 0.5\ndamping = 0.1\n\
    tolerance = 1e-6\nmax_iterations = 50\nmax_halvings = 8\n[output]\nevery = 1\nenergy = true\n";

/// A folder of this test binary's own, reused by every case.
fn case_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mutated-network");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// Valid files edited byte by byte and line by line, loaded end to end (readers,
    /// scenario, model checks, warnings): a network, or an error located in one of them.
    #[test]
    fn mutated_networks_load_or_fail_at_a_location(
        nodes in proptest::collection::vec(mutation(), 0..4),
        springs in proptest::collection::vec(mutation(), 0..4),
        masses in proptest::collection::vec(mutation(), 0..2),
        scenario in proptest::collection::vec(mutation(), 0..3),
    ) {
        let dir = case_dir();
        std::fs::write(dir.join("nodes.txt"), mutate(NODES, &nodes)).unwrap();
        std::fs::write(dir.join("springs.txt"), mutate(SPRINGS, &springs)).unwrap();
        std::fs::write(dir.join("masses.txt"), mutate(MASSES, &masses)).unwrap();
        let scenario_path = dir.join("scenario.toml");
        std::fs::write(&scenario_path, mutate(SCENARIO, &scenario)).unwrap();
        match Scenario::from_file(&scenario_path).and_then(|s| load(&s)) {
            Ok(loaded) => prop_assert!(loaded.network.node_count() > 0),
            Err(InputError::Invalid { location, message }) => {
                prop_assert!(!message.is_empty());
                match location {
                    // Mostly a file in `dir`; a mutated scenario may name another path.
                    Location::File { path, .. } => prop_assert!(!path.as_os_str().is_empty()),
                    Location::Setting { key, .. } => prop_assert!(!key.is_empty()),
                }
            }
            Err(InputError::Io { path, .. }) => prop_assert!(!path.as_os_str().is_empty()),
        }
    }

    #[test]
    fn readers_return_a_value_or_a_located_error(bytes in file()) {
        let path = Path::new("fuzz.txt");
        if let Err(e) = read_nodes(bytes.as_slice(), path) {
            points_at_a_file(&e, path);
        }
        if let Err(e) = read_springs(bytes.as_slice(), path) {
            points_at_a_file(&e, path);
        }
        if let Err(e) = read_masses(bytes.as_slice(), path) {
            points_at_a_file(&e, path);
        }
    }

    #[test]
    fn scenario_loader_returns_a_value_or_a_located_error(
        keys in proptest::collection::vec(
            prop_oneof![
                Just("nodes = \"n.txt\"\n"), Just("springs = \"s.txt\"\n"), Just("fixed = [0, 2]\n"),
                Just("fixed = [-1]\n"), Just("mass = 1.0\n"), Just("masses = \"m.txt\"\n"),
                Just("gravity = [0.0]\n"), Just("[time]\n"), Just("dt = 0.1\n"), Just("end = 1\n"),
                Just("[integrator]\n"), Just("method = \"x\"\n"), Just("[output]\n"), Just("every = 0\n"),
                Just("é = ["), Just("\u{feff}"), Just("bogus = 1\n"), Just("dt = \"a\"\n"),
                Just("beta = 0\n"), Just("gamma = -1\n"), Just("damping = nan\n"),
                Just("max_halvings = 40\n"), Just("allow_duplicate_springs = 3\n"),
                Just("energy = false\n"), Just("method = \"static\"\n"),
            ],
            0..10,
        )
    ) {
        let text: String = keys.concat();
        let path = Path::new("scenario.toml");
        match Scenario::from_toml(&text, path) {
            Ok(scenario) => {
                let _ = scenario.validate();
            }
            Err(e) => {
                assert!(e.to_string().starts_with("scenario.toml"), "{e}");
            }
        }
    }
}
