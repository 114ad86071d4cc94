//! PX4 flight logs from Python: `ulog_params(path)`, the vehicle's gains (the same as
//! `hybrid params`).

use crate::ScenarioError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The attitude and rate-loop gains of the vehicle in a PX4 flight log (ULog): a dict with
/// `file`, `px4_version` (`"v1.11.2"`, or None), `ver_sw`, `airframe` (SYS_AUTOSTART),
/// `law` (`"quaternion"`: the baseline's; `"legacy_dcm"`: an older firmware's),
/// `controller` (a `[[controllers]]` entry as a dict: `kind = "baseline"`, `label`, and the
/// gains the log has, SI units, ready for a scenario dict's `controllers` list), `missing`
/// (the parameters the log lacks) and `toml` (what `hybrid params` prints). A file that is
/// not a readable ULog raises `ScenarioError` naming it.
#[pyfunction]
pub fn ulog_params<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    let log = py
        .detach(|| hybrid_ulog::read(&path, &[]))
        .map_err(|e| ScenarioError::new_err(e.to_string()))?;
    let g = log.attitude_gains();
    let d = PyDict::new(py);
    d.set_item("file", &log.file)?;
    d.set_item("px4_version", log.px4_version().map(|v| v.to_string()))?;
    d.set_item("ver_sw", log.info.get("ver_sw"))?;
    d.set_item("airframe", log.parameter("SYS_AUTOSTART"))?;
    d.set_item(
        "law",
        match g.law {
            hybrid_ulog::AttitudeLaw::Quaternion => "quaternion",
            hybrid_ulog::AttitudeLaw::LegacyDcm => "legacy_dcm",
        },
    )?;
    let c = PyDict::new(py);
    c.set_item("kind", "baseline")?;
    c.set_item("label", "px4_log")?;
    let full = |v: &[Option<f64>; 3]| -> Option<Vec<f64>> { v.iter().copied().collect() };
    for (key, v) in [
        ("kp", &g.kp),
        ("rate_limit_rad_s", &g.rate_limit_rad_s),
        ("rate_p", &g.rate_p),
        ("rate_i", &g.rate_i),
        ("rate_d", &g.rate_d),
        ("rate_ff", &g.rate_ff),
        ("rate_integrator_limit", &g.rate_integrator_limit),
    ] {
        if let Some(v) = full(v) {
            c.set_item(key, v)?;
        }
    }
    if let Some(w) = g.yaw_weight {
        c.set_item("yaw_weight", w)?;
    }
    d.set_item("controller", c)?;
    d.set_item("missing", g.missing.clone())?;
    d.set_item("toml", log.controller_toml())?;
    Ok(d)
}
