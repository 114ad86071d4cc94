//! Many runs in parallel: one scenario over many seeds, many parameter sets, or both. The
//! runs are independent, so they spread over threads (work stealing, one job at a time);
//! each result lands at its job's index, so the output does not depend on the thread count.

use crate::scenario::Scenario;
use crate::sim::engine::{RunOptions, RunResult, SimError, run_with};
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// One run of a batch.
#[derive(Debug, Clone, Copy)]
pub struct BatchJob<'a> {
    /// The scenario (its own seed is replaced by `seed`).
    pub scenario: &'a Scenario,
    /// The seed of this run.
    pub seed: u64,
    /// The controller's index in the scenario.
    pub controller: usize,
}

/// The number of threads to use by default: one per core.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Run `jobs` on `threads` threads (at least 1); results in job order. `progress` is called
/// (from the worker threads) every [`crate::sim::engine::PROGRESS_EVERY_STEPS`] plant steps of
/// any run with the plant steps simulated since its last call; returning
/// `ControlFlow::Break` stops the batch: the running runs end [`ExitStatus::Cancelled`]
/// and jobs not started come back as [`SimError::Cancelled`].
///
/// [`ExitStatus::Cancelled`]: crate::ExitStatus::Cancelled
pub fn run_batch(
    jobs: &[BatchJob<'_>],
    options: RunOptions,
    threads: usize,
    progress: &(dyn Fn(u64) -> ControlFlow<()> + Sync),
) -> Vec<Result<RunResult, SimError>> {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let threads = threads.clamp(1, jobs.len().max(1));
    let mut slots: Vec<Option<Result<RunResult, SimError>>> =
        (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut out = Vec::new();
                    while !stop.load(Ordering::Relaxed) {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(job) = jobs.get(i) else { break };
                        let scenario = job.scenario.with_seed(job.seed);
                        let mut seen = 0;
                        let r = run_with(&scenario, job.controller, options, &mut |p| {
                            let flow = progress(p.steps_done - seen);
                            seen = p.steps_done;
                            if flow.is_break() {
                                stop.store(true, Ordering::Relaxed);
                            }
                            if stop.load(Ordering::Relaxed) {
                                ControlFlow::Break(())
                            } else {
                                ControlFlow::Continue(())
                            }
                        });
                        out.push((i, r));
                    }
                    out
                })
            })
            .collect();
        for w in workers {
            if let Ok(out) = w.join() {
                for (i, r) in out {
                    slots[i] = Some(r);
                }
            }
        }
    });
    slots
        .into_iter()
        .map(|s| s.unwrap_or(Err(SimError::Cancelled)))
        .collect()
}
