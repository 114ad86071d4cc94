//! The plain C structs that cross the boundary: inputs (floats and integers only, so any bit
//! pattern is valid), outputs, and the conversions to and from the core's types.
//!
//! Quaternions are `[w, x, y, z]` (Hamilton), body (FRD) -> NED; vectors are roll/x,
//! pitch/y, yaw/z in the FRD body frame; matrices 3x3 row-major.

use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{InputFault, LogicVar, Real, Saturation, SignRule};

/// Alignment of every state struct (bytes) (they are arrays of `uint64_t`).
pub const HYBRID_STATE_ALIGN: usize = 8;

/// `sign_rule`: PX4's baseline, the sign `canonical()` picks, no memory (thesis 1.4.3).
pub const HYBRID_SIGN_PX4_CANONICAL: u32 = 0;
/// `sign_rule`: hysteresis of half-width `delta` on `eta_e` (2.13): 0 discontinuous,
/// `(0, 1)` hybrid, `>= 1` continuous.
pub const HYBRID_SIGN_HYSTERESIS: u32 = 1;

/// `fault` bit: the measured attitude was NaN, infinite or zero.
pub const HYBRID_FAULT_ATTITUDE: u8 = 1;
/// `fault` bit: the setpoint was NaN, infinite or zero (or the yaw-rate feed-forward NaN).
pub const HYBRID_FAULT_SETPOINT: u8 = 2;
/// `fault` bit: a body rate or angular acceleration was not finite.
pub const HYBRID_FAULT_RATES: u8 = 4;
/// `fault` bit: the output is the previous one, held.
pub const HYBRID_FAULT_HELD: u8 = 8;

/// Saturation bits (`positive`, `negative` masks): roll.
pub const HYBRID_AXIS_ROLL: u8 = 1;
/// Saturation bit: pitch.
pub const HYBRID_AXIS_PITCH: u8 = 2;
/// Saturation bit: yaw.
pub const HYBRID_AXIS_YAW: u8 = 4;

/// What the estimator and the gyro give at a tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridMeasurement<T> {
    /// Attitude `[w, x, y, z]`, body (FRD) -> NED; renormalized inside, NaN or zero is a fault.
    pub q: [T; 4],
    /// Body rate [rad/s], FRD.
    pub omega: [T; 3],
    /// Angular acceleration [rad/s^2], FRD, for the rate PID's D term (zero if unknown).
    pub alpha: [T; 3],
}

/// The attitude to hold.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridAttitudeSetpoint<T> {
    /// Desired attitude `[w, x, y, z]`, body -> NED.
    pub q_d: [T; 4],
    /// Yaw-rate feed-forward [rad/s] about the NED down axis (PX4 `yawspeed_setpoint`).
    pub yaw_rate: T,
}

/// Gains and limits of the attitude P law (PX4's `AttitudeControl`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridAttitudeConfig<T> {
    /// Proportional gains [1/s] (PX4 `MC_ROLL_P`, `MC_PITCH_P`, `MC_YAW_P`), finite, >= 0.
    pub kp: [T; 3],
    /// Yaw weight in `[0, 1]` (PX4 `MC_YAW_WEIGHT`); 1 is the thesis' plain law.
    pub yaw_weight: T,
    /// Body-rate setpoint limits [rad/s] (PX4 `MC_*RATE_MAX`), finite, > 0.
    pub rate_limit: [T; 3],
    /// `HYBRID_SIGN_PX4_CANONICAL` (baseline) or `HYBRID_SIGN_HYSTERESIS`.
    pub sign_rule: u32,
    /// Hysteresis half-width (used with `HYBRID_SIGN_HYSTERESIS`), finite, >= 0.
    pub delta: T,
}

/// Gains of PX4's rate PID (roll, pitch, yaw), all finite and >= 0; output normalized.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridRateConfig<T> {
    /// Proportional [1/(rad/s)] (PX4 `MC_*RATE_P` times `MC_*RATE_K`).
    pub gain_p: [T; 3],
    /// Integral [1/rad] (PX4 `MC_*RATE_I` times `MC_*RATE_K`).
    pub gain_i: [T; 3],
    /// Derivative on the measured angular acceleration [1/(rad/s^2)] (PX4 `MC_*RATE_D`).
    pub gain_d: [T; 3],
    /// Feed-forward on the rate setpoint [1/(rad/s)] (PX4 `MC_*RATE_FF`).
    pub gain_ff: [T; 3],
    /// Integrator limit (absolute) (PX4 `MC_RR_INT_LIM`, `MC_PR_INT_LIM`, `MC_YR_INT_LIM`).
    pub integrator_limit: [T; 3],
}

/// A cascade: the attitude law every `attitude_divider` ticks, the rate PID every tick.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridCascadeConfig<T> {
    /// The attitude P law and its sign rule.
    pub attitude: HybridAttitudeConfig<T>,
    /// The rate PID.
    pub rate: HybridRateConfig<T>,
    /// The attitude law runs every this many rate-loop ticks (>= 1; 4: 250 Hz over 1 kHz).
    pub attitude_divider: u32,
}

/// Gains of Mayhew's hybrid torque law `tau = -c h eps_e - K_omega omega` (2.23).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridMayhewConfig<T> {
    /// Attitude gain `c` [N m], finite, > 0.
    pub c: T,
    /// Rate damping `K_omega` [N m s/rad], 3x3 row-major, symmetric positive-definite.
    pub k_omega: [T; 9],
    /// `HYBRID_SIGN_HYSTERESIS` (the law has no PX4 variant).
    pub sign_rule: u32,
    /// Hysteresis half-width, finite, >= 0 (0.11 in the thesis).
    pub delta: T,
}

/// `discretization`: the thesis' two forward-Euler integrators.
pub const HYBRID_FILTER_FORWARD_EULER: u32 = 0;
/// `discretization`: exact step of the linearized filter, attitude by the exponential map.
pub const HYBRID_FILTER_EXPONENTIAL_MAP: u32 = 1;

/// The S^3 reference filter (2.38).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridReferenceConfig<T> {
    /// Natural frequency `w_n` [rad/s], finite, > 0.
    pub natural_frequency: T,
    /// Damping ratio `xi`, finite, >= 0.
    pub damping: T,
    /// Attitude-error weight `K_R`, 3x3 row-major, symmetric positive-definite.
    pub k_r: [T; 9],
    /// `HYBRID_FILTER_FORWARD_EULER` or `HYBRID_FILTER_EXPONENTIAL_MAP`.
    pub discretization: u32,
}

/// One tick of a cascade.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridCascadeOutput<T> {
    /// Normalized moments (roll, pitch, yaw) in `[-1, 1]`: the mixer's input.
    pub moments: [T; 3],
    /// Body-rate setpoint in force [rad/s] (held between attitude ticks).
    pub rate_sp: [T; 3],
    /// Error quaternion `q_e = q_d^-1 (x) q` (1.28) of the last attitude tick; `q_e[0]` is
    /// `eta_e`, what the hysteresis compares with `-delta`.
    pub q_e: [T; 4],
    /// The rate PID's torque before the `+-1` clamp.
    pub torque: [T; 3],
    /// Jumps of `h` since init or reset (saturating); for the baseline, sign changes.
    pub jumps: u32,
    /// The logic variable, +1 or -1.
    pub h: i8,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// Whether the attitude law ran this tick.
    pub attitude_tick: bool,
    /// `HYBRID_FAULT_*` bits of this tick.
    pub fault: u8,
    /// `HYBRID_AXIS_*` bits saturated positive (the `+-1` clamp), fed to the next tick.
    pub saturated_positive: u8,
    /// `HYBRID_AXIS_*` bits saturated negative.
    pub saturated_negative: u8,
}

/// One tick of the attitude law alone.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridAttitudeOutput<T> {
    /// Body-rate setpoint [rad/s], saturated to the rate limits.
    pub rate_sp: [T; 3],
    /// Error quaternion `q_e = q_d^-1 (x) q` of the measured attitude.
    pub q_e: [T; 4],
    /// Jumps since init or reset.
    pub jumps: u32,
    /// The logic variable used this tick, +1 or -1.
    pub h: i8,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// `HYBRID_FAULT_*` bits.
    pub fault: u8,
}

/// One step of the rate PID alone, term by term (output units).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridRateOutput<T> {
    /// `P e + i + D + FF`, not clamped.
    pub torque: [T; 3],
    /// `P e`.
    pub p: [T; 3],
    /// The integrator the torque used.
    pub i: [T; 3],
    /// `-D alpha`.
    pub d: [T; 3],
    /// `FF omega_sp`.
    pub ff: [T; 3],
    /// `HYBRID_FAULT_*` bits.
    pub fault: u8,
}

/// One tick of Mayhew's law.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridMayhewOutput<T> {
    /// Torque `tau` [N m], body frame.
    pub torque: [T; 3],
    /// Error quaternion `q_e`.
    pub q_e: [T; 4],
    /// Jumps since init or reset.
    pub jumps: u32,
    /// The logic variable, +1 or -1.
    pub h: i8,
    /// Whether `h` changed this tick.
    pub jumped: bool,
    /// `HYBRID_FAULT_*` bits.
    pub fault: u8,
}

/// One sample of the reference filter: at the start of the period.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridReferenceSample<T> {
    /// Filtered attitude `q_d` `[w, x, y, z]`.
    pub q_d: [T; 4],
    /// Desired rate `omega_d` [rad/s], desired frame.
    pub omega_d: [T; 3],
    /// Desired angular acceleration [rad/s^2], desired frame.
    pub omega_d_dot: [T; 3],
    /// `HYBRID_FAULT_SETPOINT` when the setpoint was unusable (the previous one was used).
    pub fault: u8,
}

/// `f32` measurement.
pub type HybridMeasurementF32 = HybridMeasurement<f32>;
/// `f64` measurement.
pub type HybridMeasurementF64 = HybridMeasurement<f64>;
/// `f32` setpoint.
pub type HybridAttitudeSetpointF32 = HybridAttitudeSetpoint<f32>;
/// `f64` setpoint.
pub type HybridAttitudeSetpointF64 = HybridAttitudeSetpoint<f64>;
/// `f32` attitude config.
pub type HybridAttitudeConfigF32 = HybridAttitudeConfig<f32>;
/// `f64` attitude config.
pub type HybridAttitudeConfigF64 = HybridAttitudeConfig<f64>;
/// `f32` rate config.
pub type HybridRateConfigF32 = HybridRateConfig<f32>;
/// `f64` rate config.
pub type HybridRateConfigF64 = HybridRateConfig<f64>;
/// `f32` cascade config.
pub type HybridCascadeConfigF32 = HybridCascadeConfig<f32>;
/// `f64` cascade config.
pub type HybridCascadeConfigF64 = HybridCascadeConfig<f64>;
/// `f32` Mayhew config.
pub type HybridMayhewConfigF32 = HybridMayhewConfig<f32>;
/// `f64` Mayhew config.
pub type HybridMayhewConfigF64 = HybridMayhewConfig<f64>;
/// `f32` reference filter config.
pub type HybridReferenceConfigF32 = HybridReferenceConfig<f32>;
/// `f64` reference filter config.
pub type HybridReferenceConfigF64 = HybridReferenceConfig<f64>;
/// `f32` cascade output.
pub type HybridCascadeOutputF32 = HybridCascadeOutput<f32>;
/// `f64` cascade output.
pub type HybridCascadeOutputF64 = HybridCascadeOutput<f64>;
/// `f32` attitude output.
pub type HybridAttitudeOutputF32 = HybridAttitudeOutput<f32>;
/// `f64` attitude output.
pub type HybridAttitudeOutputF64 = HybridAttitudeOutput<f64>;
/// `f32` rate output.
pub type HybridRateOutputF32 = HybridRateOutput<f32>;
/// `f64` rate output.
pub type HybridRateOutputF64 = HybridRateOutput<f64>;
/// `f32` Mayhew output.
pub type HybridMayhewOutputF32 = HybridMayhewOutput<f32>;
/// `f64` Mayhew output.
pub type HybridMayhewOutputF64 = HybridMayhewOutput<f64>;
/// `f32` reference sample.
pub type HybridReferenceSampleF32 = HybridReferenceSample<f32>;
/// `f64` reference sample.
pub type HybridReferenceSampleF64 = HybridReferenceSample<f64>;

// ---- conversions (crate-internal) ----

pub(crate) fn quat<T: Real>(q: &[T; 4]) -> UnitQuaternion<T> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

pub(crate) fn quat_out<T: Real>(q: &UnitQuaternion<T>) -> [T; 4] {
    [q.w, q.i, q.j, q.k]
}

pub(crate) fn vec3<T: Real>(v: &[T; 3]) -> Vector3<T> {
    Vector3::new(v[0], v[1], v[2])
}

pub(crate) fn vec3_out<T: Real>(v: &Vector3<T>) -> [T; 3] {
    [v.x, v.y, v.z]
}

pub(crate) fn mat3<T: Real>(m: &[T; 9]) -> Matrix3<T> {
    Matrix3::from_row_slice(m)
}

pub(crate) fn mat3_out<T: Real>(m: &Matrix3<T>) -> [T; 9] {
    let mut out = [T::zero(); 9];
    for r in 0..3 {
        for c in 0..3 {
            out[3 * r + c] = m[(r, c)];
        }
    }
    out
}

pub(crate) fn fault_bits(f: &InputFault) -> u8 {
    let bit = |set: bool, bit: u8| if set { bit } else { 0 };
    bit(f.attitude, HYBRID_FAULT_ATTITUDE)
        | bit(f.setpoint, HYBRID_FAULT_SETPOINT)
        | bit(f.rates, HYBRID_FAULT_RATES)
        | bit(f.held, HYBRID_FAULT_HELD)
}

/// What a step returns for its `fault` bits: `Ok`, or `InputFault` (the output held).
pub(crate) fn step_status(fault: u8) -> crate::status::HybridStatus {
    if fault == 0 {
        crate::status::HybridStatus::Ok
    } else {
        crate::status::HybridStatus::InputFault
    }
}

pub(crate) fn axis_bits(flags: &[bool; 3]) -> u8 {
    let bit = |set: bool, bit: u8| if set { bit } else { 0 };
    bit(flags[0], HYBRID_AXIS_ROLL)
        | bit(flags[1], HYBRID_AXIS_PITCH)
        | bit(flags[2], HYBRID_AXIS_YAW)
}

pub(crate) fn saturation(positive: u8, negative: u8) -> Saturation {
    let axes = |bits: u8| {
        [
            bits & HYBRID_AXIS_ROLL != 0,
            bits & HYBRID_AXIS_PITCH != 0,
            bits & HYBRID_AXIS_YAW != 0,
        ]
    };
    Saturation {
        positive: axes(positive),
        negative: axes(negative),
    }
}

pub(crate) fn sign_rule<T: Real>(rule: u32, delta: T) -> Option<SignRule<T>> {
    match rule {
        HYBRID_SIGN_PX4_CANONICAL => Some(SignRule::Px4Canonical),
        HYBRID_SIGN_HYSTERESIS => Some(SignRule::Hysteresis { delta }),
        _ => None,
    }
}

pub(crate) fn sign_rule_out<T: Real>(rule: &SignRule<T>) -> (u32, T) {
    match rule {
        SignRule::Px4Canonical => (HYBRID_SIGN_PX4_CANONICAL, T::zero()),
        SignRule::Hysteresis { delta } => (HYBRID_SIGN_HYSTERESIS, *delta),
    }
}

pub(crate) fn logic_var(h: i8) -> Option<LogicVar> {
    match h {
        1 => Some(LogicVar::Pos),
        -1 => Some(LogicVar::Neg),
        _ => None,
    }
}
