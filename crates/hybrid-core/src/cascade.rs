//! The cascades: attitude P law (with a sign rule) -> PX4 rate PID -> moments saturated to
//! +-1, the saturation fed back to the next integrator update.
//!
//! | cascade | sign rule | thesis |
//! |---|---|---|
//! | baseline | [`SignRule::Px4Canonical`] | 1.4.3, (1.34) |
//! | hybrid kinematic | [`SignRule::Hysteresis`], `0 < delta < 1` | 2.4.1, (2.33) |
//! | continuous | [`SignRule::Hysteresis`], `delta >= 1` | 1.4.2 |
//!
//! [`Cascade::step`] runs at the rate-loop period; the attitude law runs on every
//! `attitude_divider`-th call (the first call included) and its rate setpoint is held in
//! between, as PX4 runs `mc_att_control` on attitude updates and `mc_rate_control` on gyro
//! updates. The hybrid logic is therefore sampled once per attitude tick, never in between.

use crate::attitude::{AttitudeConfig, AttitudeLaw, AttitudeLawState};
use crate::controller::Controller;
use crate::error::{ConfigError, ConfigProblem};
use crate::logic::{LogicVar, SignRule};
use crate::rate::{RatePid, RatePidConfig, RatePidOutput, RatePidState};
use crate::real::Real;
use crate::time::SamplePeriod;
use crate::types::{AttitudeSetpoint, InputFault, Measurement, Saturation};
use nalgebra::{UnitQuaternion, Vector3};

/// Config of a cascade.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CascadeConfig<T: Real> {
    /// The attitude P law and its sign rule.
    pub attitude: AttitudeConfig<T>,
    /// The rate PID.
    pub rate: RatePidConfig<T>,
    /// The attitude law runs every this many rate-loop ticks (>= 1); 4 gives 250 Hz over a
    /// 1 kHz rate loop (the ANT-X defaults).
    pub attitude_divider: u32,
}

impl<T: Real> CascadeConfig<T> {
    /// The thesis' yaw-180 cascade (3.1.2): attitude gains `(10, 10, 2.8)`, `+-10 rad/s`,
    /// rate PID of Table 3.2, attitude loop at a quarter of the rate loop.
    pub fn thesis(sign_rule: SignRule<T>) -> Self {
        Self {
            attitude: AttitudeConfig::thesis(sign_rule),
            rate: RatePidConfig::thesis_table_3_2(),
            attitude_divider: 4,
        }
    }

    /// PX4 default gains and limits with the given sign rule.
    pub fn px4_default(sign_rule: SignRule<T>) -> Self {
        Self {
            attitude: AttitudeConfig::px4_default(sign_rule),
            rate: RatePidConfig::px4_default(),
            attitude_divider: 4,
        }
    }

    /// An error naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.attitude.validate()?;
        self.rate.validate()?;
        if self.attitude_divider == 0 {
            return Err(ConfigError {
                field: "attitude_divider",
                axis: None,
                value: 0.0,
                problem: ConfigProblem::Zero,
            });
        }
        Ok(())
    }
}

/// Complete internal state of a cascade.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CascadeState<T: Real> {
    /// Attitude law: `h`, jumps, held rate setpoint and error.
    pub attitude: AttitudeLawState<T>,
    /// Rate PID: integrator, held torque, saturation flags.
    pub rate: RatePidState<T>,
    /// The saturated moments of the last tick.
    pub moments: Vector3<T>,
    /// Rate-loop ticks since the last attitude tick (0 = the next call runs the attitude law).
    pub phase: u32,
}

impl<T: Real> CascadeState<T> {
    /// Everything zero, `h` as given, attitude law due on the next call.
    pub fn new(h: LogicVar) -> Self {
        Self {
            attitude: AttitudeLawState::new(h),
            rate: RatePidState::default(),
            moments: Vector3::zeros(),
            phase: 0,
        }
    }
}

impl<T: Real> Default for CascadeState<T> {
    fn default() -> Self {
        Self::new(LogicVar::Pos)
    }
}

/// What one tick of a cascade gives: the command and what a log needs.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CascadeOutput<T: Real> {
    /// Normalized moments (roll, pitch, yaw) in `[-1, 1]`.
    pub moments: Vector3<T>,
    /// Body-rate setpoint in force [rad/s] (held between attitude ticks).
    pub rate_sp_b: Vector3<T>,
    /// Error quaternion `q_e = q_d^-1 (x) q` of the last attitude tick.
    pub q_e: UnitQuaternion<T>,
    /// The sign in force.
    pub h: LogicVar,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Jumps since reset.
    pub jumps: u32,
    /// Whether the attitude law ran this tick.
    pub attitude_tick: bool,
    /// The rate PID's terms (before the +-1 clamp).
    pub rate_pid: RatePidOutput<T>,
    /// Where the +-1 clamp (or the mixer) saturated, fed to the next integrator update.
    pub saturation: Saturation,
    /// Input problems of this tick (attitude law and rate PID).
    pub fault: InputFault,
}

/// Attitude P law -> rate PID -> +-1; see the module docs.
#[derive(Debug, Clone)]
pub struct Cascade<T: Real> {
    attitude: AttitudeLaw<T>,
    rate: RatePid<T>,
    divider: u32,
    phase: u32,
    moments: Vector3<T>,
    landed: bool,
}

impl<T: Real> Cascade<T> {
    /// Build from a validated config; `step` is called every `rate_period` (the attitude law
    /// every `attitude_divider` of those). Starts with `h = +1`.
    pub fn new(
        config: CascadeConfig<T>,
        rate_period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        let attitude_period = rate_period.times(config.attitude_divider)?;
        Ok(Self {
            attitude: AttitudeLaw::new(config.attitude, attitude_period)?,
            rate: RatePid::new(config.rate, rate_period)?,
            divider: config.attitude_divider,
            phase: 0,
            moments: Vector3::zeros(),
            landed: false,
        })
    }

    /// The baseline: PX4's cascade with its `canonical()` sign.
    pub fn baseline(
        mut config: CascadeConfig<T>,
        rate_period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.attitude.sign_rule = SignRule::Px4Canonical;
        Self::new(config, rate_period)
    }

    /// The hybrid kinematic cascade (2.33): hysteresis of half-width `delta`.
    pub fn hybrid(
        mut config: CascadeConfig<T>,
        delta: T,
        rate_period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.attitude.sign_rule = SignRule::Hysteresis { delta };
        Self::new(config, rate_period)
    }

    /// The continuous cascade: sign fixed at `h(0)` (hysteresis with `delta = 1`).
    pub fn continuous(
        mut config: CascadeConfig<T>,
        rate_period: SamplePeriod<T>,
    ) -> Result<Self, ConfigError> {
        config.attitude.sign_rule = SignRule::continuous();
        Self::new(config, rate_period)
    }

    /// The config in force.
    pub fn config(&self) -> CascadeConfig<T> {
        CascadeConfig {
            attitude: *self.attitude.config(),
            rate: *self.rate.config(),
            attitude_divider: self.divider,
        }
    }

    /// Retune in flight: validate and keep the state (the divider phase restarts if the
    /// divider changed).
    pub fn set_config(&mut self, config: CascadeConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        let attitude_period = self.rate.period().times(config.attitude_divider)?;
        let mut attitude = AttitudeLaw::new(config.attitude, attitude_period)?;
        attitude.reset(self.attitude.state());
        self.rate.set_config(config.rate)?;
        self.attitude = attitude;
        if config.attitude_divider != self.divider {
            self.divider = config.attitude_divider;
            self.phase = 0;
        }
        Ok(())
    }

    /// The rate-loop period.
    pub fn rate_period(&self) -> SamplePeriod<T> {
        self.rate.period()
    }

    /// The attitude-loop period.
    pub fn attitude_period(&self) -> SamplePeriod<T> {
        self.attitude.period()
    }

    /// Landed: the rate integrator is frozen (not reset) while true (PX4 `landed`).
    pub fn set_landed(&mut self, landed: bool) {
        self.landed = landed;
    }

    /// Saturation reported by a mixer after the last step; merged with the cascade's own +-1
    /// clamp flags for the next integrator update.
    pub fn set_mixer_saturation(&mut self, saturation: Saturation) {
        let merged = self.rate.state().saturation.union(saturation);
        self.rate.set_saturation(merged);
    }
}

impl<T: Real> Controller<T> for Cascade<T> {
    type Measurement = Measurement<T>;
    type Setpoint = AttitudeSetpoint<T>;
    type Output = CascadeOutput<T>;
    type State = CascadeState<T>;

    fn step(&mut self, meas: &Measurement<T>, sp: &AttitudeSetpoint<T>) -> CascadeOutput<T> {
        let attitude_tick = self.phase == 0;
        let (jumped, mut fault) = if attitude_tick {
            let out = self.attitude.step(&meas.q_wb, sp);
            (out.jumped, out.fault)
        } else {
            (false, InputFault::default())
        };
        // `checked_rem`: the divider is validated >= 1, and no panic path is compiled in.
        self.phase = (self.phase + 1).checked_rem(self.divider).unwrap_or(0);
        let att = self.attitude.state();
        let pid = self
            .rate
            .update(&meas.omega_b, &att.rate_sp_b, &meas.alpha_b, self.landed);
        fault = fault.union(pid.fault);
        let one = T::one();
        let saturation = Saturation::of_clamp(&pid.torque, one);
        self.rate.set_saturation(saturation);
        self.moments = pid.torque.map(|u| u.clamp(-one, one));
        CascadeOutput {
            moments: self.moments,
            rate_sp_b: att.rate_sp_b,
            q_e: att.q_e,
            h: att.logic.h,
            jumped,
            jumps: att.logic.jumps,
            attitude_tick,
            rate_pid: pid,
            saturation,
            fault,
        }
    }

    fn state(&self) -> CascadeState<T> {
        CascadeState {
            attitude: self.attitude.state(),
            rate: self.rate.state(),
            moments: self.moments,
            phase: self.phase,
        }
    }

    fn reset(&mut self, state: CascadeState<T>) {
        self.attitude.reset(state.attitude);
        self.rate.reset(state.rate);
        self.moments = state.moments;
        self.phase = state.phase.checked_rem(self.divider).unwrap_or(0);
    }
}
