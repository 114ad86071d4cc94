//! `Cascade`: the baseline, hybrid and continuous cascades (the registry's `baseline`,
//! `hybrid` and `continuous`).

use super::{logic_var_or, validate};
use crate::convert::{
    array3, body_vector, common_last, core_value_error, delta_of, divider, gains, h0 as h0_key,
    list3, period, quaternion, saturation, vector3,
};
use hybrid_core::cascade::{CascadeOutput, CascadeState};
use hybrid_core::{AttitudeSetpoint, Cascade as CoreCascade, Controller, LogicVar, Measurement};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::control::registry::{
    CascadeKeys, ControllerConfig, ControllerKind, ControllerSpec, LawContext,
};

/// The registry's entry of cascade `kind` with `keys` (`kind` is Python's argument: the
/// three cascades share one class).
fn cascade_spec(kind: &str, keys: CascadeKeys) -> PyResult<ControllerSpec> {
    match kind {
        "hybrid" => Ok(ControllerSpec::Hybrid(keys)),
        "baseline" => Ok(ControllerSpec::Baseline(keys)),
        "continuous" => Ok(ControllerSpec::Continuous(keys)),
        other => Err(PyValueError::new_err(format!(
            "kind: expected 'hybrid', 'baseline' or 'continuous', got '{other}'"
        ))),
    }
}

/// The attitude cascade of the thesis: attitude P law -> PX4 rate PID -> moments saturated
/// to +-1 (hybrid-core `Cascade`).
///
/// `Cascade(*, kind='hybrid', kp=(10, 10, 2.8), yaw_weight=1.0,
/// rate_limit_rad_s=(10, 10, 10), rate_p=(0.08, 0.08, 0.2), rate_i=(0.05, 0.05, 0.1),
/// rate_d=(0.0015, 0.0015, 0), rate_ff=(0, 0, 0), rate_integrator_limit=(0.3, 0.3, 0.3),
/// delta=None, h0=1, rate_hz=1000.0, attitude_divider=4)`
///
/// The attitude law is `omega_sp = sat(-2 K (.) s eps_e + yaw feed-forward, +-omega_max)`
/// [rad/s], FRD body frame, with `q_e = q_d^-1 (x) q = [eta_e, eps_e]` (1.28), where the
/// sign `s` is:
///
/// - ``kind='baseline'``: PX4's, the sign of ``canonical()`` (thesis 1.4.3, (1.34));
///   its sign switches are counted as ``jumps`` (the chattering count);
/// - ``kind='hybrid'``: the logic variable ``h`` of the hysteresis (2.13), half-width
///   ``delta`` (default 0.11, 3.1.2): ``h <- -h`` when ``h eta_e < -delta`` (2.33);
/// - ``kind='continuous'``: fixed at ``h0`` (a hysteresis with ``delta = 1`` that never
///   jumps, 1.4.2); it unwinds.
///
/// The rate PID is PX4's ``RateControl``: ``P e + I (integral, 400 deg/s fade, saturation
/// feedback) - D alpha + FF omega_sp``, ``e = omega_sp - omega``; its output is clamped to
/// +-1 per axis and the clamp's saturation feeds the next integrator update.
///
/// Defaults are the thesis' yaw-180 tuning (3.1.2, Table 3.2; FF 0 and the integrator limit
/// 0.3 are PX4's), the same keys, units and defaults as a scenario file's
/// ``[[controllers]]``. ``step`` is the rate loop at ``rate_hz`` [Hz] (default 1000); the
/// attitude law runs on every ``attitude_divider``-th step, the first included (default 4:
/// 250 Hz), and its rate setpoint is held in between, so ``h`` is sampled once per attitude
/// tick, as in the simulator.
///
/// Args (keyword-only):
///     kind: 'hybrid', 'baseline' or 'continuous'.
///     kp: attitude gains K (roll, pitch, yaw) [1/s], >= 0.
///     yaw_weight: PX4 ``MC_YAW_WEIGHT`` in [0, 1]; 1 is the plain law of the thesis.
///     rate_limit_rad_s: body-rate setpoint limits (roll, pitch, yaw) [rad/s], > 0.
///     rate_p, rate_i, rate_d, rate_ff: rate PID gains per axis, >= 0 (P [1/(rad/s)],
///         I [1/rad], D [1/(rad/s^2)], FF [1/(rad/s)]; outputs are normalized moments).
///     rate_integrator_limit: absolute integrator limits per axis, >= 0.
///     delta: hysteresis half-width (``hybrid`` only; default 0.11; >= 1 never jumps).
///     h0: initial logic variable, +1 or -1.
///     rate_hz: rate-loop frequency [Hz], > 0.
///     attitude_divider: rate-loop steps per attitude step, >= 1.
///
/// Raises:
///     ValueError: a bad kind or gain, with the argument, component, value and reason, in
///         the words of the ``hybrid`` command (the registry's checks of a
///         ``[[controllers]]`` entry).
#[pyclass(name = "Cascade", module = "hybrid_attitude._core")]
pub struct PyCascade {
    kind: ControllerKind,
    inner: CoreCascade<f64>,
    h0: LogicVar,
    rate_hz: f64,
    last: Option<CascadeOutput<f64>>,
}

#[pymethods]
impl PyCascade {
    #[new]
    #[pyo3(signature = (
        *,
        kind = None,
        kp = None,
        yaw_weight = None,
        rate_limit_rad_s = None,
        rate_p = None,
        rate_i = None,
        rate_d = None,
        rate_ff = None,
        rate_integrator_limit = None,
        delta = None,
        h0 = 1,
        rate_hz = 1000.0,
        attitude_divider = 4,
    ))]
    #[pyo3(
        text_signature = "(*, kind='hybrid', kp=(10.0, 10.0, 2.8), yaw_weight=1.0, \
        rate_limit_rad_s=(10.0, 10.0, 10.0), rate_p=(0.08, 0.08, 0.2), \
        rate_i=(0.05, 0.05, 0.1), rate_d=(0.0015, 0.0015, 0.0), rate_ff=(0.0, 0.0, 0.0), \
        rate_integrator_limit=(0.3, 0.3, 0.3), delta=None, h0=1, rate_hz=1000.0, \
        attitude_divider=4)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn new(
        kind: Option<String>,
        kp: Option<Bound<'_, PyAny>>,
        yaw_weight: Option<f64>,
        rate_limit_rad_s: Option<Bound<'_, PyAny>>,
        rate_p: Option<Bound<'_, PyAny>>,
        rate_i: Option<Bound<'_, PyAny>>,
        rate_d: Option<Bound<'_, PyAny>>,
        rate_ff: Option<Bound<'_, PyAny>>,
        rate_integrator_limit: Option<Bound<'_, PyAny>>,
        delta: Option<f64>,
        h0: i64,
        rate_hz: f64,
        attitude_divider: i64,
    ) -> PyResult<Self> {
        let keys = CascadeKeys {
            label: None,
            h0: Some(h0_key(h0)?),
            delta,
            kp: gains("kp", kp.as_ref())?,
            yaw_weight,
            rate_limit_rad_s: gains("rate_limit_rad_s", rate_limit_rad_s.as_ref())?,
            rate_p: gains("rate_p", rate_p.as_ref())?,
            rate_i: gains("rate_i", rate_i.as_ref())?,
            rate_d: gains("rate_d", rate_d.as_ref())?,
            rate_ff: gains("rate_ff", rate_ff.as_ref())?,
            rate_integrator_limit: gains("rate_integrator_limit", rate_integrator_limit.as_ref())?,
        };
        let spec = cascade_spec(kind.as_deref().unwrap_or("hybrid"), keys)?;
        let context = LawContext {
            attitude_divider: divider(attitude_divider)?,
            plant_inertia: None,
        };
        let (h0, config) = validate(&spec, &context)?;
        let ControllerConfig::Cascade(config) = config else {
            return Err(crate::convert::internal(
                "a cascade's entry validates into a cascade config",
            ));
        };
        let mut inner =
            CoreCascade::new(config, period(rate_hz)?).map_err(|e| core_value_error(e, &[]))?;
        inner.reset(CascadeState::new(h0));
        Ok(Self {
            kind: spec.kind(),
            inner,
            h0,
            rate_hz,
            last: None,
        })
    }

    /// One rate-loop step; returns the normalized moments (roll, pitch, yaw) in [-1, 1] as a
    /// float64 array of shape (3,).
    ///
    /// The attitude law runs when this step is an attitude tick (every
    /// ``attitude_divider``-th call, the first included; ``last["attitude_tick"]``), else
    /// its rate setpoint is held; the rate PID runs on every call.
    ///
    /// Args:
    ///     q_wb: measured attitude [w, x, y, z], FRD body -> NED (Hamilton); renormalized.
    ///     omega_b: measured body rate [rad/s], FRD body frame.
    ///     q_d: desired attitude [w, x, y, z], body -> NED.
    ///     yaw_rate: yaw-rate feed-forward [rad/s] about the NED down axis (PX4
    ///         ``yawspeed_setpoint``); NaN is ignored and flagged.
    ///     alpha_b: measured angular acceleration [rad/s^2], body frame, for the D term
    ///         (derivative on measurement); None means zero.
    ///
    /// A NaN, infinite or zero quaternion holds the rate setpoint and skips the logic
    /// update; a non-finite rate holds the previous moments and freezes the integrator; both
    /// are flagged in ``last["fault"]``/``last["fault_flags"]`` and never raise.
    #[pyo3(signature = (q_wb, omega_b, q_d, yaw_rate = 0.0, alpha_b = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q_wb: &Bound<'py, PyAny>,
        omega_b: &Bound<'py, PyAny>,
        q_d: &Bound<'py, PyAny>,
        yaw_rate: f64,
        alpha_b: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let meas = Measurement {
            q_wb: quaternion("q_wb", q_wb)?,
            omega_b: vector3("omega_b", " [x, y, z]", omega_b)?,
            alpha_b: body_vector("alpha_b", alpha_b.as_ref())?,
        };
        let sp = AttitudeSetpoint {
            q_wb: quaternion("q_d", q_d)?,
            yaw_rate,
        };
        let out = self.inner.step(&meas, &sp);
        self.last = Some(out);
        Ok(array3(py, &out.moments))
    }

    /// Reset to the initial state: integrator and outputs zero, attitude law due on the next
    /// step, no jumps, ``h = h0`` (the constructor's unless given, +1 or -1).
    #[pyo3(signature = (h0 = None))]
    fn reset(&mut self, h0: Option<i64>) -> PyResult<()> {
        let h = logic_var_or(h0, self.h0)?;
        self.inner.reset(CascadeState::new(h));
        self.last = None;
        Ok(())
    }

    /// The sign in force: +1 or -1 (for the baseline, the sign ``canonical()`` picked).
    #[getter]
    fn h(&self) -> i8 {
        self.inner.state().attitude.logic.h.as_i8()
    }

    /// Jumps of ``h`` since construction or ``reset`` (the baseline's sign switches).
    #[getter]
    fn jumps(&self) -> u32 {
        self.inner.state().attitude.logic.jumps
    }

    /// 'hybrid', 'baseline' or 'continuous'.
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.name()
    }

    /// The rate-loop frequency [Hz] ``step`` is meant to be called at.
    #[getter]
    fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Rate-loop steps per attitude step.
    #[getter]
    fn attitude_divider(&self) -> u32 {
        self.inner.config().attitude_divider
    }

    /// The integrator of the rate PID (roll, pitch, yaw), normalized-moment units, as a (3,)
    /// array: what the next step's I term uses.
    #[getter]
    fn integral<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array3(py, &self.inner.state().rate.integral)
    }

    /// The whole output of the last step as a dict, or None before the first step (and after
    /// ``reset``):
    ///
    /// - ``moments`` (3,): normalized moments in [-1, 1];
    /// - ``rate_sp_b`` (3,): body-rate setpoint in force [rad/s];
    /// - ``q_e`` (4,): error quaternion ``q_d^-1 (x) q`` [w, x, y, z] of the last attitude
    ///   tick;
    /// - ``h`` (+1/-1), ``jumped`` (bool, this step), ``jumps`` (int);
    /// - ``attitude_tick`` (bool): whether the attitude law ran this step;
    /// - ``rate_pid``: dict of (3,) arrays ``torque`` (before the clamp), ``p``, ``i``
    ///   (the integrator used), ``d``, ``ff``;
    /// - ``saturation``: dict ``positive``/``negative``, 3 bools each, of the +-1 clamp;
    /// - ``fault`` (bool): any input fault; ``fault_flags``: dict ``attitude``,
    ///   ``setpoint``, ``rates``, ``held``.
    #[getter]
    fn last<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = &self.last else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("moments", array3(py, &o.moments))?;
        d.set_item("rate_sp_b", array3(py, &o.rate_sp_b))?;
        common_last(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
        d.set_item("attitude_tick", o.attitude_tick)?;
        let pid = PyDict::new(py);
        pid.set_item("torque", array3(py, &o.rate_pid.torque))?;
        pid.set_item("p", array3(py, &o.rate_pid.p))?;
        pid.set_item("i", array3(py, &o.rate_pid.i))?;
        pid.set_item("d", array3(py, &o.rate_pid.d))?;
        pid.set_item("ff", array3(py, &o.rate_pid.ff))?;
        d.set_item("rate_pid", pid)?;
        d.set_item("saturation", saturation(py, &o.saturation)?)?;
        Ok(Some(d))
    }

    /// The configuration as a dict of the constructor's keyword arguments (lists of floats),
    /// so that ``Cascade(**c.config)`` builds the same controller.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("kind", self.kind.name())?;
        d.set_item("kp", list3(&c.attitude.kp))?;
        d.set_item("yaw_weight", c.attitude.yaw_weight)?;
        d.set_item("rate_limit_rad_s", list3(&c.attitude.rate_limit))?;
        d.set_item("rate_p", list3(&c.rate.gain_p))?;
        d.set_item("rate_i", list3(&c.rate.gain_i))?;
        d.set_item("rate_d", list3(&c.rate.gain_d))?;
        d.set_item("rate_ff", list3(&c.rate.gain_ff))?;
        d.set_item("rate_integrator_limit", list3(&c.rate.integrator_limit))?;
        if self.kind.has_delta()
            && let Some(delta) = delta_of(&c.attitude.sign_rule)
        {
            d.set_item("delta", delta)?;
        }
        d.set_item("h0", self.h0.as_i8())?;
        d.set_item("rate_hz", self.rate_hz)?;
        d.set_item("attitude_divider", c.attitude_divider)?;
        Ok(d)
    }

    /// `Cascade(kind='hybrid', h=+1, jumps=0)`: the kind, the sign in force and the jump count.
    fn __repr__(&self) -> String {
        format!(
            "Cascade(kind='{}', h={:+}, jumps={})",
            self.kind.name(),
            self.h(),
            self.jumps()
        )
    }
}
