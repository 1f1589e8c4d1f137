//! Times symplectic-Euler steps in process, the way the Python peers of
//! `bench/explicit.sh` time theirs: `explicit_steps SCENARIO STEPS DT OUT.json` writes
//! the seconds per step of ten batches (wall and process CPU time), their medians, and
//! the final positions. Optional fifth and sixth arguments: the method
//! (`symplectic-euler`, `forward-euler`, `verlet`) and the node order (`auto`,
//! `as-given`, `spatial`).
//!
//! `cargo run --release --example explicit_steps -- sheet/scenario.toml 200 0.001 out.json`

use springnet::integrate::{Explicit, ExplicitScheme, Integrator, NodeOrder, State};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: explicit_steps SCENARIO STEPS DT OUT.json [METHOD] [ORDER]";
    let (Some([scenario, steps, dt, out]), extra) = (args.get(1..5), args.get(5..)) else {
        return Err(usage.into());
    };
    let extra = extra.unwrap_or_default();
    let scheme = match extra.first().map(String::as_str) {
        None | Some("symplectic-euler") => ExplicitScheme::SymplecticEuler,
        Some("forward-euler") => ExplicitScheme::ForwardEuler,
        Some("verlet") => ExplicitScheme::Verlet,
        Some(_) => return Err(usage.into()),
    };
    let order = match extra.get(1).map(String::as_str) {
        None | Some("auto") => NodeOrder::Auto,
        Some("as-given") => NodeOrder::AsGiven,
        Some("spatial") => NodeOrder::Spatial,
        Some(_) => return Err(usage.into()),
    };
    let (steps, dt): (usize, f64) = (steps.parse()?, dt.parse()?);
    let scenario = springnet::io::scenario::Scenario::from_file(std::path::Path::new(scenario))?;
    let network = springnet::io::load(&scenario)?.network;
    let started = Instant::now();
    let mut integrator = Explicit::with_order(&network, scheme, 0.0, order);
    let mut state = State::at_rest(&network);
    integrator.step(&network, &mut state, dt)?;
    let setup = started.elapsed().as_secs_f64();
    let batch = (steps / 10).max(1);
    let (mut done, mut times, mut cpu) = (1, Vec::new(), Vec::new());
    while done < steps {
        let count = batch.min(steps - done);
        let (start, cpu_start) = (Instant::now(), cpu_seconds());
        for _ in 0..count {
            integrator.step(&network, &mut state, dt)?;
        }
        times.push(start.elapsed().as_secs_f64() / count as f64);
        cpu.push((cpu_seconds() - cpu_start) / count as f64);
        done += count;
    }
    let json = serde_json::json!({
        "seconds_per_step": times,
        "median_seconds_per_step": median(&times),
        "cpu_seconds_per_step": cpu,
        "median_cpu_seconds_per_step": median(&cpu),
        "renumbered": integrator.is_renumbered(),
        "setup_seconds": setup,
        "positions": state.positions,
    });
    std::fs::write(out, json.to_string())?;
    Ok(())
}

fn median(values: &[f64]) -> Option<f64> {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied()
}

/// CPU time of this process (all its threads), s: the sum of the first field of
/// `/proc/self/task/*/schedstat` (nanoseconds on a CPU); NaN where that is missing.
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    let mut nanoseconds = 0u64;
    for task in tasks.flatten() {
        let Ok(stat) = std::fs::read_to_string(task.path().join("schedstat")) else {
            return f64::NAN;
        };
        match stat.split_whitespace().next().map(str::parse::<u64>) {
            Some(Ok(ns)) => nanoseconds += ns,
            _ => return f64::NAN,
        }
    }
    nanoseconds as f64 * 1e-9
}
