//! `springnet check` and `springnet info`: what a scenario holds, without running it.

use anyhow::Result;
use clap::Args;
use springnet::io::scenario::Scenario;
use springnet::plural::count;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Print the same as JSON.
    #[arg(long)]
    json: bool,
    /// Also ω_min above 100,000 free DOFs (a sparse factorisation: seconds)
    #[arg(long)]
    full: bool,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
}

pub fn info(args: &InfoArgs) -> Result<ExitCode> {
    let scenario = Scenario::from_file(&args.scenario)?;
    let report = springnet::analysis::InfoReport::with(&scenario, args.full)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.json())?);
    } else {
        print!("{report}");
    }
    Ok(ExitCode::SUCCESS)
}

/// Whether both errors are of the same setting (the same key or flag, or a key and the
/// table that holds it: `obstacle[1]` and `obstacle[1].kind`), or say the same.
fn same_setting(a: &springnet::io::InputError, b: &springnet::io::InputError) -> bool {
    use springnet::io::Location::Setting;
    let key = |e: &springnet::io::InputError| match e.location() {
        Some(Setting { scenario, key, .. }) => Some((scenario.clone(), key.clone())),
        _ => None,
    };
    let within = |inner: &str, outer: &str| {
        inner == outer
            || inner
                .strip_prefix(outer)
                .is_some_and(|rest| rest.starts_with('.'))
    };
    a.to_string() == b.to_string()
        || matches!((key(a), key(b)), (Some((fa, ka)), Some((fb, kb)))
            if fa == fb && (within(&ka, &kb) || within(&kb, &ka)))
}

pub fn check(args: &CheckArgs) -> Result<ExitCode> {
    let start = std::time::Instant::now();
    let text = springnet::limits::read_text(&args.scenario, springnet::limits::MAX_SCENARIO_BYTES)?;
    let scenario = Scenario::from_toml(&text, &args.scenario)?;
    springnet::interrupt::enter(springnet::interrupt::Phase::Reading);
    // The data files' errors first, then the settings' (a missing [time], a bad dt):
    // when both are wrong, both are reported.
    let settings = scenario.validate();
    let loaded = match (springnet::io::load(&scenario), settings) {
        (Ok(loaded), Ok(())) => loaded,
        (Ok(_), Err(settings)) => return Err(settings.into()),
        (Err(data), Ok(())) => return Err(data.into()),
        (Err(data), Err(settings)) => {
            // Both may fault the same setting (an actuator's amplitude of 2 was said twice,
            // `mass = -1` once as a node's mass and once as the setting, an obstacle of an
            // unknown kind once as a node inside it): its setting's error alone.
            if !same_setting(&data, &settings) {
                eprintln!("error: {data}");
            }
            return Err(settings.into());
        }
    };
    let network = &loaded.network;
    springnet::runner::check_settings(&scenario, network)?;
    for warning in &loaded.warnings {
        eprintln!("warning: {warning}");
    }
    println!(
        "{}: valid ({}D, {}, {}, {}, {}), read in {:.3} s",
        args.scenario.display(),
        network.dim(),
        count(network.node_count(), "node"),
        count(network.springs().len(), "spring"),
        count(network.free_dofs().len(), "free DOF"),
        count(loaded.warnings.len(), "warning"),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
