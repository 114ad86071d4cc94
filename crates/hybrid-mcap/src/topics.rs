//! The messages of the timed topics: the static `/world` frame, then plant step by plant
//! step every controller's logic and jumps, its rate-loop tick, its attitude sample, its
//! true state and its 3D scene, each when it is made (or at the rate the options say).
//!
//! A row reaches the log as the engine's [`Row`]: as it is made (runs logged as they run),
//! or read back from a record ([`quad_sim::Record::row`], bit for bit the row it stored), so
//! both write the same bytes.

use crate::log::{Channels, Deferred, Log, Schemas, Setup};
use crate::messages::{
    AttitudeSample, Axes, Control, Discrete, FoxgloveQuaternion, FrameTransform, Jump, Logic, Pose,
    PoseInFrame, Quat, Time, Truth, Vec3,
};
use crate::{ATTITUDE_PLANT_SPACING_M, LogError, LogOptions};
use quad_sim::control::timing::Timing;
use quad_sim::hybrid_core::nalgebra::Vector3;
use quad_sim::sim::engine::StepRow;
use quad_sim::sim::record::{Row, from_wxyz, wxyz};
use quad_sim::{RunResult, Scenario};
use std::io::{Seek, Write};

/// When the timed topics are written \[plant steps\].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decimation {
    /// `/L/control`: every rate-loop tick (the scenario's rate divider).
    pub(crate) rate_every: u64,
    /// `/L/attitude_sample`: every attitude-sensor sample (the attitude divider).
    pub(crate) attitude_every: u64,
    /// `/L/truth`: `ceil(plant_hz / truth_hz)`, at least 1.
    pub(crate) truth_every: u64,
    /// The 3D scene topics (`tf`, `setpoint`): `ceil(plant_hz / scene_hz)`, at least 1.
    pub(crate) scene_every: u64,
}

impl Decimation {
    /// Check `options` and turn their rates into step counts on the schedule `timing`.
    pub(crate) fn new(options: &LogOptions, timing: &Timing) -> Result<Self, LogError> {
        options.check()?;
        let every = |hz: f64| (f64::from(timing.plant_hz) / hz).ceil().max(1.0) as u64;
        Ok(Self {
            rate_every: u64::from(timing.rate_divider.max(1)),
            attitude_every: u64::from(timing.attitude_divider.max(1)),
            truth_every: every(options.truth_hz),
            scene_every: every(options.scene_hz),
        })
    }

    /// The messages of one controller's run of `steps` plant steps: `/L/truth`'s, and the
    /// other timed topics' (`/L/control`, `/L/attitude_sample`, and `/L/tf` and
    /// `/L/setpoint` of the scene); the few points of `/L/logic` and `/L/jump` left out.
    pub(crate) fn messages_per_controller(&self, steps: u64) -> (u64, u64) {
        let ticks = |every: u64| steps.div_ceil(every);
        // the truth and the scene are also written at the last row
        let with_end =
            |every: u64| ticks(every) + u64::from(!(steps.max(1) - 1).is_multiple_of(every));
        (
            with_end(self.truth_every),
            ticks(self.rate_every) + ticks(self.attitude_every) + 2 * with_end(self.scene_every),
        )
    }
}

/// Plant step `k` in integer nanoseconds.
fn nanos(k: u64, plant_hz: u32) -> u64 {
    let ns = u128::from(k) * 1_000_000_000 / u128::from(plant_hz.max(1));
    u64::try_from(ns).unwrap_or(u64::MAX)
}

/// ZYX Euler angles \[deg\] of a stored quaternion (as [`Record::euler_at`] computes them).
fn euler_deg(q: &[f64; 4]) -> Axes {
    Axes::degrees(quad_sim::hybrid_core::quat::euler_zyx(&from_wxyz(q)).into())
}

/// One plant step of one controller.
struct Step {
    /// Plant step.
    step: u64,
    /// Log and publish time \[ns\].
    log_time: u64,
    /// The same time as the messages spell it.
    timestamp: Time,
    /// Simulated time of the row \[s\].
    t: f64,
}

/// The static frame `world` -> `ned`, once at t = 0: NED in a z-up world (x = East,
/// y = North, z = Up), a rotation of 180 deg about (1, 1, 0)/sqrt 2.
pub(crate) fn write_world_frame(log: &mut Log<'_>, channel: u16) -> Result<(), LogError> {
    let half = std::f64::consts::FRAC_1_SQRT_2;
    log.message(
        channel,
        0,
        &FrameTransform {
            timestamp: Time::from_nanos(0),
            parent_frame_id: "world",
            child_frame_id: "ned",
            translation: Vec3::from([0.0; 3]),
            rotation: FoxgloveQuaternion::from([0.0, half, half, 0.0]),
        },
    )
}

/// One controller's topics as they are written: its channels, its frames, the last point
/// of its logic written, how far through its jumps the log is, and the setpoint whose
/// Euler angles it last computed.
pub(crate) struct Track {
    channels: Channels,
    /// The child frame of `/L/tf`: `L/body`.
    body_frame: String,
    /// Where an attitude-only plant stands in the scene, NED \[m\]: controller `i` at
    /// `ATTITUDE_PLANT_SPACING_M * i` east of the origin.
    parked_at: [f64; 3],
    /// Jumps of the record in hand written so far.
    jumps_written: usize,
    /// Jumps written so far in all (the `j` of `/L/logic`).
    jumps_total: u32,
    /// The last point of `/L/logic` written: `(h, j)` and its log time \[ns\].
    logic: Option<(Discrete, u64)>,
    /// The last setpoint `q_d` of `/L/control` and its Euler angles (a setpoint is held
    /// for many ticks: its angles are computed once).
    euler_d: Option<([f64; 4], Axes)>,
}

impl Track {
    /// Add the channels of the controllers labelled `labels` of `scenario`, in order.
    pub(crate) fn add_all<W: Write + Seek>(
        setup: &mut Setup<W>,
        schemas: &Schemas,
        scenario: &Scenario,
        labels: &[&str],
    ) -> Result<Vec<Self>, LogError> {
        let u_kind = scenario.plant.input().name();
        labels
            .iter()
            .enumerate()
            .map(|(i, label)| {
                let east = ATTITUDE_PLANT_SPACING_M * i as f64;
                Ok(Self {
                    channels: Channels::add(setup, schemas, label, u_kind)?,
                    body_frame: format!("{label}/body"),
                    parked_at: [0.0, east, 0.0],
                    jumps_written: 0,
                    jumps_total: 0,
                    logic: None,
                    euler_d: None,
                })
            })
            .collect()
    }

    /// Every plant step of the recorded `runs` in time order: at step `k` each controller
    /// in turn writes its row's messages ([`Track::write_row`]).
    pub(crate) fn write_recorded(
        tracks: &mut [Self],
        runs: &[RunResult],
        log: &mut Log<'_>,
        every: Decimation,
        plant_hz: u32,
    ) -> Result<(), LogError> {
        let rows = runs.iter().map(|r| r.record.len()).max().unwrap_or(0);
        log.expect_rows((rows * tracks.len()) as u64);
        for k in 0..rows {
            for (track, run) in tracks.iter_mut().zip(runs) {
                log.next_row()?;
                let rec = &run.record;
                if let Some(row) = rec.row(k) {
                    let pending = rec.jumps.get(track.jumps_written..).unwrap_or(&[]);
                    let last = k + 1 == rec.len();
                    let written =
                        track.write_row(log, &row, pending, k as u64, last, every, plant_hz)?;
                    track.jumps_written += written;
                }
            }
        }
        Ok(())
    }

    /// The row `r` as a run makes it (with the jump of that step, if any, and whether it is
    /// the run's last): the same messages [`Track::write_recorded`] writes for that row of
    /// a record.
    pub(crate) fn write_live(
        &mut self,
        log: &mut Log<'_>,
        r: &StepRow<'_>,
        every: Decimation,
        plant_hz: u32,
    ) -> Result<(), LogError> {
        log.next_row()?;
        self.write_row(log, r.row, r.jump.as_slice(), r.k, r.last, every, plant_hz)
            .map(|_| ())
    }

    /// The row of plant step `step`, the jumps not yet written `pending` (those up to the
    /// row's time are written): the logic and the jumps, then whichever of `/L/control`,
    /// `/L/attitude_sample`, `/L/truth` and the scene are due. The run's `last` row (its
    /// last step, or the one at which it diverged) also ends the logic's arc and has the
    /// truth and the scene whatever their rates. Returns the jumps written.
    #[allow(clippy::too_many_arguments)]
    fn write_row(
        &mut self,
        log: &mut Log<'_>,
        row: &Row,
        pending: &[(f64, u32)],
        step: u64,
        last: bool,
        every: Decimation,
        plant_hz: u32,
    ) -> Result<usize, LogError> {
        let log_time = nanos(step, plant_hz);
        let step = Step {
            step,
            log_time,
            timestamp: Time::from_nanos(log_time),
            t: row.t,
        };
        let jumps = self.write_logic(log, row, pending, &step, last)?;
        let due = |n: u64| step.step.is_multiple_of(n);
        if due(every.rate_every) {
            let control = self.control(row, &step);
            log.deferred(self.channels.control, log_time, Deferred::Control(control))?;
        }
        if due(every.attitude_every) {
            let sample = AttitudeSample {
                timestamp: step.timestamp,
                t: step.t,
                q_meas: wxyz(&row.q_meas).into(),
            };
            let sample = Deferred::AttitudeSample(sample);
            log.deferred(self.channels.attitude_sample, log_time, sample)?;
        }
        if due(every.truth_every) || last {
            let truth = Deferred::Truth(truth(row, &step));
            log.deferred(self.channels.truth, log_time, truth)?;
        }
        if due(every.scene_every) || last {
            self.write_scene(log, row, &step)?;
        }
        Ok(jumps)
    }

    /// `/L/logic` and `/L/jump` at this row: the first point of the arc (at the first row),
    /// then for every jump of `pending` at hybrid time `t <= t_k` the point before it, its
    /// `/L/jump` message and the point after it, and the end point at the run's `last` row
    /// (its last plant step, or the step at which it diverged). A change of `h` without a jump (an external law's) is drawn as a jump of the
    /// arc without a `/L/jump` message. Returns the jumps written.
    fn write_logic(
        &mut self,
        log: &mut Log<'_>,
        row: &Row,
        pending: &[(f64, u32)],
        step: &Step,
        last: bool,
    ) -> Result<usize, LogError> {
        let h = row.h;
        let due = pending.iter().take_while(|&&(tj, _)| tj <= step.t).count();
        if self.logic.is_none() && due == 0 {
            self.logic_point(log, step, h)?;
        }
        for &(_, j) in &pending[..due] {
            self.logic_point(log, step, -h)?;
            self.jumps_total += 1;
            log.message(self.channels.jump, step.log_time, &jump(row, step, j))?;
            self.logic_point(log, step, h)?;
        }
        if let Some((last, _)) = self.logic.filter(|(d, _)| d.h != h) {
            self.logic_point(log, step, last.h)?;
            self.logic_point(log, step, h)?;
        }
        if last {
            self.logic_point(log, step, h)?;
        }
        Ok(due)
    }

    /// The point `(h, jumps so far)` of `/L/logic` at `step`, unless it is the last one
    /// written.
    fn logic_point(&mut self, log: &mut Log<'_>, step: &Step, h: i8) -> Result<(), LogError> {
        let point = Discrete {
            h,
            j: self.jumps_total,
        };
        if self.logic == Some((point, step.log_time)) {
            return Ok(());
        }
        self.logic = Some((point, step.log_time));
        log.message(
            self.channels.logic,
            step.log_time,
            &Logic {
                timestamp: step.timestamp,
                t: step.t,
                h,
                j: point.j,
            },
        )
    }

    /// `/L/control` at this row.
    fn control(&mut self, row: &Row, step: &Step) -> Control {
        let q_d = wxyz(&row.q_d);
        let euler_d_deg = match self.euler_d {
            Some((q, e)) if q == q_d => e,
            _ => {
                let e = euler_deg(&q_d);
                self.euler_d = Some((q_d, e));
                e
            }
        };
        let q_e_meas = wxyz(&row.q_e_meas);
        let vehicle = row.vehicle;
        Control {
            timestamp: step.timestamp,
            t: step.t,
            omega_meas: vec3(row.omega_meas),
            q_d: q_d.into(),
            euler_d_deg,
            omega_d: vec3(row.omega_d),
            q_e_meas: q_e_meas.into(),
            h_eta_meas: f64::from(row.h) * q_e_meas[0],
            rate_sp: vec3(row.rate_sp),
            u: Axes::from_array(row.command.into()),
            thrust_sp: vehicle.map(|v| v.thrust_sp),
            motor_thrust_n: vehicle.map(|v| v.motor_thrust),
        }
    }

    /// The 3D scene topics of this row, in `ned`: `/L/tf` (`ned` -> `L/body`, the vehicle)
    /// and `/L/setpoint` (`q_d` at the position setpoint).
    fn write_scene(&self, log: &mut Log<'_>, row: &Row, step: &Step) -> Result<(), LogError> {
        let (position, position_sp) = row.vehicle.map_or((self.parked_at, self.parked_at), |v| {
            (v.position.into(), v.position_sp.into())
        });
        log.message(
            self.channels.tf,
            step.log_time,
            &FrameTransform {
                timestamp: step.timestamp,
                parent_frame_id: "ned",
                child_frame_id: &self.body_frame,
                translation: position.into(),
                rotation: wxyz(&row.q).into(),
            },
        )?;
        log.message(
            self.channels.setpoint,
            step.log_time,
            &PoseInFrame {
                timestamp: step.timestamp,
                frame_id: "ned",
                pose: Pose {
                    position: position_sp.into(),
                    orientation: wxyz(&row.q_d).into(),
                },
            },
        )
    }
}

/// The jump to jump count `j` (after it), at this row; `h` after the jump is the row's.
fn jump(row: &Row, step: &Step, j: u32) -> Jump {
    let h = row.h;
    Jump {
        timestamp: step.timestamp,
        t: step.t,
        j,
        before: Discrete {
            h: -h,
            j: j.saturating_sub(1),
        },
        after: Discrete { h, j },
        eta_meas: row.q_e_meas.w,
        eta: row.q_e.w,
        q: wxyz(&row.q).into(),
        omega: vec3(row.omega),
    }
}

/// `/L/truth` at this row.
fn truth(row: &Row, step: &Step) -> Truth {
    let q: Quat = wxyz(&row.q).into();
    let vehicle = row.vehicle;
    Truth {
        timestamp: step.timestamp,
        t: step.t,
        q,
        euler_deg: euler_deg(&wxyz(&row.q)),
        omega: vec3(row.omega),
        q_e: wxyz(&row.q_e).into(),
        att_err_deg: row.att_err.to_degrees(),
        position: vehicle.map(|v| vec3(v.position)),
        velocity: vehicle.map(|v| vec3(v.velocity)),
        position_sp: vehicle.map(|v| vec3(v.position_sp)),
        pos_err_m: vehicle.map(|v| {
            let (p, sp): ([f64; 3], [f64; 3]) = (v.position.into(), v.position_sp.into());
            ((p[0] - sp[0]).powi(2) + (p[1] - sp[1]).powi(2) + (p[2] - sp[2]).powi(2)).sqrt()
        }),
    }
}

/// A vector as the messages hold it.
fn vec3(v: Vector3<f64>) -> Vec3 {
    <[f64; 3]>::from(v).into()
}
