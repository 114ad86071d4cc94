//! Statistics per group.

use super::groups::{Group, Setting};
use super::run::RunRow;
use super::sweeps::SweptParameters;
use super::{Campaign, LONG_WAY_RISE_DEG, SuccessCriterion};
use crate::control::registry::ControllerKind;
use serde::Serialize;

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

impl Campaign {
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
            .map(|(i, (g, rs))| summarize_group(i, g, &self.swept, &self.success, &rs))
            .collect()
    }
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

/// The statistics of group `index` (`g`) from its rows.
fn summarize_group(
    index: usize,
    g: &Group,
    axes: &SweptParameters,
    success: &SuccessCriterion,
    rows: &[&RunRow],
) -> GroupSummary {
    let mut settle = column(rows, |r| {
        success.settle_time(&r.metrics).unwrap_or(f64::INFINITY)
    });
    let mut unwinding = column(rows, |r| r.metrics.unwinding_deg);
    let mut rise = column(rows, |r| r.metrics.error_rise_deg);
    let mut jumps = column(rows, |r| f64::from(r.metrics.jumps));
    let mut signs = column(rows, |r| {
        r.metrics
            .moment_sign_changes
            .iter()
            .map(|&x| f64::from(x))
            .sum()
    });
    let mut variation = column(rows, |r| r.metrics.moment_total_variation.iter().sum());
    let mut effort = column(rows, |r| r.metrics.effort);
    let worst = worst_run(rows);
    let successes = rows.iter().filter(|r| r.success).count() as u64;
    GroupSummary {
        group: index,
        controller: g.controller.clone(),
        kind: g.kind,
        setting: g.setting.clone(),
        describe: g.describe(axes),
        runs: rows.len() as u64,
        successes,
        success_rate: share(rows, |r| r.success),
        settle_median_s: quantile(&mut settle, 0.5),
        settle_p95_s: quantile(&mut settle, 0.95),
        settle_max_s: quantile(&mut settle, 1.0),
        final_err_max_deg: worst.map_or(f64::NAN, |w| w.metrics.final_att_err_deg),
        worst_run: worst.map_or(0, |w| w.run),
        worst_seed: worst.map_or(0, |w| w.seed),
        jumps_mean: mean(&jumps),
        jumps_median: quantile(&mut jumps, 0.5),
        jumps_max: rows.iter().map(|r| r.metrics.jumps).max().unwrap_or(0),
        jumped_share: share(rows, |r| r.metrics.jumps > 0),
        sign_changes_median: quantile(&mut signs, 0.5),
        total_variation_median: quantile(&mut variation, 0.5),
        effort_median: quantile(&mut effort, 0.5),
        unwinding_median_deg: quantile(&mut unwinding, 0.5),
        unwinding_p95_deg: quantile(&mut unwinding, 0.95),
        unwinding_max_deg: quantile(&mut unwinding, 1.0),
        error_rise_median_deg: quantile(&mut rise, 0.5),
        error_rise_p95_deg: quantile(&mut rise, 0.95),
        long_way_share: share(rows, |r| r.metrics.error_rise_deg > LONG_WAY_RISE_DEG),
        failed: rows
            .iter()
            .filter(|r| !r.success)
            .map(|r| (r.run, r.seed))
            .collect(),
    }
}

/// One value per row.
fn column(rows: &[&RunRow], f: impl Fn(&RunRow) -> f64) -> Vec<f64> {
    rows.iter().map(|r| f(r)).collect()
}

/// The share of `rows` for which `pred` holds (NaN for no rows).
fn share(rows: &[&RunRow], pred: impl Fn(&RunRow) -> bool) -> f64 {
    let k = rows.iter().filter(|r| pred(r)).count() as u64;
    let n = rows.len() as u64;
    if n == 0 {
        f64::NAN
    } else {
        k as f64 / n as f64
    }
}

/// The mean of `v` (NaN for no values).
fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The run with the largest final attitude error (the first of equals).
fn worst_run<'a>(rows: &[&'a RunRow]) -> Option<&'a RunRow> {
    rows.iter().copied().fold(None::<&RunRow>, |w, r| match w {
        Some(w) if w.metrics.final_att_err_deg >= r.metrics.final_att_err_deg => Some(w),
        _ => Some(r),
    })
}
