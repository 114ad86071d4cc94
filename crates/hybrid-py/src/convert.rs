//! Conversions between Python objects and the Rust values of the classes, apart from the
//! classes themselves: Python -> Rust for arguments (numbers, vectors, quaternions, the
//! scenario file's matrix forms, the Python-only `h0`, `rate_hz`, `attitude_divider` and
//! counts), Rust -> Python for outputs (float64 arrays, lists, dicts of flags).
//!
//! A wrong length or a value out of an integer's range raises `ValueError`, a non-number
//! `TypeError`, each naming the argument (and the component, `q_wb[1]`). What a value must
//! be for a law (signs, ranges, positive-definiteness) is not checked here but by the
//! registry (`quad_sim::control::registry`), in the words of the `hybrid` command.

use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::safe_normalize;
use hybrid_core::reference::ReferenceSample;
use hybrid_core::{ConfigError, InputFault, LogicVar, SamplePeriod, Saturation, SignRule};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyString};
use quad_sim::fields::{CoreFields, core_error};
use quad_sim::fields::{MatrixSpec, Problem};

// ------------------------------------------------------------------ errors

/// A problem at a field (`kp[0]: must be >= 0 (...)`) as a `ValueError` with its words.
pub fn value_error(p: Problem) -> PyErr {
    PyValueError::new_err(p.to_string())
}

/// The core fields that are Python's own arguments (`rate_hz`).
const PYTHON_FIELDS: &CoreFields = &[
    ("sample_rate_hz", "rate_hz", false),
    ("sample_period", "rate_hz", false),
];

/// A core `ConfigError` from a constructor (`rate_hz`, or `fields` of a config the registry
/// has no law for, such as the reference filter) as a `ValueError` naming the argument.
pub fn core_value_error(e: ConfigError, fields: &CoreFields) -> PyErr {
    let fields = if PYTHON_FIELDS.iter().any(|(core, _, _)| *core == e.field) {
        PYTHON_FIELDS
    } else {
        fields
    };
    value_error(core_error(e, fields))
}

// ------------------------------------------------------------------ Python -> Rust

/// The Python type name of `obj`, for error messages.
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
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
pub fn vector3(name: &str, what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    numbers::<3>(name, what, obj).map(Vector3::from)
}

/// A body-frame vector [x, y, z] (rates, accelerations); `None` means zero.
pub fn body_vector(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vector3<f64>> {
    match obj {
        Some(o) if !o.is_none() => vector3(name, " [x, y, z]", o),
        _ => Ok(Vector3::zeros()),
    }
}

/// Optional per-axis gains (roll, pitch, yaw), a registry key such as `kp`; `None` when
/// absent, for the registry's default.
pub fn gains(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 3]>> {
    obj.filter(|o| !o.is_none())
        .map(|o| numbers::<3>(name, " [roll, pitch, yaw]", o))
        .transpose()
}

/// A quaternion `[w, x, y, z]`, passed to the core as given: the core renormalizes it and
/// flags a NaN, infinite or zero one (it is not normalized here).
pub fn quaternion(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<UnitQuaternion<f64>> {
    let [w, x, y, z] = numbers::<4>(name, " [w, x, y, z]", obj)?;
    Ok(UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)))
}

/// An optional quaternion; the identity when absent (`None`).
pub fn quaternion_or_identity(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<UnitQuaternion<f64>> {
    match obj {
        Some(o) if !o.is_none() => quaternion(name, o),
        _ => Ok(UnitQuaternion::identity()),
    }
}

/// The reference of a tracking step: `q_d` (identity when None), `omega_d`, `omega_d_dot`
/// (zero when None).
pub fn reference_sample(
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

/// A quaternion used as a configuration value: finite and non-zero (`ValueError`
/// otherwise), normalized with `quat::safe_normalize`.
pub fn config_quaternion(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<UnitQuaternion<f64>> {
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

/// A 3x3 matrix in the scenario file's forms: a number `s` (`s I`), three numbers (a
/// diagonal) or three rows of three numbers (a nested sequence or a 2-D array).
pub fn matrix(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<MatrixSpec> {
    let forms = "a number (times I), 3 numbers (a diagonal) or 3 rows of 3 numbers";
    if !is_sequence(obj) {
        if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
            return Err(PyTypeError::new_err(format!(
                "{name}: expected {forms}, got {}",
                type_name(obj)
            )));
        }
        return number(name, obj).map(MatrixSpec::Scalar);
    }
    let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.take(4).collect::<PyResult<_>>()?;
    if items.len() != 3 {
        let got = if items.len() > 3 {
            "more than 3 items".to_string()
        } else {
            format!("{} items", items.len())
        };
        return Err(PyValueError::new_err(format!(
            "{name}: expected {forms}, got {got}"
        )));
    }
    if !is_sequence(&items[0]) {
        let d = numbers::<3>(name, " (a diagonal)", obj)?;
        return Ok(MatrixSpec::Diagonal(d));
    }
    let mut rows = [[0.0; 3]; 3];
    for (i, row) in items.iter().enumerate() {
        rows[i] = numbers::<3>(&format!("{name}[{i}]"), " (a matrix row)", row)?;
    }
    Ok(MatrixSpec::Rows(rows))
}

/// An optional matrix key of a law; `None` when absent, for the registry's default.
pub fn optional_matrix(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<MatrixSpec>> {
    obj.filter(|o| !o.is_none())
        .map(|o| matrix(name, o))
        .transpose()
}

/// `h0` as the registry's key (`i8`); the registry checks it is +1 or -1, an integer out of
/// the key's range is refused here in the same words.
pub fn h0(h0: i64) -> PyResult<i8> {
    i8::try_from(h0).map_err(|_| PyValueError::new_err(format!("h0: must be 1 or -1 (got {h0})")))
}

/// `attitude_divider` as the registry's `u32` (the registry refuses 0).
pub fn divider(attitude_divider: i64) -> PyResult<u32> {
    u32::try_from(attitude_divider).map_err(|_| {
        PyValueError::new_err(format!(
            "attitude_divider: must be an integer in [1, {}] (got {attitude_divider})",
            u32::MAX
        ))
    })
}

/// The sample period of a `rate_hz` loop.
pub fn period(rate_hz: f64) -> PyResult<SamplePeriod<f64>> {
    SamplePeriod::from_hz(rate_hz).map_err(|e| core_value_error(e, &[]))
}

/// A whole number `>= min` named `name`: `TypeError` if not an int, `ValueError` if out of
/// range.
pub fn whole(obj: &Bound<'_, PyAny>, name: &str, min: u64) -> PyResult<u64> {
    let not_int =
        || PyTypeError::new_err(format!("{name}: expected an int, got {}", type_name(obj)));
    if obj.is_instance_of::<PyBool>() {
        return Err(not_int());
    }
    let v: i128 = obj.extract().map_err(|_| not_int())?;
    if v < i128::from(min) {
        return Err(PyValueError::new_err(format!(
            "{name}: must be >= {min} (got {v})"
        )));
    }
    u64::try_from(v).map_err(|_| PyValueError::new_err(format!("{name}: too large (got {v})")))
}

/// An optional whole number (`None` when absent or `None`).
pub fn optional_whole(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
    min: u64,
) -> PyResult<Option<u64>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => whole(o, name, min).map(Some),
    }
}

// ------------------------------------------------------------------ Rust -> Python

/// A vector as a `(3,)` float64 array.
pub fn array3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &[v.x, v.y, v.z])
}

/// A quaternion as a `(4,)` float64 array `[w, x, y, z]`.
pub fn array4<'py>(py: Python<'py>, q: &UnitQuaternion<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &[q.w, q.i, q.j, q.k])
}

/// A vector as a list of 3 floats (for `config`).
pub fn list3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// A matrix as 3 rows of 3 floats (for `config`).
pub fn rows3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// The sign rule's `delta`, if it has one.
pub fn delta_of(rule: &SignRule<f64>) -> Option<f64> {
    match rule {
        SignRule::Hysteresis { delta } => Some(*delta),
        SignRule::Px4Canonical => None,
    }
}

/// The input-fault flags as a dict.
pub fn fault_flags<'py>(py: Python<'py>, f: &InputFault) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("attitude", f.attitude)?;
    d.set_item("setpoint", f.setpoint)?;
    d.set_item("rates", f.rates)?;
    d.set_item("held", f.held)?;
    Ok(d)
}

/// The saturation flags as a dict of two lists of 3 bools (roll, pitch, yaw).
pub fn saturation<'py>(py: Python<'py>, s: &Saturation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("positive", s.positive)?;
    d.set_item("negative", s.negative)?;
    Ok(d)
}

/// The entries every `last` dict has: `q_e`, `h`, `jumped`, `jumps`, `fault`, `fault_flags`.
pub fn common_last<'py>(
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

/// An error that cannot happen unless this crate and the registry disagree: a
/// `RuntimeError` saying so, never a panic.
pub fn internal(what: &str) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(format!("internal error, please report: {what}"))
}
