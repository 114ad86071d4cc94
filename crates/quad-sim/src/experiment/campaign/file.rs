//! The campaign file model: the serde types of a campaign file as written.

use super::{Problem, problem};
use crate::model::noise_spec::AttitudeNoiseKind;
use crate::scenario::ScenarioFile;
use serde::{Deserialize, Serialize};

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
    pub(super) fn values(&self, field: &str) -> Result<Vec<f64>, Problem> {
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
    /// Quadrotor: also the position error stays within this \[m\] after the scenario's
    /// `transient_s` (its largest value, `pos_err_max_m`); default: not checked.
    pub position_within_m: Option<f64>,
}

/// `[[margins]]`: a margin search over one scenario value, from its benign end `from` to its
/// harsh end `to` (either way round), on the grid `from + k resolution`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginSpec {
    /// The family's name (`noise`, `delay`, ...): letters, digits, `_`, `-`.
    pub name: String,
    /// The scenario path searched (`disturbances.actuator.delay_s`).
    pub parameter: String,
    /// The benign end: a run is expected to succeed here.
    pub from: f64,
    /// The harsh end.
    pub to: f64,
    /// The grid step of the search, default `|to - from| / 128`.
    pub resolution: Option<f64>,
    /// The value's unit, for tables and plots (`s`, `m/s`, `-`).
    #[serde(default)]
    pub unit: String,
    /// Changes to the scenario for this family only (the disturbance it needs), applied
    /// before the level; dotted paths as in `[overrides]`, except that a table with a
    /// `kind` (`"noise.attitude" = { kind = "adversarial", alpha = 0 }`) replaces the table
    /// there whole.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub overrides: toml::Table,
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
    /// Sweeps of any numeric scenario value by its dotted path (`"disturbances.actuator.delay_s" =
    /// [0, 0.004]`, `"disturbances.wind.mean_ned_m_s[0]" = { from = 0, to = 6, count = 4 }`):
    /// each a number, a list or a range, like the other sweeps; nested tables work too.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub sweep: toml::Table,
    /// Margin searches (`hybrid margins`): for each family, the largest level of one
    /// scenario value each group survives, per seed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub margins: Vec<MarginSpec>,
    /// Changes to the scenario: dotted paths (quote those with brackets,
    /// `"controllers[1].h0" = -1`) and nested tables both work.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub overrides: toml::Table,
    /// The scenario.
    pub scenario: ScenarioRef,
}
