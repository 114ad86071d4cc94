//! The attitude (outer) loop of the cascades: PX4's attitude P law with a pluggable sign rule.
//!
//! `omega_sp = sat(-2 K (.) s eps_e + yaw feed-forward, +-omega_max)`, body frame [rad/s],
//! where `s` comes from the [`SignRule`]:
//! - baseline (thesis 1.4.3, (1.34)): `s` = the sign of PX4's `canonical()`, i.e. `sgn(eta_e)`;
//! - hybrid kinematic (2.33): `s = h` from the hysteresis (2.13);
//! - continuous (1.4.2): `s = +1` (hysteresis with `delta >= 1`).
//!
//! PX4 writes (2.33) as `omega = 2 K h eps` with its error `q^-1 (x) q_d`; with ours,
//! `q_e = q_d^-1 (x) q` (1.28), the same law reads `-2 K h eps_e`.
//!
//! **Yaw weight** `w` (PX4 `MC_YAW_WEIGHT`, roll and pitch before yaw), PX4's
//! `AttitudeControl::update` step by step: `q_red` = the shortest arc taking the current
//! body z to the desired body z, applied to `q` (or `q_d` itself when that arc is a ~180 deg
//! tilt flip); `m = q_red^-1 (x) q_d` is then a pure yaw rotation `(cos b, 0, 0, sin b)`;
//! the weighted setpoint is `q_red (x) (cos(w b), 0, 0, sin(w b))`, and `K_z = kp_z / w` for
//! `w > 1e-4`. With `w = 1` the weighted setpoint is `q_d` and the plain law above results.
//!
//! **Where the sign enters (our decision, see the crate docs).** PX4 canonicalizes `m`, which
//! makes the final error's scalar part non-negative by construction; its final
//! `canonical(q_e)` is then (almost) a no-op. Applying the hysteresis only to that final
//! error, as a literal reading suggests, would leave the hybrid law nothing to do. So every
//! rule picks the *representative* `s q_d` of the setpoint first, and the rest of the path is
//! sign-faithful (no canonicalization, `b = atan2(m_z, m_w)`, which equals PX4's
//! `acos`/`asin` form whenever `m_w >= 0`). For the baseline `s` is the sign PX4's
//! `canonical(m)` picks (of `q^-1 (x) q_d` in the flip fallback) and the final `canonical()`
//! is applied as in PX4, so the baseline is PX4's law exactly. The hysteresis is evaluated
//! on the full measured `eta_e` of (1.28), the quantity of (2.13); for tilts short of 180 deg
//! it has the sign of `m_w`.

use crate::error::{ConfigError, check};
use crate::logic::{LogicState, LogicVar, SignRule};
use crate::quat::{self, canonical, renormalize, shortest_arc};
use crate::real::{Real, lit};
use crate::time::SamplePeriod;
use crate::types::{AttitudeSetpoint, InputFault};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Gains and limits of the attitude P law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AttitudeConfig<T: Real> {
    /// Proportional gains `K` (roll, pitch, yaw) [1/s], PX4 `MC_ROLL_P`, `MC_PITCH_P`,
    /// `MC_YAW_P`. Finite, >= 0.
    pub kp: Vector3<T>,
    /// Yaw weight `w` in `[0, 1]` (PX4 `MC_YAW_WEIGHT`); 1 is the plain law of the thesis.
    pub yaw_weight: T,
    /// Body-rate setpoint limits (roll, pitch, yaw) [rad/s], PX4 `MC_*RATE_MAX`. Finite, > 0.
    pub rate_limit: Vector3<T>,
    /// Where the sign comes from (baseline, hybrid, continuous).
    pub sign_rule: SignRule<T>,
}

impl<T: Real> AttitudeConfig<T> {
    /// The thesis' yaw-180 setting (3.1.2): `K = (10, 10, 2.8)`, `w = 1`, `+-10 rad/s`.
    pub fn thesis(sign_rule: SignRule<T>) -> Self {
        Self {
            kp: Vector3::new(lit(10.0), lit(10.0), lit(2.8)),
            yaw_weight: T::one(),
            rate_limit: Vector3::repeat(lit(10.0)),
            sign_rule,
        }
    }

    /// PX4 v1.12-v1.15 defaults: `K = (6.5, 6.5, 2.8)`, `w = 0.4`, limits `(220, 220, 200)`
    /// deg/s.
    pub fn px4_default(sign_rule: SignRule<T>) -> Self {
        Self {
            kp: Vector3::new(lit(6.5), lit(6.5), lit(2.8)),
            yaw_weight: lit(0.4),
            rate_limit: Vector3::new(lit(220.0), lit(220.0), lit(200.0))
                * (T::pi() / lit::<T>(180.0)),
            sign_rule,
        }
    }

    /// An error naming the first field that is out of range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check::non_negative3("attitude.kp", &self.kp)?;
        check::in_range("attitude.yaw_weight", self.yaw_weight, 0.0, 1.0)?;
        check::positive3("attitude.rate_limit", &self.rate_limit)?;
        self.sign_rule.validate("attitude.sign_rule.delta")
    }

    /// `K` with PX4's yaw compensation: `K_z / w` when `w > 1e-4`.
    fn effective_gain(&self) -> Vector3<T> {
        let mut k = self.kp;
        if self.yaw_weight > lit(1e-4) {
            k.z /= self.yaw_weight;
        }
        k
    }
}

/// Internal state of the attitude law.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AttitudeLawState<T: Real> {
    /// `h` and the jump counter.
    pub logic: LogicState,
    /// The last rate setpoint [rad/s], held on a faulty tick.
    pub rate_sp_b: Vector3<T>,
    /// The last error quaternion `q_e = q_d^-1 (x) q`.
    pub q_e: UnitQuaternion<T>,
}

impl<T: Real> AttitudeLawState<T> {
    /// Zero output, identity error, the given `h`, no jumps.
    pub fn new(h: LogicVar) -> Self {
        Self {
            logic: LogicState::new(h),
            rate_sp_b: Vector3::zeros(),
            q_e: UnitQuaternion::identity(),
        }
    }
}

impl<T: Real> Default for AttitudeLawState<T> {
    fn default() -> Self {
        Self::new(LogicVar::Pos)
    }
}

/// What one tick of the attitude law gives.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AttitudeLawOutput<T: Real> {
    /// Body-rate setpoint [rad/s], saturated.
    pub rate_sp_b: Vector3<T>,
    /// Error quaternion `q_e = q_d^-1 (x) q` (1.28) of the measured attitude (not yaw-weighted).
    pub q_e: UnitQuaternion<T>,
    /// The sign used this tick (after any jump).
    pub h: LogicVar,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Jumps since reset.
    pub jumps: u32,
    /// Input problems of this tick.
    pub fault: InputFault,
}

/// PX4's attitude P law with a [`SignRule`]; see the module docs.
#[derive(Debug, Clone)]
pub struct AttitudeLaw<T: Real> {
    config: AttitudeConfig<T>,
    gain: Vector3<T>,
    period: SamplePeriod<T>,
    state: AttitudeLawState<T>,
}

impl<T: Real> AttitudeLaw<T> {
    /// Build from a validated config, stepped every `period`; starts with `h = +1`.
    pub fn new(config: AttitudeConfig<T>, period: SamplePeriod<T>) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            gain: config.effective_gain(),
            config,
            period,
            state: AttitudeLawState::default(),
        })
    }

    /// The config.
    pub fn config(&self) -> &AttitudeConfig<T> {
        &self.config
    }

    /// The sample period.
    pub fn period(&self) -> SamplePeriod<T> {
        self.period
    }

    /// Retune in flight: validate `config` and keep the state.
    pub fn set_config(&mut self, config: AttitudeConfig<T>) -> Result<(), ConfigError> {
        config.validate()?;
        self.gain = config.effective_gain();
        self.config = config;
        Ok(())
    }

    /// The internal state.
    pub fn state(&self) -> AttitudeLawState<T> {
        self.state
    }

    /// Replace the internal state.
    pub fn reset(&mut self, state: AttitudeLawState<T>) {
        self.state = state;
    }

    fn hold(&self, fault: InputFault) -> AttitudeLawOutput<T> {
        AttitudeLawOutput {
            rate_sp_b: self.state.rate_sp_b,
            q_e: self.state.q_e,
            h: self.state.logic.h,
            jumped: false,
            jumps: self.state.logic.jumps,
            fault: InputFault {
                held: true,
                ..fault
            },
        }
    }

    /// One attitude-loop tick: measured attitude `q_wb`, setpoint `setpoint`.
    pub fn step(
        &mut self,
        q_wb: &UnitQuaternion<T>,
        setpoint: &AttitudeSetpoint<T>,
    ) -> AttitudeLawOutput<T> {
        let q = renormalize(q_wb);
        let q_d = renormalize(&setpoint.q_wb);
        let fault = InputFault {
            attitude: q.is_none(),
            setpoint: q_d.is_none() || !setpoint.yaw_rate.is_finite(),
            ..InputFault::default()
        };
        let (Some(q), Some(q_d)) = (q, q_d) else {
            return self.hold(fault);
        };
        let q_inv = q.inverse();
        // PX4's error q^-1 (x) q_d: our q_e is its conjugate (same eta, opposite eps).
        let qe_px4 = q_inv.quaternion() * q_d.quaternion();

        // Reduced attitude: roll and pitch first (PX4 AttitudeControl::update). Only PX4's
        // canonical() rule and a yaw weight below 1 read it; the hysteresis rule with w = 1
        // skips it (the result is the same either way).
        let w = self.config.yaw_weight;
        let reduced = (w != T::one() || matches!(self.config.sign_rule, SignRule::Px4Canonical))
            .then(|| {
                let arc = shortest_arc(&quat::body_z_in_ned(&q), &quat::body_z_in_ned(&q_d));
                let near_one = T::one() - lit(1e-5);
                let tilt_flip = arc.i.abs() > near_one || arc.j.abs() > near_one;
                let q_red = arc * q;
                // A pure yaw rotation (cos b, 0, 0, sin b) in the normal case.
                let m = q_red.inverse().quaternion() * q_d.quaternion();
                (tilt_flip, q_red, m)
            })
            .filter(|(tilt_flip, _, _)| !tilt_flip);

        let candidate = reduced.as_ref().map_or(&qe_px4, |(_, _, m)| m);
        let jumped = self
            .state
            .logic
            .update(&self.config.sign_rule, qe_px4.w, candidate);
        let s: T = self.state.logic.h.sign();

        // The weighted setpoint for the representative s q_d, without canonicalization. With
        // w = 1 (or in the tilt-flip fallback, where PX4 uses q_d itself) it is s q_d.
        let q_d_weighted = match reduced {
            Some((_, q_red, m)) if w != T::one() => {
                let m = m * s;
                let (sb, cb) = (m.k.atan2(m.w) * w).sin_cos();
                q_red.quaternion() * Quaternion::new(cb, T::zero(), T::zero(), sb)
            }
            _ => q_d.quaternion() * s,
        };
        let mut qe_w = q_inv.quaternion() * q_d_weighted;
        if matches!(self.config.sign_rule, SignRule::Px4Canonical) {
            qe_w = canonical(&qe_w);
        }
        let two: T = lit(2.0);
        let mut rate_sp = (qe_w.imag() * two).component_mul(&self.gain);
        if setpoint.yaw_rate.is_finite() && setpoint.yaw_rate != T::zero() {
            // The NED down axis in body axes, times the yaw rate (PX4's yawspeed feed-forward).
            rate_sp += q_inv.transform_vector(&Vector3::z()) * setpoint.yaw_rate;
        }
        for i in 0..3 {
            let lim = self.config.rate_limit[i];
            rate_sp[i] = rate_sp[i].clamp(-lim, lim);
        }
        if !crate::types::all_finite(&rate_sp) {
            return self.hold(fault);
        }
        let q_e = UnitQuaternion::new_unchecked(qe_px4.conjugate());
        self.state.rate_sp_b = rate_sp;
        self.state.q_e = q_e;
        AttitudeLawOutput {
            rate_sp_b: rate_sp,
            q_e,
            h: self.state.logic.h,
            jumped,
            jumps: self.state.logic.jumps,
            fault,
        }
    }
}

impl<T: Real> crate::controller::Controller<T> for AttitudeLaw<T> {
    /// The measured attitude.
    type Measurement = UnitQuaternion<T>;
    type Setpoint = AttitudeSetpoint<T>;
    type Output = AttitudeLawOutput<T>;
    type State = AttitudeLawState<T>;

    fn step(&mut self, q_wb: &UnitQuaternion<T>, sp: &AttitudeSetpoint<T>) -> AttitudeLawOutput<T> {
        AttitudeLaw::step(self, q_wb, sp)
    }

    fn state(&self) -> AttitudeLawState<T> {
        self.state
    }

    fn reset(&mut self, state: AttitudeLawState<T>) {
        self.state = state;
    }
}
