//! Loop analysis from Python: `quad_sim::experiment::loops` as dicts of numbers and numpy arrays (the
//! same figures `hybrid loops` prints).

use crate::ScenarioError;
use crate::sim::{scenario_from, select};
use numpy::{Complex64, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::experiment::loops::{ControllerLoops, LoopAnalysis, Pole};

fn poles_dict<'py>(py: Python<'py>, poles: &[Pole]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let c = |f: fn(&Pole) -> Complex64| PyArray1::from_vec(py, poles.iter().map(f).collect());
    d.set_item("s", c(|p| Complex64::new(p.s.re, p.s.im)))?;
    d.set_item("z", c(|p| Complex64::new(p.z.re, p.z.im)))?;
    let r = |f: fn(&Pole) -> f64| PyArray1::from_vec(py, poles.iter().map(f).collect());
    d.set_item("natural_frequency_rad_s", r(|p| p.natural_frequency_rad_s))?;
    d.set_item("damping", r(|p| p.damping))?;
    Ok(d)
}

fn loop_dict<'py>(py: Python<'py>, l: &LoopAnalysis) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let m = &l.margins;
    d.set_item("loop", l.kind.name())?;
    d.set_item("sample_period_s", l.sample_period_s)?;
    d.set_item("crossover_rad_s", m.crossover_rad_s)?;
    d.set_item("phase_margin_deg", m.phase_margin_deg)?;
    d.set_item("gain_margin_db", m.gain_margin_db)?;
    d.set_item("gain_margin_frequency_rad_s", m.gain_margin_frequency_rad_s)?;
    d.set_item("delay_margin_s", m.delay_margin_s)?;
    d.set_item("delay_margin_rate_samples", m.delay_margin_rate_samples)?;
    d.set_item("open_loop_unstable_poles", l.open_loop_unstable_poles)?;
    d.set_item(
        "frequency_rad_s",
        PyArray1::from_slice(py, &l.bode.frequency_rad_s),
    )?;
    d.set_item(
        "magnitude_db",
        PyArray1::from_slice(py, &l.bode.magnitude_db),
    )?;
    d.set_item("phase_deg", PyArray1::from_slice(py, &l.bode.phase_deg))?;
    Ok(d)
}

fn controller_dict<'py>(py: Python<'py>, r: &ControllerLoops) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("label", &r.label)?;
    d.set_item("kind", r.kind.name())?;
    d.set_item("stable", r.stable)?;
    d.set_item("coupled", r.coupled)?;
    d.set_item("rate_period_s", r.rate_period_s)?;
    d.set_item("attitude_period_s", r.attitude_period_s)?;
    d.set_item("plant_assumption", r.plant_assumption.as_deref())?;
    d.set_item("poles", poles_dict(py, &r.poles)?)?;
    let axes = PyDict::new(py);
    for a in &r.axes {
        let ad = PyDict::new(py);
        match &a.rate {
            Some(l) => ad.set_item("rate", loop_dict(py, l)?)?,
            None => ad.set_item("rate", py.None())?,
        }
        ad.set_item("attitude", loop_dict(py, &a.attitude)?)?;
        ad.set_item("poles", poles_dict(py, &a.poles)?)?;
        axes.set_item(a.axis, ad)?;
    }
    d.set_item("axes", axes)?;
    Ok(d)
}

/// Linearize each controller's loop about its setpoint on the scenario's plant (the
/// `hybrid loops` figures). Returns `{label: {...}}` in scenario order; per controller
/// `kind`, `stable`, `coupled`, `rate_period_s`, `attitude_period_s`, `plant_assumption`
/// (what in the plant is our assumption, or None), `poles` (the whole
/// closed loop) and `axes` = `{"roll"|"pitch"|"yaw": {"rate": loop or None, "attitude":
/// loop, "poles": poles}}`; a loop has `crossover_rad_s`, `phase_margin_deg`,
/// `gain_margin_db`, `gain_margin_frequency_rad_s`, `delay_margin_s`,
/// `delay_margin_rate_samples` (None where there is no such crossing),
/// `open_loop_unstable_poles`, `sample_period_s` and the Bode data `frequency_rad_s`,
/// `magnitude_db`, `phase_deg` (numpy arrays); poles are `s` and `z` (complex arrays,
/// slowest first), `natural_frequency_rad_s` and `damping`.
#[pyfunction]
#[pyo3(signature = (scenario, controllers = None))]
pub fn loops<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    controllers: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario_from(scenario)?;
    let indices = select(&scenario.inner, controllers)?;
    let inner = &scenario.inner;
    let results = py
        .detach(|| quad_sim::experiment::loops::analyze_selected(inner, &indices))
        .map_err(|e| ScenarioError::new_err(format!("{}: {e}", inner.file.name)))?;
    let out = PyDict::new(py);
    for r in &results {
        out.set_item(&r.label, controller_dict(py, r)?)?;
    }
    Ok(out)
}
