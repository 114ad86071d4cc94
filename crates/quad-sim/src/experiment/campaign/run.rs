//! Running a campaign (or a shard of it) and merging shards.

use super::Campaign;
use super::draws::representative_angle;
use super::groups::Setting;
use crate::ExitStatus;
use crate::control::registry::ControllerKind;
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::batch::BatchJob;
use crate::sim::engine::{RunOptions, RunResult, SimError, initial_attitude_setpoint, run_with};
use crate::sim::external::Binder;
use crate::sim::lanes::run_external;
use crate::sim::metrics::Metrics;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::{ControlFlow, Range};
use std::sync::atomic::{AtomicBool, Ordering};

/// At most this many runs of an external controller's group go in one batch of lanes (the
/// batch's scenarios and engines are held at once: about 5 MB per 1,000 lanes).
pub const LANE_BATCH: usize = 8192;

/// Why a campaign run stopped.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// Stopped by the caller.
    #[error("cancelled")]
    Cancelled,
    /// Run ids outside the campaign.
    #[error("runs {ids:?} are outside the campaign (0..{len})")]
    Range {
        /// What was asked.
        ids: Range<u64>,
        /// How many runs there are.
        len: u64,
    },
    /// A run's scenario failed validation.
    #[error("run {run}: {source}")]
    Scenario {
        /// The run.
        run: u64,
        /// Why.
        source: ScenarioError,
    },
    /// A run could not start.
    #[error("run {run}: {source}")]
    Sim {
        /// The run.
        run: u64,
        /// Why.
        source: SimError,
    },
    /// The thread pool could not start.
    #[error("cannot start the thread pool: {0}")]
    Threads(String),
    /// The rows asked for would not fit in the memory budget ([`crate::sim::budget`]).
    #[error("{0}")]
    TooLarge(String),
    /// Shards that do not make up the campaign.
    #[error("{0}")]
    Merge(String),
}

/// One run of a campaign: its parameters and its metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Run id.
    pub run: u64,
    /// Group index.
    pub group: u32,
    /// Seed.
    pub seed: u64,
    /// Controller label.
    pub controller: String,
    /// Its law.
    pub kind: ControllerKind,
    /// The group's setting.
    pub setting: Setting,
    /// `q_e(0) = q_d(0)^-1 (x) q(0)`, `[w, x, y, z]`.
    pub initial_q_e: [f64; 4],
    /// Its angle \[deg\], in [0, 360] (above 180: `eta_e(0) < 0`).
    pub initial_error_deg: f64,
    /// `omega(0)` [rad/s], body.
    pub initial_rate_rad_s: [f64; 3],
    /// `completed`, `non_finite`.
    pub status: String,
    /// Whether the success criterion holds.
    pub success: bool,
    /// The run's metrics (`jump_times_s` left empty).
    pub metrics: Metrics,
}

/// Join shards' rows into the whole campaign's, in id order; every run exactly once.
pub fn merge(campaign: &Campaign, parts: Vec<Vec<RunRow>>) -> Result<Vec<RunRow>, CampaignError> {
    let mut rows: Vec<RunRow> = parts.into_iter().flatten().collect();
    rows.sort_by_key(|r| r.run);
    let n = campaign.len();
    if rows.len() as u64 != n || rows.iter().enumerate().any(|(i, r)| r.run != i as u64) {
        let missing = (0..n)
            .find(|&i| rows.binary_search_by_key(&i, |r| r.run).is_err())
            .map(|i| format!("run {i} is missing"));
        let dup = rows
            .windows(2)
            .find(|w| w[0].run == w[1].run)
            .map(|w| format!("run {} is there twice", w[0].run));
        return Err(CampaignError::Merge(format!(
            "the shards do not make up campaign {} ({} runs, got {}): {}",
            campaign.name(),
            n,
            rows.len(),
            dup.or(missing)
                .unwrap_or_else(|| "runs outside the campaign".into())
        )));
    }
    Ok(rows)
}

impl Campaign {
    /// Run the runs `ids` (all: `0..len()`) on `threads` threads, keeping metrics only, in
    /// id order whatever the thread count. `on_done` is called from the worker threads
    /// after each run; `Break` stops the campaign ([`CampaignError::Cancelled`]).
    pub fn run(
        &self,
        ids: Range<u64>,
        threads: usize,
        on_done: &(dyn Fn(&RunRow) -> ControlFlow<()> + Sync),
    ) -> Result<Vec<RunRow>, CampaignError> {
        if ids.end > self.len() || ids.start > ids.end {
            return Err(CampaignError::Range {
                ids,
                len: self.len(),
            });
        }
        let budget = crate::sim::budget::budget_bytes().map_err(CampaignError::TooLarge)?;
        let need = (ids.end - ids.start).saturating_mul(crate::sim::budget::CAMPAIGN_ROW_BYTES);
        if need > budget {
            return Err(CampaignError::TooLarge(format!(
                "seeds: {} runs would keep {} of rows, over the memory budget of {} (set {} to \
                 raise it); run fewer seeds, or split it into shards (Python `Campaign.shards`) \
                 run one after another",
                ids.end - ids.start,
                crate::sim::budget::human(need),
                crate::sim::budget::human(budget),
                crate::sim::budget::BUDGET_ENV
            )));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| CampaignError::Threads(e.to_string()))?;
        let stop = AtomicBool::new(false);
        let start = usize::try_from(ids.start).map_err(|_| CampaignError::Range {
            ids: ids.clone(),
            len: self.len(),
        })?;
        let end = usize::try_from(ids.end).map_err(|_| CampaignError::Range {
            ids: ids.clone(),
            len: self.len(),
        })?;
        let rows: Vec<Result<RunRow, CampaignError>> = pool.install(|| {
            (start..end)
                .into_par_iter()
                .map(|i| {
                    if stop.load(Ordering::Relaxed) {
                        return Err(CampaignError::Cancelled);
                    }
                    let row = self.run_one(i as u64, &stop)?;
                    if on_done(&row).is_break() {
                        stop.store(true, Ordering::Relaxed);
                    }
                    Ok(row)
                })
                .collect()
        });
        if stop.load(Ordering::Relaxed) {
            return Err(CampaignError::Cancelled);
        }
        rows.into_iter().collect()
    }

    /// Run one run (metrics only).
    pub fn run_one(&self, id: u64, stop: &AtomicBool) -> Result<RunRow, CampaignError> {
        let scenario = self
            .scenario(id)
            .map_err(|e| CampaignError::Scenario { run: id, source: e })?;
        let r = run_with(&scenario, 0, RunOptions { record: false }, &mut |_| {
            if stop.load(Ordering::Relaxed) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .map_err(|e| CampaignError::Sim { run: id, source: e })?;
        self.row_of(id, &scenario, r)
    }

    /// The row of run `id` (scenario `scenario`) from its result.
    fn row_of(&self, id: u64, scenario: &Scenario, r: RunResult) -> Result<RunRow, CampaignError> {
        if matches!(r.status, ExitStatus::Cancelled { .. }) {
            return Err(CampaignError::Cancelled);
        }
        let (group, seed) = self.run_key(id).ok_or(CampaignError::Range {
            ids: id..id + 1,
            len: self.len(),
        })?;
        let g = &self.groups[group];
        let q_e0 = initial_attitude_setpoint(scenario).inverse() * scenario.initial.q;
        let completed = r.status == ExitStatus::Completed;
        let mut metrics = r.metrics;
        metrics.jump_times_s = Vec::new(); // a campaign keeps counts, not times
        Ok(RunRow {
            run: id,
            group: group as u32,
            seed,
            controller: g.controller.clone(),
            kind: g.kind,
            setting: g.setting.clone(),
            initial_q_e: [q_e0.w, q_e0.i, q_e0.j, q_e0.k],
            initial_error_deg: representative_angle(&q_e0).to_degrees(),
            initial_rate_rad_s: scenario.initial.omega.into(),
            status: r.status.name().to_string(),
            success: self.success.holds(completed, &metrics),
            metrics,
        })
    }

    /// [`Campaign::run`] with the controllers `binder` binds to the campaign's external
    /// entries: the runs of their groups go as lanes ([`crate::sim::lanes`]), at most
    /// `LANE_BATCH` (8,192) runs per batch, after the built-in groups' runs. The rows are the
    /// same whatever the thread count.
    pub fn run_bound(
        &self,
        ids: Range<u64>,
        threads: usize,
        on_done: &(dyn Fn(&RunRow) -> ControlFlow<()> + Sync),
        binder: &dyn Binder,
    ) -> Result<Vec<RunRow>, CampaignError> {
        let external = |id: u64| {
            self.run_key(id)
                .is_some_and(|(g, _)| self.groups[g].kind == ControllerKind::External)
        };
        if !ids.clone().any(external) {
            return self.run(ids, threads, on_done);
        }
        if ids.end > self.len() || ids.start > ids.end {
            return Err(CampaignError::Range {
                ids,
                len: self.len(),
            });
        }
        // The built-in groups' runs, each range of them as run() runs it.
        let mut rows = Vec::new();
        let mut start = ids.start;
        while start < ids.end {
            let mut end = start;
            while end < ids.end && !external(end) {
                end += 1;
            }
            if end > start {
                rows.extend(self.run(start..end, threads, on_done)?);
            }
            start = end;
            while start < ids.end && external(start) {
                start += 1;
            }
        }
        let stop = AtomicBool::new(false);
        let ext: Vec<u64> = ids.clone().filter(|&id| external(id)).collect();
        let mut labels: Vec<&str> = self
            .groups
            .iter()
            .filter(|g| g.kind == ControllerKind::External)
            .map(|g| g.controller.as_str())
            .collect();
        labels.sort_unstable();
        labels.dedup();
        for label in labels {
            let mine: Vec<u64> = ext
                .iter()
                .copied()
                .filter(|&id| {
                    self.run_key(id)
                        .is_some_and(|(g, _)| self.groups[g].controller == label)
                })
                .collect();
            for chunk in mine.chunks(LANE_BATCH) {
                let scenarios = chunk
                    .iter()
                    .map(|&id| {
                        self.scenario(id)
                            .map_err(|e| CampaignError::Scenario { run: id, source: e })
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let results = run_lane_batch(&scenarios, label, binder, threads, &stop).map_err(
                    |source| CampaignError::Sim {
                        run: lane_of(&source).map_or(chunk[0], |lane| chunk[lane]),
                        source,
                    },
                )?;
                for ((&id, scenario), r) in chunk.iter().zip(&scenarios).zip(results) {
                    let row = self.row_of(id, scenario, r)?;
                    if on_done(&row).is_break() {
                        stop.store(true, Ordering::Relaxed);
                    }
                    rows.push(row);
                }
                if stop.load(Ordering::Relaxed) {
                    return Err(CampaignError::Cancelled);
                }
            }
        }
        rows.sort_by_key(|r| r.run);
        Ok(rows)
    }
}

/// Run one-controller campaign scenarios (the campaign's runs, each its controller 0, an
/// external entry labelled `label`) as one batch of lanes of the controller `binder` binds
/// to it, metrics only; results in the scenarios' order.
pub(super) fn run_lane_batch(
    scenarios: &[Scenario],
    label: &str,
    binder: &dyn Binder,
    threads: usize,
    stop: &AtomicBool,
) -> Result<Vec<RunResult>, SimError> {
    let jobs: Vec<BatchJob<'_>> = scenarios
        .iter()
        .map(|s| BatchJob {
            scenario: s,
            seed: s.seed(),
            controller: 0,
        })
        .collect();
    let mut controller = binder
        .bind(label)
        .ok_or_else(|| SimError::Unbound(label.to_string()))?;
    run_external(
        &jobs,
        controller.as_mut(),
        RunOptions { record: false },
        threads,
        stop,
    )
}

/// The lane an external controller's error is about, if it names one.
pub(super) fn lane_of(e: &SimError) -> Option<usize> {
    match e {
        SimError::External(crate::sim::external::ExternalError::Command { lane, .. }) => {
            Some(*lane)
        }
        _ => None,
    }
}
