//! The messages of the timed topics: the static `/world` frame, then plant step by plant
//! step every controller's jumps, signal topics and 3D scene topics.

use crate::log::{Channels, Log, Schemas};
use crate::messages::{
    Attitude, Axes, Command, Discrete, FoxgloveQuaternion, FrameTransform, Jump, Logic, Pose,
    PoseInFrame, Rates, Time, Vec3, Vehicle,
};
use crate::{ATTITUDE_PLANT_SPACING_M, LogError, LogOptions};
use quad_sim::{Record, RunResult};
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
        if options.state_every == 0 {
            return Err(LogError::Options("state_every must be >= 1".into()));
        }
        if !(options.scene_hz.is_finite() && options.scene_hz > 0.0) {
            return Err(LogError::Options(format!(
                "scene_hz must be > 0 (got {})",
                options.scene_hz
            )));
        }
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
    /// Row index (plant step).
    k: usize,
    /// Log and publish time \[ns\].
    log_time: u64,
    /// The same time as the messages spell it.
    timestamp: Time,
    /// Simulated time of the row \[s\].
    t: f64,
}

/// The static frame `world` -> `ned`, once at t = 0: NED in a z-up world (x = East,
/// y = North, z = Up), a rotation of 180 deg about (1, 1, 0)/sqrt 2.
pub(crate) fn write_world_frame<W: Write + Seek>(
    log: &mut Log<'_, W>,
    channel: u16,
) -> Result<(), LogError> {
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

/// One controller's run as it is written: its record, its channels and how far through its
/// jumps the log is.
pub(crate) struct Track<'r> {
    run: &'r RunResult,
    channels: Channels,
    /// The child frame of `/L/tf`: `L/body`.
    body_frame: String,
    /// Where an attitude-only plant stands in the scene, NED \[m\]: controller `i` at
    /// `ATTITUDE_PLANT_SPACING_M * i` east of the origin.
    parked_at: [f64; 3],
    /// Jumps of `record.jumps` written so far.
    jumps_written: usize,
}

impl<'r> Track<'r> {
    /// Add the channels of every run, in order.
    pub(crate) fn add_all<W: Write + Seek>(
        log: &mut Log<'_, W>,
        schemas: &Schemas,
        runs: &'r [RunResult],
    ) -> Result<Vec<Self>, LogError> {
        runs.iter()
            .enumerate()
            .map(|(i, run)| {
                let has_position = !run.record.position.is_empty();
                let east = ATTITUDE_PLANT_SPACING_M * i as f64;
                Ok(Self {
                    run,
                    channels: Channels::add(log, schemas, &run.label, has_position)?,
                    body_frame: format!("{}/body", run.label),
                    parked_at: [0.0, east, 0.0],
                    jumps_written: 0,
                })
            })
            .collect()
    }

    fn record(&self) -> &'r Record {
        &self.run.record
    }

    /// Every plant step in time order: at step `k` each controller in turn writes its jumps
    /// up to `t_k`, then its signal topics and its scene topics when `every` says so.
    pub(crate) fn write_rows<W: Write + Seek>(
        tracks: &mut [Self],
        log: &mut Log<'_, W>,
        every: Decimation,
        plant_hz: u32,
    ) -> Result<(), LogError> {
        let rows = tracks.iter().map(|t| t.record().len()).max().unwrap_or(0);
        log.expect_rows((rows * tracks.len()) as u64);
        for k in 0..rows {
            let log_time = nanos(k as u64, plant_hz);
            for track in tracks.iter_mut() {
                log.next_row();
                if k < track.record().len() {
                    let step = Step {
                        k,
                        log_time,
                        timestamp: Time::from_nanos(log_time),
                        t: track.record().t[k],
                    };
                    track.write_step(log, &step, every)?;
                }
            }
        }
        Ok(())
    }

    fn write_step<W: Write + Seek>(
        &mut self,
        log: &mut Log<'_, W>,
        step: &Step,
        every: Decimation,
    ) -> Result<(), LogError> {
        self.write_jumps(log, step)?;
        let k = step.k as u64;
        if k.is_multiple_of(every.state_every) {
            self.write_signals(log, step)?;
        }
        if k.is_multiple_of(every.scene_every) {
            self.write_scene(log, step)?;
        }
        Ok(())
    }

    /// `/L/jump`: every jump not yet written at hybrid time `t <= t_k`, with the state of
    /// row `k` (attitude and rate do not jump).
    fn write_jumps<W: Write + Seek>(
        &mut self,
        log: &mut Log<'_, W>,
        step: &Step,
    ) -> Result<(), LogError> {
        let rec = self.record();
        while let Some(&(tj, j)) = rec.jumps.get(self.jumps_written) {
            if tj > step.t {
                break;
            }
            self.jumps_written += 1;
            log.message(self.channels.jump, step.log_time, &jump(rec, step, j))?;
        }
        Ok(())
    }

    /// The signal topics of row `k`: `/L/attitude`, `/L/rates`, `/L/command`, `/L/logic`
    /// and, for quadrotors, `/L/vehicle`.
    fn write_signals<W: Write + Seek>(
        &self,
        log: &mut Log<'_, W>,
        step: &Step,
    ) -> Result<(), LogError> {
        let (rec, ch, at) = (self.record(), self.channels, step.log_time);
        log.message(ch.attitude, at, &attitude(rec, step))?;
        log.message(ch.rates, at, &rates(rec, step))?;
        log.message(ch.command, at, &command(self.run, step))?;
        log.message(ch.logic, at, &logic(rec, step, self.jumps_written as u32))?;
        if let (true, Some(vehicle_channel)) = (step.k < rec.position.len(), ch.vehicle) {
            log.message(vehicle_channel, at, &vehicle(rec, step))?;
        }
        Ok(())
    }

    /// The 3D scene topics of row `k`, in `ned`: `/L/tf` (`ned` -> `L/body`), `/L/pose` (the
    /// vehicle) and `/L/setpoint` (`q_d` at the position setpoint).
    fn write_scene<W: Write + Seek>(
        &self,
        log: &mut Log<'_, W>,
        step: &Step,
    ) -> Result<(), LogError> {
        let (rec, ch, k) = (self.record(), self.channels, step.k);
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

fn command(run: &RunResult, step: &Step) -> Command {
    let (rec, k) = (&run.record, step.k);
    Command {
        timestamp: step.timestamp,
        t: step.t,
        kind: run.command_kind().name(),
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
