//! The cascades (baseline, hybrid, continuous): attitude P law -> PX4 rate PID -> `+-1`.
//!
//! `hybrid_cascade_f32_step` runs at the rate-loop rate given to `*_init`; the attitude law
//! runs on every `attitude_divider`-th call (the first included), as PX4 runs
//! `mc_att_control` on attitude updates and `mc_rate_control` on gyro updates.

use crate::attitude::{attitude_config_c, attitude_config_core};
use crate::rate::{rate_config_c, rate_config_core};
use crate::status::{HybridConfigError, HybridStatus, refusal};
use crate::storage::{self, Opaque, opaque};
use crate::types::*;
use hybrid_core::{
    AttitudeSetpoint, Cascade, CascadeConfig, CascadeState, Controller, Measurement, Real,
    SamplePeriod, SignRule,
};

/// 64-bit words of `HybridCascadeF32`.
pub const HYBRID_CASCADE_F32_WORDS: usize = 32;
/// Bytes of `HybridCascadeF32`.
pub const HYBRID_CASCADE_F32_SIZE: usize = 8 * HYBRID_CASCADE_F32_WORDS;
/// 64-bit words of `HybridCascadeF64`.
pub const HYBRID_CASCADE_F64_WORDS: usize = 60;
/// Bytes of `HybridCascadeF64`.
pub const HYBRID_CASCADE_F64_SIZE: usize = 8 * HYBRID_CASCADE_F64_WORDS;

/// A cascade in `f32`: opaque, caller-allocated (`static HybridCascadeF32 c;`), filled by
/// `hybrid_cascade_f32_init`.
#[repr(C)]
pub struct HybridCascadeF32 {
    storage: [u64; HYBRID_CASCADE_F32_WORDS],
}

/// A cascade in `f64`; see `HybridCascadeF32`.
#[repr(C)]
pub struct HybridCascadeF64 {
    storage: [u64; HYBRID_CASCADE_F64_WORDS],
}

opaque!(
    HybridCascadeF32,
    Cascade<f32>,
    HYBRID_CASCADE_F32_WORDS,
    0x4843_5333
);
opaque!(
    HybridCascadeF64,
    Cascade<f64>,
    HYBRID_CASCADE_F64_WORDS,
    0x4843_5336
);

pub(crate) fn cascade_config_core<T: Real>(
    c: &HybridCascadeConfig<T>,
) -> Result<CascadeConfig<T>, HybridConfigError> {
    Ok(CascadeConfig {
        attitude: attitude_config_core(&c.attitude)?,
        rate: rate_config_core(&c.rate),
        attitude_divider: c.attitude_divider,
    })
}

pub(crate) fn cascade_config_c<T: Real>(c: &CascadeConfig<T>) -> HybridCascadeConfig<T> {
    HybridCascadeConfig {
        attitude: attitude_config_c(&c.attitude),
        rate: rate_config_c(&c.rate),
        attitude_divider: c.attitude_divider,
    }
}

/// The loop period of `rate_hz`, or the error naming it.
pub(crate) fn period<T: Real>(rate_hz: T) -> Result<SamplePeriod<T>, HybridConfigError> {
    SamplePeriod::from_hz(rate_hz).map_err(|e| HybridConfigError::from_core(&e))
}

fn config_out<T: Real>(out: *mut HybridCascadeConfig<T>, c: CascadeConfig<T>) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        storage::write(out, cascade_config_c(&c));
        Ok(HybridStatus::Ok)
    })())
}

fn init<S: Opaque<Value = Cascade<T>>, T: Real>(
    state: *mut S,
    config: *const HybridCascadeConfig<T>,
    rate_hz: T,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let ctrl = Cascade::new(cascade_config_core(&config)?, period(rate_hz)?)?;
        storage::init(state, ctrl)?;
        Ok(HybridStatus::Ok)
    })
}

fn set_config<S: Opaque<Value = Cascade<T>>, T: Real>(
    state: *mut S,
    config: *const HybridCascadeConfig<T>,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let ctrl = storage::get_mut(state)?;
        let mut retuned = ctrl.clone();
        retuned.set_config(cascade_config_core(&config)?)?;
        *ctrl = retuned;
        Ok(HybridStatus::Ok)
    })
}

fn get_config<S: Opaque<Value = Cascade<T>>, T: Real>(
    state: *const S,
    out: *mut HybridCascadeConfig<T>,
) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        let ctrl = storage::get(state)?;
        storage::write(out, cascade_config_c(&ctrl.config()));
        Ok(HybridStatus::Ok)
    })())
}

fn step<S: Opaque<Value = Cascade<T>>, T: Real>(
    state: *mut S,
    measurement: *const HybridMeasurement<T>,
    setpoint: *const HybridAttitudeSetpoint<T>,
    out: *mut HybridCascadeOutput<T>,
) -> HybridStatus {
    storage::status((|| {
        let m = storage::read(measurement)?;
        let sp = storage::read(setpoint)?;
        storage::check_out(out)?;
        let ctrl = storage::get_mut(state)?;
        let meas = Measurement {
            q_wb: quat(&m.q),
            omega_b: vec3(&m.omega),
            alpha_b: vec3(&m.alpha),
        };
        let setpoint = AttitudeSetpoint {
            q_wb: quat(&sp.q_d),
            yaw_rate: sp.yaw_rate,
        };
        let o = ctrl.step(&meas, &setpoint);
        let fault = fault_bits(&o.fault);
        storage::write(
            out,
            HybridCascadeOutput {
                moments: vec3_out(&o.moments),
                rate_sp: vec3_out(&o.rate_sp_b),
                q_e: quat_out(&o.q_e),
                torque: vec3_out(&o.rate_pid.torque),
                jumps: o.jumps,
                h: o.h.as_i8(),
                jumped: o.jumped,
                attitude_tick: o.attitude_tick,
                fault,
                saturated_positive: axis_bits(&o.saturation.positive),
                saturated_negative: axis_bits(&o.saturation.negative),
            },
        );
        Ok(step_status(fault))
    })())
}

fn set_landed<S: Opaque<Value = Cascade<T>>, T: Real>(state: *mut S, landed: bool) -> HybridStatus {
    storage::status(storage::get_mut(state).map(|c| {
        c.set_landed(landed);
        HybridStatus::Ok
    }))
}

fn set_mixer_saturation<S: Opaque<Value = Cascade<T>>, T: Real>(
    state: *mut S,
    positive: u8,
    negative: u8,
) -> HybridStatus {
    storage::status(storage::get_mut(state).map(|c| {
        c.set_mixer_saturation(saturation(positive, negative));
        HybridStatus::Ok
    }))
}

fn logic<S: Opaque<Value = Cascade<T>>, T: Real>(
    state: *const S,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    storage::write_logic(state, h, jumps, |law| law.state().attitude.logic)
}

fn reset<S: Opaque<Value = Cascade<T>>, T: Real>(state: *mut S, h: i8) -> HybridStatus {
    storage::status((|| {
        let h = logic_var(h).ok_or(HybridStatus::InvalidArgument)?;
        let ctrl = storage::get_mut(state)?;
        ctrl.reset(CascadeState::new(h));
        Ok(HybridStatus::Ok)
    })())
}

/// The thesis' yaw-180 cascade (3.1.2) with the hybrid sign: attitude gains
/// `(10, 10, 2.8)`, yaw weight 1, `+-10 rad/s`, rate PID of Table 3.2, `delta = 0.11`,
/// attitude law every 4 ticks. Set `attitude.sign_rule` to `HYBRID_SIGN_PX4_CANONICAL` for
/// the baseline.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_config_thesis(
    out: *mut HybridCascadeConfigF32,
) -> HybridStatus {
    config_out(out, CascadeConfig::thesis(SignRule::thesis_hybrid()))
}

/// `f64` twin of `hybrid_cascade_f32_config_thesis`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_config_thesis(
    out: *mut HybridCascadeConfigF64,
) -> HybridStatus {
    config_out(out, CascadeConfig::thesis(SignRule::thesis_hybrid()))
}

/// PX4 v1.12-v1.15 default gains and limits (`K = (6.5, 6.5, 2.8)`, yaw weight 0.4, rate
/// limits `(220, 220, 200)` deg/s, PX4's rate PID) with PX4's baseline sign.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_config_px4_default(
    out: *mut HybridCascadeConfigF32,
) -> HybridStatus {
    config_out(out, CascadeConfig::px4_default(SignRule::Px4Canonical))
}

/// `f64` twin of `hybrid_cascade_f32_config_px4_default`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_config_px4_default(
    out: *mut HybridCascadeConfigF64,
) -> HybridStatus {
    config_out(out, CascadeConfig::px4_default(SignRule::Px4Canonical))
}

/// Validates `config` and the rate-loop rate `rate_hz` (Hz) (finite, > 0) and fills
/// `state` (`h = +1`, no jumps). On `HYBRID_STATUS_INVALID_CONFIG`, `error` (may be null)
/// names the field and `state` is untouched.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_init(
    state: *mut HybridCascadeF32,
    config: *const HybridCascadeConfigF32,
    rate_hz: f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// `f64` twin of `hybrid_cascade_f32_init`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_init(
    state: *mut HybridCascadeF64,
    config: *const HybridCascadeConfigF64,
    rate_hz: f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// Retunes in flight: validates `config`, keeps `h`, the jumps and the integrator (the
/// divider phase restarts if the divider changed). Refused configs change nothing.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_set_config(
    state: *mut HybridCascadeF32,
    config: *const HybridCascadeConfigF32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// `f64` twin of `hybrid_cascade_f32_set_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_set_config(
    state: *mut HybridCascadeF64,
    config: *const HybridCascadeConfigF64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// The config in force.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_config(
    state: *const HybridCascadeF32,
    out: *mut HybridCascadeConfigF32,
) -> HybridStatus {
    get_config(state, out)
}

/// `f64` twin of `hybrid_cascade_f32_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_config(
    state: *const HybridCascadeF64,
    out: *mut HybridCascadeConfigF64,
) -> HybridStatus {
    get_config(state, out)
}

/// One rate-loop tick. Returns `HYBRID_STATUS_OK`, or `HYBRID_STATUS_INPUT_FAULT` when an
/// input was unusable (the output is written either way; its moments are then the held
/// ones, never NaN). The attitude quaternions are read on attitude ticks only (every
/// `attitude_divider`-th call), so a NaN `q` shows on the next attitude tick; the rates on
/// every tick.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_step(
    state: *mut HybridCascadeF32,
    measurement: *const HybridMeasurementF32,
    setpoint: *const HybridAttitudeSetpointF32,
    out: *mut HybridCascadeOutputF32,
) -> HybridStatus {
    step(state, measurement, setpoint, out)
}

/// `f64` twin of `hybrid_cascade_f32_step`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_step(
    state: *mut HybridCascadeF64,
    measurement: *const HybridMeasurementF64,
    setpoint: *const HybridAttitudeSetpointF64,
    out: *mut HybridCascadeOutputF64,
) -> HybridStatus {
    step(state, measurement, setpoint, out)
}

/// Landed: the rate integrator is frozen (not reset) while true (PX4 `landed`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_set_landed(
    state: *mut HybridCascadeF32,
    landed: bool,
) -> HybridStatus {
    set_landed(state, landed)
}

/// `f64` twin of `hybrid_cascade_f32_set_landed`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_set_landed(
    state: *mut HybridCascadeF64,
    landed: bool,
) -> HybridStatus {
    set_landed(state, landed)
}

/// The mixer's saturation after the last step (`HYBRID_AXIS_*` masks), merged with the
/// cascade's own clamp flags for the next integrator update (PX4 `setSaturationStatus`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_set_mixer_saturation(
    state: *mut HybridCascadeF32,
    positive: u8,
    negative: u8,
) -> HybridStatus {
    set_mixer_saturation(state, positive, negative)
}

/// `f64` twin of `hybrid_cascade_f32_set_mixer_saturation`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_set_mixer_saturation(
    state: *mut HybridCascadeF64,
    positive: u8,
    negative: u8,
) -> HybridStatus {
    set_mixer_saturation(state, positive, negative)
}

/// The logic variable `h` (+1 or -1) and the jump counter.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_logic(
    state: *const HybridCascadeF32,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    logic(state, h, jumps)
}

/// `f64` twin of `hybrid_cascade_f32_logic`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_logic(
    state: *const HybridCascadeF64,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    logic(state, h, jumps)
}

/// Re-arm: integrator, held outputs and jumps zero, `h` as given (+1 or -1, else
/// `HYBRID_STATUS_INVALID_ARGUMENT`), the attitude law due on the next call. The landed flag
/// and the config are kept.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f32_reset(
    state: *mut HybridCascadeF32,
    h: i8,
) -> HybridStatus {
    reset(state, h)
}

/// `f64` twin of `hybrid_cascade_f32_reset`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_cascade_f64_reset(
    state: *mut HybridCascadeF64,
    h: i8,
) -> HybridStatus {
    reset(state, h)
}
