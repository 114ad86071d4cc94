//! Many vehicles per call: lanes of one scenario stepped in lockstep
//! (`quad_sim::sim::lanes`, `quad_sim::sim::env::VecEnv`), criterion group `lanes`.
//!
//! | id | one iteration |
//! |---|---|
//! | `lanes/<scenario>/own/<N>` | one rate-loop tick of N lanes of the scenario's hybrid law (built in), 2 threads |
//! | `lanes/<scenario>/env/<N>` | one `VecEnv::step` of N lanes, zero moments from outside, 2 threads |
//! | `lanes/<scenario>/run/1` | the same tick of one engine alone (`Engine::advance_to_control` + `apply_own`) |
//!
//! The throughput line is vehicle plant-steps per second (N times the plant steps of a
//! tick). Before the measurements the bench prints the heap one lane holds (a counting
//! allocator: the engines of 1,024 lanes, divided) and that a thousand episodes of
//! autoreset do not grow it.
//!
//! `cargo bench -p hybrid-benches --bench lanes`

#![allow(clippy::expect_used)] // a benchmark with a bad scenario should stop loudly
#![allow(unsafe_code)] // the counting global allocator

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use hybrid_benches::bundled;
use quad_sim::Scenario;
use quad_sim::sim::engine::{Engine, RunOptions};
use quad_sim::sim::env::{EnvConfig, StepOut, VecEnv};
use quad_sim::sim::lanes::Lanes;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Bytes live on the heap (all threads).
static LIVE: AtomicUsize = AtomicUsize::new(0);

struct Counting;

// SAFETY: forwards to the system allocator, counting the bytes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's layout, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's pointer and layout, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

const SIZES: [usize; 4] = [1, 64, 1024, 8192];

/// The bundled scenario with an external entry `agent` at level moments, an hour long (an
/// engine that ends within a measurement is reset there).
fn scenario(name: &str) -> Scenario {
    bundled(name)
        .expect("a bundled scenario")
        .with_overrides([("duration_s", toml::Value::Float(3600.0))], "bench")
        .expect("a long run")
        .with_external("agent", quad_sim::control::registry::ExternalLevel::Moments)
        .expect("an external entry")
}

fn hybrid_index(s: &Scenario) -> usize {
    s.controllers
        .iter()
        .position(|c| c.label == "hybrid")
        .expect("a hybrid controller")
}

fn pool() -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool")
}

fn memory(name: &str) {
    let s = scenario(name);
    let n = 1024;
    let before = LIVE.load(Ordering::Relaxed);
    let mut env = VecEnv::new(s, n, EnvConfig::new("agent"), 1).expect("env");
    let held = LIVE.load(Ordering::Relaxed) - before;
    let mut obs = vec![0.0; n * env.observation_width()];
    let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
    let actions = vec![0.0; n * env.action_width()];
    let mut grown = 0isize;
    for episode in 0..1000u64 {
        let at = LIVE.load(Ordering::Relaxed) as isize;
        env.reset(episode, &mut obs).expect("reset");
        for _ in 0..3 {
            env.step(
                &actions,
                StepOut {
                    observations: &mut obs,
                    rewards: &mut r,
                    terminated: &mut te,
                    truncated: &mut tr,
                },
            )
            .expect("step");
        }
        if episode > 0 {
            grown += LIVE.load(Ordering::Relaxed) as isize - at;
        }
    }
    println!(
        "lanes/{name}: {:.0} bytes of heap per lane (VecEnv of {n}); over 999 more episodes the heap grew by {grown} bytes",
        held as f64 / n as f64
    );
}

fn bench(c: &mut Criterion) {
    let pool = pool();
    let mut g = c.benchmark_group("lanes");
    g.measurement_time(Duration::from_secs(3));
    g.sample_size(20);
    for name in ["yaw180_noise", "antx_circle"] {
        memory(name);
        let s = scenario(name);
        let per_tick = u64::from(s.timing.rate_divider);
        let index = hybrid_index(&s);
        {
            let mut engine = Engine::new(&s, index, RunOptions { record: false }).expect("engine");
            g.throughput(Throughput::Elements(per_tick));
            g.bench_function(BenchmarkId::new(format!("{name}/run"), 1), |b| {
                b.iter(|| {
                    if !engine.advance_to_control() {
                        engine.reset(0).expect("reset");
                        engine.advance_to_control();
                    }
                    engine.apply_own();
                })
            });
        }
        for n in SIZES {
            let engines = (0..n)
                .map(|i| {
                    Engine::with_seed(&s, index, i as u64, RunOptions { record: false })
                        .expect("engine")
                })
                .collect();
            let mut lanes = Lanes::new(engines);
            g.throughput(Throughput::Elements(per_tick * n as u64));
            g.bench_function(BenchmarkId::new(format!("{name}/own"), n), |b| {
                b.iter(|| {
                    if lanes.step_own(Some(&pool)) < n {
                        for e in lanes
                            .engines_mut()
                            .iter_mut()
                            .filter(|e| e.status().is_some())
                        {
                            e.reset(0).expect("reset");
                        }
                    }
                })
            });
            let mut env = VecEnv::new(s.clone(), n, EnvConfig::new("agent"), 2).expect("env");
            let mut obs = vec![0.0; n * env.observation_width()];
            let (mut r, mut te, mut tr) = (vec![0.0; n], vec![false; n], vec![false; n]);
            let actions = vec![0.0; n * env.action_width()];
            g.bench_function(BenchmarkId::new(format!("{name}/env"), n), |b| {
                b.iter(|| {
                    env.step(
                        &actions,
                        StepOut {
                            observations: &mut obs,
                            rewards: &mut r,
                            terminated: &mut te,
                            truncated: &mut tr,
                        },
                    )
                    .expect("step")
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
