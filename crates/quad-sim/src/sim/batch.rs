//! Many runs in parallel: one scenario over many seeds, many parameter sets, or both. The
//! runs are independent, so they spread over a rayon pool of the requested size (work
//! stealing); each result lands at its job's index, so the output does not depend on the
//! thread count.

use crate::scenario::Scenario;
use crate::sim::engine::{RunOptions, RunResult, SimError, run_with};
use rayon::prelude::*;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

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

/// Run `jobs` on `threads` threads (at least 1, at most one per job); results in job order.
/// `progress` is called (from the worker threads) every
/// [`crate::sim::engine::PROGRESS_EVERY_STEPS`] plant steps of any run with the plant steps
/// simulated since its last call; returning `ControlFlow::Break` stops the batch: the
/// running runs end [`ExitStatus::Cancelled`] and jobs not started come back as
/// [`SimError::Cancelled`]. Should the thread pool not start, the jobs run one after the
/// other on the calling thread.
///
/// [`ExitStatus::Cancelled`]: crate::ExitStatus::Cancelled
pub fn run_batch(
    jobs: &[BatchJob<'_>],
    options: RunOptions,
    threads: usize,
    progress: &(dyn Fn(u64) -> ControlFlow<()> + Sync),
) -> Vec<Result<RunResult, SimError>> {
    let stop = AtomicBool::new(false);
    let run = |job: &BatchJob<'_>| run_job(job, options, progress, &stop);
    let threads = threads.clamp(1, jobs.len().max(1));
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| jobs.par_iter().map(run).collect()),
        Err(_) => jobs.iter().map(run).collect(),
    }
}

/// One job, unless the batch is stopped: [`SimError::Cancelled`] if it was before the job
/// started; a `Break` of `progress`, here or in another job, cancels the run.
fn run_job(
    job: &BatchJob<'_>,
    options: RunOptions,
    progress: &(dyn Fn(u64) -> ControlFlow<()> + Sync),
    stop: &AtomicBool,
) -> Result<RunResult, SimError> {
    if stop.load(Ordering::Relaxed) {
        return Err(SimError::Cancelled);
    }
    let scenario = job.scenario.with_seed(job.seed);
    let mut seen = 0;
    run_with(&scenario, job.controller, options, &mut |p| {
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
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ExitStatus;

    /// 2 s at the default 1 kHz: progress after 1024 steps.
    fn scenario() -> Scenario {
        let text = r#"
            name = "batch"
            duration_s = 2.0
            [plant]
            kind = "antx_attitude"
            [reference]
            kind = "hold"
            attitude_euler_deg = [0, 0, 90]
            [noise.attitude]
            kind = "gaussian"
            sigma = 0.01
            [[controllers]]
            kind = "baseline"
            [[controllers]]
            kind = "hybrid"
            delta = 0.11
        "#;
        Scenario::from_toml(text).unwrap()
    }

    fn jobs(scenario: &Scenario) -> Vec<BatchJob<'_>> {
        (0..5)
            .map(|i| BatchJob {
                scenario,
                seed: 10 + i / 2,
                controller: (i % 2) as usize,
            })
            .collect()
    }

    #[test]
    fn results_are_in_job_order_whatever_the_thread_count() {
        let s = scenario();
        let jobs = jobs(&s);
        let go = |_| ControlFlow::Continue(());
        let metrics = |threads| -> Vec<_> {
            run_batch(&jobs, RunOptions { record: false }, threads, &go)
                .into_iter()
                .map(|r| match r {
                    Ok(r) => (r.label, r.status, r.metrics.final_att_err_deg.to_bits()),
                    Err(e) => panic!("{e}"),
                })
                .collect()
        };
        let one = metrics(1);
        for (i, (label, status, _)) in one.iter().enumerate() {
            assert_eq!(*label, s.controllers[i % 2].label);
            assert_eq!(*status, ExitStatus::Completed);
        }
        assert_eq!(metrics(3), one);
        assert_eq!(metrics(0), one);
    }

    #[test]
    fn a_break_cancels_the_running_run_and_the_jobs_not_started() {
        let s = scenario();
        let jobs = jobs(&s);
        let stop = |_| ControlFlow::Break(());
        let results = run_batch(&jobs, RunOptions { record: false }, 1, &stop);
        assert_eq!(results.len(), jobs.len());
        assert!(matches!(
            &results[0],
            Ok(r) if matches!(r.status, ExitStatus::Cancelled { .. })
        ));
        for r in &results[1..] {
            assert!(matches!(r, Err(SimError::Cancelled)));
        }
    }
}
