//! MCAP logs of a full-quadrotor run (antx_circle stretched to 60 s at 1 kHz, its three
//! controllers, the default log: each value at its own rate, the truth at 100 Hz):
//! criterion group `mcap`.
//!
//! - `mcap/antx_circle_60s/write/{protobuf_zstd,protobuf_lz4,protobuf_none,json_zstd}`: one
//!   iteration is `hybrid_mcap::write` of the recorded runs into memory (the runs are
//!   simulated once, outside the measurement); the throughput line is messages per second,
//!   and the bytes per simulated second are printed once per case.
//! - `mcap/antx_circle_20s/job/{no_log,log}`: the job of `hybrid run antx_circle` without its
//!   process start: `no_log` runs the three controllers on two threads keeping no record
//!   (what `--no-log` does), `log` runs them and writes their log file as they run (the
//!   default: protobuf, zstd, fsync and rename included) into a temporary directory.
//!
//! `cargo bench -p hybrid-benches --bench mcap`

#![allow(clippy::expect_used)] // a benchmark with a bad scenario should stop loudly

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use hybrid_benches::antx_circle;
use hybrid_mcap::{Compression, LogFormat, LogOptions, LogStats};
use quad_sim::sim::batch::{BatchJob, run_batch};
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

fn options(format: LogFormat, compression: Option<Compression>) -> LogOptions {
    LogOptions {
        format,
        compression,
        ..LogOptions::default()
    }
}

fn write_recorded(c: &mut Criterion) {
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
        (
            "protobuf_zstd",
            options(LogFormat::Protobuf, Some(Compression::Zstd)),
        ),
        (
            "protobuf_lz4",
            options(LogFormat::Protobuf, Some(Compression::Lz4)),
        ),
        ("protobuf_none", options(LogFormat::Protobuf, None)),
        (
            "json_zstd",
            options(LogFormat::Json, Some(Compression::Zstd)),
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
            "mcap/antx_circle_60s/write/{name}: {} messages on {} channels, {} bytes: {:.3} MB \
             per simulated second of the scenario ({} runs), {:.0} bytes per second of one \
             run; one write {once:.2?} ({:.2} M messages/s), simulating the {} runs with \
             recording {simulated:.2?}",
            stats.messages,
            stats.channels,
            stats.bytes,
            stats.bytes as f64 / DURATION_S / 1e6,
            runs.len(),
            stats.bytes as f64 / run_seconds,
            stats.messages as f64 / once.as_secs_f64() / 1e6,
            runs.len(),
        );
        let capacity = usize::try_from(stats.bytes).expect("size") + (1 << 20);
        g.measurement_time(once.mul_f64(SAMPLES as f64 * 0.8))
            .throughput(Throughput::Elements(stats.messages));
        g.bench_function(format!("antx_circle_60s/write/{name}"), |b| {
            b.iter(|| write(black_box(&scenario), black_box(&runs), &options, capacity))
        });
    }
    g.finish();
}

fn job(c: &mut Criterion) {
    let scenario = antx_circle("20.0").expect("antx_circle");
    let indices: Vec<usize> = (0..scenario.controllers.len()).collect();
    let dir = tempfile::tempdir().expect("temporary directory");
    let path = dir.path().join("antx_circle.mcap");
    let mut g = c.benchmark_group("mcap");
    g.sample_size(SAMPLES);
    g.bench_function("antx_circle_20s/job/no_log", |b| {
        b.iter(|| {
            let jobs: Vec<BatchJob<'_>> = indices
                .iter()
                .map(|&controller| BatchJob {
                    scenario: &scenario,
                    seed: scenario.seed(),
                    controller,
                })
                .collect();
            let runs = run_batch(&jobs, RunOptions { record: false }, 2, &|_| {
                ControlFlow::Continue(())
            });
            black_box(runs)
        })
    });
    g.bench_function("antx_circle_20s/job/log", |b| {
        b.iter(|| {
            let written = hybrid_mcap::run_and_write_file(
                &path,
                &scenario,
                "bench",
                &indices,
                &LogOptions::default(),
                &mut |_, _| ControlFlow::Continue(()),
            )
            .expect("log");
            black_box(written)
        })
    });
    g.finish();
}

criterion_group!(benches, write_recorded, job);
criterion_main!(benches);
