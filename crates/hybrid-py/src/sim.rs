//! Scenarios, runs and batches: the simulator of `quad_sim`, from Python.

use crate::ScenarioError;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use quad_sim::Report;
use quad_sim::experiment::bundled;
use quad_sim::experiment::campaign::ColumnValues;
use std::ops::ControlFlow;

pub(crate) fn scenario_error(e: quad_sim::ScenarioError) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// Python JSON-compatible value from serialized Rust data (exactly what `--json` prints).
fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

// ------------------------------------------------------------------ Python -> TOML

/// A Python value as a TOML value; `path` names it in errors.
pub(crate) fn toml_value(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(obj.extract().map_err(|_| {
            ScenarioError::new_err(format!("<dict>: {path}: integer out of range"))
        })?));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                ScenarioError::new_err(format!("<dict>: {path}: keys must be strings"))
            })?;
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            if v.is_none() {
                continue; // None means "not given": the default applies
            }
            table.insert(key, toml_value(&v, &sub)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() || obj.hasattr("tolist")? {
        let seq = if obj.hasattr("tolist")? {
            obj.call_method0("tolist")?
        } else {
            obj.clone()
        };
        if !(seq.is_instance_of::<PyList>() || seq.is_instance_of::<PyTuple>()) {
            return toml_value(&seq, path);
        }
        let mut items = Vec::new();
        for (i, item) in seq.try_iter()?.enumerate() {
            items.push(toml_value(&item?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(items));
    }
    Err(ScenarioError::new_err(format!(
        "<dict>: {path}: cannot be given as a {} (use numbers, strings, booleans, lists and dicts)",
        obj.get_type().name()?
    )))
}

// ------------------------------------------------------------------ Scenario

/// A validated scenario (the TOML format of `scenarios/`; see `hybrid check`).
///
/// Build one with `Scenario.load(path)`, `Scenario.from_toml(text)`,
/// `Scenario.from_dict(d)` or `Scenario.bundled(name)`; every function that takes a
/// scenario also takes any of those forms directly.
#[pyclass(module = "hybrid_attitude", frozen, from_py_object)]
#[derive(Clone)]
pub struct Scenario {
    pub(crate) inner: quad_sim::Scenario,
    /// Where it came from: a path, `bundled:NAME`, `<string>` or `<dict>`.
    #[pyo3(get)]
    pub(crate) source: String,
}

#[pymethods]
impl Scenario {
    /// Load and validate a scenario file.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let source = path.display().to_string();
        let inner = quad_sim::Scenario::load(&path).map_err(scenario_error)?;
        Ok(Self { inner, source })
    }

    /// Parse and validate TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let inner = quad_sim::Scenario::from_toml(text).map_err(scenario_error)?;
        Ok(Self {
            inner,
            source: "<string>".into(),
        })
    }

    /// Validate a scenario given as nested dicts and lists (the TOML structure; `None`
    /// values mean "not given").
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let value = toml_value(d.as_any(), "")?;
        let text =
            toml::to_string(&value).map_err(|e| ScenarioError::new_err(format!("<dict>: {e}")))?;
        let inner = quad_sim::Scenario::from_toml_named(&text, "<dict>").map_err(scenario_error)?;
        Ok(Self {
            inner,
            source: "<dict>".into(),
        })
    }

    /// A bundled scenario by name (`hybrid_attitude.bundled_scenarios()` lists them).
    #[staticmethod]
    fn bundled(name: &str) -> PyResult<Self> {
        let (inner, source) = bundled::scenario(name)
            .ok_or_else(|| {
                ScenarioError::new_err(format!(
                    "{name}: no bundled scenario of that name (have: {})",
                    bundled::SCENARIOS
                        .iter()
                        .map(|(n, _)| *n)
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?
            .map_err(scenario_error)?;
        Ok(Self { inner, source })
    }

    /// The scenario's `name`.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.file.name
    }

    /// The seed of its noise.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }

    /// Simulated duration [s].
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.file.duration_s
    }

    /// Plant rate [Hz].
    #[getter]
    fn plant_hz(&self) -> u32 {
        self.inner.timing.plant_hz
    }

    /// The controller labels, in run order.
    #[getter]
    fn controllers(&self) -> Vec<String> {
        quad_sim::sim::engine::labels(&self.inner)
            .into_iter()
            .map(str::to_string)
            .collect()
    }

    /// The same scenario with another seed.
    fn with_seed(&self, seed: u64) -> Self {
        Self {
            inner: self.inner.with_seed(seed),
            source: self.source.clone(),
        }
    }

    /// The scenario as TOML (normalized; seed included).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// The scenario as nested dicts (what `from_dict` takes).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.inner.file)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, seed={}, {} s at {} Hz, controllers={:?})",
            self.inner.file.name,
            self.inner.seed(),
            self.inner.file.duration_s,
            self.inner.timing.plant_hz,
            self.controllers()
        )
    }
}

/// Anything a user may pass as a scenario.
pub(crate) fn scenario_from(obj: &Bound<'_, PyAny>) -> PyResult<Scenario> {
    if let Ok(s) = obj.extract::<Scenario>() {
        return Ok(s);
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Scenario::from_dict(d);
    }
    if obj.is_instance_of::<PyString>() {
        let text: String = obj.extract()?;
        if text.contains('\n') || text.contains('=') {
            return Scenario::from_toml(&text);
        }
        let (inner, source) = bundled::resolve(&text).map_err(scenario_error)?;
        return Ok(Scenario { inner, source });
    }
    if let Ok(path) = obj.extract::<std::path::PathBuf>() {
        return Scenario::load(path);
    }
    Err(PyTypeError::new_err(format!(
        "scenario: expected a path, a TOML string, a dict or a Scenario, got {}",
        obj.get_type().name()?
    )))
}

/// Indices of the named controllers (all when `names` is None).
pub(crate) fn select(
    scenario: &quad_sim::Scenario,
    names: Option<Vec<String>>,
) -> PyResult<Vec<usize>> {
    quad_sim::sim::engine::select_controllers(scenario, &names.unwrap_or_default())
        .map_err(|e| ScenarioError::new_err(format!("{}: controllers: {e}", scenario.file.name)))
}

// ------------------------------------------------------------------ results

/// One controller's run: every recorded signal as a numpy array (one row per plant step),
/// the metrics and the jumps.
///
/// Quaternions are `(N, 4)` arrays in `[w, x, y, z]` order, body -> NED; vectors `(N, 3)`
/// (body FRD for rates and commands, NED for positions); angles in radians, rates in rad/s;
/// `h` is `int8`. Quadrotor columns are `(0, k)` arrays on attitude-only plants.
#[pyclass(module = "hybrid_attitude", frozen)]
pub struct RunResult {
    /// The controller's label.
    #[pyo3(get)]
    label: String,
    /// Its law (`baseline`, `hybrid`, `continuous`, `mayhew`, `hybrid_pid_like`,
    /// `antx_hybrid_pid`).
    #[pyo3(get)]
    kind: String,
    /// The seed of the run's noise.
    #[pyo3(get)]
    seed: u64,
    /// `completed`, `non_finite` (the plant state diverged) or `cancelled`.
    #[pyo3(get)]
    status: String,
    /// Time of the last recorded row [s].
    #[pyo3(get)]
    end_s: f64,
    /// What `command` holds: `moments` (normalized), `torque` [N m] or `rate` [rad/s].
    #[pyo3(get)]
    command_kind: String,
    /// The metrics, keyed as in `hybrid run --json`.
    #[pyo3(get)]
    metrics: Py<PyDict>,
    /// Every recorded signal by name.
    #[pyo3(get)]
    signals: Py<PyDict>,
    /// Times of the jumps of `h` [s], `(J,)`.
    #[pyo3(get)]
    jump_times: Py<PyAny>,
    /// Jump count after each jump (the `j` of hybrid time `(t, j)`), `(J,)` uint32.
    #[pyo3(get)]
    jump_counts: Py<PyAny>,
}

/// Signal names, in the order of `RunResult.signals`.
pub(crate) const SIGNALS: &[&str] = &[
    "t",
    "q",
    "q_meas",
    "q_d",
    "q_e",
    "q_e_meas",
    "euler",
    "euler_d",
    "omega",
    "omega_meas",
    "omega_d",
    "rate_sp",
    "command",
    "h",
    "att_err",
    "position",
    "position_sp",
    "velocity",
    "thrust_sp",
    "motor_thrust",
];

fn rows<'py, const N: usize>(py: Python<'py>, v: &[[f64; N]]) -> PyResult<Bound<'py, PyAny>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    Ok(PyArray1::from_vec(py, flat)
        .reshape([v.len(), N])?
        .into_any())
}

fn column<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v).into_any()
}

impl RunResult {
    fn new(py: Python<'_>, r: &quad_sim::RunResult) -> PyResult<Self> {
        let rec = &r.record;
        let signals = PyDict::new(py);
        signals.set_item("t", column(py, &rec.t))?;
        signals.set_item("q", rows(py, &rec.q)?)?;
        signals.set_item("q_meas", rows(py, &rec.q_meas)?)?;
        signals.set_item("q_d", rows(py, &rec.q_d)?)?;
        signals.set_item("q_e", rows(py, &rec.q_e)?)?;
        signals.set_item("q_e_meas", rows(py, &rec.q_e_meas)?)?;
        signals.set_item("euler", rows(py, &rec.euler())?)?;
        signals.set_item("euler_d", rows(py, &rec.euler_d())?)?;
        signals.set_item("omega", rows(py, &rec.omega)?)?;
        signals.set_item("omega_meas", rows(py, &rec.omega_meas)?)?;
        signals.set_item("omega_d", rows(py, &rec.omega_d)?)?;
        signals.set_item("rate_sp", rows(py, &rec.rate_sp)?)?;
        signals.set_item("command", rows(py, &rec.command)?)?;
        signals.set_item("h", PyArray1::from_slice(py, &rec.h))?;
        signals.set_item("att_err", column(py, &rec.att_err))?;
        signals.set_item("position", rows(py, &rec.position)?)?;
        signals.set_item("position_sp", rows(py, &rec.position_sp)?)?;
        signals.set_item("velocity", rows(py, &rec.velocity)?)?;
        signals.set_item("thrust_sp", column(py, &rec.thrust_sp))?;
        signals.set_item("motor_thrust", rows(py, &rec.motor_thrust)?)?;
        let metrics = to_python(py, &r.metrics)?.cast_into::<PyDict>()?.unbind();
        let jt: Vec<f64> = rec.jumps.iter().map(|j| j.0).collect();
        let jc: Vec<u32> = rec.jumps.iter().map(|j| j.1).collect();
        Ok(Self {
            label: r.label.clone(),
            kind: r.kind.name().into(),
            seed: r.seed,
            status: r.status.name().into(),
            end_s: r.end_s(),
            command_kind: r.command_kind().name().into(),
            metrics,
            signals: signals.unbind(),
            jump_times: PyArray1::from_vec(py, jt).into_any().unbind(),
            jump_counts: PyArray1::from_vec(py, jc).into_any().unbind(),
        })
    }
}

macro_rules! signal_getters {
    ($($name:ident),* $(,)?) => {
        #[pymethods]
        impl RunResult {
            $(
                #[doc = concat!("The `", stringify!($name), "` signal (see the class docs).")]
                #[getter]
                fn $name<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                    self.signals
                        .bind(py)
                        .get_item(stringify!($name))?
                        .ok_or_else(|| PyRuntimeError::new_err(concat!("missing signal ", stringify!($name))))
                }
            )*
    fn __repr__(&self, py: Python<'_>) -> String {
                let jumps = self
                    .metrics
                    .bind(py)
                    .get_item("jumps")
                    .ok()
                    .flatten()
                    .map_or_else(|| "?".to_string(), |j| j.to_string());
                format!(
                    "RunResult({:?}, kind={:?}, seed={}, status={:?}, jumps={jumps})",
                    self.label, self.kind, self.seed, self.status
                )
            }
        }
    };
}

signal_getters!(
    t,
    q,
    q_meas,
    q_d,
    q_e,
    q_e_meas,
    euler,
    euler_d,
    omega,
    omega_meas,
    omega_d,
    rate_sp,
    command,
    h,
    att_err,
    position,
    position_sp,
    velocity,
    thrust_sp,
    motor_thrust,
);

/// The runs of one scenario and seed: a sequence of `RunResult` (index by position or by
/// label), the scenario, the report and the MCAP log.
#[pyclass(module = "hybrid_attitude", frozen)]
pub struct Runs {
    scenario: Scenario,
    runs: Vec<quad_sim::RunResult>,
    results: Vec<Py<RunResult>>,
}

#[pymethods]
impl Runs {
    /// The scenario that was run (with the seed used).
    #[getter]
    fn scenario(&self) -> Scenario {
        self.scenario.clone()
    }

    /// The controller labels, in run order.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.runs.iter().map(|r| r.label.clone()).collect()
    }

    fn __len__(&self) -> usize {
        self.results.len()
    }

    fn __getitem__(&self, py: Python<'_>, key: &Bound<'_, PyAny>) -> PyResult<Py<RunResult>> {
        if let Ok(label) = key.extract::<String>() {
            return self
                .runs
                .iter()
                .position(|r| r.label == label)
                .map(|i| self.results[i].clone_ref(py))
                .ok_or_else(|| {
                    pyo3::exceptions::PyKeyError::new_err(format!(
                        "no controller {label:?} (have: {})",
                        self.labels().join(", ")
                    ))
                });
        }
        let i: isize = key.extract()?;
        let n = self.results.len() as isize;
        let j = if i < 0 { i + n } else { i };
        if (0..n).contains(&j) {
            Ok(self.results[j as usize].clone_ref(py))
        } else {
            Err(pyo3::exceptions::PyIndexError::new_err(
                "run index out of range",
            ))
        }
    }

    fn __iter__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let list = PyList::new(py, self.results.iter().map(|r| r.clone_ref(py)))?;
        Ok(list.try_iter()?.into_any().unbind())
    }

    /// The metrics of every run as the document `hybrid run --json` prints (a dict;
    /// `log` is None).
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(
            py,
            &Report::new(&self.scenario.inner, &self.scenario.source, &self.runs),
        )
    }

    /// Write the MCAP log `hybrid run` writes for these runs, atomically, to `path`;
    /// returns the number of messages. `truth_hz`: highest rate of the true state (topic
    /// `L/truth`) [Hz], the plant rate or more for every plant step (the controller's ticks
    /// and the sensor samples are logged at their own rates); `scene_hz`: highest rate of
    /// the 3D topics [Hz]; `log_format`: `protobuf` or
    /// `json`; `compression`: `zstd`, `lz4` or `none`, at `compression_level` (0: the
    /// compressor's default); `chunk_size`: uncompressed chunk size [bytes]. The same
    /// options give the same bytes as `hybrid run`. Raises `OSError` with errno `ENOSPC`
    /// when the log's estimated size is more than the free space of its file system
    /// (nothing is written) or when the disk fills up during the write (the partial file
    /// is removed).
    #[pyo3(signature = (
        path, *, truth_hz = 100.0, scene_hz = 50.0, log_format = "protobuf", compression = "zstd",
        compression_level = 1, chunk_size = 1048576
    ))]
    // truth_hz's and chunk_size's defaults are hybrid_mcap::DEFAULT_TRUTH_HZ and
    // DEFAULT_CHUNK_SIZE, spelled out for the signature Python shows (checked below)
    #[allow(clippy::too_many_arguments)]
    fn write_mcap(
        &self,
        py: Python<'_>,
        path: std::path::PathBuf,
        truth_hz: f64,
        scene_hz: f64,
        log_format: &str,
        compression: &str,
        compression_level: u32,
        chunk_size: u64,
    ) -> PyResult<u64> {
        const _: () = assert!(hybrid_mcap::DEFAULT_CHUNK_SIZE == 1048576);
        const _: () = assert!(hybrid_mcap::DEFAULT_TRUTH_HZ == 100.0);
        let options = hybrid_mcap::LogFormat::from_name(log_format)
            .and_then(|format| {
                Ok(hybrid_mcap::LogOptions {
                    truth_hz,
                    scene_hz,
                    format,
                    compression: hybrid_mcap::compression_from_name(compression)?,
                    compression_level,
                    chunk_size,
                    ..hybrid_mcap::LogOptions::default()
                })
            })
            .and_then(|options| options.check().map(|()| options))
            .map_err(log_option_error)?;
        let stats = py.detach(|| {
            hybrid_mcap::write_file(
                &path,
                &self.scenario.inner,
                &self.scenario.source,
                &self.runs,
                &options,
                &mut |_, _| ControlFlow::Continue(()),
            )
        });
        match stats {
            Ok(s) => Ok(s.messages),
            Err(hybrid_mcap::LogError::Io { path, source }) => Err(PyOSError::new_err(format!(
                "writing {}: {source}",
                path.display()
            ))),
            // OSError(errno.ENOSPC, message, filename), as Python's own writes raise it
            Err(
                e @ (hybrid_mcap::LogError::NoRoom { .. } | hybrid_mcap::LogError::NoSpace { .. }),
            ) => {
                let way_out = match e {
                    hybrid_mcap::LogError::NoRoom { .. } => {
                        "; write it elsewhere, with a lower truth_hz, or run a shorter duration_s"
                    }
                    _ => "",
                };
                Err(no_space(format!("{e}{way_out}"), &path))
            }
            Err(e) => Err(PyRuntimeError::new_err(e.to_string())),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Runs({:?}, seed={}, labels={:?})",
            self.scenario.inner.file.name,
            self.scenario.inner.seed(),
            self.labels()
        )
    }
}

/// `errno.ENOSPC` (Linux, macOS and Windows' CRT agree on 28).
const ENOSPC: i32 = 28;

/// A full disk (or a log that would not fit) writing `path`, as Python's own writes raise
/// it: `OSError(errno.ENOSPC, message, filename)`.
pub(crate) fn no_space(message: String, path: &std::path::Path) -> PyErr {
    PyOSError::new_err((ENOSPC, message, path.display().to_string()))
}

/// A bad log option as a `ValueError` naming the keyword of `write_mcap`.
fn log_option_error(e: hybrid_mcap::LogError) -> PyErr {
    let keyword = match &e {
        hybrid_mcap::LogError::BadOption { option, .. } => match option {
            hybrid_mcap::LogOption::TruthHz => "truth_hz",
            hybrid_mcap::LogOption::SceneHz => "scene_hz",
            hybrid_mcap::LogOption::Format => "log_format",
            hybrid_mcap::LogOption::Compression => "compression",
            hybrid_mcap::LogOption::CompressionLevel => "compression_level",
            hybrid_mcap::LogOption::ChunkSize => "chunk_size",
        },
        _ => return PyRuntimeError::new_err(e.to_string()),
    };
    PyValueError::new_err(format!("{keyword}: {e}"))
}

// ------------------------------------------------------------------ functions

/// Run every controller of a scenario (or the named ones) on the same conditions and noise.
///
/// `scenario`: a path, a bundled name, a TOML string, a dict or a `Scenario`. `seed`
/// replaces the scenario's seed. `external`: Python controllers (a dict `{label: obj}`, a
/// list or one object; see `hybrid_attitude.external`) run beside the scenario's own, each
/// bound to the scenario's `kind = "external"` entry of its label or added as one. The
/// simulation runs with the GIL released (a Python controller takes it at its ticks); an
/// exception raised in a controller is re-raised here, and nothing is returned.
#[pyfunction]
#[pyo3(signature = (scenario, *, seed = None, controllers = None, external = None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    seed: Option<u64>,
    controllers: Option<Vec<String>>,
    external: Option<Bound<'_, PyAny>>,
) -> PyResult<Runs> {
    let mut scenario = scenario_from(scenario)?;
    if let Some(seed) = seed {
        scenario = scenario.with_seed(seed);
    }
    let binder = crate::external::binder(external.as_ref())?;
    if !binder.is_empty() {
        scenario = Scenario {
            inner: crate::external::scenario_with(&scenario.inner, &binder)?,
            ..scenario
        };
    }
    let indices = select(&scenario.inner, controllers)?;
    let inner = &scenario.inner;
    quad_sim::sim::budget::check_records(inner, indices.len())
        .map_err(|e| ScenarioError::new_err(format!("{}: {e}", inner.file.name)))?;
    let runs = if binder.is_empty() {
        py.detach(|| {
            indices
                .iter()
                .map(|&i| quad_sim::run(inner, i))
                .collect::<Result<Vec<_>, _>>()
        })
    } else {
        let jobs: Vec<quad_sim::sim::batch::BatchJob<'_>> = indices
            .iter()
            .map(|&controller| quad_sim::sim::batch::BatchJob {
                scenario: inner,
                seed: inner.seed(),
                controller,
            })
            .collect();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let threads = quad_sim::sim::batch::default_threads();
        py.detach(|| {
            quad_sim::sim::lanes::run_jobs(
                &jobs,
                &binder,
                quad_sim::RunOptions::default(),
                threads,
                &stop,
            )
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
        })
    };
    let runs = runs.map_err(|e| binder.error(e, |e| ScenarioError::new_err(e.to_string())))?;
    let results = runs
        .iter()
        .map(|r| Py::new(py, RunResult::new(py, r)?))
        .collect::<PyResult<Vec<_>>>()?;
    Ok(Runs {
        scenario,
        runs,
        results,
    })
}

/// The bundled scenarios: `{name: description}`.
#[pyfunction]
pub fn bundled_scenarios() -> PyResult<Vec<(String, String)>> {
    bundled::SCENARIOS
        .iter()
        .map(|(name, text)| {
            let s = quad_sim::Scenario::from_toml(text).map_err(scenario_error)?;
            Ok(((*name).to_string(), s.file.description))
        })
        .collect()
}

/// One batch job: parameter set `set`, seed, controller index.
struct Job {
    set: usize,
    seed: u64,
    controller: usize,
}

/// Run one scenario over many seeds and/or parameter sets, in parallel inside Rust with the
/// GIL released, keeping the metrics only. Returns a dict of numpy arrays with one row per
/// run: `param_set` (index into `overrides`, 0 without), `seed`, `controller` (label),
/// `kind`, `status`, then every scalar metric under its `--json` name (undefined values are
/// NaN; per-axis metrics split into `_roll`, `_pitch`, `_yaw`). Rows are ordered by
/// parameter set, then seed, then controller; the result does not depend on `threads`.
///
/// `seeds`: iterable of ints (default: the scenario's seed). `overrides`: a list of dicts
/// `{"controllers[1].delta": 0.3, "noise.attitude.sigma": 0.05, ...}`, each applied to the
/// scenario (dotted paths into its TOML structure) and validated.
#[pyfunction]
#[pyo3(signature = (scenario, *, seeds = None, overrides = None, controllers = None, threads = None, external = None))]
pub fn run_batch<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    seeds: Option<Vec<u64>>,
    overrides: Option<Vec<Bound<'py, PyDict>>>,
    controllers: Option<Vec<String>>,
    threads: Option<usize>,
    external: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut base = scenario_from(scenario)?;
    let binder = crate::external::binder(external.as_ref())?;
    if !binder.is_empty() {
        base = Scenario {
            inner: crate::external::scenario_with(&base.inner, &binder)?,
            ..base
        };
    }
    let seeds = seeds.unwrap_or_else(|| vec![base.inner.seed()]);
    let mut sets = Vec::new();
    match overrides {
        None => sets.push(base.inner.clone()),
        Some(list) => {
            for (i, o) in list.iter().enumerate() {
                let mut pairs = Vec::new();
                for (k, v) in o.iter() {
                    let key: String = k.extract()?;
                    let value = toml_value(&v, &key)?;
                    pairs.push((key, value));
                }
                let s = base
                    .inner
                    .with_overrides(
                        pairs.iter().map(|(k, v)| (k.as_str(), v.clone())),
                        &format!("overrides[{i}]"),
                    )
                    .map_err(scenario_error)?;
                sets.push(s);
            }
        }
    }
    let indices = select(&sets[0], controllers.clone())?;
    for s in &sets[1..] {
        if quad_sim::sim::engine::labels(s) != quad_sim::sim::engine::labels(&sets[0]) {
            return Err(ScenarioError::new_err(
                "overrides: every parameter set must keep the same controllers",
            ));
        }
    }
    let jobs: Vec<Job> = (0..sets.len())
        .flat_map(|set| {
            let indices = &indices;
            seeds.iter().flat_map(move |&seed| {
                indices.iter().map(move |&controller| Job {
                    set,
                    seed,
                    controller,
                })
            })
        })
        .collect();
    let threads = threads.unwrap_or_else(quad_sim::sim::batch::default_threads);
    let batch: Vec<quad_sim::sim::batch::BatchJob<'_>> = jobs
        .iter()
        .map(|j| quad_sim::sim::batch::BatchJob {
            scenario: &sets[j.set],
            seed: j.seed,
            controller: j.controller,
        })
        .collect();
    let options = quad_sim::RunOptions { record: false };
    let outcomes =
        if binder.is_empty() {
            py.detach(|| {
                quad_sim::sim::batch::run_batch(&batch, options, threads, &|_| {
                    ControlFlow::Continue(())
                })
            })
        } else {
            let stop = std::sync::atomic::AtomicBool::new(false);
            py.detach(|| quad_sim::sim::lanes::run_jobs(&batch, &binder, options, threads, &stop))
        };
    let mut results = Vec::with_capacity(jobs.len());
    for outcome in outcomes {
        results
            .push(outcome.map_err(|e| binder.error(e, |e| ScenarioError::new_err(e.to_string())))?);
    }
    batch_dict(py, &jobs, &results)
}

/// The batch as a dict of numpy columns: `param_set`, `seed`, `controller`, `kind`,
/// `status`, then `quad_sim::experiment::campaign::metric_columns` (none without rows).
fn batch_dict<'py>(
    py: Python<'py>,
    jobs: &[Job],
    results: &[quad_sim::RunResult],
) -> PyResult<Bound<'py, PyDict>> {
    let np = py.import("numpy")?;
    let d = PyDict::new(py);
    let param_set: Vec<i64> = jobs.iter().map(|j| j.set as i64).collect();
    let seed: Vec<u64> = jobs.iter().map(|j| j.seed).collect();
    d.set_item("param_set", PyArray1::from_vec(py, param_set))?;
    d.set_item("seed", PyArray1::from_vec(py, seed))?;
    let text = |f: &dyn Fn(&quad_sim::RunResult) -> String| -> Vec<String> {
        results.iter().map(f).collect()
    };
    for (name, col) in [
        ("controller", text(&|r| r.label.clone())),
        ("kind", text(&|r| r.kind.name().to_string())),
        ("status", text(&|r| r.status.name().to_string())),
    ] {
        d.set_item(name, np.call_method1("array", (col,))?)?;
    }
    if results.is_empty() {
        return Ok(d);
    }
    let metrics: Vec<&quad_sim::Metrics> = results.iter().map(|r| &r.metrics).collect();
    for c in quad_sim::experiment::campaign::metric_columns(&metrics) {
        match c.values {
            ColumnValues::U64(v) => {
                let v: Vec<i64> = v
                    .iter()
                    .map(|&x| i64::try_from(x).unwrap_or(i64::MAX))
                    .collect();
                d.set_item(c.name, PyArray1::from_vec(py, v))?;
            }
            ColumnValues::F64(v) => d.set_item(c.name, PyArray1::from_vec(py, v))?,
            ColumnValues::Bool(v) => d.set_item(c.name, PyArray1::from_vec(py, v))?,
            ColumnValues::Str(v) => d.set_item(c.name, np.call_method1("array", (v,))?)?,
        }
    }
    Ok(d)
}
