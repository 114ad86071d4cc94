//! A robustness batch: yaw180_noise over 1,000 seeds with both controllers (2,000 runs of
//! 3 s at 1 kHz, no recording) on every core through `quad_sim::sim::batch::run_batch`:
//! criterion group `batch`, id `batch/yaw180_noise_1000_seeds`. The throughput line is runs
//! per second.
//!
//! The same 2,000 runs as the bundled campaign `yaw180_seeds` through
//! `quad_sim::Campaign::run` (rayon, one scenario built and validated per run, initial
//! state and setting written in, success and statistics per group): id
//! `batch/campaign_yaw180_seeds`; the difference between the two is the campaign's
//! per-run overhead.
//!
//! `cargo bench -p hybrid-benches --bench batch`

#![allow(clippy::expect_used)] // a benchmark with a bad scenario should stop loudly

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use hybrid_benches::bundled;
use quad_sim::sim::batch::{BatchJob, default_threads, run_batch};
use quad_sim::{ExitStatus, RunOptions};
use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

const SEEDS: u64 = 1000;
const SAMPLES: usize = 10;

fn batch(c: &mut Criterion) {
    let scenario = bundled("yaw180_noise").expect("yaw180_noise");
    let jobs: Vec<BatchJob<'_>> = (1..=SEEDS)
        .flat_map(|seed| (0..scenario.controllers.len()).map(move |controller| (seed, controller)))
        .map(|(seed, controller)| BatchJob {
            scenario: &scenario,
            seed,
            controller,
        })
        .collect();
    let threads = default_threads();
    let options = RunOptions { record: false };
    let go = |_: u64| ControlFlow::Continue(());

    // Once outside the measurement: every run completes, and the time of one batch sets
    // the measurement time to about SAMPLES batches: one batch per sample. (Criterion then
    // prints "Unable to complete 10 samples in ...": expected, it warns whenever a sample
    // is a single iteration; more time would only double the suite's longest figure.)
    let start = Instant::now();
    let results = run_batch(&jobs, options, threads, &go);
    let once = start.elapsed();
    assert_eq!(results.len(), jobs.len());
    for r in &results {
        assert_eq!(r.as_ref().expect("run").status, ExitStatus::Completed);
    }
    eprintln!(
        "batch: {} runs on {threads} threads in {once:.2?} ({:.0} runs/s, calibration)",
        jobs.len(),
        jobs.len() as f64 / once.as_secs_f64()
    );

    let mut g = c.benchmark_group("batch");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(SAMPLES)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(once.mul_f64(SAMPLES as f64 * 0.8))
        .throughput(Throughput::Elements(jobs.len() as u64));
    g.bench_function(format!("yaw180_noise_{SEEDS}_seeds"), |b| {
        b.iter(|| run_batch(black_box(&jobs), options, threads, &go))
    });
    let (campaign, _) = quad_sim::Campaign::resolve("yaw180_seeds").expect("yaw180_seeds");
    assert_eq!(campaign.len(), jobs.len() as u64);
    let done = |_: &quad_sim::experiment::campaign::RunRow| ControlFlow::Continue(());
    g.bench_function("campaign_yaw180_seeds", |b| {
        b.iter(|| {
            let rows = campaign
                .run(0..campaign.len(), threads, &done)
                .expect("campaign");
            campaign.summarize(black_box(&rows))
        })
    });
    g.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
