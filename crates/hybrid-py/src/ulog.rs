//! PX4 flight logs from Python: `ulog_params(path)`, the vehicle's gains (the same as
//! `hybrid params`), and `replay(path)`, the attitude loop replayed (`hybrid replay`).

use crate::ScenarioError;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// The attitude and rate-loop gains of the vehicle in a PX4 flight log (ULog): a dict with
/// `file`, `px4_version` (`"v1.11.2"`, or None), `ver_sw`, `airframe` (SYS_AUTOSTART),
/// `law` (`"quaternion"`: the baseline's; `"legacy_dcm"`: an older firmware's),
/// `controller` (a `[[controllers]]` entry as a dict: `kind = "baseline"`, `label`, and the
/// gains the log has, SI units, ready for a scenario dict's `controllers` list), `rates`
/// (the loops' rates the log gives, for a scenario's `rates` table: `rate_loop_hz` from
/// `IMU_GYRO_RATEMAX`, `attitude_loop_hz` from `IMU_INTEG_RATE`; empty for old firmware), `missing`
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
    let rates = PyDict::new(py);
    if let Some(hz) = g.rate_loop_hz {
        rates.set_item("rate_loop_hz", hz)?;
    }
    if let Some(hz) = g.attitude_loop_hz {
        rates.set_item("attitude_loop_hz", hz)?;
    }
    d.set_item("rates", rates)?;
    d.set_item("missing", g.missing.clone())?;
    d.set_item("toml", log.controller_toml())?;
    Ok(d)
}

/// A PX4 flight log replayed (`replay(path)`): what `hybrid replay` prints, as a table,
/// a summary dict and numpy arrays, one row per replayed sample (a logged rate setpoint).
#[pyclass(module = "hybrid_attitude", frozen)]
pub struct ReplayResult {
    inner: hybrid_ulog::replay::Replay,
}

impl ReplayResult {
    fn column<const N: usize>(
        &self,
        py: Python<'_>,
        f: impl Fn(&hybrid_ulog::replay::ReplaySample) -> [f64; N],
    ) -> PyResult<Py<PyAny>> {
        let n = self.inner.samples.len();
        let flat: Vec<f64> = self.inner.samples.iter().flat_map(&f).collect();
        let a = numpy::ndarray::Array2::from_shape_vec((n, N), flat)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py).into_any().unbind())
    }

    fn scalar(
        &self,
        py: Python<'_>,
        f: impl Fn(&hybrid_ulog::replay::ReplaySample) -> f64,
    ) -> Py<PyAny> {
        let v: Vec<f64> = self.inner.samples.iter().map(f).collect();
        PyArray1::from_vec(py, v).into_any().unbind()
    }
}

#[pymethods]
impl ReplayResult {
    /// The log file.
    #[getter]
    fn file(&self) -> &str {
        &self.inner.file
    }

    /// The semantics replayed with: `"quaternion"`, `"quaternion-v1.11"` or `"legacy-dcm"`.
    #[getter]
    fn semantics(&self) -> &'static str {
        self.inner.semantics.name()
    }

    /// The table `hybrid replay` prints.
    #[getter]
    fn table(&self) -> String {
        hybrid_ulog::replay::table(&self.inner)
    }

    /// The summary `hybrid replay --json` prints (without its `log` field), as a dict.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }

    /// Log time of each sample [s] (PX4's clock: since boot, or Unix time in SITL).
    #[getter]
    fn t_s(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| s.t_us as f64 * 1e-6)
    }

    /// PX4's logged rate setpoint, (n, 3) roll, pitch, yaw [rad/s].
    #[getter]
    fn logged(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, |s| s.logged)
    }

    /// The firmware's law replayed, (n, 3) [rad/s].
    #[getter]
    fn replayed(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, |s| s.replayed)
    }

    /// hybrid-core's baseline on the same inputs, (n, 3) [rad/s] (= `replayed` unless the
    /// log's firmware ran the legacy law).
    #[getter]
    fn baseline(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, |s| s.baseline)
    }

    /// The hybrid law on the same inputs, (n, 3) [rad/s].
    #[getter]
    fn hybrid(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, |s| s.hybrid)
    }

    /// The attitude used, (n, 4) `w, x, y, z`, body -> NED.
    #[getter]
    fn q(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, |s| s.q)
    }

    /// The setpoint used, (n, 4) `w, x, y, z`.
    #[getter]
    fn q_d(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        self.column(py, |s| s.q_d)
    }

    /// The setpoint's yaw-rate feed-forward [rad/s].
    #[getter]
    fn yaw_rate(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| s.yaw_rate)
    }

    /// The hybrid's `h` (+1 or -1).
    #[getter]
    fn h(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| f64::from(s.hybrid_h))
    }

    /// The baseline's sign (+1 or -1).
    #[getter]
    fn baseline_sign(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| f64::from(s.baseline_sign))
    }

    /// 1.0 where `h` jumped, else 0.0.
    #[getter]
    fn jumped(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| if s.hybrid_jumped { 1.0 } else { 0.0 })
    }

    /// Scalar part of the error quaternion `q_d^-1 (x) q`.
    #[getter]
    fn eta_e(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| s.eta_e)
    }

    /// How much older than the rate setpoint the attitude used is [s].
    #[getter]
    fn attitude_age_s(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| s.attitude_age_us as f64 * 1e-6)
    }

    /// How much older than the rate setpoint the setpoint used is [s].
    #[getter]
    fn setpoint_age_s(&self, py: Python<'_>) -> Py<PyAny> {
        self.scalar(py, |s| s.setpoint_age_us as f64 * 1e-6)
    }

    /// Write the MCAP overlay `hybrid replay` writes (PX4 topic names), atomically.
    fn write_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        py.detach(|| hybrid_mcap::replay::write_replay_file(&path, &self.inner))
            .map(|_| ())
            .map_err(|e| match e {
                // these name the path already
                hybrid_mcap::LogError::Io { .. } => {
                    pyo3::exceptions::PyOSError::new_err(e.to_string())
                }
                hybrid_mcap::LogError::NoSpace { .. } => crate::sim::no_space(e.to_string(), &path),
                e => {
                    pyo3::exceptions::PyOSError::new_err(format!("writing {}: {e}", path.display()))
                }
            })
    }

    fn __len__(&self) -> usize {
        self.inner.samples.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "ReplayResult({:?}, semantics={:?}, samples={})",
            self.inner.file,
            self.inner.semantics.name(),
            self.inner.samples.len()
        )
    }
}

/// Replay a PX4 flight log's attitude loop (what `hybrid replay` does): `delta` the hybrid
/// law's hysteresis, `semantics` one of `"quaternion"`, `"quaternion-v1.11"`,
/// `"legacy-dcm"` (None: detected from the log), `fresh_ms` the input age that counts as
/// fresh, `allow_truncated` to replay a log cut short up to its last whole record. `ScenarioError` for an unreadable log, one without the topics or parameters
/// needed, or a bad argument (named).
#[pyfunction]
#[pyo3(signature = (path, *, delta = 0.11, semantics = None, fresh_ms = 5.0, allow_truncated = false))]
pub fn replay(
    py: Python<'_>,
    path: PathBuf,
    delta: f64,
    semantics: Option<&str>,
    fresh_ms: f64,
    allow_truncated: bool,
) -> PyResult<ReplayResult> {
    use hybrid_ulog::replay::{ReplayOptions, Semantics};
    let semantics = semantics
        .map(|name| {
            Semantics::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = Semantics::ALL.iter().map(|s| s.name()).collect();
                ScenarioError::new_err(format!(
                    "semantics: unknown {name:?}; one of {}",
                    names.join(", ")
                ))
            })
        })
        .transpose()?;
    if !(delta.is_finite() && delta >= 0.0) {
        return Err(ScenarioError::new_err(format!(
            "delta: must be a finite number >= 0 (got {delta})"
        )));
    }
    if !(fresh_ms.is_finite() && fresh_ms >= 0.0) {
        return Err(ScenarioError::new_err(format!(
            "fresh_ms: must be a number of milliseconds >= 0 (got {fresh_ms})"
        )));
    }
    let options = ReplayOptions {
        delta,
        semantics,
        fresh_age_s: fresh_ms * 1e-3,
        allow_truncated,
    };
    let inner = py
        .detach(|| {
            let log = hybrid_ulog::read(&path, hybrid_ulog::replay::REPLAY_TOPICS)
                .map_err(|e| e.to_string())?;
            hybrid_ulog::replay::replay(&log, &options).map_err(|e| e.to_string())
        })
        .map_err(|e| {
            ScenarioError::new_err(e.replace("allow truncated logs", "pass allow_truncated=True"))
        })?;
    Ok(ReplayResult { inner })
}
