//! Mayhew's hybrid torque law `tau = -c h eps_e - K_omega omega` (2.23), in N m.

use crate::status::{HybridConfigError, HybridStatus, refusal};
use crate::storage::{self, Opaque, opaque};
use crate::types::*;
use hybrid_core::{Controller, MayhewConfig, MayhewLaw, MayhewState, Measurement, Real, SignRule};

/// 64-bit words of `HybridMayhewF32`.
pub const HYBRID_MAYHEW_F32_WORDS: usize = 16;
/// Bytes of `HybridMayhewF32`.
pub const HYBRID_MAYHEW_F32_SIZE: usize = 8 * HYBRID_MAYHEW_F32_WORDS;
/// 64-bit words of `HybridMayhewF64`.
pub const HYBRID_MAYHEW_F64_WORDS: usize = 28;
/// Bytes of `HybridMayhewF64`.
pub const HYBRID_MAYHEW_F64_SIZE: usize = 8 * HYBRID_MAYHEW_F64_WORDS;

/// Mayhew's law in `f32`: opaque, caller-allocated, filled by `hybrid_mayhew_f32_init`.
#[repr(C)]
pub struct HybridMayhewF32 {
    storage: [u64; HYBRID_MAYHEW_F32_WORDS],
}

/// Mayhew's law in `f64`; see `HybridMayhewF32`.
#[repr(C)]
pub struct HybridMayhewF64 {
    storage: [u64; HYBRID_MAYHEW_F64_WORDS],
}

opaque!(
    HybridMayhewF32,
    MayhewLaw<f32>,
    HYBRID_MAYHEW_F32_WORDS,
    0x484d_5933
);
opaque!(
    HybridMayhewF64,
    MayhewLaw<f64>,
    HYBRID_MAYHEW_F64_WORDS,
    0x484d_5936
);

fn config_core<T: Real>(c: &HybridMayhewConfig<T>) -> Result<MayhewConfig<T>, HybridConfigError> {
    let sign_rule = match sign_rule(c.sign_rule, c.delta) {
        Some(rule @ SignRule::Hysteresis { .. }) => rule,
        _ => return Err(HybridConfigError::unknown("torque.sign_rule", c.sign_rule)),
    };
    Ok(MayhewConfig {
        c: c.c,
        k_omega: mat3(&c.k_omega),
        sign_rule,
    })
}

fn config_c<T: Real>(c: &MayhewConfig<T>) -> HybridMayhewConfig<T> {
    let (rule, delta) = sign_rule_out(&c.sign_rule);
    HybridMayhewConfig {
        c: c.c,
        k_omega: mat3_out(&c.k_omega),
        sign_rule: rule,
        delta,
    }
}

fn init<S: Opaque<Value = MayhewLaw<T>>, T: Real>(
    state: *mut S,
    config: *const HybridMayhewConfig<T>,
    rate_hz: T,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let law = MayhewLaw::new(config_core(&config)?, crate::cascade::period(rate_hz)?)?;
        storage::init(state, law)?;
        Ok(HybridStatus::Ok)
    })
}

fn set_config<S: Opaque<Value = MayhewLaw<T>>, T: Real>(
    state: *mut S,
    config: *const HybridMayhewConfig<T>,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        storage::get_mut(state)?.set_config(config_core(&config)?)?;
        Ok(HybridStatus::Ok)
    })
}

fn get_config<S: Opaque<Value = MayhewLaw<T>>, T: Real>(
    state: *const S,
    out: *mut HybridMayhewConfig<T>,
) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        storage::write(out, config_c(storage::get(state)?.config()));
        Ok(HybridStatus::Ok)
    })())
}

fn step<S: Opaque<Value = MayhewLaw<T>>, T: Real>(
    state: *mut S,
    measurement: *const HybridMeasurement<T>,
    q_d: *const [T; 4],
    out: *mut HybridMayhewOutput<T>,
) -> HybridStatus {
    storage::status((|| {
        let m = storage::read(measurement)?;
        let q_d = storage::read(q_d)?;
        storage::check_out(out)?;
        let law = storage::get_mut(state)?;
        let meas = Measurement {
            q_wb: quat(&m.q),
            omega_b: vec3(&m.omega),
            alpha_b: vec3(&m.alpha),
        };
        let o = law.step(&meas, &quat(&q_d));
        let fault = fault_bits(&o.fault);
        storage::write(
            out,
            HybridMayhewOutput {
                torque: vec3_out(&o.torque_b),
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

fn logic<S: Opaque<Value = MayhewLaw<T>>, T: Real>(
    state: *const S,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    storage::write_logic(state, h, jumps, |law| law.state().logic)
}

fn reset<S: Opaque<Value = MayhewLaw<T>>, T: Real>(state: *mut S, h: i8) -> HybridStatus {
    storage::status((|| {
        let h = logic_var(h).ok_or(HybridStatus::InvalidArgument)?;
        storage::get_mut(state)?.reset(MayhewState::new(h));
        Ok(HybridStatus::Ok)
    })())
}

/// The thesis' `mayhew_stabilization`: `c = 1`, `K_omega = 2 I`, `delta = 0.11`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_config_thesis(
    out: *mut HybridMayhewConfigF32,
) -> HybridStatus {
    storage::status(storage::check_out(out).map(|()| {
        storage::write(out, config_c(&MayhewConfig::thesis()));
        HybridStatus::Ok
    }))
}

/// `f64` twin of `hybrid_mayhew_f32_config_thesis`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_config_thesis(
    out: *mut HybridMayhewConfigF64,
) -> HybridStatus {
    storage::status(storage::check_out(out).map(|()| {
        storage::write(out, config_c(&MayhewConfig::thesis()));
        HybridStatus::Ok
    }))
}

/// Validates `config` (`sign_rule` must be `HYBRID_SIGN_HYSTERESIS`) and the loop rate
/// `rate_hz` (Hz) and fills `state` (`h = +1`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_init(
    state: *mut HybridMayhewF32,
    config: *const HybridMayhewConfigF32,
    rate_hz: f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// `f64` twin of `hybrid_mayhew_f32_init`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_init(
    state: *mut HybridMayhewF64,
    config: *const HybridMayhewConfigF64,
    rate_hz: f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, error)
}

/// Retunes in flight; keeps `h` and the jumps.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_set_config(
    state: *mut HybridMayhewF32,
    config: *const HybridMayhewConfigF32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// `f64` twin of `hybrid_mayhew_f32_set_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_set_config(
    state: *mut HybridMayhewF64,
    config: *const HybridMayhewConfigF64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// The config in force.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_config(
    state: *const HybridMayhewF32,
    out: *mut HybridMayhewConfigF32,
) -> HybridStatus {
    get_config(state, out)
}

/// `f64` twin of `hybrid_mayhew_f32_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_config(
    state: *const HybridMayhewF64,
    out: *mut HybridMayhewConfigF64,
) -> HybridStatus {
    get_config(state, out)
}

/// One tick: the measurement and the attitude to stabilize `q_d` (4 values `[w, x, y, z]`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_step(
    state: *mut HybridMayhewF32,
    measurement: *const HybridMeasurementF32,
    q_d: *const f32,
    out: *mut HybridMayhewOutputF32,
) -> HybridStatus {
    step(state, measurement, q_d.cast(), out)
}

/// `f64` twin of `hybrid_mayhew_f32_step`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_step(
    state: *mut HybridMayhewF64,
    measurement: *const HybridMeasurementF64,
    q_d: *const f64,
    out: *mut HybridMayhewOutputF64,
) -> HybridStatus {
    step(state, measurement, q_d.cast(), out)
}

/// The logic variable `h` (+1 or -1) and the jump counter.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_logic(
    state: *const HybridMayhewF32,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    logic(state, h, jumps)
}

/// `f64` twin of `hybrid_mayhew_f32_logic`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_logic(
    state: *const HybridMayhewF64,
    h: *mut i8,
    jumps: *mut u32,
) -> HybridStatus {
    logic(state, h, jumps)
}

/// Held torque and jumps zero, `h` as given (+1 or -1).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f32_reset(
    state: *mut HybridMayhewF32,
    h: i8,
) -> HybridStatus {
    reset(state, h)
}

/// `f64` twin of `hybrid_mayhew_f32_reset`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_mayhew_f64_reset(
    state: *mut HybridMayhewF64,
    h: i8,
) -> HybridStatus {
    reset(state, h)
}
