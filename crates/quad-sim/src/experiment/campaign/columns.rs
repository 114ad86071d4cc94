//! The results as tables: one row per run, one row per group.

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
