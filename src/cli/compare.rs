//! `springnet compare`.

use crate::cli::{say, sayln};
use anyhow::Result;
use clap::Args;
use springnet::compare::{compare, entries};
use springnet::io::scenario::{Overrides, Scenario};
use springnet::runner::RunControl;
use springnet::Method;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct CompareArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Methods, comma-separated; a method may appear more than once with different --dt.
    #[arg(long, value_delimiter = ',', required = true, value_parser = Method::value_parser())]
    methods: Vec<Method>,
    /// Time steps in s: one for every method, or one per method in the same order
    /// [default: the scenario's].
    #[arg(long, value_delimiter = ',')]
    dt: Option<Vec<f64>>,
    /// End time in s [default: the scenario's].
    #[arg(long = "t-end")]
    t_end: Option<f64>,
    /// Output folder: one subfolder per run, compare.csv, compare.json, plots/.
    #[arg(long, default_value = "out/compare")]
    out: PathBuf,
    /// Overwrite runs in OUT that hold other results.
    #[arg(long)]
    force: bool,
}

pub fn execute(args: &CompareArgs) -> Result<ExitCode> {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if args.t_end.is_some() {
        scenario.apply(&Overrides {
            t_end: args.t_end,
            ..Overrides::default()
        });
        scenario.validate()?;
    }
    let entries = entries(&args.methods, args.dt.as_deref(), scenario.dt())?;
    let control = RunControl {
        force: args.force,
        interrupt: Some(springnet::interrupt::flag()),
        ..RunControl::default()
    };
    sayln!(
        "springnet compare: {} with {} into {}",
        scenario.name,
        springnet::plural::count(entries.len(), "run"),
        args.out.display()
    );
    let comparison = compare(&scenario, &entries, &args.out, &control, |row| {
        sayln!(
            "  {} dt = {} s: {}, {:.3} s, {}",
            row.method,
            row.dt,
            springnet::plural::count(row.steps, "step"),
            row.wall_seconds,
            row.status
        );
        if let Some(error) = &row.error {
            sayln!("    {error}");
        }
    })?;
    say!("\n{comparison}");
    Ok(ExitCode::SUCCESS)
}
