//! `hybrid replay LOG.ulg`: a PX4 flight log's attitude loop replayed open loop through
//! the law its firmware ran, against the rate setpoints PX4 logged, then through the hybrid
//! law ([`hybrid_ulog::replay`] does the work; `docs/design/px4-attitude-versions.md` says
//! which law and timing each PX4 version follows). Prints the agreement table (or `--json`),
//! writes an MCAP log that overlays logged and replayed signals under PX4's topic names
//! ([`hybrid_mcap::replay`]) and, with `--plot`, draws the comparison.

use crate::Failure;
use crate::plot::kit::{
    Canvas, KEY, LegendEntry, Line, MAX_POINTS, Panel, Series, YTicks, decimate, draw_stacked,
    frame,
};
use crate::plot::{Drawn, PlotFormat, Render, colour, ensure_font, write_image};
use anyhow::{Context, Result};
use clap::Args;
use hybrid_ulog::replay::{self, Replay, ReplayOptions, Semantics};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// A PX4 flight log (.ulg).
    #[arg(value_name = "LOG.ulg")]
    log: PathBuf,
    /// Hysteresis half-width of the hybrid law.
    #[arg(long, value_name = "DELTA", default_value_t = 0.11)]
    delta: f64,
    /// The semantics of PX4's attitude loop to replay with (default: detected from the
    /// log's version): quaternion (v1.12+), quaternion-v1.11 (v1.8-v1.11) or legacy-dcm
    /// (up to v1.7).
    #[arg(long, value_name = "NAME", value_parser = parse_semantics)]
    semantics: Option<Semantics>,
    /// Replay a truncated log (one that ends partway through a record, as after a power
    /// loss) up to its last whole record instead of refusing it.
    #[arg(long)]
    allow_truncated: bool,
    /// Inputs at most this old count as fresh (the table's fresh columns), in ms.
    #[arg(long, value_name = "MS", default_value_t = 5.0)]
    fresh_ms: f64,
    /// Where to write the MCAP overlay (default: runs/replay/STEM.mcap, STEM the log's
    /// file name without .ulg).
    #[arg(long, short = 'o', value_name = "PATH")]
    output: Option<PathBuf>,
    /// Do not write the MCAP overlay.
    #[arg(long, conflicts_with = "output")]
    no_log: bool,
    /// Print the summary as JSON on stdout instead of the table (a `log` field gives the
    /// MCAP path or null).
    #[arg(long)]
    json: bool,
    /// Draw the comparison: STEM-replay-rates and STEM-replay-logic in the plot directory.
    #[arg(long)]
    plot: bool,
    /// Directory of the figures (created if missing).
    #[arg(long, value_name = "DIR", default_value = "plots", requires = "plot")]
    plot_dir: PathBuf,
    /// Image format; repeat for several (default: png).
    #[arg(long, value_enum, value_name = "FORMAT", requires = "plot")]
    format: Vec<PlotFormat>,
}

fn parse_semantics(name: &str) -> Result<Semantics, String> {
    Semantics::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Semantics::ALL.iter().map(|s| s.name()).collect();
        format!("unknown semantics {name:?}; one of {}", names.join(", "))
    })
}

/// The log's file name without `.ulg`, kept to letters, digits, `.`, `-` and `_` (so the
/// default output stays inside `runs/replay/`).
fn stem(log: &Path) -> String {
    let raw = log
        .file_stem()
        .map_or_else(|| "log".to_string(), |s| s.to_string_lossy().into_owned());
    let clean: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .take(100)
        .collect();
    if clean.is_empty() || clean.starts_with('.') {
        format!("log{clean}")
    } else {
        clean
    }
}

/// `hybrid replay`.
pub fn command(args: &ReplayArgs) -> Result<(), Failure> {
    if !(args.fresh_ms.is_finite() && args.fresh_ms >= 0.0) {
        return Err(Failure::Input(format!(
            "--fresh-ms: must be a number of milliseconds >= 0 (got {})",
            args.fresh_ms
        )));
    }
    if !(args.delta.is_finite() && args.delta >= 0.0) {
        return Err(Failure::Input(format!(
            "--delta: must be a finite number >= 0 (got {})",
            args.delta
        )));
    }
    crate::check_log_path(args.output.as_deref(), "--output")?;
    let log = hybrid_ulog::read(&args.log, replay::REPLAY_TOPICS)
        .map_err(|e| Failure::Input(e.to_string()))?;
    let options = ReplayOptions {
        delta: args.delta,
        semantics: args.semantics,
        fresh_age_s: args.fresh_ms * 1e-3,
        allow_truncated: args.allow_truncated,
    };
    let result = replay::replay(&log, &options).map_err(|e| match e {
        replay::ReplayError::Truncated { .. } => Failure::Input(
            e.to_string()
                .replace("allow truncated logs", "pass --allow-truncated"),
        ),
        e => Failure::Input(e.to_string()),
    })?;
    let stem = stem(&args.log);
    let mcap = (!args.no_log).then(|| {
        args.output.clone().unwrap_or_else(|| {
            Path::new("runs")
                .join("replay")
                .join(format!("{stem}.mcap"))
        })
    });
    if let Some(path) = &mcap {
        hybrid_mcap::replay::write_replay_file(path, &result).map_err(|e| match e {
            hybrid_mcap::LogError::Io { .. } | hybrid_mcap::LogError::NoSpace { .. } => {
                Failure::Run(e.to_string())
            }
            e => Failure::Run(format!("writing {}: {e}", path.display())),
        })?;
    }
    let mut figures = Vec::new();
    if args.plot {
        let formats = if args.format.is_empty() {
            vec![PlotFormat::Png]
        } else {
            args.format.clone()
        };
        figures = draw(&result, &args.plot_dir, &stem, &formats)
            .map_err(|e| Failure::Run(format!("{e:#}")))?;
    }
    if args.json {
        let mut value = serde_json::to_value(&result)
            .map_err(|e| Failure::Run(format!("encoding the summary: {e}")))?;
        if let Some(obj) = value.as_object_mut() {
            obj.insert(
                "log".into(),
                mcap.as_ref()
                    .map_or(serde_json::Value::Null, |p| p.display().to_string().into()),
            );
        }
        println!("{value}");
    } else {
        println!("{}", replay::table(&result));
        if let Some(path) = &mcap {
            println!("\nlog: {}", path.display());
        }
        for f in &figures {
            println!("figure: {}", f.display());
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Figures.

#[derive(Clone, Copy)]
enum Figure {
    Rates,
    Logic,
}

impl Figure {
    fn name(self) -> &'static str {
        match self {
            Self::Rates => "replay-rates",
            Self::Logic => "replay-logic",
        }
    }
}

struct ReplayFigure<'a> {
    replay: &'a Replay,
    figure: Figure,
    t0_us: u64,
    t: Range<f64>,
}

/// Draw the two figures into `dir` as `{stem}-replay-rates.{ext}`, `{stem}-replay-logic.{ext}`.
fn draw(replay: &Replay, dir: &Path, stem: &str, formats: &[PlotFormat]) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the plot directory {}", dir.display()))?;
    let t0_us = replay.samples.first().map_or(0, |s| s.t_us);
    let t1 = replay
        .samples
        .last()
        .map_or(1.0, |s| (s.t_us - t0_us) as f64 * 1e-6);
    let mut written = Vec::new();
    for figure in [Figure::Rates, Figure::Logic] {
        let image = ReplayFigure {
            replay,
            figure,
            t0_us,
            t: 0.0..t1.max(1e-3),
        };
        let mut once = Vec::new();
        for &format in formats {
            if once.contains(&format) {
                continue;
            }
            once.push(format);
            let path = dir.join(format!("{stem}-{}.{}", figure.name(), format.extension()));
            write_image(&image, (1400, 1000), format, dir, &path)
                .with_context(|| format!("cannot draw {}", path.display()))?;
            written.push(path);
        }
    }
    Ok(written)
}

impl ReplayFigure<'_> {
    fn series(&self, value: impl Fn(&replay::ReplaySample) -> f64) -> Vec<(f64, f64)> {
        let points = self
            .replay
            .samples
            .iter()
            .map(|s| ((s.t_us - self.t0_us) as f64 * 1e-6, value(s)))
            .filter(|(_, v)| v.is_finite())
            .collect();
        decimate(points, MAX_POINTS)
    }

    fn caption(&self, what: &str) -> String {
        let r = self.replay;
        let file = Path::new(&r.file)
            .file_name()
            .map_or_else(|| r.file.clone(), |f| f.to_string_lossy().into_owned());
        format!(
            "{file}: {what}\nPX4 {}, {} semantics; t = 0 at log time {:.3} s",
            r.px4_version.as_deref().unwrap_or("(no version)"),
            r.semantics.name(),
            self.t0_us as f64 * 1e-6
        )
    }

    fn rates<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let names = [
            "roll rate sp [rad/s]",
            "pitch rate sp [rad/s]",
            "yaw rate sp [rad/s]",
        ];
        let mut panels = Vec::new();
        for (axis, name) in names.iter().enumerate() {
            let mut panel = Panel::new(*name);
            panel
                .series
                .push(Series::new(self.series(|s| s.logged[axis]), KEY, Line::Solid).width(3));
            panel.series.push(Series::new(
                self.series(|s| s.hybrid[axis]),
                colour(1),
                Line::Solid,
            ));
            panel.series.push(Series::new(
                self.series(|s| s.replayed[axis]),
                colour(0),
                Line::Dashed,
            ));
            panels.push(panel);
        }
        let legend = [
            LegendEntry::new("PX4 (logged)", KEY, Line::Solid),
            LegendEntry::new(
                format!("replayed ({})", self.replay.semantics.name()),
                colour(0),
                Line::Dashed,
            ),
            LegendEntry::new(
                format!("hybrid δ = {}", self.replay.hybrid.delta),
                colour(1),
                Line::Solid,
            ),
        ];
        let body = frame(
            root,
            &self.caption("rate setpoints, logged and replayed"),
            &legend,
        )?;
        draw_stacked(&body, &panels, self.t.clone())
    }

    fn logic<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let mut eta = Panel::new("η_e");
        eta.y_range = Some(-1.05..1.05);
        eta.series.push(Series::new(
            self.series(|s| s.eta_e),
            colour(0),
            Line::Solid,
        ));
        let mut sign = Panel::new("sign");
        sign.y_range = Some(-1.3..1.3);
        sign.ticks = YTicks::PlusMinusOne;
        sign.series.push(Series::new(
            self.series(|s| f64::from(s.baseline_sign) * 1.04),
            colour(0),
            Line::Solid,
        ));
        sign.series.push(Series::new(
            self.series(|s| f64::from(s.hybrid_h) * 0.96),
            colour(1),
            Line::Solid,
        ));
        let mut error = Panel::new("|replay − log| [rad/s]");
        error.from_zero = true;
        for axis in 0..3 {
            error.series.push(Series::new(
                self.series(|s| (s.replayed[axis] - s.logged[axis]).abs()),
                colour(2 + axis),
                Line::Solid,
            ));
        }
        let legend = [
            LegendEntry::new("baseline sign / η_e", colour(0), Line::Solid),
            LegendEntry::new(
                format!("hybrid h (δ = {})", self.replay.hybrid.delta),
                colour(1),
                Line::Solid,
            ),
            LegendEntry::new("error roll", colour(2), Line::Solid),
            LegendEntry::new("pitch", colour(3), Line::Solid),
            LegendEntry::new("yaw", colour(4), Line::Solid),
        ];
        let body = frame(
            root,
            &self.caption("error quaternion, signs, replay error"),
            &legend,
        )?;
        draw_stacked(&body, &[eta, sign, error], self.t.clone())
    }
}

impl Render for ReplayFigure<'_> {
    fn render<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).drawn()?;
        match self.figure {
            Figure::Rates => self.rates(root),
            Figure::Logic => self.logic(root),
        }
    }
}
