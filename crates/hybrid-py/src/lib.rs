//! Python bindings of hybrid-attitude, imported as `hybrid_attitude._core` and re-exported by
//! the `hybrid_attitude` package. Today the module carries its version only; the bindings to
//! the simulator and the controllers arrive with the Python issue.

use pyo3::prelude::*;

/// The compiled core of the `hybrid_attitude` package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
