//! Many vehicles per call: N engines ([`Engine`]) of one scenario stepped in lockstep as
//! lanes, tick by tick, their observations and commands in contiguous row-major arrays,
//! the lanes spread over a thread pool between two calls of the controller. A single run
//! is one lane of the same code.
//!
//! Each round: every lane still running advances to its next rate-loop tick (in
//! parallel) and writes its observation row; the controller gives every lane's command
//! in one call; every lane applies its own (in parallel) and finishes that plant step.
//! Lanes whose runs have ended stay in the arrays, inactive. Nothing is allocated per
//! round.

use crate::control::external::BadCommand;
use crate::control::registry::{ControllerKind, ExternalLevel};
use crate::scenario::Scenario;
use crate::sim::batch::BatchJob;
use crate::sim::engine::{Engine, ExitStatus, Observation, RunOptions, RunResult, SimError};
use crate::sim::external::{Binder, ExternalController, ExternalError, LaneInfo, Observations};
use rayon::prelude::*;
use std::borrow::Borrow;
use std::sync::atomic::{AtomicBool, Ordering};

/// Below this many lanes per thread a round runs on the calling thread (the pool's
/// hand-off would cost more than the lanes).
pub const MIN_LANES_PER_THREAD: usize = 32;

/// N engines stepped in lockstep.
pub struct Lanes<S: Borrow<Scenario>> {
    engines: Vec<Engine<S>>,
    active: Vec<bool>,
}

impl<S: Borrow<Scenario> + Send> Lanes<S> {
    /// Lanes of these engines.
    pub fn new(engines: Vec<Engine<S>>) -> Self {
        let active = vec![false; engines.len()];
        Self { engines, active }
    }

    /// The number of lanes.
    pub fn len(&self) -> usize {
        self.engines.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.engines.is_empty()
    }

    /// The engines.
    pub fn engines(&self) -> &[Engine<S>] {
        &self.engines
    }

    /// The engines, to reset some.
    pub fn engines_mut(&mut self) -> &mut [Engine<S>] {
        &mut self.engines
    }

    /// Whether lane `i` waits at a tick (after [`Lanes::advance`]).
    pub fn active(&self) -> &[bool] {
        &self.active
    }

    /// Take the engines back.
    pub fn into_engines(self) -> Vec<Engine<S>> {
        self.engines
    }

    /// Every lane advances to its next rate-loop tick and writes its observation row into
    /// `observations` (`len() x Observation::WIDTH`; a lane that has ended keeps its row).
    /// Returns how many lanes wait for a command.
    pub fn advance(&mut self, observations: &mut [f64], pool: Option<&rayon::ThreadPool>) -> usize {
        let work = |(engine, (row, active)): (&mut Engine<S>, (&mut [f64], &mut bool))| {
            *active = engine.advance_to_control();
            if *active {
                engine.observation().write(row);
            }
        };
        let rows = observations.chunks_mut(Observation::WIDTH);
        match pool {
            Some(pool) if self.engines.len() >= 2 * MIN_LANES_PER_THREAD => pool.install(|| {
                self.engines
                    .par_iter_mut()
                    .zip(
                        observations
                            .par_chunks_mut(Observation::WIDTH)
                            .zip(self.active.par_iter_mut()),
                    )
                    .with_min_len(MIN_LANES_PER_THREAD)
                    .for_each(work)
            }),
            _ => self
                .engines
                .iter_mut()
                .zip(rows.zip(self.active.iter_mut()))
                .for_each(work),
        }
        self.active.iter().filter(|a| **a).count()
    }

    /// Every lane runs its own (built-in) controller to its next rate-loop tick: one tick
    /// of every lane, in parallel; returns how many lanes are still running. What the
    /// benchmarks step to compare the lanes with single runs.
    pub fn step_own(&mut self, pool: Option<&rayon::ThreadPool>) -> usize {
        let work = |engine: &mut Engine<S>| {
            if engine.advance_to_control() {
                engine.apply_own();
            }
        };
        match pool {
            Some(pool) if self.engines.len() >= 2 * MIN_LANES_PER_THREAD => pool.install(|| {
                self.engines
                    .par_iter_mut()
                    .with_min_len(MIN_LANES_PER_THREAD)
                    .for_each(work)
            }),
            _ => self.engines.iter_mut().for_each(work),
        }
        self.engines.iter().filter(|e| e.status().is_none()).count()
    }

    /// Every active lane applies its command (`width` values per lane, row-major) and
    /// finishes that plant step. A bad command is returned with its lane and the tick's
    /// time, and the round is not to be continued: which of the other lanes have stepped
    /// depends on the threads (the batch ends with the error, as [`run_external`] does).
    pub fn apply(
        &mut self,
        commands: &[f64],
        width: usize,
        pool: Option<&rayon::ThreadPool>,
    ) -> Result<(), (usize, f64, BadCommand)> {
        type Lane<'l, S> = (usize, (&'l mut Engine<S>, (&'l [f64], &'l bool)));
        let work = |(i, (engine, (cmd, active))): Lane<'_, S>| {
            if !*active {
                return Ok(());
            }
            let t = engine.time();
            engine.apply(cmd).map_err(|e| (i, t, e))
        };
        let results: Result<(), _> = match pool {
            Some(pool) if self.engines.len() >= 2 * MIN_LANES_PER_THREAD => pool.install(|| {
                self.engines
                    .par_iter_mut()
                    .zip(commands.par_chunks(width).zip(self.active.par_iter()))
                    .enumerate()
                    .with_min_len(MIN_LANES_PER_THREAD)
                    .try_for_each(work)
            }),
            _ => self
                .engines
                .iter_mut()
                .zip(commands.chunks(width).zip(self.active.iter()))
                .enumerate()
                .try_for_each(work),
        };
        results
    }
}

/// Run `jobs` (each an external controller's entry of its scenario, all at one level) as
/// lanes driven by `controller`, on `threads` threads; results in job order. `stop` ends
/// every run at its next tick ([`ExitStatus::Cancelled`]). A failure of the controller
/// or a bad command ends the whole batch with that error (no partial results).
pub fn run_external(
    jobs: &[BatchJob<'_>],
    controller: &mut dyn ExternalController,
    options: RunOptions,
    threads: usize,
    stop: &AtomicBool,
) -> Result<Vec<RunResult>, SimError> {
    let Some(first) = jobs.first() else {
        return Ok(Vec::new());
    };
    fn setup_of<'s>(
        j: &BatchJob<'s>,
    ) -> Result<&'s crate::control::registry::ControllerSetup, SimError> {
        j.scenario
            .controllers
            .get(j.controller)
            .ok_or_else(|| SimError::UnknownController(j.controller.to_string()))
    }
    let head = setup_of(first)?;
    let label = head.label.clone();
    let level = level_of(head.kind, &head.config)
        .ok_or_else(|| ExternalError::Batch(format!("controller `{label}` is not external")))?;
    for j in jobs {
        let s = setup_of(j)?;
        if level_of(s.kind, &s.config) != Some(level) {
            return Err(ExternalError::Batch(format!(
                "one batch of lanes takes one external controller at one level: `{label}` \
                 ({level}) and `{}` ({})",
                s.label, s.kind
            ))
            .into());
        }
    }
    if options.record {
        // every lane's record at once (the lanes are of one scenario, durations alike)
        let longest = jobs
            .iter()
            .max_by_key(|j| j.scenario.timing.steps)
            .map_or(first.scenario, |j| j.scenario);
        crate::sim::budget::check_records(longest, jobs.len()).map_err(SimError::TooLarge)?;
    }
    let engines = jobs
        .iter()
        .map(|j| Engine::with_seed(j.scenario, j.controller, j.seed, options))
        .collect::<Result<Vec<_>, _>>()?;
    let n = engines.len();
    let seeds: Vec<u64> = jobs.iter().map(|j| j.seed).collect();
    let rate_dt: Vec<f64> = jobs.iter().map(|j| j.scenario.timing.rate_dt()).collect();
    controller.reset(&LaneInfo {
        label: &label,
        level,
        seeds: &seeds,
        rate_dt: &rate_dt,
    })?;
    let pool = match threads.clamp(1, n.div_ceil(MIN_LANES_PER_THREAD)) {
        1 => None,
        t => rayon::ThreadPoolBuilder::new().num_threads(t).build().ok(),
    };
    let mut lanes = Lanes::new(engines);
    let width = level.width();
    let mut observations = vec![0.0; n * Observation::WIDTH];
    let mut cancelled = false;
    let mut tick = 0u64;
    loop {
        if stop.load(Ordering::Relaxed) {
            cancelled = true;
            break;
        }
        if lanes.advance(&mut observations, pool.as_ref()) == 0 {
            break;
        }
        let commands = controller.step(&Observations {
            values: &observations,
            active: lanes.active(),
            tick,
        })?;
        if commands.len() != n * width {
            return Err(ExternalError::Shape {
                label,
                tick,
                got: commands.len(),
                expected: n * width,
                lanes: n,
                width,
                level,
            }
            .into());
        }
        lanes
            .apply(commands, width, pool.as_ref())
            .map_err(|(lane, t_s, e)| ExternalError::Command {
                label: label.clone(),
                lane,
                tick,
                t_s,
                field: e.field.to_string(),
                reason: e.reason,
            })?;
        tick += 1;
    }
    Ok(lanes
        .into_engines()
        .into_iter()
        .map(|e| {
            let status = match e.status() {
                Some(s) => s,
                None if cancelled => ExitStatus::Cancelled {
                    t: e.truth().t.max(0.0),
                },
                None => ExitStatus::Completed,
            };
            e.finish(status)
        })
        .collect())
}

/// The level of an external controller's config, `None` for a built-in law.
pub fn level_of(
    kind: ControllerKind,
    config: &crate::control::registry::ControllerConfig,
) -> Option<ExternalLevel> {
    match (kind, config) {
        (ControllerKind::External, crate::control::registry::ControllerConfig::External(e)) => {
            Some(e.level)
        }
        _ => None,
    }
}

/// Run `jobs` (built-in laws and external entries mixed), each external entry's jobs as
/// one batch of lanes driven by the controller `binder` binds to its label, the built-in
/// ones as [`crate::sim::batch::run_batch`] runs them; results in job order. A job of an
/// external entry nothing is bound to gives [`SimError::Unbound`]; a failure of an
/// external controller ends its batch (its jobs all give that error) and the other jobs
/// still run.
pub fn run_jobs(
    jobs: &[BatchJob<'_>],
    binder: &dyn Binder,
    options: RunOptions,
    threads: usize,
    stop: &AtomicBool,
) -> Vec<Result<RunResult, SimError>> {
    let label_of = |j: &BatchJob<'_>| {
        j.scenario
            .controllers
            .get(j.controller)
            .filter(|c| c.kind == ControllerKind::External)
            .map(|c| c.label.clone())
    };
    let mut out: Vec<Option<Result<RunResult, SimError>>> = (0..jobs.len()).map(|_| None).collect();
    let own: Vec<usize> = (0..jobs.len())
        .filter(|&i| label_of(&jobs[i]).is_none())
        .collect();
    let own_jobs: Vec<BatchJob<'_>> = own.iter().map(|&i| jobs[i]).collect();
    let results = crate::sim::batch::run_batch(&own_jobs, options, threads, &|_| {
        if stop.load(Ordering::Relaxed) {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    });
    for (i, r) in own.into_iter().zip(results) {
        out[i] = Some(r);
    }
    let mut labels: Vec<String> = jobs.iter().filter_map(label_of).collect();
    labels.sort();
    labels.dedup();
    for label in labels {
        let mine: Vec<usize> = (0..jobs.len())
            .filter(|&i| label_of(&jobs[i]).as_deref() == Some(label.as_str()))
            .collect();
        let Some(mut controller) = binder.bind(&label) else {
            for i in mine {
                out[i] = Some(Err(SimError::Unbound(label.clone())));
            }
            continue;
        };
        let batch: Vec<BatchJob<'_>> = mine.iter().map(|&i| jobs[i]).collect();
        match run_external(&batch, controller.as_mut(), options, threads, stop) {
            Ok(runs) => {
                for (i, r) in mine.into_iter().zip(runs) {
                    out[i] = Some(Ok(r));
                }
            }
            Err(e) => {
                for i in mine {
                    out[i] = Some(Err(e.clone()));
                }
            }
        }
    }
    out.into_iter()
        .map(|r| r.unwrap_or(Err(SimError::Cancelled)))
        .collect()
}
