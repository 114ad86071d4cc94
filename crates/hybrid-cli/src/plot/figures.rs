//! The figures of `hybrid plot`: one function each, drawn with the [kit](super::kit) from
//! the series of [`signals`](super::signals).

use super::kit::{
    Canvas, Drawn, KEY, LegendEntry, Line, Panel, Render, Series, YTicks, colour, draw_map,
    draw_stacked, draw_time_panel, frame, solid_width,
};
use super::signals::{
    AngleCurve, Look, Run, angle_panel, jump_markers, path_en, scalar, setpoint_entry,
    setpoint_runs, settle_setpoints, steps, unwrapped_deg,
};
use anyhow::{Result, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use quad_sim::RunResult;
use quad_sim::model::plant::CommandKind;
use std::ops::Range;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Figure {
    QuatError,
    Euler,
    Rates,
    Command,
    Logic,
    Position,
    NeTrajectory,
}

impl Figure {
    /// The figure's part of the file name.
    pub(super) fn name(self) -> &'static str {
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
    pub(super) fn size(self) -> (u32, u32) {
        match self {
            Self::QuatError => (1200, 800),
            Self::Logic => (1200, 900),
            Self::Euler | Self::Rates | Self::Command | Self::Position => (1200, 1050),
            Self::NeTrajectory => (1000, 1000),
        }
    }
}

/// The runs to draw and what they share.
pub(super) struct Plot<'a> {
    /// The runs with a record, in scenario order (colours follow the scenario's order).
    runs: Vec<Run<'a>>,
    title: &'a str,
    t_range: Range<f64>,
}

impl Render for (&Plot<'_>, Figure) {
    fn render<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (plot, figure) = *self;
        root.fill(&WHITE).drawn()?;
        match figure {
            Figure::QuatError => plot.quat_error(root),
            Figure::Euler => plot.euler(root),
            Figure::Rates => plot.rates(root),
            Figure::Command => plot.command(root),
            Figure::Logic => plot.logic(root),
            Figure::Position => plot.position(root),
            Figure::NeTrajectory => plot.ne_trajectory(root),
        }
    }
}

/// The time span of the records' finite samples (a unit span when empty or degenerate).
fn time_range<'a>(runs: impl Iterator<Item = &'a RunResult>) -> Range<f64> {
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in runs
        .flat_map(|run| run.record.t.iter())
        .filter(|t| t.is_finite())
    {
        t0 = t0.min(*t);
        t1 = t1.max(*t);
    }
    if !t0.is_finite() {
        0.0..1.0
    } else if t1 > t0 {
        t0..t1
    } else {
        t0..t0 + 1.0
    }
}

impl<'a> Plot<'a> {
    /// The runs with a record (an error when none has one), coloured by their place in
    /// `all`.
    pub(super) fn new(all: &'a [RunResult], title: &'a str) -> Result<Self> {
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
        Ok(Self {
            runs,
            title,
            t_range: time_range(kept.iter().map(|(_, run)| *run)),
        })
    }

    /// The figures these runs call for (position ones for quadrotor runs only).
    pub(super) fn figures(&self) -> Vec<Figure> {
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

    fn entries(runs: &[Run<'_>]) -> Vec<LegendEntry> {
        runs.iter().map(Run::entry).collect()
    }

    /// The runs with a position record.
    fn positioned(&self) -> Vec<Run<'a>> {
        self.runs
            .iter()
            .copied()
            .filter(Run::has_position)
            .collect()
    }

    /// `quat-error`: the scalar part of the true (solid) and measured (faint) error.
    fn quat_error<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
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

    /// `euler`: roll, pitch and yaw with the setpoint, wrapped into a band when they cross
    /// +-180 deg.
    fn euler<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let names = ["roll φ [deg]", "pitch θ [deg]", "yaw ψ [deg]"];
        let setpoints = setpoint_runs(&self.runs, |r| &r.q_d);
        let mut panels = Vec::new();
        let mut wrapped = false;
        for (axis, name) in names.iter().enumerate() {
            let mut curves: Vec<AngleCurve> = Vec::new();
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

    /// `rates`: body rates with the cascade's rate setpoint (of the runs that have one).
    fn rates<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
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

    /// `command`: the command to the plant per axis, in the unit of its kind when every
    /// run shares it.
    fn command<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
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

    /// `logic`: the logic variable `h` (a step plot per run, offset, a marker per jump)
    /// above the attitude error angle.
    fn logic<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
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

    /// `position`: N, E, D with the position setpoint (quadrotor runs).
    fn position<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let runs = self.positioned();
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

    /// `ne-trajectory`: the N-E path seen from above, with the setpoint path.
    fn ne_trajectory<DB: Canvas>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let runs = self.positioned();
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
