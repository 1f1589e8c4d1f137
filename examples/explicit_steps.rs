//! Times symplectic-Euler steps in process, the way the Python peers of
//! `bench/explicit.sh` time theirs: `explicit_steps SCENARIO STEPS DT OUT.json` writes
//! the seconds per step of ten batches, their median, and the final positions.
//!
//! `cargo run --release --example explicit_steps -- sheet/scenario.toml 200 0.001 out.json`

use springnet::integrate::{Explicit, ExplicitScheme, Integrator, State};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, scenario, steps, dt, out] = args.as_slice() else {
        return Err("usage: explicit_steps SCENARIO STEPS DT OUT.json".into());
    };
    let (steps, dt): (usize, f64) = (steps.parse()?, dt.parse()?);
    let scenario = springnet::io::scenario::Scenario::from_file(std::path::Path::new(scenario))?;
    let network = springnet::io::load(&scenario)?.network;
    let started = Instant::now();
    let mut integrator = Explicit::new(&network, ExplicitScheme::SymplecticEuler, 0.0);
    let mut state = State::at_rest(&network);
    integrator.step(&network, &mut state, dt)?;
    let setup = started.elapsed().as_secs_f64();
    let batch = (steps / 10).max(1);
    let (mut done, mut times) = (1, Vec::new());
    while done < steps {
        let count = batch.min(steps - done);
        let start = Instant::now();
        for _ in 0..count {
            integrator.step(&network, &mut state, dt)?;
        }
        times.push(start.elapsed().as_secs_f64() / count as f64);
        done += count;
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied();
    let json = serde_json::json!({
        "seconds_per_step": times,
        "median_seconds_per_step": median,
        "setup_seconds": setup,
        "positions": state.positions,
    });
    std::fs::write(out, json.to_string())?;
    Ok(())
}
