//! Python controllers in the engine: an object with `level`, `step(obs) -> commands` and
//! optionally `reset(info)`, called once per rate-loop tick for every vehicle of a batch
//! (arrays of shape `(N, ...)`), never once per vehicle.
//!
//! `obs` is a dict of numpy views into one `(N, 37)` float64 buffer that the engine
//! refills each tick (keep a copy if you keep it past `step`): `t` `(N,)`, `q` `(N, 4)`,
//! `gyro`, `alpha`, `q_d`, `omega_d`, `q_d_raw`, `position`, `velocity`, `position_sp`,
//! `velocity_sp` `(N, 3)` (quaternions `(N, 4)`), `yaw_sp`, `thrust_sp`,
//! `attitude_sample` `(N,)`, `active` `(N,)` bool, and `raw` the whole buffer.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quad_sim::control::registry::ExternalLevel;
use quad_sim::sim::engine::Observation;
use quad_sim::sim::external::{Binder, ExternalController, ExternalError, LaneInfo, Observations};
use std::sync::{Arc, Mutex};

/// One Python controller bound to a label.
pub(crate) struct Bound1 {
    pub label: String,
    pub level: ExternalLevel,
    pub object: Py<PyAny>,
}

/// The Python controllers of a call, by label, and the first exception one raised (kept to
/// be re-raised, traceback and all, once the engine has stopped).
pub(crate) struct PyBinder {
    pub controllers: Vec<Bound1>,
    raised: Arc<Mutex<Option<PyErr>>>,
}

impl PyBinder {
    /// The exception a controller raised, if one did (taken: raised once).
    pub fn take_raised(&self) -> Option<PyErr> {
        self.raised.lock().ok().and_then(|mut e| e.take())
    }

    /// Whether nothing is bound.
    pub fn is_empty(&self) -> bool {
        self.controllers.is_empty()
    }

    /// `err` as the Python exception to raise: the controller's own exception when it
    /// raised one, else `to_py(err)`.
    pub fn error<E>(&self, err: E, to_py: impl FnOnce(E) -> PyErr) -> PyErr {
        self.take_raised().unwrap_or_else(|| to_py(err))
    }
}

impl Binder for PyBinder {
    fn bind(&self, label: &str) -> Option<Box<dyn ExternalController + '_>> {
        let c = self.controllers.iter().find(|c| c.label == label)?;
        let object = Python::attach(|py| c.object.clone_ref(py));
        Some(Box::new(PyController {
            label: c.label.clone(),
            object,
            buffers: None,
            commands: Vec::new(),
            width: c.level.width(),
            raised: Arc::clone(&self.raised),
        }))
    }
}

/// The arrays handed to the Python controller, made once per batch.
struct Buffers {
    raw: Py<PyArray2<f64>>,
    active: Py<PyArray1<bool>>,
    views: Py<PyDict>,
    n: usize,
}

/// A Python object stepping a batch of lanes.
struct PyController {
    label: String,
    object: Py<PyAny>,
    buffers: Option<Buffers>,
    commands: Vec<f64>,
    width: usize,
    raised: Arc<Mutex<Option<PyErr>>>,
}

impl PyController {
    /// Keep `e` to re-raise; the engine gets its one-line summary.
    fn raised(&self, py: Python<'_>, e: PyErr, what: &str) -> ExternalError {
        let message = format!(
            "{what} raised {}",
            e.value(py)
                .repr()
                .map_or_else(|_| "an exception".into(), |r| r.to_string())
        );
        if let Ok(mut slot) = self.raised.lock() {
            slot.get_or_insert(e);
        }
        ExternalError::Failed {
            label: self.label.clone(),
            message,
        }
    }

    fn failed(&self, message: String) -> ExternalError {
        ExternalError::Failed {
            label: self.label.clone(),
            message,
        }
    }
}

/// The observation views: one per field of [`Observation::FIELDS`] (1-wide fields as
/// `(N,)`), `active` and `raw`.
fn views<'py>(
    py: Python<'py>,
    raw: &Bound<'py, PyArray2<f64>>,
    active: &Bound<'py, PyArray1<bool>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let slice = py.import("builtins")?.getattr("slice")?;
    let mut at = 0usize;
    for (name, width) in Observation::FIELDS {
        let cols = if width == 1 {
            at.into_pyobject(py)?.into_any()
        } else {
            slice.call1((at, at + width))?
        };
        let all = slice.call1((py.None(),))?;
        let key = pyo3::types::PyTuple::new(py, [all, cols])?;
        d.set_item(name, raw.get_item(key)?)?;
        at += width;
    }
    d.set_item("active", active)?;
    d.set_item("raw", raw)?;
    Ok(d)
}

impl ExternalController for PyController {
    fn reset(&mut self, lanes: &LaneInfo<'_>) -> Result<(), ExternalError> {
        Python::attach(|py| {
            let n = lanes.len();
            let raw = PyArray2::<f64>::zeros(py, [n, Observation::WIDTH], false);
            let active = PyArray1::<bool>::from_vec(py, vec![false; n]);
            let views = views(py, &raw, &active)
                .map_err(|e| self.raised(py, e, "building the observation"))?;
            self.buffers = Some(Buffers {
                raw: raw.unbind(),
                active: active.unbind(),
                views: views.unbind(),
                n,
            });
            self.commands = vec![0.0; n * self.width];
            let object = self.object.bind(py);
            if object.hasattr("reset").unwrap_or(false) {
                let info = PyDict::new(py);
                let set = |k: &str, v: Bound<'_, PyAny>| info.set_item(k, v);
                set(
                    "n",
                    n.into_pyobject(py)
                        .map_err(|e| self.raised(py, e.into(), "reset"))?
                        .into_any(),
                )
                .and_then(|()| set("seeds", PyArray1::from_slice(py, lanes.seeds).into_any()))
                .and_then(|()| {
                    set(
                        "rate_dt",
                        PyArray1::from_slice(py, lanes.rate_dt).into_any(),
                    )
                })
                .and_then(|()| info.set_item("level", lanes.level.name()))
                .and_then(|()| info.set_item("label", lanes.label))
                .and_then(|()| {
                    info.set_item(
                        "fields",
                        PyList::new(py, Observation::FIELDS.iter().map(|f| f.0))?,
                    )
                })
                .map_err(|e| self.raised(py, e, "building reset's info"))?;
                object
                    .call_method1("reset", (info,))
                    .map_err(|e| self.raised(py, e, "reset(info)"))?;
            }
            Ok(())
        })
    }

    fn step(&mut self, observations: &Observations<'_>) -> Result<&[f64], ExternalError> {
        Python::attach(|py| {
            let Some(b) = &self.buffers else {
                return Err(self.failed("step before reset".into()));
            };
            let raw = b.raw.bind(py);
            let active = b.active.bind(py);
            {
                let mut raw = raw
                    .try_readwrite()
                    .map_err(|e| self.failed(e.to_string()))?;
                raw.as_slice_mut()
                    .map_err(|e| self.failed(e.to_string()))?
                    .copy_from_slice(observations.values);
                let mut active = active
                    .try_readwrite()
                    .map_err(|e| self.failed(e.to_string()))?;
                active
                    .as_slice_mut()
                    .map_err(|e| self.failed(e.to_string()))?
                    .copy_from_slice(observations.active);
            }
            let n = b.n;
            let out = self
                .object
                .bind(py)
                .call_method1(
                    "step",
                    (b.views
                        .bind(py)
                        .copy()
                        .map_err(|e| self.raised(py, e, "step(obs)"))?,),
                )
                .map_err(|e| self.raised(py, e, "step(obs)"))?;
            let width = self.width;
            let tick = observations.tick;
            let bad = |what: String| {
                self.failed(format!(
                    "tick {tick}: step(obs) returned {what}; expected a float64 array of shape ({n}, {width})"
                ))
            };
            let array: PyReadonlyArray2<'_, f64> = out.extract().map_err(|_| {
                let dtype = out
                    .getattr("dtype")
                    .map_or_else(|_| String::new(), |d| format!(" of dtype {d}"));
                let shape = out
                    .getattr("shape")
                    .map_or_else(|_| String::new(), |s| format!(" and shape {s}"));
                bad(format!(
                    "a {}{dtype}{shape}",
                    out.get_type()
                        .name()
                        .map_or_else(|_| "value".into(), |s| s.to_string())
                ))
            })?;
            if array.shape() != [n, width] {
                return Err(bad(format!("an array of shape {:?}", array.shape())));
            }
            // Row-major as the lanes read it: a C-ordered array as it is, any other (a
            // transposed, Fortran-ordered or strided one) in its logical order.
            match array.as_slice() {
                Ok(s) if array.is_c_contiguous() => self.commands.copy_from_slice(s),
                _ => {
                    for (dst, src) in self.commands.iter_mut().zip(array.as_array().iter()) {
                        *dst = *src;
                    }
                }
            }
            Ok(())
        })?;
        Ok(&self.commands)
    }
}

/// The Python controllers given as `external=`: a dict `{label: controller}`, a list of
/// controllers, or one controller. A controller's level is its `level` attribute
/// (`"moments"`, `"rates"`, `"attitude"` or `"motors"`); its label the dict key, else its
/// `label` attribute, else its class name.
pub(crate) fn binder(external: Option<&Bound<'_, PyAny>>) -> PyResult<PyBinder> {
    let mut controllers = Vec::new();
    let raised = Arc::new(Mutex::new(None));
    let Some(external) = external.filter(|e| !e.is_none()) else {
        return Ok(PyBinder {
            controllers,
            raised,
        });
    };
    let mut add = |label: Option<String>, object: &Bound<'_, PyAny>, at: String| -> PyResult<()> {
        let label = match label {
            Some(l) => l,
            None => match object.getattr("label") {
                Ok(l) if !l.is_none() => l
                    .extract::<String>()
                    .map_err(|_| PyTypeError::new_err(format!("{at}.label: must be a str")))?,
                _ => object.get_type().name()?.to_string(),
            },
        };
        let level: String = object
            .getattr("level")
            .map_err(|_| {
                PyValueError::new_err(format!(
                    "{at}: controller `{label}` has no `level` attribute (one of moments, rates, \
                     attitude, motors: what its step returns)"
                ))
            })?
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{at}.level: must be a str")))?;
        let level = ExternalLevel::ALL
            .into_iter()
            .find(|l| l.name() == level)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "{at}.level: `{level}` is not a level (moments, rates, attitude, motors)"
                ))
            })?;
        if !object.getattr("step").is_ok_and(|s| s.is_callable()) {
            return Err(PyTypeError::new_err(format!(
                "{at}: controller `{label}` has no step(obs) method"
            )));
        }
        if controllers.iter().any(|c: &Bound1| c.label == label) {
            return Err(PyValueError::new_err(format!(
                "{at}: two controllers labelled `{label}`"
            )));
        }
        controllers.push(Bound1 {
            label,
            level,
            object: object.clone().unbind(),
        });
        Ok(())
    };
    if let Ok(d) = external.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let label: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("external: dict keys must be labels (str)"))?;
            add(Some(label.clone()), &v, format!("external[{label:?}]"))?;
        }
    } else if let Ok(l) = external.cast::<PyList>() {
        for (i, v) in l.iter().enumerate() {
            add(None, &v, format!("external[{i}]"))?;
        }
    } else {
        add(None, external, "external".into())?;
    }
    Ok(PyBinder {
        controllers,
        raised,
    })
}

/// `scenario` with an external entry for every bound controller that has none.
pub(crate) fn scenario_with(
    scenario: &quad_sim::Scenario,
    binder: &PyBinder,
) -> PyResult<quad_sim::Scenario> {
    let mut s = scenario.clone();
    for c in &binder.controllers {
        s = s
            .with_external(&c.label, c.level)
            .map_err(crate::sim::scenario_error)?;
    }
    Ok(s)
}

/// `campaign` with an external entry and group for every bound controller.
pub(crate) fn campaign_with(
    campaign: &quad_sim::Campaign,
    binder: &PyBinder,
) -> PyResult<quad_sim::Campaign> {
    let mut c = campaign.clone();
    for b in &binder.controllers {
        c = c
            .with_external(&b.label, b.level)
            .map_err(crate::sim::scenario_error)?;
    }
    Ok(c)
}
