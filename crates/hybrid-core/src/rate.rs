//! The rate (inner) loop of the cascades: PX4's `RateControl`, exactly.
//!
//! Per axis, with `e = omega_sp - omega` [rad/s]:
//! `torque = P e + i_prev - D alpha + FF omega_sp` (derivative on the measured angular
//! acceleration `alpha`, the integrator from *before* this step, no clamp here). Then, unless
//! landed (integrator frozen, not reset): positive saturation `e <- min(e, 0)`, negative
//! saturation `e <- max(e, 0)`; `f = max(0, 1 - (e / 400 deg/s)^2)`; `v = i_prev + f I e dt`;
//! if `v` is finite `i = clamp(v, -limit, limit)`, else `i` is kept.
//!
//! The saturation flags are those reported after the previous step (PX4
//! `setSaturationStatus`); the cascades set them from their +-1 clamp and from the mixer.

use crate::error::{ConfigError, check};
use crate::real::{Real, lit};
use crate::time::SamplePeriod;
use crate::types::{InputFault, Saturation, all_finite};
use nalgebra::Vector3;

/// The rate error at which PX4's integrator gain has faded to zero: 400 deg/s [rad/s].
pub const I_FADE_RATE: f64 = 400.0 * core::f64::consts::PI / 180.0;

/// Gains of the rate PID (roll, pitch, yaw), all finite and >= 0. Output units are those of
/// the moment command (normalized `[-1, 1]` in the cascades).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RatePidConfig<T: Real> {
    /// Proportional gain [1/(rad/s)], PX4 `MC_*RATE_P` (times `MC_*RATE_K`).
    pub gain_p: Vector3<T>,
    /// Integral gain [1/rad], PX4 `MC_*RATE_I` (times `MC_*RATE_K`).
    pub gain_i: Vector3<T>,
    /// Derivative gain [1/(rad/s^2)], on measured angular acceleration, PX4 `MC_*RATE_D`
    /// (times `MC_*RATE_K`).
    pub gain_d: Vector3<T>,
    /// Feed-forward gain on the rate setpoint [1/(rad/s)], PX4 `MC_*RATE_FF`.
    pub gain_ff: Vector3<T>,
    /// Integrator limit (absolute), PX4 `MC_RR_INT_LIM`, `MC_PR_INT_LIM`, `MC_YR_INT_LIM`.
    pub integrator_limit: Vector3<T>,
}

impl<T: Real> RatePidConfig<T> {
    /// PX4 defaults (v1.12 to main): P `(0.15, 0.15, 0.2)`, I `(0.2, 0.2, 0.1)`,
    /// D `(0.003, 0.003, 0)`, FF 0, integrator limit 0.3.
    pub fn px4_default() -> Self {
        Self {
            gain_p: Vector3::new(lit(0.15), lit(0.15), lit(0.2)),
            gain_i: Vector3::new(lit(0.2), lit(0.2), lit(0.1)),
            gain_d: Vector3::new(lit(0.003), lit(0.003), T::zero()),
            gain_ff: Vector3::zeros(),
            integrator_limit: Vector3::repeat(lit(0.3)),
        }
    }

    /// The thesis' Table 3.2: P `(0.08, 0.08, 0.2)`, I `(0.05, 0.05, 0.1)`,
    /// D `(0.0015, 0.0015, 0)`; FF 0 and the integrator limit 0.3 are PX4's defaults (the
    /// thesis does not list them).
    pub fn thesis_table_3_2() -> Self {
        Self {
            gain_p: Vector3::new(lit(0.08), lit(0.08), lit(0.2)),
            gain_i: Vector3::new(lit(0.05), lit(0.05), lit(0.1)),
            gain_d: Vector3::new(lit(0.0015), lit(0.0015), T::zero()),
            ..Self::px4_default()
        }
    }

    /// An error naming the first field that is not finite and >= 0.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::non_negative3("rate.gain_p", &self.gain_p)?;
        check::non_negative3("rate.gain_i", &self.gain_i)?;
        check::non_negative3("rate.gain_d", &self.gain_d)?;
        check::non_negative3("rate.gain_ff", &self.gain_ff)?;
        check::non_negative3("rate.integrator_limit", &self.integrator_limit)
    }
}

/// Internal state of the rate PID.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RatePidState<T: Real> {
    /// Integrator `i` (output units).
    pub integral: Vector3<T>,
    /// The last output, held on a faulty tick.
    pub torque: Vector3<T>,
    /// Saturation reported after the last step, used by the next integrator update.
    pub saturation: Saturation,
}

impl<T: Real> Default for RatePidState<T> {
    /// Integrator and output zero, no saturation.
    fn default() -> Self {
        Self {
            integral: Vector3::zeros(),
            torque: Vector3::zeros(),
            saturation: Saturation::default(),
        }
    }
}

/// One step of the rate PID, term by term (all in output units).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RatePidOutput<T: Real> {
    /// `P e + i_prev - D alpha + FF omega_sp`, not clamped.
    pub torque: Vector3<T>,
    /// `P e`.
    pub p: Vector3<T>,
    /// `i_prev`, the integrator the torque used.
    pub i: Vector3<T>,
    /// `-D alpha`.
    pub d: Vector3<T>,
    /// `FF omega_sp`.
    pub ff: Vector3<T>,
    /// Input problems of this step.
    pub fault: InputFault,
}

/// PX4's rate PID; see the module docs.
#[derive(Debug, Clone)]
pub struct RatePid<T: Real> {
    config: RatePidConfig<T>,
    period: SamplePeriod<T>,
    state: RatePidState<T>,
}

impl<T: Real> RatePid<T> {
    /// Build from a validated config, stepped every `period`.
    pub fn new(config: RatePidConfig<T>, period: SamplePeriod<T>) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            config,
            period,
            state: RatePidState::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &RatePidConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate `config` and keep the state.
    pub fn set_config(&mut self, config: RatePidConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// The internal state.
    pub fn state(&self) -> RatePidState<T> {
        self.state
    }

    /// Replace the internal state.
    pub fn reset(&mut self, state: RatePidState<T>) {
        self.state = state;
    }

    /// Report actuator saturation for the next integrator update (PX4
    /// `setSaturationStatus`); replaces the previous flags.
    pub fn set_saturation(&mut self, saturation: Saturation) {
        self.state.saturation = saturation;
    }

    /// One step: measured rate `omega_b` [rad/s], setpoint `rate_sp_b` [rad/s], measured
    /// angular acceleration `alpha_b` [rad/s^2], `landed` freezes the integrator.
    ///
    /// A non-finite input holds the previous torque and freezes the integrator.
    pub fn update(
        &mut self,
        omega_b: &Vector3<T>,
        rate_sp_b: &Vector3<T>,
        alpha_b: &Vector3<T>,
        landed: bool,
    ) -> RatePidOutput<T> {
        let c = &self.config;
        let i_prev = self.state.integral;
        let fault = InputFault {
            rates: !(all_finite(omega_b) && all_finite(alpha_b)),
            setpoint: !all_finite(rate_sp_b),
            ..InputFault::default()
        };
        let mut error = rate_sp_b - omega_b;
        let p = c.gain_p.component_mul(&error);
        let d = -c.gain_d.component_mul(alpha_b);
        let ff = c.gain_ff.component_mul(rate_sp_b);
        let torque = p + i_prev + d + ff;
        if fault.any() || !all_finite(&torque) {
            return RatePidOutput {
                torque: self.state.torque,
                p: Vector3::zeros(),
                i: i_prev,
                d: Vector3::zeros(),
                ff: Vector3::zeros(),
                fault: InputFault {
                    held: true,
                    ..fault
                },
            };
        }
        if !landed {
            let dt = self.period.dt();
            let fade: T = lit(I_FADE_RATE);
            for k in 0..3 {
                if self.state.saturation.positive[k] {
                    error[k] = error[k].min(T::zero());
                }
                if self.state.saturation.negative[k] {
                    error[k] = error[k].max(T::zero());
                }
                let x = error[k] / fade;
                let factor = (T::one() - x * x).max(T::zero());
                let v = i_prev[k] + factor * c.gain_i[k] * error[k] * dt;
                if v.is_finite() {
                    let lim = c.integrator_limit[k];
                    self.state.integral[k] = v.clamp(-lim, lim);
                }
            }
        }
        self.state.torque = torque;
        RatePidOutput {
            torque,
            p,
            i: i_prev,
            d,
            ff,
            fault,
        }
    }
}
