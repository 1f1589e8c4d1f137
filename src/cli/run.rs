//! `springnet run`.

use crate::cli::{say, tell};
use anyhow::Result;
use clap::Args;
use springnet::io::output::KeptFrames;
use springnet::io::run_dir::scenario_to_resume;
use springnet::io::scenario::{Overrides, Scenario};
use springnet::io::Warning;
use springnet::plot::{animate_results, plot_written_run, PlotSettings};
use springnet::runner::{run_scenario_with, RunControl, ScenarioRun};
use springnet::RunStatus;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    /// Scenario file (TOML); input paths in it are relative to its folder.
    scenario: Option<PathBuf>,
    /// Output folder [default: out]. A folder holding another scenario's results is
    /// refused (see --force). With --resume the run's own folder, OUT_DIR.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in OUT_DIR from its last complete frame (after a crash, a kill or
    /// Ctrl-C). Alone, it reads the run's settings from OUT_DIR/scenario.resolved.toml;
    /// a scenario or flags given must be the ones that made it.
    #[arg(long, value_name = "OUT_DIR", conflicts_with = "force")]
    resume: Option<PathBuf>,
    /// Overwrite an output folder that holds other results.
    #[arg(long)]
    force: bool,
    /// No progress bar (it shows only on a terminal, for runs longer than a second).
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    overrides: Overrides,
}

pub fn execute(args: &RunArgs) -> Result<ExitCode> {
    let scenario = match (&args.resume, &args.scenario) {
        (Some(out_dir), None) => scenario_to_resume(out_dir, &args.overrides)?,
        _ => Scenario::resolve(args.scenario.as_deref(), &args.overrides)?,
    };
    let default_out = PathBuf::from("out");
    let out = match (&args.resume, &args.out) {
        (Some(resumed), Some(out)) if !same_folder(resumed, out) => {
            // Hostile trial 27: `--resume A --out B` wrote into A and said nothing of B.
            return Err(springnet::io::InputError::Invalid {
                location: springnet::io::Location::Setting {
                    scenario: None,
                    key: "--out".into(),
                    line: None,
                },
                message: format!(
                    "`--out {}`, but --resume continues the run in `{}`, and a run \
                     continues in its own folder: give `--resume {1}` alone",
                    out.display(),
                    resumed.display()
                ),
            }
            .into());
        }
        (Some(resumed), _) => resumed,
        (None, out) => out.as_ref().unwrap_or(&default_out),
    };
    let _lock = springnet::io::lock::OutputLock::acquire(out)?;
    let print_warning = |w: &Warning| tell!("warning: {w}");
    use std::io::IsTerminal;
    let bar = springnet::progress::Bar::stderr();
    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let control = RunControl {
        resume: args.resume.is_some(),
        force: args.force,
        interrupt: Some(springnet::interrupt::flag()),
        on_warning: Some(&print_warning),
        progress: show_progress.then_some(&bar as &dyn springnet::simulate::Progress),
    };
    let settings = PlotSettings::for_scenario(&scenario);
    if settings.plots {
        springnet::plot::prepare_drawing();
    }
    let result = run_scenario_with(&scenario, out, &control);
    bar.finish();
    let mut result = match result {
        Ok(result) => result,
        // A full disk (or a folder that stopped taking writes) mid-run: what was written
        // up to it is resumable (hostile trial 10, D3: the error said nothing of it).
        Err(error @ springnet::runner::RunnerError::Output { .. })
            if out.join(springnet::io::output::SUMMARY_FILE).exists() =>
        {
            tell!("error: {error}");
            tell!(
                "  the frames written before it are kept in {0}: once it can be written \
                 again (space freed), continue with: springnet run --resume {0}",
                out.display()
            );
            return Ok(ExitCode::from(2));
        }
        Err(error) => return Err(error.into()),
    };
    say!("{result}");
    let frames = result.frames.take();
    // Drawing a stopped run would keep the process long after the signal; a static solve
    // that failed has no equilibrium to draw (its "error: plots" line came before the
    // solve's own error: hostile trial 7).
    let nothing_to_draw =
        result.error.is_some() && result.summary.method == springnet::Method::Static;
    // A stop after the last step (in the wait for the reference equilibrium, or in the
    // end's equilibrium of a driven run) leaves complete results, not drawn.
    let stopped_before_drawing = springnet::interrupt::requested();
    let drawn = match stopped_before_drawing || nothing_to_draw {
        true => true,
        false => draw_after_run(out, &result, frames, &settings),
    };
    let s = &result.summary;
    if let Some(error) = &result.error {
        tell!("error: {error}");
        tell!(
            "  everything up to t = {} s is in {} (summary.json has \"status\": \"{}\")",
            // To 12 digits: 5.6, not 5.6000000000000005 (newcomer trial 27).
            springnet::plot::format_time(s.final_state.t),
            out.display(),
            s.status
        );
        if s.status == RunStatus::Interrupted {
            match s.method {
                springnet::Method::Static => {
                    tell!("  a static solve starts again from the beginning: run it again")
                }
                _ => tell!("  continue with: springnet run --resume {}", out.display()),
            }
            return Ok(ExitCode::from(springnet::interrupt::EXIT_CODE));
        }
        return Ok(ExitCode::FAILURE);
    }
    if stopped_before_drawing {
        let energy_cut = s
            .energy
            .as_ref()
            .and_then(|e| e.equilibrium_error.as_deref())
            .is_some_and(|why| why.contains("interrupted"));
        let what = match energy_cut {
            true => "the energy figures and any plots",
            false => "any plots",
        };
        tell!(
            "error: interrupted after the last step, before {what} were made: the results in \
             {} are complete; `springnet run --resume {0}` makes them",
            out.display()
        );
        return Ok(ExitCode::from(springnet::interrupt::EXIT_CODE));
    }
    if springnet::interrupt::requested() {
        tell!(
            "error: interrupted while drawing: the results in {} are complete; draw them with \
             `springnet plot {0}` (and `springnet animate {0}`)",
            out.display()
        );
        return Ok(ExitCode::from(springnet::interrupt::EXIT_CODE));
    }
    Ok(if drawn {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The plots and animation `settings` ask for, of the run in `out` (whose frames it kept
/// in memory, if `frames`); false if one failed.
fn draw_after_run(
    out: &Path,
    run: &ScenarioRun,
    frames: Option<KeptFrames>,
    settings: &PlotSettings,
) -> bool {
    let (mut ok, network) = (true, &run.network);
    if settings.plots {
        match plot_written_run(out, network, settings, &run.summary, frames) {
            Ok(report) => say!("{report}"),
            Err(e) => {
                tell!("error: plots: {e}");
                ok = false;
            }
        }
    }
    if settings.animate {
        match animate_results(out, network, &settings.animation) {
            Ok(report) => say!("{report}"),
            Err(e) => {
                tell!("error: animation: {e}");
                ok = false;
            }
        }
    }
    ok
}

/// Whether `a` and `b` name one folder: the same words, or the same folder once links
/// and `..` are resolved.
fn same_folder(a: &Path, b: &Path) -> bool {
    a == b
        || matches!(
            (std::fs::canonicalize(a), std::fs::canonicalize(b)),
            (Ok(a), Ok(b)) if a == b
        )
}
