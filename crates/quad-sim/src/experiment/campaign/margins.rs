//! Margins by search (`hybrid margins`): for every group of a campaign (a controller under a
//! setting), every `[[margins]]` family and every seed, the harshest level of one scenario
//! value at which the run still meets the campaign's success criterion, found by bisection.
//!
//! A family searches `parameter` on the grid `from + k r` (`r` the resolution, `k = 0..K`,
//! the last point `to` itself), `from` its benign end and `to` its harsh end (either way
//! round: a motor's efficiency searches down from 1). Per seed:
//! 1. the run at `from` fails: the margin is `from` and the seed is [`Bracket::Below`]
//!    (it fails without the disturbance);
//! 2. the run at `to` succeeds: the margin is `to`, [`Bracket::Above`] (censored: at least);
//! 3. otherwise bisection on `k` between the last success and the first failure until they
//!    are neighbours: the margin is the last success ([`Bracket::Within`]), at most `r`
//!    below the true threshold.
//!
//! The bisection assumes success is monotone in the level over the range (a run that
//! survives a level survives every milder one); where it is not, the margin found is a
//! level it survives next to one it does not. Each run is the campaign's run of that group
//! and seed (same draws, same noise; the campaign's run `id` replayed with the family's
//! overrides and the level written in), so the margins of two controllers are paired.
//! The success-against-level curve of a group is the share of its seeds whose margin is at
//! least each level (what the monotone bisection implies).

use super::file::MarginSpec;
use super::groups::Group;
use super::run::CampaignError;
use super::stats::quantile;
use super::{Campaign, Column, ColumnValues, Problem, problem};
use crate::ExitStatus;
use crate::control::registry::ControllerKind;
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::engine::{RunOptions, run_with};
use crate::sim::external::{Binder, Unbound};
use rayon::prelude::*;
use serde::Serialize;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

/// One seed's search on a family's grid `0..=points` (the module docs' steps), as a state
/// machine: [`Search::next`] is the grid index to run next, [`Search::record`] its
/// outcome. One definition for the searches made one by one and those made in lanes.
#[derive(Debug, Clone, Copy)]
struct Search {
    points: u64,
    step: SearchStep,
    runs: u32,
}

#[derive(Debug, Clone, Copy)]
enum SearchStep {
    From,
    To,
    Bisect { good: u64, bad: u64 },
    Done { index: u64, bracket: Bracket },
}

impl Search {
    fn new(points: u64) -> Self {
        Self {
            points,
            step: SearchStep::From,
            runs: 0,
        }
    }

    /// The grid index to run next, `None` once found.
    fn next(&self) -> Option<u64> {
        match self.step {
            SearchStep::From => Some(0),
            SearchStep::To => Some(self.points),
            SearchStep::Bisect { good, bad } => Some(good + (bad - good) / 2),
            SearchStep::Done { .. } => None,
        }
    }

    /// The outcome of the run at [`Search::next`].
    fn record(&mut self, ok: bool) {
        self.runs += 1;
        let bisect = |good: u64, bad: u64| {
            if bad - good > 1 {
                SearchStep::Bisect { good, bad }
            } else {
                SearchStep::Done {
                    index: good,
                    bracket: Bracket::Within,
                }
            }
        };
        self.step = match self.step {
            SearchStep::From if !ok => SearchStep::Done {
                index: 0,
                bracket: Bracket::Below,
            },
            SearchStep::From => SearchStep::To,
            SearchStep::To if ok => SearchStep::Done {
                index: self.points,
                bracket: Bracket::Above,
            },
            SearchStep::To => bisect(0, self.points),
            SearchStep::Bisect { good, bad } => {
                let mid = good + (bad - good) / 2;
                if ok {
                    bisect(mid, bad)
                } else {
                    bisect(good, mid)
                }
            }
            done @ SearchStep::Done { .. } => done,
        };
    }

    /// The margin's grid index and bracket (once found).
    fn result(&self) -> (u64, Bracket) {
        match self.step {
            SearchStep::Done { index, bracket } => (index, bracket),
            _ => (0, Bracket::Below),
        }
    }
}

/// At most this many `[[margins]]` families per campaign.
pub const MAX_FAMILIES: usize = 32;

/// At most this many grid points per family.
pub const MAX_GRID_POINTS: u64 = 1_000_000;

/// A validated `[[margins]]` family.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginFamily {
    /// Its name.
    pub name: String,
    /// The scenario path searched.
    pub parameter: String,
    /// The benign end.
    pub from: f64,
    /// The harsh end.
    pub to: f64,
    /// The grid step (> 0).
    pub resolution: f64,
    /// `K`: grid points `0..=K`.
    pub points: u64,
    /// The unit, for tables.
    pub unit: String,
    /// The family's scenario changes, flattened to `(path, value)`.
    overrides: Vec<(String, toml::Value)>,
}

/// A number as TOML: an integer when it is whole (so integer keys such as
/// `plant.input_delay_samples` take it; float keys accept integers too), else a float.
pub(super) fn toml_number(x: f64) -> toml::Value {
    if x.fract() == 0.0 && x.abs() < 9.0e15 {
        toml::Value::Integer(x as i64)
    } else {
        toml::Value::Float(x)
    }
}

impl MarginFamily {
    /// Grid point `k` (`K`: `to`), rounded to three decimals below the resolution's
    /// (`0.003`, not `0.0030000000000000001`; neighbours stay apart).
    pub fn level(&self, k: u64) -> f64 {
        if k >= self.points {
            return self.to;
        }
        let x = self.from + self.direction() * self.resolution * k as f64;
        let decimals = (3.0 - self.resolution.log10().floor()).clamp(0.0, 17.0) as usize;
        format!("{x:.decimals$}").parse().unwrap_or(x)
    }

    /// `+1` when larger levels are harsher (`to > from`), `-1` when smaller ones are.
    pub fn direction(&self) -> f64 {
        if self.to >= self.from { 1.0 } else { -1.0 }
    }

    /// The scenario changes of this family at `level`: its overrides, then the level.
    fn changes(&self, level: f64) -> impl Iterator<Item = (&str, toml::Value)> {
        self.overrides
            .iter()
            .map(|(p, v)| (p.as_str(), v.clone()))
            .chain(std::iter::once((
                self.parameter.as_str(),
                toml_number(level),
            )))
    }

    /// Validate every family of a campaign: names unique and plain, ends finite and
    /// distinct, the grid at most [`MAX_GRID_POINTS`], and the first group's scenario valid
    /// at both ends (errors name `margins[i].KEY`).
    pub(super) fn all_of(specs: &[MarginSpec], groups: &[Group]) -> Result<Vec<Self>, Problem> {
        if specs.len() > MAX_FAMILIES {
            return Err(problem(
                "margins",
                format!("at most {MAX_FAMILIES} families (got {})", specs.len()),
            ));
        }
        let mut out: Vec<Self> = Vec::with_capacity(specs.len());
        for (i, spec) in specs.iter().enumerate() {
            let f = |k: &str| format!("margins[{i}].{k}");
            let plain = !spec.name.is_empty()
                && spec
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-'));
            if !plain {
                return Err(problem(
                    f("name"),
                    format!("must be letters, digits, `_` or `-` (got {:?})", spec.name),
                ));
            }
            if out.iter().any(|m| m.name == spec.name) {
                return Err(problem(f("name"), format!("`{}` is used twice", spec.name)));
            }
            for (key, x) in [("from", spec.from), ("to", spec.to)] {
                if !x.is_finite() {
                    return Err(problem(f(key), format!("must be finite (got {x})")));
                }
            }
            let span = (spec.to - spec.from).abs();
            if span == 0.0 {
                return Err(problem(f("to"), "must differ from `from`"));
            }
            let resolution = spec.resolution.unwrap_or(span / 128.0);
            if !(resolution.is_finite() && resolution > 0.0) {
                return Err(problem(
                    f("resolution"),
                    format!("must be > 0 (got {resolution})"),
                ));
            }
            let points = (span / resolution - 1e-9).ceil().max(1.0);
            if points > MAX_GRID_POINTS as f64 {
                return Err(problem(
                    f("resolution"),
                    format!(
                        "makes {points} grid points from `from` to `to`: at most {MAX_GRID_POINTS}"
                    ),
                ));
            }
            let mut overrides = Vec::new();
            super::load::leaves("", &spec.overrides, true, &mut overrides);
            let family = Self {
                name: spec.name.clone(),
                parameter: spec.parameter.clone(),
                from: spec.from,
                to: spec.to,
                resolution,
                points: points as u64,
                unit: spec.unit.clone(),
                overrides,
            };
            if let Some(g) = groups.first() {
                let base = Scenario::from_file_model(g.template.clone())
                    .map_err(|e| problem("scenario", e))?;
                // the ends, and the grid's first and last inner points (a resolution that is
                // not whole plant steps of a delay, or not whole for an integer key)
                let k = family.points;
                let inner = [1, k.saturating_sub(1)].map(|i| ("resolution", family.level(i)));
                for (key, level) in [("from", family.from), ("to", family.to)]
                    .into_iter()
                    .chain(inner.into_iter().filter(|_| k > 1))
                {
                    base.with_overrides(family.changes(level), "margins")
                        .map_err(|e| match e {
                            ScenarioError::Invalid { field, reason, .. } => problem(
                                f(key),
                                format!(
                                    "{} = {level} makes the scenario invalid: {field}: {reason}",
                                    family.parameter
                                ),
                            ),
                            other => problem(f(key), other),
                        })?;
                }
            }
            out.push(family);
        }
        Ok(out)
    }
}

/// Where a seed's margin lies in the searched range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Bracket {
    /// Between the ends: a success at the margin, a failure one grid step harsher.
    Within,
    /// The run fails at `from` already (margin `from`).
    Below,
    /// The run survives `to` (margin at least `to`).
    Above,
}

impl Bracket {
    /// `within`, `below`, `above`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Within => "within",
            Self::Below => "below",
            Self::Above => "above",
        }
    }
}

/// One seed's margin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeedMargin {
    /// The family's index in [`Campaign::margins`].
    pub family: usize,
    /// The group.
    pub group: usize,
    /// The controller's label.
    pub controller: String,
    /// The seed.
    pub seed: u64,
    /// The harshest level survived (see [`Bracket`]).
    pub margin: f64,
    /// Where it lies.
    pub bracket: Bracket,
    /// Runs the search made.
    pub runs: u32,
}

/// The margins of one group in one family, over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginSummary {
    /// The family's name.
    pub family: String,
    /// The parameter searched.
    pub parameter: String,
    /// Its unit.
    pub unit: String,
    /// The group.
    pub group: usize,
    /// The controller's label.
    pub controller: String,
    /// The group's swept values (empty when nothing is swept).
    pub setting: String,
    /// Seeds.
    pub seeds: u64,
    /// The family's benign end.
    pub from: f64,
    /// Its harsh end.
    pub to: f64,
    /// Median margin.
    pub median: f64,
    /// 10th percentile of the margins (numpy's linear quantile; when larger levels are
    /// harsher, 90 % of seeds reach at least it; when smaller ones are, [`Self::p90`] is).
    pub p10: f64,
    /// 90th percentile of the margins.
    pub p90: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
    /// Seeds failing at `from` already.
    pub below: u64,
    /// Seeds surviving `to` (their margin is a lower bound).
    pub above: u64,
    /// Runs made.
    pub runs: u64,
}

/// What `hybrid margins` computes: every seed's margin (family, group, seed order) and the
/// summaries (family, group order).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarginResult {
    /// Per seed.
    pub seeds: Vec<SeedMargin>,
    /// Per family and group.
    pub summaries: Vec<MarginSummary>,
}

impl MarginResult {
    /// The margins of family `family`, group `group`, in seed order.
    pub fn margins_of(&self, family: usize, group: usize) -> Vec<f64> {
        self.seeds
            .iter()
            .filter(|s| s.family == family && s.group == group)
            .map(|s| s.margin)
            .collect()
    }
}

impl Campaign {
    /// The scenario of family `family`, group `group`, seed index `k` at `level`: the
    /// campaign's run `group * seeds + k` with the family's overrides and the level written
    /// in.
    pub fn margin_scenario(
        &self,
        family: usize,
        group: usize,
        k: u64,
        level: f64,
    ) -> Result<Scenario, ScenarioError> {
        let fam = self
            .margins
            .get(family)
            .ok_or_else(|| ScenarioError::Invalid {
                file: self.origin.clone(),
                field: "margins".into(),
                reason: format!(
                    "no family {family} (the campaign has {})",
                    self.margins.len()
                ),
            })?;
        let id = group as u64 * self.seeds() + k;
        let run = self.scenario(id)?;
        let mut scenario = run.with_overrides(fam.changes(level), &self.origin)?;
        scenario.file.name = format!("{}-{}-run{id}", self.name(), fam.name);
        Ok(scenario)
    }

    /// Whether the run of family `family`, group `group`, seed index `k` at `level` meets
    /// the success criterion.
    fn survives(
        &self,
        family: usize,
        group: usize,
        k: u64,
        level: f64,
        stop: &AtomicBool,
    ) -> Result<bool, CampaignError> {
        let id = group as u64 * self.seeds() + k;
        let scenario = self
            .margin_scenario(family, group, k, level)
            .map_err(|e| CampaignError::Scenario { run: id, source: e })?;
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
        Ok(self
            .success
            .holds(r.status == ExitStatus::Completed, &r.metrics))
    }

    /// The margin of family `family` for group `group`, seed index `k` (the module docs'
    /// search).
    pub fn search_margin(
        &self,
        family: usize,
        group: usize,
        k: u64,
        stop: &AtomicBool,
    ) -> Result<SeedMargin, CampaignError> {
        let fam = &self.margins[family];
        let mut search = Search::new(fam.points);
        while let Some(i) = search.next() {
            let ok = self.survives(family, group, k, fam.level(i), stop)?;
            search.record(ok);
        }
        Ok(self.seed_margin(family, group, k, &search))
    }

    fn seed_margin(&self, family: usize, group: usize, k: u64, search: &Search) -> SeedMargin {
        let (index, bracket) = search.result();
        SeedMargin {
            family,
            group,
            controller: self.groups[group].controller.clone(),
            seed: self.file.first_seed + k,
            margin: self.margins[family].level(index),
            bracket,
            runs: search.runs,
        }
    }

    /// The margins of family `family` for an external controller's group, every seed's
    /// search advanced together: each round runs one level per seed still searching, all
    /// of them as one batch of lanes of the controller `binder` binds (the same searches,
    /// level for level, as [`Campaign::search_margin`] makes one by one).
    fn search_margins_bound(
        &self,
        family: usize,
        group: usize,
        binder: &dyn Binder,
        threads: usize,
        stop: &AtomicBool,
    ) -> Result<Vec<SeedMargin>, CampaignError> {
        let fam = &self.margins[family];
        let label = &self.groups[group].controller;
        let first_id = group as u64 * self.seeds();
        let mut searches: Vec<Search> =
            (0..self.seeds()).map(|_| Search::new(fam.points)).collect();
        loop {
            let due: Vec<(u64, u64)> = searches
                .iter()
                .enumerate()
                .filter_map(|(k, s)| s.next().map(|i| (k as u64, i)))
                .collect();
            if due.is_empty() {
                break;
            }
            let scenarios = due
                .iter()
                .map(|&(k, i)| {
                    self.margin_scenario(family, group, k, fam.level(i))
                        .map_err(|e| CampaignError::Scenario {
                            run: first_id + k,
                            source: e,
                        })
                })
                .collect::<Result<Vec<_>, _>>()?;
            let runs = super::run::run_lane_batch(&scenarios, label, binder, threads, stop)
                .map_err(|e| CampaignError::Sim {
                    run: first_id + super::run::lane_of(&e).map_or(due[0].0, |lane| due[lane].0),
                    source: e,
                })?;
            for (&(k, _), r) in due.iter().zip(runs) {
                if matches!(r.status, ExitStatus::Cancelled { .. }) {
                    return Err(CampaignError::Cancelled);
                }
                let ok = self
                    .success
                    .holds(r.status == ExitStatus::Completed, &r.metrics);
                searches[k as usize].record(ok);
            }
        }
        Ok(searches
            .iter()
            .enumerate()
            .map(|(k, s)| self.seed_margin(family, group, k as u64, s))
            .collect())
    }

    /// Every family's margins for every group and seed, on `threads` threads (results in
    /// family, group, seed order whatever the thread count). `on_done` is called from the
    /// workers after each seed's search; `Break` stops ([`CampaignError::Cancelled`]).
    pub fn run_margins(
        &self,
        threads: usize,
        on_done: &(dyn Fn(&SeedMargin) -> ControlFlow<()> + Sync),
    ) -> Result<MarginResult, CampaignError> {
        self.run_margins_bound(threads, on_done, &Unbound)
    }

    /// [`Campaign::run_margins`] with the controllers `binder` binds to the campaign's
    /// external entries: their groups' searches run as lanes ([`crate::sim::lanes`]), all
    /// seeds of a family and group per batch, after the built-in groups'.
    pub fn run_margins_bound(
        &self,
        threads: usize,
        on_done: &(dyn Fn(&SeedMargin) -> ControlFlow<()> + Sync),
        binder: &dyn Binder,
    ) -> Result<MarginResult, CampaignError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| CampaignError::Threads(e.to_string()))?;
        let stop = AtomicBool::new(false);
        let n = self.seeds();
        let external = |g: usize| self.groups[g].kind == ControllerKind::External;
        let tasks: Vec<(usize, usize, u64)> = (0..self.margins.len())
            .flat_map(|f| {
                (0..self.groups.len())
                    .filter(move |&g| !external(g))
                    .flat_map(move |g| (0..n).map(move |k| (f, g, k)))
            })
            .collect();
        let seeds: Vec<Result<SeedMargin, CampaignError>> = pool.install(|| {
            tasks
                .par_iter()
                .map(|&(f, g, k)| {
                    if stop.load(Ordering::Relaxed) {
                        return Err(CampaignError::Cancelled);
                    }
                    let m = self.search_margin(f, g, k, &stop)?;
                    if on_done(&m).is_break() {
                        stop.store(true, Ordering::Relaxed);
                    }
                    Ok(m)
                })
                .collect()
        });
        if stop.load(Ordering::Relaxed) {
            return Err(CampaignError::Cancelled);
        }
        let mut seeds: Vec<SeedMargin> = seeds.into_iter().collect::<Result<_, _>>()?;
        for f in 0..self.margins.len() {
            for g in (0..self.groups.len()).filter(|&g| external(g)) {
                let found = self.search_margins_bound(f, g, binder, threads, &stop)?;
                for m in found {
                    if on_done(&m).is_break() {
                        stop.store(true, Ordering::Relaxed);
                    }
                    seeds.push(m);
                }
                if stop.load(Ordering::Relaxed) {
                    return Err(CampaignError::Cancelled);
                }
            }
        }
        seeds.sort_by_key(|m| (m.family, m.group, m.seed));
        let summaries = self.summarize_margins(&seeds);
        Ok(MarginResult { seeds, summaries })
    }

    fn summarize_margins(&self, seeds: &[SeedMargin]) -> Vec<MarginSummary> {
        let mut out = Vec::new();
        for (f, fam) in self.margins.iter().enumerate() {
            for (g, group) in self.groups.iter().enumerate() {
                let mine: Vec<&SeedMargin> = seeds
                    .iter()
                    .filter(|s| s.family == f && s.group == g)
                    .collect();
                let mut v: Vec<f64> = mine.iter().map(|s| s.margin).collect();
                let count = |b: Bracket| mine.iter().filter(|s| s.bracket == b).count() as u64;
                let (min, max) = v
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                        (a.min(*x), b.max(*x))
                    });
                out.push(MarginSummary {
                    family: fam.name.clone(),
                    parameter: fam.parameter.clone(),
                    unit: fam.unit.clone(),
                    group: g,
                    controller: group.controller.clone(),
                    setting: group.describe(&self.swept),
                    from: fam.from,
                    to: fam.to,
                    seeds: mine.len() as u64,
                    median: quantile(&mut v, 0.5),
                    p10: quantile(&mut v, 0.1),
                    p90: quantile(&mut v, 0.9),
                    min,
                    max,
                    below: count(Bracket::Below),
                    above: count(Bracket::Above),
                    runs: mine.iter().map(|s| u64::from(s.runs)).sum(),
                });
            }
        }
        out
    }
}

/// A margin as text: `0.018`, `>= 0.5` (every seed survived the end), with `<` when some
/// seeds fail at the start.
pub fn margin_cell(s: &MarginSummary) -> String {
    let v = |x: f64| format!("{}", (x * 1e6).round() / 1e6);
    // "at least as harsh as": >= when larger levels are harsher, <= when smaller ones are
    let beyond = if s.to >= s.from { ">=" } else { "<=" };
    let above = if s.above == s.seeds && s.seeds > 0 {
        format!("{beyond} ")
    } else {
        String::new()
    };
    let below = if s.below > 0 {
        format!(" ({} <)", s.below)
    } else {
        String::new()
    };
    let partial = if s.above > 0 && s.above < s.seeds {
        format!(" ({} {beyond})", s.above)
    } else {
        String::new()
    };
    format!(
        "{above}{} [{}, {}]{below}{partial}",
        v(s.median),
        v(s.p10),
        v(s.p90)
    )
}

/// The margins as a text table: one row per family, one column per group (controller and
/// setting), each cell the median and `[p10, p90]` over the seeds (what `hybrid margins`
/// prints and Python's `MarginResult.table` gives).
pub fn margin_table(campaign: &Campaign, summaries: &[MarginSummary]) -> String {
    let groups: Vec<String> = campaign
        .groups
        .iter()
        .map(|g| g.label(&campaign.swept))
        .collect();
    let mut rows: Vec<Vec<String>> = vec![
        ["family", "parameter", "range"]
            .iter()
            .map(|s| s.to_string())
            .chain(groups.iter().cloned())
            .collect(),
    ];
    for fam in &campaign.margins {
        let unit = if fam.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", fam.unit)
        };
        let mut row = vec![
            fam.name.clone(),
            format!("{}{unit}", fam.parameter),
            format!("{} -> {}", fam.from, fam.to),
        ];
        for g in 0..campaign.groups.len() {
            row.push(
                summaries
                    .iter()
                    .find(|s| s.group == g && s.family == fam.name)
                    .map_or_else(String::new, margin_cell),
            );
        }
        rows.push(row);
    }
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    rows.iter()
        .map(|r| {
            r.iter()
                .zip(&widths)
                .map(|(s, w)| format!("{s:<w$}"))
                .collect::<Vec<_>>()
                .join("  ")
                .trim_end()
                .to_string()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The one-row-per-seed table of a margin search: `family`, `parameter`, `group`,
/// `controller`, `seed`, `margin`, `bracket`, `runs` (what the CLI writes to CSV and
/// Python returns).
pub fn margin_columns(campaign: &Campaign, result: &MarginResult) -> Vec<Column> {
    let s = &result.seeds;
    let fam = |m: &SeedMargin| &campaign.margins[m.family];
    vec![
        Column {
            name: "family".into(),
            values: ColumnValues::Str(s.iter().map(|m| fam(m).name.clone()).collect()),
        },
        Column {
            name: "parameter".into(),
            values: ColumnValues::Str(s.iter().map(|m| fam(m).parameter.clone()).collect()),
        },
        Column {
            name: "group".into(),
            values: ColumnValues::U64(s.iter().map(|m| m.group as u64).collect()),
        },
        Column {
            name: "controller".into(),
            values: ColumnValues::Str(s.iter().map(|m| m.controller.clone()).collect()),
        },
        Column {
            name: "seed".into(),
            values: ColumnValues::U64(s.iter().map(|m| m.seed).collect()),
        },
        Column {
            name: "margin".into(),
            values: ColumnValues::F64(s.iter().map(|m| m.margin).collect()),
        },
        Column {
            name: "bracket".into(),
            values: ColumnValues::Str(s.iter().map(|m| m.bracket.name().to_string()).collect()),
        },
        Column {
            name: "runs".into(),
            values: ColumnValues::U64(s.iter().map(|m| u64::from(m.runs)).collect()),
        },
    ]
}
