//! The readers and the scenario loader never panic: on any input they return a network or
//! an error that points at a file (and a line where there is one).

use proptest::prelude::*;
use springnet::io::text::{read_masses, read_nodes, read_springs};
use springnet::io::{scenario::Scenario, InputError, Location};
use std::path::Path;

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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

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
