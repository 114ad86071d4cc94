//! The series of a run's record: time series (finite samples, decimated), unwrapped angles
//! and the panels that wrap them, step plots of `h` and its jumps, the N-E path, and the
//! setpoints (shared or per run, dashed or thin when noisy).

use super::kit::{
    KEY, LegendEntry, Line, MAX_POINTS, Panel, SETPOINT, Series, clip_band, decimate, fit_range,
    stride,
};
use plotters::style::RGBColor;
use quad_sim::RunResult;
use quad_sim::sim::engine::ExitStatus;
use quad_sim::sim::record::Record;
use std::ops::Range;

/// A run to draw, with its style.
#[derive(Clone, Copy)]
pub(super) struct Run<'a> {
    pub(super) run: &'a RunResult,
    pub(super) colour: RGBColor,
    /// Width of its solid lines: runs drawn first are drawn wider.
    pub(super) width: u32,
}

impl Run<'_> {
    pub(super) fn record(&self) -> &Record {
        &self.run.record
    }

    pub(super) fn has_position(&self) -> bool {
        !self.run.record.position.is_empty()
    }

    pub(super) fn entry(&self) -> LegendEntry {
        LegendEntry::new(run_label(self.run), self.colour, Line::Solid)
    }

    pub(super) fn solid(&self, points: Vec<(f64, f64)>) -> Series {
        Series::new(points, self.colour, Line::Solid).width(self.width)
    }
}

/// The legend label of a run: its label, and how it ended when it did not complete.
fn run_label(run: &RunResult) -> String {
    match run.status {
        ExitStatus::NonFinite { t } => format!("{} (non-finite at {t:.2} s)", run.label),
        ExitStatus::Cancelled { t } => format!("{} (stopped at {t:.2} s)", run.label),
        ExitStatus::Completed => run.label.clone(),
    }
}

/// `(t, v)` pairs with finite coordinates, decimated.
pub(super) fn scalar(t: &[f64], v: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let points = t
        .iter()
        .copied()
        .zip(v)
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    decimate(points, MAX_POINTS)
}

/// The N-E path as `(E, N)` points (x east, y north).
pub(super) fn path_en(position: &[[f64; 3]]) -> Vec<(f64, f64)> {
    let points = position
        .iter()
        .map(|p| (p[1], p[0]))
        .filter(|(e, n)| e.is_finite() && n.is_finite())
        .collect();
    stride(points, MAX_POINTS)
}

// ---------------------------------------------------------------------------------------
// Angles

/// An angle \[rad\] in degrees, unwrapped (continuous across +-180 deg, starting where the
/// record starts), decimated.
pub(super) fn unwrapped_deg(t: &[f64], v: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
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
pub(super) const WRAP_BAND: f64 = 200.0;

/// An unwrapped angle curve to draw: points, colour, line, width.
pub(super) type AngleCurve = (Vec<(f64, f64)>, RGBColor, Line, u32);

/// Fill an angle panel with unwrapped curves. Curves within +-180 deg are drawn as they are;
/// otherwise the panel spans +-[`WRAP_BAND`] and every curve is drawn modulo 360 deg, clipped
/// to the band (a curve leaving through +180 comes back at -180, and values near +-180
/// appear at both edges, being the same attitude), with grey guides at +-180. Returns
/// whether the panel wraps.
pub(super) fn angle_panel(panel: &mut Panel, curves: Vec<AngleCurve>) -> bool {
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
        if let Some(segments) = wrapped_into_band(&points) {
            panel
                .series
                .push(Series::segmented(segments, colour, line).width(width));
        }
    }
    true
}

/// An unwrapped curve modulo 360 deg: its copies shifted by whole turns, each clipped to
/// +-[`WRAP_BAND`]; `None` when it has no finite point.
fn wrapped_into_band(points: &[(f64, f64)]) -> Option<Vec<Vec<(f64, f64)>>> {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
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
    Some(segments)
}

// ---------------------------------------------------------------------------------------
// The logic variable

/// A step plot of `h` (+-1), shifted by `offset`.
pub(super) fn steps(t: &[f64], h: &[i8], offset: f64) -> Vec<(f64, f64)> {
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
pub(super) fn jump_markers(r: &Record, offset: f64) -> Vec<(f64, f64)> {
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
// Setpoints

/// The setpoints to draw: the first run's in black when every run shares it, else each
/// run's in its colour.
pub(super) fn setpoint_runs<'a, T: PartialEq + 'a>(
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

/// How the setpoints of a figure ended up drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Look {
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
pub(super) fn settle_setpoints(panels: &mut [Panel], t: &Range<f64>) -> Look {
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

/// The legend entry of the setpoints: black when shared, else "each run's colour"; it says
/// when the noisy ones are thin.
pub(super) fn setpoint_entry(
    what: &str,
    setpoints: &[(Run<'_>, RGBColor)],
    look: Look,
) -> LegendEntry {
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::plot::kit::colour;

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
            vec![(u, colour(0), Line::Solid, 2)]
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
            vec![(small.clone(), colour(0), Line::Solid, 2)]
        ));
        assert_eq!(calm.series[0].segments, vec![small]);
        assert_eq!(calm.y_range, None);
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
}
