//! Whole scenario runs through the engine (`quad_sim::run_with`), with and without the
//! recorder: criterion group `run`, ids `run/<scenario>/<controller>/<record|no_record>`.
//!
//! | id | one iteration |
//! |---|---|
//! | `yaw180_noise/{baseline,hybrid}/...` | 3 s at 1 kHz on the ANT-X attitude plant, one controller |
//! | `yaw180_noise/both/...` | both of them, one after the other (the figure of issue 7's 2 ms target) |
//! | `antx_circle_20s/{baseline,hybrid,antx_hybrid_pid}/...` | 20 s at 1 kHz on the full quadrotor, position loop and mixer included |
//!
//! `record` keeps every signal of every plant step (`RunOptions { record: true }`, what the
//! CLI and the MCAP log use); `no_record` keeps the on-line metrics only (what batches use).
//! The throughput line is simulated plant steps per second.
//!
//! `cargo bench -p hybrid-benches --bench runs`

#![allow(clippy::expect_used)] // a benchmark with a bad scenario should stop loudly

use criterion::measurement::WallTime;
use criterion::{
    BenchmarkGroup, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use hybrid_benches::{antx_circle, bundled};
use quad_sim::{ExitStatus, RunOptions, Scenario};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Duration;

/// Run controllers `indices` of `scenario` one after the other.
fn run(scenario: &Scenario, indices: &[usize], record: bool) -> Vec<quad_sim::RunResult> {
    indices
        .iter()
        .map(|&i| {
            quad_sim::run_with(scenario, i, RunOptions { record }, &mut |_| {
                ControlFlow::Continue(())
            })
            .expect("run")
        })
        .collect()
}

/// `run/<name>/<label>/<record|no_record>` for each controller alone, and for all of them
/// when `both` is set.
fn bench_scenario(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    scenario: &Scenario,
    both: bool,
) {
    let steps = scenario.timing.steps;
    let n = scenario.controllers.len();
    let mut cases: Vec<(String, Vec<usize>)> = (0..n)
        .map(|i| (scenario.controllers[i].label.clone(), vec![i]))
        .collect();
    if both {
        cases.push(("both".to_string(), (0..n).collect()));
    }
    for (label, indices) in &cases {
        // Once outside the measurement: every run completes (a diverging run would time
        // something else).
        for r in run(scenario, indices, true) {
            assert_eq!(r.status, ExitStatus::Completed, "{name}/{}", r.label);
        }
        g.throughput(Throughput::Elements(steps * indices.len() as u64));
        for record in [true, false] {
            let mode = if record { "record" } else { "no_record" };
            g.bench_function(format!("{name}/{label}/{mode}"), |b| {
                b.iter(|| run(black_box(scenario), indices, record))
            });
        }
    }
}

fn runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("run");
    // Milliseconds per iteration: flat sampling, fewer samples.
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let yaw180 = bundled("yaw180_noise").expect("yaw180_noise");
    bench_scenario(&mut g, "yaw180_noise", &yaw180, true);
    let circle = antx_circle("20.0").expect("antx_circle");
    bench_scenario(&mut g, "antx_circle_20s", &circle, false);
    g.finish();
}

criterion_group!(benches, runs);
criterion_main!(benches);
