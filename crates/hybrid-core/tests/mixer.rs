//! The quad X mixer of (1.20)-(1.24): PX4 numbering and signs, `chi` and its inverse, the
//! normalized interface, airmode-off priorities (roll/pitch before yaw, collective never
//! raised), saturation flags as PX4's allocator reports them, bad input, config errors.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::Vector3;
use hybrid_core::{ConfigProblem, QuadXMixer, QuadXMixerConfig};
use proptest::prelude::*;

const TMAX: f64 = 1.47;

fn mixer() -> QuadXMixer<f64> {
    QuadXMixer::new(QuadXMixerConfig::antx()).unwrap()
}

fn assert_motors(actual: &[f64; 4], expected: [f64; 4]) {
    for i in 0..4 {
        assert_relative_eq!(actual[i], expected[i], epsilon = 1e-12);
    }
}

#[test]
fn torque_max_of_antx() {
    // (2 b/sqrt2 T_max, same, 2 k T_max) = (0.16632, 0.16632, 0.04704) N m
    let t = mixer().torque_max();
    assert_relative_eq!(t.x, 2f64.sqrt() * 0.08 * 1.47, epsilon = 1e-15);
    assert_relative_eq!(t.y, t.x);
    assert_relative_eq!(t.z, 2.0 * 0.016 * 1.47, epsilon = 1e-15);
    assert_relative_eq!(t.x, 0.166, epsilon = 1e-3);
    assert_relative_eq!(t.z, 0.047, epsilon = 1e-3);
}

#[test]
fn hover_gives_every_motor_t_times_t_max() {
    let mut m = mixer();
    for t in [0.0, 0.4004, 0.5, 1.0] {
        let out = m.mix(t, &Vector3::zeros());
        assert_motors(&out.motor_normalized, [t; 4]);
        assert_motors(&out.motor_thrust_n, [t * TMAX; 4]);
        assert_relative_eq!(out.achieved_collective, t, epsilon = 1e-15);
        assert_eq!(out.achieved_moments, Vector3::zeros());
        assert!(!out.roll_pitch_reduced && !out.yaw_reduced && !out.thrust_reduced);
        assert_eq!(out.saturation, Default::default());
        // and the wrench is pure thrust, 4 t T_max
        let (total, moments) = m.wrench(&out.motor_thrust_n);
        assert_relative_eq!(total, 4.0 * t * TMAX, epsilon = 1e-12);
        assert_relative_eq!(moments, Vector3::zeros(), epsilon = 1e-15);
    }
}

#[test]
fn axis_signs_follow_px4_numbering() {
    let mut m = mixer();
    // +roll raises motors 2 (rear-left) and 3 (front-left), lowers 1 and 4
    let out = m.mix(0.5, &Vector3::new(0.2, 0.0, 0.0));
    assert_motors(&out.motor_normalized, [0.4, 0.6, 0.6, 0.4]);
    // +pitch (nose up) raises the front motors 1 and 3
    let out = m.mix(0.5, &Vector3::new(0.0, 0.2, 0.0));
    assert_motors(&out.motor_normalized, [0.6, 0.4, 0.6, 0.4]);
    // +yaw raises motors 1 and 2 (their reaction torque is +N)
    let out = m.mix(0.5, &Vector3::new(0.0, 0.0, 0.2));
    assert_motors(&out.motor_normalized, [0.6, 0.6, 0.4, 0.4]);
    // and the physical moments have the signs and sizes of tau_max u
    let (_, tau) = m.wrench(&out.motor_thrust_n);
    assert_relative_eq!(
        tau,
        Vector3::new(0.0, 0.0, 0.2 * 2.0 * 0.016 * TMAX),
        epsilon = 1e-15
    );
    let out = m.mix(0.5, &Vector3::new(0.2, -0.1, 0.0));
    let (_, tau) = m.wrench(&out.motor_thrust_n);
    let tmax = m.torque_max();
    assert_relative_eq!(
        tau,
        Vector3::new(0.2 * tmax.x, -0.1 * tmax.y, 0.0),
        epsilon = 1e-15
    );
}

#[test]
fn wrench_is_chi_of_1_23() {
    // GIVEN T = (1, 2, 3, 4) N, b = 0.08, k = 0.016
    let (total, tau) = mixer().wrench(&[1.0, 2.0, 3.0, 4.0]);
    let a = 0.08 / 2f64.sqrt();
    assert_relative_eq!(total, 10.0);
    assert_relative_eq!(tau.x, a * (-1.0 + 2.0 + 3.0 - 4.0), epsilon = 1e-15);
    assert_relative_eq!(tau.y, a * (1.0 - 2.0 + 3.0 - 4.0), epsilon = 1e-15);
    assert_relative_eq!(tau.z, 0.016 * (1.0 + 2.0 - 3.0 - 4.0), epsilon = 1e-15);
}

prop_compose! {
    fn thrusts()(a in -5.0..5.0f64, b in -5.0..5.0f64, c in -5.0..5.0f64, d in -5.0..5.0f64)
        -> [f64; 4] { [a, b, c, d] }
}

proptest! {
    #[test]
    fn allocation_and_wrench_are_exact_inverses(t in thrusts()) {
        let m = mixer();
        let (total, tau) = m.wrench(&t);
        let back = m.allocate_unclipped(total, &tau);
        for i in 0..4 {
            prop_assert!((back[i] - t[i]).abs() < 1e-12);
        }
        let (total2, tau2) = m.wrench(&back);
        prop_assert!((total2 - total).abs() < 1e-12);
        prop_assert!((tau2 - tau).norm() < 1e-13);
    }

    #[test]
    fn mix_is_the_inverse_away_from_saturation(
        t in 0.3..0.7f64, l in -0.1..0.1f64, p in -0.1..0.1f64, y in -0.1..0.1f64,
    ) {
        let mut m = mixer();
        let u = Vector3::new(l, p, y);
        let out = m.mix(t, &u);
        // the motors are chi^-1 of the physical demand (4 t T_max, tau_max u)...
        let expected = m.allocate_unclipped(4.0 * t * TMAX, &m.torque_max().component_mul(&u));
        for (got, want) in out.motor_thrust_n.iter().zip(expected.iter()) {
            prop_assert!((got - want).abs() < 1e-12);
        }
        // ...everything achieved, no flags
        prop_assert!((out.achieved_collective - t).abs() < 1e-12);
        prop_assert!((out.achieved_moments - u).norm() < 1e-12);
        prop_assert_eq!(out.saturation, Default::default());
        prop_assert!(!out.roll_pitch_reduced && !out.yaw_reduced && !out.thrust_reduced);
    }

    #[test]
    fn motors_always_within_0_and_t_max(
        t in -0.5..1.5f64, l in -2.0..2.0f64, p in -2.0..2.0f64, y in -2.0..2.0f64,
    ) {
        let mut m = mixer();
        let out = m.mix(t, &Vector3::new(l, p, y));
        for i in 0..4 {
            prop_assert!((0.0..=1.0).contains(&out.motor_normalized[i]));
            prop_assert!((0.0..=TMAX).contains(&out.motor_thrust_n[i]));
        }
        // the collective is never raised above the (clamped) demand
        prop_assert!(out.achieved_collective <= t.clamp(0.0, 1.0) + 1e-12);
        // achieved moments never exceed the clamped demand in magnitude, same sign
        let u = Vector3::new(l, p, y).map(|x| x.clamp(-1.0, 1.0));
        for k in 0..3 {
            let a = out.achieved_moments[k];
            prop_assert!(a.abs() <= u[k].abs() + 1e-12);
            prop_assert!(a * u[k] >= -1e-12);
        }
    }
}

#[test]
fn saturation_keeps_roll_and_cuts_yaw_first() {
    // GIVEN t = 0.5, roll 0.6 (motors 0.2 / 0.8), yaw 0.8 (+-0.4): yaw does not fit
    let mut m = mixer();
    let out = m.mix(0.5, &Vector3::new(0.6, 0.0, 0.8));
    // THEN roll is whole, yaw is cut to 0.4 (motor 4 reaches 0), collective kept
    assert_motors(&out.motor_normalized, [0.4, 1.0, 0.6, 0.0]);
    assert_relative_eq!(
        out.achieved_moments,
        Vector3::new(0.6, 0.0, 0.4),
        epsilon = 1e-12
    );
    assert_relative_eq!(out.achieved_collective, 0.5, epsilon = 1e-12);
    assert!(out.yaw_reduced && !out.roll_pitch_reduced && !out.thrust_reduced);
    // unallocated (0, 0, +0.4): positive yaw saturation only
    assert_eq!(out.saturation.positive, [false, false, true]);
    assert_eq!(out.saturation.negative, [false, false, false]);

    // AND negative yaw the other way round
    let out = m.mix(0.5, &Vector3::new(0.6, 0.0, -0.8));
    assert_relative_eq!(
        out.achieved_moments,
        Vector3::new(0.6, 0.0, -0.4),
        epsilon = 1e-12
    );
    assert_eq!(out.saturation.negative, [false, false, true]);
    assert_eq!(out.saturation.positive, [false, false, false]);
}

#[test]
fn yaw_at_full_thrust_uses_the_headroom_and_lowers_the_collective() {
    // GIVEN t = 0.9, yaw 0.4: motors 1, 2 would be 1.1 (within PX4's 15 % headroom)
    let mut m = mixer();
    let out = m.mix(0.9, &Vector3::new(0.0, 0.0, 0.4));
    // THEN full yaw, the collective lowered by 0.1
    assert_motors(&out.motor_normalized, [1.0, 1.0, 0.6, 0.6]);
    assert_relative_eq!(out.achieved_moments.z, 0.4, epsilon = 1e-12);
    assert_relative_eq!(out.achieved_collective, 0.8, epsilon = 1e-12);
    assert!(out.thrust_reduced && !out.yaw_reduced);
    assert_eq!(out.saturation, Default::default());
    // AND at t = 1 with yaw 1: yaw only up to the headroom (0.3), collective 0.85
    let out = m.mix(1.0, &Vector3::new(0.0, 0.0, 1.0));
    assert_relative_eq!(out.achieved_moments.z, 0.3, epsilon = 1e-12);
    assert_relative_eq!(out.achieved_collective, 0.85, epsilon = 1e-12);
    assert!(out.thrust_reduced && out.yaw_reduced);
    assert_eq!(out.saturation.positive, [false, false, true]);
}

#[test]
fn collective_is_lowered_for_roll_at_high_thrust_never_raised_at_low() {
    let mut m = mixer();
    // High: t = 0.9, roll 0.4 -> motors 2, 3 would be 1.1: collective down to 0.8
    let out = m.mix(0.9, &Vector3::new(0.4, 0.0, 0.0));
    assert_motors(&out.motor_normalized, [0.6, 1.0, 1.0, 0.6]);
    assert_relative_eq!(out.achieved_collective, 0.8, epsilon = 1e-12);
    assert!(out.thrust_reduced && !out.roll_pitch_reduced);
    assert_eq!(out.saturation, Default::default());
    // Low: t = 0.1, roll 0.5 -> motors 1, 4 would be -0.15: roll scaled to 0.2, collective kept
    let out = m.mix(0.1, &Vector3::new(0.5, 0.0, 0.0));
    assert_motors(&out.motor_normalized, [0.0, 0.2, 0.2, 0.0]);
    assert_relative_eq!(out.achieved_collective, 0.1, epsilon = 1e-12);
    assert_relative_eq!(out.achieved_moments.x, 0.2, epsilon = 1e-12);
    assert!(out.roll_pitch_reduced && !out.thrust_reduced);
    assert_eq!(out.saturation.positive, [true, false, false]);
    // Zero collective: no roll/pitch authority at all (airmode off)
    let out = m.mix(0.0, &Vector3::new(-0.5, 0.3, 0.2));
    assert_motors(&out.motor_normalized, [0.0; 4]);
    assert_eq!(out.saturation.negative, [true, false, false]);
    assert_eq!(out.saturation.positive, [false, true, true]);
}

#[test]
fn too_large_roll_pitch_spread_is_scaled_keeping_its_direction() {
    // GIVEN roll 1, pitch 0.6: spread |L| + |M| = 1.6 > 1
    let mut m = mixer();
    let out = m.mix(0.5, &Vector3::new(1.0, 0.6, 0.0));
    // THEN both scaled by 1 / 1.6: (0.625, 0.375), motors 3 and 4 at the limits
    assert_relative_eq!(
        out.achieved_moments,
        Vector3::new(0.625, 0.375, 0.0),
        epsilon = 1e-12
    );
    assert_motors(&out.motor_normalized, [0.375, 0.625, 1.0, 0.0]);
    assert_relative_eq!(out.achieved_collective, 0.5, epsilon = 1e-12);
    assert!(out.roll_pitch_reduced && !out.thrust_reduced);
    assert_eq!(out.saturation.positive, [true, true, false]);
    assert_eq!(out.saturation.negative, [false, false, false]);
    // AND a pure full roll fits exactly at t = 0.5 (motors 0 and 1), no flags
    let out = m.mix(0.5, &Vector3::new(-1.0, 0.0, 0.0));
    assert_motors(&out.motor_normalized, [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(out.saturation, Default::default());
    // AND a demand beyond +-1 is clamped first and flagged
    let out = m.mix(0.5, &Vector3::new(1.5, 0.0, 0.0));
    assert_relative_eq!(out.achieved_moments.x, 1.0, epsilon = 1e-12);
    assert_eq!(out.saturation.positive, [true, false, false]);
}

#[test]
fn tiny_unallocated_moments_are_not_flagged() {
    // |unallocated|^2 < 1e-6 counts as achieved (PX4's torque_setpoint_achieved)
    let mut m = mixer();
    let out = m.mix(0.5, &Vector3::new(1.0 + 5e-4, 0.0, 0.0));
    assert_eq!(out.saturation, Default::default());
}

#[test]
fn nan_never_propagates() {
    let mut m = mixer();
    // before any valid call: motors off, held
    let out = m.mix(f64::NAN, &Vector3::zeros());
    assert_eq!(out.motor_normalized, [0.0; 4]);
    assert!(out.fault.held && out.fault.setpoint);
    let good = m.mix(0.5, &Vector3::new(0.1, 0.0, 0.0));
    assert!(!good.fault.any());
    for (t, u) in [
        (f64::NAN, Vector3::zeros()),
        (0.5, Vector3::new(0.0, f64::NAN, 0.0)),
        (f64::INFINITY, Vector3::zeros()),
        (0.5, Vector3::new(0.0, 0.0, f64::NEG_INFINITY)),
    ] {
        let out = m.mix(t, &u);
        assert_eq!(out.motor_thrust_n, good.motor_thrust_n);
        assert!(out.fault.held);
        assert!(out.motor_normalized.iter().all(|x| x.is_finite()));
    }
    assert_eq!(m.last_output(), good);
}

#[test]
fn f32_mixes_too() {
    let mut m = QuadXMixer::<f32>::new(QuadXMixerConfig::antx()).unwrap();
    let out = m.mix(0.4, &Vector3::new(0.1, -0.1, 0.05));
    assert!((out.achieved_collective - 0.4).abs() < 1e-6);
    assert!((out.achieved_moments - Vector3::new(0.1, -0.1, 0.05)).norm() < 1e-6);
    // no spurious flags from f32 rounding
    assert_eq!(out.saturation, Default::default());
}

#[test]
fn config_errors_name_the_field() {
    let err = |f: &dyn Fn(&mut QuadXMixerConfig<f64>)| {
        let mut c = QuadXMixerConfig::antx();
        f(&mut c);
        QuadXMixer::new(c).unwrap_err()
    };
    let e = err(&|c| c.arm_length_m = 0.0);
    assert_eq!(
        (e.field, e.problem),
        ("mixer.arm_length_m", ConfigProblem::NotPositive)
    );
    let e = err(&|c| c.thrust_max_n = f64::NAN);
    assert_eq!(
        (e.field, e.problem),
        ("mixer.thrust_max_n", ConfigProblem::NotFinite)
    );
    let e = err(&|c| c.yaw_moment_ratio_m = -0.01);
    assert_eq!(e.field, "mixer.yaw_moment_ratio_m");
    // set_config rejects and keeps the old one
    let mut m = mixer();
    let mut bad = QuadXMixerConfig::antx();
    bad.thrust_max_n = 0.0;
    assert_eq!(m.set_config(bad).unwrap_err().field, "mixer.thrust_max_n");
    assert_eq!(*m.config(), QuadXMixerConfig::antx());
}
