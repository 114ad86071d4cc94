//! `CampaignResult`: the rows of a campaign, of a shard or of merged shards, their tables
//! and their pickled state; `merge` joins the shards' results.

use super::{Campaign, campaign_error};
use crate::convert::type_name;
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use quad_sim::experiment::campaign::{self as qc, ColumnValues, RunRow};
use std::sync::Arc;

/// Rows as TOML (the pickled state): unlike JSON, TOML keeps NaN and infinities.
#[derive(serde::Serialize, serde::Deserialize)]
struct RowsState {
    rows: Vec<RunRow>,
}

fn rows_to_state(rows: &[RunRow]) -> PyResult<String> {
    #[derive(serde::Serialize)]
    struct Borrowed<'a> {
        rows: &'a [RunRow],
    }
    toml::to_string(&Borrowed { rows })
        .map_err(|e| PyValueError::new_err(format!("cannot serialize the rows: {e}")))
}

fn rows_from_state(text: &str) -> PyResult<Vec<RunRow>> {
    let state: RowsState = toml::from_str(text)
        .map_err(|e| PyValueError::new_err(format!("not a CampaignResult state: {e}")))?;
    Ok(state.rows)
}

/// Whether two row sets are the same, NaN equal to NaN.
fn same_rows(a: &[RunRow], b: &[RunRow]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let (ca, cb) = (qc::columns(a), qc::columns(b));
    ca.len() == cb.len()
        && ca.iter().zip(&cb).all(|(x, y)| {
            x.name == y.name
                && match (&x.values, &y.values) {
                    (ColumnValues::F64(u), ColumnValues::F64(v)) => u
                        .iter()
                        .zip(v)
                        .all(|(p, q)| p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan())),
                    (u, v) => u == v,
                }
        })
}

/// A numpy array of a column: `U64` as int64 (uint64 only if a value does not fit), `F64`
/// float64, `Bool` bool, `Str` numpy unicode.
pub(super) fn column_array<'py>(
    py: Python<'py>,
    values: ColumnValues,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(match values {
        ColumnValues::U64(v) => match v
            .iter()
            .map(|&x| i64::try_from(x))
            .collect::<Result<Vec<i64>, _>>()
        {
            Ok(signed) => PyArray1::from_vec(py, signed).into_any(),
            Err(_) => PyArray1::from_vec(py, v).into_any(),
        },
        ColumnValues::F64(v) => PyArray1::from_vec(py, v).into_any(),
        ColumnValues::Bool(v) => PyArray1::from_vec(py, v).into_any(),
        ColumnValues::Str(v) => {
            let kwargs = PyDict::new(py);
            kwargs.set_item("dtype", "str")?;
            py.import("numpy")?
                .getattr("array")?
                .call((PyList::new(py, v)?,), Some(&kwargs))?
        }
    })
}

/// A table: a pandas DataFrame of `columns` (in order) if pandas imports and `dict` is
/// false, else the dict of numpy arrays.
pub(super) fn table<'py>(
    py: Python<'py>,
    columns: Vec<(String, Bound<'py, PyAny>)>,
    dict: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let d = PyDict::new(py);
    for (name, values) in columns {
        d.set_item(name, values)?;
    }
    if !dict {
        match py.import("pandas") {
            Ok(pd) => return pd.getattr("DataFrame")?.call1((d,)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyImportError>(py) => {}
            Err(e) => return Err(e),
        }
    }
    Ok(d.into_any())
}

/// The results of a campaign, of a shard or of merged shards: one row per run (the
/// metrics, no signals) and the statistics per group.
///
/// Tables (`runs`, `summary`) are pandas DataFrames when pandas is importable, else dicts
/// of numpy arrays (`runs_dict()`, `summary_dict()` always give dicts); a new table each
/// time. Counts and ids are int64 (a column with a value above 2^63 - 1, possible only
/// for seeds that close to 2^63, would be uint64), values float64 (NaN where undefined,
/// `inf` for settling times of runs that never settle in the summary), flags bool, text
/// str (pandas' `str` dtype; numpy unicode arrays in the dicts).
/// Picklable: the campaign's TOML and the rows.
#[pyclass(module = "hybrid_attitude", frozen)]
pub struct CampaignResult {
    pub(super) campaign: Campaign,
    pub(super) rows: Arc<Vec<RunRow>>,
}

impl CampaignResult {
    fn runs_table<'py>(&self, py: Python<'py>, dict: bool) -> PyResult<Bound<'py, PyAny>> {
        let cols = qc::columns(&self.rows)
            .into_iter()
            .map(|c| Ok((c.name, column_array(py, c.values)?)))
            .collect::<PyResult<Vec<_>>>()?;
        table(py, cols, dict)
    }

    fn summary_table<'py>(&self, py: Python<'py>, dict: bool) -> PyResult<Bound<'py, PyAny>> {
        let s = self.campaign.inner.summarize(&self.rows);
        let mut cols = qc::summary_columns(&s)
            .into_iter()
            .map(|c| Ok((c.name, column_array(py, c.values)?)))
            .collect::<PyResult<Vec<_>>>()?;
        let np = py.import("numpy")?;
        let failed = np.call_method1("empty", (s.len(), "object"))?;
        for (i, g) in s.iter().enumerate() {
            failed.set_item(i, PyList::new(py, &g.failed)?)?;
        }
        cols.push(("failed".to_string(), failed));
        table(py, cols, dict)
    }

    fn complete(&self) -> bool {
        self.rows.len() as u64 == self.campaign.inner.len()
            && self.rows.iter().enumerate().all(|(i, r)| r.run == i as u64)
    }
}

#[pymethods]
impl CampaignResult {
    /// The campaign.
    #[getter]
    fn campaign(&self) -> Campaign {
        self.campaign.clone()
    }

    /// One row per run, in run id order (see the class docs for the dtypes): `run`,
    /// `group`, `seed`, `controller`, `kind`, the setting (`noise_kind`, `noise_level`,
    /// `delta`, `yaw_error_deg` [deg], `rate_norm_rad_s` [rad/s]), the initial error
    /// `initial_q_e_w..z` and `initial_error_deg` [deg] (in [0, 360]; above 180:
    /// `eta_e(0) < 0`), `initial_rate_x..z_rad_s` [rad/s], `status`, `success`, then every
    /// scalar metric under its `hybrid run --json` name (per-axis ones split into `_roll`,
    /// `_pitch`, `_yaw`). The columns of `quad_sim::experiment::campaign::columns`.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.runs_table(py, false)
    }

    /// `runs` as a dict of numpy arrays, pandas or not.
    fn runs_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.runs_table(py, true)
    }

    /// One row per group, of the runs present: `group`, `controller`, `kind`, the setting
    /// (as in `runs`), `describe`, `runs`, `successes`, `success_rate`, settling time into
    /// the criterion's band `settle_median_s`, `settle_p95_s`, `settle_max_s` [s] (`inf`
    /// for runs that never settle; quantiles linear between order statistics, numpy's
    /// default), `final_err_max_deg` [deg] with its `worst_run`, `worst_seed`, `jumps_mean`,
    /// `jumps_median`, `jumps_max`, `jumped_share`, `sign_changes_median`,
    /// `total_variation_median`, `effort_median` [(command unit)^2 s],
    /// `unwinding_median_deg`, `unwinding_p95_deg`, `unwinding_max_deg`,
    /// `error_rise_median_deg`, `error_rise_p95_deg` [deg], `long_way_share`,
    /// `failed_runs` (how many failed the criterion: `runs - successes`), `failed_seeds`
    /// (the first 20, space-separated; these two as in the CLI's `summary.csv`) and
    /// `failed` (object column: per group the list of `(run, seed)` that failed, in id
    /// order).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.summary_table(py, false)
    }

    /// `summary` as a dict of numpy arrays, pandas or not.
    fn summary_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.summary_table(py, true)
    }

    /// The runs that failed the success criterion: `(run, seed)`, in run id order.
    /// `campaign.scenario(run)` replays one.
    #[getter]
    fn failed(&self) -> Vec<(u64, u64)> {
        self.rows
            .iter()
            .filter(|r| !r.success)
            .map(|r| (r.run, r.seed))
            .collect()
    }

    /// Whether the rows are every run of the campaign (a full run or a complete merge).
    #[getter]
    fn is_complete(&self) -> bool {
        self.complete()
    }

    /// The run ids present, in order (a numpy int64 array).
    #[getter]
    fn run_ids<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let ids: Vec<i64> = self
            .rows
            .iter()
            .map(|r| i64::try_from(r.run).unwrap_or(i64::MAX))
            .collect();
        PyArray1::from_vec(py, ids).into_any()
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.campaign.toml == other.campaign.toml && same_rows(&self.rows, &other.rows)
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let restore = py
            .import("hybrid_attitude._core")?
            .getattr("_restore_result")?;
        let state = rows_to_state(&self.rows)?;
        let args = PyTuple::new(
            py,
            [
                self.campaign.toml.to_string(),
                self.campaign.source.clone(),
                state,
            ],
        )?;
        PyTuple::new(py, [restore, args.into_any()])
    }

    fn __repr__(&self) -> String {
        let ok = self.rows.iter().filter(|r| r.success).count();
        format!(
            "CampaignResult({:?}, {} of {} runs, {} groups, {} succeeded)",
            self.campaign.inner.name(),
            self.rows.len(),
            self.campaign.inner.len(),
            self.campaign.inner.groups.len(),
            ok
        )
    }
}

/// Unpickle a `CampaignResult`.
#[pyfunction]
pub fn _restore_result(campaign_toml: &str, source: &str, rows: &str) -> PyResult<CampaignResult> {
    let mut campaign = Campaign::from_self_contained(campaign_toml, "<pickle>")?;
    campaign.source = source.to_string();
    Ok(CampaignResult {
        campaign,
        rows: Arc::new(rows_from_state(rows)?),
    })
}

/// Join the results of shards of one campaign into the whole campaign's result: every run
/// exactly once (`ValueError` naming a missing or duplicated run, or a result of another
/// campaign).
#[pyfunction]
pub fn merge(results: &Bound<'_, PyAny>) -> PyResult<CampaignResult> {
    let mut parts: Vec<Py<CampaignResult>> = Vec::new();
    let iter = results.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "results: expected an iterable of CampaignResult, got {}",
            type_name(results)
        ))
    })?;
    for (i, item) in iter.enumerate() {
        let item = item?;
        let r = item.cast::<CampaignResult>().map_err(|_| {
            PyTypeError::new_err(format!(
                "results[{i}]: expected a CampaignResult, got {}",
                type_name(&item)
            ))
        })?;
        parts.push(r.clone().unbind());
    }
    let py = results.py();
    let Some(first) = parts.first() else {
        return Err(PyValueError::new_err("results: must not be empty"));
    };
    let campaign = first.get().campaign.clone();
    for (i, p) in parts.iter().enumerate().skip(1) {
        let c = &p.get().campaign;
        if c.toml != campaign.toml {
            return Err(PyValueError::new_err(
                if c.inner.name() == campaign.inner.name() {
                    format!(
                        "results[{i}]: from another version of campaign {:?} (its TOML \
                         differs from results[0]'s): shards must come from one campaign",
                        campaign.inner.name()
                    )
                } else {
                    format!(
                        "results[{i}]: from campaign {:?}, not {:?}: shards must come from \
                         one campaign",
                        c.inner.name(),
                        campaign.inner.name()
                    )
                },
            ));
        }
    }
    let rows: Vec<Vec<RunRow>> = parts.iter().map(|p| p.get().rows.to_vec()).collect();
    let merged = py
        .detach(|| qc::merge(&campaign.inner, rows))
        .map_err(campaign_error)?;
    Ok(CampaignResult {
        campaign,
        rows: Arc::new(merged),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use quad_sim::experiment::bundled;
    use std::ops::ControlFlow;

    fn small() -> qc::Campaign {
        let text = bundled::find_campaign("delta_sweep").unwrap();
        let c = qc::Campaign::from_toml_named(text, "delta_sweep", None).unwrap();
        let mut model = c.file.clone();
        model.seeds = 2;
        qc::Campaign::from_model(model, "small", None).unwrap()
    }

    #[test]
    fn rows_survive_the_pickled_state_with_nan_and_inf() {
        let c = small();
        let mut rows = c.run(0..3, 1, &|_| ControlFlow::Continue(())).unwrap();
        rows[0].metrics.effort = f64::INFINITY;
        rows[1].metrics.min_h_eta = f64::NAN;
        rows[2].metrics.unwinding_deg = f64::NEG_INFINITY;
        let back = rows_from_state(&rows_to_state(&rows).unwrap()).unwrap();
        assert!(same_rows(&rows, &back));
        assert!(back[1].metrics.min_h_eta.is_nan());
        assert_eq!(back[0].metrics.effort, f64::INFINITY);
    }
}
