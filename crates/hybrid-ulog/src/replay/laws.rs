//! The laws: the firmware's, hybrid-core's baseline and its hybrid, stepped on each tick's
//! inputs into a [`ReplaySample`].

use super::inputs::{Mode, Pair};
use super::parameters::{Gains, gains};
use super::run::ReplayError;
use super::semantics::Semantics;
use crate::Ulog;
use crate::legacy::{LegacyConfig, legacy_rate_setpoint};
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeLawState, AttitudeSetpoint, LogicVar, SamplePeriod,
    SignRule,
};
use std::collections::BTreeMap;

/// One replayed sample (the time of a logged `vehicle_rates_setpoint`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReplaySample {
    /// Log time of the rate setpoint \[us\] (PX4's clock: since boot, or Unix time in SITL).
    pub t_us: u64,
    /// How much older the attitude used is \[us\].
    pub attitude_age_us: u64,
    /// How much older the setpoint used is \[us\].
    pub setpoint_age_us: u64,
    /// The attitude used, body -> NED (`w, x, y, z`).
    pub q: [f64; 4],
    /// The setpoint used (after any reset rotation), body -> NED.
    pub q_d: [f64; 4],
    /// Its yaw-rate feed-forward (`yaw_sp_move_rate`) \[rad/s\].
    pub yaw_rate: f64,
    /// PX4's logged rate setpoint (roll, pitch, yaw) \[rad/s\].
    pub logged: [f64; 3],
    /// The replay of the firmware's own law \[rad/s\].
    pub replayed: [f64; 3],
    /// hybrid-core's baseline with the same gains \[rad/s\] (= `replayed` for the quaternion
    /// semantics; the quaternion law with `w = 1` on a legacy log).
    pub baseline: [f64; 3],
    /// hybrid-core's hybrid law with the same gains \[rad/s\].
    pub hybrid: [f64; 3],
    /// The baseline's sign (`canonical()`'s, +1 or -1).
    pub baseline_sign: i8,
    /// The hybrid's logic variable `h` after this tick.
    pub hybrid_h: i8,
    /// Whether `h` jumped this tick.
    pub hybrid_jumped: bool,
    /// The scalar part `eta_e` of the error quaternion `q_d^-1 (x) q`.
    pub eta_e: f64,
}

pub(super) struct Laws {
    semantics: Semantics,
    file: String,
    gains: Gains,
    baseline: AttitudeLaw<f32>,
    hybrid: AttitudeLaw<f32>,
    delta: f32,
}

fn unit(q: [f64; 4]) -> UnitQuaternion<f32> {
    UnitQuaternion::new_unchecked(Quaternion::new(
        q[0] as f32,
        q[1] as f32,
        q[2] as f32,
        q[3] as f32,
    ))
}

fn widen(v: Vector3<f32>) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

impl Laws {
    fn configs(gains: &Gains, delta: f32) -> (AttitudeConfig<f32>, AttitudeConfig<f32>) {
        let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
        let baseline = AttitudeConfig {
            kp: v(gains.kp),
            yaw_weight: gains.yaw_weight as f32,
            rate_limit: v(gains.rate_limit),
            sign_rule: SignRule::Px4Canonical,
        };
        let hybrid = AttitudeConfig {
            sign_rule: SignRule::Hysteresis { delta },
            ..baseline
        };
        (baseline, hybrid)
    }

    pub(super) fn new(
        params: &BTreeMap<&str, f64>,
        semantics: Semantics,
        delta: f32,
        log: &Ulog,
    ) -> Result<Self, ReplayError> {
        let gains = gains(params, semantics, &log.file)?;
        let (b, h) = Self::configs(&gains, delta);
        // The period only matters to the core's own bookkeeping, not to this P law.
        let period = SamplePeriod::new(0.004f32).map_err(|_| ReplayError::BadDelta(0.0))?;
        let law = |c| {
            AttitudeLaw::new(c, period).map_err(|e| ReplayError::BadParameter {
                file: log.file.clone(),
                name: e.to_string(),
                value: f64::NAN,
                problem: "is out of range for the attitude law",
            })
        };
        Ok(Self {
            semantics,
            file: log.file.clone(),
            gains,
            baseline: law(b)?,
            hybrid: law(h)?,
            delta,
        })
    }

    pub(super) fn retune(
        &mut self,
        params: &BTreeMap<&str, f64>,
        log: &Ulog,
    ) -> Result<(), ReplayError> {
        self.gains = gains(params, self.semantics, &log.file)?;
        let (b, h) = Self::configs(&self.gains, self.delta);
        let bad = |e: hybrid_core::ConfigError| ReplayError::BadParameter {
            file: self.file.clone(),
            name: e.to_string(),
            value: f64::NAN,
            problem: "is out of range for the attitude law",
        };
        self.baseline.set_config(b).map_err(bad)?;
        self.hybrid.set_config(h).map_err(bad)
    }

    /// Start the hybrid with `h` the sign of the first error's scalar part (no jump at the
    /// first sample).
    pub(super) fn start(&mut self, pair: &Pair) {
        let e = unit(pair.q).inverse().quaternion() * unit(pair.q_d).quaternion();
        let h = if e.w < 0.0 {
            LogicVar::Neg
        } else {
            LogicVar::Pos
        };
        self.hybrid.reset(AttitudeLawState::new(h));
    }

    pub(super) fn step(
        &mut self,
        t: u64,
        pair: &Pair,
        mode: &Mode,
        logged: [f64; 3],
    ) -> ReplaySample {
        let q = unit(pair.q);
        let setpoint = AttitudeSetpoint {
            q_wb: unit(pair.q_d),
            yaw_rate: pair.yaw_rate as f32,
        };
        let legacy_setpoint = AttitudeSetpoint {
            yaw_rate: 0.0,
            ..setpoint
        };
        // On a legacy log our laws get no feed-forward (that law's is weighted and gained
        // differently): the comparison is of the sign rule alone.
        let ours = if self.semantics.is_legacy() {
            &legacy_setpoint
        } else {
            &setpoint
        };
        let b = self.baseline.step(&q, ours);
        let h = self.hybrid.step(&q, ours);
        let replayed = if self.semantics.is_legacy() {
            let mut rate_limit = self.gains.rate_limit;
            if mode.auto_limits {
                rate_limit[2] = self.gains.yaw_auto_limit;
            }
            let v = |a: [f64; 3]| Vector3::new(a[0] as f32, a[1] as f32, a[2] as f32);
            let config = LegacyConfig {
                att_p: v(self.gains.kp),
                rate_limit: v(rate_limit),
                yaw_ff: self.gains.yaw_ff as f32,
            };
            legacy_rate_setpoint(&q, &setpoint.q_wb, setpoint.yaw_rate, &config)
                .map_or([f64::NAN; 3], |o| widen(o.rate_sp_b))
        } else {
            widen(b.rate_sp_b)
        };
        let sign = |v: LogicVar| if v == LogicVar::Pos { 1 } else { -1 };
        ReplaySample {
            t_us: t,
            attitude_age_us: t.saturating_sub(pair.t_attitude),
            setpoint_age_us: t.saturating_sub(pair.t_setpoint),
            q: pair.q,
            q_d: pair.q_d,
            yaw_rate: pair.yaw_rate,
            logged,
            replayed,
            baseline: widen(b.rate_sp_b),
            hybrid: widen(h.rate_sp_b),
            baseline_sign: sign(b.h),
            hybrid_h: sign(h.h),
            hybrid_jumped: h.jumped,
            eta_e: f64::from(h.q_e.w),
        }
    }
}
