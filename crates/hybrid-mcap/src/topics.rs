//! The messages of the timed topics: the static `/world` frame, then plant step by plant
//! step every controller's jumps, signal topics and 3D scene topics.

use crate::log::{Channels, Log, Schemas, Setup};
use crate::messages::{
    Attitude, Axes, Command, Discrete, FoxgloveQuaternion, FrameTransform, Jump, Logic, Pose,
    PoseInFrame, Rates, Time, Vec3, Vehicle,
};
use crate::{ATTITUDE_PLANT_SPACING_M, LogError, LogOptions};
use quad_sim::sim::engine::has_vehicle_rows;
use quad_sim::sim::record::Row;
use quad_sim::{Record, RunResult, Scenario};
use std::io::{Seek, Write};

/// How often the per-row topics are written \[plant steps\].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Decimation {
    /// The signal topics (`attitude`, `rates`, `command`, `logic`, `vehicle`).
    pub(crate) state_every: u64,
    /// The 3D scene topics (`tf`, `pose`, `setpoint`): `ceil(plant_hz / scene_hz)`, at least 1.
    pub(crate) scene_every: u64,
}

impl Decimation {
    /// Check `options` and turn their rates into step counts at `plant_hz` \[Hz\].
    pub(crate) fn new(options: &LogOptions, plant_hz: u32) -> Result<Self, LogError> {
        options.check()?;
        Ok(Self {
            state_every: options.state_every,
            scene_every: (f64::from(plant_hz) / options.scene_hz).ceil().max(1.0) as u64,
        })
    }
}

/// Plant step `k` in integer nanoseconds.
fn nanos(k: u64, plant_hz: u32) -> u64 {
    let ns = u128::from(k) * 1_000_000_000 / u128::from(plant_hz.max(1));
    u64::try_from(ns).unwrap_or(u64::MAX)
}

/// One plant step of one record.
struct Step {
    /// Row index in the record.
    k: usize,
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

/// One controller's topics as they are written: its channels, its frames and how far
/// through its jumps the log is; for a run logged as it runs, the one row in hand.
pub(crate) struct Track {
    channels: Channels,
    /// What `u` holds (`Command::kind`).
    command_kind: &'static str,
    /// The child frame of `/L/tf`: `L/body`.
    body_frame: String,
    /// Where an attitude-only plant stands in the scene, NED \[m\]: controller `i` at
    /// `ATTITUDE_PLANT_SPACING_M * i` east of the origin.
    parked_at: [f64; 3],
    /// Jumps of the record in hand written so far.
    jumps_written: usize,
    /// Jumps written so far in all (the `j` of `/L/logic`).
    jumps_total: u32,
    /// The row being written, when rows arrive one by one.
    scratch: Record,
}

impl Track {
    /// Add the channels of the controllers labelled `labels` of `scenario`, in order.
    pub(crate) fn add_all<W: Write + Seek>(
        setup: &mut Setup<W>,
        schemas: &Schemas,
        scenario: &Scenario,
        labels: &[&str],
    ) -> Result<Vec<Self>, LogError> {
        let vehicle = has_vehicle_rows(scenario);
        labels
            .iter()
            .enumerate()
            .map(|(i, label)| {
                let east = ATTITUDE_PLANT_SPACING_M * i as f64;
                Ok(Self {
                    channels: Channels::add(setup, schemas, label, vehicle)?,
                    command_kind: scenario.plant.input().name(),
                    body_frame: format!("{label}/body"),
                    parked_at: [0.0, east, 0.0],
                    jumps_written: 0,
                    jumps_total: 0,
                    scratch: Record::default(),
                })
            })
            .collect()
    }

    /// Every plant step of the recorded `runs` in time order: at step `k` each controller
    /// in turn writes its jumps up to `t_k`, then its signal topics and its scene topics
    /// when `every` says so.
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
                log.next_row();
                if k < run.record.len() {
                    track.write_row(log, &run.record, k, k as u64, every, plant_hz)?;
                }
            }
        }
        Ok(())
    }

    /// The row of plant step `k` as a run makes it (with the jump of that step, if any):
    /// the same messages [`Track::write_recorded`] writes for that row of a record.
    pub(crate) fn write_live(
        &mut self,
        log: &mut Log<'_>,
        k: u64,
        row: &Row,
        jump: Option<(f64, u32)>,
        every: Decimation,
        plant_hz: u32,
    ) -> Result<(), LogError> {
        log.next_row();
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.push(row);
        scratch.jumps.extend(jump);
        let written = self.write_row(log, &scratch, 0, k, every, plant_hz);
        scratch.clear_rows();
        self.scratch = scratch;
        self.jumps_written = 0;
        written
    }

    /// Row `index` of `rec`, plant step `step`.
    fn write_row(
        &mut self,
        log: &mut Log<'_>,
        rec: &Record,
        index: usize,
        step: u64,
        every: Decimation,
        plant_hz: u32,
    ) -> Result<(), LogError> {
        let log_time = nanos(step, plant_hz);
        let step = Step {
            k: index,
            step,
            log_time,
            timestamp: Time::from_nanos(log_time),
            t: rec.t[index],
        };
        self.write_jumps(log, rec, &step)?;
        if step.step.is_multiple_of(every.state_every) {
            self.write_signals(log, rec, &step)?;
        }
        if step.step.is_multiple_of(every.scene_every) {
            self.write_scene(log, rec, &step)?;
        }
        Ok(())
    }

    /// `/L/jump`: every jump not yet written at hybrid time `t <= t_k`, with the state of
    /// row `k` (attitude and rate do not jump).
    fn write_jumps(
        &mut self,
        log: &mut Log<'_>,
        rec: &Record,
        step: &Step,
    ) -> Result<(), LogError> {
        while let Some(&(tj, j)) = rec.jumps.get(self.jumps_written) {
            if tj > step.t {
                break;
            }
            self.jumps_written += 1;
            self.jumps_total += 1;
            log.message(self.channels.jump, step.log_time, &jump(rec, step, j))?;
        }
        Ok(())
    }

    /// The signal topics of row `k`: `/L/attitude`, `/L/rates`, `/L/command`, `/L/logic`
    /// and, for quadrotors, `/L/vehicle`.
    fn write_signals(&self, log: &mut Log<'_>, rec: &Record, step: &Step) -> Result<(), LogError> {
        let (ch, at) = (self.channels, step.log_time);
        log.message(ch.attitude, at, &attitude(rec, step))?;
        log.message(ch.rates, at, &rates(rec, step))?;
        log.message(ch.command, at, &command(rec, step, self.command_kind))?;
        log.message(ch.logic, at, &logic(rec, step, self.jumps_total))?;
        if let (true, Some(vehicle_channel)) = (step.k < rec.position.len(), ch.vehicle) {
            log.message(vehicle_channel, at, &vehicle(rec, step))?;
        }
        Ok(())
    }

    /// The 3D scene topics of row `k`, in `ned`: `/L/tf` (`ned` -> `L/body`), `/L/pose` (the
    /// vehicle) and `/L/setpoint` (`q_d` at the position setpoint).
    fn write_scene(&self, log: &mut Log<'_>, rec: &Record, step: &Step) -> Result<(), LogError> {
        let (ch, k) = (self.channels, step.k);
        let (position, position_sp) = if k < rec.position.len() {
            (rec.position[k], rec.position_sp[k])
        } else {
            (self.parked_at, self.parked_at)
        };
        log.message(
            ch.tf,
            step.log_time,
            &FrameTransform {
                timestamp: step.timestamp,
                parent_frame_id: "ned",
                child_frame_id: &self.body_frame,
                translation: position.into(),
                rotation: rec.q[k].into(),
            },
        )?;
        log.message(
            ch.pose,
            step.log_time,
            &pose_in_ned(step, position, rec.q[k]),
        )?;
        log.message(
            ch.setpoint,
            step.log_time,
            &pose_in_ned(step, position_sp, rec.q_d[k]),
        )
    }
}

/// The jump to jump count `j` (after it), at row `step.k`; `h` after the jump is the row's.
fn jump(rec: &Record, step: &Step, j: u32) -> Jump {
    let (k, h) = (step.k, rec.h[step.k]);
    Jump {
        timestamp: step.timestamp,
        t: step.t,
        j,
        before: Discrete {
            h: -h,
            j: j.saturating_sub(1),
        },
        after: Discrete { h, j },
        eta_meas: rec.q_e_meas[k][0],
        eta: rec.q_e[k][0],
        q: rec.q[k].into(),
        omega: rec.omega[k].into(),
    }
}

fn attitude(rec: &Record, step: &Step) -> Attitude {
    let k = step.k;
    Attitude {
        timestamp: step.timestamp,
        t: step.t,
        q: rec.q[k].into(),
        q_meas: rec.q_meas[k].into(),
        q_d: rec.q_d[k].into(),
        q_e: rec.q_e[k].into(),
        q_e_meas: rec.q_e_meas[k].into(),
        euler_deg: Axes::degrees(rec.euler_at(k)),
        euler_d_deg: Axes::degrees(rec.euler_d_at(k)),
        att_err_deg: rec.att_err[k].to_degrees(),
    }
}

fn rates(rec: &Record, step: &Step) -> Rates {
    let k = step.k;
    Rates {
        timestamp: step.timestamp,
        t: step.t,
        omega: rec.omega[k].into(),
        omega_meas: rec.omega_meas[k].into(),
        omega_d: rec.omega_d[k].into(),
        rate_sp: rec.rate_sp[k].into(),
    }
}

fn command(rec: &Record, step: &Step, kind: &'static str) -> Command {
    let k = step.k;
    Command {
        timestamp: step.timestamp,
        t: step.t,
        kind,
        u: Axes::from_array(rec.command[k]),
        thrust_sp: rec.thrust_sp.get(k).copied(),
        motor_thrust_n: rec.motor_thrust.get(k).copied(),
    }
}

/// The logic at row `step.k`, `j` jumps written so far.
fn logic(rec: &Record, step: &Step, j: u32) -> Logic {
    let (k, h) = (step.k, rec.h[step.k]);
    let eta_meas = rec.q_e_meas[k][0];
    Logic {
        timestamp: step.timestamp,
        t: step.t,
        h,
        j,
        eta_meas,
        eta: rec.q_e[k][0],
        h_eta_meas: f64::from(h) * eta_meas,
    }
}

fn vehicle(rec: &Record, step: &Step) -> Vehicle {
    let k = step.k;
    let p = rec.position[k];
    let sp = rec.position_sp[k];
    let err = ((p[0] - sp[0]).powi(2) + (p[1] - sp[1]).powi(2) + (p[2] - sp[2]).powi(2)).sqrt();
    Vehicle {
        timestamp: step.timestamp,
        t: step.t,
        position: p.into(),
        position_sp: sp.into(),
        velocity: rec.velocity[k].into(),
        pos_err_m: err,
    }
}

/// A pose in `ned`: `position` NED \[m\], `orientation` body -> NED `[w, x, y, z]`.
fn pose_in_ned(step: &Step, position: [f64; 3], orientation: [f64; 4]) -> PoseInFrame<'static> {
    PoseInFrame {
        timestamp: step.timestamp,
        frame_id: "ned",
        pose: Pose {
            position: position.into(),
            orientation: orientation.into(),
        },
    }
}
