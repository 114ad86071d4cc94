//! The controllers of hybrid-core as Python classes: the cascades (baseline, hybrid,
//! continuous), Mayhew's hybrid torque law, Su's hybrid PID-like law, the ANT-X hybrid PID and
//! the S^3 reference filter.
//!
//! Thin wrappers: every class owns one core controller built from a validated config and a
//! fixed sample period, `step` converts the inputs, calls the core's `step` and returns the
//! command as a `float64` numpy array; the whole output of the last step is kept and turned
//! into a dict only when `last` is read. Constructor arguments are keyword-only and named,
//! with the same units and defaults, as the scenario file's `[[controllers]]` keys.
//!
//! Inputs are numpy arrays or any sequence of numbers; a wrong length or a non-number raises
//! `ValueError`/`TypeError` naming the argument. A NaN, infinite or zero quaternion, or a
//! non-finite rate, does not raise: the core holds its previous output and flags the fault,
//! which `last["fault"]` and `last["fault_flags"]` show. Quaternions reach the core as given
//! (`UnitQuaternion::new_unchecked`); the core renormalizes them itself with
//! `quat::safe_normalize` and flags the unusable ones.

use hybrid_core::cascade::{CascadeOutput, CascadeState};
use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::safe_normalize;
use hybrid_core::reference::{
    FilterDiscretization, ReferenceFilter as CoreReferenceFilter, ReferenceFilterConfig,
    ReferenceSample,
};
use hybrid_core::tracking::{
    AntxHybridPid as CoreAntxHybridPid, AntxHybridPidConfig, AntxHybridPidOutput,
    HybridPidLikeConfig, HybridPidLikeLaw, HybridPidLikeOutput,
};
use hybrid_core::{
    AttitudeConfig, AttitudeSetpoint, Cascade as CoreCascade, CascadeConfig, ConfigError,
    ConfigProblem, Controller, HybridTorqueConfig, HybridTorqueLaw, HybridTorqueState, InputFault,
    LogicVar, Measurement, RatePidConfig, SamplePeriod, Saturation, SignRule, TorqueOutput,
};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyFloat, PyString};

/// The thesis' hysteresis half-width `delta` (3.1.2).
const THESIS_DELTA: f64 = 0.11;

// ------------------------------------------------------------------ input conversion

/// The Python type name of `obj`, for error messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".to_string())
}

/// True for objects that are iterated as sequences of numbers (strings are not).
fn is_sequence(obj: &Bound<'_, PyAny>) -> bool {
    !obj.is_instance_of::<PyString>() && !obj.is_instance_of::<PyBytes>() && obj.try_iter().is_ok()
}

/// One number named `name`: a float, an int, a numpy scalar or anything with `__float__`
/// that is not a sequence or a string. `TypeError` otherwise.
fn number(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(f.value());
    }
    let not_a_number =
        || PyTypeError::new_err(format!("{name}: expected a number, got {}", type_name(obj)));
    if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() || is_sequence(obj) {
        return Err(not_a_number());
    }
    obj.extract::<f64>().map_err(|_| not_a_number())
}

/// `N` numbers named `name` (`what` describes their order, e.g. ` [w, x, y, z]`): a 1-D
/// numpy array or any sequence of numbers. `ValueError` on a wrong length, `TypeError` on a
/// non-sequence or a non-number element (named `name[i]`).
fn numbers<const N: usize>(name: &str, what: &str, obj: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    let wrong_length = |got: String| {
        PyValueError::new_err(format!("{name}: expected {N} numbers{what}, got {got}"))
    };
    // Fast path: a contiguous 1-D float64 array.
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let len = PyUntypedArrayMethods::len(a);
        if len != N {
            return Err(wrong_length(len.to_string()));
        }
        if let Ok(v) = a.to_vec() {
            let mut out = [0.0; N];
            out.copy_from_slice(&v);
            return Ok(out);
        }
    }
    if !is_sequence(obj) {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected a sequence of {N} numbers{what}, got {}",
            type_name(obj)
        )));
    }
    if let Ok(len) = obj.len()
        && len != N
    {
        return Err(wrong_length(len.to_string()));
    }
    let mut out = [0.0; N];
    let mut count = 0;
    for item in obj.try_iter()? {
        let item = item?;
        if count == N {
            return Err(wrong_length(format!("more than {N}")));
        }
        out[count] = number(&format!("{name}[{count}]"), &item)?;
        count += 1;
    }
    if count != N {
        return Err(wrong_length(count.to_string()));
    }
    Ok(out)
}

/// A 3-vector; `what` describes the components.
fn vector3(name: &str, what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    numbers::<3>(name, what, obj).map(Vector3::from)
}

/// An optional 3-vector, `default` when absent (`None`).
fn vector3_or(
    name: &str,
    what: &str,
    obj: Option<&Bound<'_, PyAny>>,
    default: Vector3<f64>,
) -> PyResult<Vector3<f64>> {
    match obj {
        Some(o) if !o.is_none() => vector3(name, what, o),
        _ => Ok(default),
    }
}

/// A body-frame vector [x, y, z] (rates, accelerations); `None` means zero.
fn body_vector(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vector3<f64>> {
    vector3_or(name, " [x, y, z]", obj, Vector3::zeros())
}

/// A quaternion `[w, x, y, z]`, passed to the core as given: the core renormalizes it and
/// flags a NaN, infinite or zero one (it is not normalized here).
fn quaternion(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<UnitQuaternion<f64>> {
    let [w, x, y, z] = numbers::<4>(name, " [w, x, y, z]", obj)?;
    Ok(UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)))
}

/// An optional quaternion; the identity when absent (`None`).
fn quaternion_or_identity(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<UnitQuaternion<f64>> {
    match obj {
        Some(o) if !o.is_none() => quaternion(name, o),
        _ => Ok(UnitQuaternion::identity()),
    }
}

/// A quaternion used as a configuration value: finite and non-zero (`ValueError`
/// otherwise), normalized with `quat::safe_normalize`.
fn config_quaternion(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<UnitQuaternion<f64>> {
    let q = numbers::<4>(name, " [w, x, y, z]", obj)?;
    if let Some(i) = q.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}[{i}]: must be finite (got {})",
            q[i]
        )));
    }
    safe_normalize(&Quaternion::new(q[0], q[1], q[2], q[3]))
        .ok_or_else(|| PyValueError::new_err(format!("{name}: must not be zero")))
}

/// A 3x3 matrix as the scenario file accepts it: a number `s` (`s I`), three numbers (a
/// diagonal) or three rows of three numbers (a nested sequence or a 2-D array).
fn matrix3(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    if !is_sequence(obj) {
        if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected a number (times I), 3 numbers (a diagonal) or 3 rows of 3 \
                 numbers, got {}",
                type_name(obj)
            )));
        }
        return number(name, obj).map(|s| Matrix3::identity() * s);
    }
    let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.take(4).collect::<PyResult<_>>()?;
    if items.len() != 3 {
        let got = if items.len() > 3 {
            "more than 3 items".to_string()
        } else {
            format!("{} items", items.len())
        };
        return Err(PyValueError::new_err(format!(
            "{name}: expected a number (times I), 3 numbers (a diagonal) or 3 rows of 3 \
             numbers, got {got}"
        )));
    }
    if !is_sequence(&items[0]) {
        let d = numbers::<3>(name, " (a diagonal)", obj)?;
        return Ok(Matrix3::from_diagonal(&Vector3::from(d)));
    }
    let mut m = Matrix3::zeros();
    for (i, row) in items.iter().enumerate() {
        let r = numbers::<3>(&format!("{name}[{i}]"), " (a matrix row)", row)?;
        for (j, x) in r.iter().enumerate() {
            m[(i, j)] = *x;
        }
    }
    Ok(m)
}

/// An optional matrix, `default` when absent (`None`).
fn matrix3_or(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    default: Matrix3<f64>,
) -> PyResult<Matrix3<f64>> {
    match obj {
        Some(o) if !o.is_none() => matrix3(name, o),
        _ => Ok(default),
    }
}

/// An optional diagonal matrix (a number, three numbers or a diagonal 3x3), its diagonal;
/// `default` when absent.
fn diagonal_or(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    default: Vector3<f64>,
) -> PyResult<Vector3<f64>> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    let m = matrix3(name, o)?;
    let d = m.diagonal();
    let off_diagonal = m - Matrix3::from_diagonal(&d);
    if off_diagonal.iter().any(|x| *x != 0.0) {
        return Err(PyValueError::new_err(format!(
            "{name}: must be diagonal (a number, three numbers or a diagonal 3x3)"
        )));
    }
    Ok(d)
}

/// The initial logic variable from `h0` (+1 or -1).
fn logic_var(h0: i64) -> PyResult<LogicVar> {
    match h0 {
        1 => Ok(LogicVar::Pos),
        -1 => Ok(LogicVar::Neg),
        other => Err(PyValueError::new_err(format!(
            "h0: must be 1 or -1 (got {other})"
        ))),
    }
}

/// An optional `h0` override of `reset`, else `default`.
fn logic_var_or(h0: Option<i64>, default: LogicVar) -> PyResult<LogicVar> {
    h0.map_or(Ok(default), logic_var)
}

/// The sample period of a `rate_hz` loop.
fn period(rate_hz: f64) -> PyResult<SamplePeriod<f64>> {
    SamplePeriod::from_hz(rate_hz).map_err(|e| config_error(e, &[]))
}

/// How core config fields map to constructor arguments: `(core field, argument, matrix)`.
type FieldNames = [(&'static str, &'static str, bool)];

/// A core `ConfigError` as a `ValueError` naming the constructor argument, the component,
/// the reason and the value, and the core's field.
fn config_error(e: ConfigError, names: &FieldNames) -> PyErr {
    let (arg, matrix) = match e.field {
        "sample_rate_hz" | "sample_period" => ("rate_hz", false),
        field => names
            .iter()
            .find(|(core, _, _)| *core == field)
            .map_or((field, false), |(_, arg, matrix)| (*arg, *matrix)),
    };
    let axis = match e.axis {
        Some(a) if matrix => format!("[{}][{}]", a / 3, a % 3),
        Some(a) => format!("[{a}]"),
        None => String::new(),
    };
    let got = if matches!(e.problem, ConfigProblem::NotSymmetricPositiveDefinite) {
        format!("smallest eigenvalue {}", e.value)
    } else {
        format!("got {}", e.value)
    };
    PyValueError::new_err(format!(
        "{arg}{axis}: {} ({got}; `{}` in the core config)",
        e.problem, e.field
    ))
}

// ------------------------------------------------------------------ output conversion

/// A vector as a `(3,)` float64 array.
fn array3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &[v.x, v.y, v.z])
}

/// A quaternion as a `(4,)` float64 array `[w, x, y, z]`.
fn array4<'py>(py: Python<'py>, q: &UnitQuaternion<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &[q.w, q.i, q.j, q.k])
}

/// A vector as a list of 3 floats (for `config`).
fn list3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A matrix as 3 rows of 3 floats (for `config`).
fn rows3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// The input-fault flags as a dict.
fn fault_flags<'py>(py: Python<'py>, f: &InputFault) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("attitude", f.attitude)?;
    d.set_item("setpoint", f.setpoint)?;
    d.set_item("rates", f.rates)?;
    d.set_item("held", f.held)?;
    Ok(d)
}

/// The saturation flags as a dict of two lists of 3 bools (roll, pitch, yaw).
fn saturation<'py>(py: Python<'py>, s: &Saturation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("positive", s.positive)?;
    d.set_item("negative", s.negative)?;
    Ok(d)
}

/// The entries every `last` dict has: `q_e`, `h`, `jumped`, `jumps`, `fault`, `fault_flags`.
fn common<'py>(
    d: &Bound<'py, PyDict>,
    q_e: &UnitQuaternion<f64>,
    h: LogicVar,
    (jumped, jumps): (bool, u32),
    fault: &InputFault,
) -> PyResult<()> {
    let py = d.py();
    d.set_item("q_e", array4(py, q_e))?;
    d.set_item("h", h.as_i8())?;
    d.set_item("jumped", jumped)?;
    d.set_item("jumps", jumps)?;
    d.set_item("fault", fault.any())?;
    d.set_item("fault_flags", fault_flags(py, fault)?)?;
    Ok(())
}

/// The sign rule's `delta`, if it has one.
fn delta_of(rule: &SignRule<f64>) -> Option<f64> {
    match rule {
        SignRule::Hysteresis { delta } => Some(*delta),
        SignRule::Px4Canonical => None,
    }
}

// ------------------------------------------------------------------ cascades

/// Which cascade.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CascadeKind {
    Baseline,
    Hybrid,
    Continuous,
}

impl CascadeKind {
    fn parse(kind: &str) -> PyResult<Self> {
        match kind {
            "baseline" => Ok(Self::Baseline),
            "hybrid" => Ok(Self::Hybrid),
            "continuous" => Ok(Self::Continuous),
            other => Err(PyValueError::new_err(format!(
                "kind: expected 'hybrid', 'baseline' or 'continuous', got '{other}'"
            ))),
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Hybrid => "hybrid",
            Self::Continuous => "continuous",
        }
    }
}

/// Core cascade fields and their constructor arguments.
const CASCADE_FIELDS: &FieldNames = &[
    ("attitude.kp", "kp", false),
    ("attitude.yaw_weight", "yaw_weight", false),
    ("attitude.rate_limit", "rate_limit_rad_s", false),
    ("attitude.sign_rule.delta", "delta", false),
    ("rate.gain_p", "rate_p", false),
    ("rate.gain_i", "rate_i", false),
    ("rate.gain_d", "rate_d", false),
    ("rate.gain_ff", "rate_ff", false),
    ("rate.integrator_limit", "rate_integrator_limit", false),
    ("attitude_divider", "attitude_divider", false),
    ("divider", "attitude_divider", false),
];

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
///     ValueError: a bad kind or gain, with the argument, component, value and reason.
#[pyclass(name = "Cascade", module = "hybrid_attitude._core")]
pub struct PyCascade {
    kind: CascadeKind,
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
        let kind = CascadeKind::parse(kind.as_deref().unwrap_or("hybrid"))?;
        let sign_rule = match (kind, delta) {
            (CascadeKind::Hybrid, d) => SignRule::Hysteresis {
                delta: d.unwrap_or(THESIS_DELTA),
            },
            (CascadeKind::Baseline, None) => SignRule::Px4Canonical,
            (CascadeKind::Continuous, None) => SignRule::continuous(),
            (k, Some(_)) => {
                return Err(PyValueError::new_err(format!(
                    "delta: `{}` has no hysteresis (only kind='hybrid' takes delta)",
                    k.name()
                )));
            }
        };
        let h0 = logic_var(h0)?;
        let divider = u32::try_from(attitude_divider).map_err(|_| {
            PyValueError::new_err(format!(
                "attitude_divider: must be an integer in [1, {}] (got {attitude_divider})",
                u32::MAX
            ))
        })?;
        let d = CascadeConfig::<f64>::thesis(sign_rule);
        let rpy = " [roll, pitch, yaw]";
        let config = CascadeConfig {
            attitude: AttitudeConfig {
                kp: vector3_or("kp", rpy, kp.as_ref(), d.attitude.kp)?,
                yaw_weight: yaw_weight.unwrap_or(d.attitude.yaw_weight),
                rate_limit: vector3_or(
                    "rate_limit_rad_s",
                    rpy,
                    rate_limit_rad_s.as_ref(),
                    d.attitude.rate_limit,
                )?,
                sign_rule,
            },
            rate: RatePidConfig {
                gain_p: vector3_or("rate_p", rpy, rate_p.as_ref(), d.rate.gain_p)?,
                gain_i: vector3_or("rate_i", rpy, rate_i.as_ref(), d.rate.gain_i)?,
                gain_d: vector3_or("rate_d", rpy, rate_d.as_ref(), d.rate.gain_d)?,
                gain_ff: vector3_or("rate_ff", rpy, rate_ff.as_ref(), d.rate.gain_ff)?,
                integrator_limit: vector3_or(
                    "rate_integrator_limit",
                    rpy,
                    rate_integrator_limit.as_ref(),
                    d.rate.integrator_limit,
                )?,
            },
            attitude_divider: divider,
        };
        let mut inner = CoreCascade::new(config, period(rate_hz)?)
            .map_err(|e| config_error(e, CASCADE_FIELDS))?;
        inner.reset(CascadeState::new(h0));
        Ok(Self {
            kind,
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
        common(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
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
        if self.kind == CascadeKind::Hybrid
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

// ------------------------------------------------------------------ Mayhew (2.23)

const TORQUE_FIELDS: &FieldNames = &[
    ("torque.c", "c", false),
    ("torque.k_omega", "k_omega", true),
    ("torque.sign_rule.delta", "delta", false),
];

/// Mayhew's hybrid torque law (thesis 2.2, (2.23); hybrid-core ``HybridTorqueLaw``):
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
    inner: HybridTorqueLaw<f64>,
    h0: LogicVar,
    rate_hz: f64,
    last: Option<TorqueOutput<f64>>,
}

#[pymethods]
impl PyHybridTorque {
    #[new]
    #[pyo3(signature = (*, c = 1.0, k_omega = None, delta = THESIS_DELTA, h0 = 1, rate_hz = 1000.0))]
    #[pyo3(text_signature = "(*, c=1.0, k_omega=2.0, delta=0.11, h0=1, rate_hz=1000.0)")]
    fn new(
        c: f64,
        k_omega: Option<Bound<'_, PyAny>>,
        delta: f64,
        h0: i64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let d = HybridTorqueConfig::<f64>::thesis();
        let config = HybridTorqueConfig {
            c,
            k_omega: matrix3_or("k_omega", k_omega.as_ref(), d.k_omega)?,
            sign_rule: SignRule::Hysteresis { delta },
        };
        let h0 = logic_var(h0)?;
        let mut inner = HybridTorqueLaw::new(config, period(rate_hz)?)
            .map_err(|e| config_error(e, TORQUE_FIELDS))?;
        inner.reset(HybridTorqueState::new(h0));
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
        self.inner.reset(HybridTorqueState::new(h));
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
        "mayhew"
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
        common(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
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

// ------------------------------------------------------------------ tracking laws

/// The reference of a tracking step: `q_d` (identity when None), `omega_d`, `omega_d_dot`
/// (zero when None).
fn reference_sample(
    q_d: Option<&Bound<'_, PyAny>>,
    omega_d: Option<&Bound<'_, PyAny>>,
    omega_d_dot: Option<&Bound<'_, PyAny>>,
) -> PyResult<ReferenceSample<f64>> {
    Ok(ReferenceSample::new(
        quaternion_or_identity("q_d", q_d)?,
        body_vector("omega_d", omega_d)?,
        body_vector("omega_d_dot", omega_d_dot)?,
    ))
}

const SU_FIELDS: &FieldNames = &[
    ("su.inertia", "inertia_kg_m2", true),
    ("su.c_i", "c_i", true),
    ("su.c_d", "c_d", true),
    ("su.c_p", "c_p", false),
    ("su.sign_rule.delta", "delta", false),
];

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
        c_p = 25.0,
        delta = THESIS_DELTA,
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
        c_p: f64,
        delta: f64,
        h0: i64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let d = HybridPidLikeConfig::<f64>::thesis();
        let config = HybridPidLikeConfig {
            inertia: matrix3_or("inertia_kg_m2", inertia_kg_m2.as_ref(), d.inertia)?,
            c_i: matrix3_or("c_i", c_i.as_ref(), d.c_i)?,
            c_d: matrix3_or("c_d", c_d.as_ref(), d.c_d)?,
            c_p,
            sign_rule: SignRule::Hysteresis { delta },
        };
        let h0 = logic_var(h0)?;
        let mut inner = HybridPidLikeLaw::new(config, period(rate_hz)?)
            .map_err(|e| config_error(e, SU_FIELDS))?;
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
        "hybrid_pid_like"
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
        common(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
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

const ANTX_FIELDS: &FieldNames = &[
    ("antx.inertia", "inertia_kg_m2", false),
    ("antx.c_i", "c_i", false),
    ("antx.c_d", "c_d", false),
    ("antx.c_p", "c_p", false),
    ("antx.sign_rule.delta", "delta", false),
];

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
        c_p = 0.008,
        delta = THESIS_DELTA,
        anti_windup = true,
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
        c_p: f64,
        delta: f64,
        anti_windup: bool,
        h0: i64,
        rate_hz: f64,
    ) -> PyResult<Self> {
        let d = AntxHybridPidConfig::<f64>::antx();
        let config = AntxHybridPidConfig {
            inertia: diagonal_or("inertia_kg_m2", inertia_kg_m2.as_ref(), d.inertia)?,
            c_i: diagonal_or("c_i", c_i.as_ref(), d.c_i)?,
            c_d: diagonal_or("c_d", c_d.as_ref(), d.c_d)?,
            c_p,
            sign_rule: SignRule::Hysteresis { delta },
            anti_windup,
        };
        let h0 = logic_var(h0)?;
        let mut inner = CoreAntxHybridPid::new(config, period(rate_hz)?)
            .map_err(|e| config_error(e, ANTX_FIELDS))?;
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
        "antx_hybrid_pid"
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
        common(&d, &o.q_e, o.h, (o.jumped, o.jumps), &o.fault)?;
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

// ------------------------------------------------------------------ reference filter

const FILTER_FIELDS: &FieldNames = &[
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
            k_r: matrix3_or("k_r", k_r.as_ref(), d.k_r)?,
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
            .map_err(|e| config_error(e, FILTER_FIELDS))?;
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

// ------------------------------------------------------------------ registration

/// Add the controller classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCascade>()?;
    m.add_class::<PyHybridTorque>()?;
    m.add_class::<PyHybridPidLike>()?;
    m.add_class::<PyAntxHybridPid>()?;
    m.add_class::<PyReferenceFilter>()?;
    Ok(())
}
