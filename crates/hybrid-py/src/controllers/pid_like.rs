//! `HybridPidLike`: Su's hybrid PID-like tracking law (the registry's `hybrid_pid_like`).

use super::{logic_var_or, validate};
use crate::convert::{
    array3, common_last, core_value_error, delta_of, h0 as h0_key, optional_matrix, period,
    quaternion, reference_sample, rows3, vector3,
};
use hybrid_core::tracking::{HybridPidLikeConfig, HybridPidLikeLaw, HybridPidLikeOutput};
use hybrid_core::{Controller, LogicVar, Measurement};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::control::registry::{
    ControllerConfig, ControllerKind, ControllerSpec, LawContext, PidLikeKeys,
};

/// Su's hybrid PID-like tracking law (thesis 2.3, (2.30)-(2.32); hybrid-core
/// ``HybridPidLikeLaw``), torque [N m], FRD body frame:
///
/// ``tau = -Xi - h (J C_i + c_p I) eps_e - C_d omega_e - C_d C_i I_e``,
/// ``I_e_dot = h eps_e``, with ``q_e = q_d^-1 (x) q`` (1.28),
/// ``omega_e = omega - R(q_e)^T omega_d`` (2.28) and the feed-forward
/// ``Xi = -S(w) J w + J (S(omega_e) R(q_e)^T omega_d - R(q_e)^T omega_d_dot)``,
/// ``w = omega`` (2.29). ``h`` follows the hysteresis (2.13) (at most one jump per step,
/// before the law); ``I_e`` is a forward-Euler integral at ``rate_hz`` (the torque of a step
/// uses the integral before that step's update) and is kept at a jump.
///
/// ``HybridPidLike(*, inertia_kg_m2=[[30, 10, 5], [10, 20, 3], [5, 3, 15]], c_i=0.1,
/// c_d=15.0, c_p=25.0, delta=0.11, h0=1, rate_hz=1000.0)``
///
/// Args (keyword-only):
///     inertia_kg_m2: the law's model of the inertia J [kg m^2], symmetric positive-definite
///         (a number, 3 numbers or 3x3 rows); default the thesis' J of 3.2.1 (a scenario
///         defaults it to the plant's).
///     c_i: integral gain C_i [1/s], symmetric positive-definite (same forms).
///     c_d: damping C_d [N m s/rad], symmetric positive-definite (same forms).
///     c_p: attitude gain c_p > 0 [N m].
///     delta: hysteresis half-width, >= 0.
///     h0: initial logic variable, +1 or -1.
///     rate_hz: the frequency ``step`` is called at [Hz], > 0.
///
/// Defaults: ``su_tracking`` (thesis 3.2.1, Table 3.3).
#[pyclass(name = "HybridPidLike", module = "hybrid_attitude._core")]
pub struct PyHybridPidLike {
    inner: HybridPidLikeLaw<f64>,
    h0: LogicVar,
    rate_hz: f64,
    last: Option<HybridPidLikeOutput<f64>>,
}

#[pymethods]
impl PyHybridPidLike {
    #[new]
    #[pyo3(signature = (
        *,
        inertia_kg_m2 = None,
        c_i = None,
        c_d = None,
        c_p = None,
        delta = None,
        h0 = 1,
        rate_hz = 1000.0,
    ))]
    #[pyo3(
        text_signature = "(*, inertia_kg_m2=[[30.0, 10.0, 5.0], [10.0, 20.0, 3.0], \
        [5.0, 3.0, 15.0]], c_i=0.1, c_d=15.0, c_p=25.0, delta=0.11, h0=1, rate_hz=1000.0)"
    )]
    fn new(
        inertia_kg_m2: Option<Bound<'_, PyAny>>,
        c_i: Option<Bound<'_, PyAny>>,
        c_d: Option<Bound<'_, PyAny>>,
        c_p: Option<f64>,
        delta: Option<f64>,
        h0: i64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let spec = ControllerSpec::HybridPidLike(PidLikeKeys {
            label: None,
            h0: Some(h0_key(h0)?),
            delta,
            c_i: optional_matrix("c_i", c_i.as_ref())?,
            c_d: optional_matrix("c_d", c_d.as_ref())?,
            c_p,
            inertia_kg_m2: optional_matrix("inertia_kg_m2", inertia_kg_m2.as_ref())?,
        });
        // Without a plant, the law's model of the inertia defaults to the thesis' J (3.2.1).
        let context = LawContext {
            attitude_divider: 1,
            plant_inertia: Some(HybridPidLikeConfig::<f64>::thesis().inertia),
        };
        let (h0, config) = validate(&spec, &context)?;
        let ControllerConfig::HybridPidLike(config) = config else {
            return Err(crate::convert::internal(
                "a `hybrid_pid_like` entry validates into a PID-like config",
            ));
        };
        let mut inner = HybridPidLikeLaw::new(config, period(rate_hz)?)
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

    /// One step of (2.30); returns the torque ``tau`` [N m], FRD body frame, as a float64
    /// array of shape (3,).
    ///
    /// Args:
    ///     q_wb: measured attitude [w, x, y, z], body -> NED; renormalized.
    ///     omega_b: measured body rate [rad/s], body frame.
    ///     q_d: desired attitude [w, x, y, z], desired frame -> NED; None is the identity.
    ///     omega_d: desired rate [rad/s] in the desired frame (2.27); None is zero.
    ///     omega_d_dot: its derivative [rad/s^2] in the desired frame; None is zero.
    ///
    /// ``law.step(q, w, **reference_filter.step(q_sp))`` feeds a filtered reference.
    /// A NaN, infinite or zero quaternion or a non-finite rate or reference holds the
    /// previous torque, freezes the integral, skips the logic update and is flagged in
    /// ``last`` (it never raises).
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
        Ok(array3(py, &out.torque_b))
    }

    /// Reset: integral and torque zero, no jumps, ``h = h0`` (the constructor's unless
    /// given).
    #[pyo3(signature = (h0 = None))]
    fn reset(&mut self, h0: Option<i64>) -> PyResult<()> {
        let h = logic_var_or(h0, self.h0)?;
        self.inner.reset(hybrid_core::HybridPidLikeState::new(h));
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

    /// 'hybrid_pid_like' (the scenario file's name of this law).
    #[getter]
    fn kind(&self) -> &'static str {
        ControllerKind::HybridPidLike.name()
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
    /// ``reset``): ``torque_b`` (3,) [N m] and its terms ``feedforward`` = ``-Xi``,
    /// ``proportional`` = ``-h (J C_i + c_p I) eps_e``, ``damping`` = ``-C_d omega_e``,
    /// ``integral`` = ``-C_d C_i I_e`` (zero on a held step); ``i_e`` (3,) [s], the integral
    /// this torque used; ``q_e`` (4,) [w, x, y, z]; ``omega_e`` (3,) [rad/s], body frame;
    /// ``h``, ``jumped``, ``jumps``, ``fault`` (bool), ``fault_flags`` (dict).
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = &self.last else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("torque_b", array3(py, &o.torque_b))?;
        d.set_item("feedforward", array3(py, &o.feedforward))?;
        d.set_item("proportional", array3(py, &o.proportional))?;
        d.set_item("damping", array3(py, &o.damping))?;
        d.set_item("integral", array3(py, &o.integral))?;
        d.set_item("i_e", array3(py, &o.i_e))?;
        d.set_item("omega_e", array3(py, &o.omega_e))?;
        common_last(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
        Ok(Some(d))
    }

    /// The configuration as a dict of the constructor's keyword arguments (matrices as 3
    /// rows), so that ``HybridPidLike(**law.config)`` builds the same law.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("inertia_kg_m2", rows3(&c.inertia))?;
        d.set_item("c_i", rows3(&c.c_i))?;
        d.set_item("c_d", rows3(&c.c_d))?;
        d.set_item("c_p", c.c_p)?;
        d.set_item("delta", delta_of(&c.sign_rule))?;
        d.set_item("h0", self.h0.as_i8())?;
        d.set_item("rate_hz", self.rate_hz)?;
        Ok(d)
    }

    /// `HybridPidLike(kind='hybrid_pid_like', h=+1, jumps=0)`: the sign in force and the jump
    /// count.
    fn __repr__(&self) -> String {
        format!(
            "HybridPidLike(kind='hybrid_pid_like', h={:+}, jumps={})",
            self.h(),
            self.jumps()
        )
    }
}
