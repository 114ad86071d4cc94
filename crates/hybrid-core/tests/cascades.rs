//! The cascades and Mayhew's law as a whole: scheduling, saturation feedback, the
//! double-cover symmetry, and bad input (never NaN, never a panic, documented holds).

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::{antipode, from_euler_zyx};
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeLawState, AttitudeSetpoint, Cascade, CascadeConfig,
    CascadeState, ConfigProblem, Controller, LogicVar, MayhewConfig, MayhewLaw, MayhewState,
    Measurement, SamplePeriod, Saturation, SignRule,
};
use proptest::prelude::*;

fn period() -> SamplePeriod<f64> {
    SamplePeriod::from_hz(1000.0).unwrap()
}

fn unit(w: f64, x: f64, y: f64, z: f64) -> UnitQuaternion<f64> {
    hybrid_core::quat::safe_normalize(&Quaternion::new(w, x, y, z)).unwrap()
}

fn level() -> UnitQuaternion<f64> {
    UnitQuaternion::identity()
}

#[test]
fn attitude_law_runs_every_divider_ticks_and_holds_in_between() {
    let mut c = Cascade::new(CascadeConfig::thesis(SignRule::thesis_hybrid()), period()).unwrap();
    assert_relative_eq!(c.attitude_period().rate_hz(), 250.0, epsilon = 1e-9);
    let meas = Measurement::new(level(), Vector3::zeros());
    let sp1 = AttitudeSetpoint::hold(from_euler_zyx(0.1, 0.0, 0.0));
    let sp2 = AttitudeSetpoint::hold(from_euler_zyx(-0.1, 0.0, 0.0));
    let ticks: Vec<_> = (0..9)
        .map(|k| c.step(&meas, if k < 2 { &sp1 } else { &sp2 }))
        .collect();
    let att: Vec<bool> = ticks.iter().map(|o| o.attitude_tick).collect();
    assert_eq!(
        att,
        [true, false, false, false, true, false, false, false, true]
    );
    // sp2 from tick 2 on, but the rate setpoint changes only at tick 4
    assert!(ticks[3].rate_sp_b.x > 0.0);
    assert!(ticks[4].rate_sp_b.x < 0.0);
}

#[test]
fn moments_are_clamped_and_saturation_feeds_the_integrator() {
    // A large roll error with a big P gain: moment clamps at +1, the positive flag is set,
    // and the roll integrator does not wind up while it stays saturated.
    let mut cfg = CascadeConfig::thesis(SignRule::thesis_hybrid());
    cfg.rate.gain_p = Vector3::repeat(5.0);
    cfg.attitude_divider = 1;
    let mut c = Cascade::new(cfg, period()).unwrap();
    let meas = Measurement::new(level(), Vector3::zeros());
    // roll error 0.3 rad: rate setpoint 3 rad/s, below the 400 deg/s fade-out
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.3, 0.0, 0.0));
    let first = c.step(&meas, &sp);
    assert_eq!(first.moments.x, 1.0);
    assert!(first.rate_pid.torque.x > 1.0);
    assert_eq!(first.saturation.positive, [true, false, false]);
    // first step integrated (no flags yet), then frozen
    let i1 = c.state().rate.integral.x;
    assert!(i1 > 0.0);
    for _ in 0..50 {
        let out = c.step(&meas, &sp);
        assert_eq!(out.moments.x, 1.0);
    }
    assert_eq!(c.state().rate.integral.x, i1);
    // a mixer's report is merged: negative yaw saturation blocks negative yaw integration
    let sp_yaw = AttitudeSetpoint::hold(from_euler_zyx(0.0, 0.0, -0.5));
    c.reset(CascadeState::default());
    c.set_mixer_saturation(Saturation {
        positive: [false; 3],
        negative: [false, false, true],
    });
    c.step(&meas, &sp_yaw);
    assert_eq!(c.state().rate.integral.z, 0.0);
}

#[test]
fn landed_freezes_the_rate_integrator() {
    let mut c = Cascade::new(CascadeConfig::thesis(SignRule::Px4Canonical), period()).unwrap();
    c.set_landed(true);
    let meas = Measurement::new(level(), Vector3::zeros());
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.2, 0.1, 0.3));
    for _ in 0..20 {
        c.step(&meas, &sp);
    }
    assert_eq!(c.state().rate.integral, Vector3::zeros());
}

#[test]
fn constructors_set_their_sign_rule() {
    let cfg = CascadeConfig::thesis(SignRule::thesis_hybrid());
    let b = Cascade::baseline(cfg, period()).unwrap();
    assert_eq!(b.config().attitude.sign_rule, SignRule::Px4Canonical);
    let h = Cascade::hybrid(cfg, 0.3, period()).unwrap();
    assert_eq!(
        h.config().attitude.sign_rule,
        SignRule::Hysteresis { delta: 0.3 }
    );
    let c = Cascade::continuous(cfg, period()).unwrap();
    assert_eq!(
        c.config().attitude.sign_rule,
        SignRule::Hysteresis { delta: 1.0 }
    );
    assert!(Cascade::hybrid(cfg, -0.1, period()).is_err());
    let mut bad = cfg;
    bad.attitude_divider = 0;
    let e = Cascade::new(bad, period()).unwrap_err();
    assert_eq!(
        (e.field, e.problem),
        ("attitude_divider", ConfigProblem::Zero)
    );
}

// ---------------------------------------------------------------- bad input

fn nan_q() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0))
}

fn zero_q() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, 0.0, 0.0, 0.0))
}

#[test]
fn bad_attitude_holds_the_rate_setpoint_and_skips_the_logic() {
    let mut cfg = CascadeConfig::thesis(SignRule::thesis_hybrid());
    cfg.attitude_divider = 1;
    let mut c = Cascade::new(cfg, period()).unwrap();
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.0, 0.0, 3.0));
    let good = c.step(&Measurement::new(level(), Vector3::zeros()), &sp);
    for q in [nan_q(), zero_q()] {
        let out = c.step(&Measurement::new(q, Vector3::zeros()), &sp);
        assert!(out.fault.attitude && out.fault.held);
        assert_eq!(out.rate_sp_b, good.rate_sp_b);
        assert!(out.moments.iter().all(|u| u.is_finite()));
        assert!(!out.jumped);
    }
    let out = c.step(
        &Measurement::new(level(), Vector3::zeros()),
        &AttitudeSetpoint::hold(nan_q()),
    );
    assert!(out.fault.setpoint && out.fault.held);
    assert_eq!(out.rate_sp_b, good.rate_sp_b);
    // a non-unit but usable quaternion is renormalized, not a fault
    let scaled = UnitQuaternion::new_unchecked(level().into_inner() * 3.0);
    let out = c.step(&Measurement::new(scaled, Vector3::zeros()), &sp);
    assert!(!out.fault.any());
    assert_relative_eq!(out.rate_sp_b, good.rate_sp_b, epsilon = 1e-12);
}

#[test]
fn bad_rates_hold_the_moments() {
    let mut c = Cascade::new(CascadeConfig::thesis(SignRule::Px4Canonical), period()).unwrap();
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.3, 0.0, 0.0));
    let good = c.step(&Measurement::new(level(), Vector3::zeros()), &sp);
    let mut meas = Measurement::new(level(), Vector3::new(f64::NAN, 0.0, 0.0));
    let out = c.step(&meas, &sp);
    assert!(out.fault.rates && out.fault.held);
    assert_eq!(out.moments, good.moments);
    meas.omega_b = Vector3::zeros();
    meas.alpha_b = Vector3::new(0.0, f64::NEG_INFINITY, 0.0);
    assert_eq!(c.step(&meas, &sp).moments, good.moments);
}

#[test]
fn mayhew_bad_input_holds_the_torque() {
    let mut m = MayhewLaw::new(MayhewConfig::thesis(), period()).unwrap();
    let good = m.step(
        &Measurement::new(from_euler_zyx(0.5, 0.0, 0.0), Vector3::zeros()),
        &level(),
    );
    for meas in [
        Measurement::new(nan_q(), Vector3::zeros()),
        Measurement::new(level(), Vector3::new(0.0, f64::NAN, 0.0)),
    ] {
        let out = m.step(&meas, &level());
        assert!(out.fault.held);
        assert_eq!(out.torque_b, good.torque_b);
    }
    assert!(
        m.step(&Measurement::new(level(), Vector3::zeros()), &zero_q())
            .fault
            .setpoint
    );
}

fn arb_quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-degenerate", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 1e-3
        })
        .prop_map(|(w, x, y, z)| unit(w, x, y, z))
}

fn arb_component() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -50.0f64..50.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn never_nan_moments_never_outside_unit_range(
        qw in arb_component(), qx in arb_component(), qy in arb_component(), qz in arb_component(),
        w in arb_component(), a in arb_component(), yaw_rate in arb_component(),
        sp in arb_quat(), rule in 0usize..3,
    ) {
        let rule = [SignRule::Px4Canonical, SignRule::thesis_hybrid(), SignRule::continuous()][rule];
        let mut c = Cascade::new(CascadeConfig::px4_default(rule), period()).unwrap();
        let q = UnitQuaternion::new_unchecked(Quaternion::new(qw, qx, qy, qz));
        let mut meas = Measurement::new(q, Vector3::new(w, -w, a));
        meas.alpha_b = Vector3::new(a, 0.0, w);
        let sp = AttitudeSetpoint { q_wb: sp, yaw_rate };
        for _ in 0..6 {
            let out = c.step(&meas, &sp);
            prop_assert!(out.moments.iter().all(|u| u.is_finite() && u.abs() <= 1.0));
            prop_assert!(out.rate_sp_b.iter().all(|u| u.is_finite()));
        }
        let mut m = MayhewLaw::new(MayhewConfig::thesis(), period()).unwrap();
        let out = m.step(&meas, &sp.q_wb);
        prop_assert!(out.torque_b.iter().all(|u| u.is_finite()));
    }

    #[test]
    fn hybrid_law_is_double_cover_symmetric(
        q in arb_quat(), q_d in arb_quat(), delta in 0.0f64..1.2, w in 0.0f64..=1.0,
        neg in any::<bool>(),
    ) {
        // u(q, h) = u(-q, -h), with the yaw-weighted path too
        let cfg = AttitudeConfig { yaw_weight: w, ..AttitudeConfig::px4_default(SignRule::Hysteresis { delta }) };
        let h = if neg { LogicVar::Neg } else { LogicVar::Pos };
        let sp = AttitudeSetpoint::hold(q_d);
        let mut a = AttitudeLaw::new(cfg, period()).unwrap();
        a.reset(AttitudeLawState::new(h));
        let mut b = AttitudeLaw::new(cfg, period()).unwrap();
        b.reset(AttitudeLawState::new(h.flipped()));
        let ua = a.step(&q, &sp);
        let ub = b.step(&antipode(&q), &sp);
        prop_assert!((ua.rate_sp_b - ub.rate_sp_b).amax() < 1e-9, "{} vs {}", ua.rate_sp_b, ub.rate_sp_b);
        prop_assert_eq!(ua.jumped, ub.jumped);
        prop_assert_eq!(ua.h, ub.h.flipped());
    }

    #[test]
    fn baseline_is_invariant_under_q_to_minus_q(q in arb_quat(), q_d in arb_quat(), w in 0.0f64..=1.0) {
        // u(q) = u(-q), and u does not depend on the sign of q_d either
        let cfg = AttitudeConfig { yaw_weight: w, ..AttitudeConfig::px4_default(SignRule::Px4Canonical) };
        let run = |q: &UnitQuaternion<f64>, q_d: &UnitQuaternion<f64>| {
            AttitudeLaw::new(cfg, period()).unwrap().step(q, &AttitudeSetpoint::hold(*q_d)).rate_sp_b
        };
        let u = run(&q, &q_d);
        prop_assert!((u - run(&antipode(&q), &q_d)).amax() < 1e-9);
        prop_assert!((u - run(&q, &antipode(&q_d))).amax() < 1e-9);
    }

    #[test]
    fn with_yaw_weight_one_every_rule_is_the_plain_law(q in arb_quat(), q_d in arb_quat(), rule in 0usize..3) {
        // omega_sp = sat(-2 K s eps_e) with s = h after the tick
        let rule = [SignRule::Px4Canonical, SignRule::thesis_hybrid(), SignRule::continuous()][rule];
        let cfg = AttitudeConfig::thesis(rule);
        let out = AttitudeLaw::new(cfg, period()).unwrap().step(&q, &AttitudeSetpoint::hold(q_d));
        let q_e = q_d.inverse() * q;
        let s = out.h.sign::<f64>();
        let expected = (q_e.imag() * (-2.0 * s)).component_mul(&cfg.kp).map(|x| x.clamp(-10.0, 10.0));
        prop_assert!((out.rate_sp_b - expected).amax() < 1e-9);
        prop_assert!((out.q_e.into_inner() - q_e.into_inner()).norm() < 1e-12);
    }

    #[test]
    fn mayhew_is_double_cover_symmetric(
        q in arb_quat(), q_d in arb_quat(), wx in -3.0f64..3.0, wy in -3.0f64..3.0, neg in any::<bool>()
    ) {
        let h = if neg { LogicVar::Neg } else { LogicVar::Pos };
        let omega = Vector3::new(wx, wy, 0.5);
        let mut a = MayhewLaw::new(MayhewConfig::thesis(), period()).unwrap();
        a.reset(MayhewState::new(h));
        let mut b = MayhewLaw::new(MayhewConfig::thesis(), period()).unwrap();
        b.reset(MayhewState::new(h.flipped()));
        let ua = a.step(&Measurement::new(q, omega), &q_d);
        let ub = b.step(&Measurement::new(antipode(&q), omega), &q_d);
        prop_assert!((ua.torque_b - ub.torque_b).amax() < 1e-12);
        prop_assert_eq!(ua.jumped, ub.jumped);
    }
}

#[test]
fn mayhew_hand_values() {
    // q = roll 90 deg, q_d = identity, h = +1: eps_e = (sin 45, 0, 0); omega = (1, 2, 3),
    // c = 1, K = 2 I: tau = (-sin 45 - 2, -4, -6).
    let mut m = MayhewLaw::new(MayhewConfig::thesis(), period()).unwrap();
    let out = m.step(
        &Measurement::new(
            from_euler_zyx(90f64.to_radians(), 0.0, 0.0),
            Vector3::new(1.0, 2.0, 3.0),
        ),
        &level(),
    );
    assert_relative_eq!(
        out.torque_b,
        Vector3::new(-2.707_106_781_186_547_5, -4.0, -6.0),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        out.proportional + out.damping,
        out.torque_b,
        epsilon = 1e-15
    );
    assert!(!out.jumped);
}

#[test]
fn mayhew_h_minus_one_jumps_once_at_the_first_tick() {
    // mayhew_stabilization variant: h(0) = -1, q(0) = 1 -> h eta = -1 < -0.11
    let mut m = MayhewLaw::new(MayhewConfig::thesis(), period()).unwrap();
    m.reset(MayhewState::new(LogicVar::Neg));
    let meas = Measurement::new(level(), Vector3::new(0.3, -0.4, 0.5));
    let first = m.step(&meas, &level());
    assert!(first.jumped && first.h == LogicVar::Pos && first.jumps == 1);
    assert!(!m.step(&meas, &level()).jumped);
}

#[test]
fn mayhew_rejects_a_damping_that_is_not_spd() {
    let mut cfg = MayhewConfig::<f64>::thesis();
    cfg.k_omega = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
    let e = MayhewLaw::new(cfg, period()).unwrap_err();
    assert_eq!(
        (e.field, e.problem),
        (
            "torque.k_omega",
            ConfigProblem::NotSymmetricPositiveDefinite
        )
    );
    cfg.k_omega = Matrix3::new(2.0, 1.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0);
    assert!(MayhewLaw::new(cfg, period()).is_err(), "asymmetric");
    cfg.k_omega = Matrix3::identity();
    cfg.c = 0.0;
    assert_eq!(MayhewLaw::new(cfg, period()).unwrap_err().field, "torque.c");
}
