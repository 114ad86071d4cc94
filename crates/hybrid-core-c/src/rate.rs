//! PX4's rate PID alone (`RateControl`): body-rate setpoint and measurement in, normalized
//! torque out, with PX4's integrator (fade above 400 deg/s of error, anti-windup on the
//! reported saturation, limit) and derivative on the measured angular acceleration.

use crate::status::{HybridConfigError, HybridStatus, refusal};
use crate::storage::{self, Opaque, opaque};
use crate::types::*;
use hybrid_core::nalgebra::Vector3;
use hybrid_core::{RatePid, RatePidConfig, RatePidState, Real, SamplePeriod};

/// 64-bit words of `HybridRateF32`.
pub const HYBRID_RATE_F32_WORDS: usize = 16;
/// Bytes of `HybridRateF32`.
pub const HYBRID_RATE_F32_SIZE: usize = 8 * HYBRID_RATE_F32_WORDS;
/// 64-bit words of `HybridRateF64`.
pub const HYBRID_RATE_F64_WORDS: usize = 28;
/// Bytes of `HybridRateF64`.
pub const HYBRID_RATE_F64_SIZE: usize = 8 * HYBRID_RATE_F64_WORDS;

/// The rate PID in `f32`: opaque, caller-allocated, filled by `hybrid_rate_f32_init`.
#[repr(C)]
pub struct HybridRateF32 {
    storage: [u64; HYBRID_RATE_F32_WORDS],
}

/// The rate PID in `f64`; see `HybridRateF32`.
#[repr(C)]
pub struct HybridRateF64 {
    storage: [u64; HYBRID_RATE_F64_WORDS],
}

opaque!(
    HybridRateF32,
    RatePid<f32>,
    HYBRID_RATE_F32_WORDS,
    0x4852_5433
);
opaque!(
    HybridRateF64,
    RatePid<f64>,
    HYBRID_RATE_F64_WORDS,
    0x4852_5436
);

pub(crate) fn rate_config_core<T: Real>(c: &HybridRateConfig<T>) -> RatePidConfig<T> {
    RatePidConfig {
        gain_p: vec3(&c.gain_p),
        gain_i: vec3(&c.gain_i),
        gain_d: vec3(&c.gain_d),
        gain_ff: vec3(&c.gain_ff),
        integrator_limit: vec3(&c.integrator_limit),
    }
}

pub(crate) fn rate_config_c<T: Real>(c: &RatePidConfig<T>) -> HybridRateConfig<T> {
    HybridRateConfig {
        gain_p: vec3_out(&c.gain_p),
        gain_i: vec3_out(&c.gain_i),
        gain_d: vec3_out(&c.gain_d),
        gain_ff: vec3_out(&c.gain_ff),
        integrator_limit: vec3_out(&c.integrator_limit),
    }
}

fn config_out<T: Real>(out: *mut HybridRateConfig<T>, c: RatePidConfig<T>) -> HybridStatus {
    storage::status(storage::check_out(out).map(|()| {
        storage::write(out, rate_config_c(&c));
        HybridStatus::Ok
    }))
}

fn init<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    config: *const HybridRateConfig<T>,
    rate_hz: T,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let pid = RatePid::new(rate_config_core(&config), crate::cascade::period(rate_hz)?)?;
        storage::init(state, pid)?;
        Ok(HybridStatus::Ok)
    })
}

fn set_config<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    config: *const HybridRateConfig<T>,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        storage::get_mut(state)?.set_config(rate_config_core(&config))?;
        Ok(HybridStatus::Ok)
    })
}

fn set_rate<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    rate_hz: T,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let period = crate::cascade::period(rate_hz)?;
        move_to(state, period)
    })
}

fn set_period<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    dt: T,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let period = SamplePeriod::new(dt)?;
        move_to(state, period)
    })
}

/// The PID at a new period, gains, integrator and flags kept.
fn move_to<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    period: SamplePeriod<T>,
) -> Result<HybridStatus, refusal::Refusal> {
    {
        let pid = storage::get_mut(state)?;
        let mut moved = RatePid::new(*pid.config(), period)?;
        moved.reset(pid.state());
        *pid = moved;
        Ok(HybridStatus::Ok)
    }
}

fn reset_axes<S: Opaque<Value = RatePid<T>>, T: Real>(state: *mut S, axes: u8) -> HybridStatus {
    storage::status((|| {
        if axes & !(HYBRID_AXIS_ROLL | HYBRID_AXIS_PITCH | HYBRID_AXIS_YAW) != 0 {
            return Err(HybridStatus::InvalidArgument);
        }
        let pid = storage::get_mut(state)?;
        let mut kept = pid.state();
        for (k, bit) in [HYBRID_AXIS_ROLL, HYBRID_AXIS_PITCH, HYBRID_AXIS_YAW]
            .into_iter()
            .enumerate()
        {
            if axes & bit != 0 {
                kept.integral[k] = T::zero();
            }
        }
        pid.reset(kept);
        Ok(HybridStatus::Ok)
    })())
}

fn get_config<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *const S,
    out: *mut HybridRateConfig<T>,
) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        storage::write(out, rate_config_c(storage::get(state)?.config()));
        Ok(HybridStatus::Ok)
    })())
}

fn update<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    omega: *const [T; 3],
    rate_sp: *const [T; 3],
    alpha: *const [T; 3],
    landed: bool,
    out: *mut HybridRateOutput<T>,
) -> HybridStatus {
    storage::status((|| {
        let omega = storage::read(omega)?;
        let rate_sp = storage::read(rate_sp)?;
        let alpha = if alpha.is_null() {
            [T::zero(); 3]
        } else {
            storage::read(alpha)?
        };
        storage::check_out(out)?;
        let pid = storage::get_mut(state)?;
        let o = pid.update(&vec3(&omega), &vec3(&rate_sp), &vec3(&alpha), landed);
        let fault = fault_bits(&o.fault);
        storage::write(
            out,
            HybridRateOutput {
                torque: vec3_out(&o.torque),
                p: vec3_out(&o.p),
                i: vec3_out(&o.i),
                d: vec3_out(&o.d),
                ff: vec3_out(&o.ff),
                fault,
            },
        );
        Ok(step_status(fault))
    })())
}

fn set_saturation<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *mut S,
    positive: u8,
    negative: u8,
) -> HybridStatus {
    storage::status(storage::get_mut(state).map(|pid| {
        pid.set_saturation(saturation(positive, negative));
        HybridStatus::Ok
    }))
}

fn reset<S: Opaque<Value = RatePid<T>>, T: Real>(state: *mut S) -> HybridStatus {
    storage::status(storage::get_mut(state).map(|pid| {
        pid.reset(RatePidState::default());
        HybridStatus::Ok
    }))
}

fn integral<S: Opaque<Value = RatePid<T>>, T: Real>(
    state: *const S,
    out: *mut [T; 3],
) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        let i: Vector3<T> = storage::get(state)?.state().integral;
        storage::write(out, vec3_out(&i));
        Ok(HybridStatus::Ok)
    })())
}

/// PX4 defaults (v1.12 to main): P `(0.15, 0.15, 0.2)`, I `(0.2, 0.2, 0.1)`,
/// D `(0.003, 0.003, 0)`, FF 0, integrator limit 0.3.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_config_px4_default(
    out: *mut HybridRateConfigF32,
) -> HybridStatus {
    config_out(out, RatePidConfig::px4_default())
}

/// `f64` twin of `hybrid_rate_f32_config_px4_default`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_config_px4_default(
    out: *mut HybridRateConfigF64,
) -> HybridStatus {
    config_out(out, RatePidConfig::px4_default())
}

/// The thesis' Table 3.2: P `(0.08, 0.08, 0.2)`, I `(0.05, 0.05, 0.1)`,
/// D `(0.0015, 0.0015, 0)`, FF 0, integrator limit 0.3.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_config_thesis(
    out: *mut HybridRateConfigF32,
) -> HybridStatus {
    config_out(out, RatePidConfig::thesis_table_3_2())
}

/// `f64` twin of `hybrid_rate_f32_config_thesis`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_config_thesis(
    out: *mut HybridRateConfigF64,
) -> HybridStatus {
    config_out(out, RatePidConfig::thesis_table_3_2())
}

/// Validates `config` and the loop rate `rate_hz` (Hz) and fills `state` (integrator 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_init(
    state: *mut HybridRateF32,
    config: *const HybridRateConfigF32,
    rate_hz: f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// `f64` twin of `hybrid_rate_f32_init`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_init(
    state: *mut HybridRateF64,
    config: *const HybridRateConfigF64,
    rate_hz: f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// Retunes in flight (PX4's `setPidGains`, `setIntegratorLimit`, `setFeedForwardGain`);
/// the integrator is kept.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_set_config(
    state: *mut HybridRateF32,
    config: *const HybridRateConfigF32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// `f64` twin of `hybrid_rate_f32_set_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_set_config(
    state: *mut HybridRateF64,
    config: *const HybridRateConfigF64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// Changes the loop rate `rate_hz` (Hz) (finite, > 0), keeping the gains, the integrator and
/// the saturation flags (for callers that pass a measured `dt`, as PX4's `RateControl` does).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_set_rate(
    state: *mut HybridRateF32,
    rate_hz: f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_rate(state, rate_hz, error)
}

/// `f64` twin of `hybrid_rate_f32_set_rate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_set_rate(
    state: *mut HybridRateF64,
    rate_hz: f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_rate(state, rate_hz, error)
}

/// Changes the loop period to `dt` seconds (finite, > 0), keeping the gains, the integrator
/// and the saturation flags: for callers that pass a measured `dt` on every call (PX4's
/// `RateControl::update`), without the rounding of `1 / (1 / dt)`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_set_period(
    state: *mut HybridRateF32,
    dt: f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_period(state, dt, error)
}

/// `f64` twin of `hybrid_rate_f32_set_period`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_set_period(
    state: *mut HybridRateF64,
    dt: f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_period(state, dt, error)
}

/// Zeroes the integrator on the `HYBRID_AXIS_*` bits of `axes` and keeps everything else
/// (the other axes, the held torque, the saturation flags): PX4's `resetIntegral()` with all
/// three bits, `resetIntegral(axis)` with one. Other bits: `HYBRID_STATUS_INVALID_ARGUMENT`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_reset_axes(
    state: *mut HybridRateF32,
    axes: u8,
) -> HybridStatus {
    reset_axes(state, axes)
}

/// `f64` twin of `hybrid_rate_f32_reset_axes`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_reset_axes(
    state: *mut HybridRateF64,
    axes: u8,
) -> HybridStatus {
    reset_axes(state, axes)
}

/// The config in force.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_config(
    state: *const HybridRateF32,
    out: *mut HybridRateConfigF32,
) -> HybridStatus {
    get_config(state, out)
}

/// `f64` twin of `hybrid_rate_f32_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_config(
    state: *const HybridRateF64,
    out: *mut HybridRateConfigF64,
) -> HybridStatus {
    get_config(state, out)
}

/// One step (PX4 `RateControl::update`): `omega` the measured body rate [rad/s], `rate_sp`
/// the setpoint [rad/s], `alpha` the angular acceleration [rad/s^2] (3 values each;
/// `alpha` may be null for zero); `landed` freezes the integrator. A non-finite input holds
/// the previous torque with the integrator frozen (`HYBRID_STATUS_INPUT_FAULT`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_update(
    state: *mut HybridRateF32,
    omega: *const f32,
    rate_sp: *const f32,
    alpha: *const f32,
    landed: bool,
    out: *mut HybridRateOutputF32,
) -> HybridStatus {
    update(
        state,
        omega.cast(),
        rate_sp.cast(),
        alpha.cast(),
        landed,
        out,
    )
}

/// `f64` twin of `hybrid_rate_f32_update`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_update(
    state: *mut HybridRateF64,
    omega: *const f64,
    rate_sp: *const f64,
    alpha: *const f64,
    landed: bool,
    out: *mut HybridRateOutputF64,
) -> HybridStatus {
    update(
        state,
        omega.cast(),
        rate_sp.cast(),
        alpha.cast(),
        landed,
        out,
    )
}

/// Actuator saturation for the next integrator update (`HYBRID_AXIS_*` masks; PX4
/// `setSaturationStatus`); replaces the previous flags.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_set_saturation(
    state: *mut HybridRateF32,
    positive: u8,
    negative: u8,
) -> HybridStatus {
    set_saturation(state, positive, negative)
}

/// `f64` twin of `hybrid_rate_f32_set_saturation`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_set_saturation(
    state: *mut HybridRateF64,
    positive: u8,
    negative: u8,
) -> HybridStatus {
    set_saturation(state, positive, negative)
}

/// Integrator, held torque and saturation flags zero (a re-arm; PX4's `resetIntegral`, which
/// keeps the flags, is `hybrid_rate_f32_reset_axes` with all three axes).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_reset(state: *mut HybridRateF32) -> HybridStatus {
    reset(state)
}

/// `f64` twin of `hybrid_rate_f32_reset`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_reset(state: *mut HybridRateF64) -> HybridStatus {
    reset(state)
}

/// The integrator (3 values written to `out`; PX4 v1.15 reads it through
/// `getRateControlStatus`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f32_integral(
    state: *const HybridRateF32,
    out: *mut f32,
) -> HybridStatus {
    integral(state, out.cast())
}

/// `f64` twin of `hybrid_rate_f32_integral`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_rate_f64_integral(
    state: *const HybridRateF64,
    out: *mut f64,
) -> HybridStatus {
    integral(state, out.cast())
}
