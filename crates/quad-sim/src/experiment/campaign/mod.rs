//! Robustness campaigns: one scenario run many times over seeds, initial attitudes, initial
//! rates, noise and `delta`, with statistics per controller and setting.
//!
//! A campaign file names a scenario and says what varies:
//!
//! ```toml
//! name = "noise_sweep"
//! description = "Success against noise level, baseline vs hybrid"
//! scenario = "yaw180_noise"  # a file (relative to this one), a bundled name, or a [scenario] table
//! seeds = 200                # seeds first_seed .. first_seed + seeds - 1
//! first_seed = 0
//! controllers = ["baseline", "hybrid"]   # labels of the scenario's controllers; default all
//!
//! [overrides]                # dotted paths into the scenario, applied before anything else
//! duration_s = 4.0
//!
//! [success]                  # within `within_deg` of the setpoint from `by_s` to the end
//! within_deg = 10            # 5 or 10 (the bands the metrics keep)
//! by_s = 3.0                 # default: the scenario's duration
//!
//! [initial_attitude]         # the initial error q_e(0) = q_d(0)^-1 (x) q(0); each optional
//! kind = "error_band"        # uniform | error_band | yaw_grid
//! min_error_deg = 150        # error_band: angle of q_e(0) in [min, max], 0..360 deg
//! max_error_deg = 180
//!
//! [initial_rate]
//! norm_rad_s = [0, 1, 2]     # |omega(0)|, direction uniform per seed
//!
//! [noise]                    # replaces [noise.attitude] of the scenario
//! kind = "uniform"           # or a list: ["uniform", "gaussian"]
//! level = { from = 0.0, to = 0.1, count = 11 }   # sigma, or alpha for adversarial
//!
//! # delta = { from = 0.0, to = 1.2, count = 13 }  # the laws that have a delta
//! ```
//!
//! Every sweep (`noise.kind`, `noise.level`, `delta`, `initial_attitude.yaw_error_deg`,
//! `initial_rate.norm_rad_s`) takes a number, a list, or `{ from, to, count }` (`count`
//! evenly spaced values, both ends included). The settings are their Cartesian product; a
//! setting that does not apply to a controller (a `delta` for the baseline) is run once for
//! it, not once per value. Each (controller, setting) is a **group**; each group runs every
//! seed.
//!
//! **Random draws.** The initial attitude and the initial rate direction are drawn per seed
//! from their own ChaCha8 streams of that seed (the sensor noise uses stream 0), so every
//! controller and every setting starts from the same draws for the same seed (common random
//! numbers: comparisons are paired), and the numbers depend on nothing else: not the thread
//! count, not the shard. `uniform`: `q_e(0)` uniform on S^3 (four normalized Gaussians), so
//! both signs of `eta_e(0)` occur, as they do for a quaternion estimate. `error_band`: angle
//! uniform in `[min, max]` (angles above 180 deg are the representatives with `eta_e(0) < 0`),
//! axis uniform on the sphere. `yaw_grid`: `q_e(0)` a rotation about body z by each listed
//! angle (a sweep, not a draw).
//!
//! **Runs.** Run `id` is `group * seeds + k` for seed `first_seed + k`. [`Campaign::scenario`]
//! gives run `id` as a plain one-controller scenario: run alone (`hybrid run`), it gives the
//! same metrics, bit for bit (same build, same platform: the draws and the simulation use
//! the platform's `sin`, `cos`, `exp` and `ln`), which is how a failed run is replayed.
//!
//! **Code.** In reading order: the campaign file as written (`file`), its validation
//! (`load`: the scenario, the overrides, the file's own fields), the sweeps expanded into
//! settings (`sweeps`) and groups (`groups`), the per-seed draws and run `id` as a scenario
//! (`draws`), running and merging shards (`run`), the statistics per group (`stats`) and the
//! tables (`columns`). Everything public is re-exported here.

mod columns;
mod draws;
mod file;
mod groups;
mod load;
mod margins;
mod run;
mod stats;
mod sweeps;

pub use crate::sim::metrics::MetricValue;
pub use columns::{
    Column, ColumnValues, FAILED_SEEDS_LISTED, columns, metric_columns, summary_columns,
};
pub use draws::representative_angle;
pub use file::{
    CampaignFile, InitialAttitudeKind, InitialAttitudeSpec, InitialRateSpec, MarginSpec,
    NoiseSweepSpec, OneOrMany, RangeSpec, ScenarioRef, SuccessSpec, ValuesSpec,
};
pub use groups::{Group, Setting};
pub use margins::{
    Bracket, MarginFamily, MarginResult, MarginSummary, SeedMargin, margin_cell, margin_columns,
    margin_table,
};
pub use run::{CampaignError, RunRow, merge};
pub use stats::{GroupSummary, quantile};
pub use sweeps::SweptParameters;

use crate::experiment::bundled;
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::metrics::Metrics;
use draws::AttitudeDraw;
use load::invalid;
use serde::Serialize;
use std::ops::Range;

/// A run "went the long way round" when its attitude error rose by more than this above
/// the initial error \[deg\] (noise alone moves it by a few degrees). From an initial error
/// `e`, the long way is `360 - 2 e` deg more rotation than the short one and raises the
/// error by `180 - e`: a rise above 10 deg means at least 20 deg of extra rotation, and
/// starts within 10 deg of 180 deg, where both ways are within 20 deg of each other, never
/// count.
pub const LONG_WAY_RISE_DEG: f64 = 10.0;

/// At most this many (controller, setting) groups per campaign.
pub const MAX_GROUPS: u64 = 100_000;

/// At most this many runs per campaign (their rows are kept in memory).
pub const MAX_RUNS: u64 = 10_000_000;

/// The ChaCha8 stream of a seed the initial attitude is drawn from.
pub const ATTITUDE_STREAM: u64 = 1;
/// The ChaCha8 stream of a seed the initial rate direction is drawn from.
pub const RATE_STREAM: u64 = 2;

#[derive(Debug)]
struct Problem {
    field: String,
    reason: String,
}

fn problem(field: impl Into<String>, reason: impl std::fmt::Display) -> Problem {
    Problem {
        field: field.into(),
        reason: reason.to_string(),
    }
}

/// The success criterion in force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SuccessCriterion {
    /// Band \[deg\] (5 or 10).
    pub within_deg: f64,
    /// Latest settling time \[s\].
    pub by_s: f64,
    /// Quadrotor: the largest position error after the transient \[m\], if checked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position_within_m: Option<f64>,
}

impl SuccessCriterion {
    /// Whether a run with this status and these metrics succeeded.
    pub fn holds(&self, completed: bool, m: &Metrics) -> bool {
        completed
            && self.settle_time(m).is_some_and(|t| t <= self.by_s)
            && self
                .position_within_m
                .is_none_or(|x| m.pos_err_max_m.is_some_and(|e| e <= x))
    }

    /// The run's settling time into the band \[s\]: `None` if it ends outside.
    pub fn settle_time(&self, m: &Metrics) -> Option<f64> {
        if self.within_deg == 5.0 {
            m.settle_time_5deg_s
        } else {
            m.settle_time_10deg_s
        }
    }

    /// One line for tables: `within 10 deg from 2.5 s to the end`.
    pub fn describe(&self) -> String {
        let position = self
            .position_within_m
            .map(|x| format!(", position within {x} m after the transient"))
            .unwrap_or_default();
        format!(
            "within {} deg of the setpoint from {} s to the end{position}",
            self.within_deg, self.by_s
        )
    }
}

/// A validated campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The file as given.
    pub file: CampaignFile,
    /// The scenario after the overrides (all its controllers).
    pub base: Scenario,
    /// Where the scenario came from (`the/path.toml`, `bundled:NAME` or `inline`).
    pub scenario_source: String,
    /// The groups, in run order: settings in sweep order (noise kind, noise level, delta,
    /// yaw error, rate norm, the last varying fastest), controllers in the given order
    /// within each.
    pub groups: Vec<Group>,
    /// What is swept.
    pub swept: SweptParameters,
    /// The success criterion.
    pub success: SuccessCriterion,
    /// The margin searches of `[[margins]]`, validated (empty: none).
    pub margins: Vec<MarginFamily>,
    /// The name errors give the file (a path, `scenarios/campaigns/NAME.toml (bundled)`,
    /// `<string>`).
    pub origin: String,
    attitude: AttitudeDraw,
    /// The self-contained text ([`Campaign::to_toml`]), written at validation.
    text: String,
}

impl Campaign {
    /// The bundled campaign or a campaign file, named the way users name one.
    pub fn resolve(arg: &str) -> Result<(Self, String), ScenarioError> {
        bundled::resolve_with(arg, "campaign", |p| Self::load(p), bundled::campaign)
    }

    /// The same campaign with `seeds` seeds per group, validated again (errors name the
    /// campaign's file and `seeds`). Run ids depend on the seed count.
    pub fn with_seeds(&self, seeds: u64) -> Result<Self, ScenarioError> {
        let mut model = self.file.clone();
        model.seeds = seeds;
        Self::build(
            model,
            self.base.clone(),
            self.scenario_source.clone(),
            &self.origin,
        )
        .map_err(invalid(&self.origin))
    }

    /// The campaign with an external controller labelled `label` at `level` in its
    /// scenario ([`Scenario::with_external`]) and among its controllers, validated again
    /// (its groups follow the scenario's controllers; run ids change when it is new).
    pub fn with_external(
        &self,
        label: &str,
        level: crate::control::registry::ExternalLevel,
    ) -> Result<Self, ScenarioError> {
        let base = self.base.with_external(label, level)?;
        let mut model = self.file.clone();
        if let Some(list) = model.controllers.as_mut()
            && !list.iter().any(|l| l == label)
        {
            list.push(label.to_string());
        }
        model.scenario = ScenarioRef::Inline(Box::new(base.file.clone()));
        Self::build(model, base, self.scenario_source.clone(), &self.origin)
            .map_err(invalid(&self.origin))
    }

    /// The campaign's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// Seeds per group.
    pub fn seeds(&self) -> u64 {
        self.file.seeds
    }

    /// Number of runs: groups times seeds.
    pub fn len(&self) -> u64 {
        self.groups.len() as u64 * self.file.seeds
    }

    /// Whether there is no run (never, for a validated campaign).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The run ids of group `g` (empty if there is no such group).
    pub fn group_runs(&self, g: usize) -> Range<u64> {
        if g >= self.groups.len() {
            return 0..0;
        }
        let n = self.file.seeds;
        g as u64 * n..(g as u64 + 1) * n
    }

    /// Group and seed of run `id`.
    pub fn run_key(&self, id: u64) -> Option<(usize, u64)> {
        (id < self.len()).then(|| {
            let n = self.file.seeds;
            ((id / n) as usize, self.file.first_seed + id % n)
        })
    }

    /// The campaign as a self-contained file: the scenario inline (overrides applied), so
    /// the text alone reproduces every run on any machine with the same build and platform
    /// (what shards carry).
    pub fn to_toml(&self) -> String {
        self.text.clone()
    }

    /// The runs split into `n` contiguous shards of nearly equal size (fewer when there
    /// are fewer runs); [`Campaign::run`] on each, merged by [`merge`], equals one run of
    /// the whole campaign.
    pub fn shards(&self, n: u64) -> Vec<Range<u64>> {
        let total = self.len();
        let n = n.clamp(1, total.max(1));
        (0..n).map(|i| total * i / n..total * (i + 1) / n).collect()
    }
}
