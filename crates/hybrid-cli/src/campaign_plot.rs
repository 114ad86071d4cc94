//! The figures of `hybrid campaign` (in `DIR/plots/`), drawn with [`crate::plot`]'s fonts,
//! colours and panels. Each title names the campaign, the seeds per group and the success
//! criterion.
//!
//! - `success_vs_noise`: when the noise level is swept: success rate \[%\] against the level,
//!   one line with markers per controller (and per other swept setting);
//! - `success_vs_sweep`: when a `[sweep]` path is swept: success rate against its value, a
//!   panel per path, a line per controller (and per other swept setting);
//! - `settle_cdf`: always: the empirical CDF of the settling time into the criterion's band
//!   (share of runs settled by `t`, from 0 to the duration; runs that never settle keep
//!   a curve below 100 %), one curve per group when there are at most [`MAX_CDF_GROUPS`],
//!   otherwise per controller at its first, middle and last setting (solid, dashed, dotted);
//! - `delta_tradeoff`: when `delta` is swept: four panels against `delta`, chattering on top
//!   (jumps, mean; sign changes of the command, median) and unwinding below (95th percentile
//!   \[deg\]; share of runs that went the long way round \[%\]); controllers without a `delta`
//!   are dashed horizontal lines;
//! - `error_vs_initial`: when the initial attitude varies: success rate per 10 deg bin of
//!   the initial error (physical angle, `min(a, 360 - a)`), curves chosen as for the CDF,
//!   their markers spread within the bin so equal rates all show, and the runs per bin
//!   below (every group draws the same initial attitudes).

use crate::plot::PlotFormat;
use crate::plot::kit::{
    Canvas, Drawn, KEY, LegendEntry, Line, Panel, Render, Series, colour, draw_panel, ensure_font,
    frame, pad_range, solid_width, write_image,
};
use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use quad_sim::Campaign;
use quad_sim::experiment::campaign::{GroupSummary, RunRow, Setting, SweptParameters};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Up to this many groups the CDF and the error bins draw one curve per group.
pub const MAX_CDF_GROUPS: usize = 8;
/// Width of the initial-error bins \[deg\].
pub const ERROR_BIN_DEG: f64 = 10.0;

/// The colour of the success deadline.
const DEADLINE: RGBColor = RGBColor(0, 0, 0);

/// The y range of percentages, with room for markers at 0 and 100.
const PERCENT: Range<f64> = -3.0..103.0;

/// A curve to draw.
struct Curve {
    label: String,
    colour: RGBColor,
    line: Line,
    points: Vec<(f64, f64)>,
    markers: bool,
}

impl Curve {
    /// An empty solid curve with markers (a sweep's).
    fn sweep(label: String, colour: RGBColor) -> Self {
        Self {
            label,
            colour,
            line: Line::Solid,
            points: Vec::new(),
            markers: true,
        }
    }

    /// Its series; the `k`-th of `n` curves (earlier ones wider, so identical curves show).
    fn series(&self, into: &mut Vec<Series>, k: usize, n: usize) {
        into.push(
            Series::new(self.points.clone(), self.colour, self.line).width(solid_width(k, n)),
        );
        if self.markers {
            into.push(Series::new(self.points.clone(), self.colour, Line::Marker));
        }
    }

    fn entry(&self) -> LegendEntry {
        LegendEntry::new(self.label.clone(), self.colour, self.line)
    }
}

/// A horizontal line: a controller the swept parameter does not change (the baseline, the
/// continuous cascade).
struct FlatLine {
    label: String,
    colour: RGBColor,
    /// One value per quantity of the figure.
    values: Vec<f64>,
}

/// The `success_vs_noise` data: success rate against the noise level.
struct NoiseSweep {
    curves: Vec<Curve>,
    x: Range<f64>,
    x_desc: String,
}

/// The `success_vs_sweep` data: per `[sweep]` path swept, success rate against its value.
struct ParameterSweeps {
    /// `(path, curves, x range)`, one panel each.
    panels: Vec<(String, Vec<Curve>, Range<f64>)>,
}

/// The `delta_tradeoff` data: four quantities against `delta`.
struct Tradeoff {
    curves: [Vec<Curve>; 4],
    flat_lines: Vec<FlatLine>,
    x: Range<f64>,
}

/// The `error_vs_initial` data.
struct ErrorBins {
    curves: Vec<Curve>,
    /// Runs per bin as a histogram outline (every group draws the same initial attitudes).
    counts: Vec<(f64, f64)>,
    /// From the first non-empty bin to the last \[deg\].
    x: Range<f64>,
}

/// Every figure's data, ready to draw.
pub struct Figures {
    name: String,
    subtitle: String,
    duration: f64,
    by_s: f64,
    noise: Option<NoiseSweep>,
    sweeps: Option<ParameterSweeps>,
    cdf: Vec<Curve>,
    tradeoff: Option<Tradeoff>,
    error_bins: Option<ErrorBins>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Figure {
    SuccessVsNoise,
    SuccessVsSweep,
    SettleCdf,
    DeltaTradeoff,
    ErrorVsInitial,
}

impl Figure {
    const ALL: [Self; 5] = [
        Self::SuccessVsNoise,
        Self::SuccessVsSweep,
        Self::SettleCdf,
        Self::DeltaTradeoff,
        Self::ErrorVsInitial,
    ];

    fn name(self) -> &'static str {
        match self {
            Self::SuccessVsNoise => "success_vs_noise",
            Self::SuccessVsSweep => "success_vs_sweep",
            Self::SettleCdf => "settle_cdf",
            Self::DeltaTradeoff => "delta_tradeoff",
            Self::ErrorVsInitial => "error_vs_initial",
        }
    }

    fn size(self) -> (u32, u32) {
        match self {
            Self::SuccessVsSweep => (1200, 1100),
            Self::SuccessVsNoise | Self::SettleCdf => (1200, 800),
            Self::DeltaTradeoff => (1200, 1350),
            Self::ErrorVsInitial => (1200, 950),
        }
    }
}

/// Curves keyed by controller and the setting less one swept parameter, in group order.
struct Keyed {
    /// `(controller, reduced setting, label)`.
    keys: Vec<(String, Setting, String)>,
}

impl Keyed {
    fn new() -> Self {
        Self { keys: Vec::new() }
    }

    /// The index of the key, added when new.
    fn index(
        &mut self,
        controller: &str,
        setting: Setting,
        label: impl FnOnce() -> String,
    ) -> usize {
        if let Some(i) = self
            .keys
            .iter()
            .position(|(c, s, _)| c == controller && *s == setting)
        {
            return i;
        }
        self.keys.push((controller.to_string(), setting, label()));
        self.keys.len() - 1
    }

    /// The label of the key at `i`.
    fn label(&self, i: usize) -> &str {
        &self.keys[i].2
    }
}

/// The label of group `g`: its controller and its setting along `axes`.
fn group_label(campaign: &Campaign, g: usize, axes: &SweptParameters) -> String {
    campaign.groups[g].label(axes)
}

/// The groups the CDF and the error bins draw: `(group, colour, line)`: every group when
/// few, else each controller's first, middle and last.
fn chosen_groups(campaign: &Campaign) -> Vec<(usize, RGBColor, Line)> {
    let groups = &campaign.groups;
    if groups.len() <= MAX_CDF_GROUPS {
        return (0..groups.len())
            .map(|g| (g, colour(g), Line::Solid))
            .collect();
    }
    let mut controllers: Vec<&str> = Vec::new();
    for g in groups {
        if !controllers.contains(&g.controller.as_str()) {
            controllers.push(&g.controller);
        }
    }
    let mut chosen = Vec::new();
    for (c, name) in controllers.iter().enumerate() {
        let mine: Vec<usize> = (0..groups.len())
            .filter(|&g| groups[g].controller == *name)
            .collect();
        let mut picks = vec![0, mine.len() / 2, mine.len() - 1];
        picks.dedup();
        for (k, &p) in picks.iter().enumerate() {
            let line = [Line::Solid, Line::Dashed, Line::Dotted][k.min(2)];
            chosen.push((mine[p], colour(c), line));
        }
    }
    chosen
}

/// The rows of each group, indexed by group.
fn rows_by_group<'a>(campaign: &Campaign, rows: &'a [RunRow]) -> Vec<Vec<&'a RunRow>> {
    let mut by_group: Vec<Vec<&RunRow>> = vec![Vec::new(); campaign.groups.len()];
    for r in rows {
        if let Some(v) = by_group.get_mut(r.group as usize) {
            v.push(r);
        }
    }
    by_group
}

/// The subtitle of every figure: seeds per group and the success criterion.
fn subtitle(campaign: &Campaign) -> String {
    let seeds = campaign.seeds();
    format!(
        "{seeds} seed{} per group; success: {}",
        if seeds == 1 { "" } else { "s" },
        campaign.success.describe()
    )
}

// ---------------------------------------------------------------------------------------
// The figures' data, one builder per figure

impl ParameterSweeps {
    /// A panel per `[sweep]` path with more than one value: a curve per controller and
    /// other setting; `None` when no path is swept.
    fn new(campaign: &Campaign, summaries: &[GroupSummary]) -> Option<Self> {
        let paths = &campaign.swept.parameters;
        if paths.is_empty() {
            return None;
        }
        let panels = paths
            .iter()
            .map(|path| {
                let axes = SweptParameters {
                    parameters: paths.iter().filter(|p| *p != path).cloned().collect(),
                    ..campaign.swept.clone()
                };
                let mut keyed = Keyed::new();
                let mut curves: Vec<Curve> = Vec::new();
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for s in summaries {
                    let Some(v) = s.setting.parameter(path) else {
                        continue;
                    };
                    let mut key = s.setting.clone();
                    key.parameters.retain(|(p, _)| p != path);
                    let i =
                        keyed.index(&s.controller, key, || group_label(campaign, s.group, &axes));
                    if i == curves.len() {
                        curves.push(Curve::sweep(keyed.label(i).to_string(), colour(i)));
                    }
                    curves[i].points.push((v, 100.0 * s.success_rate));
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
                (path.clone(), curves, pad_range(lo, hi))
            })
            .collect();
        Some(Self { panels })
    }
}

impl NoiseSweep {
    /// Success rate against the noise level: a curve per controller and other setting.
    fn new(campaign: &Campaign, summaries: &[GroupSummary]) -> Self {
        let axes = SweptParameters {
            noise_level: false,
            ..campaign.swept.clone()
        };
        let mut keyed = Keyed::new();
        let mut curves: Vec<Curve> = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in summaries {
            let Some(level) = s.setting.noise_level else {
                continue;
            };
            let key = Setting {
                noise_level: None,
                ..s.setting.clone()
            };
            let i = keyed.index(&s.controller, key, || group_label(campaign, s.group, &axes));
            if i == curves.len() {
                curves.push(Curve::sweep(keyed.label(i).to_string(), colour(i)));
            }
            curves[i].points.push((level, 100.0 * s.success_rate));
            lo = lo.min(level);
            hi = hi.max(level);
        }
        Self {
            curves,
            x: pad_range(lo, hi),
            x_desc: noise_axis_desc(summaries),
        }
    }
}

/// The noise axis' description: the level of the kind swept (σ; α for adversarial noise).
fn noise_axis_desc(summaries: &[GroupSummary]) -> String {
    let mut kinds: Vec<_> = summaries
        .iter()
        .filter_map(|s| s.setting.noise_kind)
        .collect();
    kinds.dedup();
    match kinds.as_slice() {
        [k] if *k == quad_sim::model::noise_spec::AttitudeNoiseKind::Adversarial => {
            "adversarial noise level α".to_string()
        }
        [k] => format!("{} noise level σ", k.name()),
        _ => "noise level (σ; α for adversarial noise)".to_string(),
    }
}

/// The empirical CDF of the settling time of each chosen group, from 0 to the duration.
fn settle_cdf_curves(
    campaign: &Campaign,
    by_group: &[Vec<&RunRow>],
    chosen: &[(usize, RGBColor, Line)],
) -> Vec<Curve> {
    let duration = campaign.base.file.duration_s;
    chosen
        .iter()
        .map(|&(g, colour, line)| {
            let times = settle_times(campaign, &by_group[g]);
            Curve {
                label: group_label(campaign, g, &campaign.swept),
                colour,
                line,
                points: empirical_cdf(&times, by_group[g].len(), duration),
                markers: false,
            }
        })
        .collect()
}

/// The finite settling times of `rows` into the criterion's band, sorted.
fn settle_times(campaign: &Campaign, rows: &[&RunRow]) -> Vec<f64> {
    let mut t: Vec<f64> = rows
        .iter()
        .filter_map(|r| campaign.success.settle_time(&r.metrics))
        .filter(|t| t.is_finite())
        .collect();
    t.sort_by(f64::total_cmp);
    t
}

/// The share \[%\] of `n` runs settled by `t`, a step curve from 0 to `end`; `times` are
/// the sorted settling times of the runs that settle.
fn empirical_cdf(times: &[f64], n: usize, end: f64) -> Vec<(f64, f64)> {
    let n = n.max(1) as f64;
    let mut points = vec![(0.0, 0.0)];
    let mut share = 0.0;
    for (i, &t) in times.iter().enumerate() {
        points.push((t, share));
        share = 100.0 * (i + 1) as f64 / n;
        points.push((t, share));
    }
    points.push((end, share));
    points
}

impl Tradeoff {
    /// Chattering and unwinding against `delta`: a curve per controller and other setting;
    /// groups without a `delta` become flat lines.
    fn new(campaign: &Campaign, summaries: &[GroupSummary]) -> Self {
        let axes = SweptParameters {
            delta: false,
            ..campaign.swept.clone()
        };
        let mut keyed = Keyed::new();
        let mut curves: [Vec<Curve>; 4] = Default::default();
        let mut slots: Vec<Option<usize>> = Vec::new(); // key -> curve index
        let mut flat_lines = Vec::new();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in summaries {
            let key = Setting {
                delta: None,
                ..s.setting.clone()
            };
            let i = keyed.index(&s.controller, key, || group_label(campaign, s.group, &axes));
            let values = tradeoff_quantities(s);
            let Some(d) = s.setting.delta else {
                flat_lines.push(FlatLine {
                    label: format!("{} (no delta)", keyed.label(i)),
                    colour: colour(i),
                    values: values.to_vec(),
                });
                continue;
            };
            lo = lo.min(d);
            hi = hi.max(d);
            if i >= slots.len() {
                slots.resize(i + 1, None);
            }
            let slot = *slots[i].get_or_insert_with(|| {
                for c in curves.iter_mut() {
                    c.push(Curve::sweep(keyed.label(i).to_string(), colour(i)));
                }
                curves[0].len() - 1
            });
            for (q, v) in values.iter().enumerate() {
                if v.is_finite() {
                    curves[q][slot].points.push((d, *v));
                }
            }
        }
        Self {
            curves,
            flat_lines,
            x: pad_range(lo, hi),
        }
    }
}

/// The four quantities of the trade-off: jumps (mean), sign changes (median), unwinding
/// p95 \[deg\], long way round \[%\].
fn tradeoff_quantities(s: &GroupSummary) -> [f64; 4] {
    [
        s.jumps_mean,
        s.sign_changes_median,
        s.unwinding_p95_deg,
        100.0 * s.long_way_share,
    ]
}

/// The physical angle of an initial error \[deg\]: `min(a, 360 - a)`.
fn physical(a: f64) -> f64 {
    a.min(360.0 - a)
}

/// Whether the initial error (physical angle) differs between runs.
fn initial_error_varies(rows: &[RunRow]) -> bool {
    rows.windows(2)
        .any(|w| (physical(w[0].initial_error_deg) - physical(w[1].initial_error_deg)).abs() > 1e-9)
}

/// The number of initial-error bins (0 to 180 deg).
fn n_bins() -> usize {
    (180.0 / ERROR_BIN_DEG).ceil() as usize
}

/// The bin of an initial error \[deg\] (its physical angle).
fn error_bin(a: f64) -> usize {
    // a hair above the edge: a grid value of 30 deg (29.999999... after the simulation's
    // rounding) belongs to the 30-40 deg bin
    ((physical(a) / ERROR_BIN_DEG + 1e-6).floor() as usize).min(n_bins() - 1)
}

/// The lower edge of bin `b` \[deg\].
fn bin_edge(b: usize) -> f64 {
    b as f64 * ERROR_BIN_DEG
}

impl ErrorBins {
    /// The success rate per bin of each chosen group, and the runs per bin.
    fn new(
        campaign: &Campaign,
        by_group: &[Vec<&RunRow>],
        chosen: &[(usize, RGBColor, Line)],
    ) -> Self {
        let n_curves = chosen.len();
        let curves = chosen
            .iter()
            .enumerate()
            .map(|(k, &(g, colour, line))| Curve {
                label: group_label(campaign, g, &campaign.swept),
                colour,
                line,
                points: success_per_bin(&by_group[g], dodge(k, n_curves)),
                markers: true,
            })
            .collect();
        // every run of the plotted groups (a yaw grid puts each group in its own bin)
        let mut counts = vec![0_u64; n_bins()];
        for &(g, _, _) in chosen {
            for r in &by_group[g] {
                counts[error_bin(r.initial_error_deg)] += 1;
            }
        }
        let (outline, x) = count_outline(&counts);
        Self {
            curves,
            counts: outline,
            x,
        }
    }
}

/// The offset \[deg\] of the `k`-th of `n` curves within a bin, so equal rates all show.
fn dodge(k: usize, n: usize) -> f64 {
    (k as f64 - (n as f64 - 1.0) / 2.0) * (0.5 * ERROR_BIN_DEG / n.max(1) as f64)
}

/// The success rate \[%\] of `rows` in each non-empty bin, at the bin's centre + `dodge`.
fn success_per_bin(rows: &[&RunRow], dodge: f64) -> Vec<(f64, f64)> {
    let mut runs = vec![0_u64; n_bins()];
    let mut ok = vec![0_u64; n_bins()];
    for r in rows {
        let b = error_bin(r.initial_error_deg);
        runs[b] += 1;
        ok[b] += u64::from(r.success);
    }
    (0..n_bins())
        .filter(|&b| runs[b] > 0)
        .map(|b| {
            let centre = (b as f64 + 0.5) * ERROR_BIN_DEG;
            (centre + dodge, 100.0 * ok[b] as f64 / runs[b] as f64)
        })
        .collect()
}

/// The histogram outline of `counts` from the first non-empty bin to the last, and the x
/// range it spans \[deg\].
fn count_outline(counts: &[u64]) -> (Vec<(f64, f64)>, Range<f64>) {
    let used: Vec<usize> = (0..counts.len()).filter(|&b| counts[b] > 0).collect();
    let (first, last) = (
        used.first().copied().unwrap_or(0),
        used.last().copied().unwrap_or(counts.len() - 1),
    );
    let mut outline = vec![(bin_edge(first), 0.0)];
    for (b, &count) in counts.iter().enumerate().take(last + 1).skip(first) {
        outline.push((bin_edge(b), count as f64));
        outline.push((bin_edge(b + 1), count as f64));
    }
    outline.push((bin_edge(last + 1), 0.0));
    (outline, bin_edge(first)..bin_edge(last + 1).min(180.0))
}

impl Figures {
    /// The data of every figure that applies to this campaign.
    pub fn new(campaign: &Campaign, rows: &[RunRow], summaries: &[GroupSummary]) -> Self {
        let by_group = rows_by_group(campaign, rows);
        let chosen = chosen_groups(campaign);
        let axes = &campaign.swept;
        Self {
            name: campaign.name().to_string(),
            subtitle: subtitle(campaign),
            duration: campaign.base.file.duration_s,
            by_s: campaign.success.by_s,
            noise: axes
                .noise_level
                .then(|| NoiseSweep::new(campaign, summaries)),
            sweeps: ParameterSweeps::new(campaign, summaries),
            cdf: settle_cdf_curves(campaign, &by_group, &chosen),
            tradeoff: axes.delta.then(|| Tradeoff::new(campaign, summaries)),
            error_bins: initial_error_varies(rows)
                .then(|| ErrorBins::new(campaign, &by_group, &chosen)),
        }
    }

    fn figures(&self) -> Vec<Figure> {
        let mut v = Vec::new();
        if self.noise.is_some() {
            v.push(Figure::SuccessVsNoise);
        }
        if self.sweeps.is_some() {
            v.push(Figure::SuccessVsSweep);
        }
        v.push(Figure::SettleCdf);
        if self.tradeoff.is_some() {
            v.push(Figure::DeltaTradeoff);
        }
        if self.error_bins.is_some() {
            v.push(Figure::ErrorVsInitial);
        }
        v
    }

    /// Draw every figure into `dir` (created when missing) as `NAME.EXT`; the paths written.
    pub fn draw(&self, dir: &Path, format: PlotFormat) -> Result<Vec<PathBuf>> {
        ensure_font()?;
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create the plot directory {}", dir.display()))?;
        let mut written = Vec::new();
        for figure in self.figures() {
            let path = dir.join(format!("{}.{}", figure.name(), format.extension()));
            write_image(&(self, figure), figure.size(), format, dir, &path)
                .with_context(|| format!("cannot draw {}", path.display()))?;
            written.push(path);
        }
        remove_stale(dir, &written);
        Ok(written)
    }

    fn caption(&self, what: &str) -> String {
        format!("{}: {what}\n{}", self.name, self.subtitle)
    }

    fn success_vs_noise<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let Some(NoiseSweep { curves, x, x_desc }) = &self.noise else {
            return Ok(());
        };
        let mut panel = Panel::new("success [% of runs]");
        panel.y_range = Some(PERCENT);
        for (k, c) in curves.iter().enumerate() {
            c.series(&mut panel.series, k, curves.len());
        }
        let legend: Vec<LegendEntry> = curves.iter().map(Curve::entry).collect();
        let body = frame(
            root,
            &self.caption("success rate against noise level"),
            &legend,
        )?;
        draw_panel(&body, &panel, x.clone(), Some(x_desc))
    }

    fn success_vs_sweep<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let Some(ParameterSweeps { panels }) = &self.sweeps else {
            return Ok(());
        };
        let body = frame(
            root,
            &self.caption("success rate against each swept scenario value"),
            &[],
        )?;
        let areas = body.split_evenly((panels.len().max(1), 1));
        for (area, (path, curves, x)) in areas.iter().zip(panels) {
            // each panel its own legend: its curves are the other values held
            let legend: Vec<LegendEntry> = curves.iter().map(Curve::entry).collect();
            let inner = frame(area, &format!("against {path}"), &legend)?;
            let mut panel = Panel::new("success [% of runs]");
            panel.y_range = Some(PERCENT);
            for (k, c) in curves.iter().enumerate() {
                c.series(&mut panel.series, k, curves.len());
            }
            draw_panel(&inner, &panel, x.clone(), Some(path.as_str()))?;
        }
        Ok(())
    }

    fn settle_cdf<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let mut panel = Panel::new("settled [% of runs]");
        panel.y_range = Some(PERCENT);
        for (k, c) in self.cdf.iter().enumerate() {
            c.series(&mut panel.series, k, self.cdf.len());
        }
        let mut legend: Vec<LegendEntry> = self.cdf.iter().map(Curve::entry).collect();
        if self.by_s < self.duration {
            panel.series.push(Series::new(
                vec![(self.by_s, PERCENT.start), (self.by_s, PERCENT.end)],
                DEADLINE,
                Line::Guide,
            ));
            legend.push(LegendEntry::new(
                format!("success deadline ({} s)", self.by_s),
                DEADLINE,
                Line::Guide,
            ));
        }
        let body = frame(
            root,
            &self.caption("settling time into the band (empirical CDF)"),
            &legend,
        )?;
        draw_panel(
            &body,
            &panel,
            0.0..self.duration,
            Some("settling time t [s]"),
        )
    }

    fn delta_tradeoff<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let Some(t) = &self.tradeoff else {
            return Ok(());
        };
        let names = [
            "jumps per run (mean)",
            "sign changes (median)",
            "unwinding p95 [deg]",
            "long way round [%]",
        ];
        let mut panels: Vec<Panel> = names.iter().map(|n| Panel::new(*n)).collect();
        for (q, panel) in panels.iter_mut().enumerate() {
            // sign changes are mostly noise-driven: a range from zero would flatten them
            panel.from_zero = q != 1;
            for (k, c) in t.curves[q].iter().enumerate() {
                c.series(&mut panel.series, k, t.curves[q].len());
            }
            for r in &t.flat_lines {
                if r.values[q].is_finite() {
                    panel.series.push(Series::new(
                        vec![(t.x.start, r.values[q]), (t.x.end, r.values[q])],
                        r.colour,
                        Line::Dashed,
                    ));
                }
            }
        }
        panels[3].y_range = Some(PERCENT);
        let mut legend: Vec<LegendEntry> = t.curves[0].iter().map(Curve::entry).collect();
        legend.extend(
            t.flat_lines
                .iter()
                .map(|r| LegendEntry::new(r.label.clone(), r.colour, Line::Dashed)),
        );
        let body = frame(
            root,
            &self.caption("the delta trade-off: chattering (top) against unwinding (bottom)"),
            &legend,
        )?;
        // two themes of two panels each, a gap between them
        let (_, h) = body.dim_in_pixel();
        let half = i32::try_from(h / 2).unwrap_or(0);
        let (top, bottom) = body.split_vertically(half);
        let (bottom_gap, bottom) = bottom.split_vertically(12);
        bottom_gap.fill(&WHITE).drawn()?;
        for (area, pair) in [(top, &panels[0..2]), (bottom, &panels[2..4])] {
            let areas = area.split_evenly((2, 1));
            draw_panel(&areas[0], &pair[0], t.x.clone(), None)?;
            draw_panel(
                &areas[1],
                &pair[1],
                t.x.clone(),
                Some("hysteresis half-width δ"),
            )?;
        }
        Ok(())
    }

    fn error_vs_initial<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let Some(e) = &self.error_bins else {
            return Ok(());
        };
        let mut panel = Panel::new("success [% of runs in the bin]");
        panel.y_range = Some(PERCENT);
        for (k, c) in e.curves.iter().enumerate() {
            c.series(&mut panel.series, k, e.curves.len());
        }
        let mut counts = Panel::new("runs per bin (plotted groups)");
        counts.from_zero = true;
        counts
            .series
            .push(Series::new(e.counts.clone(), KEY, Line::Solid));
        let legend: Vec<LegendEntry> = e.curves.iter().map(Curve::entry).collect();
        let body = frame(
            root,
            &self.caption(&format!(
                "success rate per {ERROR_BIN_DEG} deg bin of the initial error"
            )),
            &legend,
        )?;
        let (_, h) = body.dim_in_pixel();
        let split = i32::try_from(h * 7 / 10).unwrap_or(0);
        let (top, bottom) = body.split_vertically(split);
        let x = e.x.clone();
        draw_panel(&top, &panel, x.clone(), None)?;
        draw_panel(
            &bottom,
            &counts,
            x,
            Some("initial attitude error (physical angle) [deg]"),
        )
    }
}

impl Render for (&Figures, Figure) {
    fn render<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (f, figure) = *self;
        root.fill(&WHITE).drawn()?;
        match figure {
            Figure::SuccessVsNoise => f.success_vs_noise(root),
            Figure::SuccessVsSweep => f.success_vs_sweep(root),
            Figure::SettleCdf => f.settle_cdf(root),
            Figure::DeltaTradeoff => f.delta_tradeoff(root),
            Figure::ErrorVsInitial => f.error_vs_initial(root),
        }
    }
}

/// Remove the figures an earlier campaign left in `dir` that are not in `keep` (a campaign
/// draws only the figures its sweeps call for; old ones beside them would mislead).
pub fn remove_stale(dir: &Path, keep: &[PathBuf]) {
    for figure in Figure::ALL {
        for format in [PlotFormat::Png, PlotFormat::Svg] {
            let path = dir.join(format!("{}.{}", figure.name(), format.extension()));
            if !keep.contains(&path) && path.is_file() {
                let _ = std::fs::remove_file(&path);
            }
        }
    }
}
