//! The progress bar of a long run: the simulated time, the step, and a rate and an ETA
//! measured over a sliding window of wall time.
//!
//! [`ProgressMeter`] does the arithmetic and the text on an injected [`Clock`], so it is
//! tested without waiting; [`Bar`] draws its lines on stderr with indicatif. The rate is
//! the steps completed over the last [`RATE_WINDOW`] of wall time divided by that time,
//! never an average since the process started (the set-up before the first step — the
//! reference equilibrium, say — is not a step), and the bar appears only once the time
//! loop has run for [`APPEAR_AFTER`], so every field it shows is measured.
//!
//! ```
//! use springnet::progress::{Clock, ProgressMeter};
//! use std::cell::Cell;
//! use std::rc::Rc;
//! use std::time::Duration;
//!
//! #[derive(Clone, Default)]
//! struct Fake(Rc<Cell<Duration>>);
//! impl Clock for Fake {
//!     fn now(&self) -> Duration {
//!         self.0.get()
//!     }
//! }
//! let clock = Fake::default();
//! let mut meter = ProgressMeter::new(clock.clone());
//! for step in 1..=30 {
//!     clock.0.set(Duration::from_millis(100 * step as u64)); // 10 steps/s
//!     if let Some(line) = meter.update(step, 100, 0.01 * step as f64) {
//!         assert!(line.contains("10.0 steps/s"), "{line}");
//!     }
//! }
//! assert_eq!(meter.rate(), Some(10.0));
//! ```

use std::cell::{OnceCell, RefCell};
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// Wall time over which the rate is measured.
pub const RATE_WINDOW: Duration = Duration::from_secs(5);
/// Shortest wall time between two samples of the rate (and two redraws).
pub const SAMPLE_INTERVAL: Duration = Duration::from_millis(100);
/// The bar appears once the time loop has run this long.
pub const APPEAR_AFTER: Duration = Duration::from_secs(1);

/// A monotonic clock: the wall time since some fixed origin.
pub trait Clock {
    /// Wall time since the clock's origin.
    fn now(&self) -> Duration;
}

/// The system's monotonic clock, from its creation.
#[derive(Debug, Clone, Copy)]
pub struct SystemClock(Instant);

impl SystemClock {
    /// A clock that reads zero now.
    pub fn new() -> Self {
        Self(Instant::now())
    }
}

impl Default for SystemClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for SystemClock {
    fn now(&self) -> Duration {
        self.0.elapsed()
    }
}

/// Steps per second over a sliding window of wall time.
#[derive(Debug, Clone)]
pub struct RateWindow {
    window: Duration,
    /// `(wall time, steps done)`, oldest first; the first is the last sample at or
    /// before `newest − window`, if there is one.
    samples: VecDeque<(Duration, usize)>,
}

impl RateWindow {
    /// An empty window `window` long.
    pub fn new(window: Duration) -> Self {
        let capacity = (window.as_secs_f64() / SAMPLE_INTERVAL.as_secs_f64()).ceil() as usize + 2;
        Self {
            window,
            samples: VecDeque::with_capacity(capacity),
        }
    }

    /// Records that `steps` steps were done at wall time `at` (not before the last sample).
    pub fn record(&mut self, at: Duration, steps: usize) {
        self.samples.push_back((at, steps));
        // Keep one sample at or before the window's start, so the window is always full.
        while self.samples.len() > 2 && at.saturating_sub(self.samples[1].0) >= self.window {
            self.samples.pop_front();
        }
    }

    /// Steps per second between the oldest and the newest sample; `None` before two
    /// samples apart in time.
    pub fn rate(&self) -> Option<f64> {
        let (&(t0, s0), &(t1, s1)) = (self.samples.front()?, self.samples.back()?);
        let seconds = t1.saturating_sub(t0).as_secs_f64();
        (seconds > 0.0).then(|| s1.saturating_sub(s0) as f64 / seconds)
    }

    /// The wall time the rate is measured over.
    pub fn span(&self) -> Duration {
        match (self.samples.front(), self.samples.back()) {
            (Some(&(t0, _)), Some(&(t1, _))) => t1.saturating_sub(t0),
            _ => Duration::ZERO,
        }
    }
}

/// The progress of a run: samples steps against a [`Clock`] and writes the bar's text.
#[derive(Debug)]
pub struct ProgressMeter<C: Clock> {
    clock: C,
    window: RateWindow,
    /// Wall time of the first update (the first step done).
    first: Option<Duration>,
    last_sample: Duration,
}

impl<C: Clock> ProgressMeter<C> {
    /// A meter reading `clock`.
    pub fn new(clock: C) -> Self {
        Self {
            clock,
            window: RateWindow::new(RATE_WINDOW),
            first: None,
            last_sample: Duration::ZERO,
        }
    }

    /// Step `step` of `steps` is done, the state at simulated time `time` (s). Returns
    /// the line to draw, or `None` when it is not time to draw: before the loop has run
    /// [`APPEAR_AFTER`], or within [`SAMPLE_INTERVAL`] of the last line.
    pub fn update(&mut self, step: usize, steps: usize, time: f64) -> Option<String> {
        let now = self.clock.now();
        let Some(first) = self.first else {
            self.first = Some(now);
            self.last_sample = now;
            self.window.record(now, step);
            return None;
        };
        if now.saturating_sub(self.last_sample) < SAMPLE_INTERVAL {
            return None;
        }
        self.last_sample = now;
        self.window.record(now, step);
        if now.saturating_sub(first) < APPEAR_AFTER {
            return None;
        }
        let rate = self.window.rate()?;
        Some(progress_line(step, steps, time, rate))
    }

    /// Steps per second over the window, once measured.
    pub fn rate(&self) -> Option<f64> {
        self.window.rate()
    }
}

/// The bar's text: `t = 1.2340 s, step 1234/10000, 21.0 steps/s, ETA 7 min 03 s`.
pub fn progress_line(step: usize, steps: usize, time: f64, rate: f64) -> String {
    let remaining = steps.saturating_sub(step) as f64;
    let eta = if remaining == 0.0 {
        "0 s".to_string()
    } else if rate > 0.0 {
        format_duration(remaining / rate)
    } else {
        "unknown (no step in the last 5 s)".to_string()
    };
    format!(
        "t = {} s, step {step}/{steps}, {} steps/s, ETA {eta}",
        format_time(time),
        format_rate(rate)
    )
}

/// A simulated time: 4 decimals, or 4 significant digits below 0.01 s.
fn format_time(time: f64) -> String {
    if time == 0.0 || time.abs() >= 0.01 {
        format!("{time:.4}")
    } else {
        format!("{time:.3e}")
    }
}

/// A rate with three significant digits (whole numbers grouped by thousands).
fn format_rate(rate: f64) -> String {
    if rate.round() >= 1000.0 {
        let whole = rate.round() as u64;
        let digits = whole.to_string();
        let mut grouped = String::new();
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i) % 3 == 0 {
                grouped.push(',');
            }
            grouped.push(c);
        }
        grouped
    } else if rate >= 99.95 {
        format!("{rate:.0}")
    } else if rate >= 9.995 {
        format!("{rate:.1}")
    } else if rate >= 0.9995 {
        format!("{rate:.2}")
    } else {
        format!("{rate:.3}")
    }
}

/// Seconds as `42 s`, `7 min 03 s` or `2 h 05 min`.
fn format_duration(seconds: f64) -> String {
    if !seconds.is_finite() || seconds > 1e9 {
        return "more than 30 years".into();
    }
    let whole = seconds.ceil() as u64;
    match whole {
        0..60 => format!("{whole} s"),
        60..3600 => format!("{} min {:02} s", whole / 60, whole % 60),
        _ => format!("{} h {:02} min", whole / 3600, (whole % 3600) / 60),
    }
}

/// The progress bar on stderr (`springnet run` on a terminal).
#[derive(Debug)]
pub struct Bar {
    meter: RefCell<ProgressMeter<SystemClock>>,
    bar: OnceCell<indicatif::ProgressBar>,
}

impl Bar {
    /// A bar that draws on stderr once the run's time loop has taken [`APPEAR_AFTER`].
    pub fn stderr() -> Self {
        Self {
            meter: RefCell::new(ProgressMeter::new(SystemClock::new())),
            bar: OnceCell::new(),
        }
    }

    /// Clears the bar, if it was drawn.
    pub fn finish(&self) {
        if let Some(bar) = self.bar.get() {
            bar.finish_and_clear();
        }
    }
}

impl crate::simulate::Progress for Bar {
    fn update(&self, step: usize, steps: usize, time: f64) {
        let Some(line) = self.meter.borrow_mut().update(step, steps, time) else {
            return;
        };
        let mut first_draw = false;
        let bar = self.bar.get_or_init(|| {
            first_draw = true;
            // Hidden until its first message is set: no frame shows an empty field.
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(steps as u64),
                indicatif::ProgressDrawTarget::hidden(),
            );
            // The message is cut to the terminal's width rather than wrapped.
            if let Ok(style) = indicatif::ProgressStyle::with_template("{bar:12} {wide_msg}") {
                bar.set_style(style);
            }
            bar
        });
        bar.set_length(steps as u64);
        bar.set_position(step as u64);
        bar.set_message(line);
        if first_draw {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.tick();
        }
    }
}
