//! `MarginResult`: the margin searches of a campaign's `[[margins]]`.

use super::Campaign;
use super::result::{column_array, table};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quad_sim::experiment::campaign as qc;

/// The margin searches of a campaign's `[[margins]]` (`Campaign.margins()`): every
/// family's margin for every group and seed (the harshest level survived, by bisection),
/// and their summaries.
#[pyclass(module = "hybrid_attitude", frozen)]
pub struct MarginResult {
    pub(super) campaign: Campaign,
    pub(super) result: qc::MarginResult,
}

#[pymethods]
impl MarginResult {
    /// The campaign.
    #[getter]
    fn campaign(&self) -> Campaign {
        self.campaign.clone()
    }

    /// One row per family, group and seed: `family`, `parameter`, `group`, `controller`,
    /// `seed`, `margin` (in the family's unit), `bracket` (`within`; `below`: failed at
    /// `from` already; `above`: survived `to`, a lower bound), `runs` (of the search). A
    /// pandas DataFrame when pandas is installed, else a dict of numpy arrays.
    #[getter]
    fn seeds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.seeds_table(py, false)
    }

    /// `seeds` as a dict of numpy arrays, pandas or not.
    fn seeds_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.seeds_table(py, true)
    }

    /// One dict per family and group: `family`, `parameter`, `unit`, `group`,
    /// `controller`, `setting`, `from`, `to`, `seeds`, `median`, `p10`, `p90`, `min`, `max`, `below`,
    /// `above`, `runs` (the CLI's `margin_summary.csv`).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for s in &self.result.summaries {
            let d = PyDict::new(py);
            d.set_item("family", &s.family)?;
            d.set_item("parameter", &s.parameter)?;
            d.set_item("unit", &s.unit)?;
            d.set_item("group", s.group)?;
            d.set_item("controller", &s.controller)?;
            d.set_item("setting", &s.setting)?;
            d.set_item("from", s.from)?;
            d.set_item("to", s.to)?;
            d.set_item("seeds", s.seeds)?;
            d.set_item("median", s.median)?;
            d.set_item("p10", s.p10)?;
            d.set_item("p90", s.p90)?;
            d.set_item("min", s.min)?;
            d.set_item("max", s.max)?;
            d.set_item("below", s.below)?;
            d.set_item("above", s.above)?;
            d.set_item("runs", s.runs)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The table `hybrid margins` prints: a row per family, a column per group, each cell
    /// the median and `[p10, p90]` over the seeds.
    #[getter]
    fn table(&self) -> String {
        qc::margin_table(&self.campaign.inner, &self.result.summaries)
    }

    /// The margins of `family` (name) for the group of `controller` (label), in seed
    /// order, as a numpy array.
    fn margins<'py>(
        &self,
        py: Python<'py>,
        family: &str,
        controller: &str,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = &self.campaign.inner;
        let f = c
            .margins
            .iter()
            .position(|m| m.name == family)
            .ok_or_else(|| {
                let names: Vec<&str> = c.margins.iter().map(|m| m.name.as_str()).collect();
                PyValueError::new_err(format!(
                    "family: no `{family}` (the campaign has: {})",
                    names.join(", ")
                ))
            })?;
        let groups: Vec<usize> = (0..c.groups.len())
            .filter(|&g| c.groups[g].controller == controller)
            .collect();
        let &[g] = groups.as_slice() else {
            let labels: Vec<&str> = c.groups.iter().map(|g| g.controller.as_str()).collect();
            return Err(PyValueError::new_err(format!(
                "controller: `{controller}` is not one group of the campaign (its groups: {})",
                labels.join(", ")
            )));
        };
        Ok(PyArray1::from_vec(py, self.result.margins_of(f, g)).into_any())
    }

    fn __repr__(&self) -> String {
        format!(
            "MarginResult({:?}, {} families x {} groups x {} seeds)",
            self.campaign.inner.name(),
            self.campaign.inner.margins.len(),
            self.campaign.inner.groups.len(),
            self.campaign.inner.seeds()
        )
    }
}

impl MarginResult {
    fn seeds_table<'py>(&self, py: Python<'py>, dict: bool) -> PyResult<Bound<'py, PyAny>> {
        let cols = qc::margin_columns(&self.campaign.inner, &self.result)
            .into_iter()
            .map(|c| Ok((c.name, column_array(py, c.values)?)))
            .collect::<PyResult<Vec<_>>>()?;
        table(py, cols, dict)
    }
}
