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

use crate::ScenarioError;
use crate::convert::{optional_whole, type_name, whole};
use crate::sim::{Scenario, scenario_error, toml_value};
use numpy::PyArray1;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use quad_sim::experiment::bundled;
use quad_sim::experiment::campaign::{self as qc, CampaignError, ColumnValues, RunRow};
use std::ops::{ControlFlow, Range};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the calling thread wakes up during a run to check for Ctrl-C and to update the
/// progress display.
const POLL: Duration = Duration::from_millis(100);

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

impl Campaign {
    fn wrap(inner: qc::Campaign, source: String) -> Self {
        let toml = inner.to_toml();
        Self {
            inner: Arc::new(inner),
            source,
            toml: toml.into(),
        }
    }

    fn from_text(
        text: &str,
        file: String,
        dir: Option<PathBuf>,
        source: String,
        seeds: Option<u64>,
    ) -> PyResult<Self> {
        let inner =
            qc::Campaign::from_toml_named(text, &file, dir.as_deref()).map_err(scenario_error)?;
        Self::wrap(inner, source).with_seed_count(seeds)
    }

    fn load_path(path: &Path, source: String, seeds: Option<u64>) -> PyResult<Self> {
        let inner = qc::Campaign::load(path).map_err(scenario_error)?;
        Self::wrap(inner, source).with_seed_count(seeds)
    }

    /// The same campaign with `seeds` seeds per group (validated again, as the file would
    /// be).
    fn with_seed_count(self, seeds: Option<u64>) -> PyResult<Self> {
        let Some(seeds) = seeds else {
            return Ok(self);
        };
        if seeds == self.inner.seeds() {
            return Ok(self);
        }
        let inner = self.inner.with_seeds(seeds).map_err(scenario_error)?;
        Ok(Self::wrap(inner, self.source))
    }

    /// A campaign rebuilt from `to_toml()` text (shards, pickles).
    pub(crate) fn from_self_contained(text: &str, source: &str) -> PyResult<Self> {
        let inner = qc::Campaign::from_toml_named(text, source, None).map_err(scenario_error)?;
        Ok(Self::wrap(inner, source.to_string()))
    }

    /// Anything a user may pass as a campaign.
    pub(crate) fn from_any(obj: &Bound<'_, PyAny>, seeds: Option<u64>) -> PyResult<Self> {
        if let Ok(c) = obj.extract::<Campaign>() {
            return c.with_seed_count(seeds);
        }
        if let Ok(d) = obj.cast::<PyDict>() {
            return Self::from_mapping(d, seeds);
        }
        if obj.is_instance_of::<PyString>() {
            let text: String = obj.extract()?;
            if text.contains('\n') || text.contains('=') {
                return Self::from_text(&text, "<string>".into(), None, "<string>".into(), seeds);
            }
            let (inner, source) = qc::Campaign::resolve(&text).map_err(scenario_error)?;
            return Self::wrap(inner, source).with_seed_count(seeds);
        }
        if let Ok(path) = obj.extract::<PathBuf>() {
            return Self::load_path(&path, path.display().to_string(), seeds);
        }
        Err(PyTypeError::new_err(format!(
            "campaign: expected a path, a bundled campaign name, a TOML string, a dict or a \
             Campaign, got {}",
            type_name(obj)
        )))
    }

    fn from_mapping(d: &Bound<'_, PyDict>, seeds: Option<u64>) -> PyResult<Self> {
        let value = toml_value(d.as_any(), "")?;
        let text =
            toml::to_string(&value).map_err(|e| ScenarioError::new_err(format!("<dict>: {e}")))?;
        Self::from_text(&text, "<dict>".into(), None, "<dict>".into(), seeds)
    }

    fn check_run(&self, run: &Bound<'_, PyAny>) -> PyResult<u64> {
        let id = whole(run, "run", 0)?;
        if id >= self.inner.len() {
            return Err(PyValueError::new_err(format!(
                "run: no run {id} (the campaign has {} runs, 0 to {})",
                self.inner.len(),
                self.inner.len() - 1
            )));
        }
        Ok(id)
    }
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
    /// within a run or so and raises `KeyboardInterrupt`.
    #[pyo3(signature = (*, threads = None, progress = false))]
    fn run(
        &self,
        py: Python<'_>,
        threads: Option<Bound<'_, PyAny>>,
        progress: bool,
    ) -> PyResult<CampaignResult> {
        let threads = thread_count(threads.as_ref())?;
        let rows = run_range(py, &self.inner, 0..self.inner.len(), threads, progress)?;
        Ok(CampaignResult {
            campaign: self.clone(),
            rows: Arc::new(rows),
        })
    }

    /// Search the margins of `[[margins]]` (what `hybrid margins` does): for every family,
    /// group and seed the harshest level that still meets the success criterion, by
    /// bisection on the family's grid; the results do not depend on `threads`. `progress`:
    /// a progress bar over the searches. Raises `ValueError` when the campaign has no
    /// `[[margins]]`.
    #[pyo3(signature = (*, threads = None, progress = false))]
    fn margins(
        &self,
        py: Python<'_>,
        threads: Option<Bound<'_, PyAny>>,
        progress: bool,
    ) -> PyResult<MarginResult> {
        let threads = thread_count(threads.as_ref())?;
        let c = &self.inner;
        if c.margins.is_empty() {
            return Err(PyValueError::new_err(format!(
                "{}: no [[margins]] to search (give a family: name, parameter, from, to)",
                c.origin
            )));
        }
        let total = c.margins.len() as u64 * c.groups.len() as u64 * c.seeds();
        let result = in_background(py, c.name(), total, progress, |on_done| {
            c.run_margins(threads, &|_| on_done())
        })?;
        Ok(MarginResult {
            campaign: self.clone(),
            result,
        })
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

// ------------------------------------------------------------------ running

/// The progress display, in the Python package (`hybrid_attitude._progress.Progress`: tqdm
/// or a line on stderr); this side only tells it the counts.
struct Progress {
    display: Py<PyAny>,
    total: u64,
}

impl Progress {
    fn start(py: Python<'_>, name: &str, total: u64) -> PyResult<Self> {
        let display = py
            .import("hybrid_attitude._progress")?
            .getattr("Progress")?
            .call1((name, total))?;
        Ok(Self {
            display: display.unbind(),
            total,
        })
    }

    /// `done` runs finished (`method` "update" while running, "close" at the end).
    fn show(&self, py: Python<'_>, method: &str, done: u64) -> PyResult<()> {
        self.display
            .bind(py)
            .call_method1(method, (done, self.total))
            .map(drop)
    }
}

/// What interrupted the wait for a campaign, kept to be raised once its thread has stopped.
#[derive(Default)]
struct Stops {
    /// The first pending signal (Ctrl-C: `KeyboardInterrupt`).
    signal: Option<PyErr>,
    /// The first error of the progress display (not shown further).
    display: Option<PyErr>,
}

/// Wait for the campaign thread's result on `rx`, waking up every [`POLL`] (GIL released
/// in between) to check for signals (the first sets `stop`, which ends the campaign within a
/// run or so) and to show the `done` count on `bar` (a display error is raised at the end).
fn wait<T: Send>(
    py: Python<'_>,
    mut rx: mpsc::Receiver<Result<T, CampaignError>>,
    (done, stop): (&AtomicU64, &AtomicBool),
    bar: Option<&Progress>,
    stops: &mut Stops,
) -> Result<T, CampaignError> {
    loop {
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(POLL);
            (rx, got)
        });
        rx = back;
        match got {
            Ok(r) => return r,
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(CampaignError::Threads("the campaign thread failed".into()));
            }
        }
        if stops.signal.is_none()
            && let Err(e) = py.check_signals()
        {
            stop.store(true, Ordering::Relaxed);
            stops.signal = Some(e);
        }
        if let Some(b) = bar
            && stops.display.is_none()
            && let Err(e) = b.show(py, "update", done.load(Ordering::Relaxed))
        {
            // Ctrl-C may land in the display's Python code: it stops the campaign too.
            if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                stop.store(true, Ordering::Relaxed);
                stops.signal.get_or_insert(e);
            } else {
                stops.display = Some(e);
            }
        }
    }
}

/// Run `ids` of `campaign` on `threads` threads (see [`in_background`]).
fn run_range(
    py: Python<'_>,
    campaign: &qc::Campaign,
    ids: Range<u64>,
    threads: usize,
    progress: bool,
) -> PyResult<Vec<RunRow>> {
    let total = ids.end.saturating_sub(ids.start);
    in_background(py, campaign.name(), total, progress, |on_done| {
        campaign.run(ids, threads, &|_| on_done())
    })
}

/// Run `job` on a helper thread while this one waits (see [`wait`]): `job` calls the
/// `on_done` it is given once per finished unit of work (`total` of them, counted on the
/// progress display when `progress`); Ctrl-C makes `on_done` break, which stops the job,
/// and raises `KeyboardInterrupt`.
fn in_background<T: Send>(
    py: Python<'_>,
    name: &str,
    total: u64,
    progress: bool,
    job: impl FnOnce(&(dyn Fn() -> ControlFlow<()> + Sync)) -> Result<T, CampaignError> + Send,
) -> PyResult<T> {
    let bar = progress
        .then(|| Progress::start(py, name, total))
        .transpose()?;
    let done = AtomicU64::new(0);
    let stop = AtomicBool::new(false);
    let mut stops = Stops::default();
    let result = std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        let (done, stop) = (&done, &stop);
        s.spawn(move || {
            let on_done = || {
                done.fetch_add(1, Ordering::Relaxed);
                if stop.load(Ordering::Relaxed) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            };
            let _ = tx.send(job(&on_done));
        });
        wait(py, rx, (done, stop), bar.as_ref(), &mut stops)
    });
    let closed = match &bar {
        Some(b) => b.show(py, "close", done.load(Ordering::Relaxed)),
        None => Ok(()),
    };
    if let Some(e) = stops.signal {
        return Err(e);
    }
    let value = result.map_err(campaign_error)?;
    closed?;
    if let Some(e) = stops.display {
        return Err(e);
    }
    Ok(value)
}

// ------------------------------------------------------------------ margins

/// The margin searches of a campaign's `[[margins]]` (`Campaign.margins()`): every
/// family's margin for every group and seed (the harshest level survived, by bisection),
/// and their summaries.
#[pyclass(module = "hybrid_attitude", frozen)]
pub struct MarginResult {
    campaign: Campaign,
    result: qc::MarginResult,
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

// ------------------------------------------------------------------ Shard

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
    campaign: Campaign,
    /// First run id.
    #[pyo3(get)]
    start: u64,
    /// One past the last run id.
    #[pyo3(get)]
    stop: u64,
    /// Position among the shards of one `Campaign.shards(n)` call.
    #[pyo3(get)]
    index: u64,
    /// How many shards that call made.
    #[pyo3(get)]
    count: u64,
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

// ------------------------------------------------------------------ results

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
fn column_array<'py>(py: Python<'py>, values: ColumnValues) -> PyResult<Bound<'py, PyAny>> {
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
fn table<'py>(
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
    campaign: Campaign,
    rows: Arc<Vec<RunRow>>,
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
