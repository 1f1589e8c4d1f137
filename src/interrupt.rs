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
//! A second signal does not wait for a check: the watchdog (below) does the phase's last
//! resort at once and ends the process with the same code, saying so on stderr; a third
//! ends it on the spot (summary.json then says what it said before; `--resume` still
//! continues from the whole frames on disk). Commands that write nothing (`check`,
//! `info`) install [`Mode::Exit`]: the first signal ends them at once, with one line.
//!
//! **The watchdog.** One sparse factorisation of a large network cannot be cut short,
//! so a check per Newton iteration can come seconds after the signal. [`Mode::Stop`]
//! therefore also starts a watchdog thread: if the process has not reached a check
//! [`grace`] after the signal, the watchdog does the phase's last resort ([`on_stuck`]:
//! the time loop's flushes its writers and writes `"status": "interrupted"` for the last
//! kept frame; the drawings remove their staged pictures), says so on stderr and ends
//! the process with [`EXIT_CODE`]. It never acts inside a [`critical`] section (a file
//! being written or renamed), so the files on disk are always whole, and `--resume`
//! continues from them exactly as after an orderly stop. The folder's lock goes with
//! the process.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The exit code of a command stopped by SIGINT or SIGTERM (128 + SIGINT).
pub const EXIT_CODE: u8 = 130;

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// How many SIGINT/SIGTERM this process has had.
static SIGNALS: AtomicUsize = AtomicUsize::new(0);

/// Set once a check of this process has seen the stop: it is stopping in order, and the
/// watchdog stands down.
static NOTICED: AtomicBool = AtomicBool::new(false);

/// The flag itself, for [`crate::simulate::RunOptions::interrupt`] and
/// [`crate::runner::RunControl::interrupt`].
pub fn flag() -> &'static AtomicBool {
    &REQUESTED
}

/// Whether a stop was asked for (a signal arrived, or [`request`] was called).
#[inline]
pub fn requested() -> bool {
    let requested = REQUESTED.load(Ordering::Relaxed);
    if requested {
        NOTICED.store(true, Ordering::Relaxed);
    }
    requested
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
    /// signal has the watchdog do the phase's last resort and end the process at once; a
    /// third ends it on the spot.
    Stop,
    /// End the process at once (a command that writes nothing).
    Exit,
}

/// Installs the handler of SIGINT and SIGTERM for this process.
pub fn install(mode: Mode) -> std::io::Result<()> {
    #[cfg(unix)]
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let handler = move || {
            // Every call is async-signal-safe: lock-free atomics, write(2) of a constant
            // and `_exit`.
            let count = SIGNALS.fetch_add(1, Ordering::SeqCst) + 1;
            REQUESTED.store(true, Ordering::SeqCst);
            match (mode, count) {
                (Mode::Exit, _) => {
                    say(b"springnet: interrupted (SIGINT or SIGTERM): ended\n");
                    signal_hook::low_level::exit(i32::from(EXIT_CODE));
                }
                (Mode::Stop, 1) => {}
                (Mode::Stop, 2) => say(SECOND_SIGNAL.as_bytes()),
                (Mode::Stop, _) => {
                    say(THIRD_SIGNAL.as_bytes());
                    signal_hook::low_level::exit(i32::from(EXIT_CODE));
                }
            }
        };
        // SAFETY: the handler only touches atomics, writes a constant to stderr and
        // calls `_exit`, all async-signal-safe.
        unsafe { signal_hook::low_level::register(signal, handler) }?;
    }
    #[cfg(not(unix))]
    let _ = mode;
    if mode == Mode::Stop {
        std::thread::Builder::new()
            .name("springnet-watchdog".into())
            .spawn(watch)?;
    }
    Ok(())
}

/// What a second signal says at once (the watchdog then says what it left).
const SECOND_SIGNAL: &str = "springnet: a second signal: stopping now, without waiting for \
                             a check (a third ends the process on the spot)\n";

/// What a third signal says as it ends the process.
const THIRD_SIGNAL: &str = "springnet: a third signal: ended on the spot; the output \
                            folder's summary.json, if it has one, may still say \"running\": \
                            `springnet run --resume` of that folder continues from the whole \
                            frames on disk, if any were written\n";

/// Writes `bytes` to stderr with one write(2): usable in a signal handler.
#[cfg(unix)]
fn say(bytes: &[u8]) {
    // SAFETY: write(2) of a valid buffer to fd 2; async-signal-safe. A failed write is
    // not worth reporting from a handler.
    let _ = unsafe { libc::write(2, bytes.as_ptr().cast(), bytes.len()) };
}

/// How long the watchdog waits after a signal for a check to see it, before it ends the
/// process itself: 0.5 s, or `SPRINGNET_STOP_GRACE_MS` milliseconds.
pub fn grace() -> Duration {
    let millis = std::env::var("SPRINGNET_STOP_GRACE_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(500);
    Duration::from_millis(millis.min(60_000))
}

/// How often the watchdog looks at the flag.
const WATCH_PERIOD: Duration = Duration::from_millis(10);

/// What the watchdog does before it ends a process that is stuck: returns what it left
/// on disk, for the message.
type LastResort = Box<dyn FnOnce() -> String + Send>;

/// The last resort of the current phase ([`on_stuck`]), with the number of the guard
/// that set it.
static LAST_RESORT: Mutex<Option<(u64, LastResort)>> = Mutex::new(None);

/// The number of the last [`on_stuck`] guard.
static LAST_GUARD: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Held while a file is written or renamed ([`critical`]), and by the watchdog while it
/// acts.
static CRITICAL: Mutex<()> = Mutex::new(());

std::thread_local! {
    /// How deep this thread is in [`critical`] sections (they nest).
    static CRITICAL_DEPTH: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // Each holder leaves the data whole at every point: a poisoned lock is still sound.
    mutex
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Runs `f` with the watchdog held off: it cannot end the process in the middle of it.
/// For writing and renaming files; sections nest.
pub fn critical<R>(f: impl FnOnce() -> R) -> R {
    let outer = CRITICAL_DEPTH.with(|depth| depth.get() == 0);
    let _held = outer.then(|| lock(&CRITICAL));
    CRITICAL_DEPTH.with(|depth| depth.set(depth.get() + 1));
    let result = f();
    CRITICAL_DEPTH.with(|depth| depth.set(depth.get() - 1));
    result
}

/// Sets what the watchdog does if the process is stuck after a signal (or at a second
/// signal), in place of any earlier one, until the guard is dropped (then it only ends
/// the process). `action` returns what it left on disk. Setting the next phase's last
/// resort before dropping this one's leaves no moment without one: dropping a guard
/// whose last resort was replaced clears nothing.
#[must_use = "the last resort lasts as long as the guard"]
pub fn on_stuck(action: impl FnOnce() -> String + Send + 'static) -> LastResortGuard {
    let number = LAST_GUARD.fetch_add(1, Ordering::Relaxed) + 1;
    *lock(&LAST_RESORT) = Some((number, Box::new(action)));
    LastResortGuard(number)
}

/// Clears the last resort set by [`on_stuck`] when dropped, unless a later one replaced it.
#[derive(Debug)]
pub struct LastResortGuard(u64);

impl Drop for LastResortGuard {
    fn drop(&mut self) {
        let mut current = lock(&LAST_RESORT);
        if current
            .as_ref()
            .is_some_and(|(number, _)| *number == self.0)
        {
            let action = current.take();
            drop(current);
            drop(action);
        }
    }
}

/// Whether a second signal came: stop now, without waiting for a check.
fn second_signal() -> bool {
    SIGNALS.load(Ordering::Relaxed) >= 2
}

/// How long after a signal a drawing that has begun to stop may keep drawing the
/// pictures already in progress (several are drawn at once, and one cannot be cut
/// short): then the watchdog ends it, as its staged pictures may simply go.
pub const DRAWING_LIMIT: Duration = Duration::from_secs(1);

/// Why the watchdog acts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Why {
    /// No check has seen the stop within [`grace`].
    Stuck,
    /// A second signal came.
    SecondSignal,
    /// A drawing that has begun to stop is still drawing at [`DRAWING_LIMIT`].
    SlowDrawing,
}

/// Whether the watchdog must act now, and why.
fn why_act(deadline: Instant, drawing_limit: Instant) -> Option<Why> {
    let now = Instant::now();
    let noticed = NOTICED.load(Ordering::Relaxed);
    let drawing = phase().is_some_and(|p| matches!(p, Phase::Plotting | Phase::Animating));
    if second_signal() {
        Some(Why::SecondSignal)
    } else if !noticed && now >= deadline {
        Some(Why::Stuck)
    } else if noticed && drawing && now >= drawing_limit {
        Some(Why::SlowDrawing)
    } else {
        None
    }
}

/// The watchdog: waits for the flag, then [`grace`] for a check to see it; if none did,
/// at a second signal (even during an orderly stop), or when a drawing that is stopping
/// is still drawing at [`DRAWING_LIMIT`], does the last resort (outside any critical
/// section) and ends the process.
fn watch() {
    while !REQUESTED.load(Ordering::Relaxed) {
        std::thread::sleep(WATCH_PERIOD);
    }
    let signalled = Instant::now();
    let (deadline, drawing_limit) = (signalled + grace(), signalled + DRAWING_LIMIT);
    loop {
        if why_act(deadline, drawing_limit).is_some() {
            // As a critical section of its own: the main thread cannot start writing a
            // file meanwhile, and the last resort's own writes nest.
            critical(|| last_resort(deadline, drawing_limit));
        }
        std::thread::sleep(WATCH_PERIOD);
    }
}

/// Does the last resort and ends the process, unless, now that no file is being
/// written, there is no longer a reason to ([`why_act`]).
fn last_resort(deadline: Instant, drawing_limit: Instant) {
    let Some(why) = why_act(deadline, drawing_limit) else {
        return;
    };
    let action = lock(&LAST_RESORT).take();
    let left = match action {
        Some((_, action)) => action(),
        None => "nothing was being written".to_string(),
    };
    let current = phase();
    let doing = current.map_or("working", Phase::doing);
    let uncut = current.map_or("it reached no check", Phase::uncut);
    match why {
        Why::SecondSignal => eprintln!(
            "error: interrupted (SIGINT or SIGTERM) while {doing}; a second signal came, so \
             springnet ended itself without waiting for a check: {left}"
        ),
        Why::Stuck => eprintln!(
            "error: interrupted (SIGINT or SIGTERM) while {doing}; still busy {:.1} s after \
             the signal ({uncut}), so springnet ended itself: {left}",
            grace().as_secs_f64()
        ),
        Why::SlowDrawing => eprintln!(
            "error: interrupted (SIGINT or SIGTERM) while {doing}; the pictures in progress \
             were still being drawn {:.1} s after the signal ({uncut}), so springnet ended \
             itself: {left}",
            DRAWING_LIMIT.as_secs_f64()
        ),
    }
    #[cfg(unix)]
    signal_hook::low_level::exit(i32::from(EXIT_CODE));
    #[cfg(not(unix))]
    std::process::exit(i32::from(EXIT_CODE));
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
    /// Removing an earlier run's files (`--force`, or a rerun of the same scenario).
    Clearing,
    /// `generate`: building a network and writing its files.
    Generating,
}

impl Phase {
    /// Every phase.
    pub const ALL: [Phase; 10] = [
        Phase::Reading,
        Phase::Reference,
        Phase::Stepping,
        Phase::Static,
        Phase::Writing,
        Phase::Plotting,
        Phase::Animating,
        Phase::Spectrum,
        Phase::Clearing,
        Phase::Generating,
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
            Phase::Clearing => "removing the old results",
            Phase::Generating => "generating the network",
        }
    }

    /// What in this phase can keep the process from its next check, for the watchdog's
    /// message: "one sparse factorisation cannot be cut short".
    pub fn uncut(self) -> &'static str {
        match self {
            Phase::Reading => "a part of loading the input has no check: hashing, building or checking the network",
            Phase::Reference | Phase::Stepping | Phase::Static => {
                "one sparse factorisation or linear solve cannot be cut short"
            }
            Phase::Writing => {
                "writing one file, or the stability check after the run, cannot be cut short"
            }
            Phase::Plotting => "drawing one picture cannot be cut short",
            Phase::Animating => "drawing one animation frame cannot be cut short",
            Phase::Spectrum => "one eigenvalue iteration cannot be cut short",
            Phase::Clearing => "removing one file did not return",
            Phase::Generating => "building the network in memory has no check",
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
            Phase::Clearing => "clearing",
            Phase::Generating => "generating",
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

/// Enters `phase` until the guard is dropped, then goes back to the phase before it
/// (`SPRINGNET_PHASES=1` prints that one again: a script that aims a signal by phase is
/// not left believing the run is still in `phase`, hostile trial 8).
#[must_use = "the phase lasts as long as the guard"]
pub fn enter_for_now(phase: Phase) -> PhaseGuard {
    let before = PHASE.load(Ordering::Relaxed);
    enter(phase);
    PhaseGuard(before)
}

/// Restores the phase before [`enter_for_now`] when dropped.
#[derive(Debug)]
pub struct PhaseGuard(u8);

impl Drop for PhaseGuard {
    fn drop(&mut self) {
        match Phase::ALL.into_iter().find(|p| *p as u8 == self.0) {
            Some(before) => enter(before),
            None => PHASE.store(self.0, Ordering::Relaxed),
        }
    }
}

/// The phase last [`enter`]ed, if any.
pub fn phase() -> Option<Phase> {
    let current = PHASE.load(Ordering::Relaxed);
    Phase::ALL.into_iter().find(|p| *p as u8 == current)
}
