//! What flows between a vehicle and the controllers: measurements, setpoints, fault flags.

use crate::real::Real;
use nalgebra::{UnitQuaternion, Vector3};

/// What the vehicle's estimator and gyro give a controller at a tick.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Measurement<T: Real> {
    /// Measured attitude, body (FRD) -> NED. Renormalized inside; NaN or zero is a fault.
    pub q_wb: UnitQuaternion<T>,
    /// Measured body rate [rad/s], FRD body frame.
    pub omega_b: Vector3<T>,
    /// Measured angular acceleration [rad/s^2], body frame, for the rate PID's derivative on
    /// measurement (PX4 `angular_accel`); zero when unavailable.
    pub alpha_b: Vector3<T>,
}

impl<T: Real> Measurement<T> {
    /// Attitude and rate, with no angular-acceleration estimate (D term sees zero).
    pub fn new(q_wb: UnitQuaternion<T>, omega_b: Vector3<T>) -> Self {
        Self {
            q_wb,
            omega_b,
            alpha_b: Vector3::zeros(),
        }
    }
}

/// The attitude a cascade is asked to hold.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AttitudeSetpoint<T: Real> {
    /// Desired attitude `q_d`, body -> NED.
    pub q_wb: UnitQuaternion<T>,
    /// Yaw-rate feed-forward [rad/s] about the NED down axis (PX4 `yawspeed_setpoint`);
    /// a non-finite value is ignored, as PX4 does, and flagged.
    pub yaw_rate: T,
}

impl<T: Real> AttitudeSetpoint<T> {
    /// Hold `q_wb`, no feed-forward.
    pub fn hold(q_wb: UnitQuaternion<T>) -> Self {
        Self {
            q_wb,
            yaw_rate: T::zero(),
        }
    }
}

/// Which inputs of a tick were unusable, and what the controller did about it.
///
/// The rules (tested): a NaN, infinite or zero attitude or setpoint quaternion makes the
/// attitude law **hold** its previous output and skip the logic update; a non-finite rate,
/// angular acceleration or rate setpoint makes the rate loop hold its previous moments and
/// freeze its integrator; a NaN yaw-rate feed-forward is treated as zero. A controller never
/// emits NaN: should arithmetic overflow anyway, the previous output is held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct InputFault {
    /// Measured attitude was NaN, infinite or zero.
    pub attitude: bool,
    /// Setpoint attitude was NaN, infinite or zero, or the yaw-rate feed-forward was NaN.
    pub setpoint: bool,
    /// Body rate or angular acceleration was not finite.
    pub rates: bool,
    /// The output of this tick is the previous one, held.
    pub held: bool,
}

impl InputFault {
    /// True when any flag is set.
    pub fn any(&self) -> bool {
        self.attitude || self.setpoint || self.rates || self.held
    }

    /// Flags set in either.
    #[must_use]
    pub fn union(self, other: Self) -> Self {
        Self {
            attitude: self.attitude || other.attitude,
            setpoint: self.setpoint || other.setpoint,
            rates: self.rates || other.rates,
            held: self.held || other.held,
        }
    }
}

/// Per-axis actuator saturation, as a mixer (or the +-1 clamp) reports it back to the rate
/// PID (PX4 `setSaturationStatus`). Index 0 roll, 1 pitch, 2 yaw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Saturation {
    /// The axis cannot produce more positive moment.
    pub positive: [bool; 3],
    /// The axis cannot produce more negative moment.
    pub negative: [bool; 3],
}

impl Saturation {
    /// Flags set in either.
    #[must_use]
    pub fn union(self, other: Self) -> Self {
        let mut out = self;
        for i in 0..3 {
            out.positive[i] |= other.positive[i];
            out.negative[i] |= other.negative[i];
        }
        out
    }

    /// The flags of clamping `raw` to `[-limit, limit]`: positive where `raw > limit`,
    /// negative where `raw < -limit`.
    pub fn of_clamp<T: Real>(raw: &Vector3<T>, limit: T) -> Self {
        let mut out = Self::default();
        for i in 0..3 {
            out.positive[i] = raw[i] > limit;
            out.negative[i] = raw[i] < -limit;
        }
        out
    }
}

/// True when every component is finite.
#[inline]
pub(crate) fn all_finite<T: Real>(v: &Vector3<T>) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}
