//! The `springnet` command line: argument parsing and calls into the library.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use springnet::integrate::NewmarkParameters;
use springnet::io::scenario::{MassSpec, Scenario, DEFAULT_MASS};
use springnet::plot::{animate_results, plot_results, AnimationReport, PlotReport, PlotSettings};
use springnet::runner::{run_scenario_with, RunControl};
use springnet::solve::NewtonSettings;
use springnet::Method;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Simulate mass-spring networks: implicit Euler, Newmark-β, explicit methods and static
/// equilibrium on one sparse Newton core.
///
/// Nodes come from a text file (`x y` or `x y z` per line), springs from another
/// (`i j k`: 0-based node indices, stiffness in N). The rest length of each spring is
/// its initial length; its energy is ½ k l ε² with ε = L/l − 1. SI units throughout.
#[derive(Parser, Debug)]
#[command(name = "springnet", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Integrate a network in time and write trajectory.csv, velocity.csv, energy.csv and
    /// summary.json (or, with --method static, find its equilibrium: summary.json).
    ///
    /// Give a scenario file, or describe the run with flags alone
    /// (--nodes, --springs, --dt and --t-end are then required). Flags override the file.
    ///
    /// Examples:
    ///   springnet run examples/homework-b/scenario.toml
    ///   springnet run examples/homework-b/scenario.toml --dt 0.01 --out out/fine
    ///   springnet run examples/homework-b/scenario.toml --method newmark --out out/newmark
    ///   springnet run examples/homework-b/scenario.toml --method static --out out/static
    ///   springnet run --nodes nodes.txt --springs springs.txt --fixed 0,2 --dt 0.1 --t-end 100
    #[command(verbatim_doc_comment)]
    Run(Box<RunArgs>),
    /// Read and check a scenario and its input files without running it: counts, and
    /// every warning (nodes with no spring, allowed duplicate springs).
    ///
    /// Exit code 0 when the input is valid, 2 when it is not.
    Check(CheckArgs),
    /// The Δt advisor: counts, natural frequencies at t = 0, the explicit stability limit,
    /// a suggested Δt, and warnings (zero-stiffness directions, loose or disconnected parts).
    Info(InfoArgs),
    /// Write a generated network (nodes.txt, springs.txt, scenario.toml) into a folder.
    ///
    /// Examples:
    ///   springnet generate sheet --nx 100 --ny 100 --shear --out sheet
    ///   springnet generate cloth --nx 50 --ny 50 --out cloth
    ///   springnet generate lattice --nx 10 --ny 10 --nz 10 --out lattice
    #[command(verbatim_doc_comment)]
    Generate(GenerateArgs),
    /// Draw the plots of a finished (or stopped) run into OUT_DIR/plots/: shape_t<T>,
    /// y_free_nodes and energy, each as PNG and SVG.
    ///
    /// The network and the [output] plot settings come from the scenario that made the run
    /// (its path is in summary.json), or from --scenario.
    ///
    /// Example:
    ///   springnet plot out --snapshots 0,0.1,1,10,100
    #[command(verbatim_doc_comment)]
    Plot(PlotArgs),
    /// Write OUT_DIR/animation.gif: the network moving, the whole run spread over
    /// --seconds at --fps, with the time stamped on every frame.
    ///
    /// Example:
    ///   springnet animate out --fps 20 --seconds 10
    #[command(verbatim_doc_comment)]
    Animate(AnimateArgs),
    /// Run one scenario with several methods and compare them: a table (method, Δt, steps,
    /// Newton iterations, wall time, energy drift and loss, max deviation from the finest
    /// run), compare.csv, compare.json, and overlay plots of y(t) and total energy.
    ///
    /// The finest run (smallest Δt; on a tie the second-order method) is the reference.
    ///
    /// Example (homework network (b), questions 3 to 5):
    ///   springnet compare examples/homework-b/scenario.toml \
    ///     --methods implicit-euler,newmark,symplectic-euler,verlet,newmark \
    ///     --dt 0.1,0.1,0.1,0.1,0.001 --out out/compare
    #[command(verbatim_doc_comment)]
    Compare(CompareArgs),
}

#[derive(Args, Debug)]
struct PlotArgs {
    /// Output folder of a run.
    out_dir: PathBuf,
    /// The scenario that made the run [default: the one summary.json names].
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
}

#[derive(Args, Debug)]
struct AnimateArgs {
    /// Output folder of a run.
    out_dir: PathBuf,
    /// The scenario that made the run [default: the one summary.json names].
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Frames per second [default: the scenario's animation_fps, else 20].
    #[arg(long)]
    fps: Option<f64>,
    /// Length of the animation in s [default: the scenario's animation_seconds, else 10].
    #[arg(long)]
    seconds: Option<f64>,
}

#[derive(Args, Debug)]
struct CompareArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Methods, comma-separated; a method may appear more than once with different --dt.
    #[arg(long, value_delimiter = ',', required = true, value_parser = method_parser())]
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

#[derive(Args, Debug)]
struct GenerateArgs {
    #[command(subcommand)]
    shape: Shape,
    /// Output folder.
    #[arg(long, global = true, default_value = "generated")]
    out: PathBuf,
    /// Node spacing in m.
    #[arg(long, global = true, default_value_t = 0.1)]
    spacing: f64,
    /// Stiffness of every spring in N.
    #[arg(long, global = true, default_value_t = 1000.0)]
    stiffness: f64,
    /// Total mass in kg, shared equally [default: 1 kg per node].
    #[arg(long, global = true)]
    mass: Option<f64>,
    /// Time step of the scenario written, in s.
    #[arg(long, global = true, default_value_t = 0.01)]
    dt: f64,
    /// End time of the scenario written, in s.
    #[arg(long = "t-end", global = true, default_value_t = 1.0)]
    t_end: f64,
}

#[derive(Subcommand, Debug)]
enum Shape {
    /// A 2D sheet: structural springs, optional shear and bending springs.
    Sheet {
        /// Nodes along x (≥ 2).
        #[arg(long)]
        nx: usize,
        /// Nodes along y (≥ 2).
        #[arg(long)]
        ny: usize,
        /// Both diagonals of every cell.
        #[arg(long)]
        shear: bool,
        /// Skip-one (bending) springs along x and y.
        #[arg(long)]
        bend: bool,
        /// Fixed side: top, left, corners or none.
        #[arg(long, default_value = "top")]
        fix: springnet::generate::Fix,
    },
    /// A 3D cloth in the horizontal plane, pinned at two corners, falling under gravity.
    Cloth {
        /// Nodes along x (≥ 2).
        #[arg(long)]
        nx: usize,
        /// Nodes along y (≥ 2).
        #[arg(long)]
        ny: usize,
    },
    /// A 3D cubic lattice with face diagonals, its bottom layer fixed.
    Lattice {
        /// Nodes along x (≥ 2).
        #[arg(long)]
        nx: usize,
        /// Nodes along y (≥ 2).
        #[arg(long)]
        ny: usize,
        /// Nodes along z (≥ 2).
        #[arg(long)]
        nz: usize,
    },
}

#[derive(Args, Debug)]
struct InfoArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Print the same as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(Args, Debug)]
struct CheckArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
struct RunArgs {
    /// Scenario file (TOML); input paths in it are relative to its folder.
    scenario: Option<PathBuf>,
    /// Output folder. A folder holding another scenario's results is refused (see --force).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Continue the run in OUT_DIR from its last complete frame (after a crash, a kill or
    /// Ctrl-C); the scenario and input files must be the ones that made it.
    #[arg(long, value_name = "OUT_DIR", conflicts_with = "force")]
    resume: Option<PathBuf>,
    /// Overwrite an output folder that holds other results.
    #[arg(long)]
    force: bool,
    /// Time step Δt in s.
    #[arg(long)]
    dt: Option<f64>,
    /// End time in s (the run starts at t = 0).
    #[arg(long = "t-end")]
    t_end: Option<f64>,
    /// Integration method [default: implicit-euler].
    #[arg(long, value_parser = method_parser())]
    method: Option<Method>,
    /// Nodes file: `x y` (2D) or `x y z` (3D) per line, in m.
    #[arg(long)]
    nodes: Option<PathBuf>,
    /// Springs file: `i j k` per line (0-based node indices, stiffness k in N).
    #[arg(long)]
    springs: Option<PathBuf>,
    /// Fixed nodes, comma-separated 0-based indices, e.g. 0,2.
    #[arg(long, value_delimiter = ',')]
    fixed: Option<Vec<usize>>,
    /// Mass of every node in kg [default: 1].
    #[arg(long, conflicts_with = "masses")]
    mass: Option<f64>,
    /// Masses file: one mass in kg per line, in node order.
    #[arg(long)]
    masses: Option<PathBuf>,
    /// Gravity in m/s², comma-separated [default: 0,-9.81 in 2D; 0,0,-9.81 in 3D].
    #[arg(long, value_delimiter = ',')]
    gravity: Option<Vec<f64>>,
    /// Newton tolerance on the 2-norm of the free residual force, in N [default: 1e-6].
    #[arg(long)]
    tolerance: Option<f64>,
    /// Most Newton iterations per step [default: 50].
    #[arg(long = "max-iterations")]
    max_iterations: Option<usize>,
    /// Reuse the Newton matrix's factorisation while Newton contracts fast (chord Newton):
    /// auto (from 200 free DOFs), always or never [default: auto].
    #[arg(long = "reuse-factorization")]
    reuse_factorization: Option<springnet::solve::Reuse>,
    /// Linear solver of each Newton iteration: cholesky or cg (Jacobi-preconditioned
    /// conjugate gradients, for small dt) [default: cholesky].
    #[arg(long = "linear-solver")]
    linear_solver: Option<springnet::solve::LinearSolver>,
    /// Halve a failing implicit step up to this many times before stopping [default: 8].
    #[arg(long = "max-halvings")]
    max_halvings: Option<usize>,
    /// Newmark's β (> 0) [default: 0.25].
    #[arg(long)]
    beta: Option<f64>,
    /// Newmark's γ (≥ 0) [default: 0.5].
    #[arg(long)]
    gamma: Option<f64>,
    /// Linear viscous damping c in 1/s: the force −c m v on every free node [default: 0].
    #[arg(long)]
    damping: Option<f64>,
    /// Keep every n-th step in the output (the first and last are always kept) [default: 1].
    #[arg(long)]
    every: Option<usize>,
    /// Frame files: csv or npy (NumPy arrays) [default: csv].
    #[arg(long)]
    format: Option<springnet::io::output::OutputFormat>,
    /// Write only these nodes to the frame files, comma-separated 0-based indices.
    #[arg(long = "output-nodes", value_delimiter = ',')]
    output_nodes: Option<Vec<usize>>,
    /// Also write a ParaView .vtp file per kept frame (vtk/) and run.pvd.
    #[arg(long)]
    vtk: bool,
    /// No progress bar (it shows only on a terminal, for runs longer than a second).
    #[arg(long, short)]
    quiet: bool,
    /// Skip energy.csv and the energy figures (saves one static solve).
    #[arg(long = "no-energy")]
    no_energy: bool,
    /// Draw no plots after the run ([output] plots = false).
    #[arg(long = "no-plots")]
    no_plots: bool,
    /// Also write animation.gif after the run ([output] animation = true).
    #[arg(long)]
    animate: bool,
}

fn method_parser() -> impl clap::builder::TypedValueParser<Value = Method> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Method::ALL.map(Method::name))
        .map(|name| name.parse::<Method>().expect("a listed method name parses"))
}

impl RunArgs {
    /// The scenario file (if any) with every given flag applied on top.
    fn scenario(&self) -> Result<Scenario> {
        let mut scenario = match &self.scenario {
            Some(path) => Scenario::from_toml(
                &std::fs::read_to_string(path)
                    .with_context(|| format!("cannot read scenario file `{}`", path.display()))?,
                path,
            )?,
            None => {
                let missing: Vec<&str> = [
                    ("--nodes", self.nodes.is_none()),
                    ("--springs", self.springs.is_none()),
                    ("--dt", self.dt.is_none()),
                    ("--t-end", self.t_end.is_none()),
                ]
                .into_iter()
                .filter_map(|(flag, absent)| absent.then_some(flag))
                .collect();
                if !missing.is_empty() {
                    bail!(
                        "without a scenario file, give {} (see `springnet run --help`)",
                        missing.join(", ")
                    );
                }
                Scenario {
                    origin: None,
                    name: "command-line".into(),
                    nodes: PathBuf::new(),
                    springs: PathBuf::new(),
                    fixed: Vec::new(),
                    masses: MassSpec::Uniform(DEFAULT_MASS),
                    gravity: None,
                    dt: 0.0,
                    t_end: 0.0,
                    method: Method::default(),
                    newton: NewtonSettings::default(),
                    newmark: NewmarkParameters::default(),
                    damping: 0.0,
                    max_halvings: springnet::simulate::DEFAULT_MAX_HALVINGS,
                    allow_duplicate_springs: false,
                    output_every: 1,
                    energy: true,
                    format: Default::default(),
                    output_nodes: None,
                    vtk: false,
                    plots: Default::default(),
                }
            }
        };
        macro_rules! set {
            ($flag:expr => $field:expr) => {
                if let Some(value) = $flag.clone() {
                    $field = value;
                }
            };
        }
        set!(self.nodes => scenario.nodes);
        set!(self.springs => scenario.springs);
        set!(self.fixed => scenario.fixed);
        set!(self.dt => scenario.dt);
        set!(self.t_end => scenario.t_end);
        set!(self.method => scenario.method);
        set!(self.tolerance => scenario.newton.tolerance);
        set!(self.max_iterations => scenario.newton.max_iterations);
        set!(self.every => scenario.output_every);
        set!(self.beta => scenario.newmark.beta);
        set!(self.gamma => scenario.newmark.gamma);
        set!(self.damping => scenario.damping);
        set!(self.max_halvings => scenario.max_halvings);
        set!(self.reuse_factorization => scenario.newton.reuse_factorization);
        set!(self.format => scenario.format);
        set!(self.linear_solver => scenario.newton.linear_solver);
        if let Some(nodes) = &self.output_nodes {
            scenario.output_nodes = Some(nodes.clone());
        }
        if self.vtk {
            scenario.vtk = true;
        }
        if self.no_energy {
            scenario.energy = false;
        }
        if self.no_plots {
            scenario.plots.plots = false;
        }
        if self.animate {
            scenario.plots.animate = true;
        }
        if let Some(mass) = self.mass {
            scenario.masses = MassSpec::Uniform(mass);
        }
        if let Some(path) = &self.masses {
            scenario.masses = MassSpec::File(path.clone());
        }
        if let Some(g) = &self.gravity {
            scenario.gravity = Some(g.clone());
        }
        Ok(scenario)
    }
}

/// Exit code of a run stopped by SIGINT or SIGTERM (128 + SIGINT).
const INTERRUPTED: u8 = 130;

/// A flag that SIGINT and SIGTERM set; a second signal ends the process at once.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag already set by an earlier signal.
        signal_hook::flag::register_conditional_shutdown(
            signal,
            i32::from(INTERRUPTED),
            Arc::clone(&flag),
        )?;
        signal_hook::flag::register(signal, Arc::clone(&flag))?;
    }
    Ok(flag)
}

fn run(args: &RunArgs) -> Result<ExitCode> {
    let scenario = args.scenario()?;
    let out = args.resume.as_ref().unwrap_or(&args.out);
    let interrupt = interrupt_flag()?;
    let print_warning = |w: &springnet::io::InputWarning| eprintln!("warning: {w}");
    use std::io::IsTerminal;
    let bar = springnet::progress::Bar::stderr();
    let show_progress = !args.quiet && std::io::stderr().is_terminal();
    let control = RunControl {
        resume: args.resume.is_some(),
        force: args.force,
        interrupt: Some(&interrupt),
        on_warning: Some(&print_warning),
        progress: show_progress.then_some(&bar as &dyn springnet::simulate::Progress),
    };
    let result = run_scenario_with(&scenario, out, &control);
    bar.finish();
    let result = result?;
    let s = &result.summary;
    println!(
        "springnet: {} ({}D, {} nodes, {} springs, {} free DOFs), {}",
        s.name, s.dim, s.nodes, s.springs, s.free_dofs, s.method
    );
    match &s.equilibrium {
        Some(eq) => println!(
            "  static equilibrium: residual {:.3e} N after {} Newton iterations, potential \
             energy {:.6} J, {:.3} s",
            eq.residual_norm, eq.iterations, eq.potential_energy, s.wall_seconds
        ),
        None if scenario.method == Method::Static => {}
        None => println!(
            "  {} of {} steps of dt = {} s to t = {} s, {} Newton iterations (max {} per \
             step), {:.3} s",
            s.steps,
            s.steps_planned,
            s.dt,
            s.final_state.t,
            s.newton_iterations.total,
            s.newton_iterations.max,
            s.wall_seconds
        ),
    }
    if let Some(h) = s.halving.as_ref().filter(|h| h.steps_halved > 0) {
        println!(
            "  {} steps converged only as halved sub-steps (shortest {} s)",
            h.steps_halved,
            h.smallest_dt.unwrap_or(f64::NAN)
        );
    }
    if let Some(r) = &s.resumed_from {
        println!(
            "  resumed from step {} (t = {} s; {} frames were on disk, {} bytes of torn lines \
             cut)",
            r.step, r.t, r.frames_kept, r.bytes_cut
        );
    }
    if let Some(limit) = &s.stability_limit {
        println!(
            "  explicit stability limit at t = 0: Δt_crit = 2/ω_max = {:.6} s (ω_max = {:.6} \
             rad/s)",
            limit.dt_crit, limit.omega_max
        );
    }
    if let (Some(lost), Some(drift)) = (s.energy_lost_fraction, s.energy_drift) {
        println!(
            "  energy: lost {:.2} % of the {:.6} J available above equilibrium; drift {:+.3e}",
            100.0 * lost,
            s.energy
                .as_ref()
                .and_then(|e| e.available)
                .unwrap_or(f64::NAN),
            drift
        );
    }
    if let Some(reason) = s.energy.as_ref().and_then(|e| e.equilibrium_error.as_ref()) {
        println!("  energy: no figures, no reference equilibrium: {reason}");
    }
    let files: Vec<String> = result
        .files
        .iter()
        .map(|f| f.display().to_string())
        .collect();
    if scenario.method == Method::Static {
        println!("  wrote {}", files.join(", "));
    } else {
        println!("  wrote {} ({} frames)", files.join(", "), s.frames);
    }
    let mut settings = scenario.plots.clone();
    if scenario.method == Method::Static {
        settings.animate = false; // nothing moves
    }
    let drawn = draw_after_run(out, &result.network, &settings);
    if let Some(error) = &result.error {
        eprintln!("error: {error}");
        eprintln!(
            "  everything up to t = {} s is in {} (summary.json has \"status\": \"{}\")",
            s.final_state.t,
            out.display(),
            s.status
        );
        if s.status == "interrupted" {
            eprintln!(
                "  continue with: springnet run … --resume {}",
                out.display()
            );
            return Ok(ExitCode::from(INTERRUPTED));
        }
        return Ok(ExitCode::FAILURE);
    }
    Ok(if drawn {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// The plots and animation `settings` ask for, of the run in `out`; false if one failed.
fn draw_after_run(
    out: &std::path::Path,
    network: &springnet::network::Network,
    settings: &PlotSettings,
) -> bool {
    let mut ok = true;
    if settings.plots {
        let start = std::time::Instant::now();
        match plot_results(out, network, settings) {
            Ok(report) => print_plot_report(&report, out, start),
            Err(e) => {
                eprintln!("error: plots: {e}");
                ok = false;
            }
        }
    }
    if settings.animate {
        let start = std::time::Instant::now();
        match animate_results(out, network, &settings.animation) {
            Ok(report) => print_animation_report(&report, start),
            Err(e) => {
                eprintln!("error: animation: {e}");
                ok = false;
            }
        }
    }
    ok
}

fn print_plot_report(report: &PlotReport, out: &std::path::Path, start: std::time::Instant) {
    println!(
        "  plots: {} files in {} ({:.2} s)",
        report.files.len(),
        out.join(springnet::plot::PLOTS_DIR).display(),
        start.elapsed().as_secs_f64()
    );
    for note in &report.notes {
        println!("    note: {note}");
    }
}

fn print_animation_report(report: &AnimationReport, start: std::time::Instant) {
    println!(
        "  animation: {} ({} frames, {}×{} px, {:.2} frames/s, {:.2} s long; drawn in {:.2} s)",
        report.file.display(),
        report.frames,
        report.size.0,
        report.size.1,
        report.fps,
        report.seconds,
        start.elapsed().as_secs_f64()
    );
    for note in &report.notes {
        println!("    note: {note}");
    }
}

/// The scenario and network of the run in `out_dir`: `--scenario`, else the one its
/// summary names.
fn scenario_of_run(
    out_dir: &std::path::Path,
    given: Option<&std::path::Path>,
) -> Result<(Scenario, springnet::network::Network)> {
    let path = match given {
        Some(path) => path.to_path_buf(),
        None => {
            let record = springnet::io::results::RunRecord::read(out_dir)?;
            record.scenario.with_context(|| {
                format!(
                    "{}/summary.json names no scenario file (the run was described by flags):                      give it with --scenario",
                    out_dir.display()
                )
            })?
        }
    };
    let scenario = Scenario::from_file(&path).with_context(|| {
        format!(
            "the scenario of {} ({}); give another with --scenario",
            out_dir.display(),
            path.display()
        )
    })?;
    let record = springnet::io::results::RunRecord::read(out_dir)?;
    let now = springnet::runner::network_fingerprint(&scenario)?;
    if let Some(then) = record.network_hash.filter(|then| *then != now) {
        bail!(
            "the network of {} (nodes, springs, fixed nodes; fingerprint {now}) is not the one \
             that made the results in {} (fingerprint {then}): the plots would draw another \
             network. Give the scenario that made them with --scenario",
            path.display(),
            out_dir.display()
        );
    }
    let network = springnet::io::load(&scenario)?.network;
    Ok((scenario, network))
}

fn plot(args: &PlotArgs) -> Result<ExitCode> {
    let (scenario, network) = scenario_of_run(&args.out_dir, args.scenario.as_deref())?;
    let mut settings = scenario.plots.clone();
    if let Some(times) = &args.snapshots {
        settings.snapshots = Some(times.clone());
    }
    if let Some(nodes) = &args.plot_nodes {
        settings.plot_nodes = Some(nodes.clone());
    }
    settings
        .validate()
        .map_err(|(key, message)| anyhow::anyhow!("{key}: {message}"))?;
    let start = std::time::Instant::now();
    let report = plot_results(&args.out_dir, &network, &settings)?;
    print_plot_report(&report, &args.out_dir, start);
    Ok(ExitCode::SUCCESS)
}

fn animate(args: &AnimateArgs) -> Result<ExitCode> {
    let (scenario, network) = scenario_of_run(&args.out_dir, args.scenario.as_deref())?;
    let mut settings = scenario.plots.clone();
    if let Some(fps) = args.fps {
        settings.animation.fps = fps;
    }
    if let Some(seconds) = args.seconds {
        settings.animation.seconds = seconds;
    }
    settings
        .validate()
        .map_err(|(key, message)| anyhow::anyhow!("{key}: {message}"))?;
    let start = std::time::Instant::now();
    let report = animate_results(&args.out_dir, &network, &settings.animation)?;
    print_animation_report(&report, start);
    Ok(ExitCode::SUCCESS)
}

fn compare(args: &CompareArgs) -> Result<ExitCode> {
    let mut scenario = Scenario::from_file(&args.scenario)?;
    if let Some(t_end) = args.t_end {
        scenario.t_end = t_end;
        scenario.validate()?;
    }
    let dts: Vec<f64> = match &args.dt {
        None => vec![scenario.dt; args.methods.len()],
        Some(list) if list.len() == 1 => vec![list[0]; args.methods.len()],
        Some(list) if list.len() == args.methods.len() => list.clone(),
        Some(list) => bail!(
            "--dt has {} values for {} methods: give one for all, or one per method",
            list.len(),
            args.methods.len()
        ),
    };
    let entries: Vec<springnet::compare::Entry> = args
        .methods
        .iter()
        .zip(&dts)
        .map(|(&method, &dt)| springnet::compare::Entry { method, dt })
        .collect();
    let interrupt = interrupt_flag()?;
    let control = RunControl {
        force: args.force,
        interrupt: Some(&interrupt),
        ..RunControl::default()
    };
    println!(
        "springnet compare: {} with {} runs into {}",
        scenario.name,
        entries.len(),
        args.out.display()
    );
    let comparison =
        springnet::compare::compare(&scenario, &entries, &args.out, &control, |row| {
            println!(
                "  {} dt = {} s: {} steps, {:.3} s, {}",
                row.method, row.dt, row.steps, row.wall_seconds, row.status
            );
            if let Some(error) = &row.error {
                println!("    {error}");
            }
        })?;
    println!();
    print!(
        "{}",
        springnet::compare::table(&comparison.rows, &comparison.reference)
    );
    println!(
        "\nmax dev: largest node distance from the reference run ({}) at the same times.",
        comparison.reference
    );
    println!("drift: (E_end + dissipated − E₀)/(E₀ − E_eq); lost: (E₀ − E_end)/(E₀ − E_eq).");
    let files: Vec<String> = comparison
        .files
        .iter()
        .map(|f| f.display().to_string())
        .collect();
    println!("wrote {}", files.join(", "));
    Ok(ExitCode::SUCCESS)
}

fn info(args: &InfoArgs) -> Result<ExitCode> {
    let scenario = Scenario::from_file(&args.scenario)?;
    let loaded = springnet::io::load(&scenario)?;
    let info = springnet::analysis::info(&loaded.network);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(ExitCode::SUCCESS);
    }
    let network = &loaded.network;
    let spring = |s: Option<(usize, f64)>| match s {
        Some((k, l)) => {
            let sp = &network.springs()[k];
            format!("{l:.6} m (spring {k}, nodes {}–{})", sp.i, sp.j)
        }
        None => "–".into(),
    };
    let seconds = |t: Option<f64>| t.map_or("–".into(), |t| format!("{t:.6} s"));
    println!(
        "{}: {}D, {} nodes ({} fixed), {} springs, {} free DOFs, total mass {} kg",
        scenario.name,
        info.dim,
        info.nodes,
        info.fixed_nodes,
        info.springs,
        info.free_dofs,
        info.total_mass
    );
    println!(
        "  springs: shortest {}, longest {}",
        spring(info.shortest_spring),
        spring(info.longest_spring)
    );
    println!(
        "  natural frequencies at t = 0 ({}): ω_min = {}, ω_max = {}",
        info.frequencies_by,
        info.omega_min
            .map_or("–".into(), |w| format!("{w:.6} rad/s")),
        info.omega_max
            .map_or("–".into(), |w| format!("{w:.6} rad/s"))
    );
    println!(
        "  periods: T_min = 2π/ω_max = {}, T_max = 2π/ω_min = {}",
        seconds(info.period_min),
        seconds(info.period_max)
    );
    println!(
        "  explicit stability limit Δt_crit = 2/ω_max = {} (symplectic-euler, verlet; \
         forward-euler is unstable at any Δt without damping)",
        seconds(info.dt_crit)
    );
    println!(
        "  stable for certain below Δt_safe = {} (Gershgorin bound on ω_max)",
        seconds(info.dt_safe)
    );
    println!(
        "  suggested Δt for accuracy: T_min/20 = {} (now {} s)",
        seconds(info.dt_suggested),
        scenario.dt
    );
    for warning in loaded
        .warnings
        .iter()
        .map(ToString::to_string)
        .chain(info.warnings.iter().cloned())
    {
        println!("  warning: {warning}");
    }
    Ok(ExitCode::SUCCESS)
}

fn check(args: &CheckArgs) -> Result<ExitCode> {
    let start = std::time::Instant::now();
    let scenario = Scenario::from_file(&args.scenario)?;
    let loaded = springnet::io::load(&scenario)?;
    let network = &loaded.network;
    for warning in &loaded.warnings {
        eprintln!("warning: {warning}");
    }
    println!(
        "{}: valid ({}D, {} nodes, {} springs, {} free DOFs, {} warnings), read in {:.3} s",
        args.scenario.display(),
        network.dim(),
        network.node_count(),
        network.springs().len(),
        network.free_dofs().len(),
        loaded.warnings.len(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

fn generate(args: &GenerateArgs) -> Result<ExitCode> {
    use springnet::generate::{cloth, lattice, Sheet};
    let start = std::time::Instant::now();
    let counts = match &args.shape {
        Shape::Sheet { nx, ny, .. } | Shape::Cloth { nx, ny } => vec![*nx, *ny],
        Shape::Lattice { nx, ny, nz } => vec![*nx, *ny, *nz],
    };
    if counts.iter().any(|&n| n < 2) {
        bail!("every node count (--nx, --ny, --nz) must be at least 2");
    }
    let nodes: usize = counts.iter().product();
    let total_mass = args.mass.unwrap_or(nodes as f64);
    for (flag, value) in [
        ("--spacing", args.spacing),
        ("--stiffness", args.stiffness),
        ("--mass", total_mass),
        ("--dt", args.dt),
    ] {
        if !(value.is_finite() && value > 0.0) {
            bail!("{flag} = {value}: it must be a finite number > 0");
        }
    }
    let (label, generated) = match &args.shape {
        Shape::Sheet {
            nx,
            ny,
            shear,
            bend,
            fix,
        } => (
            format!("sheet-{nx}x{ny}"),
            Sheet {
                nx: *nx,
                ny: *ny,
                spacing: args.spacing,
                stiffness: args.stiffness,
                total_mass,
                shear: *shear,
                bend: *bend,
                fix: *fix,
            }
            .generate(),
        ),
        Shape::Cloth { nx, ny } => (
            format!("cloth-{nx}x{ny}"),
            cloth(*nx, *ny, args.spacing, args.stiffness, total_mass),
        ),
        Shape::Lattice { nx, ny, nz } => (
            format!("lattice-{nx}x{ny}x{nz}"),
            lattice([*nx, *ny, *nz], args.spacing, args.stiffness, total_mass),
        ),
    };
    generated
        .write(&args.out, &label, args.dt, args.t_end)
        .with_context(|| format!("cannot write into `{}`", args.out.display()))?;
    println!(
        "springnet: wrote {label} ({}D, {nodes} nodes, {} springs, {} fixed) into {} in {:.2} s",
        generated.dim,
        generated.springs.len(),
        generated.fixed.len(),
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// The error and each cause whose text it does not already hold: library errors quote
/// their source (`cannot read … : No such file …`), and `{:#}` would say it twice.
fn describe(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`springnet … | head`), as Unix tools do, instead of
    // panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default action of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(args) => run(args),
        Command::Check(args) => check(args),
        Command::Info(args) => info(args),
        Command::Generate(args) => generate(args),
        Command::Plot(args) => plot(args),
        Command::Animate(args) => animate(args),
        Command::Compare(args) => compare(args),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!("error: {}", describe(&error));
            ExitCode::from(2)
        }
    }
}
