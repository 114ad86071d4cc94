//! Robustness campaigns from Python: `quad_sim::experiment::campaign` (one scenario run over seeds,
//! initial attitudes, initial rates, noise and `delta`), its shards, their merge and the
//! per-run and per-group tables.
//!
//! Distribution is by value: a `Shard` carries the campaign's self-contained TOML
//! (`Campaign::to_toml`: the scenario inline, overrides applied) and a range of run ids, so a
//! worker process rebuilds the same campaign and computes the same rows, bit for bit on the
//! same build and platform (the random draws depend on the seed only; the platform's `sin`,
//! `cos`, `exp` and `ln` may differ in the last bit elsewhere). Results pickle as the campaign TOML plus their rows
//! in TOML (not JSON: TOML keeps NaN and infinities, which diverged runs may have).
//!
//! **Code.** This file holds the `Campaign` class and the module's registration; `load`
//! builds a `Campaign` from what a user passes, `running` runs a campaign on a helper thread
//! (Ctrl-C, progress display), `margins` wraps the margin searches, `shard` the shards and
//! `run_shard`, and `result` the rows (`CampaignResult`, its pickled state, `merge` and the
//! tables).

mod load;
mod margins;
mod result;
mod running;
mod shard;

pub use margins::MarginResult;
pub use result::{_restore_result, CampaignResult, merge};
pub use shard::{Shard, run_shard};

use crate::ScenarioError;
use crate::convert::{optional_whole, whole};
use crate::sim::{Scenario, scenario_error};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use quad_sim::experiment::bundled;
use quad_sim::experiment::campaign::{self as qc, CampaignError};
use running::{in_background, run_range};
use std::path::PathBuf;
use std::sync::Arc;

// ------------------------------------------------------------------ arguments

/// The thread count: `threads` (>= 1) or one per core.
fn thread_count(threads: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
    Ok(match optional_whole(threads, "threads", 1)? {
        None => quad_sim::sim::batch::default_threads(),
        Some(n) => usize::try_from(n)
            .map_err(|_| PyValueError::new_err(format!("threads: too large (got {n})")))?,
    })
}

fn campaign_error(e: CampaignError) -> PyErr {
    match e {
        CampaignError::Scenario { .. } | CampaignError::Sim { .. } | CampaignError::TooLarge(_) => {
            ScenarioError::new_err(e.to_string())
        }
        CampaignError::Range { .. } | CampaignError::Merge(_) => {
            PyValueError::new_err(e.to_string())
        }
        CampaignError::Cancelled | CampaignError::Threads(_) => {
            PyRuntimeError::new_err(e.to_string())
        }
    }
}

// ------------------------------------------------------------------ Campaign

/// A validated robustness campaign: one scenario run over seeds, initial attitudes, initial
/// rates, noise levels and `delta` (the format of `scenarios/campaigns/`; see
/// `quad_sim::experiment::campaign`).
///
/// `Campaign(x, seeds=None)` takes a path, a bundled campaign name, TOML text, a dict of the
/// TOML structure or a `Campaign`; `Campaign.load`, `Campaign.bundled`,
/// `Campaign.from_toml` and `Campaign.from_dict` take one form each. `seeds` replaces the
/// file's seed count (seeds `first_seed .. first_seed + seeds - 1` per group).
#[pyclass(module = "hybrid_attitude", frozen, from_py_object)]
#[derive(Clone)]
pub struct Campaign {
    pub(crate) inner: Arc<qc::Campaign>,
    /// Where it came from: a path, `bundled:NAME`, `<string>`, `<dict>` or `<shard>`.
    #[pyo3(get)]
    source: String,
    /// `inner.to_toml()`: what shards carry and what identifies the campaign in `merge`.
    toml: Arc<str>,
}

/// The setting's fields into `d` (`None`: not applicable or not varied).
fn setting_dict(s: &qc::Setting, d: &Bound<'_, PyDict>) -> PyResult<()> {
    d.set_item("noise_kind", s.noise_kind.map(|k| k.name()))?;
    d.set_item("noise_level", s.noise_level)?;
    d.set_item("delta", s.delta)?;
    d.set_item("yaw_error_deg", s.yaw_error_deg)?;
    d.set_item("rate_norm_rad_s", s.rate_norm_rad_s)?;
    if !s.parameters.is_empty() {
        let p = PyDict::new(d.py());
        for (path, value) in &s.parameters {
            p.set_item(path, value)?;
        }
        d.set_item("parameters", p)?;
    }
    Ok(())
}

#[pymethods]
impl Campaign {
    /// A campaign from a path, a bundled campaign name, TOML text, a dict or a `Campaign`;
    /// `seeds` replaces the seed count per group.
    #[new]
    #[pyo3(signature = (campaign, *, seeds = None))]
    fn py_new(campaign: &Bound<'_, PyAny>, seeds: Option<Bound<'_, PyAny>>) -> PyResult<Self> {
        let seeds = optional_whole(seeds.as_ref(), "seeds", 1)?;
        Self::from_any(campaign, seeds)
    }

    /// Load and validate a campaign file; a named scenario is looked up beside it, then
    /// among the bundled ones.
    #[staticmethod]
    #[pyo3(signature = (path, *, seeds = None))]
    fn load(path: PathBuf, seeds: Option<Bound<'_, PyAny>>) -> PyResult<Self> {
        let seeds = optional_whole(seeds.as_ref(), "seeds", 1)?;
        Self::load_path(&path, path.display().to_string(), seeds)
    }

    /// A bundled campaign by name (`hybrid_attitude.bundled_campaigns()` lists them).
    #[staticmethod]
    #[pyo3(signature = (name, *, seeds = None))]
    fn bundled(name: &str, seeds: Option<Bound<'_, PyAny>>) -> PyResult<Self> {
        let seeds = optional_whole(seeds.as_ref(), "seeds", 1)?;
        let (inner, source) = bundled::campaign(name)
            .ok_or_else(|| {
                ScenarioError::new_err(format!(
                    "{name}: no bundled campaign of that name (have: {})",
                    bundled::CAMPAIGNS
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?
            .map_err(scenario_error)?;
        Self::wrap(inner, source).with_seed_count(seeds)
    }

    /// Parse and validate campaign TOML; a named scenario must be a bundled one (or give
    /// the scenario inline as a `[scenario]` table).
    #[staticmethod]
    #[pyo3(signature = (text, *, seeds = None))]
    fn from_toml(text: &str, seeds: Option<Bound<'_, PyAny>>) -> PyResult<Self> {
        let seeds = optional_whole(seeds.as_ref(), "seeds", 1)?;
        Self::from_text(text, "<string>".into(), None, "<string>".into(), seeds)
    }

    /// Validate a campaign given as nested dicts and lists (the TOML structure; `None`
    /// values mean "not given").
    #[staticmethod]
    #[pyo3(signature = (d, *, seeds = None))]
    fn from_dict(d: &Bound<'_, PyDict>, seeds: Option<Bound<'_, PyAny>>) -> PyResult<Self> {
        let seeds = optional_whole(seeds.as_ref(), "seeds", 1)?;
        Self::from_mapping(d, seeds)
    }

    /// The same campaign with `seeds` seeds per group.
    fn with_seeds(&self, seeds: &Bound<'_, PyAny>) -> PyResult<Self> {
        let seeds = whole(seeds, "seeds", 1)?;
        self.clone().with_seed_count(Some(seeds))
    }

    /// The campaign's `name`.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// Its one-line `description`.
    #[getter]
    fn description(&self) -> &str {
        &self.inner.file.description
    }

    /// Seeds per group.
    #[getter]
    fn seeds(&self) -> u64 {
        self.inner.seeds()
    }

    /// The first seed (group runs use seeds `first_seed .. first_seed + seeds - 1`).
    #[getter]
    fn first_seed(&self) -> u64 {
        self.inner.file.first_seed
    }

    /// Where the scenario came from: a path, `bundled:NAME` or `inline`.
    #[getter]
    fn scenario_source(&self) -> &str {
        &self.inner.scenario_source
    }

    /// The scenario after the campaign's overrides, with all its controllers.
    #[getter]
    fn base_scenario(&self) -> Scenario {
        Scenario {
            inner: self.inner.base.clone(),
            source: format!("campaign:{}", self.inner.name()),
        }
    }

    /// The groups in run order, one dict each: `group` (index), `controller` (label),
    /// `kind` (law), the setting (`noise_kind`, `noise_level` (sigma or alpha), `delta`,
    /// `yaw_error_deg` [deg], `rate_norm_rad_s` [rad/s]; the noise and `delta` in force,
    /// `None` where the kind has no level or the law no delta; yaw error and rate norm
    /// `None` unless swept), `describe` (the swept values as text) and `runs` (`range` of its run ids).
    #[getter]
    fn groups<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        let range = py.import("builtins")?.getattr("range")?;
        for (i, g) in self.inner.groups.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("group", i)?;
            d.set_item("controller", &g.controller)?;
            d.set_item("kind", g.kind.name())?;
            setting_dict(&g.setting, &d)?;
            d.set_item("describe", g.describe(&self.inner.swept))?;
            let runs = self.inner.group_runs(i);
            d.set_item("runs", range.call1((runs.start, runs.end))?)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The swept parameters (more than one value), among `noise_kind`, `noise_level`,
    /// `delta`, `yaw_error_deg`, `rate_norm_rad_s`, then the `[sweep]` scenario paths.
    #[getter]
    fn swept(&self) -> Vec<String> {
        let a = &self.inner.swept;
        [
            (a.noise_kind, "noise_kind"),
            (a.noise_level, "noise_level"),
            (a.delta, "delta"),
            (a.yaw_error, "yaw_error_deg"),
            (a.rate_norm, "rate_norm_rad_s"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name.to_string()))
        .chain(a.parameters.iter().cloned())
        .collect()
    }

    /// The success criterion: `within_deg` [deg] (5 or 10), `by_s` [s],
    /// `position_within_m` [m] (None: not checked) and `describe`. A run succeeds when it
    /// completes, its true attitude error stays within `within_deg` of the setpoint from
    /// `by_s` (at the latest) to the end and, for a quadrotor with `position_within_m`, its
    /// largest position error after the transient is within that.
    #[getter]
    fn criterion<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.inner.success;
        let d = PyDict::new(py);
        d.set_item("within_deg", c.within_deg)?;
        d.set_item("by_s", c.by_s)?;
        d.set_item("position_within_m", c.position_within_m)?;
        d.set_item("describe", c.describe())?;
        Ok(d)
    }

    /// Number of runs: groups times seeds. Run `id` is `group * seeds + k` for seed
    /// `first_seed + k`.
    fn __len__(&self) -> usize {
        usize::try_from(self.inner.len()).unwrap_or(usize::MAX)
    }

    /// `(group, seed)` of run `run`.
    fn run_key(&self, run: &Bound<'_, PyAny>) -> PyResult<(usize, u64)> {
        let id = self.check_run(run)?;
        self.inner
            .run_key(id)
            .ok_or_else(|| PyValueError::new_err(format!("run: no run {id}")))
    }

    /// The campaign as a self-contained TOML file: the scenario inline, the overrides
    /// applied (what shards carry; `Campaign.from_toml` of it is the same campaign).
    fn to_toml(&self) -> &str {
        &self.toml
    }

    /// Run `run` as a plain one-controller `Scenario` (seed, initial state and setting
    /// written in): `hybrid_attitude.run(c.scenario(i))` gives that row's metrics, bit for
    /// bit, with the signals to look at.
    fn scenario(&self, run: &Bound<'_, PyAny>) -> PyResult<Scenario> {
        let id = self.check_run(run)?;
        let inner = self.inner.scenario(id).map_err(scenario_error)?;
        Ok(Scenario {
            inner,
            source: format!("campaign:{}:run{id}", self.inner.name()),
        })
    }

    /// The runs split into `n` contiguous `Shard`s of nearly equal size (fewer when there
    /// are fewer runs). `run_shard` on each, then `merge`, equals `run()`.
    fn shards(&self, n: &Bound<'_, PyAny>) -> PyResult<Vec<Shard>> {
        let n = whole(n, "n", 1)?;
        let ranges = self.inner.shards(n);
        let count = ranges.len() as u64;
        Ok(ranges
            .into_iter()
            .enumerate()
            .map(|(i, r)| Shard {
                campaign: self.clone(),
                start: r.start,
                stop: r.end,
                index: i as u64,
                count,
            })
            .collect())
    }

    /// Run every run on `threads` threads (default: one per core) with the GIL released,
    /// keeping the metrics; the rows do not depend on `threads`. `progress`: show a
    /// progress bar (drawn by `hybrid_attitude._progress`: tqdm if installed, else a line
    /// on stderr). Ctrl-C stops the campaign
    /// within a run or so and raises `KeyboardInterrupt`. `external`: Python controllers
    /// (as `run`'s), each a group beside the campaign's controllers (same seeds, same
    /// draws), its runs stepped as lanes, one call per tick for all of them; the result's
    /// campaign has them.
    #[pyo3(signature = (*, threads = None, progress = false, external = None))]
    fn run(
        &self,
        py: Python<'_>,
        threads: Option<Bound<'_, PyAny>>,
        progress: bool,
        external: Option<Bound<'_, PyAny>>,
    ) -> PyResult<CampaignResult> {
        let threads = thread_count(threads.as_ref())?;
        let binder = crate::external::binder(external.as_ref())?;
        if binder.is_empty() {
            let rows = run_range(py, &self.inner, 0..self.inner.len(), threads, progress)?;
            return Ok(CampaignResult {
                campaign: self.clone(),
                rows: Arc::new(rows),
            });
        }
        let campaign = Self::wrap(
            crate::external::campaign_with(&self.inner, &binder)?,
            self.source.clone(),
        );
        let c = &campaign.inner;
        let rows = in_background(py, c.name(), c.len(), progress, |on_done| {
            c.run_bound(0..c.len(), threads, &|_| on_done(), &binder)
        })
        .map_err(|e| binder.take_raised().unwrap_or(e))?;
        Ok(CampaignResult {
            campaign,
            rows: Arc::new(rows),
        })
    }

    /// Search the margins of `[[margins]]` (what `hybrid margins` does): for every family,
    /// group and seed the harshest level that still meets the success criterion, by
    /// bisection on the family's grid; the results do not depend on `threads`. `progress`:
    /// a progress bar over the searches. Raises `ValueError` when the campaign has no
    /// `[[margins]]`. `external`: Python controllers (as `run`'s), searched beside the
    /// campaign's controllers, every seed of a family in one batch of lanes per step of
    /// the bisection.
    #[pyo3(signature = (*, threads = None, progress = false, external = None))]
    fn margins(
        &self,
        py: Python<'_>,
        threads: Option<Bound<'_, PyAny>>,
        progress: bool,
        external: Option<Bound<'_, PyAny>>,
    ) -> PyResult<MarginResult> {
        let threads = thread_count(threads.as_ref())?;
        if self.inner.margins.is_empty() {
            return Err(PyValueError::new_err(format!(
                "{}: no [[margins]] to search (give a family: name, parameter, from, to)",
                self.inner.origin
            )));
        }
        let binder = crate::external::binder(external.as_ref())?;
        let campaign = if binder.is_empty() {
            self.clone()
        } else {
            Self::wrap(
                crate::external::campaign_with(&self.inner, &binder)?,
                self.source.clone(),
            )
        };
        let c = &campaign.inner;
        let total = c.margins.len() as u64 * c.groups.len() as u64 * c.seeds();
        let result = in_background(py, c.name(), total, progress, |on_done| {
            c.run_margins_bound(threads, &|_| on_done(), &binder)
        })
        .map_err(|e| binder.take_raised().unwrap_or(e))?;
        Ok(MarginResult { campaign, result })
    }

    /// The `[[margins]]` families: one dict each, `name`, `parameter`, `from`, `to`,
    /// `resolution`, `unit`.
    #[getter]
    fn margin_families<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for m in &self.inner.margins {
            let d = PyDict::new(py);
            d.set_item("name", &m.name)?;
            d.set_item("parameter", &m.parameter)?;
            d.set_item("from", m.from)?;
            d.set_item("to", m.to)?;
            d.set_item("resolution", m.resolution)?;
            d.set_item("unit", &m.unit)?;
            list.append(d)?;
        }
        Ok(list)
    }

    fn __eq__(&self, other: PyRef<'_, Self>) -> bool {
        self.toml == other.toml
    }

    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        self.toml.hash(&mut h);
        h.finish()
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let restore = py
            .import("hybrid_attitude._core")?
            .getattr("_restore_campaign")?;
        let args = PyTuple::new(py, [self.toml.to_string(), self.source.clone()])?;
        PyTuple::new(py, [restore, args.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Campaign({:?}, {} groups x {} seeds = {} runs, scenario={:?})",
            self.inner.name(),
            self.inner.groups.len(),
            self.inner.seeds(),
            self.inner.len(),
            self.inner.scenario_source
        )
    }
}

/// Unpickle a `Campaign`.
#[pyfunction]
pub fn _restore_campaign(text: &str, source: &str) -> PyResult<Campaign> {
    let mut c = Campaign::from_self_contained(text, "<pickle>")?;
    c.source = source.to_string();
    Ok(c)
}

/// `(name, description)` of every bundled campaign.
#[pyfunction]
pub fn bundled_campaigns() -> PyResult<Vec<(String, String)>> {
    bundled::CAMPAIGNS
        .iter()
        .map(|(name, _)| {
            let c = Campaign::bundled(name, None)?;
            Ok(((*name).to_string(), c.inner.file.description.clone()))
        })
        .collect()
}

/// Register the campaign classes and functions.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Campaign>()?;
    m.add_class::<Shard>()?;
    m.add_class::<CampaignResult>()?;
    m.add_class::<MarginResult>()?;
    m.add_function(wrap_pyfunction!(run_shard, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_campaigns, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_campaign, m)?)?;
    m.add_function(wrap_pyfunction!(_restore_result, m)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn to_toml_is_a_fixed_point() {
        for (name, text) in bundled::CAMPAIGNS {
            let c = qc::Campaign::from_toml_named(text, name, None).unwrap();
            let t = c.to_toml();
            let again = qc::Campaign::from_toml_named(&t, "again", None).unwrap();
            assert_eq!(again.to_toml(), t, "{name}");
        }
    }
}
