//! The results as tables: one row per run, one row per group.

use super::groups::Setting;
use super::run::RunRow;
use super::stats::GroupSummary;
use crate::sim::metrics::{MetricValue, Metrics};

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
    let mut t = Table::new(rows);
    t.u64("run", |r| r.run);
    t.u64("group", |r| u64::from(r.group));
    t.u64("seed", |r| r.seed);
    t.str("controller", |r| r.controller.clone());
    t.str("kind", |r| r.kind.name().to_string());
    t.setting(|r| &r.setting);
    for (i, c) in ["w", "x", "y", "z"].iter().enumerate() {
        t.f64(&format!("initial_q_e_{c}"), |r| r.initial_q_e[i]);
    }
    t.f64("initial_error_deg", |r| r.initial_error_deg);
    for (i, c) in ["x", "y", "z"].iter().enumerate() {
        t.f64(&format!("initial_rate_{c}_rad_s"), |r| {
            r.initial_rate_rad_s[i]
        });
    }
    t.str("status", |r| r.status.clone());
    t.bool("success", |r| r.success);
    let mut out = t.columns;
    out.extend(metric_columns(
        &rows.iter().map(|r| &r.metrics).collect::<Vec<_>>(),
    ));
    out
}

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
    let mut t = Table::new(summaries);
    t.u64("group", |g| g.group as u64);
    t.str("controller", |g| g.controller.clone());
    t.str("kind", |g| g.kind.name().to_string());
    t.setting(|g| &g.setting);
    t.str("describe", |g| g.describe.clone());
    t.u64("runs", |g| g.runs);
    t.u64("successes", |g| g.successes);
    t.f64("success_rate", |g| g.success_rate);
    t.f64("settle_median_s", |g| g.settle_median_s);
    t.f64("settle_p95_s", |g| g.settle_p95_s);
    t.f64("settle_max_s", |g| g.settle_max_s);
    t.f64("final_err_max_deg", |g| g.final_err_max_deg);
    t.u64("worst_run", |g| g.worst_run);
    t.u64("worst_seed", |g| g.worst_seed);
    t.f64("jumps_mean", |g| g.jumps_mean);
    t.f64("jumps_median", |g| g.jumps_median);
    t.u64("jumps_max", |g| u64::from(g.jumps_max));
    t.f64("jumped_share", |g| g.jumped_share);
    t.f64("sign_changes_median", |g| g.sign_changes_median);
    t.f64("total_variation_median", |g| g.total_variation_median);
    t.f64("effort_median", |g| g.effort_median);
    t.f64("unwinding_median_deg", |g| g.unwinding_median_deg);
    t.f64("unwinding_p95_deg", |g| g.unwinding_p95_deg);
    t.f64("unwinding_max_deg", |g| g.unwinding_max_deg);
    t.f64("error_rise_median_deg", |g| g.error_rise_median_deg);
    t.f64("error_rise_p95_deg", |g| g.error_rise_p95_deg);
    t.f64("long_way_share", |g| g.long_way_share);
    t.u64("failed_runs", |g| g.failed.len() as u64);
    t.str("failed_seeds", failed_seeds);
    t.columns
}

/// The first [`FAILED_SEEDS_LISTED`] failed seeds of a group, space-separated.
fn failed_seeds(g: &GroupSummary) -> String {
    g.failed
        .iter()
        .take(FAILED_SEEDS_LISTED)
        .map(|(_, seed)| seed.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// A table built column by column, each column one value per row of `rows`.
struct Table<'a, R> {
    rows: &'a [R],
    columns: Vec<Column>,
}

impl<'a, R> Table<'a, R> {
    fn new(rows: &'a [R]) -> Self {
        Self {
            rows,
            columns: Vec::new(),
        }
    }

    fn push(&mut self, name: &str, values: ColumnValues) {
        self.columns.push(Column {
            name: name.to_string(),
            values,
        });
    }

    fn u64(&mut self, name: &str, f: impl Fn(&R) -> u64) {
        let values = ColumnValues::U64(self.rows.iter().map(f).collect());
        self.push(name, values);
    }

    fn f64(&mut self, name: &str, f: impl Fn(&R) -> f64) {
        let values = ColumnValues::F64(self.rows.iter().map(f).collect());
        self.push(name, values);
    }

    fn bool(&mut self, name: &str, f: impl Fn(&R) -> bool) {
        let values = ColumnValues::Bool(self.rows.iter().map(f).collect());
        self.push(name, values);
    }

    fn str(&mut self, name: &str, f: impl Fn(&R) -> String) {
        let values = ColumnValues::Str(self.rows.iter().map(f).collect());
        self.push(name, values);
    }

    /// The setting's columns: `noise_kind` (`none` without noise), `noise_level`,
    /// `delta`, `yaw_error_deg`, `rate_norm_rad_s` (NaN where not in force), then one column
    /// per `[sweep]` path, named by the path.
    fn setting(&mut self, f: impl Fn(&R) -> &Setting) {
        let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
        self.str("noise_kind", |r| {
            f(r).noise_kind.map_or("none", |k| k.name()).to_string()
        });
        self.f64("noise_level", |r| opt(f(r).noise_level));
        self.f64("delta", |r| opt(f(r).delta));
        self.f64("yaw_error_deg", |r| opt(f(r).yaw_error_deg));
        self.f64("rate_norm_rad_s", |r| opt(f(r).rate_norm_rad_s));
        let paths: Vec<String> = self
            .rows
            .first()
            .map(|r| f(r).parameters.iter().map(|(p, _)| p.clone()).collect())
            .unwrap_or_default();
        for path in paths {
            self.f64(&path, |r| opt(f(r).parameter(&path)));
        }
    }
}
