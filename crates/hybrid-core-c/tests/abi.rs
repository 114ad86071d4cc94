//! The ABI is the core: every law called through the C functions gives the bits the core
//! gives when called directly (f32 and f64, random input sequences, NaN and infinities
//! included), and no input makes a cascade emit a non-finite moment.

#![allow(unsafe_code)] // calling the C ABI is the point of these tests
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeSetpoint, Cascade, CascadeConfig, Controller,
    MayhewConfig, MayhewLaw, Measurement, RatePid, RatePidConfig, ReferenceFilter,
    ReferenceFilterConfig, SamplePeriod, SignRule,
};
use hybrid_core_c::*;
use proptest::prelude::*;
use std::mem::MaybeUninit;

fn uq(q: [f32; 4]) -> UnitQuaternion<f32> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

fn uq64(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// A float that is mostly ordinary, sometimes NaN, infinite, zero or huge.
fn wild() -> impl Strategy<Value = f32> {
    prop_oneof![
        8 => -1.5f32..1.5,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(0.0f32),
        1 => Just(1e30f32),
    ]
}

fn tick() -> impl Strategy<Value = ([f32; 4], [f32; 3], [f32; 4])> {
    (
        [wild(), wild(), wild(), wild()],
        [wild(), wild(), wild()],
        [-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0],
    )
}

fn bits3(v: &Vector3<f32>) -> [u32; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn bits_arr(v: &[f32; 3]) -> [u32; 3] {
    [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_cascade_through_the_abi_is_the_core(
        ticks in prop::collection::vec(tick(), 1..60),
        hybrid in any::<bool>(),
    ) {
        let rule = if hybrid { SignRule::thesis_hybrid() } else { SignRule::Px4Canonical };
        let mut core = Cascade::new(CascadeConfig::px4_default(rule), SamplePeriod::from_hz(1000.0).unwrap()).unwrap();
        let mut config = MaybeUninit::<HybridCascadeConfigF32>::uninit();
        let mut state = MaybeUninit::<HybridCascadeF32>::uninit();
        unsafe {
            assert_eq!(hybrid_cascade_f32_config_px4_default(config.as_mut_ptr()), HybridStatus::Ok);
            let mut config = config.assume_init();
            if hybrid {
                config.attitude.sign_rule = HYBRID_SIGN_HYSTERESIS;
                config.attitude.delta = 0.11;
            }
            assert_eq!(
                hybrid_cascade_f32_init(state.as_mut_ptr(), &config, 1000.0, std::ptr::null_mut()),
                HybridStatus::Ok
            );
        }
        for (q, omega, q_d) in ticks {
            let m = HybridMeasurementF32 { q, omega, alpha: [0.0; 3] };
            let sp = HybridAttitudeSetpointF32 { q_d, yaw_rate: 0.1 };
            let mut out = MaybeUninit::<HybridCascadeOutputF32>::uninit();
            let status = unsafe { hybrid_cascade_f32_step(state.as_mut_ptr(), &m, &sp, out.as_mut_ptr()) };
            let out = unsafe { out.assume_init() };
            let expected = core.step(
                &Measurement::new(uq(q), Vector3::from(omega)),
                &AttitudeSetpoint { q_wb: uq(q_d), yaw_rate: 0.1 },
            );
            prop_assert_eq!(bits_arr(&out.moments), bits3(&expected.moments));
            prop_assert_eq!(bits_arr(&out.rate_sp), bits3(&expected.rate_sp_b));
            prop_assert_eq!(out.h, expected.h.as_i8());
            prop_assert_eq!(out.jumps, expected.jumps);
            prop_assert_eq!(status == HybridStatus::InputFault, expected.fault.any());
            prop_assert!(out.moments.iter().all(|m| m.is_finite() && m.abs() <= 1.0));
        }
    }

    #[test]
    fn the_attitude_law_and_the_rate_pid_through_the_abi_are_the_core(
        ticks in prop::collection::vec(tick(), 1..40),
    ) {
        let period = SamplePeriod::from_hz(250.0).unwrap();
        let mut law = AttitudeLaw::new(AttitudeConfig::px4_default(SignRule::thesis_hybrid()), period).unwrap();
        let mut pid = RatePid::new(RatePidConfig::px4_default(), period).unwrap();
        let mut a_state = MaybeUninit::<HybridAttitudeF32>::uninit();
        let mut r_state = MaybeUninit::<HybridRateF32>::uninit();
        unsafe {
            let mut ac = MaybeUninit::<HybridAttitudeConfigF32>::uninit();
            hybrid_attitude_f32_config_px4_default(ac.as_mut_ptr());
            let mut ac = ac.assume_init();
            ac.sign_rule = HYBRID_SIGN_HYSTERESIS;
            ac.delta = 0.11;
            assert_eq!(hybrid_attitude_f32_init(a_state.as_mut_ptr(), &ac, 250.0, std::ptr::null_mut()), HybridStatus::Ok);
            let mut rc = MaybeUninit::<HybridRateConfigF32>::uninit();
            hybrid_rate_f32_config_px4_default(rc.as_mut_ptr());
            assert_eq!(hybrid_rate_f32_init(r_state.as_mut_ptr(), rc.as_ptr(), 250.0, std::ptr::null_mut()), HybridStatus::Ok);
        }
        for (q, omega, q_d) in ticks {
            let sp = HybridAttitudeSetpointF32 { q_d, yaw_rate: 0.0 };
            let mut out = MaybeUninit::<HybridAttitudeOutputF32>::uninit();
            unsafe { hybrid_attitude_f32_step(a_state.as_mut_ptr(), q.as_ptr(), &sp, out.as_mut_ptr()) };
            let out = unsafe { out.assume_init() };
            let expected = law.step(&uq(q), &AttitudeSetpoint::hold(uq(q_d)));
            prop_assert_eq!(bits_arr(&out.rate_sp), bits3(&expected.rate_sp_b));
            prop_assert_eq!(out.h, expected.h.as_i8());

            let mut rout = MaybeUninit::<HybridRateOutputF32>::uninit();
            unsafe {
                hybrid_rate_f32_update(r_state.as_mut_ptr(), omega.as_ptr(), out.rate_sp.as_ptr(), std::ptr::null(), false, rout.as_mut_ptr())
            };
            let rout = unsafe { rout.assume_init() };
            let rexp = pid.update(&Vector3::from(omega), &expected.rate_sp_b, &Vector3::zeros(), false);
            prop_assert_eq!(bits_arr(&rout.torque), bits3(&rexp.torque));
            prop_assert_eq!(bits_arr(&rout.i), bits3(&rexp.i));
        }
    }
}

#[test]
fn mayhew_and_the_reference_filter_through_the_abi_are_the_core() {
    let period = SamplePeriod::from_hz(500.0).unwrap();
    let mut law = MayhewLaw::new(MayhewConfig::<f64>::thesis(), period).unwrap();
    let mut filter = ReferenceFilter::new(ReferenceFilterConfig::<f64>::thesis(), period).unwrap();
    let mut m_state = MaybeUninit::<HybridMayhewF64>::uninit();
    let mut f_state = MaybeUninit::<HybridReferenceF64>::uninit();
    unsafe {
        let mut mc = MaybeUninit::<HybridMayhewConfigF64>::uninit();
        hybrid_mayhew_f64_config_thesis(mc.as_mut_ptr());
        assert_eq!(
            hybrid_mayhew_f64_init(
                m_state.as_mut_ptr(),
                mc.as_ptr(),
                500.0,
                std::ptr::null_mut()
            ),
            HybridStatus::Ok
        );
        let mut fc = MaybeUninit::<HybridReferenceConfigF64>::uninit();
        hybrid_reference_f64_config_thesis(fc.as_mut_ptr());
        assert_eq!(
            hybrid_reference_f64_init(
                f_state.as_mut_ptr(),
                fc.as_ptr(),
                500.0,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            HybridStatus::Ok
        );
    }
    // A yaw of 179 deg to track, the vehicle rolling.
    let half = 179f64.to_radians() / 2.0;
    let q_sp = [half.cos(), 0.0, 0.0, half.sin()];
    let mut q = [1.0, 0.0, 0.0, 0.0];
    for k in 0..500 {
        let mut sample = MaybeUninit::<HybridReferenceSampleF64>::uninit();
        unsafe {
            hybrid_reference_f64_step(f_state.as_mut_ptr(), q_sp.as_ptr(), sample.as_mut_ptr())
        };
        let sample = unsafe { sample.assume_init() };
        let expected = filter.step(&uq64(q_sp));
        assert_eq!(
            sample.q_d,
            [
                expected.q_d.w,
                expected.q_d.i,
                expected.q_d.j,
                expected.q_d.k
            ]
        );
        assert_eq!(sample.omega_d_dot, <[f64; 3]>::from(expected.omega_d_dot));

        let omega = [0.3 * (k as f64 * 0.01).sin(), 0.1, -0.2];
        let m = HybridMeasurementF64 {
            q,
            omega,
            alpha: [0.0; 3],
        };
        let mut out = MaybeUninit::<HybridMayhewOutputF64>::uninit();
        unsafe {
            hybrid_mayhew_f64_step(
                m_state.as_mut_ptr(),
                &m,
                sample.q_d.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        let out = unsafe { out.assume_init() };
        let e = law.step(
            &Measurement::new(uq64(q), Vector3::from(omega)),
            &uq64(sample.q_d),
        );
        assert_eq!(out.torque, <[f64; 3]>::from(e.torque_b));
        assert_eq!((out.h, out.jumps), (e.h.as_i8(), e.jumps));
        // Move the vehicle a little, so the law sees changing errors.
        let step = UnitQuaternion::from_scaled_axis(Vector3::new(0.01, 0.002, 0.02));
        let next = uq64(q) * step;
        q = [next.w, next.i, next.j, next.k];
    }
}

#[test]
fn refused_configs_leave_the_state_and_name_the_field() {
    let mut state = MaybeUninit::<HybridAttitudeF64>::uninit();
    let mut config = MaybeUninit::<HybridAttitudeConfigF64>::uninit();
    let mut error = HybridConfigError::empty();
    unsafe {
        hybrid_attitude_f64_config_thesis(config.as_mut_ptr());
        let good = config.assume_init();
        assert_eq!(
            hybrid_attitude_f64_init(state.as_mut_ptr(), &good, 250.0, &mut error),
            HybridStatus::Ok
        );
        let mut bad = good;
        bad.rate_limit[1] = 0.0;
        assert_eq!(
            hybrid_attitude_f64_set_config(state.as_mut_ptr(), &bad, &mut error),
            HybridStatus::InvalidConfig
        );
        let mut text = [0 as core::ffi::c_char; 96];
        let n = hybrid_config_error_message(&error, text.as_mut_ptr(), text.len());
        let text = std::ffi::CStr::from_ptr(text.as_ptr()).to_str().unwrap();
        assert_eq!(text, "attitude.rate_limit[1]: must be > 0 (got 0)");
        assert_eq!(n, text.len());
        let mut in_force = MaybeUninit::<HybridAttitudeConfigF64>::uninit();
        hybrid_attitude_f64_config(state.as_ptr(), in_force.as_mut_ptr());
        assert_eq!(in_force.assume_init(), good);
    }
}
