//! `AntxHybridPid`: the ANT-X hybrid PID (the registry's `antx_hybrid_pid`).

use super::{NO_PLANT, logic_var_or};
use crate::convert::{
    array3, common_last, core_value_error, delta_of, h0 as h0_key, list3, optional_matrix, period,
    quaternion, reference_sample, saturation, value_error, vector3,
};
use hybrid_core::tracking::{
    AntxHybridPid as CoreAntxHybridPid, AntxHybridPidConfig, AntxHybridPidOutput,
};
use hybrid_core::{Controller, LogicVar, Measurement};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::control::registry::{AntxPidKeys, ControllerConfig, ControllerKind, ControllerSpec};

/// The registry's validation of `keys`.
fn antx_config(keys: AntxPidKeys) -> PyResult<(LogicVar, AntxHybridPidConfig<f64>)> {
    let spec = ControllerSpec::AntxHybridPid(keys);
    let h0 = spec.logic_var().map_err(value_error)?;
    match spec.config(&NO_PLANT).map_err(value_error)? {
        ControllerConfig::AntxHybridPid(config) => Ok((h0, config)),
        _ => Err(crate::convert::internal(
            "an `antx_hybrid_pid` entry validates into an ANT-X config",
        )),
    }
}

/// The ANT-X hybrid PID (thesis 2.4.2, (2.34); hybrid-core ``AntxHybridPid``), normalized
/// moments (roll, pitch, yaw) saturated to [-1, 1]:
///
/// ``u = -(C_d omega_e + (J C_i + c_p I) h eps_e + C_i C_d I_e)``, ``I_e_dot = h eps_e``,
/// with ``q_e = q_d^-1 (x) q`` (1.28), ``omega_e = omega - R(q_e)^T omega_d`` (2.28), all
/// gains diagonal (per axis), ``h`` from the hysteresis (2.13). No ``Xi`` and no
/// ``omega_d_dot`` term (it is accepted and checked, not used). ``I_e`` is a forward-Euler
/// integral kept at a jump; with ``anti_windup`` an axis saturated this step does not
/// integrate further into saturation.
///
/// ``AntxHybridPid(*, inertia_kg_m2=(0.00307, 0.00307, 0.00239), c_i=(18, 18, 0.003),
/// c_d=(0.1, 0.1, 0.2), c_p=0.008, delta=0.11, anti_windup=True, h0=1, rate_hz=1000.0)``
///
/// Args (keyword-only):
///     inertia_kg_m2: diagonal of J in the ``J C_i`` term [kg m^2], each > 0 (a number,
///         3 numbers or a diagonal 3x3).
///     c_i: diagonal of C_i [1/s], each > 0 (same forms).
///     c_d: diagonal of C_d [1/(rad/s)], each > 0 (same forms).
///     c_p: attitude gain c_p > 0.
///     delta: hysteresis half-width, >= 0.
///     anti_windup: conditional integration while saturated (False is (2.34) literally).
///     h0: initial logic variable, +1 or -1.
///     rate_hz: the frequency ``step`` is called at [Hz], > 0.
///
/// Defaults: ``antx_tracking`` (thesis 3.2.2, (3.5)-(3.7)). The core's docs measure these
/// gains as poorly damped on the ANT-X plant; they are kept as the thesis gives them.
#[pyclass(name = "AntxHybridPid", module = "hybrid_attitude._core")]
pub struct PyAntxHybridPid {
    inner: CoreAntxHybridPid<f64>,
    h0: LogicVar,
    rate_hz: f64,
    last: Option<AntxHybridPidOutput<f64>>,
}

#[pymethods]
impl PyAntxHybridPid {
    #[new]
    #[pyo3(signature = (
        *,
        inertia_kg_m2 = None,
        c_i = None,
        c_d = None,
        c_p = None,
        delta = None,
        anti_windup = None,
        h0 = 1,
        rate_hz = 1000.0,
    ))]
    #[pyo3(text_signature = "(*, inertia_kg_m2=(0.00307, 0.00307, 0.00239), \
        c_i=(18.0, 18.0, 0.003), c_d=(0.1, 0.1, 0.2), c_p=0.008, delta=0.11, \
        anti_windup=True, h0=1, rate_hz=1000.0)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        inertia_kg_m2: Option<Bound<'_, PyAny>>,
        c_i: Option<Bound<'_, PyAny>>,
        c_d: Option<Bound<'_, PyAny>>,
        c_p: Option<f64>,
        delta: Option<f64>,
        anti_windup: Option<bool>,
        h0: i64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let (h0, config) = antx_config(AntxPidKeys {
            label: None,
            h0: Some(h0_key(h0)?),
            delta,
            c_i: optional_matrix("c_i", c_i.as_ref())?,
            c_d: optional_matrix("c_d", c_d.as_ref())?,
            c_p,
            inertia_kg_m2: optional_matrix("inertia_kg_m2", inertia_kg_m2.as_ref())?,
            anti_windup,
        })?;
        let mut inner = CoreAntxHybridPid::new(config, period(rate_hz)?)
            .map_err(|e| core_value_error(e, &[]))?;
        let mut s = inner.state();
        s.logic.h = h0;
        inner.reset(s);
        Ok(Self {
            inner,
            h0,
            rate_hz,
            last: None,
        })
    }

    /// One step of (2.34); returns the normalized moments (roll, pitch, yaw) in [-1, 1] as a
    /// float64 array of shape (3,).
    ///
    /// Args:
    ///     q_wb: measured attitude [w, x, y, z], body -> NED; renormalized.
    ///     omega_b: measured body rate [rad/s], body frame.
    ///     q_d: desired attitude [w, x, y, z], desired frame -> NED; None is the identity.
    ///     omega_d: desired rate [rad/s] in the desired frame; None is zero.
    ///     omega_d_dot: [rad/s^2], not used by (2.34) but checked (non-finite is a fault);
    ///         None is zero.
    ///
    /// ``law.step(q, w, **reference_filter.step(q_sp))`` feeds a filtered reference. A bad
    /// input holds the previous moments, freezes the integral, skips the logic update and
    /// is flagged in ``last`` (it never raises).
    #[pyo3(signature = (q_wb, omega_b, q_d = None, omega_d = None, omega_d_dot = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q_wb: &Bound<'py, PyAny>,
        omega_b: &Bound<'py, PyAny>,
        q_d: Option<Bound<'py, PyAny>>,
        omega_d: Option<Bound<'py, PyAny>>,
        omega_d_dot: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let meas = Measurement::new(
            quaternion("q_wb", q_wb)?,
            vector3("omega_b", " [x, y, z]", omega_b)?,
        );
        let sp = reference_sample(q_d.as_ref(), omega_d.as_ref(), omega_d_dot.as_ref())?;
        let out = self.inner.step(&meas, &sp);
        self.last = Some(out);
        Ok(array3(py, &out.moments))
    }

    /// Reset: integral and moments zero, no jumps, ``h = h0`` (the constructor's unless
    /// given).
    #[pyo3(signature = (h0 = None))]
    fn reset(&mut self, h0: Option<i64>) -> PyResult<()> {
        let h = logic_var_or(h0, self.h0)?;
        self.inner.reset(hybrid_core::AntxHybridPidState::new(h));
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

    /// 'antx_hybrid_pid' (the scenario file's name of this law).
    #[getter]
    fn kind(&self) -> &'static str {
        ControllerKind::AntxHybridPid.name()
    }

    /// The frequency [Hz] ``step`` is meant to be called at.
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// The integral ``I_e`` [s] the next step will use, (3,).
    #[getter]
    fn integral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.state().integral)
    }

    /// The output of the last step as a dict, or None before the first step (and after
    /// ``reset``): ``moments`` (3,) in [-1, 1]; ``raw`` (3,), before the clamp; its terms
    /// ``proportional`` = ``-(J C_i + c_p I) h eps_e``, ``damping`` = ``-C_d omega_e``,
    /// ``integral`` = ``-C_i C_d I_e`` (zero on a held step); ``i_e`` (3,) [s], the integral
    /// these moments used; ``saturation`` (dict ``positive``/``negative``, 3 bools each);
    /// ``q_e`` (4,) [w, x, y, z]; ``omega_e`` (3,) [rad/s]; ``h``, ``jumped``, ``jumps``,
    /// ``fault`` (bool), ``fault_flags`` (dict).
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = &self.last else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("moments", array3(py, &o.moments))?;
        d.set_item("raw", array3(py, &o.raw))?;
        d.set_item("proportional", array3(py, &o.proportional))?;
        d.set_item("damping", array3(py, &o.damping))?;
        d.set_item("integral", array3(py, &o.integral))?;
        d.set_item("i_e", array3(py, &o.i_e))?;
        d.set_item("saturation", saturation(py, &o.saturation)?)?;
        d.set_item("omega_e", array3(py, &o.omega_e))?;
        common_last(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
        Ok(Some(d))
    }

    /// The configuration as a dict of the constructor's keyword arguments (diagonals as
    /// lists of 3), so that ``AntxHybridPid(**law.config)`` builds the same law.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("inertia_kg_m2", list3(&c.inertia))?;
        d.set_item("c_i", list3(&c.c_i))?;
        d.set_item("c_d", list3(&c.c_d))?;
        d.set_item("c_p", c.c_p)?;
        d.set_item("delta", delta_of(&c.sign_rule))?;
        d.set_item("anti_windup", c.anti_windup)?;
        d.set_item("h0", self.h0.as_i8())?;
        d.set_item("rate_hz", self.rate_hz)?;
        Ok(d)
    }

    /// `AntxHybridPid(kind='antx_hybrid_pid', h=+1, jumps=0)`: the sign in force and the jump
    /// count.
    fn __repr__(&self) -> String {
        format!(
            "AntxHybridPid(kind='antx_hybrid_pid', h={:+}, jumps={})",
            self.h(),
            self.jumps()
        )
    }
}
