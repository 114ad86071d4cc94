//! `VecEnv`: the vectorized environment of `quad_sim::sim::env` for Python (what
//! `hybrid_attitude.gym` wraps). Observations, rewards and episode ends live in numpy
//! arrays owned by the environment and written in place by the engine with the GIL
//! released; `copy=False` hands them out without a copy.

use crate::ScenarioError;
use crate::sim::{scenario_error, scenario_from, toml_value};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quad_sim::control::registry::ExternalLevel;
use quad_sim::sim::env::{EnvConfig, EnvError, ObservationMode, RewardWeights, StepOut};

/// What `VecEnv.step` returns: observations, rewards, terminated, truncated.
type Step<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
);

fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::Sim(e) => ScenarioError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// N vehicles of one scenario driven by an agent at an external controller's level, in
/// lockstep on every core. See `hybrid_attitude.gym` for the Gymnasium environments on
/// top; this class is the engine.
///
/// `scenario`: any scenario (a name, path, TOML, dict, `Scenario`); `level`: what the
/// actions command (`moments`, `rates`, `attitude`, `motors`), an external entry labelled
/// `controller` is added at that level unless the scenario has one. `overrides`: dotted
/// paths into the scenario (as `run_batch`'s). `observation`: `"controller"` (what the
/// controller sees, default), `"full"` (the engine's 37-value row) or `"truth"`.
/// `reward`: weights `{attitude, rate, effort, position, termination}`.
#[pyclass(module = "hybrid_attitude")]
pub struct VecEnv {
    env: quad_sim::sim::env::VecEnv,
    observations: Py<PyArray2<f64>>,
    rewards: Py<PyArray1<f64>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
}

fn level_of(name: &str) -> PyResult<ExternalLevel> {
    ExternalLevel::ALL
        .into_iter()
        .find(|l| l.name() == name)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "level: `{name}` is not a level (moments, rates, attitude, motors)"
            ))
        })
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (scenario, num_envs, *, level = "moments", controller = "agent", overrides = None, action_repeat = 1, observation = "controller", reward = None, max_rate_rad_s = 50.0, max_position_error_m = 10.0, initial_attitude_deg = 0.0, threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        num_envs: usize,
        level: &str,
        controller: &str,
        overrides: Option<Bound<'_, PyDict>>,
        action_repeat: u32,
        observation: &str,
        reward: Option<Bound<'_, PyDict>>,
        max_rate_rad_s: f64,
        max_position_error_m: f64,
        initial_attitude_deg: f64,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        let mut s = scenario_from(scenario)?.inner;
        if let Some(o) = overrides {
            let mut pairs = Vec::new();
            for (k, v) in o.iter() {
                let key: String = k
                    .extract()
                    .map_err(|_| PyTypeError::new_err("overrides: keys must be str"))?;
                let value = toml_value(&v, &key)?;
                pairs.push((key, value));
            }
            s = s
                .with_overrides(
                    pairs.iter().map(|(k, v)| (k.as_str(), v.clone())),
                    "overrides",
                )
                .map_err(scenario_error)?;
        }
        let level = level_of(level)?;
        s = s.with_external(controller, level).map_err(scenario_error)?;
        let mut config = EnvConfig::new(controller);
        config.action_repeat = action_repeat;
        config.observation = match observation {
            "controller" => ObservationMode::Controller,
            "full" => ObservationMode::Full,
            "truth" => ObservationMode::Truth,
            other => {
                return Err(PyValueError::new_err(format!(
                    "observation: `{other}` is not a mode (controller, full, truth)"
                )));
            }
        };
        let mut w = RewardWeights::default();
        if let Some(r) = reward {
            for (k, v) in r.iter() {
                let key: String = k
                    .extract()
                    .map_err(|_| PyTypeError::new_err("reward: keys must be str"))?;
                let x: f64 = v
                    .extract()
                    .map_err(|_| PyTypeError::new_err(format!("reward.{key}: must be a number")))?;
                match key.as_str() {
                    "attitude" => w.attitude = x,
                    "rate" => w.rate = x,
                    "effort" => w.effort = x,
                    "position" => w.position = x,
                    "termination" => w.termination = x,
                    _ => {
                        return Err(PyValueError::new_err(format!(
                            "reward.{key}: not a weight (attitude, rate, effort, position, termination)"
                        )));
                    }
                }
            }
        }
        config.reward = w;
        config.max_rate_rad_s = max_rate_rad_s;
        config.max_position_error_m = max_position_error_m;
        config.initial_attitude_deg = initial_attitude_deg;
        let threads = threads.unwrap_or_else(quad_sim::sim::batch::default_threads);
        let env = py
            .detach(|| quad_sim::sim::env::VecEnv::new(s, num_envs, config, threads))
            .map_err(env_error)?;
        let width = env.observation_width();
        Ok(Self {
            observations: PyArray2::<f64>::zeros(py, [num_envs, width], false).unbind(),
            rewards: PyArray1::<f64>::zeros(py, num_envs, false).unbind(),
            terminated: PyArray1::<bool>::from_vec(py, vec![false; num_envs]).unbind(),
            truncated: PyArray1::<bool>::from_vec(py, vec![false; num_envs]).unbind(),
            env,
        })
    }

    /// The number of vehicles.
    #[getter]
    fn num_envs(&self) -> usize {
        self.env.len()
    }

    /// What the actions command.
    #[getter]
    fn level(&self) -> &'static str {
        self.env.level().name()
    }

    /// The names of an action's values (their units in `hybrid_attitude.gym`'s docs).
    #[getter]
    fn action_names(&self) -> Vec<&'static str> {
        self.env.level().fields().to_vec()
    }

    /// The names of an observation's values.
    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.env.observation_names()
    }

    /// `(low, high)` of an action, float64 arrays.
    #[getter]
    fn action_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = self.env.action_bounds();
        (PyArray1::from_slice(py, lo), PyArray1::from_slice(py, hi))
    }

    /// `(low, high)` of an observation, float64 arrays (infinite for `observation="full"`).
    #[getter]
    fn observation_bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (lo, hi) = self.env.observation_bounds();
        (PyArray1::from_vec(py, lo), PyArray1::from_vec(py, hi))
    }

    /// The rate-loop period of a tick [s] (a step is `action_repeat` ticks).
    #[getter]
    fn dt(&self) -> f64 {
        self.env.scenario().timing.rate_dt()
    }

    /// The scenario's duration [s] (an episode truncates there).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.env
            .scenario()
            .timing
            .time(self.env.scenario().timing.steps)
    }

    /// Every vehicle to a new episode, vehicle `i` with noise seed `seed + i`; without a
    /// seed, every vehicle to its next episode (seeds `seed + i + e N`, none used twice);
    /// returns the first observations `(N, D)` (the environment's own array when
    /// `copy=False`: it is overwritten by the next call).
    #[pyo3(signature = (seed = None, *, copy = true))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        copy: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let obs = self.observations.bind(py).clone();
        {
            let mut rw = obs.try_readwrite().map_err(borrowed)?;
            let slice = rw
                .as_slice_mut()
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let env = &mut self.env;
            py.detach(|| match seed {
                Some(seed) => env.reset(seed, slice),
                None => env.reset_next(slice),
            })
            .map_err(env_error)?;
        }
        Self::out(py, obs.into_any(), copy)
    }

    /// One step with `actions` `(N, A)` float64 (clipped to the action space; NaN is an
    /// error); returns `(observations, rewards, terminated, truncated)` (copies unless
    /// `copy=False`). The step after a vehicle's episode ended resets it (Gymnasium's
    /// `NEXT_STEP` autoreset).
    #[pyo3(signature = (actions, *, copy = true))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        copy: bool,
    ) -> PyResult<Step<'py>> {
        let n = self.env.len();
        let aw = self.env.action_width();
        let actions: PyReadonlyArray2<'py, f64> = actions.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "actions: expected a float64 array of shape ({n}, {aw}), got {}",
                describe(actions)
            ))
        })?;
        if actions.shape() != [n, aw] {
            return Err(PyValueError::new_err(format!(
                "actions: expected shape ({n}, {aw}), got {:?}",
                actions.shape()
            )));
        }
        let owned;
        // Row-major as the lanes read it: a C-ordered array as it is, any other in its
        // logical order.
        let actions = match actions.as_slice() {
            Ok(s) if actions.is_c_contiguous() => s,
            _ => {
                owned = actions.as_array().iter().copied().collect::<Vec<f64>>();
                &owned
            }
        };
        let (obs, rew, term, trunc) = (
            self.observations.bind(py).clone(),
            self.rewards.bind(py).clone(),
            self.terminated.bind(py).clone(),
            self.truncated.bind(py).clone(),
        );
        let not_contiguous = |e: numpy::AsSliceError| PyValueError::new_err(e.to_string());
        {
            let mut o = obs.try_readwrite().map_err(borrowed)?;
            let mut r = rew.try_readwrite().map_err(borrowed)?;
            let mut te = term.try_readwrite().map_err(borrowed)?;
            let mut tr = trunc.try_readwrite().map_err(borrowed)?;
            let out = StepOut {
                observations: o.as_slice_mut().map_err(not_contiguous)?,
                rewards: r.as_slice_mut().map_err(not_contiguous)?,
                terminated: te.as_slice_mut().map_err(not_contiguous)?,
                truncated: tr.as_slice_mut().map_err(not_contiguous)?,
            };
            let env = &mut self.env;
            py.detach(|| env.step(actions, out)).map_err(env_error)?;
        }
        Ok((
            Self::out(py, obs.into_any(), copy)?,
            Self::out(py, rew.into_any(), copy)?,
            Self::out(py, term.into_any(), copy)?,
            Self::out(py, trunc.into_any(), copy)?,
        ))
    }

    /// The true state of every vehicle now, `(N, 18)`: `t, q (4), omega (3), position (3),
    /// velocity (3), rotor_speed (4)`.
    fn truth<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        use quad_sim::sim::engine::TruthState;
        let n = self.env.len();
        let mut v = vec![0.0; n * TruthState::WIDTH];
        self.env.truth(&mut v);
        let a = PyArray1::from_vec(py, v);
        a.reshape([n, TruthState::WIDTH])
            .unwrap_or_else(|_| PyArray2::zeros(py, [n, TruthState::WIDTH], false))
    }

    /// The return so far of each vehicle's episode.
    fn episode_returns<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.env.episode_returns())
    }

    fn __repr__(&self) -> String {
        format!(
            "VecEnv({:?}, num_envs={}, level={:?})",
            self.env.scenario().file.name,
            self.env.len(),
            self.env.level().name()
        )
    }
}

impl VecEnv {
    fn out<'py>(py: Python<'py>, a: Bound<'py, PyAny>, copy: bool) -> PyResult<Bound<'py, PyAny>> {
        if copy {
            a.call_method0("copy")
        } else {
            let _ = py;
            Ok(a)
        }
    }
}

fn borrowed(e: numpy::BorrowError) -> PyErr {
    PyValueError::new_err(format!(
        "the environment's arrays are borrowed elsewhere ({e}): release views taken with copy=False"
    ))
}

fn describe(a: &Bound<'_, PyAny>) -> String {
    let dtype = a
        .getattr("dtype")
        .map_or_else(|_| String::new(), |d| format!(" of dtype {d}"));
    let shape = a
        .getattr("shape")
        .map_or_else(|_| String::new(), |s| format!(" and shape {s}"));
    format!(
        "{}{dtype}{shape}",
        a.get_type()
            .name()
            .map_or_else(|_| "a value".into(), |n| n.to_string())
    )
}

/// Register the class.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VecEnv>()?;
    Ok(())
}
