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
//! - `command`: the command to the plant, per axis, unit from its
//!   [`CommandKind`](quad_sim::model::plant::CommandKind);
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
//! (min/max per bucket, at most [`MAX_POINTS`](kit::MAX_POINTS) points a series, so noise
//! envelopes and chattering stay visible); non-finite samples are left out; every series is
//! clipped to its panel; each file is written to a temporary file in the output directory
//! and renamed into place.
//!
//! The [`kit`] draws panels, legends and files; [`signals`] turns records into series;
//! [`figures`] has one function per figure.

mod figures;
pub(crate) mod kit;
mod signals;

use anyhow::{Context, Result};
use figures::Plot;
use quad_sim::RunResult;
use std::path::{Path, PathBuf};

pub use kit::PlotFormat;
// the kit as `hybrid loops` uses it
pub(crate) use kit::{Drawn, Render, colour, ensure_font, font, pad_range, write_image};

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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use quad_sim::sim::record::Record;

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
            assert!(!name.to_string_lossy().ends_with(".part"), "{name:?}");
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
}
