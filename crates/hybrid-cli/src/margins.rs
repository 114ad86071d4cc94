//! `hybrid margins`: the margin searches of a campaign's `[[margins]]`
//! (`quad_sim::experiment::campaign`'s margins module): for every family, group and seed the harshest
//! level survived, found by bisection. Prints one row per family (the median and the
//! 10th-90th percentiles of each controller's margin over the seeds) and writes into the
//! output directory (default `campaigns/NAME/margins/`), atomically and only once every
//! search has finished:
//!
//! | file | what |
//! |---|---|
//! | `margins.csv` | one row per family, group and seed: `margin_columns` |
//! | `margin_summary.csv` | one row per family and group: every `MarginSummary` field |
//! | `campaign.toml` | the campaign, self-contained |
//! | `plots/margins_box.EXT` | per family, a box per controller: quartiles, median, range, every seed's margin |
//! | `plots/margins_survival.EXT` | per family, the share of seeds surviving each level |

use crate::campaign::{load, runs_csv, write_atomic};
use crate::plot::PlotFormat;
use crate::plot::kit::{
    Canvas, Drawn, LegendEntry, Line, Panel, Render, Series, colour, draw_panel, ensure_font,
    frame, pad_range, write_image,
};
use crate::{Failure, interrupted, keep_going, progress_bar_with};
use anyhow::{Context, Result};
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;
use quad_sim::Campaign;
use quad_sim::experiment::campaign::{MarginResult, margin_columns, margin_table, quantile};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Args)]
pub struct MarginsArgs {
    /// A campaign file (.toml) with `[[margins]]`, or a bundled campaign name.
    #[arg(value_name = "CAMPAIGN")]
    campaign: String,
    /// Output directory (default: campaigns/NAME/margins).
    #[arg(long, short = 'o', value_name = "DIR")]
    output: Option<PathBuf>,
    /// Seeds per group instead of the campaign's.
    #[arg(long, value_name = "N")]
    seeds: Option<u64>,
    /// Worker threads (default: one per core); the numbers do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=4096))]
    threads: Option<u64>,
    /// Print the summaries as JSON (one object per family and group) instead of the table.
    #[arg(long)]
    json: bool,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
    /// Image format of the plots.
    #[arg(long, value_enum, value_name = "FORMAT", default_value = "png")]
    plot_format: PlotFormat,
    /// No progress bar (it is shown on stderr only when stderr is a terminal).
    #[arg(long, short = 'q')]
    quiet: bool,
}

/// `hybrid margins`.
pub fn command(args: &MarginsArgs) -> Result<(), Failure> {
    let (campaign, source) = load(&args.campaign, args.seeds)?;
    if campaign.margins.is_empty() {
        return Err(Failure::Input(format!(
            "{}: no [[margins]] to search (give a family: name, parameter, from, to; \
             `hybrid campaign` runs its grid)",
            campaign.origin
        )));
    }
    let dir = args
        .output
        .clone()
        .unwrap_or_else(|| Path::new("campaigns").join(campaign.name()).join("margins"));
    if dir.exists() && !dir.is_dir() {
        return Err(Failure::Input(format!(
            "-o {}: is a file; give a directory",
            dir.display()
        )));
    }
    let threads = args
        .threads
        .map_or_else(quad_sim::sim::batch::default_threads, |n| n as usize);
    let searches = campaign.margins.len() as u64 * campaign.groups.len() as u64 * campaign.seeds();
    if !args.json {
        println!(
            "{} ({source}; scenario {}): {} families x {} groups x {} seeds = {searches} searches, \
             {threads} threads; success: {}",
            campaign.name(),
            campaign.scenario_source,
            campaign.margins.len(),
            campaign.groups.len(),
            campaign.seeds(),
            campaign.success.describe()
        );
    }
    let started = Instant::now();
    let result = search_all(&campaign, searches, threads, args.quiet)?;
    let wall = started.elapsed().as_secs_f64();
    let files = outputs(&campaign, &result)?;
    if interrupted() {
        return Err(Failure::Interrupted);
    }
    if args.json {
        let text = serde_json::to_string_pretty(&result.summaries)
            .map_err(|e| Failure::Run(format!("encoding JSON: {e}")))?;
        println!("{text}");
    } else {
        println!("{}", margin_table(&campaign, &result.summaries));
        let runs: u64 = result.summaries.iter().map(|s| s.runs).sum();
        println!(
            "{searches} searches, {runs} runs in {wall:.2} s on {threads} threads; margin: the \
             harshest level survived, median [p10, p90] over seeds; `>=` / `<=`: seeds survive \
             the range's harsh end (a bound), `(n <)`: n seeds fail at its benign end"
        );
    }
    for (name, bytes) in &files {
        write_atomic(&dir.join(name), bytes).map_err(|e| Failure::Run(format!("{e:#}")))?;
    }
    let mut written: Vec<String> = files.iter().map(|(n, _)| n.display().to_string()).collect();
    if !args.no_plots {
        let plots = dir.join("plots");
        let paths = draw(&campaign, &result, &plots, args.plot_format)
            .map_err(|e| Failure::Run(format!("plotting into {}: {e:#}", plots.display())))?;
        let names: Vec<String> = paths
            .iter()
            .filter_map(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .collect();
        written.push(format!("plots/ ({})", names.join(", ")));
    }
    if args.json {
        eprintln!("wrote {}: {}", dir.display(), written.join(", "));
    } else {
        println!("wrote {}: {}", dir.display(), written.join(", "));
    }
    Ok(())
}

fn search_all(
    campaign: &Campaign,
    searches: u64,
    threads: usize,
    quiet: bool,
) -> Result<MarginResult, Failure> {
    let bar = progress_bar_with(
        searches,
        quiet,
        "{spinner} {msg} [{bar:30}] {pos}/{len} searches, {elapsed} (eta {eta})",
    );
    bar.set_message(campaign.name().to_string());
    let started = Instant::now();
    let result = campaign.run_margins(threads, &|_| {
        bar.inc(1);
        keep_going(&bar, started, quiet)
    });
    bar.finish_and_clear();
    if interrupted() {
        return Err(Failure::Interrupted);
    }
    result.map_err(|e| crate::campaign::failure(campaign, e))
}

/// `margins.csv`, `margin_summary.csv`, `campaign.toml`.
fn outputs(campaign: &Campaign, result: &MarginResult) -> Result<Vec<(PathBuf, Vec<u8>)>, Failure> {
    let encode =
        |what: &str, e: &dyn std::fmt::Display| Failure::Run(format!("encoding {what}: {e}"));
    let per_seed =
        runs_csv(&margin_columns(campaign, result)).map_err(|e| encode("margins.csv", &e))?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for s in &result.summaries {
        w.serialize(s)
            .map_err(|e| encode("margin_summary.csv", &e))?;
    }
    let summary = w
        .into_inner()
        .map_err(|e| encode("margin_summary.csv", &e.into_error()))?;
    Ok(vec![
        (PathBuf::from("margins.csv"), per_seed),
        (PathBuf::from("margin_summary.csv"), summary),
        (
            PathBuf::from("campaign.toml"),
            campaign.to_toml().into_bytes(),
        ),
    ])
}

// ---------------------------------------------------------------------------------------
// Plots

#[derive(Clone, Copy, PartialEq, Eq)]
enum Figure {
    Box,
    Survival,
}

struct Figures<'a> {
    campaign: &'a Campaign,
    result: &'a MarginResult,
}

impl Figure {
    fn name(self) -> &'static str {
        match self {
            Self::Box => "margins_box",
            Self::Survival => "margins_survival",
        }
    }
}

fn draw(
    campaign: &Campaign,
    result: &MarginResult,
    dir: &Path,
    format: PlotFormat,
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the plot directory {}", dir.display()))?;
    let figures = Figures { campaign, result };
    let height = 160 + 330 * campaign.margins.len() as u32;
    let mut written = Vec::new();
    for figure in [Figure::Box, Figure::Survival] {
        let path = dir.join(format!("{}.{}", figure.name(), format.extension()));
        write_image(&(&figures, figure), (1200, height), format, dir, &path)
            .with_context(|| format!("cannot draw {}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}

impl Figures<'_> {
    /// Each group's label: `controller` or `controller, setting`.
    fn labels(&self) -> Vec<String> {
        self.campaign
            .groups
            .iter()
            .map(|group| group.label(&self.campaign.swept))
            .collect()
    }

    fn legend(&self) -> Vec<LegendEntry> {
        self.labels()
            .into_iter()
            .enumerate()
            .map(|(g, label)| LegendEntry::new(label, colour(g), Line::Solid))
            .collect()
    }

    fn caption(&self, what: &str) -> String {
        format!(
            "{}: {what}\n{} seeds per group; success: {}",
            self.campaign.name(),
            self.campaign.seeds(),
            self.campaign.success.describe()
        )
    }

    fn y_desc(&self, f: usize) -> String {
        let fam = &self.campaign.margins[f];
        if fam.unit.is_empty() {
            format!("{} margin", fam.name)
        } else {
            format!("{} margin [{}]", fam.name, fam.unit)
        }
    }

    /// Per family: a box per group at x = 1, 2, ...: the quartiles, the median, whiskers to
    /// the extremes, every seed's margin as a marker.
    fn boxes<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let body = frame(
            root,
            &self.caption("margin per seed (box: quartiles and median; whiskers: range)"),
            &self.legend(),
        )?;
        let n = self.campaign.margins.len();
        let areas = body.split_evenly((n.max(1), 1));
        let groups = self.campaign.groups.len();
        for (f, area) in areas.iter().enumerate().take(n) {
            let mut panel = Panel::new(self.y_desc(f));
            panel.x_names = self.labels();
            for g in 0..groups {
                let mut v = self.result.margins_of(f, g);
                if v.is_empty() {
                    continue;
                }
                let x = (g + 1) as f64;
                let c = colour(g);
                let (q1, med, q3) = (
                    quantile(&mut v, 0.25),
                    quantile(&mut v, 0.5),
                    quantile(&mut v, 0.75),
                );
                let (lo, hi) = (v[0], v[v.len() - 1]);
                let w = 0.25;
                panel.series.push(Series::new(
                    vec![
                        (x - w, q1),
                        (x + w, q1),
                        (x + w, q3),
                        (x - w, q3),
                        (x - w, q1),
                    ],
                    c,
                    Line::Solid,
                ));
                panel
                    .series
                    .push(Series::new(vec![(x - w, med), (x + w, med)], c, Line::Solid).width(4));
                panel.series.push(Series::segmented(
                    vec![vec![(x, lo), (x, q1)], vec![(x, q3), (x, hi)]],
                    c,
                    Line::Solid,
                ));
                let k = v.len().max(2) as f64;
                let seeds: Vec<(f64, f64)> = self
                    .result
                    .margins_of(f, g)
                    .into_iter()
                    .enumerate()
                    .map(|(i, m)| (x + 0.35 + 0.1 * (i as f64 / (k - 1.0) - 0.5), m))
                    .collect();
                panel.series.push(Series::new(seeds, c, Line::Marker));
            }
            let bottom = f + 1 == n;
            draw_panel(
                area,
                &panel,
                0.4..groups as f64 + 0.8,
                bottom.then_some("controller"),
            )?;
        }
        Ok(())
    }

    /// Per family: the share of seeds whose margin is at least each level, a step curve per
    /// group from the range's start to its end.
    fn survival<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let body = frame(
            root,
            &self.caption("success against level: share of seeds surviving it"),
            &self.legend(),
        )?;
        let n = self.campaign.margins.len();
        let areas = body.split_evenly((n.max(1), 1));
        for (f, area) in areas.iter().enumerate().take(n) {
            let fam = &self.campaign.margins[f];
            let mut panel = Panel::new("survive [% of seeds]");
            panel.y_range = Some(-3.0..103.0);
            let (a, b) = (fam.from.min(fam.to), fam.from.max(fam.to));
            let harsher = |m: f64, level: f64| {
                if fam.to >= fam.from {
                    m >= level
                } else {
                    m <= level
                }
            };
            for g in 0..self.campaign.groups.len() {
                let v = self.result.margins_of(f, g);
                if v.is_empty() {
                    continue;
                }
                let steps = 400;
                let points: Vec<(f64, f64)> = (0..=steps)
                    .map(|i| {
                        let level = a + (b - a) * i as f64 / steps as f64;
                        let ok = v.iter().filter(|&&m| harsher(m, level)).count();
                        (level, 100.0 * ok as f64 / v.len() as f64)
                    })
                    .collect();
                let k = self.campaign.groups.len();
                panel.series.push(
                    Series::new(points, colour(g), Line::Solid)
                        .width(crate::plot::kit::solid_width(g, k)),
                );
            }
            let desc = format!(
                "{} ({})",
                self.y_desc(f).replace(" margin", ""),
                fam.parameter
            );
            draw_panel(area, &panel, pad_range(a, b), Some(desc.as_str()))?;
        }
        Ok(())
    }
}

impl Render for (&Figures<'_>, Figure) {
    fn render<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (f, figure) = *self;
        root.fill(&WHITE).drawn()?;
        match figure {
            Figure::Box => f.boxes(root),
            Figure::Survival => f.survival(root),
        }
    }
}
