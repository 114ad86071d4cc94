//! `HybridTorque`: Mayhew's hybrid torque law (the registry's `mayhew`).

use super::{NO_PLANT, logic_var_or, validate};
use crate::convert::{
    array3, common_last, core_value_error, delta_of, h0 as h0_key, optional_matrix, period,
    quaternion, quaternion_or_identity, rows3, vector3,
};
use hybrid_core::{Controller, LogicVar, MayhewLaw, MayhewOutput, MayhewState, Measurement};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::control::registry::{ControllerConfig, ControllerKind, ControllerSpec, MayhewKeys};

/// Mayhew's hybrid torque law (thesis 2.2, (2.23); hybrid-core ``MayhewLaw``):
///
/// ``tau = -c h eps_e - K_omega omega`` [N m], FRD body frame, with
/// ``q_e = q_d^-1 (x) q = [eta_e, eps_e]`` (1.28) and the hysteresis (2.13): ``h <- -h``
/// when ``h eta_e < -delta``, tested on each step before the flow law (at most one jump).
/// With ``V_d = 2 c (1 - h eta_e) + 1/2 omega^T J omega`` the set ``{q_e = h 1, omega = 0}``
/// is globally asymptotically stable, robustly to measurement noise smaller than ``delta``
/// (2.24)-(2.25). It stabilizes a constant ``q_d``.
///
/// ``HybridTorque(*, c=1.0, k_omega=2.0, delta=0.11, h0=1, rate_hz=1000.0)``
///
/// Args (keyword-only):
///     c: attitude gain c > 0 [N m].
///     k_omega: damping K_omega [N m s/rad], symmetric positive-definite: a number (times
///         I), 3 numbers (a diagonal) or 3x3 rows.
///     delta: hysteresis half-width, >= 0 (0.11 in the thesis; >= 1 never jumps).
///     h0: initial logic variable, +1 or -1.
///     rate_hz: the frequency ``step`` is called at [Hz], > 0.
///
/// Defaults: the ``mayhew_stabilization`` scenario (thesis 3.1.1): c = 1, K_omega = 2 I,
/// delta = 0.11.
#[pyclass(name = "HybridTorque", module = "hybrid_attitude._core")]
pub struct PyHybridTorque {
    inner: MayhewLaw<f64>,
    h0: LogicVar,
    rate_hz: f64,
    last: Option<MayhewOutput<f64>>,
}

#[pymethods]
impl PyHybridTorque {
    #[new]
    #[pyo3(signature = (*, c = None, k_omega = None, delta = None, h0 = 1, rate_hz = 1000.0))]
    #[pyo3(text_signature = "(*, c=1.0, k_omega=2.0, delta=0.11, h0=1, rate_hz=1000.0)")]
    fn new(
        c: Option<f64>,
        k_omega: Option<Bound<'_, PyAny>>,
        delta: Option<f64>,
        h0: i64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let spec = ControllerSpec::Mayhew(MayhewKeys {
            label: None,
            h0: Some(h0_key(h0)?),
            delta,
            c,
            k_omega: optional_matrix("k_omega", k_omega.as_ref())?,
        });
        let (h0, config) = validate(&spec, &NO_PLANT)?;
        let ControllerConfig::Mayhew(config) = config else {
            return Err(crate::convert::internal(
                "a `mayhew` entry validates into a torque-law config",
            ));
        };
        let mut inner =
            MayhewLaw::new(config, period(rate_hz)?).map_err(|e| core_value_error(e, &[]))?;
        inner.reset(MayhewState::new(h0));
        Ok(Self {
            inner,
            h0,
            rate_hz,
            last: None,
        })
    }

    /// One step of (2.23); returns the torque ``tau`` [N m], FRD body frame, as a float64
    /// array of shape (3,).
    ///
    /// Args:
    ///     q_wb: measured attitude [w, x, y, z], body -> NED; renormalized.
    ///     omega_b: measured body rate [rad/s], body frame.
    ///     q_d: attitude to stabilize [w, x, y, z]; None is the identity.
    ///
    /// A NaN, infinite or zero quaternion or a non-finite rate holds the previous torque,
    /// skips the logic update and is flagged in ``last`` (it never raises).
    #[pyo3(signature = (q_wb, omega_b, q_d = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q_wb: &Bound<'py, PyAny>,
        omega_b: &Bound<'py, PyAny>,
        q_d: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let meas = Measurement::new(
            quaternion("q_wb", q_wb)?,
            vector3("omega_b", " [x, y, z]", omega_b)?,
        );
        let q_d = quaternion_or_identity("q_d", q_d.as_ref())?;
        let out = self.inner.step(&meas, &q_d);
        self.last = Some(out);
        Ok(array3(py, &out.torque_b))
    }

    /// Reset: torque zero, no jumps, ``h = h0`` (the constructor's unless given).
    #[pyo3(signature = (h0 = None))]
    fn reset(&mut self, h0: Option<i64>) -> PyResult<()> {
        let h = logic_var_or(h0, self.h0)?;
        self.inner.reset(MayhewState::new(h));
        self.last = None;
        Ok(())
    }

    /// The logic variable: +1 or -1.
    #[getter]
    fn h(&self) -> i8 {
        self.inner.state().logic.h.as_i8()
    }

    /// Jumps of ``h`` since construction or ``reset``.
    #[getter]
    fn jumps(&self) -> u32 {
        self.inner.state().logic.jumps
    }

    /// 'mayhew' (the scenario file's name of this law).
    #[getter]
    fn kind(&self) -> &'static str {
        ControllerKind::Mayhew.name()
    }

    /// The frequency [Hz] ``step`` is meant to be called at.
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// The output of the last step as a dict, or None before the first step (and after
    /// ``reset``): ``torque_b`` (3,) [N m], ``proportional`` = ``-c h eps_e`` and
    /// ``damping`` = ``-K_omega omega`` (3,) [N m] (zero on a held step), ``q_e`` (4,)
    /// [w, x, y, z], ``h``, ``jumped``, ``jumps``, ``fault`` (bool), ``fault_flags``
    /// (dict ``attitude``, ``setpoint``, ``rates``, ``held``).
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = &self.last else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("torque_b", array3(py, &o.torque_b))?;
        d.set_item("proportional", array3(py, &o.proportional))?;
        d.set_item("damping", array3(py, &o.damping))?;
        common_last(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
        Ok(Some(d))
    }

    /// The configuration as a dict of the constructor's keyword arguments (``k_omega`` as 3
    /// rows), so that ``HybridTorque(**law.config)`` builds the same law.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("c", c.c)?;
        d.set_item("k_omega", rows3(&c.k_omega))?;
        d.set_item("delta", delta_of(&c.sign_rule))?;
        d.set_item("h0", self.h0.as_i8())?;
        d.set_item("rate_hz", self.rate_hz)?;
        Ok(d)
    }

    /// `HybridTorque(kind='mayhew', h=+1, jumps=0)`: the sign in force and the jump count.
    fn __repr__(&self) -> String {
        format!(
            "HybridTorque(kind='mayhew', h={:+}, jumps={})",
            self.h(),
            self.jumps()
        )
    }
}
