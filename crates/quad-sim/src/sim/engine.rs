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
//! 6. `x_(k+1)` = one plant step (RK4 or the exact exponential map) with the held command.
//!
//! Values flow forward; nothing holds a reference to another component. One seeded RNG per
//! run, re-seeded identically for every controller, so all controllers of a scenario see the
//! same noise realization (the draws do not depend on the state). Same scenario and seed,
//! same records, bit for bit.

use crate::control::controllers::{SimController, Tick};
use crate::model::plant::{Command, CommandKind, Plant, PlantState};
use crate::model::sensors::{Sensors, Truth, seeded_rng};
use crate::scenario::{ControllerKind, ControllerSetup, Scenario, SetpointSource};
use crate::setpoint::trajectory::{Trajectory, TrajectorySample};
use crate::sim::metrics::{Metrics, MetricsBuilder, Sample};
use crate::sim::record::{Record, Row, VehicleRow};
use hybrid_core::mixer::QuadXMixer;
use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::position::{
    PositionController, PositionMeasurement, PositionOutput, PositionSetpoint,
};
use hybrid_core::reference::{ReferenceFilter, ReferenceSample};
use hybrid_core::{ConfigError, Controller, Measurement, SamplePeriod};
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
#[derive(Debug, thiserror::Error)]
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
    /// Every signal.
    pub record: Record,
    /// The metrics of SPEC section 6.
    pub metrics: Metrics,
}

impl RunResult {
    /// Time of the last recorded row \[s\] (where a diverged or cancelled run stopped).
    pub fn end_s(&self) -> f64 {
        match self.status {
            ExitStatus::NonFinite { t } | ExitStatus::Cancelled { t } => t,
            ExitStatus::Completed => self.record.t.last().copied().unwrap_or(0.0),
        }
    }

    /// What the command column holds (`moments` when nothing was recorded).
    pub fn command_kind(&self) -> CommandKind {
        self.record.command_kind.unwrap_or(CommandKind::Moments)
    }
}

/// The indices of the controllers labelled `names`, in the order given, each once (all of
/// them, in scenario order, when `names` is empty). The error names the unknown label and
/// the scenario's labels.
pub fn select_controllers(scenario: &Scenario, names: &[String]) -> Result<Vec<usize>, String> {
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
                return Err(format!(
                    "{}: --controller {name}: no such controller (this scenario has: {})",
                    scenario.file.name,
                    labels.join(", ")
                ));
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
    let err = |source| SimError::Controller {
        label: setup.label.clone(),
        source,
    };
    let timing = scenario.timing;
    let mut controller = SimController::build(setup, &scenario.plant, &timing).map_err(err)?;
    let mut filter = match scenario.filter {
        Some(cfg) => {
            let mut f =
                ReferenceFilter::new(cfg, SamplePeriod::new(timing.rate_dt()).map_err(err)?)
                    .map_err(err)?;
            f.reset_to(initial_attitude_setpoint(scenario));
            Some(f)
        }
        None => None,
    };
    let position_dt = f64::from(timing.position_divider) / f64::from(timing.plant_hz);
    let mut position_loop = match (&scenario.source, &scenario.plant) {
        (
            SetpointSource::Position {
                trajectory,
                control,
            },
            Plant::Quadrotor(quad),
        ) => Some(PositionLoop {
            controller: PositionController::new(
                *control,
                SamplePeriod::new(position_dt).map_err(err)?,
            )
            .map_err(err)?,
            trajectory: *trajectory,
            mixer: quad.mixer().clone(),
            velocity_prev: None,
            acceleration: Vector3::zeros(),
            output: None,
            setpoint: trajectory.start(),
        }),
        _ => None,
    };
    let mut rng = seeded_rng(scenario.seed());
    let mut sensors = Sensors::new(scenario.sensors);
    let mut state: PlantState = scenario.initial;
    let dt = timing.dt();
    let rate_dt = timing.rate_dt();
    let rate_div = u64::from(timing.rate_divider);
    let att_div = u64::from(timing.attitude_divider);
    let pos_div = u64::from(timing.position_divider);
    let mut record = if options.record {
        Record::with_capacity(usize::try_from(timing.steps).unwrap_or(0))
    } else {
        Record::default()
    };
    let mut metrics = MetricsBuilder::new(timing.dt(), scenario.transient_s);
    let plant_input = scenario.plant.input();
    record.command_kind = Some(plant_input);

    let zero = Vector3::zeros();
    let mut setpoint = ReferenceSample::hold(initial_attitude_setpoint(scenario));
    let mut q_meas = state.q;
    let mut gyro = state.omega;
    let mut last = Tick {
        command: zero_command(plant_input),
        rate_sp: zero,
        q_e: UnitQuaternion::identity(),
        h: setup.h0,
        jumped: false,
        jumps: 0,
        fault: false,
    };
    // The quadrotor starts with its rotors at the hover speed: command hover thrust.
    let mut input_delay = CommandDelay::new(
        scenario.plant.input_delay_samples(),
        zero_command(plant_input),
    );
    let mut applied = zero_command(plant_input);
    let mut motor_cmd = position_loop
        .as_mut()
        .map(|p| p.mixer.mix(scenario_hover(scenario), &zero).motor_thrust_n)
        .unwrap_or([0.0; 4]);
    let mut status = ExitStatus::Completed;
    for k in 0..timing.steps {
        let t = timing.time(k);
        if k % PROGRESS_EVERY_STEPS == 0
            && k > 0
            && observer(Progress {
                steps_done: k,
                steps_total: timing.steps,
            })
            .is_break()
        {
            status = ExitStatus::Cancelled {
                t: timing.time(k - 1),
            };
            break;
        }
        sensors.push_truth(Truth {
            q: state.q,
            omega: state.omega,
            position: state.position,
            velocity: state.velocity,
        });
        let rate_tick = k % rate_div == 0;
        let attitude_tick = k % att_div == 0;
        if let Some(pl) = position_loop.as_mut().filter(|_| k % pos_div == 0) {
            let (p, v) = sensors.position(&mut rng);
            pl.step(p, v, t, position_dt);
        }
        if rate_tick {
            let raw = match (&scenario.source, &position_loop) {
                (SetpointSource::Attitude(reference), _) => reference.sample(t),
                (SetpointSource::Position { .. }, Some(pl)) => {
                    ReferenceSample::hold(pl.attitude_setpoint(&state.q))
                }
                (SetpointSource::Position { .. }, None) => setpoint,
            };
            setpoint = match filter.as_mut() {
                Some(f) => f.step(&raw.q_d),
                None => raw,
            };
        }
        if attitude_tick {
            q_meas = sensors.attitude(&setpoint.q_d, &mut rng).q;
        }
        if rate_tick {
            gyro = sensors.gyro(rate_dt, &mut rng);
            let meas = Measurement {
                q_wb: q_meas,
                omega_b: gyro,
                alpha_b: sensors.angular_acceleration(),
            };
            last.jumped = false;
            if let Some(tick) = controller.step(&meas, &setpoint, attitude_tick) {
                last = tick;
                last.command = adapt(&tick.command, &scenario.plant);
                if tick.jumped {
                    if options.record {
                        record.jumps.push((t, tick.jumps));
                    }
                    metrics.jump(t);
                }
                if tick.fault {
                    record.faults += 1;
                    metrics.fault();
                }
            }
            applied = input_delay.push(last.command);
            if let Some(pl) = position_loop.as_mut() {
                let collective = pl.collective();
                let mixed = pl.mixer.mix(collective, &last.command.vector());
                motor_cmd = mixed.motor_thrust_n;
                controller.report_mixer_saturation(mixed.saturation);
            }
        }
        let q_e = hybrid_core::quat::error_quaternion(&setpoint.q_d, &state.q);
        let att_err = hybrid_core::quat::rotation_angle(&q_e);
        let vehicle = position_loop.as_ref().map(|pl| VehicleRow {
            position: state.position,
            position_sp: pl.setpoint.position,
            velocity: state.velocity,
            thrust_sp: pl.collective(),
            motor_thrust: motor_cmd,
        });
        let command_vector = last.command.vector();
        metrics.push(&Sample {
            t,
            q: state.q,
            q_e,
            att_err,
            omega: state.omega,
            omega_d: setpoint.omega_d,
            command: command_vector,
            h: last.h.as_i8(),
            position: vehicle.map(|v| (v.position, v.position_sp)),
        });
        if options.record {
            record.push(&Row {
                t,
                q: state.q,
                q_meas,
                q_d: setpoint.q_d,
                q_e,
                att_err,
                q_e_meas: last.q_e,
                omega: state.omega,
                omega_meas: gyro,
                omega_d: setpoint.omega_d,
                rate_sp: last.rate_sp,
                command: command_vector,
                h: last.h.as_i8(),
                vehicle,
            });
        }
        let command = if position_loop.is_some() {
            Command::MotorThrusts(motor_cmd)
        } else {
            applied
        };
        let next = scenario.plant.step(&state, &command, dt);
        if !next.is_finite() {
            status = ExitStatus::NonFinite { t };
            break;
        }
        state = next;
    }
    if status == ExitStatus::Completed {
        // The end is reported; a break here changes nothing.
        let _ = observer(Progress {
            steps_done: timing.steps,
            steps_total: timing.steps,
        });
    }
    let metrics = metrics.finish();
    Ok(RunResult {
        label: setup.label.clone(),
        kind: setup.kind,
        seed: scenario.seed(),
        status,
        record,
        metrics,
    })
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
