//! Stopping on SIGINT and SIGTERM, in every phase of a command, within a second.
//!
//! One process-wide flag, [`requested`], set by [`install`]'s signal handler (or by a
//! library caller through [`request`]). Every loop that can run long asks it once per
//! round, in one line: the readers once per line, the Newton solver once per iteration
//! (so the reference equilibrium, the time steps and the static solve all stop), CG once
//! per iteration, the time loop once per step, the plots once per picture and the
//! animation once per frame. Each returns what it has: the runner keeps every frame
//! written so far, records `"status": "interrupted"` and the CLI exits with
//! [`EXIT_CODE`] (130, 128 + SIGINT).
//!
//! A second signal ends the process at once with the same code. Commands that write
//! nothing (`check`, `info`) install [`Mode::Exit`]: the first signal ends them at once.

use std::sync::atomic::{AtomicBool, Ordering};

/// The exit code of a command stopped by SIGINT or SIGTERM (128 + SIGINT).
pub const EXIT_CODE: u8 = 130;

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The flag itself, for [`crate::simulate::RunOptions::interrupt`] and
/// [`crate::runner::RunControl::interrupt`].
pub fn flag() -> &'static AtomicBool {
    &REQUESTED
}

/// Whether a stop was asked for (a signal arrived, or [`request`] was called).
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Asks every long loop of this process to stop at its next check.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// A stop that was asked for; `?` turns it into the error of the loop that saw it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Interrupted;

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted (SIGINT or SIGTERM)")
    }
}

impl std::error::Error for Interrupted {}

/// `Err(Interrupted)` once a stop was asked for: the one-line check of a long loop.
#[inline]
pub fn check() -> Result<(), Interrupted> {
    match requested() {
        true => Err(Interrupted),
        false => Ok(()),
    }
}

impl From<Interrupted> for crate::solve::NewtonError {
    fn from(_: Interrupted) -> Self {
        Self::Interrupted
    }
}

/// What the first SIGINT or SIGTERM does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Set the flag; the command stops at its next check and keeps what it has. A second
    /// signal ends the process at once.
    Stop,
    /// End the process at once (a command that writes nothing).
    Exit,
}

/// Installs the handler of SIGINT and SIGTERM for this process.
pub fn install(mode: Mode) -> std::io::Result<()> {
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let handler = move || {
            // Both calls are async-signal-safe: an atomic swap and `_exit`.
            if REQUESTED.swap(true, Ordering::SeqCst) || mode == Mode::Exit {
                signal_hook::low_level::exit(i32::from(EXIT_CODE));
            }
        };
        // SAFETY: the handler only swaps an atomic and calls `_exit`, both
        // async-signal-safe.
        unsafe { signal_hook::low_level::register(signal, handler) }?;
    }
    #[cfg(not(unix))]
    let _ = mode;
    Ok(())
}

/// The phases of a command, for the message of a stop ("interrupted while …").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Phase {
    /// Reading the scenario and its input files.
    Reading = 1,
    /// The static equilibrium that energy figures are measured against.
    Reference,
    /// The time steps (each a Newton solve for the implicit methods) and their frames.
    Stepping,
    /// A `static` solve.
    Static,
    /// Writing the summary and closing the result files.
    Writing,
    /// The plots.
    Plotting,
    /// The animation.
    Animating,
    /// `info`'s natural frequencies and stability limit.
    Spectrum,
}

impl Phase {
    const ALL: [Phase; 8] = [
        Phase::Reading,
        Phase::Reference,
        Phase::Stepping,
        Phase::Static,
        Phase::Writing,
        Phase::Plotting,
        Phase::Animating,
        Phase::Spectrum,
    ];

    /// What the command was doing, for a message: "reading the input".
    pub fn doing(self) -> &'static str {
        match self {
            Phase::Reading => "reading the input",
            Phase::Reference => "solving the reference equilibrium",
            Phase::Stepping => "stepping",
            Phase::Static => "solving the static equilibrium",
            Phase::Writing => "writing the results",
            Phase::Plotting => "drawing the plots",
            Phase::Animating => "drawing the animation",
            Phase::Spectrum => "computing the spectrum",
        }
    }

    /// The short name `SPRINGNET_PHASES=1` prints.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Reading => "reading",
            Phase::Reference => "reference",
            Phase::Stepping => "stepping",
            Phase::Static => "static",
            Phase::Writing => "writing",
            Phase::Plotting => "plotting",
            Phase::Animating => "animating",
            Phase::Spectrum => "spectrum",
        }
    }
}

static PHASE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Marks the start of `phase`. With the environment variable `SPRINGNET_PHASES=1` it is
/// also said on stderr (`springnet: phase reading`), for scripts and the tests that
/// time a stop in each phase.
pub fn enter(phase: Phase) {
    PHASE.store(phase as u8, Ordering::Relaxed);
    if std::env::var_os("SPRINGNET_PHASES").is_some_and(|v| v == "1") {
        eprintln!("springnet: phase {}", phase.name());
    }
}

/// The phase last [`enter`]ed, if any.
pub fn phase() -> Option<Phase> {
    let current = PHASE.load(Ordering::Relaxed);
    Phase::ALL.into_iter().find(|p| *p as u8 == current)
}
