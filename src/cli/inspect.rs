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
            // An actuator's setting is checked by both (an amplitude of 2 was said twice).
            if data.to_string() != settings.to_string() {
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
