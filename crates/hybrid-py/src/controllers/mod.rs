//! The controllers of hybrid-core as Python classes: the cascades (baseline, hybrid,
//! continuous), Mayhew's hybrid torque law, Su's hybrid PID-like law, the ANT-X hybrid PID and
//! the S^3 reference filter.
//!
//! Thin wrappers: a law's constructor converts its keyword arguments (`crate::convert`) into
//! the registry's keys (`quad_sim::control::registry`, the scenario file's `[[controllers]]`
//! keys, same names, units and defaults), builds the `ControllerSpec` and lets the registry
//! validate it, so that a bad value raises `ValueError` in the words of the `hybrid` command
//! (`kp[0]: must be >= 0 (got -1; ...)`). Python's own arguments (`rate_hz`, the cascades'
//! `attitude_divider`) are converted here. Every class then owns one core controller built
//! from the validated config and a fixed sample period; `step` converts the inputs, calls
//! the core's `step` and returns the command as a `float64` numpy array; the whole output of
//! the last step is kept and turned into a dict only when `last` is read.
//!
//! Inputs are numpy arrays or any sequence of numbers; a wrong length or a non-number raises
//! `ValueError`/`TypeError` naming the argument. A NaN, infinite or zero quaternion, or a
//! non-finite rate, does not raise: the core holds its previous output and flags the fault,
//! which `last["fault"]` and `last["fault_flags"]` show. Quaternions reach the core as given
//! (`UnitQuaternion::new_unchecked`); the core renormalizes them itself with
//! `quat::safe_normalize` and flags the unusable ones.

use crate::convert::{self, value_error};
use hybrid_core::LogicVar;
use pyo3::prelude::*;
use quad_sim::control::registry::{CascadeKeys, ControllerConfig, ControllerSpec, LawContext};

mod antx;
mod cascade;
mod filter;
mod mayhew;
mod pid_like;

/// The context of a law without a plant: no plant inertia to default to, one rate step per
/// attitude step (only the cascades have a divider, and they give theirs).
const NO_PLANT: LawContext = LawContext {
    attitude_divider: 1,
    plant_inertia: None,
};

/// The registry's validation of `spec`: its initial logic variable and its core config,
/// every key checked, defaults the thesis'. A problem raises `ValueError("key: reason")`.
fn validate(spec: &ControllerSpec, context: &LawContext) -> PyResult<(LogicVar, ControllerConfig)> {
    let h0 = spec.logic_var().map_err(value_error)?;
    let config = spec.config(context).map_err(value_error)?;
    Ok((h0, config))
}

/// An `h0` given to `reset`, checked as the registry checks a law's `h0` (the same for
/// every law).
fn logic_var(h0: i64) -> PyResult<LogicVar> {
    let keys = CascadeKeys {
        h0: Some(convert::h0(h0)?),
        ..CascadeKeys::default()
    };
    ControllerSpec::Hybrid(keys)
        .logic_var()
        .map_err(value_error)
}

/// An optional `h0` override of `reset`, else `default`.
fn logic_var_or(h0: Option<i64>, default: LogicVar) -> PyResult<LogicVar> {
    h0.map_or(Ok(default), logic_var)
}

/// Add the controller classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<cascade::PyCascade>()?;
    m.add_class::<mayhew::PyHybridTorque>()?;
    m.add_class::<pid_like::PyHybridPidLike>()?;
    m.add_class::<antx::PyAntxHybridPid>()?;
    m.add_class::<filter::PyReferenceFilter>()?;
    Ok(())
}
