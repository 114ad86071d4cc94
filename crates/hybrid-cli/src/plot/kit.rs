//! The plotting kit every figure is drawn with: image files and fonts, colours and line
//! styles, series and legend entries, panels (frame, axes, stacked panels, an equal-scale
//! map), series clipped to their panel, tick labels and decimation.
//!
//! Every series is clipped to its panel's x and y ranges before it is drawn, cut exactly
//! where it leaves the range (plotters itself moves a point outside the plotting area onto
//! its edge, which would draw out-of-range data as a flat line along the edge). On
//! bitmaps, lines wider than 1 px are drawn segment by segment (see [`Canvas`]), so no
//! stroke reaches past its panel by more than its width.

use anyhow::{Context, Result, anyhow, bail};
use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

// ---------------------------------------------------------------------------------------
// Image files and fonts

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

/// A drawing backend the figures are drawn on, and how it strokes wide lines.
pub(crate) trait Canvas: DrawingBackend {
    /// Whether a polyline wider than 1 px is filled as one polygon. Plotters' bitmap
    /// backend does so: its joins are not limited on the inner side of a turn, so a sharp
    /// turn (every sample of a chattering signal) throws a spike hundreds of pixels long,
    /// across the neighbouring panels, and where the polygon overlaps itself the even-odd
    /// fill leaves holes. On such a canvas wide lines are drawn one segment at a time.
    const FILLS_WIDE_LINES: bool;
}

impl Canvas for BitMapBackend<'_> {
    const FILLS_WIDE_LINES: bool = true;
}

impl Canvas for SVGBackend<'_> {
    // SVG viewers stroke polylines themselves (miter joins, limited)
    const FILLS_WIDE_LINES: bool = false;
}

/// Something drawn on a whole figure, whatever the backend.
pub(crate) trait Render {
    /// Draw on `root` (white background included).
    fn render<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draw `image` (`size` in pixels) into `path`, atomically: drawn in memory, written to a
/// hidden `.NAME.XXXXXX.part` file in `dir` ([`hybrid_mcap::part_file_beside`]) and renamed
/// into place once complete.
pub(crate) fn write_image(
    image: &impl Render,
    size: (u32, u32),
    format: PlotFormat,
    dir: &Path,
    path: &Path,
) -> Result<()> {
    let bytes = match format {
        PlotFormat::Png => {
            let (w, h) = size;
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                image.render(&root)?;
                root.present().drawn()?;
            }
            let mut png = Vec::new();
            image::codecs::png::PngEncoder::new(&mut png)
                .write_image(&rgb, w, h, image::ColorType::Rgb8)
                .with_context(|| format!("cannot encode {}", path.display()))?;
            png
        }
        PlotFormat::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                image.render(&root)?;
                root.present().drawn()?;
            }
            svg.into_bytes()
        }
    };
    let mut temp = hybrid_mcap::part_file_beside(path)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    std::io::Write::write_all(&mut temp, &bytes)
        .with_context(|| format!("cannot write {}", temp.path().display()))?;
    temp.persist(path)
        .map_err(|e| e.error)
        .with_context(|| format!("cannot rename the temporary file to {}", path.display()))?;
    Ok(())
}

const FAMILY: &str = "sans-serif";
const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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
// Colours and line styles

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
pub(crate) const SETPOINT: RGBColor = RGBColor(0, 0, 0);
/// Legend keys that stand for a line style rather than a controller.
pub(crate) const KEY: RGBColor = RGBColor(90, 90, 90);

/// The `index`-th colour of the palette (it repeats after 10).
pub(crate) fn colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// Width of the solid lines of the `k`-th of `n` runs: 2 px for the last ones (on top),
/// 3 px for the first ones (underneath), so a curve identical to a later one still shows.
pub(crate) fn solid_width(k: usize, n: usize) -> u32 {
    if n > 1 && 2 * k < n - 1 { 3 } else { 2 }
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

// ---------------------------------------------------------------------------------------
// Series, legend entries and panels

/// A polyline in data coordinates, possibly broken into several segments.
pub(crate) struct Series {
    pub(crate) segments: Vec<Vec<(f64, f64)>>,
    pub(crate) colour: RGBColor,
    pub(crate) line: Line,
    /// Stroke width of a solid line \[px\].
    width: u32,
}

impl Series {
    /// One polyline.
    pub(crate) fn new(points: Vec<(f64, f64)>, colour: RGBColor, line: Line) -> Self {
        Self::segmented(vec![points], colour, line)
    }

    /// Several polylines drawn alike.
    pub(crate) fn segmented(segments: Vec<Vec<(f64, f64)>>, colour: RGBColor, line: Line) -> Self {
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

    /// Every point, segment after segment.
    pub(crate) fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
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
pub(crate) enum YTicks {
    /// Plotters' ticks, labelled with the decimals they need.
    Auto,
    /// Labels at +1 and -1 only (the logic variable).
    PlusMinusOne,
}

/// One panel of a figure (against time, or the `x` of [`draw_panel`]).
pub(crate) struct Panel {
    pub(crate) y_desc: String,
    pub(crate) series: Vec<Series>,
    /// Fixed y range; `None`: fitted to the data.
    pub(crate) y_range: Option<Range<f64>>,
    /// With a fitted range, keep 0 as its lower end (error angles).
    pub(crate) from_zero: bool,
    pub(crate) ticks: YTicks,
    /// Names of categories at x = 1, 2, ...: the x ticks show them (and nothing between).
    pub(crate) x_names: Vec<String>,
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
            x_names: Vec::new(),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Frame: title and legend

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
    let rows = legend_rows(&area, legend, &style)?;
    let height = LEGEND_ROW_H * i32::try_from(rows.len()).unwrap_or(1) + 10;
    let (strip, body) = area.split_vertically(height);
    draw_legend(&strip, &rows, &style)?;
    Ok(body)
}

/// Legend layout \[px\]: line sample, gap between entries, sample to text, row height.
const LEGEND_SAMPLE: i32 = 34;
const LEGEND_GAP: i32 = 28;
const LEGEND_PAD: i32 = 8;
const LEGEND_ROW_H: i32 = 26;

/// A row of legend entries, each with its width \[px\].
type LegendRow<'a> = Vec<(&'a LegendEntry, i32)>;

/// The legend entries laid out in centred rows as wide as `area` allows.
fn legend_rows<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    legend: &'a [LegendEntry],
    style: &TextStyle<'_>,
) -> Result<Vec<LegendRow<'a>>> {
    let (width, _) = area.dim_in_pixel();
    let mut rows: Vec<LegendRow<'a>> = vec![Vec::new()];
    let mut row_w = 0;
    let max_w = i32::try_from(width).unwrap_or(i32::MAX) - 40;
    for entry in legend {
        let (text_w, _) = area.estimate_text_size(&entry.label, style).drawn()?;
        let w = LEGEND_SAMPLE + LEGEND_PAD + i32::try_from(text_w).unwrap_or(0);
        let needed = if row_w == 0 {
            w
        } else {
            row_w + LEGEND_GAP + w
        };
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
    Ok(rows)
}

/// Draw the legend rows on `strip`, each centred.
fn draw_legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    rows: &[LegendRow<'_>],
    style: &TextStyle<'_>,
) -> Result<()> {
    let (width, _) = strip.dim_in_pixel();
    for (r, row) in rows.iter().enumerate() {
        let total: i32 = row.iter().map(|(_, w)| w).sum::<i32>()
            + LEGEND_GAP * (i32::try_from(row.len()).unwrap_or(1) - 1).max(0);
        let mut x = (i32::try_from(width).unwrap_or(0) - total) / 2;
        let y = LEGEND_ROW_H / 2 + 4 + LEGEND_ROW_H * i32::try_from(r).unwrap_or(0);
        for (entry, w) in row {
            draw_key(strip, (x, y), LEGEND_SAMPLE, entry)?;
            strip
                .draw(&Text::new(
                    entry.label.clone(),
                    (x + LEGEND_SAMPLE + LEGEND_PAD, y),
                    style.pos(Pos::new(HPos::Left, VPos::Center)),
                ))
                .drawn()?;
            x += w + LEGEND_GAP;
        }
    }
    Ok(())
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

// ---------------------------------------------------------------------------------------
// Panels: axes and series

/// A chart in data coordinates.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Panels stacked top to bottom against time; the bottom one describes the time axis.
pub(crate) fn draw_stacked<DB: Canvas>(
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
pub(crate) fn draw_time_panel<DB: Canvas>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    t: Range<f64>,
    bottom: bool,
) -> Result<()> {
    draw_panel(area, panel, t, bottom.then_some("t [s]"))
}

/// One panel against `x`; `x_desc` (the bottom panel's) describes the x axis. Its series
/// are clipped to `x` and to its y range.
pub(crate) fn draw_panel<DB: Canvas>(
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
    let x_label = |v: &f64| {
        if panel.x_names.is_empty() {
            return tick_label(*v, x_span);
        }
        let k = v.round();
        match panel.x_names.get((k as usize).wrapping_sub(1)) {
            Some(name) if (v - k).abs() < 1e-6 && k >= 1.0 => name.clone(),
            _ => String::new(),
        }
    };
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

/// A map panel: x east, y north, one metre the same length on both axes, fitted to the
/// series (the N-E path).
pub(crate) fn draw_map<DB: Canvas>(body: &DrawingArea<DB, Shift>, series: &[Series]) -> Result<()> {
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
    let (x, y) = (pad_range(e0, e1), pad_range(n0, n1));
    // the plotting area's size in pixels fixes the ranges (building draws nothing)
    let (w, h) = build(x.clone(), y.clone())?.plotting_area().dim_in_pixel();
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (x, y) = equal_scale(x, y, (w, h));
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

/// The ranges around the centres of `x` and `y` that cover both with the same length per
/// pixel on a plotting area of `(w, h)` pixels.
fn equal_scale(x: Range<f64>, y: Range<f64>, (w, h): (f64, f64)) -> (Range<f64>, Range<f64>) {
    let (xs, ys) = (x.end - x.start, y.end - y.start);
    let scale = (xs / w).max(ys / h); // data units per pixel, on both axes
    let (xc, yc) = ((x.start + x.end) / 2.0, (y.start + y.end) / 2.0);
    (
        xc - scale * w / 2.0..xc + scale * w / 2.0,
        yc - scale * h / 2.0..yc + scale * h / 2.0,
    )
}

/// Draw the series on `chart`, in the order of [`Line::ORDER`], each clipped to the chart's
/// x and y ranges.
fn draw_series<DB: Canvas>(chart: &mut Chart<'_, DB>, series: &[Series]) -> Result<()> {
    let (x, y) = (chart.x_range(), chart.y_range());
    for pass in Line::ORDER {
        for s in series.iter().filter(|s| s.line == pass) {
            if pass == Line::Marker {
                let inside = s.points().copied().filter(|p| contains(&x, &y, *p));
                let style = s.colour.stroke_width(2);
                chart
                    .draw_series(inside.map(|p| Circle::new(p, 4, style)))
                    .drawn()?;
                continue;
            }
            for segment in s.segments.iter().flat_map(|seg| clip(seg, &x, &y)) {
                if segment.len() > 1 {
                    draw_line(chart, s, segment)?;
                }
            }
        }
    }
    Ok(())
}

/// Draw one polyline of `series` (not a marker series).
fn draw_line<DB: Canvas>(
    chart: &mut Chart<'_, DB>,
    series: &Series,
    points: Vec<(f64, f64)>,
) -> Result<()> {
    let c = series.colour;
    match series.line {
        Line::Solid if DB::FILLS_WIDE_LINES && series.width > 1 => {
            // one polygon per segment: no joins, so no spikes and no holes
            let style = c.stroke_width(series.width);
            let pieces = points
                .windows(2)
                .map(|w| PathElement::new(w.to_vec(), style));
            chart.draw_series(pieces).map(|_| ())
        }
        Line::Solid => chart
            .draw_series(LineSeries::new(points, c.stroke_width(series.width)))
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
        Line::Marker => Ok(()),
    }
    .drawn()
}

// ---------------------------------------------------------------------------------------
// Clipping

/// Whether `p` lies in the box `x` by `y` (edges included).
fn contains(x: &Range<f64>, y: &Range<f64>, p: (f64, f64)) -> bool {
    (x.start..=x.end).contains(&p.0) && (y.start..=y.end).contains(&p.1)
}

/// The parts of a polyline within the box `x` by `y` (edges included), cut exactly where
/// it crosses an edge (the crossing point interpolated).
pub(crate) fn clip(points: &[(f64, f64)], x: &Range<f64>, y: &Range<f64>) -> Vec<Vec<(f64, f64)>> {
    if let [p] = points {
        return if contains(x, y, *p) {
            vec![vec![*p]]
        } else {
            Vec::new()
        };
    }
    let mut segments = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for pair in points.windows(2) {
        match clip_segment(pair[0], pair[1], x, y) {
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

/// The parts of a polyline within `lo <= y <= hi`, cut exactly at the band's edges.
pub(crate) fn clip_band(points: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    clip(points, &(f64::NEG_INFINITY..f64::INFINITY), &(lo..hi))
}

/// The part of the segment `a`-`b` within the box (Liang-Barsky), or `None`; an end inside
/// the box is returned exactly as given.
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: &Range<f64>,
    y: &Range<f64>,
) -> Option<((f64, f64), (f64, f64))> {
    let (x0, x1) = within(a.0, b.0, x)?;
    let (y0, y1) = within(a.1, b.1, y)?;
    let (s0, s1) = (x0.max(y0), x1.min(y1));
    if s0 > s1 {
        return None;
    }
    let lerp = |s: f64| (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
    let start = if s0 == 0.0 { a } else { lerp(s0) };
    let end = if s1 == 1.0 { b } else { lerp(s1) };
    Some((start, end))
}

/// The interval of `s` in `[0, 1]` for which `a + s (b - a)` lies in `range`, or `None`.
fn within(a: f64, b: f64, range: &Range<f64>) -> Option<(f64, f64)> {
    if a == b {
        return (range.start..=range.end).contains(&a).then_some((0.0, 1.0));
    }
    let (s_lo, s_hi) = ((range.start - a) / (b - a), (range.end - a) / (b - a));
    let s0 = s_lo.min(s_hi).max(0.0);
    let s1 = s_lo.max(s_hi).min(1.0);
    (s0 <= s1).then_some((s0, s1))
}

// ---------------------------------------------------------------------------------------
// Ranges and tick labels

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

// ---------------------------------------------------------------------------------------
// Decimation

/// At most this many points are drawn per series (longer ones are decimated).
pub const MAX_POINTS: usize = 4000;

/// Min/max decimation: at most about `max` points; each bucket keeps its lowest and highest
/// sample in time order (so noise envelopes, spikes and chattering survive), and the first
/// and last samples are kept.
pub(crate) fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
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
pub(crate) fn stride(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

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
    fn clipping_keeps_every_point_within_the_panel() {
        let (x, y) = (0.0..10.0, -1.0..1.0);
        // spikes far past both edges, a run along the top edge, a start left of the panel
        let points = [
            (-5.0, 0.0),
            (1.0, 0.0),
            (2.0, 100.0),
            (3.0, 0.0),
            (4.0, -300.0),
            (5.0, 1.0),
            (6.0, 1.0),
            (7.0, 0.0),
            (8.0, 50.0),
            (9.0, 0.0),
            (15.0, 0.0),
        ];
        let segments = clip(&points, &x, &y);
        for p in segments.iter().flatten() {
            assert!(contains(&x, &y, *p), "{p:?} outside");
        }
        // cut where the polyline crosses an edge, the crossing interpolated
        let expected = [
            vec![(0.0, 0.0), (1.0, 0.0), (1.01, 1.0)],
            vec![(2.99, 1.0), (3.0, 0.0), (3.0 + 1.0 / 300.0, -1.0)],
            vec![
                (4.0 + 299.0 / 301.0, -1.0),
                (5.0, 1.0),
                (6.0, 1.0),
                (7.0, 0.0),
                (7.02, 1.0),
            ],
            vec![(8.98, 1.0), (9.0, 0.0), (10.0, 0.0)],
        ];
        assert_eq!(segments.len(), expected.len(), "{segments:?}");
        for (got, want) in segments.iter().zip(&expected) {
            assert_eq!(got.len(), want.len(), "{got:?}");
            for (g, w) in got.iter().zip(want) {
                assert!(
                    (g.0 - w.0).abs() < 1e-12 && (g.1 - w.1).abs() < 1e-12,
                    "{g:?} {w:?}"
                );
            }
        }
        // a polyline wholly outside leaves nothing; a point inside stays
        assert!(clip(&[(1.0, 2.0), (2.0, 3.0)], &x, &y).is_empty());
        assert_eq!(clip(&[(1.0, 0.0)], &x, &y), vec![vec![(1.0, 0.0)]]);
    }

    /// The pixels of `colour` in a bitmap buffer (RGB) `width` px wide, as `(x, y)`.
    fn pixels_of(buffer: &[u8], width: u32, colour: RGBColor) -> Vec<(u32, u32)> {
        let RGBColor(r, g, b) = colour;
        buffer
            .chunks(3)
            .enumerate()
            .filter(|(_, p)| *p == [r, g, b])
            .map(|(k, _)| (k as u32 % width, k as u32 / width))
            .collect()
    }

    #[test]
    fn wide_lines_stay_within_their_panel_on_bitmaps() {
        let (w, h) = (600_u32, 400_u32);
        let magenta = RGBColor(255, 0, 255);
        // chattering (sharp turns at every sample, as the noisy command figure): each
        // turn used to throw a spike across the panel below
        let mut seed = 12345_u64;
        let chatter: Vec<(f64, f64)> = (0..3000)
            .map(|k| {
                seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                let amplitude = (seed >> 11) as f64 / (1u64 << 53) as f64;
                let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                (f64::from(k) * 1e-3, sign * amplitude)
            })
            .collect();
        let mut top = Panel::new("chatter");
        top.series
            .push(Series::new(chatter, magenta, Line::Solid).width(3));
        let bottom = Panel::new("empty");
        ensure_font().unwrap();
        let mut buffer = vec![0_u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            draw_stacked(&root, &[top, bottom], 0.0..3.0).unwrap();
            root.present().unwrap();
        }
        let drawn = pixels_of(&buffer, w, magenta);
        assert!(drawn.len() > 1000, "{}", drawn.len());
        // the top panel's plotting area: rows 8 (top margin) to 200 - 2 - 30 (bottom margin,
        // x labels), columns 12 + 96 (left margin, y labels) to 600 - 28; a 3 px stroke may
        // pass an edge by 2 px
        let outside: Vec<&(u32, u32)> = drawn
            .iter()
            .filter(|(x, y)| !(106..=574).contains(x) || !(6..=170).contains(y))
            .collect();
        assert!(
            outside.is_empty(),
            "{} pixels outside, e.g. {:?}",
            outside.len(),
            &outside[..outside.len().min(5)]
        );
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
