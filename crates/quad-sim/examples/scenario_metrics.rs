//! Run a scenario file and print each controller's metrics, optionally over several seeds:
//!
//! `cargo run --release -p quad-sim --example scenario_metrics -- scenarios/yaw180_noise.toml [seeds]`

use quad_sim::{Scenario, run_all};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: scenario_metrics SCENARIO.toml [SEEDS]")?;
    let seeds: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1);
    let scenario = Scenario::load(&path)?;
    for seed in 0..seeds {
        let s = scenario.with_seed(scenario.seed() + seed);
        for run in run_all(&s)? {
            println!(
                "seed {} {:<14} {:?}\n  {:?}",
                run.seed, run.label, run.status, run.metrics
            );
        }
    }
    Ok(())
}
