//! What of ours runs inside an external controller, and the check of its commands.
//!
//! An external controller ([`ControllerKind::External`](super::registry::ControllerKind))
//! hands in one command per vehicle per rate-loop tick at its [`ExternalLevel`]:
//!
//! | level | values | units, frame | inside (ours) | range checked |
//! |---|---|---|---|---|
//! | `moments` | `u_roll, u_pitch, u_yaw` | normalized, FRD | nothing (quadrotor: the position loop's collective and the mixer) | each in `[-1, 1]` |
//! | `rates` | `p, q, r, thrust` | rad/s FRD; collective normalized | PX4's rate PID (the cascade keys' `rate_*`), the mixer | `abs(rate) <= 100` rad/s; thrust in `[0, 1]` (of `4 T_max`, PX4's convention) on the quadrotor (ignored elsewhere) |
//! | `attitude` | `w, x, y, z, thrust` | body -> NED; collective normalized | the cascade: PX4's baseline, or the hybrid with `delta` | norm in `[0.9, 1.1]` (normalized here); thrust as above |
//! | `motors` | `T1, T2, T3, T4` | N, PX4 numbering | nothing (full quadrotor only) | each in `[0, T_max]` |
//!
//! On a kinematic plant (rate input) level `rates` passes its rates through and level
//! `attitude` runs the attitude law alone. The thrust of levels `rates` and `attitude`
//! replaces the position loop's collective on the quadrotor (the user flies the position
//! too); the attitude plants ignore it. Level `moments` keeps the position loop, like the
//! built-in laws.

use crate::control::controllers::Tick;
use crate::control::registry::{ExternalConfig, ExternalLevel};
use crate::model::plant::{Command, Plant};
use hybrid_core::attitude::AttitudeLawState;
use hybrid_core::cascade::CascadeState;
use hybrid_core::mixer::QuadXMixer;
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::rate::RatePid;
use hybrid_core::{
    AttitudeLaw, AttitudeSetpoint, Cascade, ConfigError, Controller, LogicVar, Measurement,
    SamplePeriod, Saturation,
};

/// The largest body-rate setpoint level `rates` takes \[rad/s\] (about 5,700 deg/s; beyond
/// it a command is a bug, not a manoeuvre).
pub const MAX_RATE_SETPOINT_RAD_S: f64 = 100.0;

/// How far from unit norm an attitude setpoint may be before it is refused (it is
/// normalized within).
pub const QUATERNION_NORM_TOLERANCE: f64 = 0.1;

/// A command value that is not acceptable: the value's name and why.
#[derive(Debug, Clone, PartialEq)]
pub struct BadCommand {
    /// The value's name ([`ExternalLevel::fields`]).
    pub field: &'static str,
    /// What is wrong, with the value.
    pub reason: String,
}

/// The inner loop of an external controller, as the engine holds it.
#[derive(Debug, Clone)]
pub struct ExternalInner {
    level: ExternalLevel,
    h0: LogicVar,
    inner: Inner,
    /// Quadrotor: the largest motor thrust `T_max` \[N\] (the collective is normalized to
    /// `[0, 1]`).
    limits: Option<f64>,
}

#[derive(Debug, Clone)]
enum Inner {
    None,
    /// Level `motors`: the mixer, to report the normalized moments the thrusts produce.
    Motors(Box<QuadXMixer<f64>>),
    RatePid(RatePid<f64>),
    Cascade(Box<Cascade<f64>>),
    AttitudeOnly(AttitudeLaw<f64>),
}

/// What an external command does this tick beyond the [`Tick`]: the collective thrust
/// (normalized, `[0, 1]`) that replaces the position loop's, or the motor thrusts \[N\]
/// that replace the mixer's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Override {
    /// Nothing replaced.
    None,
    /// The normalized collective thrust.
    Collective(f64),
    /// The motor thrusts \[N\].
    Motors([f64; 4]),
}

impl ExternalInner {
    /// The inner loop of `config` on `plant`, the rate loop every `rate_dt` \[s\], the
    /// attitude law every `attitude_dt`.
    pub fn build(
        config: &ExternalConfig,
        h0: LogicVar,
        plant: &Plant,
        rate_dt: f64,
        attitude_dt: f64,
    ) -> Result<Self, ConfigError> {
        let kinematic = matches!(plant, Plant::Kinematic);
        let inner = match (config.level, plant) {
            (ExternalLevel::Motors, Plant::Quadrotor(q)) => {
                Inner::Motors(Box::new(q.mixer().clone()))
            }
            _ => Inner::None,
        };
        let inner = match config.level {
            ExternalLevel::Moments | ExternalLevel::Motors => inner,
            ExternalLevel::Rates if kinematic => Inner::None,
            ExternalLevel::Rates => Inner::RatePid(RatePid::new(
                config.inner.rate,
                SamplePeriod::new(rate_dt)?,
            )?),
            ExternalLevel::Attitude if kinematic => {
                let mut law =
                    AttitudeLaw::new(config.inner.attitude, SamplePeriod::new(attitude_dt)?)?;
                law.reset(AttitudeLawState::new(h0));
                Inner::AttitudeOnly(law)
            }
            ExternalLevel::Attitude => {
                let mut cascade = Cascade::new(config.inner, SamplePeriod::new(rate_dt)?)?;
                cascade.reset(CascadeState::new(h0));
                Inner::Cascade(Box::new(cascade))
            }
        };
        let limits = match plant {
            Plant::Quadrotor(q) => Some(q.mixer().config().thrust_max_n),
            _ => None,
        };
        Ok(Self {
            level: config.level,
            h0,
            inner,
            limits,
        })
    }

    /// The level.
    pub fn level(&self) -> ExternalLevel {
        self.level
    }

    /// Check one vehicle's command (`level.width()` values): the first bad value and why.
    pub fn check(&self, command: &[f64]) -> Result<(), BadCommand> {
        let fields = self.level.fields();
        if command.len() != fields.len() {
            return Err(BadCommand {
                field: "command",
                reason: format!(
                    "{} values, level `{}` takes {} ({})",
                    command.len(),
                    self.level,
                    fields.len(),
                    fields.join(", ")
                ),
            });
        }
        if let Some(i) = command.iter().position(|x| !x.is_finite()) {
            return Err(BadCommand {
                field: fields[i],
                reason: format!("is {} (must be finite)", command[i]),
            });
        }
        let range = |i: usize, lo: f64, hi: f64| -> Result<(), BadCommand> {
            if (lo..=hi).contains(&command[i]) {
                Ok(())
            } else {
                Err(BadCommand {
                    field: fields[i],
                    reason: format!("is {}, outside [{lo}, {hi}]", command[i]),
                })
            }
        };
        let thrust = |i: usize| match self.limits {
            Some(_) => range(i, 0.0, 1.0),
            None => Ok(()),
        };
        match self.level {
            ExternalLevel::Moments => (0..3).try_for_each(|i| range(i, -1.0, 1.0)),
            ExternalLevel::Rates => {
                (0..3).try_for_each(|i| {
                    range(i, -MAX_RATE_SETPOINT_RAD_S, MAX_RATE_SETPOINT_RAD_S)
                })?;
                thrust(3)
            }
            ExternalLevel::Attitude => {
                let norm = command[..4].iter().map(|x| x * x).sum::<f64>().sqrt();
                if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                    return Err(BadCommand {
                        field: "q_w",
                        reason: format!(
                            "the attitude setpoint [q_w, q_x, q_y, q_z] has norm {norm}, \
                             not within {QUATERNION_NORM_TOLERANCE} of 1"
                        ),
                    });
                }
                thrust(4)
            }
            ExternalLevel::Motors => {
                let t_max = self.limits.unwrap_or(f64::INFINITY);
                (0..4).try_for_each(|i| range(i, 0.0, t_max))
            }
        }
    }

    /// One rate-loop tick with a checked `command`; `q_d` is the scenario's attitude
    /// setpoint (what `q_e` is reported against at the levels without an inner cascade).
    pub fn step(
        &mut self,
        meas: &Measurement<f64>,
        q_d: &UnitQuaternion<f64>,
        attitude_tick: bool,
        command: &[f64],
    ) -> Option<(Tick, Override)> {
        let tick = |command: Command, rate_sp: Vector3<f64>, h0: LogicVar| Tick {
            command,
            rate_sp,
            q_e: hybrid_core::quat::error_quaternion(q_d, &meas.q_wb),
            h: h0,
            jumped: false,
            jumps: 0,
            fault: false,
        };
        let v3 = |i: usize| Vector3::new(command[i], command[i + 1], command[i + 2]);
        let collective = |i: usize| match self.limits {
            Some(_) => Override::Collective(command[i]),
            None => Override::None,
        };
        match (&mut self.inner, self.level) {
            (Inner::None, ExternalLevel::Moments) => Some((
                tick(Command::Moments(v3(0)), Vector3::zeros(), self.h0),
                Override::None,
            )),
            (Inner::None, ExternalLevel::Rates) => {
                Some((tick(Command::Rate(v3(0)), v3(0), self.h0), Override::None))
            }
            (inner @ (Inner::None | Inner::Motors(_)), _) => {
                let motors = [command[0], command[1], command[2], command[3]];
                // What the metrics and logs see: the normalized moments the thrusts produce.
                let moments = match inner {
                    Inner::Motors(mixer) => {
                        let (_, m) = mixer.wrench(&motors);
                        m.component_div(&mixer.torque_max())
                    }
                    _ => Vector3::zeros(),
                };
                Some((
                    tick(Command::Moments(moments), Vector3::zeros(), self.h0),
                    Override::Motors(motors),
                ))
            }
            (Inner::RatePid(pid), _) => {
                let rate_sp = v3(0);
                let o = pid.update(&meas.omega_b, &rate_sp, &meas.alpha_b, false);
                let saturation = Saturation::of_clamp(&o.torque, 1.0);
                pid.set_saturation(saturation);
                let moments = o.torque.map(|u| u.clamp(-1.0, 1.0));
                let mut t = tick(Command::Moments(moments), rate_sp, self.h0);
                t.fault = o.fault.any();
                Some((t, collective(3)))
            }
            (Inner::Cascade(c), _) => {
                let sp = AttitudeSetpoint::hold(setpoint_quaternion(command));
                let o = c.step(meas, &sp);
                Some((
                    Tick {
                        command: Command::Moments(o.moments),
                        rate_sp: o.rate_sp_b,
                        q_e: o.q_e,
                        h: o.h,
                        jumped: o.jumped,
                        jumps: o.jumps,
                        fault: o.fault.any(),
                    },
                    collective(4),
                ))
            }
            (Inner::AttitudeOnly(law), _) => {
                if !attitude_tick {
                    return None;
                }
                let sp = AttitudeSetpoint::hold(setpoint_quaternion(command));
                let o = law.step(&meas.q_wb, &sp);
                Some((
                    Tick {
                        command: Command::Rate(o.rate_sp_b),
                        rate_sp: o.rate_sp_b,
                        q_e: o.q_e,
                        h: o.h,
                        jumped: o.jumped,
                        jumps: o.jumps,
                        fault: o.fault.any(),
                    },
                    Override::None,
                ))
            }
        }
    }

    /// Report the mixer's saturation after a tick (the inner rate PID's anti-windup).
    pub fn report_mixer_saturation(&mut self, saturation: Saturation) {
        match &mut self.inner {
            Inner::RatePid(pid) => {
                let merged = pid.state().saturation.union(saturation);
                pid.set_saturation(merged);
            }
            Inner::Cascade(c) => c.set_mixer_saturation(saturation),
            Inner::None | Inner::Motors(_) | Inner::AttitudeOnly(_) => {}
        }
    }
}

/// The attitude setpoint of a checked level-`attitude` command, normalized.
fn setpoint_quaternion(command: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(
        command[0], command[1], command[2], command[3],
    ))
}
