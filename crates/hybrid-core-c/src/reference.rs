//! The S^3 reference filter (2.38): a second-order filter on the unit sphere that turns a
//! step in the attitude setpoint into a smooth `q_d`, `omega_d`, `omega_d_dot`.

use crate::status::{HybridConfigError, HybridStatus, refusal};
use crate::storage::{self, Opaque, opaque};
use crate::types::*;
use hybrid_core::nalgebra::UnitQuaternion;
use hybrid_core::{FilterDiscretization, Real, ReferenceFilter, ReferenceFilterConfig};

/// 64-bit words of `HybridReferenceF32`.
pub const HYBRID_REFERENCE_F32_WORDS: usize = 40;
/// Bytes of `HybridReferenceF32`.
pub const HYBRID_REFERENCE_F32_SIZE: usize = 8 * HYBRID_REFERENCE_F32_WORDS;
/// 64-bit words of `HybridReferenceF64`.
pub const HYBRID_REFERENCE_F64_WORDS: usize = 72;
/// Bytes of `HybridReferenceF64`.
pub const HYBRID_REFERENCE_F64_SIZE: usize = 8 * HYBRID_REFERENCE_F64_WORDS;

/// The filter in `f32`: opaque, caller-allocated, filled by `hybrid_reference_f32_init`.
#[repr(C)]
pub struct HybridReferenceF32 {
    storage: [u64; HYBRID_REFERENCE_F32_WORDS],
}

/// The filter in `f64`; see `HybridReferenceF32`.
#[repr(C)]
pub struct HybridReferenceF64 {
    storage: [u64; HYBRID_REFERENCE_F64_WORDS],
}

opaque!(
    HybridReferenceF32,
    ReferenceFilter<f32>,
    HYBRID_REFERENCE_F32_WORDS,
    0x4852_4633
);
opaque!(
    HybridReferenceF64,
    ReferenceFilter<f64>,
    HYBRID_REFERENCE_F64_WORDS,
    0x4852_4636
);

fn config_core<T: Real>(
    c: &HybridReferenceConfig<T>,
) -> Result<ReferenceFilterConfig<T>, HybridConfigError> {
    let discretization = match c.discretization {
        HYBRID_FILTER_FORWARD_EULER => FilterDiscretization::ForwardEuler,
        HYBRID_FILTER_EXPONENTIAL_MAP => FilterDiscretization::ExponentialMap,
        other => {
            return Err(HybridConfigError::unknown(
                "reference.discretization",
                other,
            ));
        }
    };
    Ok(ReferenceFilterConfig {
        natural_frequency: c.natural_frequency,
        damping: c.damping,
        k_r: mat3(&c.k_r),
        discretization,
    })
}

fn config_c<T: Real>(c: &ReferenceFilterConfig<T>) -> HybridReferenceConfig<T> {
    HybridReferenceConfig {
        natural_frequency: c.natural_frequency,
        damping: c.damping,
        k_r: mat3_out(&c.k_r),
        discretization: match c.discretization {
            FilterDiscretization::ForwardEuler => HYBRID_FILTER_FORWARD_EULER,
            FilterDiscretization::ExponentialMap => HYBRID_FILTER_EXPONENTIAL_MAP,
        },
    }
}

/// `q` read from C, or the identity when the pointer is null.
fn start<T: Real>(q: *const [T; 4]) -> Result<UnitQuaternion<T>, HybridStatus> {
    if q.is_null() {
        Ok(UnitQuaternion::identity())
    } else {
        storage::read(q).map(|q| quat(&q))
    }
}

fn init<S: Opaque<Value = ReferenceFilter<T>>, T: Real>(
    state: *mut S,
    config: *const HybridReferenceConfig<T>,
    rate_hz: T,
    q0: *const [T; 4],
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        let q0 = start(q0)?;
        let mut filter =
            ReferenceFilter::new(config_core(&config)?, crate::cascade::period(rate_hz)?)?;
        filter.reset_to(q0);
        storage::init(state, filter)?;
        Ok(HybridStatus::Ok)
    })
}

fn set_config<S: Opaque<Value = ReferenceFilter<T>>, T: Real>(
    state: *mut S,
    config: *const HybridReferenceConfig<T>,
    error: *mut HybridConfigError,
) -> HybridStatus {
    refusal::outcome(error, || {
        let config = storage::read(config)?;
        storage::get_mut(state)?.set_config(config_core(&config)?)?;
        Ok(HybridStatus::Ok)
    })
}

fn get_config<S: Opaque<Value = ReferenceFilter<T>>, T: Real>(
    state: *const S,
    out: *mut HybridReferenceConfig<T>,
) -> HybridStatus {
    storage::status((|| {
        storage::check_out(out)?;
        storage::write(out, config_c(storage::get(state)?.config()));
        Ok(HybridStatus::Ok)
    })())
}

fn step<S: Opaque<Value = ReferenceFilter<T>>, T: Real>(
    state: *mut S,
    q_sp: *const [T; 4],
    out: *mut HybridReferenceSample<T>,
) -> HybridStatus {
    storage::status((|| {
        let q_sp = storage::read(q_sp)?;
        storage::check_out(out)?;
        let filter = storage::get_mut(state)?;
        let s = filter.step(&quat(&q_sp));
        let fault = fault_bits(&filter.fault());
        storage::write(
            out,
            HybridReferenceSample {
                q_d: quat_out(&s.q_d),
                omega_d: vec3_out(&s.omega_d),
                omega_d_dot: vec3_out(&s.omega_d_dot),
                fault,
            },
        );
        Ok(step_status(fault))
    })())
}

fn reset_to<S: Opaque<Value = ReferenceFilter<T>>, T: Real>(
    state: *mut S,
    q: *const [T; 4],
) -> HybridStatus {
    storage::status((|| {
        let q = start(q)?;
        storage::get_mut(state)?.reset_to(q);
        Ok(HybridStatus::Ok)
    })())
}

/// The thesis' filter (2.38): `w_n = 20 rad/s`, `xi = 1`, `K_R = I`, forward Euler.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f32_config_thesis(
    out: *mut HybridReferenceConfigF32,
) -> HybridStatus {
    storage::status(storage::check_out(out).map(|()| {
        storage::write(out, config_c(&ReferenceFilterConfig::thesis()));
        HybridStatus::Ok
    }))
}

/// `f64` twin of `hybrid_reference_f32_config_thesis`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f64_config_thesis(
    out: *mut HybridReferenceConfigF64,
) -> HybridStatus {
    storage::status(storage::check_out(out).map(|()| {
        storage::write(out, config_c(&ReferenceFilterConfig::thesis()));
        HybridStatus::Ok
    }))
}

/// Validates `config` and the rate `rate_hz` (Hz); the filter starts at rest at `q0`
/// (4 values `[w, x, y, z]`; null for the identity; a NaN or zero one gives the identity).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f32_init(
    state: *mut HybridReferenceF32,
    config: *const HybridReferenceConfigF32,
    rate_hz: f32,
    q0: *const f32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, q0.cast(), error)
}

/// `f64` twin of `hybrid_reference_f32_init`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f64_init(
    state: *mut HybridReferenceF64,
    config: *const HybridReferenceConfigF64,
    rate_hz: f64,
    q0: *const f64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    init(state, config, rate_hz, q0.cast(), error)
}

/// Retunes in flight, keeping the filter's state.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f32_set_config(
    state: *mut HybridReferenceF32,
    config: *const HybridReferenceConfigF32,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// `f64` twin of `hybrid_reference_f32_set_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f64_set_config(
    state: *mut HybridReferenceF64,
    config: *const HybridReferenceConfigF64,
    error: *mut HybridConfigError,
) -> HybridStatus {
    set_config(state, config, error)
}

/// The config in force.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f32_config(
    state: *const HybridReferenceF32,
    out: *mut HybridReferenceConfigF32,
) -> HybridStatus {
    get_config(state, out)
}

/// `f64` twin of `hybrid_reference_f32_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f64_config(
    state: *const HybridReferenceF64,
    out: *mut HybridReferenceConfigF64,
) -> HybridStatus {
    get_config(state, out)
}

/// Advances one period with the setpoint `q_sp` (4 values) held over it; writes the sample at
/// the start of the period. An unusable `q_sp` reuses the last good one
/// (`HYBRID_STATUS_INPUT_FAULT`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f32_step(
    state: *mut HybridReferenceF32,
    q_sp: *const f32,
    out: *mut HybridReferenceSampleF32,
) -> HybridStatus {
    step(state, q_sp.cast(), out)
}

/// `f64` twin of `hybrid_reference_f32_step`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f64_step(
    state: *mut HybridReferenceF64,
    q_sp: *const f64,
    out: *mut HybridReferenceSampleF64,
) -> HybridStatus {
    step(state, q_sp.cast(), out)
}

/// Restarts at rest at `q` (4 values; null for the identity).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f32_reset_to(
    state: *mut HybridReferenceF32,
    q: *const f32,
) -> HybridStatus {
    reset_to(state, q.cast())
}

/// `f64` twin of `hybrid_reference_f32_reset_to`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn hybrid_reference_f64_reset_to(
    state: *mut HybridReferenceF64,
    q: *const f64,
) -> HybridStatus {
    reset_to(state, q.cast())
}
