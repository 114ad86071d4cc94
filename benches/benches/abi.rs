//! What the C ABI costs over calling the core: one cascade tick (attitude law and rate PID,
//! `attitude_divider = 1`, the thesis' hybrid gains) called directly and through
//! `hybrid_cascade_f32_step` / `_f64_step` (pointer and tag checks, the C structs in and out).
//! Ids `abi/cascade_hybrid/<f32|f64>/<direct|c_abi>`.
//!
//! `cargo bench -p hybrid-benches --bench abi`

#![allow(unsafe_code)] // calling the C ABI is what is measured
#![allow(clippy::expect_used)]

use criterion::{Criterion, criterion_group, criterion_main};
use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{
    AttitudeSetpoint, Cascade, CascadeConfig, Controller, Measurement, SamplePeriod, SignRule,
};
use hybrid_core_c::*;
use std::hint::black_box;
use std::mem::MaybeUninit;
use std::time::Duration;

const Q: [f64; 4] = [0.05, 0.01, -0.02, 0.998];
const OMEGA: [f64; 3] = [0.1, -0.2, 0.3];
const Q_D: [f64; 4] = [1.0, 0.0, 0.0, 0.0];

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("abi");
    group.measurement_time(Duration::from_secs(3));

    let mut config = CascadeConfig::<f32>::thesis(SignRule::thesis_hybrid());
    config.attitude_divider = 1;
    let mut direct =
        Cascade::new(config, SamplePeriod::from_hz(1000.0).expect("period")).expect("cascade");
    let q = UnitQuaternion::new_unchecked(Quaternion::new(
        Q[0] as f32,
        Q[1] as f32,
        Q[2] as f32,
        Q[3] as f32,
    ));
    let meas = Measurement::new(
        q,
        Vector3::new(OMEGA[0] as f32, OMEGA[1] as f32, OMEGA[2] as f32),
    );
    let sp = AttitudeSetpoint::hold(UnitQuaternion::identity());
    group.bench_function("cascade_hybrid/f32/direct", |b| {
        b.iter(|| black_box(direct.step(black_box(&meas), black_box(&sp))))
    });

    let mut state = MaybeUninit::<HybridCascadeF32>::uninit();
    let mut c_config = MaybeUninit::<HybridCascadeConfigF32>::uninit();
    // SAFETY: valid pointers to local storage.
    unsafe {
        hybrid_cascade_f32_config_thesis(c_config.as_mut_ptr());
        let mut c_config = c_config.assume_init();
        c_config.attitude_divider = 1;
        assert_eq!(
            hybrid_cascade_f32_init(state.as_mut_ptr(), &c_config, 1000.0, std::ptr::null_mut()),
            HybridStatus::Ok
        );
    }
    let m = HybridMeasurementF32 {
        q: Q.map(|x| x as f32),
        omega: OMEGA.map(|x| x as f32),
        alpha: [0.0; 3],
    };
    let c_sp = HybridAttitudeSetpointF32 {
        q_d: Q_D.map(|x| x as f32),
        yaw_rate: 0.0,
    };
    let mut out = MaybeUninit::<HybridCascadeOutputF32>::uninit();
    group.bench_function("cascade_hybrid/f32/c_abi", |b| {
        // SAFETY: valid pointers; the state was initialized above.
        b.iter(|| unsafe {
            black_box(hybrid_cascade_f32_step(
                state.as_mut_ptr(),
                black_box(&m),
                black_box(&c_sp),
                out.as_mut_ptr(),
            ))
        })
    });

    let mut config = CascadeConfig::<f64>::thesis(SignRule::thesis_hybrid());
    config.attitude_divider = 1;
    let mut direct =
        Cascade::new(config, SamplePeriod::from_hz(1000.0).expect("period")).expect("cascade");
    let q = UnitQuaternion::new_unchecked(Quaternion::new(Q[0], Q[1], Q[2], Q[3]));
    let meas = Measurement::new(q, Vector3::from(OMEGA));
    let sp = AttitudeSetpoint::hold(UnitQuaternion::identity());
    group.bench_function("cascade_hybrid/f64/direct", |b| {
        b.iter(|| black_box(direct.step(black_box(&meas), black_box(&sp))))
    });
    let mut state = MaybeUninit::<HybridCascadeF64>::uninit();
    let mut c_config = MaybeUninit::<HybridCascadeConfigF64>::uninit();
    // SAFETY: valid pointers to local storage.
    unsafe {
        hybrid_cascade_f64_config_thesis(c_config.as_mut_ptr());
        let mut c_config = c_config.assume_init();
        c_config.attitude_divider = 1;
        assert_eq!(
            hybrid_cascade_f64_init(state.as_mut_ptr(), &c_config, 1000.0, std::ptr::null_mut()),
            HybridStatus::Ok
        );
    }
    let m = HybridMeasurementF64 {
        q: Q,
        omega: OMEGA,
        alpha: [0.0; 3],
    };
    let c_sp = HybridAttitudeSetpointF64 {
        q_d: Q_D,
        yaw_rate: 0.0,
    };
    let mut out = MaybeUninit::<HybridCascadeOutputF64>::uninit();
    group.bench_function("cascade_hybrid/f64/c_abi", |b| {
        // SAFETY: valid pointers; the state was initialized above.
        b.iter(|| unsafe {
            black_box(hybrid_cascade_f64_step(
                state.as_mut_ptr(),
                black_box(&m),
                black_box(&c_sp),
                out.as_mut_ptr(),
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
