//! `hybrid loops`: the loop analysis of [`quad_sim::experiment::loops`] as a table per controller, as
//! JSON, and as Bode plots (magnitude and phase of each loop per axis, crossover and margins
//! marked). Thin: the numbers are `quad_sim`'s.

use crate::plot::{Drawn, PlotFormat, Render, colour, ensure_font, font, write_image};
use crate::table::opt;
use crate::{Failure, load};
use anyhow::{Context, Result};
use clap::Args;
use comfy_table::{CellAlignment, Table, presets};
use plotters::coord::Shift;
use plotters::prelude::*;
use quad_sim::experiment::loops::{self, AxisLoops, ControllerLoops, LoopAnalysis, Pole};
use serde_json::{Value, json};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// `hybrid loops` arguments.
#[derive(Debug, Args)]
pub struct LoopsArgs {
    /// A scenario file (.toml), a bundled scenario name, or a log written by `hybrid run`.
    #[arg(value_name = "SCENARIO")]
    scenario: String,
    /// Analyse only this controller (by label); repeat for several (default: all).
    #[arg(long = "controller", short = 'c', value_name = "NAME")]
    controllers: Vec<String>,
    /// Print the figures as one JSON document instead of tables.
    #[arg(long)]
    json: bool,
    /// Draw a Bode plot per controller (rate and attitude loops, every axis).
    #[arg(long)]
    plot: bool,
    /// Directory of the plots (created if missing).
    #[arg(
        long,
        short = 'o',
        value_name = "DIR",
        default_value = "plots",
        requires = "plot"
    )]
    output: PathBuf,
    /// Image format; repeat for several (default: png and svg).
    #[arg(long, value_enum, value_name = "FORMAT", requires = "plot")]
    format: Vec<PlotFormat>,
}

/// Run `hybrid loops`.
pub fn command(args: &LoopsArgs) -> Result<(), Failure> {
    if args.plot && args.output.is_file() {
        return Err(Failure::Input(format!(
            "-o {}: is a file; give a directory",
            args.output.display()
        )));
    }
    let loaded = load(&args.scenario)?;
    let scenario = &loaded.scenario;
    let wanted = if args.controllers.is_empty() {
        loaded.controllers.clone()
    } else {
        args.controllers.clone()
    };
    let indices = quad_sim::sim::engine::select_controllers(scenario, &wanted)
        .map_err(|e| Failure::Input(format!("{}: --controller {e}", scenario.file.name)))?;
    let results = loops::analyze_selected(scenario, &indices)
        .map_err(|e| Failure::Input(format!("{}: {e}", scenario.file.name)))?;
    if args.json {
        let doc = json!({
            "scenario": scenario.file.name,
            "source": loaded.source,
            "controllers": results.iter().map(controller_json).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&doc)
            .map_err(|e| Failure::Run(format!("encoding the report: {e}")))?;
        println!("{text}");
    } else {
        println!("{}", heading(scenario, &loaded.source));
        if let Some(note) = scenario.plant.assumption() {
            println!("note: {note}");
        }
        for r in &results {
            println!();
            println!("{}", controller_heading(r));
            println!("{}", table(r));
        }
    }
    if args.plot {
        let formats = if args.format.is_empty() {
            vec![PlotFormat::Png, PlotFormat::Svg]
        } else {
            args.format.clone()
        };
        let written = draw(&results, &scenario.file.name, &args.output, &formats)
            .map_err(|e| Failure::Run(format!("plotting into {}: {e:#}", args.output.display())))?;
        for path in written {
            if args.json {
                eprintln!("{}", path.display());
            } else {
                println!("{}", path.display());
            }
        }
    }
    Ok(())
}

fn heading(scenario: &quad_sim::Scenario, source: &str) -> String {
    let t = &scenario.timing;
    format!(
        "{} ({source}): loops linearized about the setpoint; plant {} Hz, rate loop {} Hz, attitude loop {} Hz",
        scenario.file.name,
        t.plant_hz,
        f64::from(t.plant_hz) / f64::from(t.rate_divider),
        f64::from(t.plant_hz) / f64::from(t.attitude_divider),
    )
}

fn controller_heading(r: &ControllerLoops) -> String {
    let verdict = if r.stable {
        "stable"
    } else {
        "UNSTABLE: a closed-loop pole is outside the unit circle"
    };
    let coupled = if r.coupled {
        " (axes coupled: poles of the whole loop below)"
    } else {
        ""
    };
    format!("{} ({}): {verdict}{coupled}", r.label, r.kind.name())
}

fn pole_text(p: &Pole) -> String {
    let s = if p.s.im.abs() > 1e-9 {
        format!("{:.3} +- {:.3}j", p.s.re, p.s.im.abs())
    } else {
        format!("{:.3}", p.s.re)
    };
    let flag = if p.is_unstable() { " UNSTABLE" } else { "" };
    format!(
        "{s} (wn {:.3}, zeta {:.3}){flag}",
        p.natural_frequency_rad_s, p.damping
    )
}

/// The number of poles shown per axis (the slowest, one of each pair).
const POLES_SHOWN: usize = 3;

fn table(r: &ControllerLoops) -> Table {
    let mut table = Table::new();
    table.load_preset(presets::ASCII_MARKDOWN);
    table.set_header(vec![
        "axis",
        "loop",
        "crossover [rad/s]",
        "PM [deg]",
        "GM [dB] (at rad/s)",
        "delay margin [ms] (rate samples)",
        "open-loop unstable",
        "dominant closed-loop poles [rad/s]",
    ]);
    for a in &r.axes {
        let poles = a
            .dominant_poles(POLES_SHOWN)
            .iter()
            .map(pole_text)
            .collect::<Vec<_>>()
            .join("; ");
        let mut first = true;
        for l in [a.rate.as_ref(), Some(&a.attitude)].into_iter().flatten() {
            let m = &l.margins;
            table.add_row(vec![
                a.axis.to_string(),
                l.kind.name().to_string(),
                opt(m.crossover_rad_s, 2),
                opt(m.phase_margin_deg, 1),
                match (m.gain_margin_db, m.gain_margin_frequency_rad_s) {
                    (Some(g), Some(w)) => format!("{g:.1} ({w:.0})"),
                    _ => "-".into(),
                },
                match (m.delay_margin_s, m.delay_margin_rate_samples) {
                    (Some(d), Some(n)) => format!("{:.1} ({n:.1})", d * 1e3),
                    _ => "-".into(),
                },
                l.open_loop_unstable_poles.to_string(),
                if first { poles.clone() } else { String::new() },
            ]);
            first = false;
        }
    }
    if r.coupled {
        let all = loops::dominant(&r.poles, 2 * POLES_SHOWN)
            .iter()
            .map(pole_text)
            .collect::<Vec<_>>()
            .join("; ");
        table.add_row(vec![
            "all".into(),
            "closed".into(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            String::new(),
            all,
        ]);
    }
    for i in 2..7 {
        if let Some(col) = table.column_mut(i) {
            col.set_cell_alignment(CellAlignment::Right);
        }
    }
    table
}

fn pole_json(p: &Pole) -> Value {
    json!({
        "re": p.s.re,
        "im": p.s.im,
        "z_re": p.z.re,
        "z_im": p.z.im,
        "natural_frequency_rad_s": p.natural_frequency_rad_s,
        "damping": p.damping,
        "unstable": p.is_unstable(),
    })
}

fn loop_json(l: &LoopAnalysis) -> Value {
    let m = &l.margins;
    json!({
        "loop": l.kind.name(),
        "sample_period_s": l.sample_period_s,
        "crossover_rad_s": m.crossover_rad_s,
        "phase_margin_deg": m.phase_margin_deg,
        "gain_margin_db": m.gain_margin_db,
        "gain_margin_frequency_rad_s": m.gain_margin_frequency_rad_s,
        "delay_margin_s": m.delay_margin_s,
        "delay_margin_rate_samples": m.delay_margin_rate_samples,
        "open_loop_unstable_poles": l.open_loop_unstable_poles,
    })
}

fn controller_json(r: &ControllerLoops) -> Value {
    json!({
        "label": r.label,
        "kind": r.kind.name(),
        "stable": r.stable,
        "coupled": r.coupled,
        "rate_period_s": r.rate_period_s,
        "attitude_period_s": r.attitude_period_s,
        "plant_assumption": r.plant_assumption,
        "poles": r.poles.iter().map(pole_json).collect::<Vec<_>>(),
        "axes": r.axes.iter().map(|a| json!({
            "axis": a.axis,
            "rate": a.rate.as_ref().map(loop_json),
            "attitude": loop_json(&a.attitude),
            "poles": a.poles.iter().map(pole_json).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

// ------------------------------------------------------------------------------ Bode

/// Which loop of an axis a Bode column shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LoopKind {
    /// Broken at the gyro, the outer loop open.
    Rate,
    /// Broken at the attitude sample, the inner loop closed.
    Attitude,
}

impl LoopKind {
    fn name(self) -> &'static str {
        match self {
            Self::Rate => "rate",
            Self::Attitude => "attitude",
        }
    }

    /// This loop of `axis`, if it has one (a torque law has no rate loop).
    fn of(self, axis: &AxisLoops) -> Option<&LoopAnalysis> {
        match self {
            Self::Rate => axis.rate.as_ref(),
            Self::Attitude => Some(&axis.attitude),
        }
    }
}

/// One figure: a controller's loops, a column per loop, magnitude over phase, every axis.
struct BodeFigure<'a> {
    loops: &'a ControllerLoops,
    title: String,
}

impl Render for BodeFigure<'_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).drawn()?;
        let area = root.titled(&self.title, font(24.0)).drawn()?;
        let has_rate_loop = self.loops.axes.iter().any(|a| a.rate.is_some());
        let kinds: Vec<LoopKind> = [LoopKind::Rate, LoopKind::Attitude]
            .into_iter()
            .filter(|k| *k == LoopKind::Attitude || has_rate_loop)
            .collect();
        let columns = area.split_evenly((1, kinds.len()));
        for (col, kind) in columns.iter().zip(&kinds) {
            let loops: Vec<(&str, &LoopAnalysis)> = self
                .loops
                .axes
                .iter()
                .filter_map(|a| kind.of(a).map(|l| (a.axis, l)))
                .collect();
            let col = col
                .titled(&format!("{} loop", kind.name()), font(20.0))
                .drawn()?;
            let (mag_area, phase_area) = col.split_vertically(col.dim_in_pixel().1 / 2);
            draw_bode_panel(&mag_area, &loops, false)?;
            draw_bode_panel(&phase_area, &loops, true)?;
        }
        Ok(())
    }
}

/// The frequency span of `loops` and the range of their magnitude (or phase), widened to
/// show at least the usual guides (0 dB, -180 deg) with room.
fn bode_ranges(loops: &[(&str, &LoopAnalysis)], phase: bool) -> (f64, f64, Range<f64>) {
    let (mut w_lo, mut w_hi) = (f64::INFINITY, 0.0_f64);
    let (mut y_lo, mut y_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, l) in loops {
        let b = &l.bode;
        w_lo = w_lo.min(b.frequency_rad_s.first().copied().unwrap_or(1.0));
        w_hi = w_hi.max(b.frequency_rad_s.last().copied().unwrap_or(10.0));
        let ys = if phase { &b.phase_deg } else { &b.magnitude_db };
        for &y in ys.iter().filter(|y| y.is_finite()) {
            y_lo = y_lo.min(y);
            y_hi = y_hi.max(y);
        }
    }
    if phase {
        y_lo = y_lo.clamp(-720.0, -180.0);
        y_hi = y_hi.clamp(0.0, 360.0);
    } else {
        y_lo = y_lo.clamp(-120.0, -20.0);
        y_hi = y_hi.clamp(20.0, 160.0);
    }
    (w_lo, w_hi, crate::plot::pad_range(y_lo, y_hi))
}

/// One loop's Bode curve (finite points) and its legend: crossover, PM, GM.
fn bode_curve(axis: &str, l: &LoopAnalysis, phase: bool) -> (Vec<(f64, f64)>, String) {
    let b = &l.bode;
    let ys = if phase { &b.phase_deg } else { &b.magnitude_db };
    let points = b
        .frequency_rad_s
        .iter()
        .zip(ys)
        .filter(|(_, y)| y.is_finite())
        .map(|(&w, &y)| (w, y))
        .collect();
    let m = &l.margins;
    let label = format!(
        "{axis}: wc {} rad/s, PM {} deg, GM {} dB",
        opt(m.crossover_rad_s, 1),
        opt(m.phase_margin_deg, 1),
        opt(m.gain_margin_db, 1)
    );
    (points, label)
}

fn draw_bode_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    loops: &[(&str, &LoopAnalysis)],
    phase: bool,
) -> Result<()> {
    let (w_lo, w_hi, y) = bode_ranges(loops, phase);
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d((w_lo..w_hi).log_scale(), y)
        .drawn()?;
    chart
        .configure_mesh()
        .x_desc("omega [rad/s]")
        .y_desc(if phase { "phase [deg]" } else { "|L| [dB]" })
        .label_style(font(15.0))
        .axis_desc_style(font(17.0))
        .draw()
        .drawn()?;
    let guide = if phase { -180.0 } else { 0.0 };
    chart
        .draw_series(LineSeries::new(
            [(w_lo, guide), (w_hi, guide)],
            BLACK.mix(0.5).stroke_width(1),
        ))
        .drawn()?;
    for (k, (axis, l)) in loops.iter().enumerate() {
        let c = colour(k);
        // earlier axes wider: identical curves (roll and pitch) stay visible
        let width = 2 + u32::try_from(loops.len() - 1 - k).unwrap_or(0);
        let (points, label) = bode_curve(axis, l, phase);
        let m = &l.margins;
        chart
            .draw_series(LineSeries::new(points, c.stroke_width(width)))
            .drawn()?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2)));
        // crossover (on the magnitude: 0 dB; on the phase: the phase there, PM above -180)
        if let (Some(wc), Some(pm)) = (m.crossover_rad_s, m.phase_margin_deg) {
            let at = if phase { -180.0 + pm } else { 0.0 };
            chart
                .draw_series([Circle::new((wc, at), 5, c.stroke_width(2))])
                .drawn()?;
            if phase {
                chart
                    .draw_series(LineSeries::new([(wc, -180.0), (wc, at)], c.stroke_width(1)))
                    .drawn()?;
            }
        }
        // gain margin (on the magnitude: -GM at the phase crossover)
        if let (Some(gm), Some(wp)) = (m.gain_margin_db, m.gain_margin_frequency_rad_s) {
            let at = if phase { -180.0 } else { -gm };
            chart
                .draw_series([Cross::new((wp, at), 6, c.stroke_width(2))])
                .drawn()?;
            if !phase {
                chart
                    .draw_series(LineSeries::new([(wp, 0.0), (wp, -gm)], c.stroke_width(1)))
                    .drawn()?;
            }
        }
    }
    if !phase {
        chart
            .configure_series_labels()
            .label_font(font(15.0))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .position(SeriesLabelPosition::LowerLeft)
            .draw()
            .drawn()?;
    }
    Ok(())
}

/// Draw one Bode figure per controller into `dir` (`{stem}-bode-{label}.{ext}`), atomically;
/// the paths written.
fn draw(
    results: &[ControllerLoops],
    stem: &str,
    dir: &Path,
    formats: &[PlotFormat],
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the plot directory {}", dir.display()))?;
    let mut once: Vec<PlotFormat> = Vec::new();
    for f in formats {
        if !once.contains(f) {
            once.push(*f);
        }
    }
    let mut written = Vec::new();
    for r in results {
        let figure = BodeFigure {
            loops: r,
            title: format!(
                "{stem}: {} ({}), loops about the setpoint; o crossover, x gain margin",
                r.label,
                r.kind.name()
            ),
        };
        for &format in &once {
            let path = dir.join(format!("{stem}-bode-{}.{}", r.label, format.extension()));
            write_image(&figure, (1500, 1000), format, dir, &path)
                .with_context(|| format!("cannot draw {}", path.display()))?;
            written.push(path);
        }
    }
    Ok(written)
}
