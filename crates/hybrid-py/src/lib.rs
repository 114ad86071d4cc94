//! Python bindings of hybrid-attitude, imported as `hybrid_attitude._core` and re-exported by
//! the `hybrid_attitude` package: the same engine as the `hybrid` command, not a
//! re-implementation. All arrays are `float64`; quaternions are `(N, 4)` in `[w, x, y, z]`
//! order, body -> NED (Hamilton); SI units.

use pyo3::prelude::*;

mod campaign;
mod controllers;
mod convert;
mod env;
mod external;
mod loops;
mod sim;
mod ulog;

pyo3::create_exception!(
    hybrid_attitude,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario that cannot be used: the message names the file (or `<string>`, `<dict>`), \
     the line and column or the field path, and the reason, as the `hybrid` command does."
);

/// The compiled core of the `hybrid_attitude` package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    hybrid_ulog::quiet_parser_panics();
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("SIGNALS", sim::SIGNALS.to_vec())?;
    m.add_class::<sim::Scenario>()?;
    m.add_class::<sim::RunResult>()?;
    m.add_class::<sim::Runs>()?;
    m.add_function(wrap_pyfunction!(sim::run, m)?)?;
    m.add_function(wrap_pyfunction!(sim::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(sim::bundled_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(loops::loops, m)?)?;
    m.add_function(wrap_pyfunction!(ulog::ulog_params, m)?)?;
    m.add_function(wrap_pyfunction!(ulog::replay, m)?)?;
    m.add_class::<ulog::ReplayResult>()?;
    campaign::register(m)?;
    controllers::register(m)?;
    env::register(m)?;
    Ok(())
}
