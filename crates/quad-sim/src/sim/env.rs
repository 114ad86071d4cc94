//! A vectorized environment for learning: N lanes ([`crate::sim::lanes`]) of one scenario,
//! stepped by an agent's actions at an external controller's level, with observations,
//! rewards and episode ends in flat arrays (what `hybrid_attitude.gym` wraps).
//!
//! **Step.** One environment step applies the action to every lane for `action_repeat`
//! rate-loop ticks (zero-order hold) and stops at the next tick. Actions are the level's
//! command ([`crate::control::external`]) clipped to its range (the action space); the
//! attitude setpoint of level `attitude` is normalized (a zero one is the identity). A
//! NaN action is an error naming the lane and the value.
//!
//! **Observation** ([`ObservationMode`]): by default what the controller sees: the
//! measured error quaternion `q_e = q_d^-1 (x) q_meas` (4, sign as measured: the double
//! cover is visible), the gyro \[rad/s\] (3) and the setpoint's rate \[rad/s\] (3); on the
//! quadrotor flying a trajectory also the position and velocity errors of the samples,
//! NED \[m, m/s\] (3 + 3) and the position loop's normalized collective (1).
//!
//! **Reward** per step, summed over its ticks of `dt` (the rate-loop period):
//! `-(w_att theta + w_rate |omega| + w_effort |a|^2 + w_pos |p - p_sp|) dt`, with `theta`
//! the true attitude error angle in `[0, pi]` \[rad\], `omega` the true body rate
//! \[rad/s\], `a` the action as applied (clipped; the level's units), `p - p_sp` the true
//! position error \[m\] (quadrotor with a trajectory); an episode that ends terminated
//! adds `-w_termination`. The reward uses the truth (a training signal, not what a
//! controller could measure).
//!
//! **Episode end.** Terminated: the state became non-finite, the body rate exceeded
//! `max_rate_rad_s` (a tumble) or the position error `max_position_error_m`. Truncated:
//! the scenario's duration was simulated. **Autoreset** as Gymnasium's `NEXT_STEP` mode:
//! the step after an episode's end resets that lane (its action ignored) and returns the
//! new episode's first observation with reward 0 and neither flag.
//!
//! **Seeds.** `reset(seed)` gives lane `i` the noise seed `seed + i`; its `e`-th episode
//! after that `seed + i + e N`. A lane's run is the engine's run of that seed (the same
//! noise as `hybrid run` with that seed), the initial attitude optionally turned by a
//! random rotation of up to `initial_attitude_deg` drawn from the episode seed.

use crate::control::external::BadCommand;
use crate::control::registry::ExternalLevel;
use crate::model::sensors::seeded_stream;
use crate::scenario::Scenario;
use crate::sim::engine::{Engine, ExitStatus, Observation, RunOptions, SimError};
use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rayon::prelude::*;
use std::sync::Arc;

/// The ChaCha8 stream of an episode seed the initial-attitude draw uses.
pub const ENV_STREAM: u64 = 0x656e_765f_696e_6974;

/// What the agent observes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObservationMode {
    /// What the controller sees (the module docs).
    Controller,
    /// The engine's whole observation row ([`Observation::FIELDS`], 37 values).
    Full,
    /// As `Controller`, from the truth: the true error quaternion, the true rate, the
    /// setpoint's rate, the true position and velocity errors, the collective.
    Truth,
}

/// The reward's weights (the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// On the attitude error angle \[1/rad\].
    pub attitude: f64,
    /// On the body-rate norm \[s/rad\].
    pub rate: f64,
    /// On the squared action norm.
    pub effort: f64,
    /// On the position error norm \[1/m\].
    pub position: f64,
    /// Paid once when an episode ends terminated.
    pub termination: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        Self {
            attitude: 1.0,
            rate: 0.05,
            effort: 0.1,
            position: 0.5,
            termination: 10.0,
        }
    }
}

/// How the environment is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    /// The external entry the agent drives (its label).
    pub controller: String,
    /// Rate-loop ticks per step (at least 1).
    pub action_repeat: u32,
    /// What is observed.
    pub observation: ObservationMode,
    /// The reward.
    pub reward: RewardWeights,
    /// A body rate beyond this ends the episode (tumble) \[rad/s\].
    pub max_rate_rad_s: f64,
    /// A position error beyond this ends the episode (quadrotor) \[m\].
    pub max_position_error_m: f64,
    /// Largest random turn of the initial attitude \[deg\] (0: the scenario's).
    pub initial_attitude_deg: f64,
}

impl EnvConfig {
    /// Defaults for the entry labelled `controller`: one tick per step, the controller's
    /// observation, the default weights, 50 rad/s, 10 m, no initial turn.
    pub fn new(controller: impl Into<String>) -> Self {
        Self {
            controller: controller.into(),
            action_repeat: 1,
            observation: ObservationMode::Controller,
            reward: RewardWeights::default(),
            max_rate_rad_s: 50.0,
            max_position_error_m: 10.0,
            initial_attitude_deg: 0.0,
        }
    }
}

/// Why an environment cannot be made or stepped.
#[derive(Debug, Clone, thiserror::Error)]
pub enum EnvError {
    /// A setting is not acceptable.
    #[error("{field}: {reason}")]
    Config {
        /// The setting.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// An engine could not be built.
    #[error("{0}")]
    Sim(#[from] SimError),
    /// An action is not acceptable.
    #[error("action of vehicle {lane}: {field} {reason}")]
    Action {
        /// The lane.
        lane: usize,
        /// The value's name.
        field: &'static str,
        /// Why.
        reason: String,
    },
    /// The output arrays have the wrong sizes.
    #[error("{0}")]
    Buffers(String),
}

struct Lane {
    engine: Engine<Arc<Scenario>>,
    base_seed: u64,
    episode: u64,
    done: bool,
    returns: f64,
}

/// N lanes of one scenario driven by an agent (the module docs).
pub struct VecEnv {
    base: Arc<Scenario>,
    index: usize,
    level: ExternalLevel,
    config: EnvConfig,
    lanes: Vec<Lane>,
    pool: Option<rayon::ThreadPool>,
    quadrotor: bool,
    limits: (Vec<f64>, Vec<f64>),
}

/// The outputs of a step: row-major arrays of `n` lanes.
pub struct StepOut<'a> {
    /// `n x observation_width()`.
    pub observations: &'a mut [f64],
    /// `n`.
    pub rewards: &'a mut [f64],
    /// `n`.
    pub terminated: &'a mut [bool],
    /// `n`.
    pub truncated: &'a mut [bool],
}

impl VecEnv {
    /// `n` lanes of `scenario` driven at its external entry `config.controller`, on
    /// `threads` threads. The lanes start at `reset(0)`.
    pub fn new(
        scenario: Scenario,
        n: usize,
        config: EnvConfig,
        threads: usize,
    ) -> Result<Self, EnvError> {
        let bad = |field: &'static str, reason: String| EnvError::Config { field, reason };
        if n == 0 {
            return Err(bad("num_envs", "must be at least 1".into()));
        }
        if config.action_repeat == 0 {
            return Err(bad("action_repeat", "must be at least 1".into()));
        }
        for (field, x) in [
            ("max_rate_rad_s", config.max_rate_rad_s),
            ("max_position_error_m", config.max_position_error_m),
        ] {
            if x.is_nan() || x <= 0.0 {
                return Err(bad(field, format!("must be positive (got {x})")));
            }
        }
        if !(0.0..=180.0).contains(&config.initial_attitude_deg) {
            return Err(bad(
                "initial_attitude_deg",
                format!("must be in [0, 180] (got {})", config.initial_attitude_deg),
            ));
        }
        let w = config.reward;
        for (field, x) in [
            ("reward.attitude", w.attitude),
            ("reward.rate", w.rate),
            ("reward.effort", w.effort),
            ("reward.position", w.position),
            ("reward.termination", w.termination),
        ] {
            if !x.is_finite() {
                return Err(bad(field, format!("must be finite (got {x})")));
            }
        }
        let index = scenario
            .controllers
            .iter()
            .position(|c| c.label == config.controller)
            .ok_or_else(|| {
                bad(
                    "controller",
                    format!(
                        "{}: no such controller (this scenario has: {})",
                        config.controller,
                        crate::sim::engine::labels(&scenario).join(", ")
                    ),
                )
            })?;
        let setup = &scenario.controllers[index];
        let level = crate::sim::lanes::level_of(setup.kind, &setup.config).ok_or_else(|| {
            bad(
                "controller",
                format!(
                    "`{}` is a built-in law ({}): an agent drives an external entry (kind = \"external\")",
                    setup.label, setup.kind
                ),
            )
        })?;
        let quadrotor = crate::sim::engine::has_vehicle_rows(&scenario);
        let limits = action_limits(level, &scenario);
        let base = Arc::new(scenario);
        let pool = match threads.clamp(1, n.div_ceil(crate::sim::lanes::MIN_LANES_PER_THREAD)) {
            1 => None,
            t => rayon::ThreadPoolBuilder::new().num_threads(t).build().ok(),
        };
        let lanes = (0..n)
            .map(|i| {
                Ok(Lane {
                    engine: Engine::with_seed(
                        Arc::clone(&base),
                        index,
                        i as u64,
                        RunOptions { record: false },
                    )?,
                    base_seed: i as u64,
                    episode: 0,
                    done: false,
                    returns: 0.0,
                })
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        let mut env = Self {
            base,
            index,
            level,
            config,
            lanes,
            pool,
            quadrotor,
            limits,
        };
        let mut obs = vec![0.0; n * env.observation_width()];
        env.reset(0, &mut obs)?;
        Ok(env)
    }

    /// The number of lanes.
    pub fn len(&self) -> usize {
        self.lanes.len()
    }

    /// Never empty.
    pub fn is_empty(&self) -> bool {
        self.lanes.is_empty()
    }

    /// The level the actions are at.
    pub fn level(&self) -> ExternalLevel {
        self.level
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.base
    }

    /// Values per action.
    pub fn action_width(&self) -> usize {
        self.level.width()
    }

    /// The action space's bounds, per value.
    pub fn action_bounds(&self) -> (&[f64], &[f64]) {
        (&self.limits.0, &self.limits.1)
    }

    /// Values per observation.
    pub fn observation_width(&self) -> usize {
        match self.config.observation {
            ObservationMode::Full => Observation::WIDTH,
            _ if self.quadrotor => 17,
            _ => 10,
        }
    }

    /// The observation space's bounds, per value: the quaternion's components in
    /// `[-1, 1]`, rates within `max(2 max_rate_rad_s, 100)` rad/s, position errors within
    /// `2 max_position_error_m`, velocity errors within 100 m/s, the collective in `[0, 1]`
    /// (an episode ends before a finite observation leaves them); the full row unbounded.
    pub fn observation_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let width = self.observation_width();
        if self.config.observation == ObservationMode::Full {
            return (vec![f64::NEG_INFINITY; width], vec![f64::INFINITY; width]);
        }
        let rate = (2.0 * self.config.max_rate_rad_s).max(100.0);
        let position = 2.0 * self.config.max_position_error_m;
        let mut hi = vec![1.0; 4];
        hi.extend([rate; 6]);
        let mut lo: Vec<f64> = hi.iter().map(|x| -x).collect();
        if self.quadrotor {
            hi.extend([position, position, position, 100.0, 100.0, 100.0, 1.0]);
            lo.extend([-position, -position, -position, -100.0, -100.0, -100.0, 0.0]);
        }
        (lo, hi)
    }

    /// The names of the observation's values, in order.
    pub fn observation_names(&self) -> Vec<String> {
        match self.config.observation {
            ObservationMode::Full => Observation::FIELDS
                .iter()
                .flat_map(|(name, w)| {
                    (0..*w).map(move |i| {
                        if *w == 1 {
                            (*name).to_string()
                        } else {
                            format!("{name}[{i}]")
                        }
                    })
                })
                .collect(),
            _ => {
                let mut v: Vec<String> = ["q_e_w", "q_e_x", "q_e_y", "q_e_z"]
                    .iter()
                    .chain(&["p", "q", "r", "p_d", "q_d", "r_d"])
                    .map(|s| (*s).to_string())
                    .collect();
                if self.quadrotor {
                    v.extend(
                        [
                            "dx_m",
                            "dy_m",
                            "dz_m",
                            "dvx_m_s",
                            "dvy_m_s",
                            "dvz_m_s",
                            "thrust_sp",
                        ]
                        .iter()
                        .map(|s| (*s).to_string()),
                    );
                }
                v
            }
        }
    }

    /// Every lane to a new first episode: lane `i` with seed `seed + i`; writes the first
    /// observations.
    pub fn reset(&mut self, seed: u64, observations: &mut [f64]) -> Result<(), EnvError> {
        self.restart(Some(seed), observations)
    }

    /// Every lane to its next episode (lane `i`'s `e`-th since the last [`VecEnv::reset`]
    /// gets seed `seed + i + e N`, never one already used); writes the first observations.
    /// What a reset without a seed does.
    pub fn reset_next(&mut self, observations: &mut [f64]) -> Result<(), EnvError> {
        self.restart(None, observations)
    }

    /// Every lane to a new episode: with `seed`, its first (seed `seed + i`), else its next.
    fn restart(&mut self, seed: Option<u64>, observations: &mut [f64]) -> Result<(), EnvError> {
        let width = self.observation_width();
        if observations.len() != self.len() * width {
            return Err(EnvError::Buffers(format!(
                "observations: {} values, expected {} x {width}",
                observations.len(),
                self.len()
            )));
        }
        let (ctx, lanes, pool) = self.parts();
        let work = |(i, (lane, obs)): (usize, (&mut Lane, &mut [f64]))| {
            match seed {
                Some(seed) => {
                    lane.base_seed = seed.wrapping_add(i as u64);
                    lane.episode = 0;
                }
                None => lane.episode += 1,
            }
            ctx.start(lane)?;
            ctx.observe(&lane.engine, obs);
            Ok(())
        };
        match pool {
            Some(pool) => pool.install(|| {
                lanes
                    .par_iter_mut()
                    .zip(observations.par_chunks_mut(width))
                    .enumerate()
                    .with_min_len(crate::sim::lanes::MIN_LANES_PER_THREAD)
                    .try_for_each(work)
            }),
            None => lanes
                .iter_mut()
                .zip(observations.chunks_mut(width))
                .enumerate()
                .try_for_each(work),
        }
    }

    /// One step of every lane with `actions` (`n x action_width()`, row-major); writes the
    /// observations, rewards and episode ends. A NaN action is refused before any lane
    /// steps.
    pub fn step(&mut self, actions: &[f64], out: StepOut<'_>) -> Result<(), EnvError> {
        let n = self.len();
        let (width, aw) = (self.observation_width(), self.action_width());
        if actions.len() != n * aw
            || out.observations.len() != n * width
            || out.rewards.len() != n
            || out.terminated.len() != n
            || out.truncated.len() != n
        {
            return Err(EnvError::Buffers(format!(
                "actions: {} values, expected {n} x {aw}; observations {} (expected {}), \
                 rewards {}, terminated {}, truncated {} (expected {n})",
                actions.len(),
                out.observations.len(),
                n * width,
                out.rewards.len(),
                out.terminated.len(),
                out.truncated.len()
            )));
        }
        if let Some(at) = actions.iter().position(|a| a.is_nan()) {
            return Err(EnvError::Action {
                lane: at / aw,
                field: self.level.fields()[at % aw],
                reason: "is NaN".into(),
            });
        }
        let (ctx, lanes, pool) = self.parts();
        type Row<'r> = (
            usize,
            (
                (&'r mut Lane, &'r [f64]),
                ((&'r mut [f64], &'r mut f64), (&'r mut bool, &'r mut bool)),
            ),
        );
        let work = |(i, ((lane, action), ((obs, reward), (term, trunc)))): Row<'_>| {
            ctx.step_lane(i, lane, action, obs, reward, term, trunc)
        };
        match pool {
            Some(pool) => pool.install(|| {
                lanes
                    .par_iter_mut()
                    .zip(actions.par_chunks(aw))
                    .zip(
                        out.observations
                            .par_chunks_mut(width)
                            .zip(out.rewards.par_iter_mut())
                            .zip(
                                out.terminated
                                    .par_iter_mut()
                                    .zip(out.truncated.par_iter_mut()),
                            ),
                    )
                    .enumerate()
                    .with_min_len(crate::sim::lanes::MIN_LANES_PER_THREAD)
                    .try_for_each(work)
            }),
            None => lanes
                .iter_mut()
                .zip(actions.chunks(aw))
                .zip(
                    out.observations
                        .chunks_mut(width)
                        .zip(out.rewards.iter_mut())
                        .zip(out.terminated.iter_mut().zip(out.truncated.iter_mut())),
                )
                .enumerate()
                .try_for_each(work),
        }
    }

    /// The return so far of each lane's episode.
    pub fn episode_returns(&self) -> Vec<f64> {
        self.lanes.iter().map(|l| l.returns).collect()
    }

    /// The truth of each lane (`n x TruthState::WIDTH`).
    pub fn truth(&self, out: &mut [f64]) {
        use crate::sim::engine::TruthState;
        for (lane, row) in self.lanes.iter().zip(out.chunks_mut(TruthState::WIDTH)) {
            lane.engine.truth().write(row);
        }
    }

    /// What the lanes' work reads, the lanes, the pool.
    fn parts(&mut self) -> (Context<'_>, &mut Vec<Lane>, Option<&rayon::ThreadPool>) {
        let ctx = Context {
            base: &self.base,
            index: self.index,
            config: &self.config,
            n: self.lanes.len() as u64,
            quadrotor: self.quadrotor,
            limits: &self.limits,
            level: self.level,
        };
        (ctx, &mut self.lanes, self.pool.as_ref())
    }
}

/// What every lane's work reads (shared across the pool).
struct Context<'a> {
    base: &'a Arc<Scenario>,
    index: usize,
    config: &'a EnvConfig,
    n: u64,
    quadrotor: bool,
    limits: &'a (Vec<f64>, Vec<f64>),
    level: ExternalLevel,
}

impl Context<'_> {
    /// Start the lane's episode `lane.episode` and stop at its first tick.
    fn start(&self, lane: &mut Lane) -> Result<(), EnvError> {
        let seed = lane
            .base_seed
            .wrapping_add(lane.episode.wrapping_mul(self.n));
        let scenario = if self.config.initial_attitude_deg > 0.0 {
            let mut s = Scenario::clone(self.base);
            let mut rng = seeded_stream(seed, ENV_STREAM);
            let axis = loop {
                let v = Vector3::new(
                    rng.random_range(-1.0..=1.0),
                    rng.random_range(-1.0..=1.0),
                    rng.random_range(-1.0..=1.0),
                );
                let norm: f64 = v.norm();
                if norm > 1e-3 && norm <= 1.0 {
                    break v / norm;
                }
            };
            let angle = rng.random_range(0.0..=self.config.initial_attitude_deg.to_radians());
            let turn = UnitQuaternion::from_scaled_axis(axis * angle);
            s.initial.q *= turn;
            Arc::new(s)
        } else {
            Arc::clone(self.base)
        };
        lane.engine = Engine::with_seed(scenario, self.index, seed, RunOptions { record: false })?;
        lane.done = false;
        lane.returns = 0.0;
        lane.engine.advance_to_control();
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn step_lane(
        &self,
        i: usize,
        lane: &mut Lane,
        action: &[f64],
        obs: &mut [f64],
        reward: &mut f64,
        terminated: &mut bool,
        truncated: &mut bool,
    ) -> Result<(), EnvError> {
        *reward = 0.0;
        *terminated = false;
        *truncated = false;
        if lane.done {
            lane.episode += 1;
            self.start(lane)?;
            self.observe(&lane.engine, obs);
            return Ok(());
        }
        let command = self.command(i, action)?;
        let command = &command[..action.len()];
        let dt = self.base.timing.rate_dt();
        // on the action as applied (clipped: bounded), so no action escapes the effort term
        let effort: f64 = command.iter().map(|a| a * a).sum();
        let w = self.config.reward;
        for _ in 0..self.config.action_repeat {
            lane.engine
                .apply(command)
                .map_err(|e: BadCommand| EnvError::Action {
                    lane: i,
                    field: e.field,
                    reason: e.reason,
                })?;
            let running = lane.engine.advance_to_control();
            let truth = lane.engine.truth().state;
            let o = lane.engine.observation();
            let q_e = hybrid_core::quat::error_quaternion(&o.q_d, &truth.q);
            let theta = hybrid_core::quat::rotation_angle(&q_e);
            let position_error = if self.quadrotor {
                (truth.position - o.position_sp).norm()
            } else {
                0.0
            };
            let rate = truth.omega.norm();
            let r = -(w.attitude * theta
                + w.rate * rate
                + w.effort * effort
                + w.position * position_error)
                * dt;
            *reward += if r.is_finite() { r } else { 0.0 };
            // NaN counts as a tumble
            let within = |x: f64, limit: f64| x.is_finite() && x <= limit;
            let tumble = !within(rate, self.config.max_rate_rad_s)
                || !within(position_error, self.config.max_position_error_m);
            match lane.engine.status() {
                Some(ExitStatus::NonFinite { .. }) => *terminated = true,
                _ if tumble => *terminated = true,
                Some(_) => *truncated = true,
                None => {}
            }
            if *terminated || *truncated || !running {
                break;
            }
        }
        if *terminated {
            *reward -= w.termination;
        }
        lane.returns += *reward;
        lane.done = *terminated || *truncated;
        self.observe(&lane.engine, obs);
        Ok(())
    }

    /// The action clipped to the action space (the attitude normalized).
    fn command(&self, lane: usize, action: &[f64]) -> Result<[f64; 5], EnvError> {
        let fields = self.level.fields();
        let mut c = [0.0; 5];
        for (k, (&a, field)) in action.iter().zip(fields).enumerate() {
            if a.is_nan() {
                return Err(EnvError::Action {
                    lane,
                    field,
                    reason: "is NaN".into(),
                });
            }
            c[k] = a.clamp(self.limits.0[k], self.limits.1[k]);
        }
        if self.level == ExternalLevel::Attitude {
            let norm = c[..4].iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 1e-9 {
                c[..4].iter_mut().for_each(|x| *x /= norm);
            } else {
                c[..4].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            }
        }
        Ok(c)
    }

    fn observe(&self, engine: &Engine<Arc<Scenario>>, out: &mut [f64]) {
        let o = engine.observation();
        if self.config.observation == ObservationMode::Full {
            o.write(out);
            return;
        }
        let truth = self.config.observation == ObservationMode::Truth;
        let state = engine.truth().state;
        let (q, omega, p, v) = if truth {
            (state.q, state.omega, state.position, state.velocity)
        } else {
            (o.q, o.gyro, o.position, o.velocity)
        };
        let q_e = hybrid_core::quat::error_quaternion(&o.q_d, &q);
        out[..4].copy_from_slice(&[q_e.w, q_e.i, q_e.j, q_e.k]);
        out[4..7].copy_from_slice(omega.as_slice());
        out[7..10].copy_from_slice(o.omega_d.as_slice());
        if self.quadrotor {
            out[10..13].copy_from_slice((p - o.position_sp).as_slice());
            out[13..16].copy_from_slice((v - o.velocity_sp).as_slice());
            out[16] = o.thrust_sp;
        }
    }
}

/// The action space's bounds at `level` on `scenario`'s plant.
fn action_limits(level: ExternalLevel, scenario: &Scenario) -> (Vec<f64>, Vec<f64>) {
    use crate::control::external::MAX_RATE_SETPOINT_RAD_S as R;
    let t_max = match &scenario.plant {
        crate::Plant::Quadrotor(q) => q.mixer().config().thrust_max_n,
        _ => 1.0,
    };
    match level {
        ExternalLevel::Moments => (vec![-1.0; 3], vec![1.0; 3]),
        ExternalLevel::Rates => (vec![-R, -R, -R, 0.0], vec![R, R, R, 1.0]),
        ExternalLevel::Attitude => (vec![-1.0, -1.0, -1.0, -1.0, 0.0], vec![1.0; 5]),
        ExternalLevel::Motors => (vec![0.0; 4], vec![t_max; 4]),
    }
}
