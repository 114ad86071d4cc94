//! The sampled-data engine: the only simulation loop of the workspace.
//!
//! Each plant step `k` (time `k dt`, an integer tick):
//! 1. the sensors take the truth `x_k` into their delay line;
//! 2. quadrotor, on position-loop ticks: the position sensor samples and PX4's position loop
//!    turns the trajectory's setpoint into an attitude setpoint and a collective thrust;
//!    on rate-loop ticks the attitude setpoint (the reference's, or the position loop's)
//!    goes through the S^3 filter (if on);
//! 3. on attitude ticks the attitude sensor samples (noise, adversarial flip, delay); the
//!    sample is held in between;
//! 4. on rate-loop ticks the gyro samples and the controller steps; its command is held
//!    (zero-order hold) until the next tick; on the quadrotor the mixer turns collective
//!    thrust and moments into motor thrusts and reports its saturation back to the cascade;
//!    a plant with an input delay of `d` rate-loop samples (the identified ANT-X model) is
//!    given the command of `d` ticks before (zero before the first `d` ticks), while the
//!    record and the metrics keep the controller's own command;
//! 5. the row is recorded;
//! 6. `x_(k+1)` = one plant step (RK4 or the exact exponential map) of the plant as simulated
//!    (`Scenario::actual_plant`: the nominal one with any model mismatch) with the held
//!    command, after the added actuator delay if any, and the disturbances of the step
//!    (wind, force, torque, motor and moment-channel faults) held over it.
//!
//! Sensor faults act in steps 3 and 4: a gyro bias step shifts the gyro's bias at its time,
//! an attitude dropout keeps the last attitude sample (the noise is still drawn, so the
//! realization after it is the undisturbed one), an outlier rotates a sample.
//!
//! Values flow forward; nothing holds a reference to another component. One seeded RNG per
//! run, re-seeded identically for every controller, so all controllers of a scenario see the
//! same noise realization (the draws do not depend on the state). Same scenario and seed,
//! same records, bit for bit.

use crate::control::controllers::{SimController, Tick};
use crate::control::external::{BadCommand, ExternalInner, Override};
use crate::control::registry::{ControllerKind, ControllerSetup, ExternalLevel};
use crate::model::disturbance::DisturbanceRun;
use crate::model::plant::{Command, CommandKind, Plant, PlantState};
use crate::model::sensors::{Sensors, SimRng, Truth, seeded_rng};
use crate::scenario::{Scenario, SetpointSource};
use crate::setpoint::trajectory::{Trajectory, TrajectorySample};
use crate::sim::metrics::{Metrics, MetricsBuilder, Sample};
use crate::sim::record::{Record, Row, VehicleRow};
use hybrid_core::mixer::QuadXMixer;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::position::{
    PositionController, PositionMeasurement, PositionOutput, PositionSetpoint,
};
use hybrid_core::reference::{ReferenceFilter, ReferenceSample};
use hybrid_core::{ConfigError, Controller, Measurement, SamplePeriod};
use std::borrow::Borrow;
use std::ops::ControlFlow;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExitStatus {
    /// The whole duration was simulated.
    Completed,
    /// The plant state became non-finite at this time \[s\]; the record stops there.
    NonFinite {
        /// Time of the last finite state \[s\].
        t: f64,
    },
    /// The observer asked to stop at this time \[s\] (e.g. Ctrl-C); the record stops there.
    Cancelled {
        /// Time of the last recorded row \[s\].
        t: f64,
    },
}

impl ExitStatus {
    /// `"completed"`, `"non_finite"` or `"cancelled"`.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::NonFinite { .. } => "non_finite",
            Self::Cancelled { .. } => "cancelled",
        }
    }
}

/// How far a run has got, as an observer sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Plant steps simulated so far.
    pub steps_done: u64,
    /// Plant steps of the whole run.
    pub steps_total: u64,
}

/// How often the engine calls an observer \[plant steps\].
pub const PROGRESS_EVERY_STEPS: u64 = 1024;

/// Why a run could not start.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SimError {
    /// A controller rejected its config (validation should have caught it).
    #[error("controller `{label}`: {source}")]
    Controller {
        /// The controller's label.
        label: String,
        /// The core's reason.
        source: ConfigError,
    },
    /// No controller of that index or label.
    #[error("no controller `{0}` in this scenario")]
    UnknownController(String),
    /// A batch was stopped before this run started (or its worker thread failed).
    #[error("not run: the batch was stopped")]
    Cancelled,
    /// The records asked for would not fit in the memory budget ([`crate::sim::budget`]).
    #[error("{0}")]
    TooLarge(String),
    /// An external controller was run without a controller bound to it.
    #[error(
        "controller `{0}` is external: it runs only with a controller bound to it (Python: \
         pass it to run, run_batch, run_campaign or margins, e.g. `external={{\"{0}\": obj}}`; \
         Rust: quad_sim::sim::lanes::run_external)"
    )]
    Unbound(String),
    /// An external controller failed or gave a bad command.
    #[error("{0}")]
    External(#[from] crate::sim::external::ExternalError),
}

/// One controller's run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The controller's label.
    pub label: String,
    /// Its law.
    pub kind: ControllerKind,
    /// The seed the run used.
    pub seed: u64,
    /// How it ended.
    pub status: ExitStatus,
    /// Every signal (empty when the run was made with `RunOptions { record: false }`).
    pub record: Record,
    /// The metrics.
    pub metrics: Metrics,
    /// Time of the last simulated row \[s\] (recorded or not).
    pub last_t: f64,
}

impl RunResult {
    /// Time of the last simulated row \[s\] (where a diverged or cancelled run stopped).
    pub fn end_s(&self) -> f64 {
        match self.status {
            ExitStatus::NonFinite { t } | ExitStatus::Cancelled { t } => t,
            ExitStatus::Completed => self.last_t,
        }
    }

    /// What the command column holds (`moments` when nothing was recorded).
    pub fn command_kind(&self) -> CommandKind {
        self.record.command_kind.unwrap_or(CommandKind::Moments)
    }
}

/// A controller label a scenario does not have.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name}: no such controller (this scenario has: {})", labels.join(", "))]
pub struct UnknownLabel {
    /// The label asked for.
    pub name: String,
    /// The scenario's labels.
    pub labels: Vec<String>,
}

/// The indices of the controllers labelled `names`, in the order given, each once (all of
/// them, in scenario order, when `names` is empty). The error names the unknown label and
/// the scenario's labels.
pub fn select_controllers(
    scenario: &Scenario,
    names: &[String],
) -> Result<Vec<usize>, UnknownLabel> {
    let labels = labels(scenario);
    if names.is_empty() {
        return Ok((0..labels.len()).collect());
    }
    let mut out = Vec::new();
    for name in names {
        match labels.iter().position(|l| l == name) {
            Some(i) if !out.contains(&i) => out.push(i),
            Some(_) => {}
            None => {
                return Err(UnknownLabel {
                    name: name.clone(),
                    labels: labels.iter().map(|l| l.to_string()).collect(),
                });
            }
        }
    }
    Ok(out)
}

/// Run every controller of `scenario`, each on the same conditions and noise.
pub fn run_all(scenario: &Scenario) -> Result<Vec<RunResult>, SimError> {
    (0..scenario.controllers.len())
        .map(|i| run(scenario, i))
        .collect()
}

/// Run the controllers whose labels are given (all when `labels` is empty).
pub fn run_selected(scenario: &Scenario, labels: &[&str]) -> Result<Vec<RunResult>, SimError> {
    if labels.is_empty() {
        return run_all(scenario);
    }
    labels
        .iter()
        .map(|l| {
            let i = scenario
                .controllers
                .iter()
                .position(|c| c.label == *l)
                .ok_or_else(|| SimError::UnknownController((*l).to_string()))?;
            run(scenario, i)
        })
        .collect()
}

/// What a run keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunOptions {
    /// Keep the full [`Record`] (every signal, every plant step). Off, the record is empty
    /// and only the metrics (computed on line, equal either way) are kept: what batches
    /// and campaigns use.
    pub record: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self { record: true }
    }
}

/// Run controller `index` of `scenario`.
pub fn run(scenario: &Scenario, index: usize) -> Result<RunResult, SimError> {
    run_with(scenario, index, RunOptions::default(), &mut |_| {
        ControlFlow::Continue(())
    })
}

/// Run controller `index` of `scenario`, calling `observer` every
/// [`PROGRESS_EVERY_STEPS`] plant steps and once at the end; `ControlFlow::Break` stops the
/// run there ([`ExitStatus::Cancelled`]). The observer sees time only: it cannot change the
/// run, so an observed run equals an unobserved one.
pub fn run_observed(
    scenario: &Scenario,
    index: usize,
    observer: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunResult, SimError> {
    run_with(scenario, index, RunOptions::default(), observer)
}

/// [`run_observed`] with [`RunOptions`].
pub fn run_with(
    scenario: &Scenario,
    index: usize,
    options: RunOptions,
    observer: &mut dyn FnMut(Progress) -> ControlFlow<()>,
) -> Result<RunResult, SimError> {
    let setup = scenario
        .controllers
        .get(index)
        .ok_or_else(|| SimError::UnknownController(index.to_string()))?;
    if setup.kind == ControllerKind::External {
        return Err(SimError::Unbound(setup.label.clone()));
    }
    if options.record {
        crate::sim::budget::check_records(scenario, 1).map_err(SimError::TooLarge)?;
    }
    let mut run = Engine::new(scenario, index, options)?;
    let status = run.steps(observer);
    Ok(run.finish(status))
}

/// One row of one controller, as [`run_lockstep`] hands it on.
#[derive(Debug, Clone, Copy)]
pub struct StepRow<'a> {
    /// The controller's position in the `indices` given to [`run_lockstep`].
    pub controller: usize,
    /// Plant step.
    pub k: u64,
    /// The row of step `k`.
    pub row: &'a Row,
    /// The jump of this step, if the logic jumped: `(t, j)`, `j` the jump count after it.
    pub jump: Option<(f64, u32)>,
    /// Whether this is the run's last row: its last plant step, or the step at which its
    /// state diverged (the row holds the last finite state).
    pub last: bool,
}

/// Run controllers `indices` of `scenario` side by side, plant step by plant step, and hand
/// every row to `on_row` as it is made: at step `k`, each controller still running in the
/// order of `indices`. The runs are the runs [`run_with`] makes (each its own loop and noise
/// draws); `options` says whether they also keep their record. `ControlFlow::Break` from
/// `on_row` stops every run there ([`ExitStatus::Cancelled`] at its last row: step `k` for
/// the runs that made it, step `k - 1` for those after it in `indices`; a run that diverged
/// at step `k` keeps its [`ExitStatus::NonFinite`]). A run that diverges stops and the
/// others go on.
pub fn run_lockstep(
    scenario: &Scenario,
    indices: &[usize],
    options: RunOptions,
    on_row: &mut dyn FnMut(StepRow<'_>) -> ControlFlow<()>,
) -> Result<Vec<RunResult>, SimError> {
    if options.record {
        crate::sim::budget::check_records(scenario, indices.len()).map_err(SimError::TooLarge)?;
    }
    let mut loops = indices
        .iter()
        .map(|&index| {
            let setup = scenario
                .controllers
                .get(index)
                .ok_or_else(|| SimError::UnknownController(index.to_string()))?;
            if setup.kind == ControllerKind::External {
                return Err(SimError::Unbound(setup.label.clone()));
            }
            Engine::new(scenario, index, options)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut status: Vec<Option<ExitStatus>> = vec![None; loops.len()];
    let timing = scenario.timing;
    'steps: for k in 0..timing.steps {
        for (i, (run, end)) in loops.iter_mut().zip(status.iter_mut()).enumerate() {
            if end.is_some() {
                continue;
            }
            let stepped = run.step(k);
            let row = StepRow {
                controller: i,
                k,
                row: &run.row,
                jump: run.jump_now,
                last: stepped.is_err() || k + 1 == timing.steps,
            };
            if let Err(e) = stepped {
                *end = Some(e);
            }
            if on_row(row).is_break() {
                for (j, end) in status.iter_mut().enumerate().filter(|(_, e)| e.is_none()) {
                    let last = if j <= i { k } else { k.saturating_sub(1) };
                    *end = Some(ExitStatus::Cancelled {
                        t: timing.time(last),
                    });
                }
                break 'steps;
            }
        }
        if status.iter().all(Option::is_some) {
            break;
        }
    }
    Ok(loops
        .into_iter()
        .zip(status)
        .map(|(run, end)| run.finish(end.unwrap_or(ExitStatus::Completed)))
        .collect())
}

/// Everything one run holds between plant steps; its methods are the steps of the module
/// docs, in order. Built-in runs ([`run_with`], [`run_lockstep`]) step it plant step by
/// plant step; the step API ([`Engine::advance_to_control`], [`Engine::observation`],
/// [`Engine::apply`]) stops it at each rate-loop tick for a command from outside. Both go
/// through the same stages (sense, the gyro, the command, observe,
/// advance): one loop.
///
/// `S` is how the scenario is held: `&Scenario` for runs, `Arc<Scenario>` or `Scenario`
/// for an engine that lives on its own (Python's environments).
pub struct Engine<S: Borrow<Scenario>> {
    scenario: S,
    index: usize,
    seed: u64,
    options: RunOptions,
    controller: SimController,
    filter: Option<ReferenceFilter<f64>>,
    position_loop: Option<PositionLoop>,
    rng: SimRng,
    sensors: Sensors,
    state: PlantState,
    record: Record,
    metrics: MetricsBuilder,
    /// The attitude setpoint in force (held between rate ticks).
    setpoint: ReferenceSample<f64>,
    /// The attitude setpoint before the S^3 filter.
    raw_setpoint: UnitQuaternion<f64>,
    /// The attitude sample in force (held between attitude ticks).
    q_meas: UnitQuaternion<f64>,
    /// The gyro sample in force.
    gyro: Vector3<f64>,
    /// The position and velocity samples in force (quadrotor; zero otherwise).
    position_meas: (Vector3<f64>, Vector3<f64>),
    /// The controller's last tick, its command adapted to the plant.
    last: Tick,
    input_delay: CommandDelay,
    /// The command the plant acts on (after the input delay).
    applied: Command,
    /// The disturbances as the run goes.
    disturbance: DisturbanceRun,
    /// The added actuator delay line, per plant step (`None`: no added delay).
    actuator_delay: Option<CommandDelay>,
    /// The quadrotor's motor thrusts from the mixer [N].
    motor_cmd: [f64; 4],
    /// An external controller's normalized collective thrust in force (replaces the
    /// position loop's).
    collective: Option<f64>,
    /// The row of the last step.
    row: Row,
    /// The jump of the last step, `(t, j)`.
    jump_now: Option<(f64, u32)>,
    /// The next plant step.
    k: u64,
    /// At a rate-loop tick, waiting for its command (step API).
    due: Option<Due>,
    /// How the run ended, once it has.
    end: Option<ExitStatus>,
}

/// A rate-loop tick the step API stopped at: the sensors have sampled.
#[derive(Debug, Clone, Copy)]
struct Due {
    t: f64,
    attitude_tick: bool,
    meas: Measurement<f64>,
}

/// What a stage of a plant step found: the step's time and which loops tick.
#[derive(Debug, Clone, Copy)]
struct Ticks {
    t: f64,
    rate: bool,
    attitude: bool,
}

impl<S: Borrow<Scenario>> Engine<S> {
    /// The engine of controller `index` of `scenario`, with the scenario's seed, at t = 0.
    pub fn new(scenario: S, index: usize, options: RunOptions) -> Result<Self, SimError> {
        let seed = scenario.borrow().seed();
        Self::with_seed(scenario, index, seed, options)
    }

    /// The engine of controller `index` of `scenario` with `seed` (the noise, the
    /// disturbances' streams), at t = 0.
    pub fn with_seed(
        scenario: S,
        index: usize,
        seed: u64,
        options: RunOptions,
    ) -> Result<Self, SimError> {
        let s: &Scenario = scenario.borrow();
        let setup = s
            .controllers
            .get(index)
            .ok_or_else(|| SimError::UnknownController(index.to_string()))?;
        let rejected = |source: ConfigError| SimError::Controller {
            label: setup.label.clone(),
            source,
        };
        // The controller, the filter, the position loop and the sensors; the state at t = 0.
        let timing = s.timing;
        let controller = SimController::build(setup, &s.plant, &timing).map_err(rejected)?;
        let filter = match s.filter {
            Some(cfg) => {
                let period = SamplePeriod::new(timing.rate_dt()).map_err(rejected)?;
                let mut f = ReferenceFilter::new(cfg, period).map_err(rejected)?;
                f.reset_to(initial_attitude_setpoint(s));
                Some(f)
            }
            None => None,
        };
        let mut position_loop = PositionLoop::of(s).map_err(rejected)?;
        let state: PlantState = s.initial;
        let mut record = if options.record {
            Record::with_capacity(usize::try_from(timing.steps).unwrap_or(0))
        } else {
            Record::default()
        };
        let plant_input = s.plant.input();
        record.command_kind = Some(plant_input);
        // The quadrotor starts with its rotors at the hover speed: command hover thrust.
        let motor_cmd = position_loop
            .as_mut()
            .map(|p| {
                p.mixer
                    .mix(scenario_hover(s), &Vector3::zeros())
                    .motor_thrust_n
            })
            .unwrap_or([0.0; 4]);
        let disturbance = DisturbanceRun::new(&s.disturbances, timing.dt(), seed);
        let actuator_delay = match disturbance.actuator_delay_steps() {
            0 => None,
            n => Some(CommandDelay::new(
                u32::try_from(n).unwrap_or(u32::MAX),
                if position_loop.is_some() {
                    Command::MotorThrusts(motor_cmd)
                } else {
                    zero_command(plant_input)
                },
            )),
        };
        let setpoint = ReferenceSample::hold(initial_attitude_setpoint(s));
        let last = Tick {
            command: zero_command(plant_input),
            rate_sp: Vector3::zeros(),
            q_e: UnitQuaternion::identity(),
            h: setup.h0,
            jumped: false,
            jumps: 0,
            fault: false,
        };
        let input_delay =
            CommandDelay::new(s.plant.input_delay_samples(), zero_command(plant_input));
        let sensors = Sensors::new(s.sensors);
        let metrics = MetricsBuilder::new(timing.dt(), s.transient_s);
        Ok(Self {
            scenario,
            index,
            seed,
            options,
            controller,
            filter,
            position_loop,
            rng: seeded_rng(seed),
            sensors,
            state,
            record,
            metrics,
            raw_setpoint: setpoint.q_d,
            setpoint,
            q_meas: state.q,
            gyro: state.omega,
            position_meas: (Vector3::zeros(), Vector3::zeros()),
            last,
            input_delay,
            applied: zero_command(plant_input),
            disturbance,
            actuator_delay,
            motor_cmd,
            collective: None,
            row: Row::at_rest(state.q, state.omega),
            jump_now: None,
            k: 0,
            due: None,
            end: None,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        self.scenario.borrow()
    }

    /// The controller's entry.
    pub fn setup(&self) -> &ControllerSetup {
        &self.scenario().controllers[self.index]
    }

    /// The seed of this run.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Start again at t = 0 with `seed`: everything rebuilt as [`Engine::with_seed`] builds
    /// it (the record's and the delay lines' memory is allocated anew, the old freed).
    pub fn reset(&mut self, seed: u64) -> Result<(), SimError>
    where
        S: Clone,
    {
        *self = Self::with_seed(self.scenario.clone(), self.index, seed, self.options)?;
        Ok(())
    }

    /// The inner loop of the external controller this engine runs, if it runs one.
    pub fn external(&self) -> Option<&ExternalInner> {
        self.controller.external()
    }

    /// How the run ended, once it has (the whole duration simulated, or the state became
    /// non-finite).
    pub fn status(&self) -> Option<ExitStatus> {
        self.end
    }

    /// Plant steps simulated so far.
    pub fn steps_done(&self) -> u64 {
        self.k
    }

    /// Simulate plant steps with the held command until the next rate-loop tick, and stop
    /// there with the sensors sampled: [`Engine::observation`] is what the controller sees,
    /// [`Engine::apply`] (external) or [`Engine::apply_own`] (built-in) hands in the
    /// command. Returns `false`, stepping nothing, once the run has ended
    /// ([`Engine::status`]); at a tick already due, returns `true` and stays.
    pub fn advance_to_control(&mut self) -> bool {
        if self.due.is_some() {
            return true;
        }
        let timing = self.scenario().timing;
        while self.end.is_none() {
            if self.k >= timing.steps {
                self.end = Some(ExitStatus::Completed);
                break;
            }
            let ticks = self.sense(self.k);
            if ticks.rate {
                let meas = self.gyro_tick(ticks.t);
                self.due = Some(Due {
                    t: ticks.t,
                    attitude_tick: ticks.attitude,
                    meas,
                });
                return true;
            }
            self.finish_step(ticks.t);
        }
        false
    }

    /// The time of the tick due \[s\] (with none due, of the last plant step).
    pub fn time(&self) -> f64 {
        self.due.map_or(self.row.t, |d| d.t)
    }

    /// What the controller sees at the tick [`Engine::advance_to_control`] stopped at (at
    /// any other time: the samples in force).
    pub fn observation(&self) -> Observation {
        let (position, velocity) = self.position_meas;
        let (position_sp, velocity_sp, yaw_sp, thrust_sp) = match &self.position_loop {
            Some(pl) => (
                pl.setpoint.position,
                pl.setpoint.velocity,
                pl.setpoint.yaw,
                pl.collective(),
            ),
            None => (Vector3::zeros(), Vector3::zeros(), 0.0, 0.0),
        };
        Observation {
            t: self.time(),
            q: self.q_meas,
            gyro: self.gyro,
            alpha: self
                .due
                .map_or_else(|| self.sensors.angular_acceleration(), |d| d.meas.alpha_b),
            q_d: self.setpoint.q_d,
            omega_d: self.setpoint.omega_d,
            q_d_raw: self.raw_setpoint,
            position,
            velocity,
            position_sp,
            velocity_sp,
            yaw_sp,
            thrust_sp,
            attitude_sample: self.due.is_some_and(|d| d.attitude_tick),
        }
    }

    /// The plant's true state now (at the tick the engine stopped at: before its step).
    pub fn truth(&self) -> TruthState {
        TruthState {
            t: self
                .due
                .map_or_else(|| self.scenario().timing.time(self.k), |d| d.t),
            state: self.state,
        }
    }

    /// Hand in the external controller's command for the tick due (`level.width()`
    /// values, [`crate::control::external`]), then finish the plant step. A command out of
    /// range is refused and nothing is stepped. Without a tick due, or on an engine of a
    /// built-in law, refused too.
    pub fn apply(&mut self, command: &[f64]) -> Result<(), BadCommand> {
        let Some(inner) = self.controller.external() else {
            return Err(BadCommand {
                field: "command",
                reason: format!(
                    "`{}` is a built-in law ({}): it takes no command",
                    self.setup().label,
                    self.setup().kind
                ),
            });
        };
        inner.check(command)?;
        let Some(due) = self.due.take() else {
            return Err(BadCommand {
                field: "command",
                reason: "no rate-loop tick is due (call advance_to_control first)".into(),
            });
        };
        let out =
            self.controller
                .step_external(&due.meas, &self.setpoint, due.attitude_tick, command);
        let tick = out.map(|(tick, o)| {
            match o {
                Override::None => {}
                Override::Collective(c) => self.collective = Some(c),
                Override::Motors(m) => self.motor_cmd = m,
            }
            tick
        });
        self.command_tick(due.t, tick);
        self.finish_step(due.t);
        Ok(())
    }

    /// Let the scenario's own (built-in) controller take the tick due, then finish the plant
    /// step: what [`run_with`] does at every rate-loop tick. Nothing without a tick due.
    pub fn apply_own(&mut self) {
        if let Some(due) = self.due.take() {
            let tick = self
                .controller
                .step(&due.meas, &self.setpoint, due.attitude_tick);
            self.command_tick(due.t, tick);
            self.finish_step(due.t);
        }
    }

    /// Every plant step, the observer asked every [`PROGRESS_EVERY_STEPS`].
    fn steps(&mut self, observer: &mut dyn FnMut(Progress) -> ControlFlow<()>) -> ExitStatus {
        let timing = self.scenario().timing;
        for k in 0..timing.steps {
            if k % PROGRESS_EVERY_STEPS == 0
                && k > 0
                && observer(Progress {
                    steps_done: k,
                    steps_total: timing.steps,
                })
                .is_break()
            {
                return ExitStatus::Cancelled {
                    t: timing.time(k - 1),
                };
            }
            if let Err(status) = self.step(k) {
                return status;
            }
        }
        // The end is reported; a break here changes nothing.
        let _ = observer(Progress {
            steps_done: timing.steps,
            steps_total: timing.steps,
        });
        ExitStatus::Completed
    }

    /// Plant step `k` with the built-in controller: steps 1 to 6 of the module docs.
    fn step(&mut self, k: u64) -> Result<(), ExitStatus> {
        let ticks = self.sense(k);
        if ticks.rate {
            let meas = self.gyro_tick(ticks.t);
            let tick = self.controller.step(&meas, &self.setpoint, ticks.attitude);
            self.command_tick(ticks.t, tick);
        }
        self.observe(ticks.t);
        self.advance(ticks.t, self.scenario().timing.time(k + 1))
    }

    /// The end of a plant step the step API runs: observe, advance, count.
    fn finish_step(&mut self, t: f64) {
        self.observe(t);
        let t_next = self.scenario().timing.time(self.k + 1);
        if let Err(status) = self.advance(t, t_next) {
            self.end = Some(status);
        }
        self.k += 1;
    }

    /// Steps 1 to 3 of plant step `k`: the truth into the sensors' delay line, the position
    /// loop, the setpoint, the attitude sample.
    fn sense(&mut self, k: u64) -> Ticks {
        let timing = self.scenario().timing;
        let t = timing.time(k);
        self.jump_now = None;
        self.sensors.push_truth(Truth {
            q: self.state.q,
            omega: self.state.omega,
            position: self.state.position,
            velocity: self.state.velocity,
        });
        let rate = k.is_multiple_of(u64::from(timing.rate_divider));
        let attitude = k.is_multiple_of(u64::from(timing.attitude_divider));
        if k.is_multiple_of(u64::from(timing.position_divider)) {
            self.position_tick(t);
        }
        if rate {
            self.setpoint_tick(t);
        }
        if attitude {
            let sample = self.sensors.attitude(&self.setpoint.q_d, &mut self.rng).q;
            if !self.disturbance.dropout(t) {
                self.q_meas = self.disturbance.outlier(sample);
            }
        }
        Ticks { t, rate, attitude }
    }

    /// The position sensor and PX4's position loop (quadrotor).
    fn position_tick(&mut self, t: f64) {
        let dt = self.scenario().timing.position_dt();
        if let Some(pl) = self.position_loop.as_mut() {
            let (p, v) = self.sensors.position(&mut self.rng);
            self.position_meas = (p, v);
            pl.step(p, v, t, dt);
        }
    }

    /// The attitude setpoint of this rate tick, through the S^3 filter if on.
    fn setpoint_tick(&mut self, t: f64) {
        let scenario: &Scenario = self.scenario.borrow();
        let raw = match (&scenario.source, &self.position_loop) {
            (SetpointSource::Attitude(reference), _) => reference.sample(t),
            (SetpointSource::Position { .. }, Some(pl)) => {
                ReferenceSample::hold(pl.attitude_setpoint(&self.state.q))
            }
            (SetpointSource::Position { .. }, None) => self.setpoint,
        };
        self.raw_setpoint = raw.q_d;
        self.setpoint = match self.filter.as_mut() {
            Some(f) => f.step(&raw.q_d),
            None => raw,
        };
    }

    /// The gyro sample of a rate tick (after a bias step due), and what the controller
    /// measures.
    fn gyro_tick(&mut self, t: f64) -> Measurement<f64> {
        let rate_dt = self.scenario().timing.rate_dt();
        if let Some(bias) = self.disturbance.bias_step(t) {
            self.sensors.shift_bias(bias);
        }
        self.gyro = self.sensors.gyro(rate_dt, &mut self.rng);
        Measurement {
            q_wb: self.q_meas,
            omega_b: self.gyro,
            alpha_b: self.sensors.angular_acceleration(),
        }
    }

    /// The controller's tick (`None`: it holds), the input delay and (quadrotor) the mixer.
    fn command_tick(&mut self, t: f64, tick: Option<Tick>) {
        self.last.jumped = false;
        if let Some(tick) = tick {
            self.last = tick;
            self.last.command = adapt(&tick.command, &self.scenario.borrow().plant);
            if tick.jumped {
                self.jump_now = Some((t, tick.jumps));
                if self.options.record {
                    self.record.jumps.push((t, tick.jumps));
                }
                self.metrics.jump(t);
            }
            if tick.fault {
                self.record.faults += 1;
                self.metrics.fault();
            }
        }
        self.applied = self.input_delay.push(self.last.command);
        let motors_direct = self.motors_direct();
        if let (Some(pl), false) = (self.position_loop.as_mut(), motors_direct) {
            let collective = self.collective.unwrap_or_else(|| pl.collective());
            let mixed = pl.mixer.mix(collective, &self.last.command.vector());
            self.motor_cmd = mixed.motor_thrust_n;
            self.controller.report_mixer_saturation(mixed.saturation);
        }
    }

    /// The metrics sample and, when recording, the row of this step.
    fn observe(&mut self, t: f64) {
        let state = &self.state;
        let q_e = hybrid_core::quat::error_quaternion(&self.setpoint.q_d, &state.q);
        let att_err = hybrid_core::quat::rotation_angle(&q_e);
        let collective = self.collective;
        let vehicle = self.position_loop.as_ref().map(|pl| VehicleRow {
            position: state.position,
            position_sp: pl.setpoint.position,
            velocity: state.velocity,
            thrust_sp: collective.unwrap_or_else(|| pl.collective()),
            motor_thrust: self.motor_cmd,
        });
        let command_vector = self.last.command.vector();
        self.metrics.push(&Sample {
            t,
            q: state.q,
            q_e,
            att_err,
            omega: state.omega,
            omega_d: self.setpoint.omega_d,
            command: command_vector,
            h: self.last.h.as_i8(),
            position: vehicle.map(|v| (v.position, v.position_sp)),
        });
        self.row = Row {
            t,
            q: state.q,
            q_meas: self.q_meas,
            q_d: self.setpoint.q_d,
            q_e,
            att_err,
            q_e_meas: self.last.q_e,
            omega: state.omega,
            omega_meas: self.gyro,
            omega_d: self.setpoint.omega_d,
            rate_sp: self.last.rate_sp,
            command: command_vector,
            h: self.last.h.as_i8(),
            vehicle,
        };
        if self.options.record {
            self.record.push(&self.row);
        }
    }

    /// Whether an external controller commands the motors (level `motors`).
    fn motors_direct(&self) -> bool {
        self.controller
            .external()
            .is_some_and(|e| e.level() == ExternalLevel::Motors)
    }

    /// One plant step with the held command; a non-finite state ends the run.
    fn advance(&mut self, t: f64, t_next: f64) -> Result<(), ExitStatus> {
        let mut command = if self.position_loop.is_some() || self.motors_direct() {
            Command::MotorThrusts(self.motor_cmd)
        } else {
            self.applied
        };
        if let Some(line) = self.actuator_delay.as_mut() {
            command = line.push(command);
        }
        let scenario: &Scenario = self.scenario.borrow();
        let dt = scenario.timing.dt();
        let plant = &scenario.actual_plant;
        let next = if self.disturbance.is_quiet() {
            plant.step(&self.state, &command, dt)
        } else {
            let exo = self.disturbance.exogenous(t, t_next);
            plant.step_with(&self.state, &command, dt, &exo)
        };
        if !next.is_finite() {
            return Err(ExitStatus::NonFinite { t });
        }
        self.state = next;
        Ok(())
    }

    /// The run's result with `status`.
    pub fn finish(self, status: ExitStatus) -> RunResult {
        let setup = self.setup();
        RunResult {
            label: setup.label.clone(),
            kind: setup.kind,
            seed: self.seed,
            status,
            record: self.record,
            metrics: self.metrics.finish(),
            last_t: self.row.t,
        }
    }
}

/// What a controller sees at a rate-loop tick: the samples in force (noisy, delayed,
/// faulted as the scenario says), the setpoint, and on the quadrotor the position loop's
/// inputs and outputs. NED / FRD, `[w, x, y, z]` body -> NED, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Time of the tick \[s\].
    pub t: f64,
    /// The attitude sample in force (body -> NED).
    pub q: UnitQuaternion<f64>,
    /// The gyro sample \[rad/s\], FRD.
    pub gyro: Vector3<f64>,
    /// The angular acceleration the rate loop's D term uses \[rad/s^2\] (from the gyro).
    pub alpha: Vector3<f64>,
    /// The attitude setpoint (after the S^3 filter when it is on).
    pub q_d: UnitQuaternion<f64>,
    /// The setpoint's body-rate feed-forward \[rad/s\] (the filter's or the reference's).
    pub omega_d: Vector3<f64>,
    /// The attitude setpoint before the filter (the reference's, or the position loop's).
    pub q_d_raw: UnitQuaternion<f64>,
    /// Quadrotor: the position sample in force, NED \[m\] (zero elsewhere).
    pub position: Vector3<f64>,
    /// Quadrotor: the velocity sample in force, NED \[m/s\].
    pub velocity: Vector3<f64>,
    /// Quadrotor: the trajectory's position setpoint, NED \[m\].
    pub position_sp: Vector3<f64>,
    /// Quadrotor: the trajectory's velocity setpoint, NED \[m/s\].
    pub velocity_sp: Vector3<f64>,
    /// Quadrotor: the trajectory's yaw setpoint \[rad\].
    pub yaw_sp: f64,
    /// Quadrotor: the position loop's collective thrust, normalized (`[0, 1]` of `4 T_max`).
    pub thrust_sp: f64,
    /// Whether the attitude sensor took a new sample at this tick.
    pub attitude_sample: bool,
}

impl Observation {
    /// The flat layout: `(name, width)` of each field, in order (Python's arrays and the
    /// lanes' buffers).
    pub const FIELDS: [(&'static str, usize); 14] = [
        ("t", 1),
        ("q", 4),
        ("gyro", 3),
        ("alpha", 3),
        ("q_d", 4),
        ("omega_d", 3),
        ("q_d_raw", 4),
        ("position", 3),
        ("velocity", 3),
        ("position_sp", 3),
        ("velocity_sp", 3),
        ("yaw_sp", 1),
        ("thrust_sp", 1),
        ("attitude_sample", 1),
    ];

    /// Values per vehicle in the flat layout.
    pub const WIDTH: usize = 37;

    /// Write the flat layout into `out` (`WIDTH` values; `attitude_sample` as 0 or 1).
    pub fn write(&self, out: &mut [f64]) {
        let q = |q: &UnitQuaternion<f64>| [q.w, q.i, q.j, q.k];
        let v = |v: &Vector3<f64>| [v.x, v.y, v.z];
        let mut at = 0;
        let mut put = |xs: &[f64]| {
            out[at..at + xs.len()].copy_from_slice(xs);
            at += xs.len();
        };
        put(&[self.t]);
        put(&q(&self.q));
        put(&v(&self.gyro));
        put(&v(&self.alpha));
        put(&q(&self.q_d));
        put(&v(&self.omega_d));
        put(&q(&self.q_d_raw));
        put(&v(&self.position));
        put(&v(&self.velocity));
        put(&v(&self.position_sp));
        put(&v(&self.velocity_sp));
        put(&[
            self.yaw_sp,
            self.thrust_sp,
            f64::from(u8::from(self.attitude_sample)),
        ]);
    }

    /// Read the flat layout (`WIDTH` values) back.
    pub fn read(row: &[f64]) -> Self {
        let q = |i: usize| {
            UnitQuaternion::new_unchecked(Quaternion::new(
                row[i],
                row[i + 1],
                row[i + 2],
                row[i + 3],
            ))
        };
        let v = |i: usize| Vector3::new(row[i], row[i + 1], row[i + 2]);
        Self {
            t: row[0],
            q: q(1),
            gyro: v(5),
            alpha: v(8),
            q_d: q(11),
            omega_d: v(15),
            q_d_raw: q(18),
            position: v(22),
            velocity: v(25),
            position_sp: v(28),
            velocity_sp: v(31),
            yaw_sp: row[34],
            thrust_sp: row[35],
            attitude_sample: row[36] != 0.0,
        }
    }
}

/// The plant's true state at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthState {
    /// Time \[s\].
    pub t: f64,
    /// The state.
    pub state: PlantState,
}

impl TruthState {
    /// The flat layout: `(name, width)` of each field, in order.
    pub const FIELDS: [(&'static str, usize); 6] = [
        ("t", 1),
        ("q", 4),
        ("omega", 3),
        ("position", 3),
        ("velocity", 3),
        ("rotor_speed", 4),
    ];

    /// Values per vehicle in the flat layout.
    pub const WIDTH: usize = 18;

    /// Write the flat layout into `out` (`WIDTH` values).
    pub fn write(&self, out: &mut [f64]) {
        let s = &self.state;
        out[0] = self.t;
        out[1..5].copy_from_slice(&[s.q.w, s.q.i, s.q.j, s.q.k]);
        out[5..8].copy_from_slice(&[s.omega.x, s.omega.y, s.omega.z]);
        out[8..11].copy_from_slice(&[s.position.x, s.position.y, s.position.z]);
        out[11..14].copy_from_slice(&[s.velocity.x, s.velocity.y, s.velocity.z]);
        out[14..18].copy_from_slice(&s.rotor_speed);
    }
}

/// Whether the rows of `scenario`'s runs carry the quadrotor's translational part
/// ([`Row::vehicle`]): a quadrotor flying a trajectory.
pub fn has_vehicle_rows(scenario: &Scenario) -> bool {
    matches!(
        (&scenario.source, &scenario.plant),
        (SetpointSource::Position { .. }, Plant::Quadrotor(_))
    )
}

/// PX4's position loop with its measurement filter, as the engine holds it between ticks.
struct PositionLoop {
    controller: PositionController<f64>,
    trajectory: Trajectory,
    mixer: QuadXMixer<f64>,
    velocity_prev: Option<Vector3<f64>>,
    acceleration: Vector3<f64>,
    output: Option<PositionOutput<f64>>,
    setpoint: TrajectorySample,
}

/// Cut-off of the velocity-derivative low-pass of the position loop's D term [Hz] (PX4
/// `MPC_VELD_LP`).
const VELOCITY_DERIVATIVE_CUTOFF_HZ: f64 = 5.0;

impl PositionLoop {
    /// The position loop of a quadrotor scenario following a trajectory, else none.
    fn of(scenario: &Scenario) -> Result<Option<Self>, ConfigError> {
        let (
            SetpointSource::Position {
                trajectory,
                control,
            },
            Plant::Quadrotor(quad),
        ) = (&scenario.source, &scenario.plant)
        else {
            return Ok(None);
        };
        let period = SamplePeriod::new(scenario.timing.position_dt())?;
        Ok(Some(Self {
            controller: PositionController::new(*control, period)?,
            trajectory: *trajectory,
            mixer: quad.mixer().clone(),
            velocity_prev: None,
            acceleration: Vector3::zeros(),
            output: None,
            setpoint: trajectory.start(),
        }))
    }

    fn step(&mut self, p: Vector3<f64>, v: Vector3<f64>, t: f64, dt: f64) {
        if let Some(prev) = self.velocity_prev {
            let k = 1.0 - (-2.0 * std::f64::consts::PI * VELOCITY_DERIVATIVE_CUTOFF_HZ * dt).exp();
            self.acceleration += ((v - prev) / dt - self.acceleration) * k;
        }
        self.velocity_prev = Some(v);
        self.setpoint = self.trajectory.sample(t);
        let sp = PositionSetpoint {
            position_ned: self.setpoint.position,
            velocity_ff_ned: self.setpoint.velocity,
            acceleration_ff_ned: self.setpoint.acceleration,
            yaw: self.setpoint.yaw,
        };
        let meas = PositionMeasurement {
            position_ned: p,
            velocity_ned: v,
            acceleration_ned: self.acceleration,
        };
        self.output = Some(self.controller.step(&meas, &sp));
    }

    fn collective(&self) -> f64 {
        self.output.map_or(0.0, |o| o.collective_thrust)
    }

    fn attitude_setpoint(&self, fallback: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
        self.output.map_or(*fallback, |o| o.q_d)
    }
}

/// The attitude setpoint at t = 0 (the filter starts at rest there): the reference's
/// `q_d(0)`, or level at the trajectory's start yaw.
pub fn initial_attitude_setpoint(scenario: &Scenario) -> UnitQuaternion<f64> {
    match &scenario.source {
        SetpointSource::Attitude(r) => r.sample(0.0).q_d,
        SetpointSource::Position { trajectory, .. } => {
            hybrid_core::quat::from_euler_zyx(0.0, 0.0, trajectory.start().yaw)
        }
    }
}

fn scenario_hover(scenario: &Scenario) -> f64 {
    match &scenario.plant {
        Plant::Quadrotor(q) => q.params.hover_thrust(),
        _ => 0.0,
    }
}

fn zero_command(kind: CommandKind) -> Command {
    match kind {
        CommandKind::Rate => Command::Rate(Vector3::zeros()),
        CommandKind::Torque => Command::Torque(Vector3::zeros()),
        CommandKind::Moments => Command::Moments(Vector3::zeros()),
        CommandKind::MotorThrusts => Command::MotorThrusts([0.0; 4]),
    }
}

/// The commands of the last `d` rate-loop ticks: the plant acts on the oldest (a plant input
/// delay of `d` rate-loop samples; `d = 0` passes each command through).
#[derive(Debug, Clone)]
struct CommandDelay {
    line: std::collections::VecDeque<Command>,
}

impl CommandDelay {
    /// `samples` ticks of `initial` in the line.
    fn new(samples: u32, initial: Command) -> Self {
        let n = samples as usize;
        let mut line = std::collections::VecDeque::with_capacity(n + 1);
        line.extend(std::iter::repeat_n(initial, n));
        Self { line }
    }

    /// Push this tick's command, get the one the plant acts on now.
    fn push(&mut self, command: Command) -> Command {
        self.line.push_back(command);
        self.line.pop_front().unwrap_or(command)
    }
}

/// A torque law on a moment plant commands `tau / tau_max`: the physical ANT-X plant's
/// `tau_max`, or the quadrotor mixer's moment of a unit normalized moment (the plant or the
/// mixer clamps). (Validation refuses torque laws on the identified model, which has no
/// torque scale.)
pub(crate) fn adapt(command: &Command, plant: &Plant) -> Command {
    match (command, plant) {
        (Command::Torque(tau), Plant::AntxPhysical { torque_max, .. }) => {
            Command::Moments(tau.component_div(torque_max))
        }
        (Command::Torque(tau), Plant::Quadrotor(quad)) => {
            Command::Moments(tau.component_div(&quad.mixer().torque_max()))
        }
        _ => *command,
    }
}

/// The label of every controller of a scenario, in order.
pub fn labels(scenario: &Scenario) -> Vec<&str> {
    scenario
        .controllers
        .iter()
        .map(|c: &ControllerSetup| c.label.as_str())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flat_layouts_add_up_and_read_back() {
        assert_eq!(
            Observation::FIELDS.iter().map(|f| f.1).sum::<usize>(),
            Observation::WIDTH
        );
        assert_eq!(
            TruthState::FIELDS.iter().map(|f| f.1).sum::<usize>(),
            TruthState::WIDTH
        );
        let mut row = [0.0; Observation::WIDTH];
        for (i, x) in row.iter_mut().enumerate() {
            *x = i as f64;
        }
        row[36] = 1.0;
        let obs = Observation::read(&row);
        let mut back = [f64::NAN; Observation::WIDTH];
        obs.write(&mut back);
        assert_eq!(row, back);
    }

    const TWO_LAWS: &str = r#"
        name = "two"
        duration_s = 0.2
        [plant]
        kind = "antx_attitude"
        [reference]
        kind = "hold"
        attitude_euler_deg = [0, 0, 170]
        [[controllers]]
        kind = "baseline"
        [[controllers]]
        kind = "hybrid"
    "#;

    #[test]
    fn lockstep_runs_are_the_independent_runs_and_a_break_ends_each_at_its_last_row() {
        let scenario = Scenario::from_toml(TWO_LAWS).unwrap();
        let mut rows = [0u64; 2];
        let runs = run_lockstep(&scenario, &[0, 1], RunOptions::default(), &mut |r| {
            rows[r.controller] += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(rows, [200, 200]);
        assert_eq!(runs, run_all(&scenario).unwrap());
        // stopped at the first controller's row of step 5: it made step 5, the second did not
        let stopped = run_lockstep(&scenario, &[0, 1], RunOptions::default(), &mut |r| {
            if r.k == 5 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
        let t = |k| scenario.timing.time(k);
        assert_eq!(stopped[0].status, ExitStatus::Cancelled { t: t(5) });
        assert_eq!(stopped[1].status, ExitStatus::Cancelled { t: t(4) });
        assert_eq!(stopped[0].record.len(), 6);
        assert_eq!(stopped[1].record.len(), 5);
        assert_eq!(stopped[1].end_s(), stopped[1].record.t[4]);
    }

    #[test]
    fn torque_laws_drive_moment_plants_through_their_torque_scale() {
        let tau = Vector3::new(0.083, -0.166, 0.0235);
        let Command::Moments(u) = adapt(&Command::Torque(tau), &Plant::antx_physical()) else {
            panic!("moments")
        };
        assert!((u - Vector3::new(0.5, -1.0, 0.5)).norm() < 1e-12, "{u}");
        let quad = Plant::Quadrotor(
            crate::model::quadrotor::Quadrotor::new(
                crate::model::quadrotor::QuadrotorParams::antx(),
            )
            .unwrap_or_else(|| unreachable!("the ANT-X preset is valid")),
        );
        let Command::Moments(u) = adapt(&Command::Torque(tau), &quad) else {
            panic!("moments")
        };
        // The mixer's unit moment: sqrt(2) b T_max = 0.1663 N m (roll, pitch),
        // 2 (K_Q / K_T) T_max = 0.04704 N m (yaw).
        let scale = Vector3::new(
            0.08 * 2f64.sqrt() * 1.47,
            0.08 * 2f64.sqrt() * 1.47,
            0.04704,
        );
        assert!((u - tau.component_div(&scale)).norm() < 1e-12, "{u}");
        // Other commands pass unchanged.
        let m = Command::Moments(tau);
        assert_eq!(adapt(&m, &quad), m);
    }
}
