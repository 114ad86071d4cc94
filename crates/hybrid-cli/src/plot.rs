//! `hybrid plot`: the thesis-style figures of a scenario's runs, every controller overlaid
//! (one colour each, legend on top), drawn with plotters into PNG and/or SVG files.
//!
//! Figures (file `{stem}-{figure}.{ext}`):
//! - `quat-error`: scalar part `eta_e` of the true error quaternion (solid) and of the
//!   measured one (thin, lighter);
//! - `euler`: roll, pitch, yaw \[deg\] with the setpoint; an angle that crosses +-180 deg is
//!   drawn modulo 360 in a +-200 deg band (it leaves at one edge and comes back at the
//!   other, never a vertical jump across the panel);
//! - `rates`: body rates \[rad/s\] with the cascade's rate setpoint;
//! - `command`: the command to the plant, per axis, unit from its [`CommandKind`];
//! - `logic`: the logic variable `h` (step plot, slightly offset per controller, a marker at
//!   each jump) and the attitude error angle \[deg\];
//! - quadrotor runs only: `position` (N, E, D \[m\] with the setpoint) and `ne-trajectory`
//!   (the N-E path seen from above, x east, y north, equal axis scaling).
//!
//! A setpoint shared by every run is drawn once, in black; otherwise each run's in its
//! colour. Setpoints are dashed, on top, unless noisy (the rate setpoint under attitude
//! noise): those are thin solid lines under the signals, as dashes would hide the signals
//! and blow SVGs up.
//!
//! Text uses DejaVu Sans, embedded in the binary (`assets/DejaVuSans.ttf`, see
//! `assets/README.md`), so no system font is needed. Long records are decimated for drawing
//! (min/max per bucket, at most [`MAX_POINTS`] points a series, so noise envelopes and
//! chattering stay visible); non-finite samples are left out; each file is written to a
//! temporary file in the output directory and renamed into place.

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use quad_sim::RunResult;
use quad_sim::engine::ExitStatus;
use quad_sim::plant::CommandKind;
use quad_sim::record::Record;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Image formats of `hybrid plot`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PlotFormat {
    /// Raster image (PNG).
    Png,
    /// Vector image (SVG; text is left to the viewer's sans-serif font).
    Svg,
}

impl PlotFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Svg => "svg",
        }
    }
}

/// Draw every figure of the runs (controllers overlaid) into `dir`, files named
/// `{stem}-{figure}.{ext}` for each format; returns the paths written, in order (figure by
/// figure, each in the order of `formats`).
///
/// Runs with an empty record are left out; it is an error when no run has one. `dir` is
/// created when missing.
pub fn draw_all(
    runs: &[RunResult],
    title: &str,
    dir: &Path,
    stem: &str,
    formats: &[PlotFormat],
) -> Result<Vec<PathBuf>> {
    ensure_font()?;
    let plot = Plot::new(runs, title)?;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the plot directory {}", dir.display()))?;
    let mut formats_once: Vec<PlotFormat> = Vec::with_capacity(formats.len());
    for format in formats {
        if !formats_once.contains(format) {
            formats_once.push(*format);
        }
    }
    let mut written = Vec::new();
    for figure in plot.figures() {
        for &format in &formats_once {
            let path = dir.join(format!("{stem}-{}.{}", figure.name(), format.extension()));
            write_image(&(&plot, figure), figure.size(), format, dir, &path)
                .with_context(|| format!("cannot draw {}", path.display()))?;
            written.push(path);
        }
    }
    Ok(written)
}

/// At most this many points are drawn per series (longer ones are decimated).
pub const MAX_POINTS: usize = 4000;

const FAMILY: &str = "sans-serif";
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Register the embedded font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("the embedded font DejaVu Sans could not be loaded")
    }
}

/// The embedded font at `size` px.
pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font())
}

/// Map a plotters error (any backend) into anyhow.
pub(crate) trait Drawn<T> {
    fn drawn(self) -> Result<T>;
}

impl<T, E: std::fmt::Display> Drawn<T> for std::result::Result<T, E> {
    fn drawn(self) -> Result<T> {
        self.map_err(|e| anyhow!("drawing failed: {e}"))
    }
}

// ---------------------------------------------------------------------------------------
// Figures and files

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Figure {
    QuatError,
    Euler,
    Rates,
    Command,
    Logic,
    Position,
    NeTrajectory,
}

impl Figure {
    fn name(self) -> &'static str {
        match self {
            Self::QuatError => "quat-error",
            Self::Euler => "euler",
            Self::Rates => "rates",
            Self::Command => "command",
            Self::Logic => "logic",
            Self::Position => "position",
            Self::NeTrajectory => "ne-trajectory",
        }
    }

    /// Image size in pixels (width, height).
    fn size(self) -> (u32, u32) {
        match self {
            Self::QuatError => (1200, 800),
            Self::Logic => (1200, 900),
            Self::Euler | Self::Rates | Self::Command | Self::Position => (1200, 1050),
            Self::NeTrajectory => (1000, 1000),
        }
    }
}

/// Something drawn on a whole figure, whatever the backend.
pub(crate) trait Render {
    /// Draw on `root` (white background included).
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

impl Render for (&Plot<'_>, Figure) {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        self.0.render(root, self.1)
    }
}

/// Draw `image` (`size` in pixels) into `path`, atomically: a temporary file in `dir`
/// renamed into place once complete.
pub(crate) fn write_image(
    image: &impl Render,
    size: (u32, u32),
    format: PlotFormat,
    dir: &Path,
    path: &Path,
) -> Result<()> {
    let suffix = format!(".{}", format.extension());
    let mut builder = tempfile::Builder::new();
    builder.prefix(".hybrid-").suffix(&suffix);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // like a file created by `File::create` (the umask applies), not 0600
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let temp = builder
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?
        .into_temp_path();
    match format {
        PlotFormat::Png => {
            let root = BitMapBackend::new(&temp, size).into_drawing_area();
            image.render(&root)?;
            root.present().drawn()?;
        }
        PlotFormat::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                image.render(&root)?;
                root.present().drawn()?;
            }
            std::fs::write(&temp, svg)
                .with_context(|| format!("cannot write {}", temp.display()))?;
        }
    }
    temp.persist(path)
        .with_context(|| format!("cannot rename the temporary file to {}", path.display()))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Styles

/// Tableau 10: one colour per controller, in scenario order.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The shared-setpoint colour.
const SETPOINT: RGBColor = RGBColor(0, 0, 0);
/// Legend keys that stand for a line style rather than a controller.
pub(crate) const KEY: RGBColor = RGBColor(90, 90, 90);

/// The `index`-th colour of the palette (it repeats after 10).
pub(crate) fn colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// How a series is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Line {
    /// The signal: solid (2 px on top; runs drawn earlier are 3 px, so identical curves of
    /// several controllers stay visible).
    Solid,
    /// A secondary signal (measured): 1 px, translucent, drawn underneath.
    Faint,
    /// A setpoint: dashed, 2 px, drawn on top.
    Dashed,
    /// A second style of signal: dotted, 2 px, drawn with the solid lines.
    Dotted,
    /// A noisy setpoint (dashes would hide the signals, and make huge SVGs): solid, 1 px,
    /// translucent, drawn under the signals.
    Thin,
    /// A reference line of the axes (the +-180 deg wrap): 1 px grey.
    Guide,
    /// A marker at each point (no line).
    Marker,
}

impl Line {
    /// Drawing order: lowest first.
    const ORDER: [Line; 7] = [
        Line::Guide,
        Line::Faint,
        Line::Thin,
        Line::Solid,
        Line::Dotted,
        Line::Dashed,
        Line::Marker,
    ];
}

/// A polyline in data coordinates, possibly broken into several segments.
pub(crate) struct Series {
    segments: Vec<Vec<(f64, f64)>>,
    colour: RGBColor,
    line: Line,
    /// Stroke width of a solid line \[px\].
    width: u32,
}

impl Series {
    /// One polyline.
    pub(crate) fn new(points: Vec<(f64, f64)>, colour: RGBColor, line: Line) -> Self {
        Self::segmented(vec![points], colour, line)
    }

    fn segmented(segments: Vec<Vec<(f64, f64)>>, colour: RGBColor, line: Line) -> Self {
        Self {
            segments,
            colour,
            line,
            width: 2,
        }
    }

    /// With solid lines `width` px wide.
    pub(crate) fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// A legend entry: a line sample and its label.
pub(crate) struct LegendEntry {
    label: String,
    colour: RGBColor,
    line: Line,
}

impl LegendEntry {
    /// An entry drawn like `line` in `colour`.
    pub(crate) fn new(label: impl Into<String>, colour: RGBColor, line: Line) -> Self {
        Self {
            label: label.into(),
            colour,
            line,
        }
    }
}

/// Tick labels of the y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum YTicks {
    /// Plotters' ticks, labelled with the decimals they need.
    Auto,
    /// Labels at +1 and -1 only (the logic variable).
    PlusMinusOne,
}

/// One stacked panel (against time, or the `x` of [`draw_panel`]).
pub(crate) struct Panel {
    pub(crate) y_desc: String,
    pub(crate) series: Vec<Series>,
    /// Fixed y range; `None`: fitted to the data.
    pub(crate) y_range: Option<Range<f64>>,
    /// With a fitted range, keep 0 as its lower end (error angles).
    pub(crate) from_zero: bool,
    ticks: YTicks,
}

impl Panel {
    /// An empty panel, y fitted to the data.
    pub(crate) fn new(y_desc: impl Into<String>) -> Self {
        Self {
            y_desc: y_desc.into(),
            series: Vec::new(),
            y_range: None,
            from_zero: false,
            ticks: YTicks::Auto,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Data preparation

/// A run to draw, with its style.
#[derive(Clone, Copy)]
struct Run<'a> {
    run: &'a RunResult,
    colour: RGBColor,
    /// Width of its solid lines: runs drawn first are drawn wider.
    width: u32,
}

impl Run<'_> {
    fn record(&self) -> &Record {
        &self.run.record
    }

    fn has_position(&self) -> bool {
        !self.run.record.position.is_empty()
    }

    fn entry(&self) -> LegendEntry {
        LegendEntry::new(run_label(self.run), self.colour, Line::Solid)
    }

    fn solid(&self, points: Vec<(f64, f64)>) -> Series {
        Series::new(points, self.colour, Line::Solid).width(self.width)
    }
}

/// The runs to draw and what they share.
struct Plot<'a> {
    /// The runs with a record, in scenario order (colours follow the scenario's order).
    runs: Vec<Run<'a>>,
    title: &'a str,
    t_range: Range<f64>,
}

impl<'a> Plot<'a> {
    fn new(all: &'a [RunResult], title: &'a str) -> Result<Self> {
        let kept: Vec<(usize, &RunResult)> = all
            .iter()
            .enumerate()
            .filter(|(_, run)| !run.record.is_empty())
            .collect();
        if kept.is_empty() {
            bail!("nothing to plot: no run has a record");
        }
        let n = kept.len();
        let runs = kept
            .iter()
            .enumerate()
            .map(|(k, &(i, run))| Run {
                run,
                colour: colour(i),
                width: solid_width(k, n),
            })
            .collect();
        let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
        for t in kept
            .iter()
            .flat_map(|(_, run)| run.record.t.iter())
            .filter(|t| t.is_finite())
        {
            t0 = t0.min(*t);
            t1 = t1.max(*t);
        }
        let t_range = if !t0.is_finite() {
            0.0..1.0
        } else if t1 > t0 {
            t0..t1
        } else {
            t0..t0 + 1.0
        };
        Ok(Self {
            runs,
            title,
            t_range,
        })
    }

    fn figures(&self) -> Vec<Figure> {
        let mut figures = vec![
            Figure::QuatError,
            Figure::Euler,
            Figure::Rates,
            Figure::Command,
            Figure::Logic,
        ];
        if self.runs.iter().any(Run::has_position) {
            figures.extend([Figure::Position, Figure::NeTrajectory]);
        }
        figures
    }

    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        figure: Figure,
    ) -> Result<()> {
        root.fill(&WHITE).drawn()?;
        match figure {
            Figure::QuatError => self.quat_error(root),
            Figure::Euler => self.euler(root),
            Figure::Rates => self.rates(root),
            Figure::Command => self.command(root),
            Figure::Logic => self.logic(root),
            Figure::Position => self.position(root),
            Figure::NeTrajectory => self.ne_trajectory(root),
        }
    }

    fn entries(runs: &[Run<'_>]) -> Vec<LegendEntry> {
        runs.iter().map(Run::entry).collect()
    }

    fn quat_error<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let mut panel = Panel::new("η_e (scalar part of q_e)");
        panel.y_range = Some(-1.05..1.05);
        for run in &self.runs {
            let r = run.record();
            let meas = scalar(&r.t, r.q_e_meas.iter().map(|q| q[0]));
            panel
                .series
                .push(Series::new(meas, run.colour, Line::Faint));
            panel
                .series
                .push(run.solid(scalar(&r.t, r.q_e.iter().map(|q| q[0]))));
        }
        let mut legend = Self::entries(&self.runs);
        legend.push(LegendEntry::new("true", KEY, Line::Solid));
        legend.push(LegendEntry::new("measured", KEY, Line::Faint));
        let caption = format!("{}: attitude error quaternion", self.title);
        let body = frame(root, &caption, &legend)?;
        draw_time_panel(&body, &panel, self.t_range.clone(), true)
    }

    fn euler<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let names = ["roll φ [deg]", "pitch θ [deg]", "yaw ψ [deg]"];
        let setpoints = setpoint_runs(&self.runs, |r| &r.q_d);
        let mut panels = Vec::new();
        let mut wrapped = false;
        for (axis, name) in names.iter().enumerate() {
            let mut curves = Vec::new();
            for run in &self.runs {
                let r = run.record();
                let angle = unwrapped_deg(&r.t, r.euler().iter().map(|e| e[axis]));
                curves.push((angle, run.colour, Line::Solid, run.width));
            }
            for (run, colour) in &setpoints {
                let r = run.record();
                let sp = unwrapped_deg(&r.t, r.euler_d().iter().map(|e| e[axis]));
                curves.push((sp, *colour, Line::Dashed, 2));
            }
            let mut panel = Panel::new(*name);
            wrapped |= angle_panel(&mut panel, curves);
            panels.push(panel);
        }
        let look = settle_setpoints(&mut panels, &self.t_range);
        let mut legend = Self::entries(&self.runs);
        legend.push(setpoint_entry("setpoint", &setpoints, look));
        if wrapped {
            legend.push(LegendEntry::new(
                "±180 deg (same attitude)",
                KEY,
                Line::Guide,
            ));
        }
        let body = frame(
            root,
            &format!("{}: Euler angles (ZYX)", self.title),
            &legend,
        )?;
        draw_stacked(&body, &panels, self.t_range.clone())
    }

    fn rates<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let names = [
            "ω_x (roll) [rad/s]",
            "ω_y (pitch) [rad/s]",
            "ω_z (yaw) [rad/s]",
        ];
        // torque laws have no rate setpoint (the column is zero): leave those out
        let with_sp: Vec<Run<'_>> = self
            .runs
            .iter()
            .copied()
            .filter(|run| run.record().rate_sp.iter().flatten().any(|x| *x != 0.0))
            .collect();
        let setpoints = setpoint_runs(&with_sp, |r| &r.rate_sp);
        let mut panels: Vec<Panel> = names.iter().map(|n| Panel::new(*n)).collect();
        for (axis, panel) in panels.iter_mut().enumerate() {
            for run in &self.runs {
                let r = run.record();
                panel
                    .series
                    .push(run.solid(scalar(&r.t, r.omega.iter().map(|w| w[axis]))));
            }
            for (run, colour) in &setpoints {
                let r = run.record();
                let sp = scalar(&r.t, r.rate_sp.iter().map(|w| w[axis]));
                panel.series.push(Series::new(sp, *colour, Line::Dashed));
            }
        }
        let look = settle_setpoints(&mut panels, &self.t_range);
        let mut legend = Self::entries(&self.runs);
        if !setpoints.is_empty() {
            let what = if with_sp.len() < self.runs.len() {
                // say whose it is: the others have none
                let whose: Vec<&str> = with_sp.iter().map(|run| run.run.label.as_str()).collect();
                format!("rate setpoint of {}", whose.join(", "))
            } else {
                "rate setpoint".to_string()
            };
            legend.push(setpoint_entry(&what, &setpoints, look));
        }
        let body = frame(root, &format!("{}: body rates", self.title), &legend)?;
        draw_stacked(&body, &panels, self.t_range.clone())
    }

    fn command<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let mut kinds = self.runs.iter().filter_map(|run| run.record().command_kind);
        let kind = match kinds.next() {
            Some(first) if kinds.all(|k| k == first) => Some(first),
            _ => None,
        };
        let (what, unit) = match kind {
            Some(CommandKind::Rate) => ("rate", " [rad/s]"),
            Some(CommandKind::Torque) => ("torque", " [N m]"),
            Some(CommandKind::Moments) => ("moment", " (normalized)"),
            Some(CommandKind::MotorThrusts) => ("motor thrust", " [N]"),
            None => ("command", ""),
        };
        let mut panels: Vec<Panel> = ["roll", "pitch", "yaw"]
            .iter()
            .map(|axis| Panel::new(format!("{axis} {what}{unit}")))
            .collect();
        for (axis, panel) in panels.iter_mut().enumerate() {
            for run in &self.runs {
                let r = run.record();
                panel
                    .series
                    .push(run.solid(scalar(&r.t, r.command.iter().map(|u| u[axis]))));
            }
        }
        let caption = match kind {
            Some(kind) => format!("{}: command ({kind})", self.title),
            None => format!("{}: command", self.title),
        };
        let body = frame(root, &caption, &Self::entries(&self.runs))?;
        draw_stacked(&body, &panels, self.t_range.clone())
    }

    fn logic<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let mut h_panel = Panel::new("logic variable h");
        h_panel.y_range = Some(-1.5..1.5);
        h_panel.ticks = YTicks::PlusMinusOne;
        let n = self.runs.len();
        let mut any_jump = false;
        for (k, run) in self.runs.iter().enumerate() {
            let r = run.record();
            // offset so overlaid step plots stay visible
            let offset = (k as f64 - (n as f64 - 1.0) / 2.0) * 0.05;
            h_panel
                .series
                .push(run.solid(steps(&r.t, &r.h, offset)).width(2));
            let jumps = jump_markers(r, offset);
            if !jumps.is_empty() {
                any_jump = true;
                h_panel
                    .series
                    .push(Series::new(jumps, run.colour, Line::Marker));
            }
        }

        let mut err_panel = Panel::new("attitude error angle [deg]");
        err_panel.from_zero = true;
        for run in &self.runs {
            let r = run.record();
            let angle = scalar(&r.t, r.att_err.iter().map(|a| a.to_degrees()));
            err_panel.series.push(run.solid(angle));
        }

        let mut legend = Self::entries(&self.runs);
        if any_jump {
            legend.push(LegendEntry::new("jump", KEY, Line::Marker));
        }
        let caption = format!("{}: logic variable and attitude error", self.title);
        let body = frame(root, &caption, &legend)?;
        let split = (f64::from(body.dim_in_pixel().1) * 0.42) as i32;
        let (top, bottom) = body.split_vertically(split);
        draw_time_panel(&top, &h_panel, self.t_range.clone(), false)?;
        draw_time_panel(&bottom, &err_panel, self.t_range.clone(), true)
    }

    fn position<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let runs: Vec<Run<'_>> = self
            .runs
            .iter()
            .copied()
            .filter(Run::has_position)
            .collect();
        let setpoints = setpoint_runs(&runs, |r| &r.position_sp);
        let names = ["N (north) [m]", "E (east) [m]", "D (down) [m]"];
        let mut panels: Vec<Panel> = names.iter().map(|n| Panel::new(*n)).collect();
        for (axis, panel) in panels.iter_mut().enumerate() {
            for run in &runs {
                let r = run.record();
                panel
                    .series
                    .push(run.solid(scalar(&r.t, r.position.iter().map(|p| p[axis]))));
            }
            for (run, colour) in &setpoints {
                let r = run.record();
                let sp = scalar(&r.t, r.position_sp.iter().map(|p| p[axis]));
                panel.series.push(Series::new(sp, *colour, Line::Dashed));
            }
        }
        let look = settle_setpoints(&mut panels, &self.t_range);
        let mut legend = Self::entries(&runs);
        legend.push(setpoint_entry("position setpoint", &setpoints, look));
        let body = frame(root, &format!("{}: position (NED)", self.title), &legend)?;
        draw_stacked(&body, &panels, self.t_range.clone())
    }

    fn ne_trajectory<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let runs: Vec<Run<'_>> = self
            .runs
            .iter()
            .copied()
            .filter(Run::has_position)
            .collect();
        let setpoints = setpoint_runs(&runs, |r| &r.position_sp);
        let mut series = Vec::new();
        for run in &runs {
            series.push(run.solid(path_en(&run.record().position)));
        }
        for (run, colour) in &setpoints {
            series.push(Series::new(
                path_en(&run.record().position_sp),
                *colour,
                Line::Dashed,
            ));
        }
        let mut legend = Self::entries(&runs);
        legend.push(setpoint_entry("setpoint path", &setpoints, Look::Dashed));
        let caption = format!("{}: N-E path, seen from above", self.title);
        let body = frame(root, &caption, &legend)?;
        draw_map(&body, &series)
    }
}

/// Width of the solid lines of the `k`-th of `n` runs: 2 px for the last ones (on top),
/// 3 px for the first ones (underneath), so a curve identical to a later one still shows.
pub(crate) fn solid_width(k: usize, n: usize) -> u32 {
    if n > 1 && 2 * k < n - 1 { 3 } else { 2 }
}

/// The setpoints to draw: the first run's in black when every run shares it, else each
/// run's in its colour.
fn setpoint_runs<'a, T: PartialEq + 'a>(
    runs: &[Run<'a>],
    column: impl Fn(&'a Record) -> &'a Vec<T>,
) -> Vec<(Run<'a>, RGBColor)> {
    let mut columns = runs.iter().map(|run| column(&run.run.record));
    let shared = match columns.next() {
        Some(first) => columns.all(|c| c == first),
        None => true,
    };
    if shared {
        runs.first()
            .map(|run| (*run, SETPOINT))
            .into_iter()
            .collect()
    } else {
        runs.iter().map(|run| (*run, run.colour)).collect()
    }
}

fn run_label(run: &RunResult) -> String {
    match run.status {
        ExitStatus::NonFinite { t } => format!("{} (non-finite at {t:.2} s)", run.label),
        ExitStatus::Cancelled { t } => format!("{} (stopped at {t:.2} s)", run.label),
        ExitStatus::Completed => run.label.clone(),
    }
}

/// How the setpoints of a figure ended up drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Look {
    /// All dashed.
    Dashed,
    /// All thin (noisy).
    Thin,
    /// Dashed, thin where noisy.
    Mixed,
}

/// A curve is noisy when its polyline, on a nominal 1000 x 250 px panel, is longer than
/// this \[px\] (8 panel widths).
const NOISY_PX: f64 = 8000.0;

/// Draw noisy dashed setpoints thin instead (under the signals); say how they look.
fn settle_setpoints(panels: &mut [Panel], t: &Range<f64>) -> Look {
    let (mut dashed, mut thin) = (0, 0);
    let t_span = (t.end - t.start).max(f64::MIN_POSITIVE);
    for panel in panels.iter_mut() {
        let y = fit_range(panel);
        let y_span = (y.end - y.start).max(f64::MIN_POSITIVE);
        for series in panel.series.iter_mut().filter(|s| s.line == Line::Dashed) {
            let length: f64 = series
                .segments
                .iter()
                .flat_map(|seg| seg.windows(2))
                .map(|w| {
                    let dx = (w[1].0 - w[0].0) / t_span * 1000.0;
                    let dy = (w[1].1 - w[0].1) / y_span * 250.0;
                    dx.hypot(dy)
                })
                .sum();
            if length > NOISY_PX {
                series.line = Line::Thin;
                thin += 1;
            } else {
                dashed += 1;
            }
        }
    }
    match (dashed, thin) {
        (_, 0) => Look::Dashed,
        (0, _) => Look::Thin,
        _ => Look::Mixed,
    }
}

fn setpoint_entry(what: &str, setpoints: &[(Run<'_>, RGBColor)], look: Look) -> LegendEntry {
    let (line, note) = match look {
        Look::Dashed => (Line::Dashed, ""),
        Look::Thin => (Line::Thin, ""),
        Look::Mixed => (Line::Dashed, ", thin where noisy"),
    };
    match setpoints {
        [(_, colour)] if *colour == SETPOINT => {
            let label = if note.is_empty() {
                what.to_string()
            } else {
                format!("{what} ({})", &note[2..])
            };
            LegendEntry::new(label, SETPOINT, line)
        }
        _ => LegendEntry::new(format!("{what} (each run's colour{note})"), KEY, line),
    }
}

/// `(t, v)` pairs with finite coordinates, decimated.
fn scalar(t: &[f64], v: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let points = t
        .iter()
        .copied()
        .zip(v)
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    decimate(points, MAX_POINTS)
}

/// Min/max decimation: at most about `max` points; each bucket keeps its lowest and highest
/// sample in time order (so noise envelopes, spikes and chattering survive), and the first
/// and last samples are kept.
fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max.max(4) {
        return points;
    }
    let buckets = (max / 2).max(1);
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    if let Some(first) = points.first() {
        out.push(*first);
    }
    for chunk in points.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (k, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = k;
            }
            if p.1 > chunk[hi].1 {
                hi = k;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if let Some(last) = points.last() {
        out.push(*last);
    }
    out.dedup();
    out
}

/// Stride decimation of a 2-D path (smooth: no envelope to keep).
fn stride(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max.max(2) {
        return points;
    }
    let step = points.len().div_ceil(max.max(2) - 1);
    let mut out: Vec<(f64, f64)> = points.iter().step_by(step).copied().collect();
    if let Some(last) = points.last()
        && out.last() != Some(last)
    {
        out.push(*last);
    }
    out
}

/// The N-E path as `(E, N)` points (x east, y north).
fn path_en(position: &[[f64; 3]]) -> Vec<(f64, f64)> {
    let points = position
        .iter()
        .map(|p| (p[1], p[0]))
        .filter(|(e, n)| e.is_finite() && n.is_finite())
        .collect();
    stride(points, MAX_POINTS)
}

/// An angle \[rad\] in degrees, unwrapped (continuous across +-180 deg, starting where the
/// record starts), decimated.
fn unwrapped_deg(t: &[f64], v: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let mut unwrapped: Vec<(f64, f64)> = Vec::with_capacity(t.len());
    let mut prev: Option<(f64, f64)> = None; // (raw, unwrapped) in deg
    for (t, a) in t.iter().copied().zip(v) {
        if !(t.is_finite() && a.is_finite()) {
            continue;
        }
        let deg = a.to_degrees();
        let u = match prev {
            Some((raw, u)) => u + wrap180(deg - raw),
            None => deg,
        };
        prev = Some((deg, u));
        unwrapped.push((t, u));
    }
    decimate(unwrapped, MAX_POINTS)
}

/// An angle difference in degrees wrapped to [-180, 180).
fn wrap180(d: f64) -> f64 {
    d - 360.0 * ((d + 180.0) / 360.0).floor()
}

/// Half-height of an angle panel that wraps \[deg\]: the band past +-180 deg shows each
/// curve on both sides of the wrap.
const WRAP_BAND: f64 = 200.0;

/// An unwrapped angle curve to draw: points, colour, line, width.
type AngleCurve = (Vec<(f64, f64)>, RGBColor, Line, u32);

/// Fill an angle panel with unwrapped curves. Curves within +-180 deg are drawn as they are;
/// otherwise the panel spans +-[`WRAP_BAND`] and every curve is drawn modulo 360 deg, clipped
/// to the band (a curve leaving through +180 comes back at -180, and values near +-180
/// appear at both edges, being the same attitude), with grey guides at +-180. Returns
/// whether the panel wraps.
fn angle_panel(panel: &mut Panel, curves: Vec<AngleCurve>) -> bool {
    let eps = 1e-6;
    let wraps = curves
        .iter()
        .flat_map(|c| c.0.iter())
        .any(|&(_, u)| !(-180.0 - eps..=180.0 + eps).contains(&u));
    if !wraps {
        for (points, colour, line, width) in curves {
            panel
                .series
                .push(Series::new(points, colour, line).width(width));
        }
        return false;
    }
    panel.y_range = Some(-WRAP_BAND..WRAP_BAND);
    let (t0, t1) = curves
        .iter()
        .flat_map(|c| c.0.iter())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    for edge in [-180.0, 180.0] {
        panel
            .series
            .push(Series::new(vec![(t0, edge), (t1, edge)], KEY, Line::Guide));
    }
    for (points, colour, line, width) in curves {
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        // the turns m for which the curve shifted by 360 m deg meets the band (a spinning
        // vehicle makes many: at most 64 are drawn)
        let first = ((-WRAP_BAND - hi) / 360.0).ceil() as i64;
        let last = ((WRAP_BAND - lo) / 360.0).floor() as i64;
        let mut segments = Vec::new();
        for m in first..=last.min(first.saturating_add(64)) {
            let shift = 360.0 * m as f64;
            let shifted: Vec<(f64, f64)> = points.iter().map(|&(t, u)| (t, u + shift)).collect();
            segments.extend(clip_band(&shifted, -WRAP_BAND, WRAP_BAND));
        }
        panel
            .series
            .push(Series::segmented(segments, colour, line).width(width));
    }
    true
}

/// The parts of a polyline within `lo <= y <= hi`, cut exactly at the band's edges.
fn clip_band(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let inside = |y: f64| (lo..=hi).contains(&y);
    if let [p] = points {
        return if inside(p.1) {
            vec![vec![*p]]
        } else {
            Vec::new()
        };
    }
    let lerp =
        |a: (f64, f64), b: (f64, f64), s: f64| (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
    let mut segments = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let clipped = if a.1 == b.1 {
            inside(a.1).then_some((a, b))
        } else {
            let (s_lo, s_hi) = ((lo - a.1) / (b.1 - a.1), (hi - a.1) / (b.1 - a.1));
            let s0 = s_lo.min(s_hi).max(0.0);
            let s1 = s_lo.max(s_hi).min(1.0);
            (s0 <= s1).then(|| {
                let start = if s0 == 0.0 { a } else { lerp(a, b, s0) };
                let end = if s1 == 1.0 { b } else { lerp(a, b, s1) };
                (start, end)
            })
        };
        match clipped {
            Some((start, end)) => {
                if current.last() != Some(&start) {
                    if !current.is_empty() {
                        segments.push(std::mem::take(&mut current));
                    }
                    current.push(start);
                }
                current.push(end);
            }
            None => {
                if !current.is_empty() {
                    segments.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        segments.push(current);
    }
    segments
}

/// A step plot of `h` (+-1), shifted by `offset`.
fn steps(t: &[f64], h: &[i8], offset: f64) -> Vec<(f64, f64)> {
    let mut points = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for (&t, &h) in t.iter().zip(h) {
        if !t.is_finite() {
            continue;
        }
        let y = f64::from(h) + offset;
        match prev {
            None => points.push((t, y)),
            Some((_, y0)) if y0 != y => {
                points.push((t, y0));
                points.push((t, y));
            }
            Some(_) => {}
        }
        prev = Some((t, y));
    }
    if let Some(last) = prev
        && points.last() != Some(&last)
    {
        points.push(last);
    }
    decimate(points, MAX_POINTS)
}

/// A marker at each jump: at the jump time, on the value of `h` after it.
fn jump_markers(r: &Record, offset: f64) -> Vec<(f64, f64)> {
    let markers: Vec<(f64, f64)> = r
        .jumps
        .iter()
        .filter(|(t, _)| t.is_finite())
        .filter_map(|&(t, _)| {
            let k = r.t.partition_point(|x| *x < t);
            let h = r.h.get(k).or(r.h.last())?;
            Some((t, f64::from(*h) + offset))
        })
        .collect();
    // a chattering run jumps thousands of times: thin the markers out
    stride(markers, MAX_POINTS / 4)
}

// ---------------------------------------------------------------------------------------
// Drawing

/// Title and legend on top of the figure; returns the area left for the panels. Lines of
/// `caption` after the first are drawn smaller (a subtitle).
pub(crate) fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    caption: &str,
    legend: &[LegendEntry],
) -> Result<DrawingArea<DB, Shift>> {
    let mut lines = caption.lines();
    let mut area = root
        .titled(lines.next().unwrap_or_default(), font(26.0))
        .drawn()?;
    for line in lines {
        area = area.titled(line, font(18.0)).drawn()?;
    }
    let style = font(17.0);
    let (width, _) = area.dim_in_pixel();
    let (sample, gap, pad, row_h) = (34_i32, 28_i32, 8_i32, 26_i32);
    // lay the entries out in rows
    let mut rows: Vec<Vec<(&LegendEntry, i32)>> = vec![Vec::new()];
    let mut row_w = 0;
    let max_w = i32::try_from(width).unwrap_or(i32::MAX) - 40;
    for entry in legend {
        let (text_w, _) = area.estimate_text_size(&entry.label, &style).drawn()?;
        let w = sample + pad + i32::try_from(text_w).unwrap_or(0);
        let needed = if row_w == 0 { w } else { row_w + gap + w };
        if row_w > 0 && needed > max_w {
            rows.push(Vec::new());
            row_w = w;
        } else {
            row_w = needed;
        }
        if let Some(row) = rows.last_mut() {
            row.push((entry, w));
        }
    }
    let height = row_h * i32::try_from(rows.len()).unwrap_or(1) + 10;
    let (strip, body) = area.split_vertically(height);
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|(_, w)| w).sum::<i32>()
            + gap * (i32::try_from(row.len()).unwrap_or(1) - 1).max(0);
        let mut x = (i32::try_from(width).unwrap_or(0) - total) / 2;
        let y = row_h / 2 + 4 + row_h * i32::try_from(r).unwrap_or(0);
        for (entry, w) in row {
            draw_key(&strip, (x, y), sample, entry)?;
            strip
                .draw(&Text::new(
                    entry.label.clone(),
                    (x + sample + pad, y),
                    style.pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .drawn()?;
            x += w + gap;
        }
    }
    Ok(body)
}

/// The line sample of a legend entry, `len` px wide, left end at `(x, y)`.
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    len: i32,
    entry: &LegendEntry,
) -> Result<()> {
    let ends = vec![(x, y), (x + len, y)];
    let c = entry.colour;
    match entry.line {
        Line::Solid => area.draw(&PathElement::new(ends, c.stroke_width(2))),
        Line::Faint => area.draw(&PathElement::new(ends, c.mix(0.45).stroke_width(1))),
        Line::Guide => area.draw(&PathElement::new(ends, c.mix(0.6).stroke_width(1))),
        Line::Dashed => area.draw(&DashedPathElement::new(ends, 7, 4, c.stroke_width(2))),
        Line::Dotted => area.draw(&DashedPathElement::new(ends, 2, 4, c.stroke_width(2))),
        Line::Thin => area.draw(&PathElement::new(ends, c.mix(0.5).stroke_width(1))),
        Line::Marker => area.draw(&Circle::new((x + len / 2, y), 4, c.stroke_width(2))),
    }
    .drawn()
}

/// The y range of a panel: fixed, or fitted to its data with a margin.
pub(crate) fn fit_range(panel: &Panel) -> Range<f64> {
    if let Some(range) = &panel.y_range {
        return range.clone();
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, y) in panel.series.iter().flat_map(|s| s.points()) {
        lo = lo.min(y);
        hi = hi.max(y);
    }
    if panel.from_zero {
        let hi = if hi.is_finite() { hi.max(1.0) } else { 1.0 };
        return 0.0..hi * 1.05;
    }
    pad_range(lo, hi)
}

/// `lo..hi` with 5 % margins; a sensible range when empty or degenerate.
pub(crate) fn pad_range(lo: f64, hi: f64) -> Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return -1.0..1.0;
    }
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    if span <= 1e-9 * scale || span < 1e-12 {
        let half = (0.1 * scale).max(1.0);
        return lo - half..hi + half;
    }
    lo - 0.05 * span..hi + 0.05 * span
}

/// A tick label on an axis spanning `span`: the decimals the tick step needs, no `-0`.
pub(crate) fn tick_label(v: f64, span: f64) -> String {
    let step = (span / 8.0).abs();
    let decimals = if step.is_finite() && step > 0.0 {
        (1.0 - step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        1
    };
    let mut text = format!("{v:.decimals$}");
    if text.contains('.') {
        let trimmed = text.trim_end_matches('0').trim_end_matches('.').len();
        text.truncate(trimmed);
    }
    if text == "-0" {
        text = "0".to_string();
    }
    text
}

fn draw_stacked<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    t: Range<f64>,
) -> Result<()> {
    let areas = body.split_evenly((panels.len().max(1), 1));
    let last = panels.len().saturating_sub(1);
    for (k, (area, panel)) in areas.iter().zip(panels).enumerate() {
        draw_time_panel(area, panel, t.clone(), k == last)?;
    }
    Ok(())
}

/// One panel against time; `bottom` adds the time axis description.
fn draw_time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    t: Range<f64>,
    bottom: bool,
) -> Result<()> {
    draw_panel(area, panel, t, bottom.then_some("t [s]"))
}

/// One panel against `x`; `x_desc` (the bottom panel's) describes the x axis.
pub(crate) fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    x: Range<f64>,
    x_desc: Option<&str>,
) -> Result<()> {
    let bottom = x_desc.is_some();
    let y = fit_range(panel);
    let (x_span, y_span) = (x.end - x.start, y.end - y.start);
    let mut chart = ChartBuilder::on(area)
        .margin_left(12)
        .margin_right(28)
        .margin_top(8)
        .margin_bottom(if bottom { 8 } else { 2 })
        .x_label_area_size(if bottom { 52 } else { 30 })
        .y_label_area_size(96)
        .build_cartesian_2d(x, y)
        .drawn()?;
    let x_label = |v: &f64| tick_label(*v, x_span);
    let y_label = |v: &f64| match panel.ticks {
        YTicks::Auto => tick_label(*v, y_span),
        YTicks::PlusMinusOne if (v - 1.0).abs() < 1e-9 => "+1".to_string(),
        YTicks::PlusMinusOne if (v + 1.0).abs() < 1e-9 => "-1".to_string(),
        YTicks::PlusMinusOne => String::new(),
    };
    let mut mesh = chart.configure_mesh();
    mesh.y_desc(panel.y_desc.as_str())
        .axis_desc_style(font(18.0))
        .label_style(font(15.0))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .x_labels(12)
        .y_labels(if panel.ticks == YTicks::PlusMinusOne {
            7
        } else {
            8
        })
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label);
    if let Some(desc) = x_desc {
        mesh.x_desc(desc);
    }
    mesh.draw().drawn()?;
    draw_series(&mut chart, &panel.series)
}

fn draw_series<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    series: &[Series],
) -> Result<()> {
    for pass in Line::ORDER {
        for s in series.iter().filter(|s| s.line == pass) {
            let c = s.colour;
            for seg in s
                .segments
                .iter()
                .filter(|seg| seg.len() > 1 || pass == Line::Marker)
            {
                let points = seg.iter().copied();
                match s.line {
                    Line::Solid => chart
                        .draw_series(LineSeries::new(points, c.stroke_width(s.width)))
                        .map(|_| ()),
                    Line::Faint => chart
                        .draw_series(LineSeries::new(points, c.mix(0.45).stroke_width(1)))
                        .map(|_| ()),
                    Line::Guide => chart
                        .draw_series(LineSeries::new(points, c.mix(0.6).stroke_width(1)))
                        .map(|_| ()),
                    Line::Dashed => chart
                        .draw_series(DashedLineSeries::new(points, 7, 4, c.stroke_width(2)))
                        .map(|_| ()),
                    Line::Dotted => chart
                        .draw_series(DashedLineSeries::new(points, 2, 4, c.stroke_width(2)))
                        .map(|_| ()),
                    Line::Thin => chart
                        .draw_series(LineSeries::new(points, c.mix(0.5).stroke_width(1)))
                        .map(|_| ()),
                    Line::Marker => chart
                        .draw_series(points.map(|p| Circle::new(p, 4, c.stroke_width(2))))
                        .map(|_| ()),
                }
                .drawn()?;
            }
        }
    }
    Ok(())
}

/// The N-E map: x east, y north, one metre the same length on both axes.
fn draw_map<DB: DrawingBackend>(body: &DrawingArea<DB, Shift>, series: &[Series]) -> Result<()> {
    let (mut e0, mut e1, mut n0, mut n1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(e, n) in series.iter().flat_map(|s| s.points()) {
        e0 = e0.min(e);
        e1 = e1.max(e);
        n0 = n0.min(n);
        n1 = n1.max(n);
    }
    let x = pad_range(e0, e1);
    let y = pad_range(n0, n1);
    let build = |x: Range<f64>, y: Range<f64>| {
        ChartBuilder::on(body)
            .margin_left(12)
            .margin_right(28)
            .margin_top(8)
            .margin_bottom(8)
            .x_label_area_size(52)
            .y_label_area_size(96)
            .build_cartesian_2d(x, y)
            .drawn()
    };
    // the plotting area's size in pixels fixes the ranges (building draws nothing)
    let (w, h) = build(x.clone(), y.clone())?.plotting_area().dim_in_pixel();
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (xs, ys) = (x.end - x.start, y.end - y.start);
    let scale = (xs / w).max(ys / h); // metres per pixel, on both axes
    let (xc, yc) = ((x.start + x.end) / 2.0, (y.start + y.end) / 2.0);
    let x = xc - scale * w / 2.0..xc + scale * w / 2.0;
    let y = yc - scale * h / 2.0..yc + scale * h / 2.0;
    let (x_span, y_span) = (x.end - x.start, y.end - y.start);
    let mut chart = build(x, y)?;
    let x_label = |v: &f64| tick_label(*v, x_span);
    let y_label = |v: &f64| tick_label(*v, y_span);
    chart
        .configure_mesh()
        .x_desc("E (east) [m]")
        .y_desc("N (north) [m]")
        .axis_desc_style(font(18.0))
        .label_style(font(15.0))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .x_labels(((w / 80.0) as usize).max(2))
        .y_labels(((h / 80.0) as usize).max(2))
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .draw()
        .drawn()?;
    draw_series(&mut chart, series)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const ATTITUDE: &str = r#"
        name = "yaw90"
        duration_s = 1.0
        [plant]
        kind = "antx_attitude"
        [reference]
        kind = "hold"
        attitude_euler_deg = [0, 0, 90]
        [[controllers]]
        kind = "baseline"
        [[controllers]]
        kind = "hybrid"
        delta = 0.11
    "#;

    const POSITION_STEP: &str = include_str!("../../../scenarios/antx_position_step.toml");

    const ATTITUDE_FIGURES: [&str; 5] = ["quat-error", "euler", "rates", "command", "logic"];

    fn check(paths: &[PathBuf], dir: &Path, stem: &str, figures: &[&str], labels: &[String]) {
        let mut expected = Vec::new();
        for figure in figures {
            for ext in ["png", "svg"] {
                expected.push(dir.join(format!("{stem}-{figure}.{ext}")));
            }
        }
        assert_eq!(paths, expected.as_slice());
        for path in paths {
            let bytes = std::fs::read(path).unwrap();
            assert!(!bytes.is_empty(), "{}", path.display());
            if path.extension().unwrap() == "png" {
                assert!(
                    bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
                    "{}",
                    path.display()
                );
            } else {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.contains("<svg"), "{}", path.display());
                for label in labels {
                    assert!(
                        text.contains(label.as_str()),
                        "{} lacks {label}",
                        path.display()
                    );
                }
            }
        }
        // no temporary file left behind
        for entry in std::fs::read_dir(dir).unwrap() {
            let name = entry.unwrap().file_name();
            assert!(!name.to_string_lossy().starts_with(".hybrid-"), "{name:?}");
        }
    }

    #[test]
    fn attitude_scenario_draws_every_figure() {
        let scenario = quad_sim::Scenario::from_toml(ATTITUDE).unwrap();
        let runs = quad_sim::run_all(&scenario).unwrap();
        let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("plots"); // created by draw_all
        let formats = [PlotFormat::Png, PlotFormat::Svg];
        let paths = draw_all(&runs, "yaw90", &out, "yaw90", &formats).unwrap();
        check(&paths, &out, "yaw90", &ATTITUDE_FIGURES, &labels);
        // drawing again replaces the files
        let again = draw_all(&runs, "yaw90", &out, "yaw90", &formats).unwrap();
        assert_eq!(again, paths);
    }

    #[test]
    fn quadrotor_scenario_adds_position_figures() {
        assert!(POSITION_STEP.contains("duration_s = 20.0"));
        let text = POSITION_STEP.replace("duration_s = 20.0", "duration_s = 1.5");
        let scenario = quad_sim::Scenario::from_toml(&text).unwrap();
        let runs = quad_sim::run_all(&scenario).unwrap();
        assert!(runs.iter().all(|r| !r.record.position.is_empty()));
        let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
        let dir = tempfile::tempdir().unwrap();
        let formats = [PlotFormat::Png, PlotFormat::Svg];
        let paths = draw_all(&runs, "step", dir.path(), "step", &formats).unwrap();
        let mut figures = ATTITUDE_FIGURES.to_vec();
        figures.extend(["position", "ne-trajectory"]);
        check(&paths, dir.path(), "step", &figures, &labels);
    }

    #[test]
    fn empty_and_non_finite_records_do_not_break_drawing() {
        let scenario = quad_sim::Scenario::from_toml(ATTITUDE).unwrap();
        let mut runs = quad_sim::run_all(&scenario).unwrap();
        let r = &mut runs[0].record;
        r.q_e[3][0] = f64::NAN;
        r.q[5] = [f64::INFINITY, 0.0, 0.0, 0.0];
        r.omega[7] = [f64::NAN; 3];
        r.command[8] = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
        r.att_err[2] = f64::NEG_INFINITY;
        r.t[9] = f64::NAN;
        runs[1].record = Record::default();
        let dir = tempfile::tempdir().unwrap();
        let paths = draw_all(&runs, "nan", dir.path(), "nan", &[PlotFormat::Svg]).unwrap();
        assert_eq!(paths.len(), ATTITUDE_FIGURES.len());
        for path in &paths {
            let svg = std::fs::read_to_string(path).unwrap();
            assert!(svg.contains(runs[0].label.as_str()), "{}", path.display());
            assert!(
                !svg.contains("NaN") && !svg.contains("inf"),
                "{}",
                path.display()
            );
        }

        runs[0].record = Record::default();
        assert!(draw_all(&runs, "none", dir.path(), "none", &[PlotFormat::Png]).is_err());
    }

    #[test]
    fn decimation_keeps_short_series_and_bounds_long_ones() {
        let short: Vec<(f64, f64)> = (0..100).map(|k| (f64::from(k), f64::from(k % 7))).collect();
        assert_eq!(decimate(short.clone(), MAX_POINTS), short);
        let long: Vec<(f64, f64)> = (0..60_000)
            .map(|k| (f64::from(k) * 1e-3, if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let d = decimate(long, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS + 2, "{}", d.len());
        // the chattering envelope survives
        assert!(d.iter().any(|p| p.1 == 1.0) && d.iter().any(|p| p.1 == -1.0));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn angles_unwrap_and_wrap_into_the_band() {
        // yaw from 170 deg through 180 to -170 deg (190 unwrapped)
        let t: Vec<f64> = (0..21).map(f64::from).collect();
        let v: Vec<f64> = (0..21)
            .map(|k| wrap180(170.0 + f64::from(k)).to_radians())
            .collect();
        let u = unwrapped_deg(&t, v.iter().copied());
        assert!((u[20].1 - 190.0).abs() < 1e-9, "{:?}", u[20]);
        let mut panel = Panel::new("yaw");
        assert!(angle_panel(
            &mut panel,
            vec![(u, PALETTE[0], Line::Solid, 2)]
        ));
        assert_eq!(panel.y_range, Some(-WRAP_BAND..WRAP_BAND));
        // two guides, then the curve: once as is (170..190), once shifted (-190..-170)
        let curve = &panel.series[2];
        assert_eq!(curve.segments.len(), 2);
        for p in curve.points() {
            assert!((-WRAP_BAND..=WRAP_BAND).contains(&p.1), "{p:?}");
        }
        // a curve within +-180 deg is left alone
        let mut calm = Panel::new("roll");
        let small = vec![(0.0, -10.0), (1.0, 20.0)];
        assert!(!angle_panel(
            &mut calm,
            vec![(small.clone(), PALETTE[0], Line::Solid, 2)]
        ));
        assert_eq!(calm.series[0].segments, vec![small]);
        assert_eq!(calm.y_range, None);
    }

    #[test]
    fn clipping_cuts_at_the_band_edges() {
        let segments = clip_band(&[(0.0, 150.0), (1.0, 250.0), (2.0, 150.0)], -200.0, 200.0);
        assert_eq!(
            segments,
            vec![
                vec![(0.0, 150.0), (0.5, 200.0)],
                vec![(1.5, 200.0), (2.0, 150.0)]
            ]
        );
        assert!(clip_band(&[(0.0, 300.0), (1.0, 400.0)], -200.0, 200.0).is_empty());
    }

    #[test]
    fn noisy_setpoints_are_drawn_thin_and_smooth_ones_dashed() {
        let t = 0.0..10.0;
        let smooth: Vec<(f64, f64)> = (0..1000)
            .map(|k| (f64::from(k) * 0.01, (f64::from(k) * 0.01).sin()))
            .collect();
        let noisy: Vec<(f64, f64)> = (0..1000)
            .map(|k| (f64::from(k) * 0.01, if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let mut panel = Panel::new("x");
        panel
            .series
            .push(Series::new(smooth.clone(), SETPOINT, Line::Dashed));
        let mut panels = vec![panel];
        assert_eq!(settle_setpoints(&mut panels, &t), Look::Dashed);
        panels[0]
            .series
            .push(Series::new(noisy, SETPOINT, Line::Dashed));
        assert_eq!(settle_setpoints(&mut panels, &t), Look::Mixed);
        assert_eq!(panels[0].series[0].line, Line::Dashed);
        assert_eq!(panels[0].series[1].line, Line::Thin);
        panels[0].series.remove(0);
        assert_eq!(settle_setpoints(&mut panels, &t), Look::Dashed); // none left to settle
    }

    #[test]
    fn tick_labels_carry_the_decimals_the_step_needs() {
        assert_eq!(tick_label(150.0, 400.0), "150");
        assert_eq!(tick_label(-0.0, 10.0), "0");
        assert_eq!(tick_label(-1.497, 0.005), "-1.497");
        assert_eq!(tick_label(0.5, 2.1), "0.5");
        assert_eq!(tick_label(2.0, 20.0), "2");
    }
}
