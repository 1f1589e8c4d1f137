//! The progress bar's rate and ETA (`springnet::progress`) on an injected clock, and the
//! bar of the real binary under a pseudo-terminal (`script`).

use springnet::progress::{progress_line, Clock, ProgressMeter, RateWindow, APPEAR_AFTER};
use std::cell::Cell;
use std::rc::Rc;
use std::time::Duration;

/// A clock the test sets by hand.
#[derive(Clone, Default)]
struct FakeClock(Rc<Cell<Duration>>);

impl FakeClock {
    fn set(&self, seconds: f64) {
        self.0.set(Duration::from_secs_f64(seconds));
    }
}

impl Clock for FakeClock {
    fn now(&self) -> Duration {
        self.0.get()
    }
}

/// Every field of a drawn line has a value: `t = <number> s, step <n>/<n>, <rate>
/// steps/s, ETA <duration>`.
fn assert_complete(line: &str) {
    let fields: Vec<&str> = line.split(", ").collect();
    assert_eq!(fields.len(), 4, "{line}");
    let time = fields[0]
        .strip_prefix("t = ")
        .and_then(|t| t.strip_suffix(" s"))
        .unwrap_or_else(|| panic!("no time in {line}"));
    assert!(time.parse::<f64>().is_ok(), "time `{time}` in {line}");
    let (done, total) = fields[1]
        .strip_prefix("step ")
        .and_then(|s| s.split_once('/'))
        .unwrap_or_else(|| panic!("no step in {line}"));
    assert!(
        done.parse::<usize>().is_ok() && total.parse::<usize>().is_ok(),
        "{line}"
    );
    let rate = fields[2]
        .strip_suffix(" steps/s")
        .unwrap_or_else(|| panic!("no rate in {line}"));
    assert!(
        rate.replace(',', "").parse::<f64>().is_ok(),
        "rate `{rate}` in {line}"
    );
    let eta = fields[3]
        .strip_prefix("ETA ")
        .unwrap_or_else(|| panic!("{line}"));
    assert!(
        eta.ends_with(" s") || eta.ends_with(" min"),
        "ETA `{eta}` in {line}"
    );
}

/// Drives a meter through `steps` steps, `seconds_per_step` apart, from `start` s, and
/// returns the lines it drew with their step.
fn drive(
    meter: &mut ProgressMeter<FakeClock>,
    clock: &FakeClock,
    steps: std::ops::RangeInclusive<usize>,
    total: usize,
    start: f64,
    seconds_per_step: f64,
) -> Vec<(usize, String)> {
    let first = *steps.start();
    let mut lines = Vec::new();
    for step in steps {
        clock.set(start + (step - first) as f64 * seconds_per_step);
        if let Some(line) = meter.update(step, total, 0.01 * step as f64) {
            lines.push((step, line));
        }
    }
    lines
}

#[test]
fn constant_rate_gives_that_rate_and_its_eta() {
    let clock = FakeClock::default();
    let mut meter = ProgressMeter::new(clock.clone());
    // 20 steps/s, 1,000 steps: 50 s in all.
    let lines = drive(&mut meter, &clock, 1..=600, 1000, 0.0, 0.05);
    assert!(!lines.is_empty());
    for (_, line) in &lines {
        assert_complete(line);
    }
    let rate = meter.rate().expect("a rate");
    assert!((rate - 20.0).abs() < 1e-9, "{rate}");
    let (step, last) = lines.last().expect("a line");
    // The steps left at 20 steps/s.
    assert!(*step >= 595, "last line at step {step}");
    let eta = ((1000 - step) as f64 / 20.0).ceil();
    assert_eq!(
        *last,
        format!(
            "t = {:.4} s, step {step}/1000, 20.0 steps/s, ETA {eta} s",
            0.01 * *step as f64
        )
    );
}

#[test]
fn set_up_before_the_first_step_does_not_count() {
    // The old bar measured from the process start and read "1,010,448/s, ETA 0s" on a
    // sheet doing 21 steps/s after 7 s of set-up.
    let clock = FakeClock::default();
    let mut meter = ProgressMeter::new(clock.clone());
    clock.set(7.0); // the reference equilibrium, before step 1
    let lines = drive(&mut meter, &clock, 1..=100, 100, 7.0, 1.0 / 21.0);
    let rate = meter.rate().expect("a rate");
    assert!((rate - 21.0).abs() < 1e-6, "{rate}");
    for (_, line) in &lines {
        assert_complete(line);
        assert!(line.contains(" 21.0 steps/s"), "{line}");
    }
}

#[test]
fn the_rate_follows_a_change_within_the_window() {
    let clock = FakeClock::default();
    let mut meter = ProgressMeter::new(clock.clone());
    // 10 steps/s for 20 s, then 100 steps/s for 10 s.
    drive(&mut meter, &clock, 1..=200, 10_000, 0.0, 0.1);
    assert!((meter.rate().expect("a rate") - 10.0).abs() < 1e-9);
    let lines = drive(&mut meter, &clock, 201..=1200, 10_000, 19.9 + 0.01, 0.01);
    // Over the last 5 s only the new rate counts (an average over the run would read
    // about 40 steps/s).
    let rate = meter.rate().expect("a rate");
    assert!((rate - 100.0).abs() < 1e-6, "{rate}");
    let (step, last) = lines.last().expect("a line");
    assert_complete(last);
    // (10,000 − step) steps left at 100 steps/s.
    let eta = (10_000 - step) as f64 / 100.0;
    assert!(
        last.ends_with(&format!("ETA 1 min {:02} s", eta.ceil() as u64 - 60)),
        "{last} (ETA {eta} s)"
    );
}

#[test]
fn nothing_is_drawn_in_the_first_second_and_then_every_line_is_complete() {
    let clock = FakeClock::default();
    let mut meter = ProgressMeter::new(clock.clone());
    let lines = drive(&mut meter, &clock, 1..=400, 400, 0.0, 0.01);
    let first = lines.first().expect("a line after the first second").0;
    // Step 1 is at 0 s; the first line comes at the first sample at or after 1 s.
    assert!(
        (first - 1) as f64 * 0.01 >= APPEAR_AFTER.as_secs_f64() - 1e-9,
        "drawn at step {first}"
    );
    for (_, line) in &lines {
        assert_complete(line);
    }
    // Lines are at least 0.1 s apart: at most 10 a second.
    assert!(lines.len() <= 31, "{} lines in 3 s", lines.len());
}

#[test]
fn a_resumed_run_counts_only_its_own_steps() {
    let clock = FakeClock::default();
    let mut meter = ProgressMeter::new(clock.clone());
    // Resumed at step 50,000 of 200,000, then 1,000 steps/s.
    let lines = drive(&mut meter, &clock, 50_001..=53_000, 200_000, 0.0, 0.001);
    assert!((meter.rate().expect("a rate") - 1000.0).abs() < 1e-6);
    let (step, last) = lines.last().expect("a line");
    assert_complete(last);
    assert!(last.contains(" 1,000 steps/s"), "{last}");
    let eta = ((200_000 - step) as f64 / 1000.0).ceil() as u64;
    assert!(
        last.ends_with(&format!("ETA {} min {:02} s", eta / 60, eta % 60)),
        "{last}"
    );
}

#[test]
fn the_window_keeps_only_its_span() {
    let mut window = RateWindow::new(Duration::from_secs(5));
    assert_eq!(window.rate(), None);
    window.record(Duration::ZERO, 0);
    assert_eq!(window.rate(), None, "one sample is no rate");
    for k in 1..=100 {
        window.record(Duration::from_millis(100 * k), 10 * k as usize);
    }
    // 100 steps/s throughout; the window spans 5 s, not the 10 s recorded.
    assert_eq!(window.span(), Duration::from_secs(5));
    assert!((window.rate().expect("a rate") - 100.0).abs() < 1e-9);
}

#[test]
fn eta_and_rate_text() {
    assert_eq!(
        progress_line(1234, 10_000, 1.234, 21.0),
        "t = 1.2340 s, step 1234/10000, 21.0 steps/s, ETA 6 min 58 s"
    );
    assert_eq!(
        progress_line(10, 1_000_000, 0.001, 2.5),
        "t = 1.000e-3 s, step 10/1000000, 2.50 steps/s, ETA 111 h 06 min"
    );
    assert_eq!(
        progress_line(5, 5, 0.5, 0.4),
        "t = 0.5000 s, step 5/5, 0.400 steps/s, ETA 0 s"
    );
    assert_eq!(
        progress_line(0, 3_000_000, 0.0, 2_077_909.4),
        "t = 0.0000 s, step 0/3000000, 2,077,909 steps/s, ETA 2 s"
    );
}

/// The real bar, under a pseudo-terminal: `script -qc` gives the binary a terminal on
/// stderr. A run of a few seconds (10⁷ steps; 2.5·10⁶ took 0.87 s, too short for the
/// first frame) draws several frames; each must be complete.
#[test]
fn the_binary_draws_a_complete_bar_on_a_terminal() {
    let binary = env!("CARGO_BIN_EXE_springnet");
    let dir = std::env::temp_dir().join(format!("springnet-progress-pty-{}", std::process::id()));
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/homework-b/scenario.toml"
    );
    let command = format!(
        "{binary} run {scenario} --dt 1e-5 --t-end 100 --every 1000000 --no-plots --no-energy \
         --force --out {}",
        dir.display()
    );
    let output = std::process::Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .env("TERM", "xterm")
        .output()
        .expect("`script` (util-linux) runs the binary under a pseudo-terminal");
    let _ = std::fs::remove_dir_all(&dir);
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(output.status.success(), "{text}");
    // Frames are separated by carriage returns and cursor movements.
    let frames: Vec<&str> = text
        .split(['\r', '\n', '\x1b'])
        .filter(|part| part.contains("steps/s"))
        .filter_map(|part| part.find("t = ").map(|at| part[at..].trim_end()))
        .collect();
    assert!(
        !frames.is_empty(),
        "no progress frame in the terminal output:\n{text}"
    );
    for frame in &frames {
        assert_complete(frame);
    }
    assert!(!text.contains("t =  s"), "{text}");
}
