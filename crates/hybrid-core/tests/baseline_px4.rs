//! The attitude P law against values computed by hand from PX4's documented semantics
//! (`AttitudeControl::update`), and the sign rules of the three cascades.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use hybrid_core::quat::from_euler_zyx;
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeLawState, AttitudeSetpoint, ConfigProblem, LogicVar,
    SamplePeriod, SignRule,
};

fn deg(x: f64) -> f64 {
    x.to_radians()
}

fn law(config: AttitudeConfig<f64>) -> AttitudeLaw<f64> {
    AttitudeLaw::new(config, SamplePeriod::from_hz(250.0).unwrap()).unwrap()
}

fn px4(yaw_weight: f64) -> AttitudeConfig<f64> {
    AttitudeConfig {
        yaw_weight,
        ..AttitudeConfig::px4_default(SignRule::Px4Canonical)
    }
}

fn level() -> UnitQuaternion<f64> {
    from_euler_zyx(0.0, 0.0, 0.0)
}

#[test]
fn roll_error_yaw_weight_one() {
    // qe = (cos 15, sin 15, 0, 0); rate = 2 * 6.5 * sin 15 deg on roll.
    let mut l = law(px4(1.0));
    let out = l.step(
        &level(),
        &AttitudeSetpoint::hold(from_euler_zyx(deg(30.0), 0.0, 0.0)),
    );
    assert_relative_eq!(
        out.rate_sp_b,
        Vector3::new(3.364_647_586_332_769_6, 0.0, 0.0),
        epsilon = 1e-12
    );
    // our error q_e = q_d^-1 q: eps has the opposite sign of PX4's
    assert_relative_eq!(out.q_e.i, -deg(15.0).sin(), epsilon = 1e-12);
    assert_eq!(out.h, LogicVar::Pos);
}

#[test]
fn rate_limit_clamps_each_axis() {
    // 2 * 6.5 * sin 45 deg = 9.19 rad/s > 220 deg/s = 3.8397 rad/s
    let mut l = law(px4(1.0));
    let out = l.step(
        &level(),
        &AttitudeSetpoint::hold(from_euler_zyx(deg(90.0), 0.0, 0.0)),
    );
    assert_relative_eq!(
        out.rate_sp_b,
        Vector3::new(3.839_724_354_387_525, 0.0, 0.0),
        epsilon = 1e-12
    );
    let out = l.step(
        &level(),
        &AttitudeSetpoint::hold(from_euler_zyx(deg(-90.0), 0.0, 0.0)),
    );
    assert_relative_eq!(out.rate_sp_b.x, -3.839_724_354_387_525, epsilon = 1e-12);
}

#[test]
fn yaw_weight_scales_the_yaw_angle_and_divides_the_gain() {
    // Pure yaw error of 60 deg, w = 0.4: the weighted error is a 24 deg yaw,
    // K_z = 2.8 / 0.4 = 7, rate = 2 * 7 * sin 12 deg.
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.0, 0.0, deg(60.0)));
    let out = law(px4(0.4)).step(&level(), &sp);
    assert_relative_eq!(
        out.rate_sp_b,
        Vector3::new(0.0, 0.0, 2.910_763_671_448_630_2),
        epsilon = 1e-12
    );
    // w = 1: the plain law, 2 * 2.8 * sin 30 deg = 2.8
    let out = law(px4(1.0)).step(&level(), &sp);
    assert_relative_eq!(out.rate_sp_b, Vector3::new(0.0, 0.0, 2.8), epsilon = 1e-12);
}

#[test]
fn yaw_weight_zero_controls_tilt_only() {
    // q_d = Rz(90) Rx(20): desired body z = (sin 20, 0, cos 20) in NED, reached by a 20 deg
    // rotation about NED y; with w = 0 no yaw is commanded: rate = (0, 2 * 6.5 * sin 10, 0).
    let sp = AttitudeSetpoint::hold(from_euler_zyx(deg(20.0), 0.0, deg(90.0)));
    let out = law(px4(0.0)).step(&level(), &sp);
    assert_relative_eq!(
        out.rate_sp_b,
        Vector3::new(0.0, 2.257_426_309_670_094, 0.0),
        epsilon = 1e-12
    );
}

#[test]
fn yaw_rate_feed_forward_is_the_ned_down_axis_in_body_axes() {
    // Rolled 90 deg, no error: NED down is body +y, so a 1 rad/s yaw rate commands pitch rate.
    let q = from_euler_zyx(deg(90.0), 0.0, 0.0);
    let out = law(px4(0.4)).step(
        &q,
        &AttitudeSetpoint {
            q_wb: q,
            yaw_rate: 1.0,
        },
    );
    assert_relative_eq!(out.rate_sp_b, Vector3::new(0.0, 1.0, 0.0), epsilon = 1e-12);
    // NaN feed-forward is ignored (PX4: is_finite check) and flagged.
    let out = law(px4(0.4)).step(
        &q,
        &AttitudeSetpoint {
            q_wb: q,
            yaw_rate: f64::NAN,
        },
    );
    assert_relative_eq!(out.rate_sp_b, Vector3::zeros(), epsilon = 1e-12);
    assert!(out.fault.setpoint && !out.fault.held);
}

#[test]
fn tilt_flip_falls_back_to_the_full_setpoint() {
    // Desired roll 180 deg: the tilt arc is a flip, PX4 uses q_d itself; qe = (0, 1, 0, 0)
    // whose canonical sign comes from x: rate = 2 * 6.5 on roll, clamped to 220 deg/s.
    let sp = AttitudeSetpoint::hold(from_euler_zyx(deg(180.0), 0.0, 0.0));
    let out = law(px4(0.4)).step(&level(), &sp);
    assert_relative_eq!(
        out.rate_sp_b,
        Vector3::new(3.839_724_354_387_525, 0.0, 0.0),
        epsilon = 1e-9
    );
}

#[test]
fn past_180_baseline_takes_the_short_way_hybrid_keeps_going() {
    // Yaw error 190 deg: eta_e = cos 95 deg = -0.087, inside the hysteresis band of 0.11.
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.0, 0.0, deg(190.0)));
    let expected = 5.578_690_309_313_774_5; // 2 * 2.8 * sin 95 deg
    let base = law(AttitudeConfig::thesis(SignRule::Px4Canonical)).step(&level(), &sp);
    assert_relative_eq!(base.rate_sp_b.z, -expected, epsilon = 1e-12);
    assert_eq!(base.h, LogicVar::Neg);
    let hybrid = law(AttitudeConfig::thesis(SignRule::thesis_hybrid())).step(&level(), &sp);
    assert_relative_eq!(hybrid.rate_sp_b.z, expected, epsilon = 1e-12);
    assert!(!hybrid.jumped);
    assert_eq!(hybrid.h, LogicVar::Pos);
    let cont = law(AttitudeConfig::thesis(SignRule::continuous())).step(&level(), &sp);
    assert_relative_eq!(cont.rate_sp_b.z, expected, epsilon = 1e-12);
    // Further past: 220 deg, eta_e = -0.34 < -delta: the hybrid jumps and turns back.
    let sp = AttitudeSetpoint::hold(from_euler_zyx(0.0, 0.0, deg(220.0)));
    let mut l = law(AttitudeConfig::thesis(SignRule::thesis_hybrid()));
    let out = l.step(&level(), &sp);
    assert!(out.jumped && out.h == LogicVar::Neg && out.jumps == 1);
    assert!(out.rate_sp_b.z < 0.0);
    // ... and a held h = -1 state stays there on the next tick (left the jump set).
    assert!(!l.step(&level(), &sp).jumped);
}

#[test]
fn forced_h_minus_one_jumps_once_at_zero_error() {
    // GIVEN h = -1 and no error (eta = 1): h eta = -1 < -delta, one jump, then nothing.
    let mut l = law(AttitudeConfig::thesis(SignRule::thesis_hybrid()));
    l.reset(AttitudeLawState::new(LogicVar::Neg));
    let sp = AttitudeSetpoint::hold(level());
    assert!(l.step(&level(), &sp).jumped);
    assert!(!l.step(&level(), &sp).jumped);
    assert_eq!(l.state().logic.jumps, 1);
}

#[test]
fn invalid_configs_are_errors_naming_the_field() {
    let period = SamplePeriod::from_hz(250.0).unwrap();
    let bad = |c: AttitudeConfig<f64>| AttitudeLaw::new(c, period).unwrap_err();
    let mut c = px4(0.4);
    c.kp.y = -1.0;
    let e = bad(c);
    assert_eq!(
        (e.field, e.axis, e.problem),
        ("attitude.kp", Some(1), ConfigProblem::Negative)
    );
    assert_eq!(e.to_string(), "attitude.kp[1]: must be >= 0 (got -1)");
    let e = bad(px4(1.5));
    assert_eq!(e.field, "attitude.yaw_weight");
    assert_eq!(
        e.to_string(),
        "attitude.yaw_weight: must be in [0, 1] (got 1.5)"
    );
    let mut c = px4(0.4);
    c.rate_limit.z = 0.0;
    assert_eq!(bad(c).problem, ConfigProblem::NotPositive);
    let mut c = px4(0.4);
    c.kp.x = f64::NAN;
    assert_eq!(bad(c).problem, ConfigProblem::NotFinite);
    let c = AttitudeConfig::thesis(SignRule::Hysteresis { delta: -0.5 });
    assert_eq!(bad(c).field, "attitude.sign_rule.delta");
    assert!(SamplePeriod::<f64>::new(0.0).is_err());
    assert!(SamplePeriod::<f64>::new(f64::NAN).is_err());
    assert!(SamplePeriod::<f64>::from_hz(-5.0).is_err());
}

#[test]
fn set_config_revalidates_and_keeps_h() {
    let mut l = law(AttitudeConfig::thesis(SignRule::thesis_hybrid()));
    l.reset(AttitudeLawState::new(LogicVar::Neg));
    assert!(l.set_config(px4(2.0)).is_err());
    assert_eq!(l.config().yaw_weight, 1.0);
    l.set_config(AttitudeConfig::px4_default(SignRule::thesis_hybrid()))
        .unwrap();
    assert_eq!(l.state().logic.h, LogicVar::Neg);
    assert_eq!(l.config().yaw_weight, 0.4);
}
