//! The tracking laws: Su's hybrid PID-like law (2.30) and the ANT-X hybrid PID (2.34). Hand
//! values, the double-cover symmetry, the jump at the first tick, the integral, bad input,
//! config errors, and closed loops on a rigid body (su_tracking, and an
//! ANT-X-like attitude plant).

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::{antipode, from_euler_zyx, rotation_angle, safe_normalize};
use hybrid_core::tracking::xi;
use hybrid_core::{
    AntxHybridPid, AntxHybridPidConfig, AntxHybridPidState, ConfigProblem, Controller,
    HybridPidLikeConfig, HybridPidLikeLaw, HybridPidLikeState, LogicVar, Measurement,
    ReferenceFilter, ReferenceFilterConfig, ReferenceSample, SamplePeriod, SignRule,
};
use proptest::prelude::*;

const DT: f64 = 0.001;

fn period() -> SamplePeriod<f64> {
    SamplePeriod::new(DT).unwrap()
}

fn unit(w: f64, x: f64, y: f64, z: f64) -> UnitQuaternion<f64> {
    safe_normalize(&Quaternion::new(w, x, y, z)).unwrap()
}

fn level() -> UnitQuaternion<f64> {
    UnitQuaternion::identity()
}

fn su() -> HybridPidLikeLaw<f64> {
    HybridPidLikeLaw::new(HybridPidLikeConfig::thesis(), period()).unwrap()
}

fn antx() -> AntxHybridPid<f64> {
    AntxHybridPid::new(AntxHybridPidConfig::antx(), period()).unwrap()
}

/// Components `[w, x, y, z]`: nalgebra's `==` and `approx` on quaternions ignore the sign.
fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

// --------------------------------------------------------------------------- hand values

#[test]
fn su_hand_values_without_reference_motion() {
    // J = diag(1, 2, 3), C_i = 0.1 I, C_d = 15 I, c_p = 25; q = roll 60 deg, q_d = 1,
    // omega = (1, 0, 1), omega_d = omega_d_dot = 0, h = +1, I_e = 0.
    // Xi = -omega x J omega = -((1, 0, 1) x (1, 0, 3)) = -(0, -2, 0) = (0, 2, 0).
    // eps_e = (1/2, 0, 0): -h (J C_i + c_p I) eps_e = -(0.1 + 25) / 2 x = (-12.55, 0, 0).
    // -C_d omega_e = (-15, 0, -15). tau = (-27.55, -2, -15).
    let config = HybridPidLikeConfig {
        inertia: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        ..HybridPidLikeConfig::thesis()
    };
    let mut law = HybridPidLikeLaw::new(config, period()).unwrap();
    let meas = Measurement::new(
        from_euler_zyx(60f64.to_radians(), 0.0, 0.0),
        Vector3::new(1.0, 0.0, 1.0),
    );
    let out = law.step(&meas, &ReferenceSample::hold(level()));
    assert_relative_eq!(
        out.feedforward,
        Vector3::new(0.0, -2.0, 0.0),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        out.proportional,
        Vector3::new(-12.55, 0.0, 0.0),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        out.damping,
        Vector3::new(-15.0, 0.0, -15.0),
        epsilon = 1e-12
    );
    assert_eq!(out.integral, Vector3::zeros());
    assert_relative_eq!(
        out.torque_b,
        Vector3::new(-27.55, -2.0, -15.0),
        epsilon = 1e-12
    );
    // second tick: I_e = dt eps_e = (0.0005, 0, 0), -C_d C_i I_e = (-0.00075, 0, 0)
    let out = law.step(&meas, &ReferenceSample::hold(level()));
    assert_relative_eq!(out.i_e, Vector3::new(0.0005, 0.0, 0.0), epsilon = 1e-15);
    assert_relative_eq!(
        out.integral,
        Vector3::new(-0.00075, 0.0, 0.0),
        epsilon = 1e-15
    );
    assert_relative_eq!(
        out.torque_b,
        Vector3::new(-27.55075, -2.0, -15.0),
        epsilon = 1e-12
    );
}

#[test]
fn su_hand_values_with_reference_motion() {
    // q = q_d = 1, omega = 0, omega_d = (0, 0, 1), omega_d_dot = (1, 0, 0), J = diag(1, 2, 3):
    // omega_e = (0, 0, -1), w = 0, Xi = J (omega_e x omega_d - omega_d_dot) = J (0 - (1,0,0))
    // = (-1, 0, 0); -C_d omega_e = (0, 0, 15); tau = (1, 0, 15): J omega_d_dot plus damping.
    let config = HybridPidLikeConfig {
        inertia: Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        ..HybridPidLikeConfig::thesis()
    };
    let mut law = HybridPidLikeLaw::new(config, period()).unwrap();
    let sp = ReferenceSample::new(
        level(),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(1.0, 0.0, 0.0),
    );
    let out = law.step(&Measurement::new(level(), Vector3::zeros()), &sp);
    assert_relative_eq!(out.omega_e, Vector3::new(0.0, 0.0, -1.0), epsilon = 1e-15);
    assert_relative_eq!(out.torque_b, Vector3::new(1.0, 0.0, 15.0), epsilon = 1e-12);
    // and Xi with a rotated error: R(q_e)^T maps omega_d into body axes (yaw 90 deg error:
    // omega_d = x_d is -y in the body), against the formula written out
    let q_e = from_euler_zyx(0.0, 0.0, 90f64.to_radians());
    let j = HybridPidLikeConfig::<f64>::thesis().inertia;
    let (w_e, w_d, a_d) = (
        Vector3::new(0.1, 0.2, 0.3),
        Vector3::x(),
        Vector3::new(0.0, 0.5, 0.0),
    );
    let v = Vector3::new(0.0, -1.0, 0.0);
    let a = Vector3::new(0.5, 0.0, 0.0);
    let w = w_e + v;
    let expected = -w.cross(&(j * w)) + j * (w_e.cross(&v) - a);
    assert_relative_eq!(xi(&j, &q_e, &w_e, &w_d, &a_d), expected, epsilon = 1e-12);
}

#[test]
fn antx_hand_values() {
    // q = yaw 60 deg, q_d = 1, omega = (0.1, 0, 0), omega_d = 0, h = +1:
    // eps_e = (0, 0, 1/2); u_z = -(0.00239 * 0.003 + 0.008) / 2 = -0.004003585;
    // u_x = -0.1 * 0.1 = -0.01.
    let mut law = antx();
    let meas = Measurement::new(
        from_euler_zyx(0.0, 0.0, 60f64.to_radians()),
        Vector3::new(0.1, 0.0, 0.0),
    );
    // omega_d_dot is ignored by (2.34)
    let sp = ReferenceSample::new(level(), Vector3::zeros(), Vector3::new(100.0, -50.0, 7.0));
    let out = law.step(&meas, &sp);
    assert_relative_eq!(
        out.moments,
        Vector3::new(-0.01, 0.0, -0.004_003_585),
        epsilon = 1e-12
    );
    assert_eq!(out.moments, out.raw);
    assert_relative_eq!(
        out.proportional + out.damping + out.integral,
        out.raw,
        epsilon = 1e-15
    );
    // second tick: I_e = (0, 0, 0.0005), -C_i C_d I_e = -0.003 * 0.2 * 0.0005 = -3e-7
    let out = law.step(&meas, &sp);
    assert_relative_eq!(out.integral, Vector3::new(0.0, 0.0, -3e-7), epsilon = 1e-18);
}

#[test]
fn antx_saturates_and_reports_it_with_optional_anti_windup() {
    // A big roll-rate error: -0.1 * 30 = -3 -> -1, negative saturation on x. The roll error
    // (h eps_x = +0.25) would push the integral term further negative.
    let meas = Measurement::new(
        from_euler_zyx(0.5, 0.0, 0.0),
        Vector3::new(30.0, 0.0, -30.0),
    );
    let sp = ReferenceSample::hold(level());
    let mut with = antx();
    let mut without = AntxHybridPid::new(
        AntxHybridPidConfig {
            anti_windup: false,
            ..AntxHybridPidConfig::antx()
        },
        period(),
    )
    .unwrap();
    for _ in 0..10 {
        let a = with.step(&meas, &sp);
        let b = without.step(&meas, &sp);
        for out in [a, b] {
            assert_eq!(out.moments, Vector3::new(-1.0, 0.0, 1.0));
            assert!(out.raw.x < -1.0 && out.raw.z > 1.0);
            assert_eq!(out.saturation.negative, [true, false, false]);
            assert_eq!(out.saturation.positive, [false, false, true]);
        }
    }
    assert_eq!(with.state().integral.x, 0.0);
    // roll 0.5 rad: eps_x = sin(0.25)
    assert_relative_eq!(
        without.state().integral.x,
        10.0 * DT * 0.25f64.sin(),
        epsilon = 1e-15
    );
    // the held state carries the saturation for a faulty tick
    let bad = Measurement::new(level(), Vector3::new(f64::NAN, 0.0, 0.0));
    let held = with.step(&bad, &sp);
    assert!(held.fault.held && held.fault.rates);
    assert_eq!(held.moments, Vector3::new(-1.0, 0.0, 1.0));
    assert_eq!(held.saturation.negative, [true, false, false]);
}

// ------------------------------------------------------------------------ hybrid logic

#[test]
fn h_plus_one_far_from_the_setpoint_jumps_exactly_once_at_the_first_tick() {
    // eta_e = -0.5 < -delta with h = +1: the first tick is in the jump set.
    let q = unit(-0.5, 0.0, 0.0, 0.866);
    let meas = Measurement::new(q, Vector3::zeros());
    let sp = ReferenceSample::hold(level());
    let mut a = su();
    let first = a.step(&meas, &sp);
    assert!(first.jumped && first.h == LogicVar::Neg && first.jumps == 1);
    // after the jump h eps_e = -eps_e: the law turns towards q_e = -1
    assert!(first.proportional.z > 0.0);
    let mut b = antx();
    let first = b.step(&meas, &sp);
    assert!(first.jumped && first.h == LogicVar::Neg && first.jumps == 1);
    for _ in 0..100 {
        assert!(!a.step(&meas, &sp).jumped);
        assert!(!b.step(&meas, &sp).jumped);
    }
    assert_eq!(a.state().logic.jumps, 1);
    assert_eq!(b.state().logic.jumps, 1);
    // delta >= 1 is the continuous law: never jumps
    let mut c = HybridPidLikeLaw::new(
        HybridPidLikeConfig {
            sign_rule: SignRule::continuous(),
            ..HybridPidLikeConfig::thesis()
        },
        period(),
    )
    .unwrap();
    assert!(!c.step(&meas, &sp).jumped);
}

#[test]
fn integral_follows_h_eps_dt_and_is_kept_at_a_jump() {
    let q = from_euler_zyx(0.2, -0.1, 0.3);
    let meas = Measurement::new(q, Vector3::zeros());
    let sp = ReferenceSample::hold(level());
    let eps = q.imag();
    let mut a = su();
    let mut b = antx();
    for k in 0..200 {
        let oa = a.step(&meas, &sp);
        let ob = b.step(&meas, &sp);
        // the command of tick k uses I_e(k) = k dt h eps_e (forward Euler)
        let expected = eps * (f64::from(k) * DT);
        assert_relative_eq!(oa.i_e, expected, epsilon = 1e-14);
        assert_relative_eq!(ob.i_e, expected, epsilon = 1e-14);
    }
    assert_relative_eq!(a.state().integral, eps * (200.0 * DT), epsilon = 1e-14);
    // h = -1 integrates -eps_e
    let mut c = su();
    c.reset(HybridPidLikeState::new(LogicVar::Neg));
    let far = Measurement::new(antipode(&q), Vector3::zeros());
    for _ in 0..10 {
        assert!(!c.step(&far, &sp).jumped);
    }
    assert_relative_eq!(c.state().integral, eps * (10.0 * DT), epsilon = 1e-15);
    // at a jump I_e is kept (2.31); the update of that tick uses the post-jump h
    let i0 = Vector3::new(0.3, -0.2, 0.1);
    let mut d = su();
    d.reset(HybridPidLikeState {
        integral: i0,
        ..HybridPidLikeState::new(LogicVar::Pos)
    });
    let out = d.step(&far, &sp);
    assert!(out.jumped);
    assert_eq!(out.i_e, i0);
    assert_relative_eq!(
        d.state().integral,
        i0 + antipode(&q).imag() * -DT,
        epsilon = 1e-15
    );
    let mut e = antx();
    e.reset(AntxHybridPidState {
        integral: i0,
        ..AntxHybridPidState::new(LogicVar::Pos)
    });
    let out = e.step(&far, &sp);
    assert!(out.jumped);
    assert_eq!(out.i_e, i0);
    assert_relative_eq!(
        e.state().integral,
        i0 + antipode(&q).imag() * -DT,
        epsilon = 1e-15
    );
}

// ---------------------------------------------------------------------------- bad input

fn nan_q() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0))
}

fn zero_q() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 0.0))
}

#[test]
fn bad_input_holds_the_command_freezes_the_integral_and_skips_the_logic() {
    let good_meas = Measurement::new(from_euler_zyx(0.4, 0.0, 0.0), Vector3::new(0.1, 0.0, 0.0));
    let good_sp = ReferenceSample::new(level(), Vector3::new(0.0, 0.1, 0.0), Vector3::zeros());
    let nan3 = Vector3::new(0.0, f64::NAN, 0.0);
    let mut a = su();
    let mut b = antx();
    let ga = a.step(&good_meas, &good_sp);
    let gb = b.step(&good_meas, &good_sp);
    let (ia, ib) = (a.state().integral, b.state().integral);
    let cases = [
        (
            Measurement::new(nan_q(), Vector3::zeros()),
            good_sp,
            "attitude",
        ),
        (
            Measurement::new(zero_q(), Vector3::zeros()),
            good_sp,
            "attitude",
        ),
        (Measurement::new(level(), nan3), good_sp, "rates"),
        (good_meas, ReferenceSample::hold(nan_q()), "setpoint"),
        (
            good_meas,
            ReferenceSample::new(level(), nan3, Vector3::zeros()),
            "setpoint",
        ),
        (
            good_meas,
            ReferenceSample::new(level(), Vector3::zeros(), nan3),
            "setpoint",
        ),
    ];
    for (meas, sp, which) in cases {
        let oa = a.step(&meas, &sp);
        let ob = b.step(&meas, &sp);
        for (fault, jumped) in [(oa.fault, oa.jumped), (ob.fault, ob.jumped)] {
            assert!(fault.held && !jumped, "{which}");
            let flag = match which {
                "attitude" => fault.attitude,
                "rates" => fault.rates,
                _ => fault.setpoint,
            };
            assert!(flag, "{which}: {fault:?}");
        }
        assert_eq!(oa.torque_b, ga.torque_b);
        assert_eq!(ob.moments, gb.moments);
        assert_eq!(a.state().integral, ia);
        assert_eq!(b.state().integral, ib);
    }
    // (the ANT-X law does not use omega_d_dot, but a NaN there is still a bad reference)
    // a scaled quaternion is renormalized, not a fault
    let scaled = Measurement::new(
        UnitQuaternion::new_unchecked(good_meas.q_wb.into_inner() * 4.0),
        good_meas.omega_b,
    );
    assert!(!a.step(&scaled, &good_sp).fault.any());
    assert!(!b.step(&scaled, &good_sp).fault.any());
}

fn arb_quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-degenerate", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 1e-3
        })
        .prop_map(|(w, x, y, z)| unit(w, x, y, z))
}

fn arb_vec(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-scale..scale, -scale..scale, -scale..scale).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A component that is usually finite, sometimes NaN or infinite or huge.
fn arb_component() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -10.0f64..10.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(0.0),
    ]
}

fn arb_wild_vec() -> impl Strategy<Value = Vector3<f64>> {
    (arb_component(), arb_component(), arb_component()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn arb_wild_quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (
        arb_component(),
        arb_component(),
        arb_component(),
        arb_component(),
    )
        .prop_map(|(w, x, y, z)| UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn never_nan_never_outside_unit_range(
        q in arb_wild_quat(), omega in arb_wild_vec(), q_d in arb_wild_quat(),
        omega_d in arb_wild_vec(), omega_d_dot in arb_wild_vec(),
    ) {
        let meas = Measurement::new(q, omega);
        let sp = ReferenceSample::new(q_d, omega_d, omega_d_dot);
        let mut a = su();
        let mut b = antx();
        for _ in 0..3 {
            let oa = a.step(&meas, &sp);
            let ob = b.step(&meas, &sp);
            prop_assert!(oa.torque_b.iter().all(|x| x.is_finite()));
            prop_assert!(ob.moments.iter().all(|x| x.is_finite() && x.abs() <= 1.0));
            prop_assert!(a.state().integral.iter().all(|x| x.is_finite()));
            prop_assert!(b.state().integral.iter().all(|x| x.is_finite()));
        }
    }

    #[test]
    fn both_laws_are_double_cover_symmetric(
        q in arb_quat(), q_d in arb_quat(), omega in arb_vec(3.0), omega_d in arb_vec(2.0),
        omega_d_dot in arb_vec(2.0), i_e in arb_vec(1.0), neg in any::<bool>(),
    ) {
        // u(q, h) = u(-q, -h), and the same integral afterwards
        let h = if neg { LogicVar::Neg } else { LogicVar::Pos };
        let sp = ReferenceSample::new(q_d, omega_d, omega_d_dot);
        let (ma, mb) = (Measurement::new(q, omega), Measurement::new(antipode(&q), omega));
        let mut a = su();
        a.reset(HybridPidLikeState { integral: i_e, ..HybridPidLikeState::new(h) });
        let mut b = su();
        b.reset(HybridPidLikeState { integral: i_e, ..HybridPidLikeState::new(h.flipped()) });
        let (ua, ub) = (a.step(&ma, &sp), b.step(&mb, &sp));
        prop_assert!((ua.torque_b - ub.torque_b).amax() < 1e-9 * (1.0 + ua.torque_b.amax()));
        prop_assert_eq!(ua.jumped, ub.jumped);
        prop_assert_eq!(ua.h, ub.h.flipped());
        prop_assert!((a.state().integral - b.state().integral).amax() < 1e-15);
        // q_e itself is the other representative, component by component
        let (ea, eb) = (wxyz(&ua.q_e), wxyz(&ub.q_e));
        for k in 0..4 {
            prop_assert!((ea[k] + eb[k]).abs() < 1e-12);
        }
        let mut c = antx();
        c.reset(AntxHybridPidState { integral: i_e, ..AntxHybridPidState::new(h) });
        let mut d = antx();
        d.reset(AntxHybridPidState { integral: i_e, ..AntxHybridPidState::new(h.flipped()) });
        let (uc, ud) = (c.step(&ma, &sp), d.step(&mb, &sp));
        prop_assert!((uc.raw - ud.raw).amax() < 1e-12);
        prop_assert_eq!(uc.moments, ud.moments);
        prop_assert_eq!(uc.jumped, ud.jumped);
        prop_assert!((c.state().integral - d.state().integral).amax() < 1e-15);
    }
}

// -------------------------------------------------------------------------- config

#[test]
fn invalid_configs_are_errors_naming_the_field() {
    let su0 = HybridPidLikeConfig::<f64>::thesis();
    let not_spd = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let asym = Matrix3::new(1.0, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let mut nan_entry = Matrix3::identity();
    nan_entry[(2, 0)] = f64::NAN;
    let su_cases = [
        (
            HybridPidLikeConfig {
                inertia: not_spd,
                ..su0
            },
            "su.inertia",
            ConfigProblem::NotSymmetricPositiveDefinite,
            None,
        ),
        (
            HybridPidLikeConfig {
                inertia: asym,
                ..su0
            },
            "su.inertia",
            ConfigProblem::NotSymmetricPositiveDefinite,
            None,
        ),
        (
            HybridPidLikeConfig {
                c_i: nan_entry,
                ..su0
            },
            "su.c_i",
            ConfigProblem::NotFinite,
            Some(6),
        ),
        (
            HybridPidLikeConfig {
                c_i: Matrix3::zeros(),
                ..su0
            },
            "su.c_i",
            ConfigProblem::NotSymmetricPositiveDefinite,
            None,
        ),
        (
            HybridPidLikeConfig {
                c_d: not_spd,
                ..su0
            },
            "su.c_d",
            ConfigProblem::NotSymmetricPositiveDefinite,
            None,
        ),
        (
            HybridPidLikeConfig { c_p: 0.0, ..su0 },
            "su.c_p",
            ConfigProblem::NotPositive,
            None,
        ),
        (
            HybridPidLikeConfig {
                c_p: f64::NAN,
                ..su0
            },
            "su.c_p",
            ConfigProblem::NotFinite,
            None,
        ),
        (
            HybridPidLikeConfig {
                sign_rule: SignRule::Hysteresis { delta: -0.1 },
                ..su0
            },
            "su.sign_rule.delta",
            ConfigProblem::Negative,
            None,
        ),
    ];
    for (config, field, problem, axis) in su_cases {
        let e = HybridPidLikeLaw::new(config, period()).unwrap_err();
        assert_eq!((e.field, e.problem, e.axis), (field, problem, axis));
    }
    let ax0 = AntxHybridPidConfig::<f64>::antx();
    let antx_cases = [
        (
            AntxHybridPidConfig {
                inertia: Vector3::new(0.003, 0.0, 0.002),
                ..ax0
            },
            "antx.inertia",
            ConfigProblem::NotPositive,
            Some(1),
        ),
        (
            AntxHybridPidConfig {
                c_i: Vector3::new(18.0, 18.0, -0.003),
                ..ax0
            },
            "antx.c_i",
            ConfigProblem::NotPositive,
            Some(2),
        ),
        (
            AntxHybridPidConfig {
                c_d: Vector3::new(f64::NAN, 0.1, 0.2),
                ..ax0
            },
            "antx.c_d",
            ConfigProblem::NotFinite,
            Some(0),
        ),
        (
            AntxHybridPidConfig { c_p: -0.008, ..ax0 },
            "antx.c_p",
            ConfigProblem::NotPositive,
            None,
        ),
        (
            AntxHybridPidConfig {
                sign_rule: SignRule::Hysteresis { delta: f64::NAN },
                ..ax0
            },
            "antx.sign_rule.delta",
            ConfigProblem::NotFinite,
            None,
        ),
    ];
    for (config, field, problem, axis) in antx_cases {
        let e = AntxHybridPid::new(config, period()).unwrap_err();
        assert_eq!((e.field, e.problem, e.axis), (field, problem, axis));
    }
    // the named constructors are valid, with the thesis values
    let s = HybridPidLikeConfig::<f64>::thesis();
    assert_eq!(
        s.inertia,
        Matrix3::new(30.0, 10.0, 5.0, 10.0, 20.0, 3.0, 5.0, 3.0, 15.0)
    );
    assert_eq!(
        (s.c_i, s.c_d, s.c_p),
        (Matrix3::identity() * 0.1, Matrix3::identity() * 15.0, 25.0)
    );
    assert_eq!(s.sign_rule, SignRule::Hysteresis { delta: 0.11 });
    let a = AntxHybridPidConfig::<f64>::antx();
    assert_eq!(a.inertia, Vector3::new(0.00307, 0.00307, 0.00239));
    assert_eq!(
        (a.c_i, a.c_d, a.c_p),
        (
            Vector3::new(18.0, 18.0, 0.003),
            Vector3::new(0.1, 0.1, 0.2),
            0.008
        )
    );
    assert_eq!(a.sign_rule, SignRule::Hysteresis { delta: 0.11 });
}

#[test]
fn set_config_revalidates_and_keeps_the_state() {
    let mut a = su();
    let meas = Measurement::new(unit(-0.5, 0.0, 0.0, 0.866), Vector3::zeros());
    for _ in 0..10 {
        a.step(&meas, &ReferenceSample::hold(level()));
    }
    let before = a.state();
    let mut config = *a.config();
    config.c_p = 10.0;
    a.set_config(config).unwrap();
    assert_eq!(a.state(), before);
    config.c_p = -1.0;
    assert!(a.set_config(config).is_err());
    assert_eq!(a.config().c_p, 10.0);
    let mut b = antx();
    let mut config = *b.config();
    config.c_d.y = 0.0;
    assert_eq!(b.set_config(config).unwrap_err().field, "antx.c_d");
}

#[test]
fn f32_laws_run() {
    let p = SamplePeriod::new(1e-3f32).unwrap();
    let mut a = HybridPidLikeLaw::new(HybridPidLikeConfig::<f32>::thesis(), p).unwrap();
    let mut b = AntxHybridPid::new(AntxHybridPidConfig::<f32>::antx(), p).unwrap();
    let meas = Measurement::new(
        from_euler_zyx(0.3f32, 0.2, -0.1),
        Vector3::new(0.1, 0.0, 0.2),
    );
    let sp = ReferenceSample::new(
        UnitQuaternion::identity(),
        Vector3::new(0.0, 0.1, 0.0),
        Vector3::zeros(),
    );
    let ua = a.step(&meas, &sp);
    let ub = b.step(&meas, &sp);
    let mut a64 = su();
    let ua64 = a64.step(
        &Measurement::new(from_euler_zyx(0.3, 0.2, -0.1), Vector3::new(0.1, 0.0, 0.2)),
        &ReferenceSample::new(level(), Vector3::new(0.0, 0.1, 0.0), Vector3::zeros()),
    );
    for k in 0..3 {
        assert!(
            (f64::from(ua.torque_b[k]) - ua64.torque_b[k]).abs()
                < 1e-4 * (1.0 + ua64.torque_b[k].abs())
        );
    }
    assert!(ub.moments.iter().all(|u| u.is_finite()));
}

// --------------------------------------------------------------------------- closed loops

/// One RK4 step of `q_dot = 1/2 q (x) [0, omega]`, `J omega_dot = (J omega) x omega + tau`,
/// with `tau` held (zero-order hold), then `q` renormalized.
fn rigid_body_rk4(
    q: &mut UnitQuaternion<f64>,
    w: &mut Vector3<f64>,
    j: &Matrix3<f64>,
    tau: &Vector3<f64>,
    dt: f64,
) {
    let j_inv = j.try_inverse().unwrap();
    let f = |q: &Quaternion<f64>, w: &Vector3<f64>| {
        (
            q * Quaternion::from_imag(*w) * 0.5,
            j_inv * ((j * w).cross(w) + tau),
        )
    };
    let q0 = *q.quaternion();
    let (k1q, k1w) = f(&q0, w);
    let (k2q, k2w) = f(&(q0 + k1q * (dt / 2.0)), &(*w + k1w * (dt / 2.0)));
    let (k3q, k3w) = f(&(q0 + k2q * (dt / 2.0)), &(*w + k2w * (dt / 2.0)));
    let (k4q, k4w) = f(&(q0 + k3q * dt), &(*w + k3w * dt));
    *q = safe_normalize(&(q0 + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0))).unwrap();
    *w += (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (dt / 6.0);
}

/// The exact reference of `omega_d = a sin(f t) (1, 1, 1)` from `q_d(0) = 1`: a rotation
/// about the fixed axis `(1, 1, 1)/sqrt 3` by `sqrt 3 a (1 - cos(f t)) / f`.
fn sine_reference(t: f64, a: f64, f: f64) -> ReferenceSample<f64> {
    let n = Vector3::new(1.0, 1.0, 1.0) / 3f64.sqrt();
    let phi = 3f64.sqrt() * a * (1.0 - (f * t).cos()) / f;
    let q_d = UnitQuaternion::new_unchecked(Quaternion::from_parts(
        (phi / 2.0).cos(),
        n * (phi / 2.0).sin(),
    ));
    ReferenceSample::new(
        q_d,
        Vector3::repeat(a * (f * t).sin()),
        Vector3::repeat(a * f * (f * t).cos()),
    )
}

#[test]
fn su_tracking_jumps_once_and_tracks_minus_q_d() {
    // su_tracking: J of (3.2), q(0) = (-0.5, 0, 0, 0.866) normalized,
    // omega(0) = 0, q_d(0) = 1, omega_d = sin(0.1 t) (1, 1, 1), Table 3.3 gains, 1 kHz.
    // Measured: one jump, at t = 0; at t = 30 s 1 + eta_e = 8.3e-5, |omega_e| = 2.6e-3 rad/s,
    // |q + q_d| = 0.013; the Lyapunov function V of the tracking module docs never rises by
    // more than 2e-12 in a tick (zero-order hold at 1 kHz) and falls from 25 to 0.064, which
    // checks the sign convention of Xi (with the thesis' R in place of R^T it would not hold).
    let config = HybridPidLikeConfig::thesis();
    let j = config.inertia;
    let mut law = HybridPidLikeLaw::new(config, period()).unwrap();
    let mut q = unit(-0.5, 0.0, 0.0, 0.866);
    let mut w = Vector3::zeros();
    let lyapunov = |out: &hybrid_core::HybridPidLikeOutput<f64>, i_e: &Vector3<f64>| {
        let h: f64 = out.h.sign();
        let s = out.omega_e + config.c_i * i_e;
        2.0 * config.c_p * (1.0 - h * out.q_e.w)
            + 0.5 * s.dot(&(j * s))
            + 0.5 * config.c_p * i_e.dot(&(config.c_i * i_e))
    };
    let mut jump_ticks = Vec::new();
    let mut v_prev = f64::INFINITY;
    let (mut v_first, mut worst_rise) = (0.0, 0.0f64);
    let mut last = None;
    for k in 0..=30_000u32 {
        let t = f64::from(k) * DT;
        let sp = sine_reference(t, 1.0, 0.1);
        let out = law.step(&Measurement::new(q, w), &sp);
        if out.jumped {
            jump_ticks.push(k);
        }
        let v = lyapunov(&out, &out.i_e);
        if k == 0 {
            v_first = v;
        } else {
            worst_rise = worst_rise.max(v - v_prev);
        }
        v_prev = v;
        rigid_body_rk4(&mut q, &mut w, &j, &out.torque_b, DT);
        last = Some((out, sp, v));
    }
    let (out, sp, v_end) = last.unwrap();
    assert_eq!(jump_ticks, [0]);
    assert_eq!(out.h, LogicVar::Neg);
    assert!(1.0 + out.q_e.w < 2e-4, "eta_e = {}", out.q_e.w);
    assert!(
        out.omega_e.norm() < 5e-3,
        "|omega_e| = {}",
        out.omega_e.norm()
    );
    let sum = q.into_inner() + sp.q_d.into_inner();
    assert!(sum.norm() < 0.03, "|q + q_d| = {}", sum.norm());
    assert!(worst_rise < 1e-9, "V rose by {worst_rise}");
    assert!(v_end < 0.01 * v_first, "V {v_first} -> {v_end}");
}

/// The ANT-X-like attitude plant: u -> first-order lag 0.02 s -> diag(tau_max) -> rigid body
/// with the ANT-X J, the reference filter on the sine reference of antx_tracking, the law
/// at 1 kHz from attitude (10, 10, 10) deg, omega(0) = 0.0101 (1, 1, 1). Returns per-second
/// samples of (angle error to the filter's q_d [deg], |omega_e|, jumps, max |u|).
fn antx_loop(config: AntxHybridPidConfig<f64>, seconds: u32) -> Vec<(f64, f64, u32, f64)> {
    let j = Matrix3::from_diagonal(&Vector3::new(0.00307, 0.00307, 0.00239));
    let tau_max = Vector3::new(0.166, 0.166, 0.047);
    let mut law = AntxHybridPid::new(config, period()).unwrap();
    let mut filter = ReferenceFilter::new(ReferenceFilterConfig::thesis(), period()).unwrap();
    let d = 10f64.to_radians();
    let mut q = from_euler_zyx(d, d, d);
    let mut w = Vector3::repeat(0.0101);
    let mut actuator = Vector3::zeros();
    let mut samples = Vec::new();
    let mut u_max = 0.0f64;
    for k in 0..=(seconds * 1000) {
        let t = f64::from(k) * DT;
        let sp = filter.step(&sine_reference(t, 0.1, 1.0).q_d);
        let out = law.step(&Measurement::new(q, w), &sp);
        assert!(out.moments.iter().all(|u| u.is_finite() && u.abs() <= 1.0));
        u_max = u_max.max(out.moments.amax());
        if k % 1000 == 0 {
            samples.push((
                rotation_angle(&out.q_e).to_degrees(),
                out.omega_e.norm(),
                out.jumps,
                u_max,
            ));
            u_max = 0.0;
        }
        actuator += (out.moments - actuator) * (DT / 0.02);
        rigid_body_rk4(&mut q, &mut w, &j, &tau_max.component_mul(&actuator), DT);
    }
    samples
}

#[test]
fn antx_gains_of_the_thesis_do_not_stabilize_the_antx_like_plant() {
    // What the model honestly shows (do not bend the model or the gains).
    // Linearized per axis, (2.34) on J theta'' = tau_max u is the cubic
    // s^3 + (k C_d/J) s^2 + k (C_i + c_p/J)/2 s + k C_i C_d/(2 J), k = tau_max, stable iff
    // k (C_i + c_p/J) > C_i. Roll/pitch: 0.166 (18 + 2.6) = 3.4 < 18, poles 0.47 +- 2.73j
    // (0.50 +- 2.74j with the 0.02 s lag). Even with the plant's own inertia in the law's
    // units (J / tau_max) the pair would be at -0.015 +- 3.0j, undamped for practical
    // purposes: the damping of that pair is about c_p / (4 C_d sqrt(C_i / 2)) = 0.007.
    // Measured: the error grows from 17 to 27 deg in 4 s, then the body tumbles: 109 deg at
    // 5 s, |omega_e| 5.7 rad/s at 6 s and 11.9 rad/s at 20 s, 12 jumps by 20 s, the moments
    // never saturating (max |u| 0.28).
    let samples = antx_loop(AntxHybridPidConfig::antx(), 20);
    let (angle4, ..) = samples[4];
    assert!(angle4 < 30.0, "{samples:?}");
    let worst_rate = samples.iter().map(|s| s.1).fold(0.0, f64::max);
    assert!(worst_rate > 5.0, "{samples:?}");
}

#[test]
fn antx_hybrid_pid_tracks_a_slow_reference_with_damped_gains() {
    // The same loop with gains for which the structure of (2.34) (Su's law without Xi) is
    // well damped: per axis the slow pair is about s^2 + c_p/(2 C_d) s + C_i/2 (for C_d/J
    // large), so C_i = 18 (the thesis' roll/pitch value, on all axes), C_d = 0.5, c_p = 4.2
    // give poles -2.33 +- 2.31j (roll/pitch) and -2.64 +- 3.42j, -6.1 (yaw), lag included.
    // Measured: no jump, no saturation (max |u| 0.41 in the first second, 0.005 after 3 s);
    // from 17 deg the error is 0.24 deg at 2 s; from 3 s on it stays below 0.072 deg and
    // |omega_e| below 0.0012 rad/s: the residual of the neglected omega_d_dot term, periodic
    // with the reference.
    let config = AntxHybridPidConfig {
        c_i: Vector3::repeat(18.0),
        c_d: Vector3::repeat(0.5),
        c_p: 4.2,
        ..AntxHybridPidConfig::antx()
    };
    let samples = antx_loop(config, 20);
    for (t, (angle, rate, jumps, u_max)) in samples.iter().enumerate() {
        assert_eq!(*jumps, 0);
        assert!(*u_max < 1.0, "saturated at {t} s: {samples:?}");
        if t >= 3 {
            assert!(*angle < 0.1 && *rate < 0.002, "at {t} s: {samples:?}");
            assert!(*u_max < 0.01, "at {t} s: {samples:?}");
        }
    }
}
