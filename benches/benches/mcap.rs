//! MCAP writing of a 60 s full-quadrotor run (antx_circle stretched to 60 s at 1 kHz, its
//! three controllers, every signal at every plant step) into memory: criterion group `mcap`,
//! ids `mcap/antx_circle_60s/{zstd,uncompressed}`. The runs are simulated once, outside the
//! measurement; one iteration is `hybrid_mcap::write` of them (default options: zstd
//! chunks; and the same uncompressed, to separate encoding from compression). The
//! throughput line is messages per second; bytes per simulated second are printed once.
//!
//! `cargo bench -p hybrid-benches --bench mcap`

#![allow(clippy::expect_used)] // a benchmark with a bad scenario should stop loudly

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use hybrid_benches::antx_circle;
use hybrid_mcap::{LogOptions, LogStats};
use quad_sim::{ExitStatus, RunOptions, RunResult, Scenario};
use std::hint::black_box;
use std::io::Cursor;
use std::ops::ControlFlow;
use std::time::{Duration, Instant};

const SAMPLES: usize = 10;
const DURATION_S: f64 = 60.0;

/// The log of `runs` in a buffer of `capacity` bytes.
fn write(
    scenario: &Scenario,
    runs: &[RunResult],
    options: &LogOptions,
    capacity: usize,
) -> LogStats {
    let out = Cursor::new(Vec::with_capacity(capacity));
    let (out, stats) = hybrid_mcap::write(out, scenario, "bench", runs, options, &mut |_, _| {
        ControlFlow::Continue(())
    })
    .expect("write");
    black_box(out);
    stats
}

fn mcap(c: &mut Criterion) {
    let scenario = antx_circle("60.0").expect("antx_circle");
    let start = Instant::now();
    let runs: Vec<RunResult> = (0..scenario.controllers.len())
        .map(|i| {
            quad_sim::run_with(&scenario, i, RunOptions { record: true }, &mut |_| {
                ControlFlow::Continue(())
            })
            .expect("run")
        })
        .collect();
    let simulated = start.elapsed();
    for r in &runs {
        assert_eq!(r.status, ExitStatus::Completed, "{}", r.label);
    }

    let mut g = c.benchmark_group("mcap");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(SAMPLES)
        .warm_up_time(Duration::from_millis(1));
    let cases = [
        ("zstd", LogOptions::default()),
        (
            "uncompressed",
            LogOptions {
                compression: None,
                ..LogOptions::default()
            },
        ),
    ];
    for (name, options) in cases {
        // Once outside the measurement: the size of the buffer, the message count, and the
        // time of one write, which sets the measurement time to about SAMPLES writes: one
        // write per sample (criterion's "Unable to complete 10 samples" is then expected).
        let start = Instant::now();
        let stats = write(&scenario, &runs, &options, 0);
        let once = start.elapsed();
        let run_seconds = DURATION_S * runs.len() as f64;
        eprintln!(
            "mcap/antx_circle_60s/{name}: {} messages on {} channels, {} bytes: {:.0} bytes per \
             simulated second of the scenario ({} runs), {:.0} per second of one run; one \
             write {once:.2?} ({:.2} M messages/s), simulating the {} runs with recording \
             {simulated:.2?}",
            stats.messages,
            stats.channels,
            stats.bytes,
            stats.bytes as f64 / DURATION_S,
            runs.len(),
            stats.bytes as f64 / run_seconds,
            stats.messages as f64 / once.as_secs_f64() / 1e6,
            runs.len(),
        );
        let capacity = usize::try_from(stats.bytes).expect("size") + (1 << 20);
        g.measurement_time(once.mul_f64(SAMPLES as f64 * 0.8))
            .throughput(Throughput::Elements(stats.messages));
        g.bench_function(format!("antx_circle_60s/{name}"), |b| {
            b.iter(|| write(black_box(&scenario), black_box(&runs), &options, capacity))
        });
    }
    g.finish();
}

criterion_group!(benches, mcap);
criterion_main!(benches);
