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

use crate::ExitStatus;
use crate::experiment::bundled;
use crate::model::sensors::AttitudeNoise;
use crate::scenario::{
    AttitudeNoiseKind, AttitudeNoiseSpec, ControllerKind, Scenario, ScenarioError, ScenarioFile,
};
use crate::sim::engine::{RunOptions, SimError, initial_attitude_setpoint, run_with};
use crate::sim::metrics::Metrics;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::{ControlFlow, Range};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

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

// ------------------------------------------------------------------ file model

/// A sweep: one value, a list, or `count` evenly spaced values from `from` to `to`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a number, a list of numbers, or { from = .., to = .., count = .. }"
)]
pub enum ValuesSpec {
    /// One value.
    One(f64),
    /// These values, in this order.
    List(Vec<f64>),
    /// `count` values from `from` to `to`, both included.
    Range(RangeSpec),
}

/// `{ from, to, count }`: inner values rounded to 12 significant digits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value.
    pub from: f64,
    /// Last value.
    pub to: f64,
    /// Number of values (1: just `from`).
    pub count: u32,
}

impl ValuesSpec {
    /// The values, or why not.
    fn values(&self, field: &str) -> Result<Vec<f64>, Problem> {
        let v = match self {
            Self::One(x) => vec![*x],
            Self::List(v) => v.clone(),
            Self::Range(r) => {
                if r.count == 0 {
                    return Err(problem(format!("{field}.count"), "must be >= 1"));
                }
                if r.count > 100_000 {
                    return Err(problem(format!("{field}.count"), "must be <= 100000"));
                }
                let n = r.count;
                (0..n)
                    .map(|i| {
                        if n == 1 {
                            r.from
                        } else if i == n - 1 {
                            r.to
                        } else {
                            // 12 significant digits: 0.03, not 0.030000000000000006
                            let x = r.from + (r.to - r.from) * f64::from(i) / f64::from(n - 1);
                            format!("{x:.11e}").parse().unwrap_or(x)
                        }
                    })
                    .collect()
            }
        };
        if v.is_empty() {
            return Err(problem(field, "must not be empty"));
        }
        for (i, x) in v.iter().enumerate() {
            if !x.is_finite() {
                return Err(problem(
                    format!("{field}[{i}]"),
                    format!("must be finite (got {x})"),
                ));
            }
        }
        Ok(v)
    }
}

/// One value or a list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged, expecting = "a noise kind or a list of noise kinds")]
pub enum OneOrMany<T> {
    /// One.
    One(T),
    /// Several.
    Many(Vec<T>),
}

/// The scenario a campaign runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "a file name, a bundled scenario name, or a [scenario] table"
)]
pub enum ScenarioRef {
    /// A file relative to the campaign file, or a bundled scenario's name.
    Named(String),
    /// The scenario itself.
    Inline(Box<ScenarioFile>),
}

/// `[success]`: a run succeeds when it completes and its attitude error stays within
/// `within_deg` from `by_s` (at the latest) to the end.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessSpec {
    /// The band \[deg\]: 5 or 10, default 10.
    pub within_deg: Option<f64>,
    /// The latest settling time \[s\], default the scenario's duration.
    pub by_s: Option<f64>,
}

/// How the initial attitude varies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialAttitudeKind {
    /// `q_e(0)` uniform on S^3 (every attitude, both quaternion signs).
    Uniform,
    /// Error angle uniform in a band, axis uniform.
    ErrorBand,
    /// A grid of yaw errors (a sweep).
    YawGrid,
}

/// `[initial_attitude]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialAttitudeSpec {
    /// How it varies.
    pub kind: InitialAttitudeKind,
    /// `error_band`: smallest angle of `q_e(0)` \[deg\], in [0, 360].
    pub min_error_deg: Option<f64>,
    /// `error_band`: largest angle of `q_e(0)` \[deg\], in [0, 360].
    pub max_error_deg: Option<f64>,
    /// `yaw_grid`: rotations of `q_e(0)` about body z \[deg\].
    pub yaw_error_deg: Option<ValuesSpec>,
}

/// `[initial_rate]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialRateSpec {
    /// `|omega(0)|` [rad/s] (a sweep); the direction is drawn per seed, uniform.
    pub norm_rad_s: ValuesSpec,
}

/// `[noise]`: the attitude noise of every run (replaces the scenario's `[noise.attitude]`,
/// keeping its `delay_s` and `lambda_s`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSweepSpec {
    /// Kind(s), default the scenario's.
    pub kind: Option<OneOrMany<AttitudeNoiseKind>>,
    /// `sigma` (uniform, gaussian) or `alpha` (adversarial); default the scenario's.
    pub level: Option<ValuesSpec>,
}

/// A campaign file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// Short name.
    pub name: String,
    /// One line for listings.
    #[serde(default)]
    pub description: String,
    /// Number of seeds per group.
    pub seeds: u64,
    /// The first seed, default 0.
    #[serde(default)]
    pub first_seed: u64,
    /// The controllers (labels) to run, default all of the scenario's.
    pub controllers: Option<Vec<String>>,
    /// Sweep of `delta` for the laws that have one.
    pub delta: Option<ValuesSpec>,
    /// The success criterion.
    #[serde(default)]
    pub success: SuccessSpec,
    /// How the initial attitude varies (default: the scenario's, fixed).
    pub initial_attitude: Option<InitialAttitudeSpec>,
    /// How the initial rate varies (default: the scenario's, fixed).
    pub initial_rate: Option<InitialRateSpec>,
    /// How the attitude noise varies (default: the scenario's).
    pub noise: Option<NoiseSweepSpec>,
    /// Changes to the scenario: dotted paths (quote those with brackets,
    /// `"controllers[1].h0" = -1`) and nested tables both work.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub overrides: toml::Table,
    /// The scenario.
    pub scenario: ScenarioRef,
}

// ------------------------------------------------------------------ validated model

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

/// The parameters of one group as applied to its controller: the attitude noise kind and
/// level and the `delta` in force (swept or the scenario's; `None`: no noise level for this
/// kind, no `delta` for this law), and the swept yaw error and rate norm (`None`: not
/// swept).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Setting {
    /// Attitude noise kind in force.
    pub noise_kind: Option<AttitudeNoiseKind>,
    /// Its level: `sigma` (uniform, gaussian) or `alpha` (adversarial).
    pub noise_level: Option<f64>,
    /// The controller's `delta` in force (laws that have one).
    pub delta: Option<f64>,
    /// `yaw_grid`: the initial yaw error \[deg\].
    pub yaw_error_deg: Option<f64>,
    /// Swept `|omega(0)|` [rad/s].
    pub rate_norm_rad_s: Option<f64>,
}

/// One controller under one setting; every group runs every seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The controller's label.
    pub controller: String,
    /// Its law.
    pub kind: ControllerKind,
    /// The setting.
    pub setting: Setting,
    /// The one-controller scenario file of this group (seed and initial state per run).
    template: ScenarioFile,
}

impl Setting {
    /// A hashable identity (bit patterns of the values).
    fn key(&self) -> [Option<u64>; 5] {
        [
            self.noise_kind.map(|k| k as u64),
            self.noise_level.map(f64::to_bits),
            self.delta.map(f64::to_bits),
            self.yaw_error_deg.map(f64::to_bits),
            self.rate_norm_rad_s.map(f64::to_bits),
        ]
    }
}

impl Group {
    /// The swept values of this group, e.g. `sigma 0.05, delta 0.3` (`axes` says which are
    /// swept; empty when nothing is).
    pub fn describe(&self, axes: &Axes) -> String {
        let s = &self.setting;
        let mut parts = Vec::new();
        if axes.noise_kind {
            parts.push(
                s.noise_kind
                    .map_or("none".to_string(), |k| k.name().to_string()),
            );
        }
        if axes.noise_level
            && let (Some(k), Some(x)) = (s.noise_kind, s.noise_level)
        {
            let name = if k == AttitudeNoiseKind::Adversarial {
                "alpha"
            } else {
                "sigma"
            };
            parts.push(format!("{name} {x}"));
        }
        if axes.delta
            && let Some(d) = s.delta
        {
            parts.push(format!("delta {d}"));
        }
        if axes.yaw_error
            && let Some(y) = s.yaw_error_deg
        {
            parts.push(format!("yaw error {y} deg"));
        }
        if axes.rate_norm
            && let Some(r) = s.rate_norm_rad_s
        {
            parts.push(format!("|omega0| {r} rad/s"));
        }
        parts.join(", ")
    }
}

/// Which parameters a campaign sweeps (more than one value).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Axes {
    /// Noise kind.
    pub noise_kind: bool,
    /// Noise level.
    pub noise_level: bool,
    /// `delta`.
    pub delta: bool,
    /// Initial yaw error (yaw grid).
    pub yaw_error: bool,
    /// Initial rate norm.
    pub rate_norm: bool,
}

/// The success criterion in force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SuccessCriterion {
    /// Band \[deg\] (5 or 10).
    pub within_deg: f64,
    /// Latest settling time \[s\].
    pub by_s: f64,
}

impl SuccessCriterion {
    /// Whether a run with this status and these metrics succeeded.
    pub fn holds(&self, completed: bool, m: &Metrics) -> bool {
        completed && self.settle_time(m).is_some_and(|t| t <= self.by_s)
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
        format!(
            "within {} deg of the setpoint from {} s to the end",
            self.within_deg, self.by_s
        )
    }
}

/// How the initial attitude is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
enum AttitudeDraw {
    Scenario,
    Uniform,
    Band { min: f64, max: f64 },
    YawGrid,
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
    pub axes: Axes,
    /// The success criterion.
    pub success: SuccessCriterion,
    /// The name errors give the file (a path, `scenarios/campaigns/NAME.toml (bundled)`,
    /// `<string>`).
    pub origin: String,
    attitude: AttitudeDraw,
    /// The self-contained text ([`Campaign::to_toml`]), written at validation.
    text: String,
}

fn invalid(file: &str) -> impl Fn(Problem) -> ScenarioError + '_ {
    move |p| ScenarioError::Invalid {
        file: file.to_string(),
        field: p.field,
        reason: p.reason,
    }
}

/// Flatten a table of overrides into `(dotted path, value)` leaves.
fn leaves(prefix: &str, table: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaves(&path, t, out),
            other => out.push((path, other.clone())),
        }
    }
}

impl Campaign {
    /// Load a campaign file; a named scenario is looked up beside it, then among the
    /// bundled ones.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_toml_named(&text, &file, path.parent())
    }

    /// Parse and validate campaign TOML, naming it `file` in errors; a named scenario is
    /// looked up in `dir` (if given), then among the bundled ones.
    pub fn from_toml_named(
        text: &str,
        file: &str,
        dir: Option<&Path>,
    ) -> Result<Self, ScenarioError> {
        let model: CampaignFile =
            crate::scenario::parse_toml(text).map_err(|message| ScenarioError::Parse {
                file: file.to_string(),
                message,
            })?;
        Self::from_model(model, file, dir)
    }

    /// Validate a parsed campaign file.
    pub fn from_model(
        model: CampaignFile,
        file: &str,
        dir: Option<&Path>,
    ) -> Result<Self, ScenarioError> {
        let err = invalid(file);
        let (scenario, scenario_source) = match &model.scenario {
            ScenarioRef::Inline(s) => (
                Scenario::from_file_model((**s).clone()).map_err(|e| in_campaign(file, e))?,
                "inline".to_string(),
            ),
            ScenarioRef::Named(name) => {
                let local = dir.map(|d| d.join(name)).filter(|p| p.is_file());
                if let Some(p) = local {
                    (Scenario::load(&p)?, p.display().to_string())
                } else if let Some(found) = bundled::scenario(name) {
                    found?
                } else {
                    return Err(err(problem(
                        "scenario",
                        format!(
                            "`{name}`: no such file{} and no bundled scenario of that name",
                            dir.map(|d| format!(" in {}", d.display()))
                                .unwrap_or_default()
                        ),
                    )));
                }
            }
        };
        let mut pairs = Vec::new();
        leaves("", &model.overrides, &mut pairs);
        let base = if pairs.is_empty() {
            scenario
        } else {
            scenario
                .with_overrides(
                    pairs.iter().map(|(k, v)| (k.as_str(), v.clone())),
                    &format!("{file}: overrides"),
                )
                .map_err(|e| match e {
                    ScenarioError::Invalid { field, reason, .. } => {
                        err(problem(format!("overrides.{field}"), reason))
                    }
                    other => other,
                })?
        };
        Self::build(model, base, scenario_source, file).map_err(err)
    }

    fn build(
        model: CampaignFile,
        base: Scenario,
        scenario_source: String,
        file: &str,
    ) -> Result<Self, Problem> {
        let name_ok = !model.name.is_empty()
            && !model.name.starts_with('.')
            && model
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !name_ok {
            return Err(problem(
                "name",
                format!(
                    "must be letters, digits, `_`, `-` or `.`, not starting with `.` (it names \
                     the results directory; got {:?})",
                    model.name
                ),
            ));
        }
        if model.seeds == 0 {
            return Err(problem("seeds", "must be >= 1"));
        }
        if model.seeds > 10_000_000 {
            return Err(problem("seeds", "must be <= 10000000"));
        }
        if model.first_seed.checked_add(model.seeds - 1).is_none() {
            return Err(problem(
                "first_seed",
                "the last seed, first_seed + seeds - 1, does not fit in 64 bits",
            ));
        }
        let listed: &[String] = model.controllers.as_deref().unwrap_or(&[]);
        if model.controllers.as_ref().is_some_and(Vec::is_empty) {
            return Err(problem(
                "controllers",
                "must not be empty (leave it out to run every controller)",
            ));
        }
        for (i, name) in listed.iter().enumerate() {
            if listed[..i].contains(name) {
                return Err(problem(
                    format!("controllers[{i}]"),
                    format!("`{name}` is listed twice"),
                ));
            }
        }
        let controllers = crate::sim::engine::select_controllers(&base, listed).map_err(|e| {
            problem(
                "controllers",
                e.replace("--controller ", "")
                    .replace(&format!("{}: ", base.file.name), ""),
            )
        })?;
        let duration = base.timing.time(base.timing.steps);
        let within = model.success.within_deg.unwrap_or(10.0);
        if within != 5.0 && within != 10.0 {
            return Err(problem(
                "success.within_deg",
                format!("must be 5 or 10 (the bands the metrics keep; got {within})"),
            ));
        }
        let by_s = model.success.by_s.unwrap_or(duration);
        if !(0.0..=duration).contains(&by_s) {
            return Err(problem(
                "success.by_s",
                format!("must be in [0, duration_s = {duration}] (got {by_s})"),
            ));
        }
        let success = SuccessCriterion {
            within_deg: within,
            by_s,
        };

        // The sweeps.
        let base_noise = base.file.noise.attitude;
        let kinds: Vec<AttitudeNoiseKind> = match model.noise.as_ref().and_then(|n| n.kind.clone())
        {
            Some(OneOrMany::One(k)) => vec![k],
            Some(OneOrMany::Many(v)) if v.is_empty() => {
                return Err(problem("noise.kind", "must not be empty"));
            }
            Some(OneOrMany::Many(v)) => v,
            None => vec![base_noise.map_or(AttitudeNoiseKind::None, |a| a.kind)],
        };
        let levels: Vec<Option<f64>> = match model.noise.as_ref().and_then(|n| n.level.as_ref()) {
            Some(v) => {
                let v = v.values("noise.level")?;
                for (i, x) in v.iter().enumerate() {
                    if *x < 0.0 {
                        return Err(problem(
                            format!("noise.level[{i}]"),
                            format!("must be >= 0 (got {x})"),
                        ));
                    }
                }
                v.into_iter().map(Some).collect()
            }
            None => vec![None],
        };
        if levels.iter().any(|l| l.is_some_and(|x| x > 1.0))
            && kinds.contains(&AttitudeNoiseKind::Adversarial)
        {
            return Err(problem("noise.level", "an adversarial alpha must be <= 1"));
        }
        let deltas: Vec<Option<f64>> = match &model.delta {
            Some(v) => {
                let v = v.values("delta")?;
                for (i, x) in v.iter().enumerate() {
                    if *x < 0.0 {
                        return Err(problem(
                            format!("delta[{i}]"),
                            format!("must be >= 0 (got {x})"),
                        ));
                    }
                }
                if !controllers
                    .iter()
                    .any(|&c| base.controllers[c].kind.has_delta())
                {
                    return Err(problem(
                        "delta",
                        "none of the campaign's controllers has a delta",
                    ));
                }
                v.into_iter().map(Some).collect()
            }
            None => vec![None],
        };
        let (attitude, yaws) = match &model.initial_attitude {
            None => (AttitudeDraw::Scenario, vec![None]),
            Some(a) => {
                let only = |present: bool, key: &str| {
                    if present {
                        Err(problem(
                            format!("initial_attitude.{key}"),
                            "not a parameter of this kind",
                        ))
                    } else {
                        Ok(())
                    }
                };
                match a.kind {
                    InitialAttitudeKind::Uniform => {
                        only(a.min_error_deg.is_some(), "min_error_deg")?;
                        only(a.max_error_deg.is_some(), "max_error_deg")?;
                        only(a.yaw_error_deg.is_some(), "yaw_error_deg")?;
                        (AttitudeDraw::Uniform, vec![None])
                    }
                    InitialAttitudeKind::ErrorBand => {
                        only(a.yaw_error_deg.is_some(), "yaw_error_deg")?;
                        let get = |key: &str, v: Option<f64>| -> Result<f64, Problem> {
                            let field = format!("initial_attitude.{key}");
                            let x = v.ok_or_else(|| problem(&field, "missing"))?;
                            if !(0.0..=360.0).contains(&x) {
                                return Err(problem(
                                    &field,
                                    format!("must be in [0, 360] deg (got {x})"),
                                ));
                            }
                            Ok(x)
                        };
                        let min = get("min_error_deg", a.min_error_deg)?;
                        let max = get("max_error_deg", a.max_error_deg)?;
                        if min > max {
                            return Err(problem(
                                "initial_attitude.max_error_deg",
                                format!("must be >= min_error_deg = {min} (got {max})"),
                            ));
                        }
                        (
                            AttitudeDraw::Band {
                                min: min.to_radians(),
                                max: max.to_radians(),
                            },
                            vec![None],
                        )
                    }
                    InitialAttitudeKind::YawGrid => {
                        only(a.min_error_deg.is_some(), "min_error_deg")?;
                        only(a.max_error_deg.is_some(), "max_error_deg")?;
                        let v = a
                            .yaw_error_deg
                            .as_ref()
                            .ok_or_else(|| problem("initial_attitude.yaw_error_deg", "missing"))?
                            .values("initial_attitude.yaw_error_deg")?;
                        (AttitudeDraw::YawGrid, v.into_iter().map(Some).collect())
                    }
                }
            }
        };
        let rates: Vec<Option<f64>> = match &model.initial_rate {
            Some(r) => {
                let v = r.norm_rad_s.values("initial_rate.norm_rad_s")?;
                for (i, x) in v.iter().enumerate() {
                    if *x < 0.0 {
                        return Err(problem(
                            format!("initial_rate.norm_rad_s[{i}]"),
                            format!("must be >= 0 (got {x})"),
                        ));
                    }
                }
                v.into_iter().map(Some).collect()
            }
            None => vec![None],
        };
        let axes = Axes {
            noise_kind: kinds.len() > 1,
            noise_level: levels.len() > 1,
            delta: deltas.len() > 1,
            yaw_error: yaws.len() > 1,
            rate_norm: rates.len() > 1,
        };

        if levels.iter().any(Option::is_some) && kinds.iter().all(|k| *k == AttitudeNoiseKind::None)
        {
            return Err(problem("noise.level", "noise kind \"none\" takes no level"));
        }
        let product = [
            kinds.len(),
            levels.len(),
            deltas.len(),
            yaws.len(),
            rates.len(),
            controllers.len(),
        ]
        .iter()
        .try_fold(1_u64, |acc, &n| acc.checked_mul(n as u64));
        match product {
            Some(n) if n <= MAX_GROUPS => {}
            _ => {
                return Err(problem(
                    "noise, delta, initial_attitude, initial_rate",
                    format!("the sweeps make more than {MAX_GROUPS} (controller, setting) groups"),
                ));
            }
        }

        // Groups: the product, applied per controller, each (controller, setting) once.
        let mut groups: Vec<Group> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for &kind in &kinds {
            for &level in &levels {
                for &delta in &deltas {
                    for &yaw in &yaws {
                        for &rate in &rates {
                            for &c in &controllers {
                                let setup = &base.controllers[c];
                                let mut spec = base.file.controllers[c].clone();
                                spec.set_label(setup.label.clone());
                                if setup.kind.has_delta()
                                    && let Some(d) = delta
                                {
                                    spec.set_delta(d);
                                }
                                let mut template = base.file.clone();
                                template.controllers = vec![spec];
                                let noise = noise_spec(kind, level, base_noise).map_err(|r| {
                                    problem("noise.level", format!("{}: {r}", kind.name()))
                                })?;
                                template.noise.attitude = noise;
                                let validated = Scenario::from_file_model(template.clone())
                                    .map_err(|e| {
                                        problem("scenario", format!("a setting is invalid: {}", e))
                                    })?;
                                // the values in force, as the validated scenario has them
                                let (noise_kind, noise_level) = match validated.sensors.attitude {
                                    AttitudeNoise::None => (noise.map(|n| n.kind), None),
                                    AttitudeNoise::Uniform { sigma } => {
                                        (Some(AttitudeNoiseKind::Uniform), Some(sigma))
                                    }
                                    AttitudeNoise::Gaussian { sigma } => {
                                        (Some(AttitudeNoiseKind::Gaussian), Some(sigma))
                                    }
                                    AttitudeNoise::Adversarial { alpha, .. } => {
                                        (Some(AttitudeNoiseKind::Adversarial), Some(alpha))
                                    }
                                };
                                let applied = Setting {
                                    noise_kind,
                                    noise_level,
                                    delta: validated.controllers[0].delta(),
                                    yaw_error_deg: yaw,
                                    rate_norm_rad_s: rate,
                                };
                                if seen.insert((c, applied.key())) {
                                    groups.push(Group {
                                        controller: setup.label.clone(),
                                        kind: setup.kind,
                                        setting: applied,
                                        template,
                                    });
                                }
                            }
                        }
                    }
                }
            }
        }
        let runs = (groups.len() as u64).saturating_mul(model.seeds);
        if runs > MAX_RUNS {
            return Err(problem(
                "seeds",
                format!(
                    "{} groups x {} seeds = {runs} runs: at most {MAX_RUNS} per campaign (their \
                     rows are kept in memory, about 0.5 kB each); split it with first_seed",
                    groups.len(),
                    model.seeds
                ),
            ));
        }
        let mut inline = model.clone();
        inline.scenario = ScenarioRef::Inline(Box::new(base.file.clone()));
        inline.overrides = toml::Table::new();
        let text = toml::to_string(&inline)
            .map_err(|e| problem("scenario", format!("cannot be written back as TOML: {e}")))?;
        Ok(Self {
            file: model,
            base,
            scenario_source,
            groups,
            axes,
            success,
            origin: file.to_string(),
            attitude,
            text,
        })
    }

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

    /// Run `id` as a plain one-controller scenario, named `CAMPAIGN-runID`: the seed, the
    /// initial state and the setting written in, so it runs alone to the same numbers.
    pub fn scenario(&self, id: u64) -> Result<Scenario, ScenarioError> {
        let (group, seed) = self.run_key(id).ok_or_else(|| ScenarioError::Invalid {
            file: self.file.name.clone(),
            field: "run".into(),
            reason: format!("no run {id} (the campaign has {})", self.len()),
        })?;
        let g = &self.groups[group];
        let mut file = g.template.clone();
        file.name = format!("{}-run{id}", self.file.name);
        file.description = format!(
            "Run {id} of campaign {}: {}, seed {seed}{}",
            self.file.name,
            g.controller,
            match g.describe(&self.axes) {
                d if d.is_empty() => String::new(),
                d => format!(", {d}"),
            }
        );
        file.seed = seed;
        let q_d0 = initial_attitude_setpoint(&self.base);
        let q_e0 = match self.attitude {
            AttitudeDraw::Scenario => None,
            AttitudeDraw::Uniform => {
                let mut rng = stream(seed, ATTITUDE_STREAM);
                Some(loop {
                    let v: [f64; 4] = [
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                        rng.sample(StandardNormal),
                    ];
                    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
                    if q.norm() > 1e-6 {
                        break UnitQuaternion::from_quaternion(q);
                    }
                })
            }
            AttitudeDraw::Band { min, max } => {
                let mut rng = stream(seed, ATTITUDE_STREAM);
                let angle = if max > min {
                    rng.random_range(min..=max)
                } else {
                    min
                };
                let axis = unit_vector(&mut rng);
                Some(axis_angle(&axis, angle))
            }
            AttitudeDraw::YawGrid => g
                .setting
                .yaw_error_deg
                .map(|y| axis_angle(&Vector3::z(), y.to_radians())),
        };
        if let Some(q_e) = q_e0 {
            let q = q_d0.quaternion() * q_e.quaternion();
            file.initial.attitude_euler_deg = None;
            file.initial.attitude_quat_wxyz = Some([q.w, q.i, q.j, q.k]);
        }
        if let Some(norm) = g.setting.rate_norm_rad_s {
            let mut rng = stream(seed, RATE_STREAM);
            let w = unit_vector(&mut rng) * norm;
            file.initial.rate_rad_s = Some([w.x, w.y, w.z]);
        }
        Scenario::from_file_model(file)
    }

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
        let (group, seed) = self.run_key(id).ok_or(CampaignError::Range {
            ids: id..id + 1,
            len: self.len(),
        })?;
        let r = run_with(&scenario, 0, RunOptions { record: false }, &mut |_| {
            if stop.load(Ordering::Relaxed) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .map_err(|e| CampaignError::Sim { run: id, source: e })?;
        if matches!(r.status, ExitStatus::Cancelled { .. }) {
            return Err(CampaignError::Cancelled);
        }
        let g = &self.groups[group];
        let q_e0 = initial_attitude_setpoint(&scenario).inverse() * scenario.initial.q;
        let completed = r.status == ExitStatus::Completed;
        let mut metrics = r.metrics;
        metrics.jump_times_s = Vec::new(); // a campaign keeps counts, not times
        Ok(RunRow {
            run: id,
            group: group as u32,
            seed,
            controller: g.controller.clone(),
            kind: g.kind,
            setting: g.setting,
            initial_q_e: [q_e0.w, q_e0.i, q_e0.j, q_e0.k],
            initial_error_deg: representative_angle(&q_e0).to_degrees(),
            initial_rate_rad_s: scenario.initial.omega.into(),
            status: r.status.name().to_string(),
            success: self.success.holds(completed, &metrics),
            metrics,
        })
    }

    /// Per-group statistics of `rows` (a whole campaign's, or merged shards').
    pub fn summarize(&self, rows: &[RunRow]) -> Vec<GroupSummary> {
        let mut by_group: Vec<Vec<&RunRow>> = vec![Vec::new(); self.groups.len()];
        for r in rows {
            if let Some(v) = by_group.get_mut(r.group as usize) {
                v.push(r);
            }
        }
        self.groups
            .iter()
            .zip(by_group)
            .enumerate()
            .map(|(i, (g, rs))| summarize_group(i, g, &self.axes, &self.success, &rs))
            .collect()
    }
}

fn in_campaign(file: &str, e: ScenarioError) -> ScenarioError {
    match e {
        ScenarioError::Invalid { field, reason, .. } => ScenarioError::Invalid {
            file: file.to_string(),
            field: format!("scenario.{field}"),
            reason,
        },
        other => other,
    }
}

fn noise_spec(
    kind: AttitudeNoiseKind,
    level: Option<f64>,
    base: Option<AttitudeNoiseSpec>,
) -> Result<Option<AttitudeNoiseSpec>, String> {
    let same = base.filter(|b| b.kind == kind);
    let delay_s = base.and_then(|b| b.delay_s);
    Ok(Some(match kind {
        AttitudeNoiseKind::None => {
            if base.is_none() && level.is_none() {
                return Ok(None);
            }
            AttitudeNoiseSpec {
                kind,
                sigma: None,
                alpha: None,
                lambda_s: None,
                delay_s,
            }
        }
        AttitudeNoiseKind::Uniform | AttitudeNoiseKind::Gaussian => AttitudeNoiseSpec {
            kind,
            sigma: Some(
                level
                    .or(same.and_then(|b| b.sigma))
                    .ok_or("give noise.level (the sigma)")?,
            ),
            alpha: None,
            lambda_s: None,
            delay_s,
        },
        AttitudeNoiseKind::Adversarial => AttitudeNoiseSpec {
            kind,
            sigma: None,
            alpha: level.or(same.and_then(|b| b.alpha)),
            lambda_s: same.and_then(|b| b.lambda_s),
            delay_s,
        },
    }))
}

fn stream(seed: u64, stream: u64) -> rand_chacha::ChaCha8Rng {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    rng
}

fn unit_vector(rng: &mut rand_chacha::ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v: Vector3<f64> = Vector3::new(
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
            rng.sample(StandardNormal),
        );
        let n = v.norm();
        if n > 1e-6 {
            return v / n;
        }
    }
}

/// The angle of `q` as a quaternion, `2 atan2(|eps|, eta)` in `[0, 2 pi]` \[rad\]: above pi
/// when `eta < 0` (the physical rotation angle is `min(a, 2 pi - a)`).
pub fn representative_angle(q: &UnitQuaternion<f64>) -> f64 {
    2.0 * q.imag().norm().atan2(q.w)
}

/// `[cos(angle/2), sin(angle/2) axis]`: angles above pi give `eta < 0` (kept, not
/// canonicalized).
fn axis_angle(axis: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    UnitQuaternion::new_unchecked(Quaternion::new(c, s * axis.x, s * axis.y, s * axis.z))
}

// ------------------------------------------------------------------ results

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

/// Statistics of one group. Times are `inf` where a run never settles: a median or a 95th
/// percentile is finite only if at least that share of runs settled. Quantiles interpolate
/// linearly between order statistics (numpy's default).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSummary {
    /// Group index.
    pub group: usize,
    /// Controller label.
    pub controller: String,
    /// Its law.
    pub kind: ControllerKind,
    /// The setting.
    pub setting: Setting,
    /// The swept values, as text.
    pub describe: String,
    /// Runs.
    pub runs: u64,
    /// Runs meeting the criterion.
    pub successes: u64,
    /// `successes / runs`.
    pub success_rate: f64,
    /// Settling time into the criterion's band: median \[s\].
    pub settle_median_s: f64,
    /// 95th percentile \[s\].
    pub settle_p95_s: f64,
    /// Worst \[s\].
    pub settle_max_s: f64,
    /// Largest final attitude error \[deg\].
    pub final_err_max_deg: f64,
    /// The run with the largest final error (0 for a group with no rows, e.g. in a shard).
    pub worst_run: u64,
    /// Its seed (0 for a group with no rows).
    pub worst_seed: u64,
    /// Jumps (sign switches for the baseline): mean.
    pub jumps_mean: f64,
    /// Median.
    pub jumps_median: f64,
    /// Most.
    pub jumps_max: u32,
    /// Share of runs with at least one jump.
    pub jumped_share: f64,
    /// Chattering: sign changes of the command summed over the axes, median.
    pub sign_changes_median: f64,
    /// Total variation of the command summed over the axes, median.
    pub total_variation_median: f64,
    /// Effort, median \[(command unit)^2 s\].
    pub effort_median: f64,
    /// Unwinding: median \[deg\].
    pub unwinding_median_deg: f64,
    /// 95th percentile \[deg\].
    pub unwinding_p95_deg: f64,
    /// Worst \[deg\].
    pub unwinding_max_deg: f64,
    /// Error rise (`error_rise_deg`: the largest attitude error above the initial one):
    /// median \[deg\].
    pub error_rise_median_deg: f64,
    /// 95th percentile \[deg\].
    pub error_rise_p95_deg: f64,
    /// Share of runs that went the long way round: error rise above [`LONG_WAY_RISE_DEG`].
    pub long_way_share: f64,
    /// Runs that failed the criterion: `(run, seed)`, in id order.
    pub failed: Vec<(u64, u64)>,
}

/// The `q`-quantile (0..=1) of `v` (sorted in place), linear between order statistics;
/// `inf` entries sort last and make the quantile `inf` when it needs them; NaN for no data.
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    let frac = pos - lo as f64;
    if frac == 0.0 {
        v[lo]
    } else if v[hi].is_infinite() {
        v[hi]
    } else {
        v[lo] + frac * (v[hi] - v[lo])
    }
}

fn summarize_group(
    index: usize,
    g: &Group,
    axes: &Axes,
    success: &SuccessCriterion,
    rows: &[&RunRow],
) -> GroupSummary {
    let col = |f: &dyn Fn(&RunRow) -> f64| -> Vec<f64> { rows.iter().map(|r| f(r)).collect() };
    let mut settle = col(&|r| success.settle_time(&r.metrics).unwrap_or(f64::INFINITY));
    let mut unwinding = col(&|r| r.metrics.unwinding_deg);
    let mut rise = col(&|r| r.metrics.error_rise_deg);
    let mut jumps = col(&|r| f64::from(r.metrics.jumps));
    let mut signs = col(&|r| {
        r.metrics
            .moment_sign_changes
            .iter()
            .map(|&x| f64::from(x))
            .sum()
    });
    let mut variation = col(&|r| r.metrics.moment_total_variation.iter().sum());
    let mut effort = col(&|r| r.metrics.effort);
    let worst = rows.iter().copied().fold(None::<&RunRow>, |w, r| match w {
        Some(w) if w.metrics.final_att_err_deg >= r.metrics.final_att_err_deg => Some(w),
        _ => Some(r),
    });
    let n = rows.len() as u64;
    let successes = rows.iter().filter(|r| r.success).count() as u64;
    let share = |k: u64| {
        if n == 0 {
            f64::NAN
        } else {
            k as f64 / n as f64
        }
    };
    GroupSummary {
        group: index,
        controller: g.controller.clone(),
        kind: g.kind,
        setting: g.setting,
        describe: g.describe(axes),
        runs: n,
        successes,
        success_rate: share(successes),
        settle_median_s: quantile(&mut settle, 0.5),
        settle_p95_s: quantile(&mut settle, 0.95),
        settle_max_s: quantile(&mut settle, 1.0),
        final_err_max_deg: worst.map_or(f64::NAN, |w| w.metrics.final_att_err_deg),
        worst_run: worst.map_or(0, |w| w.run),
        worst_seed: worst.map_or(0, |w| w.seed),
        jumps_mean: if n == 0 {
            f64::NAN
        } else {
            jumps.iter().sum::<f64>() / n as f64
        },
        jumps_median: quantile(&mut jumps, 0.5),
        jumps_max: rows.iter().map(|r| r.metrics.jumps).max().unwrap_or(0),
        jumped_share: share(rows.iter().filter(|r| r.metrics.jumps > 0).count() as u64),
        sign_changes_median: quantile(&mut signs, 0.5),
        total_variation_median: quantile(&mut variation, 0.5),
        effort_median: quantile(&mut effort, 0.5),
        unwinding_median_deg: quantile(&mut unwinding, 0.5),
        unwinding_p95_deg: quantile(&mut unwinding, 0.95),
        unwinding_max_deg: quantile(&mut unwinding, 1.0),
        error_rise_median_deg: quantile(&mut rise, 0.5),
        error_rise_p95_deg: quantile(&mut rise, 0.95),
        long_way_share: share(
            rows.iter()
                .filter(|r| r.metrics.error_rise_deg > LONG_WAY_RISE_DEG)
                .count() as u64,
        ),
        failed: rows
            .iter()
            .filter(|r| !r.success)
            .map(|r| (r.run, r.seed))
            .collect(),
    }
}

// ------------------------------------------------------------------ columns

/// A column of a results table.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnValues {
    /// Unsigned integers.
    U64(Vec<u64>),
    /// Floats (NaN: undefined).
    F64(Vec<f64>),
    /// Booleans.
    Bool(Vec<bool>),
    /// Text.
    Str(Vec<String>),
}

/// A named column.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name (snake_case, unit suffix).
    pub name: String,
    /// Values, one per row.
    pub values: ColumnValues,
}

/// The one-row-per-run table of `rows`: every parameter, then every scalar metric under
/// its `--json` name (per-axis metrics split into `_roll`, `_pitch`, `_yaw`; undefined
/// values NaN). What the CLI writes to CSV and Parquet and Python returns.
pub fn columns(rows: &[RunRow]) -> Vec<Column> {
    let mut out = Vec::new();
    let mut push = |name: &str, values: ColumnValues| {
        out.push(Column {
            name: name.to_string(),
            values,
        });
    };
    let u = |f: &dyn Fn(&RunRow) -> u64| ColumnValues::U64(rows.iter().map(f).collect());
    let x = |f: &dyn Fn(&RunRow) -> f64| ColumnValues::F64(rows.iter().map(f).collect());
    let s = |f: &dyn Fn(&RunRow) -> String| ColumnValues::Str(rows.iter().map(f).collect());
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    push("run", u(&|r| r.run));
    push("group", u(&|r| u64::from(r.group)));
    push("seed", u(&|r| r.seed));
    push("controller", s(&|r| r.controller.clone()));
    push("kind", s(&|r| r.kind.name().to_string()));
    push(
        "noise_kind",
        s(&|r| {
            r.setting
                .noise_kind
                .map_or("none", |k| k.name())
                .to_string()
        }),
    );
    push("noise_level", x(&|r| opt(r.setting.noise_level)));
    push("delta", x(&|r| opt(r.setting.delta)));
    push("yaw_error_deg", x(&|r| opt(r.setting.yaw_error_deg)));
    push("rate_norm_rad_s", x(&|r| opt(r.setting.rate_norm_rad_s)));
    for (i, c) in ["w", "x", "y", "z"].iter().enumerate() {
        push(&format!("initial_q_e_{c}"), x(&|r| r.initial_q_e[i]));
    }
    push("initial_error_deg", x(&|r| r.initial_error_deg));
    for (i, c) in ["x", "y", "z"].iter().enumerate() {
        push(
            &format!("initial_rate_{c}_rad_s"),
            x(&|r| r.initial_rate_rad_s[i]),
        );
    }
    push("status", s(&|r| r.status.clone()));
    out.push(Column {
        name: "success".into(),
        values: ColumnValues::Bool(rows.iter().map(|r| r.success).collect()),
    });
    out.extend(metric_columns(
        &rows.iter().map(|r| &r.metrics).collect::<Vec<_>>(),
    ));
    out
}

pub use crate::sim::metrics::MetricValue;

/// The metric columns of many runs: [`Metrics::scalars`] in declaration order, counts as
/// `U64`, values as `F64` (NaN: undefined); with no runs, the names and types of an empty
/// run's. The metric part of [`columns`] and of Python's `run_batch`.
pub fn metric_columns(metrics: &[&Metrics]) -> Vec<Column> {
    let flat: Vec<Vec<(String, MetricValue)>> = metrics.iter().map(|m| m.scalars()).collect();
    let names = flat
        .first()
        .cloned()
        .unwrap_or_else(Metrics::default_scalars);
    names
        .into_iter()
        .enumerate()
        .map(|(j, (name, first))| {
            let values = match first {
                MetricValue::Int(_) => ColumnValues::U64(
                    flat.iter()
                        .map(|f| match f[j].1 {
                            MetricValue::Int(i) => i,
                            MetricValue::Float(x) => x as u64,
                        })
                        .collect(),
                ),
                MetricValue::Float(_) => ColumnValues::F64(
                    flat.iter()
                        .map(|f| match f[j].1 {
                            MetricValue::Int(i) => i as f64,
                            MetricValue::Float(x) => x,
                        })
                        .collect(),
                ),
            };
            Column { name, values }
        })
        .collect()
}

/// How many failed seeds [`summary_columns`] lists per group.
pub const FAILED_SEEDS_LISTED: usize = 20;

/// The one-row-per-group table of `summaries`: every [`GroupSummary`] field in declaration
/// order, the setting flattened, `failed` as `failed_runs` (a count) and `failed_seeds` (the
/// first [`FAILED_SEEDS_LISTED`] seeds, space-separated). What the CLI writes to
/// `summary.csv` and Python returns.
pub fn summary_columns(summaries: &[GroupSummary]) -> Vec<Column> {
    let mut out = Vec::new();
    let mut push = |name: &str, values: ColumnValues| {
        out.push(Column {
            name: name.to_string(),
            values,
        });
    };
    let s = summaries;
    let u = |f: &dyn Fn(&GroupSummary) -> u64| ColumnValues::U64(s.iter().map(f).collect());
    let x = |f: &dyn Fn(&GroupSummary) -> f64| ColumnValues::F64(s.iter().map(f).collect());
    let t = |f: &dyn Fn(&GroupSummary) -> String| ColumnValues::Str(s.iter().map(f).collect());
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    push("group", u(&|g| g.group as u64));
    push("controller", t(&|g| g.controller.clone()));
    push("kind", t(&|g| g.kind.name().to_string()));
    push(
        "noise_kind",
        t(&|g| {
            g.setting
                .noise_kind
                .map_or("none", |k| k.name())
                .to_string()
        }),
    );
    push("noise_level", x(&|g| opt(g.setting.noise_level)));
    push("delta", x(&|g| opt(g.setting.delta)));
    push("yaw_error_deg", x(&|g| opt(g.setting.yaw_error_deg)));
    push("rate_norm_rad_s", x(&|g| opt(g.setting.rate_norm_rad_s)));
    push("describe", t(&|g| g.describe.clone()));
    push("runs", u(&|g| g.runs));
    push("successes", u(&|g| g.successes));
    push("success_rate", x(&|g| g.success_rate));
    push("settle_median_s", x(&|g| g.settle_median_s));
    push("settle_p95_s", x(&|g| g.settle_p95_s));
    push("settle_max_s", x(&|g| g.settle_max_s));
    push("final_err_max_deg", x(&|g| g.final_err_max_deg));
    push("worst_run", u(&|g| g.worst_run));
    push("worst_seed", u(&|g| g.worst_seed));
    push("jumps_mean", x(&|g| g.jumps_mean));
    push("jumps_median", x(&|g| g.jumps_median));
    push("jumps_max", u(&|g| u64::from(g.jumps_max)));
    push("jumped_share", x(&|g| g.jumped_share));
    push("sign_changes_median", x(&|g| g.sign_changes_median));
    push("total_variation_median", x(&|g| g.total_variation_median));
    push("effort_median", x(&|g| g.effort_median));
    push("unwinding_median_deg", x(&|g| g.unwinding_median_deg));
    push("unwinding_p95_deg", x(&|g| g.unwinding_p95_deg));
    push("unwinding_max_deg", x(&|g| g.unwinding_max_deg));
    push("error_rise_median_deg", x(&|g| g.error_rise_median_deg));
    push("error_rise_p95_deg", x(&|g| g.error_rise_p95_deg));
    push("long_way_share", x(&|g| g.long_way_share));
    push("failed_runs", u(&|g| g.failed.len() as u64));
    push(
        "failed_seeds",
        t(&|g| {
            g.failed
                .iter()
                .take(FAILED_SEEDS_LISTED)
                .map(|(_, seed)| seed.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        }),
    );
    out
}
