//! `springnet plot` and `springnet animate`: drawings of a finished (or stopped) run.

use anyhow::Result;
use clap::Args;
use springnet::io::run_dir::scenario_of_run;
use springnet::plot::{animate_results, plot_results, PlotSettings};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// Output folder of a run.
    out_dir: PathBuf,
    /// The scenario that made the run [default: OUT_DIR/scenario.resolved.toml, else the
    /// one summary.json names].
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Snapshot times in s, comma-separated [default: the scenario's, else 5 spread over
    /// the run].
    #[arg(long, value_delimiter = ',')]
    snapshots: Option<Vec<f64>>,
    /// Nodes whose y(t) to draw, comma-separated [default: every free node, or their
    /// envelope above 12].
    #[arg(long = "plot-nodes", value_delimiter = ',')]
    plot_nodes: Option<Vec<usize>>,
    /// Also write each plot as SVG beside its PNG [default: the scenario's [output] svg].
    #[arg(long)]
    svg: bool,
}

#[derive(Args, Debug)]
pub struct AnimateArgs {
    /// Output folder of a run.
    out_dir: PathBuf,
    /// The scenario that made the run [default: OUT_DIR/scenario.resolved.toml, else the
    /// one summary.json names].
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Frames per second [default: the scenario's animation_fps, else 20].
    #[arg(long)]
    fps: Option<f64>,
    /// Length of the animation in s [default: the scenario's animation_seconds, else 10].
    #[arg(long)]
    seconds: Option<f64>,
}

pub fn plot(args: &PlotArgs) -> Result<ExitCode> {
    refuse_missing(&args.out_dir)?;
    let _lock = springnet::io::lock::OutputLock::acquire(&args.out_dir)?;
    // While the network is read back.
    springnet::plot::prepare_drawing();
    let (mut scenario, network) = scenario_of_run(&args.out_dir, args.scenario.as_deref())?;
    let output = &mut scenario.output;
    if args.snapshots.is_some() {
        output.snapshots.clone_from(&args.snapshots);
    }
    if args.plot_nodes.is_some() {
        output.plot_nodes.clone_from(&args.plot_nodes);
    }
    output.svg |= args.svg;
    output.validate_drawing(None).map_err(without_origin)?;
    let report = plot_results(&args.out_dir, &network, &PlotSettings::from(&*output))?;
    print!("{report}");
    Ok(ExitCode::SUCCESS)
}

pub fn animate(args: &AnimateArgs) -> Result<ExitCode> {
    refuse_missing(&args.out_dir)?;
    let _lock = springnet::io::lock::OutputLock::acquire(&args.out_dir)?;
    let (mut scenario, network) = scenario_of_run(&args.out_dir, args.scenario.as_deref())?;
    let output = &mut scenario.output;
    if let Some(fps) = args.fps {
        output.animation_fps = fps;
    }
    if let Some(seconds) = args.seconds {
        output.animation_seconds = seconds;
    }
    output.validate_drawing(None).map_err(without_origin)?;
    let settings = PlotSettings::from(&*output);
    let report = animate_results(&args.out_dir, &network, &settings.animation)?;
    print!("{report}");
    Ok(ExitCode::SUCCESS)
}

/// `key: message`, as these flags have always been reported.
/// A run's folder that does not exist is said to be missing (the output lock would make
/// it for the moment of its check, and the folder was then said to "hold no springnet
/// run": newcomer trial 5).
fn refuse_missing(out_dir: &std::path::Path) -> Result<()> {
    if std::fs::symlink_metadata(out_dir).is_err() {
        anyhow::bail!(
            "`{}` does not exist: give the output folder of a run (the `--out` of `springnet \
             run`)",
            out_dir.display()
        );
    }
    Ok(())
}

fn without_origin(error: springnet::io::InputError) -> anyhow::Error {
    match error {
        springnet::io::InputError::Invalid {
            location: springnet::io::Location::Setting { key, .. },
            message,
        } => anyhow::anyhow!("{key}: {message}"),
        other => other.into(),
    }
}
