//! The `springnet` command line: argument parsing and calls into the library.

mod cli;

use clap::{Parser, Subcommand};
use cli::{compare, draw, generate, inspect, run};
use std::process::ExitCode;

/// Simulate mass-spring networks: implicit Euler, Newmark-β, explicit methods and static
/// equilibrium on one sparse Newton core.
///
/// Nodes come from a text file (`x y` or `x y z` per line), springs from another
/// (`i j k`: 0-based node indices, stiffness in N; or `i j k l` with the rest length l in
/// m). Without the 4th column the rest length of each spring is its initial length; its
/// energy is ½ k l ε² with ε = L/l − 1. SI units throughout.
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
    Run(Box<run::RunArgs>),
    /// Read and check a scenario and its input files without running it: counts, and
    /// every warning (allowed duplicate springs, nodes with no spring, directions with no
    /// stiffness, loose or disconnected parts: the same as `info` and `run`).
    ///
    /// Exit code 0 when the input is valid, 2 when it is not.
    #[command(verbatim_doc_comment)]
    Check(inspect::CheckArgs),
    /// The Δt advisor: counts, natural frequencies at t = 0, the explicit stability limit,
    /// a suggested Δt, and the warnings (the same as `check` and `run`).
    #[command(verbatim_doc_comment)]
    Info(inspect::InfoArgs),
    /// Write a generated network (nodes.txt, springs.txt, scenario.toml) into a folder.
    ///
    /// Examples:
    ///   springnet generate sheet --nx 100 --ny 100 --shear --out sheet
    ///   springnet generate cloth --nx 50 --ny 50 --out cloth
    ///   springnet generate lattice --nx 10 --ny 10 --nz 10 --out lattice
    #[command(verbatim_doc_comment)]
    Generate(generate::GenerateArgs),
    /// Draw the plots of a finished (or stopped) run into OUT_DIR/plots/: shape_t<T>,
    /// y_free_nodes and energy, each as PNG (and SVG with --svg).
    ///
    /// The network and the [output] plot settings come from the scenario that made the run
    /// (its path is in summary.json), or from --scenario.
    ///
    /// Example:
    ///   springnet plot out --snapshots 0,0.1,1,10,100
    #[command(verbatim_doc_comment)]
    Plot(draw::PlotArgs),
    /// Write OUT_DIR/animation.gif: the network moving, the whole run spread over
    /// --seconds at --fps, with the time stamped on every frame.
    ///
    /// Example:
    ///   springnet animate out --fps 20 --seconds 10
    #[command(verbatim_doc_comment)]
    Animate(draw::AnimateArgs),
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
    Compare(compare::CompareArgs),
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

/// Makes this (the main) thread one of the threads of rayon's global pool, when the pool
/// has two or more (`RAYON_NUM_THREADS`, else the available cores): a parallel pass
/// called from it then starts on it at once and its other half is stolen by the pool's
/// other thread, instead of being handed to the pool while this thread sleeps until a
/// worker wakes it. At 10⁵ springs a step takes 0.3 ms on one thread, and that hand-over
/// cost a quarter of the two-thread step (see docs/explicit-performance.md, round 7).
/// With one thread the pool is left as rayon builds it: a pool whose only thread is this
/// one would never run the jobs that another thread (`runner`'s side thread) gives it
/// while this thread waits outside rayon.
fn join_the_thread_pool() {
    let threads = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|n| n.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads >= 2 {
        // Fails only if the pool exists already (it does not, this early): then rayon
        // keeps its own, which gives the same results.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .use_current_thread()
            .build_global();
    }
}

/// Has the allocator keep the memory freed in this process for the allocations after
/// it, instead of handing each large block back to the system and taking fresh pages
/// for the next (each fresh page costs a fault and its zeroing). glibc maps every block
/// over 128 KiB apart by default (raising that threshold only as such blocks are freed)
/// and gives back the top of its heap past 128 KiB: a run of the 355² shear sheet (1
/// step, 1 thread) took 28,400 page faults, 8,000 of them for memory it had freed, about
/// 1 µs each. Blocks up to 32 MiB (glibc's largest threshold) now come from the heap, and
/// the heap is not trimmed: the peak memory is the same, and it is reused. (Only the
/// command line: the Python package leaves its host process's allocator alone.)
fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` sets two tuning parameters of glibc's allocator, before any
    // thread allocates; a refused value (returned 0) leaves the default, which is harmless.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
        // Under an address-space limit (`ulimit -v`, as batch systems set), one arena
        // for every thread: each further one reserves 64 MiB of address space, and a 200
        // × 200 sheet that needs 156 MB aborted below 450 MB of it (with one arena, it
        // runs in 200 MB, and the memory check of `springnet::limits` can tell).
        if springnet::limits::address_space_limit().is_some() {
            libc::mallopt(libc::M_ARENA_MAX, 1);
        }
    }
}

fn main() -> ExitCode {
    keep_freed_memory();
    // Die quietly on a closed pipe (`springnet … | head`), as Unix tools do, instead of
    // panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default action of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    #[cfg(unix)]
    if matches!(cli.command, Command::Run(_) | Command::Compare(_)) {
        // A run outlives its reader (`springnet run … | head -1`): its printing stops at a
        // closed pipe (`cli::say!`), its results and pictures are still made.
        // SAFETY: setting one signal's action before any thread starts.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_IGN);
        }
    }
    join_the_thread_pool();
    if matches!(cli.command, Command::Run(_) | Command::Compare(_)) {
        // Settled on a core of its own long before a run hands it work (the other
        // commands search no reference equilibrium beside their work).
        springnet::beside::start();
    }
    use springnet::interrupt::{install, Mode, EXIT_CODE};
    // `check` and `info` write nothing: a signal ends them at once. The others stop at
    // their next check and keep what they have.
    let mode = match &cli.command {
        Command::Check(_) | Command::Info(_) => Mode::Exit,
        _ => Mode::Stop,
    };
    if let Some(problem) = springnet::limits::memory_limit_problem() {
        eprintln!("error: {problem}");
        return ExitCode::from(2);
    }
    if let Err(error) = install(mode) {
        eprintln!("error: cannot handle SIGINT and SIGTERM: {error}");
        return ExitCode::from(2);
    }
    let result = match &cli.command {
        Command::Run(args) => run::execute(args),
        Command::Check(args) => inspect::check(args),
        Command::Info(args) => inspect::info(args),
        Command::Generate(args) => generate::execute(args),
        Command::Plot(args) => draw::plot(args),
        Command::Animate(args) => draw::animate(args),
        Command::Compare(args) => compare::execute(args),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            {
                // Never a panic on a closed standard error: the exit code still says it.
                use std::io::Write as _;
                let _ = writeln!(std::io::stderr(), "error: {}", describe(&error));
            }
            match springnet::interrupt::requested() {
                true => ExitCode::from(EXIT_CODE),
                false => ExitCode::from(2),
            }
        }
    }
}
