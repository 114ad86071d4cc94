//! `Shard`: a contiguous range of a campaign's runs, self-contained and picklable, and
//! `run_shard`, which runs one.

use super::result::CampaignResult;
use super::running::run_range;
use super::{Campaign, thread_count};
use crate::convert::{optional_whole, type_name, whole};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::Arc;

/// A contiguous range of a campaign's runs, self-contained: the campaign's `to_toml()` text
/// and the run ids `start .. stop`. Picklable by value (any process with the same
/// `hybrid_attitude` installed rebuilds the same campaign and computes the same rows, bit
/// for bit: the random draws depend on the seed only), so shards go through any executor
/// and `run_shard` is picklable by reference:
///
/// ```python
/// import hybrid_attitude as ha
/// shards = ha.Campaign("delta_sweep").shards(16)
///
/// # concurrent.futures, or Dask: executor = distributed.Client(...).get_executor()
/// with concurrent.futures.ProcessPoolExecutor() as executor:
///     result = ha.merge(executor.map(ha.run_shard, shards))
///
/// # Ray: a remote task per shard (ray.remote wants a Python function, not a builtin)
/// @ray.remote
/// def run_shard(shard):
///     return ha.run_shard(shard)
/// result = ha.merge(ray.get([run_shard.remote(s) for s in shards]))
/// # or Ray's multiprocessing.Pool: ray.util.multiprocessing.Pool().map(ha.run_shard, shards)
/// ```
///
/// Each `run_shard` uses every core of its machine by default; give `threads=1` when the
/// executor already runs one task per core.
#[pyclass(module = "hybrid_attitude", frozen, from_py_object)]
#[derive(Clone)]
pub struct Shard {
    pub(super) campaign: Campaign,
    /// First run id.
    #[pyo3(get)]
    pub(super) start: u64,
    /// One past the last run id.
    #[pyo3(get)]
    pub(super) stop: u64,
    /// Position among the shards of one `Campaign.shards(n)` call.
    #[pyo3(get)]
    pub(super) index: u64,
    /// How many shards that call made.
    #[pyo3(get)]
    pub(super) count: u64,
}

#[pymethods]
impl Shard {
    /// The runs `start .. stop` of the campaign `campaign_toml` (a `Campaign.to_toml()`).
    #[new]
    #[pyo3(signature = (campaign_toml, start, stop, index = None, count = None))]
    fn py_new(
        campaign_toml: &str,
        start: &Bound<'_, PyAny>,
        stop: &Bound<'_, PyAny>,
        index: Option<Bound<'_, PyAny>>,
        count: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let start = whole(start, "start", 0)?;
        let stop = whole(stop, "stop", 0)?;
        let index = optional_whole(index.as_ref(), "index", 0)?.unwrap_or(0);
        let count = optional_whole(count.as_ref(), "count", 1)?.unwrap_or(1);
        let campaign = Campaign::from_self_contained(campaign_toml, "<shard>")?;
        if start > stop || stop > campaign.inner.len() {
            return Err(PyValueError::new_err(format!(
                "start, stop: runs {start}..{stop} are not within the campaign's 0..{}",
                campaign.inner.len()
            )));
        }
        if index >= count {
            return Err(PyValueError::new_err(format!(
                "index: must be < count = {count} (got {index})"
            )));
        }
        Ok(Self {
            campaign,
            start,
            stop,
            index,
            count,
        })
    }

    /// The campaign's self-contained TOML.
    #[getter]
    fn campaign_toml(&self) -> &str {
        &self.campaign.toml
    }

    /// The campaign.
    #[getter]
    fn campaign(&self) -> Campaign {
        self.campaign.clone()
    }

    /// The campaign's name.
    #[getter]
    fn name(&self) -> &str {
        self.campaign.inner.name()
    }

    /// The run ids, `range(start, stop)`.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("builtins")?
            .getattr("range")?
            .call1((self.start, self.stop))
    }

    fn __len__(&self) -> usize {
        usize::try_from(self.stop - self.start).unwrap_or(usize::MAX)
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        (self.start, self.stop, self.index, self.count)
            == (other.start, other.stop, other.index, other.count)
            && self.campaign.toml == other.campaign.toml
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        (self.start, self.stop, self.index, self.count).hash(&mut h);
        self.campaign.toml.hash(&mut h);
        h.finish()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<Shard>();
        let args = (
            self.campaign.toml.to_string(),
            self.start,
            self.stop,
            self.index,
            self.count,
        )
            .into_pyobject(py)?;
        PyTuple::new(py, [cls.into_any(), args.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Shard({:?}, runs {}..{} of {}, {}/{})",
            self.campaign.inner.name(),
            self.start,
            self.stop,
            self.campaign.inner.len(),
            self.index + 1,
            self.count
        )
    }
}

/// Run one shard (on `threads` threads, default one per core; GIL released) and return its
/// rows as a `CampaignResult`; `merge` joins the shards' results. A module-level function,
/// picklable by reference: `executor.submit(hybrid_attitude.run_shard, shard)` on a
/// `concurrent.futures` or Dask (`Client.get_executor()`) executor, or
/// `ray.util.multiprocessing.Pool().map(hybrid_attitude.run_shard, shards)` on Ray (or a
/// `@ray.remote` function calling it: see `Shard`).
#[pyfunction]
#[pyo3(signature = (shard, *, threads = None))]
pub fn run_shard(
    py: Python<'_>,
    shard: &Bound<'_, PyAny>,
    threads: Option<Bound<'_, PyAny>>,
) -> PyResult<CampaignResult> {
    let shard: Shard = shard.extract().map_err(|_| {
        PyTypeError::new_err(format!("shard: expected a Shard, got {}", type_name(shard)))
    })?;
    let threads = thread_count(threads.as_ref())?;
    let rows = run_range(
        py,
        &shard.campaign.inner,
        shard.start..shard.stop,
        threads,
        false,
    )?;
    Ok(CampaignResult {
        campaign: shard.campaign,
        rows: Arc::new(rows),
    })
}
