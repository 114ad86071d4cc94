//! f32 and f64 controllers agree over a closed-loop run: the same cascade, in both
//! precisions, each flying its own copy of an f64 rigid-body plant for 3 s at 1 kHz.
//! Stated tolerance: attitude within 1e-5 rad and moments within 1e-5 (normalized) at every
//! tick. f32 has 24-bit mantissas (6e-8 relative); measured on this loop: 1.2e-7 rad and
//! 1.7e-7, so the bound leaves a factor of about 60 for other platforms' libm.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_core::nalgebra::{Matrix3, UnitQuaternion, Vector3};
use hybrid_core::quat::{error_quaternion, from_euler_zyx, rotation_angle};
use hybrid_core::{
    AttitudeSetpoint, Cascade, CascadeConfig, Controller, Measurement, SamplePeriod, SignRule,
};
use quad_sim::model::rigid_body::rk4_step;

fn to_f32(q: &UnitQuaternion<f64>) -> UnitQuaternion<f32> {
    UnitQuaternion::new_unchecked(q.into_inner().cast::<f32>())
}

#[test]
fn f32_and_f64_cascades_fly_the_same() {
    // ANT-X-like rigid body: J of (3.7), normalized moment 1 = tau_max.
    let j = Matrix3::from_diagonal(&Vector3::new(0.00307, 0.00307, 0.00239));
    let j_inv = j.try_inverse().unwrap();
    let tau_max = Vector3::new(0.166, 0.166, 0.047);
    let q_d = from_euler_zyx(0.3f64, -0.2, 2.0);
    for rule in [SignRule::Px4Canonical, SignRule::thesis_hybrid()] {
        let rule32 = match rule {
            SignRule::Hysteresis { delta } => SignRule::Hysteresis {
                delta: delta as f32,
            },
            SignRule::Px4Canonical => SignRule::Px4Canonical,
        };
        let mut c64 = Cascade::new(
            CascadeConfig::thesis(rule),
            SamplePeriod::new(0.001).unwrap(),
        )
        .unwrap();
        let mut c32 = Cascade::new(
            CascadeConfig::thesis(rule32),
            SamplePeriod::new(0.001f32).unwrap(),
        )
        .unwrap();
        let (mut q64, mut w64) = (UnitQuaternion::identity(), Vector3::zeros());
        let (mut q32, mut w32) = (UnitQuaternion::identity(), Vector3::zeros());
        let sp64 = AttitudeSetpoint::hold(q_d);
        let sp32 = AttitudeSetpoint::hold(to_f32(&q_d));
        let mut worst_att: f64 = 0.0;
        let mut worst_u: f64 = 0.0;
        for _ in 0..3000 {
            let u64 = c64.step(&Measurement::new(q64, w64), &sp64).moments;
            let u32 = c32
                .step(&Measurement::new(to_f32(&q32), w32.cast::<f32>()), &sp32)
                .moments
                .cast::<f64>();
            worst_u = worst_u.max((u64 - u32).amax());
            (q64, w64) = rk4_step(&j, &j_inv, &q64, &w64, 0.001, |_, _| {
                u64.component_mul(&tau_max)
            });
            (q32, w32) = rk4_step(&j, &j_inv, &q32, &w32, 0.001, |_, _| {
                u32.component_mul(&tau_max)
            });
            worst_att = worst_att.max(rotation_angle(&error_quaternion(&q64, &q32)));
        }
        assert!(
            worst_att < 1e-5,
            "{rule:?}: attitude differs by {worst_att} rad"
        );
        assert!(worst_u < 1e-5, "{rule:?}: moments differ by {worst_u}");
        // and both reached the setpoint
        assert!(rotation_angle(&error_quaternion(&q_d, &q64)) < 0.02);
        eprintln!("{rule:?}: worst attitude difference {worst_att:.3e} rad, moments {worst_u:.3e}");
    }
}
