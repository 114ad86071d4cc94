//! The attitude P law alone (PX4's `AttitudeControl` role): measured attitude and setpoint
//! in, body-rate setpoint out, with PX4's yaw weight, yaw-rate feed-forward and rate limits,
//! and the sign rule (baseline `canonical()` or the hysteretic `h`).

use crate::status::{HybridConfigError, HybridStatus, refusal};
use crate::storage::{self, Opaque, opaque};
use crate::types::*;
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeLawState, AttitudeSetpoint, Real, SignRule,
};

/// 64-bit words of `HybridAttitudeF32`.
pub const HYBRID_ATTITUDE_F32_WORDS: usize = 16;
/// Bytes of `HybridAttitudeF32`.
pub const HYBRID_ATTITUDE_F32_SIZE: usize = 8 * HYBRID_ATTITUDE_F32_WORDS;
/// 64-bit words of `HybridAttitudeF64`.
pub const HYBRID_ATTITUDE_F64_WORDS: usize = 28;
/// Bytes of `HybridAttitudeF64`.
pub const HYBRID_ATTITUDE_F64_SIZE: usize = 8 * HYBRID_ATTITUDE_F64_WORDS;

/// The attitude law in `f32`: opaque, caller-allocated, filled by `hybrid_attitude_f32_init`.
#[repr(C)]
pub struct HybridAttitudeF32 {
    storage: [u64; HYBRID_ATTITUDE_F32_WORDS],
}

/// The attitude law in `f64`; see `HybridAttitudeF32`.
#[repr(C)]
pub struct HybridAttitudeF64 {
    storage: [u64; HYBRID_ATTITUDE_F64_WORDS],
}

opaque!(
    HybridAttitudeF32,
    AttitudeLaw<f32>,
    HYBRID_ATTITUDE_F32_WORDS,
    0x4841_5433
);
opaque!(
    HybridAttitudeF64,
    AttitudeLaw<f64>,
    HYBRID_ATTITUDE_F64_WORDS,
    0x4841_5436
);

pub(crate) fn attitude_config_core<T: Real>(
    c: &HybridAttitudeConfig<T>,
) -> Result<AttitudeConfig<T>, HybridConfigError> {
    Ok(AttitudeConfig {
        kp: vec3(&c.kp),
        yaw_weight: c.yaw_weight,
        rate_limit: vec3(&c.rate_limit),
        sign_rule: sign_rule(c.sign_rule, c.delta)
            .ok_or_else(|| HybridConfigError::unknown("attitude.sign_rule", c.sign_rule))?,
    })
}

pub(crate) fn attitude_config_c<T: Real>(c: &AttitudeConfig<T>) -> HybridAttitudeConfig<T> {
    let (rule, delta) = sign_rule_out(&c.sign_rule);
    HybridAttitudeConfig {
        kp: vec3_out(&c.kp),
        yaw_weight: c.yaw_weight,
        rate_limit: vec3_out(&c.rate_limit),
        sign_rule: rule,
        delta,
    }
}

fn config_out<T: Real>(out: *mut HybridAttitudeConfig<T>, c: AttitudeConfig<T>) -> HybridStatus {
    storage::status(storage::check_out(out).map(|()| {
        storage::write(out, attitude_config_c(&c));
        HybridStatus::Ok
    }))
}

fn init<S: Opaque<Value = AttitudeLaw<T>>, T: Real>(
    state: *mut S,
    config: *const HybridAttitudeConfig<T>,
    rate_hz: T,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let law = AttitudeLaw::new(
            attitude_config_core(&config)?,
            crate::cascade::period(rate_hz)?,
        )?;
        storage::init(state, law)?;
        Ok(HybridStatus::Ok)
    })
}

fn set_config<S: Opaque<Value = AttitudeLaw<T>>, T: Real>(
    state: *mut S,
    config: *const HybridAttitudeConfig<T>,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let law = storage::get_mut(state)?;
        law.set_config(attitude_config_core(&config)?)?;
        Ok(HybridStatus::Ok)
    })
}

fn get_config<S: Opaque<Value = AttitudeLaw<T>>, T: Real>(
    state: *const S,
    out: *mut HybridAttitudeConfig<T>,
) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        storage::write(out, attitude_config_c(storage::get(state)?.config()));
        Ok(HybridStatus::Ok)
    })())
}

fn step<S: Opaque<Value = AttitudeLaw<T>>, T: Real>(
    state: *mut S,
    q: *const [T; 4],
    setpoint: *const HybridAttitudeSetpoint<T>,
    out: *mut HybridAttitudeOutput<T>,
) -> HybridStatus {
    storage::status((|| {
        let q = storage::read(q)?;
        let sp = storage::read(setpoint)?;
        storage::check_out(out)?;
        let law = storage::get_mut(state)?;
        let o = law.step(
            &quat(&q),
            &AttitudeSetpoint {
                q_wb: quat(&sp.q_d),
                yaw_rate: sp.yaw_rate,
            },
        );
        let fault = fault_bits(&o.fault);
        storage::write(
            out,
            HybridAttitudeOutput {
                rate_sp: vec3_out(&o.rate_sp_b),
                q_e: quat_out(&o.q_e),
                jumps: o.jumps,
                h: o.h.as_i8(),
                jumped: o.jumped,
                fault,
            },
        );
        Ok(step_status(fault))
    })())
}

fn logic<S: Opaque<Value = AttitudeLaw<T>>, T: Real>(
    state: *const S,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    storage::write_logic(state, h, jumps, |law| law.state().logic)
}

fn reset<S: Opaque<Value = AttitudeLaw<T>>, T: Real>(state: *mut S, h: i8) -> HybridStatus {
    storage::status((|| {
        let h = logic_var(h).ok_or(HybridStatus::InvalidArgument)?;
        storage::get_mut(state)?.reset(AttitudeLawState::new(h));
        Ok(HybridStatus::Ok)
    })())
}

/// The thesis' attitude law (3.1.2): `K = (10, 10, 2.8)`, yaw weight 1, `+-10 rad/s`,
/// hysteresis `delta = 0.11`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_config_thesis(
    out: *mut HybridAttitudeConfigF32,
) -> HybridStatus {
    config_out(out, AttitudeConfig::thesis(SignRule::thesis_hybrid()))
}

/// `f64` twin of `hybrid_attitude_f32_config_thesis`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_config_thesis(
    out: *mut HybridAttitudeConfigF64,
) -> HybridStatus {
    config_out(out, AttitudeConfig::thesis(SignRule::thesis_hybrid()))
}

/// PX4 v1.12-v1.15 defaults: `K = (6.5, 6.5, 2.8)`, yaw weight 0.4, limits
/// `(220, 220, 200)` deg/s, PX4's baseline sign.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_config_px4_default(
    out: *mut HybridAttitudeConfigF32,
) -> HybridStatus {
    config_out(out, AttitudeConfig::px4_default(SignRule::Px4Canonical))
}

/// `f64` twin of `hybrid_attitude_f32_config_px4_default`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_config_px4_default(
    out: *mut HybridAttitudeConfigF64,
) -> HybridStatus {
    config_out(out, AttitudeConfig::px4_default(SignRule::Px4Canonical))
}

/// Validates `config` and the law's rate `rate_hz` (Hz) and fills `state` (`h = +1`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_init(
    state: *mut HybridAttitudeF32,
    config: *const HybridAttitudeConfigF32,
    rate_hz: f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// `f64` twin of `hybrid_attitude_f32_init`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_init(
    state: *mut HybridAttitudeF64,
    config: *const HybridAttitudeConfigF64,
    rate_hz: f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// Retunes in flight (PX4's `setProportionalGain`, `setRateLimit`): validates and keeps `h`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_set_config(
    state: *mut HybridAttitudeF32,
    config: *const HybridAttitudeConfigF32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// `f64` twin of `hybrid_attitude_f32_set_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_set_config(
    state: *mut HybridAttitudeF64,
    config: *const HybridAttitudeConfigF64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// The config in force.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_config(
    state: *const HybridAttitudeF32,
    out: *mut HybridAttitudeConfigF32,
) -> HybridStatus {
    get_config(state, out)
}

/// `f64` twin of `hybrid_attitude_f32_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_config(
    state: *const HybridAttitudeF64,
    out: *mut HybridAttitudeConfigF64,
) -> HybridStatus {
    get_config(state, out)
}

/// One attitude tick: `q` points to the measured `[w, x, y, z]` (4 values), body -> NED.
/// `HYBRID_STATUS_INPUT_FAULT` when `q` or the setpoint was unusable (the previous rate
/// setpoint is held and the logic not updated).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_step(
    state: *mut HybridAttitudeF32,
    q: *const f32,
    setpoint: *const HybridAttitudeSetpointF32,
    out: *mut HybridAttitudeOutputF32,
) -> HybridStatus {
    step(state, q.cast(), setpoint, out)
}

/// `f64` twin of `hybrid_attitude_f32_step`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_step(
    state: *mut HybridAttitudeF64,
    q: *const f64,
    setpoint: *const HybridAttitudeSetpointF64,
    out: *mut HybridAttitudeOutputF64,
) -> HybridStatus {
    step(state, q.cast(), setpoint, out)
}

/// The logic variable `h` (+1 or -1) and the jump counter.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_logic(
    state: *const HybridAttitudeF32,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    logic(state, h, jumps)
}

/// `f64` twin of `hybrid_attitude_f32_logic`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_logic(
    state: *const HybridAttitudeF64,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    logic(state, h, jumps)
}

/// Held outputs and jumps zero, `h` as given (+1 or -1).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f32_reset(
    state: *mut HybridAttitudeF32,
    h: i8,
) -> HybridStatus {
    reset(state, h)
}

/// `f64` twin of `hybrid_attitude_f32_reset`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_attitude_f64_reset(
    state: *mut HybridAttitudeF64,
    h: i8,
) -> HybridStatus {
    reset(state, h)
}
