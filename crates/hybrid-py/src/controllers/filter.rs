//! `ReferenceFilter`: the S^3 reference filter of the tracking laws. There is no filter in
//! the registry; its core fields map to its arguments here.

use crate::convert::{
    array3, array4, config_quaternion, core_value_error, fault_flags, matrix, period, quaternion,
    rows3,
};
use hybrid_core::nalgebra::UnitQuaternion;
use hybrid_core::reference::{
    FilterDiscretization, ReferenceFilter as CoreReferenceFilter, ReferenceFilterConfig,
    ReferenceSample,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::fields::CoreFields;

/// The filter's core fields and their arguments.
const FILTER_FIELDS: &CoreFields = &[
    (
        "reference.natural_frequency",
        "natural_frequency_rad_s",
        false,
    ),
    ("reference.damping", "damping", false),
    ("reference.k_r", "k_r", true),
];

fn discretization(name: &str) -> PyResult<FilterDiscretization> {
    match name {
        "forward_euler" | "euler" => Ok(FilterDiscretization::ForwardEuler),
        "exponential_map" | "exponential" => Ok(FilterDiscretization::ExponentialMap),
        other => Err(PyValueError::new_err(format!(
            "discretization: expected 'forward_euler' ('euler') or 'exponential_map' \
             ('exponential'), got '{other}'"
        ))),
    }
}

fn discretization_name(d: FilterDiscretization) -> &'static str {
    match d {
        FilterDiscretization::ForwardEuler => "forward_euler",
        FilterDiscretization::ExponentialMap => "exponential_map",
    }
}

/// The reference filter on S^3 of the ANT-X tracking controller (thesis 2.4.2,
/// (2.35)-(2.38); hybrid-core ``ReferenceFilter``): turns a raw attitude setpoint ``q_sp``
/// into a smooth reference ``(q_d, omega_d, omega_d_dot)`` for ``HybridPidLike`` and
/// ``AntxHybridPid``:
///
/// ``q_e = q_sp^-1 (x) q_f``, ``e_v = vee(1/2 (K_R R(q_e) - R(q_e)^T K_R))``,
/// ``omega_f_dot = -w_n^2 e_v - 2 xi w_n omega_f``, ``q_f_dot = 1/2 q_f (x) [0, omega_f]``.
///
/// ``ReferenceFilter(*, natural_frequency_rad_s=20.0, damping=1.0,
/// discretization='forward_euler', k_r=1.0, rate_hz=1000.0, q0=(1, 0, 0, 0))``
///
/// Args (keyword-only):
///     natural_frequency_rad_s: w_n [rad/s], > 0.
///     damping: xi, >= 0.
///     discretization: 'forward_euler' (or 'euler'; the thesis' Simulink integrators) or
///         'exponential_map' (or 'exponential'; exact for the linearized filter).
///     k_r: attitude-error weight K_R (dimensionless), symmetric positive-definite (a
///         number, 3 numbers or 3x3 rows).
///     rate_hz: the frequency ``step`` is called at [Hz], > 0.
///     q0: initial filtered attitude [w, x, y, z] (at rest; also the initial setpoint).
///
/// Defaults: the thesis' (w_n = 20 rad/s, xi = 1, K_R = I, forward Euler), as the
/// ``[attitude_filter]`` table of a scenario file.
#[pyclass(name = "ReferenceFilter", module = "hybrid_attitude._core")]
pub struct PyReferenceFilter {
    inner: CoreReferenceFilter<f64>,
    q0: UnitQuaternion<f64>,
    rate_hz: f64,
    last: Option<ReferenceSample<f64>>,
}

#[pymethods]
impl PyReferenceFilter {
    #[new]
    #[pyo3(signature = (
        *,
        natural_frequency_rad_s = 20.0,
        damping = 1.0,
        discretization = None,
        k_r = None,
        rate_hz = 1000.0,
        q0 = None,
    ))]
    #[pyo3(text_signature = "(*, natural_frequency_rad_s=20.0, damping=1.0, \
        discretization='forward_euler', k_r=1.0, rate_hz=1000.0, q0=(1.0, 0.0, 0.0, 0.0))")]
    fn new(
        natural_frequency_rad_s: f64,
        damping: f64,
        discretization: Option<String>,
        k_r: Option<Bound<'_, PyAny>>,
        rate_hz: f64,
        q0: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = ReferenceFilterConfig::<f64>::thesis();
        let config = ReferenceFilterConfig {
            natural_frequency: natural_frequency_rad_s,
            damping,
            k_r: match k_r.as_ref().filter(|o| !o.is_none()) {
                Some(o) => matrix("k_r", o)?.matrix(),
                None => d.k_r,
            },
            discretization: match discretization.as_deref() {
                Some(name) => self::discretization(name)?,
                None => d.discretization,
            },
        };
        let q0 = match q0.as_ref().filter(|o| !o.is_none()) {
            Some(o) => config_quaternion("q0", o)?,
            None => UnitQuaternion::identity(),
        };
        let mut inner = CoreReferenceFilter::new(config, period(rate_hz)?)
            .map_err(|e| core_value_error(e, FILTER_FIELDS))?;
        inner.reset_to(q0);
        Ok(Self {
            inner,
            q0,
            rate_hz,
            last: None,
        })
    }

    /// Advance one period with ``q_sp`` held over it; returns the reference at the *start*
    /// of the period as a dict: ``q_d`` (4,) [w, x, y, z], desired frame -> NED;
    /// ``omega_d`` (3,) [rad/s] and ``omega_d_dot`` (3,) [rad/s^2], in the desired frame.
    ///
    /// ``omega_d_dot`` is (2.38) at the current state with this ``q_sp``: a setpoint change
    /// reaches ``omega_d_dot`` at once, ``omega_d`` one step later and ``q_d`` two steps
    /// later (the thesis' ``T_s / (z - 1)`` integrators). A NaN, infinite or zero ``q_sp``
    /// is replaced by the last usable one and flagged in ``last["fault"]`` (never raises).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q_sp: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q_sp = quaternion("q_sp", q_sp)?;
        let out = self.inner.step(&q_sp);
        self.last = Some(out);
        sample_dict(py, &out)
    }

    /// Restart at rest at ``q0`` (the constructor's unless given), also taken as the
    /// setpoint until the next step.
    #[pyo3(signature = (q0 = None))]
    fn reset(&mut self, q0: Option<Bound<'_, PyAny>>) -> PyResult<()> {
        let q = match q0.as_ref().filter(|o| !o.is_none()) {
            Some(o) => config_quaternion("q0", o)?,
            None => self.q0,
        };
        self.inner.reset_to(q);
        self.last = None;
        Ok(())
    }

    /// The filter state as a dict: ``q_f`` (4,) [w, x, y, z], ``omega_f`` (3,) [rad/s] in
    /// the filtered frame, ``q_sp`` (4,), the setpoint in use.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.state();
        let d = PyDict::new(py);
        d.set_item("q_f", array4(py, &s.q_f))?;
        d.set_item("omega_f", array3(py, &s.omega_f))?;
        d.set_item("q_sp", array4(py, &s.q_sp))?;
        Ok(d)
    }

    /// The output of the last step (``q_d``, ``omega_d``, ``omega_d_dot``) plus ``fault``
    /// (bool: the setpoint was unusable and the previous one was used) and ``fault_flags``
    /// (dict), or None before the first step (and after ``reset``).
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = &self.last else {
            return Ok(None);
        };
        let d = sample_dict(py, o)?;
        let fault = self.inner.fault();
        d.set_item("fault", fault.any())?;
        d.set_item("fault_flags", fault_flags(py, &fault)?)?;
        Ok(Some(d))
    }

    /// The frequency [Hz] ``step`` is meant to be called at.
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// The configuration as a dict of the constructor's keyword arguments, so that
    /// ``ReferenceFilter(**f.config)`` builds the same filter.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("natural_frequency_rad_s", c.natural_frequency)?;
        d.set_item("damping", c.damping)?;
        d.set_item("discretization", discretization_name(c.discretization))?;
        d.set_item("k_r", rows3(&c.k_r))?;
        d.set_item("rate_hz", self.rate_hz)?;
        d.set_item("q0", [self.q0.w, self.q0.i, self.q0.j, self.q0.k])?;
        Ok(d)
    }

    /// `ReferenceFilter(natural_frequency_rad_s=20.0, damping=1.0, discretization=...)`.
    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "ReferenceFilter(natural_frequency_rad_s={:?}, damping={:?}, discretization='{}')",
            c.natural_frequency,
            c.damping,
            discretization_name(c.discretization)
        )
    }
}

/// A reference sample as a dict `q_d`, `omega_d`, `omega_d_dot` (the keyword arguments of the
/// tracking laws' `step`).
fn sample_dict<'py>(py: Python<'py>, s: &ReferenceSample<f64>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("q_d", array4(py, &s.q_d))?;
    d.set_item("omega_d", array3(py, &s.omega_d))?;
    d.set_item("omega_d_dot", array3(py, &s.omega_d_dot))?;
    Ok(d)
}
