//! PX4's `RateControl` against values computed by hand: torque with the previous integrator,
//! saturation feedback, the 400 deg/s fade, landed, the integrator limit, non-finite guard.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::Vector3;
use hybrid_core::{RatePid, RatePidConfig, SamplePeriod, Saturation};

const DT: f64 = 0.001;

fn pid(config: RatePidConfig<f64>) -> RatePid<f64> {
    RatePid::new(config, SamplePeriod::new(DT).unwrap()).unwrap()
}

fn roll(x: f64) -> Vector3<f64> {
    Vector3::new(x, 0.0, 0.0)
}

#[test]
fn torque_uses_the_integrator_from_before_the_step() {
    // P 0.15, I 0.2, D 0.003 (PX4 defaults); e = 1 rad/s, alpha = 2 rad/s^2.
    let mut c = pid(RatePidConfig::px4_default());
    let out = c.update(&Vector3::zeros(), &roll(1.0), &roll(2.0), false);
    // 0.15 * 1 + 0 - 0.003 * 2
    assert_relative_eq!(out.torque.x, 0.144, epsilon = 1e-15);
    assert_relative_eq!(out.d.x, -0.006, epsilon = 1e-15);
    assert_eq!(out.i.x, 0.0);
    // i = f I e dt, f = 1 - (1 / (400 deg/s))^2 = 0.979482...
    let i1 = 0.000_195_896_492_062_485_33;
    assert_relative_eq!(c.state().integral.x, i1, epsilon = 1e-18);
    let out = c.update(&Vector3::zeros(), &roll(1.0), &roll(2.0), false);
    assert_relative_eq!(out.torque.x, 0.144 + i1, epsilon = 1e-15);
    assert_relative_eq!(c.state().integral.x, 2.0 * i1, epsilon = 1e-18);
}

#[test]
fn feed_forward_on_the_setpoint() {
    let mut cfg = RatePidConfig::px4_default();
    cfg.gain_ff = Vector3::new(0.0, 0.0, 0.5);
    let out = pid(cfg).update(
        &Vector3::new(0.0, 0.0, 2.0),
        &Vector3::new(0.0, 0.0, 2.0),
        &Vector3::zeros(),
        false,
    );
    // e = 0: only FF 0.5 * 2
    assert_relative_eq!(out.torque, Vector3::new(0.0, 0.0, 1.0), epsilon = 1e-15);
}

#[test]
fn integrator_gain_fades_with_rate_error() {
    // e = 200 deg/s: f = 1 - 0.5^2 = 0.75; i = 0.75 * 0.2 * 3.4907 * 0.001
    let mut c = pid(RatePidConfig::px4_default());
    c.update(
        &Vector3::zeros(),
        &roll(200f64.to_radians()),
        &Vector3::zeros(),
        false,
    );
    assert_relative_eq!(
        c.state().integral.x,
        0.000_523_598_775_598_298_9,
        epsilon = 1e-15
    );
    // e >= 400 deg/s: f = 0, nothing integrates
    let mut c = pid(RatePidConfig::px4_default());
    c.update(
        &Vector3::zeros(),
        &roll(450f64.to_radians()),
        &Vector3::zeros(),
        false,
    );
    assert_eq!(c.state().integral.x, 0.0);
}

#[test]
fn saturation_stops_integration_only_towards_the_saturated_side() {
    let mut c = pid(RatePidConfig::px4_default());
    let pos = Saturation {
        positive: [true, false, false],
        negative: [false; 3],
    };
    c.set_saturation(pos);
    c.update(&Vector3::zeros(), &roll(1.0), &Vector3::zeros(), false);
    assert_eq!(
        c.state().integral.x,
        0.0,
        "positive error into positive saturation"
    );
    c.update(&Vector3::zeros(), &roll(-1.0), &Vector3::zeros(), false);
    assert!(
        c.state().integral.x < 0.0,
        "negative error still integrates"
    );
    let mut c = pid(RatePidConfig::px4_default());
    let neg = Saturation {
        positive: [false; 3],
        negative: [true, false, false],
    };
    c.set_saturation(neg);
    c.update(&Vector3::zeros(), &roll(-1.0), &Vector3::zeros(), false);
    assert_eq!(c.state().integral.x, 0.0);
    c.update(&Vector3::zeros(), &roll(1.0), &Vector3::zeros(), false);
    assert!(c.state().integral.x > 0.0);
}

#[test]
fn landed_freezes_but_does_not_reset() {
    let mut c = pid(RatePidConfig::px4_default());
    for _ in 0..10 {
        c.update(&Vector3::zeros(), &roll(1.0), &Vector3::zeros(), false);
    }
    let frozen = c.state().integral;
    assert!(frozen.x > 0.0);
    let out = c.update(&Vector3::zeros(), &roll(1.0), &Vector3::zeros(), true);
    assert_eq!(c.state().integral, frozen);
    assert_relative_eq!(out.torque.x, 0.15 + frozen.x, epsilon = 1e-15);
}

#[test]
fn integrator_is_clamped_to_its_limit() {
    let mut cfg = RatePidConfig::px4_default();
    cfg.gain_i = Vector3::repeat(1000.0);
    let mut c = pid(cfg);
    for _ in 0..100 {
        c.update(
            &Vector3::zeros(),
            &Vector3::new(1.0, -1.0, 1.0),
            &Vector3::zeros(),
            false,
        );
    }
    assert_eq!(c.state().integral, Vector3::new(0.3, -0.3, 0.3));
}

#[test]
fn a_non_finite_integrator_update_keeps_the_old_value() {
    // I = f64::MAX, e = 2 rad/s: f I e overflows to +inf; PX4 keeps the old integrator.
    let mut cfg = RatePidConfig::px4_default();
    cfg.gain_i = Vector3::repeat(f64::MAX);
    let mut c = pid(cfg);
    let out = c.update(&Vector3::zeros(), &roll(2.0), &Vector3::zeros(), false);
    assert_eq!(c.state().integral, Vector3::zeros());
    assert!(out.torque.iter().all(|x| x.is_finite()));
}

#[test]
fn non_finite_inputs_hold_the_last_torque() {
    let mut c = pid(RatePidConfig::px4_default());
    let good = c.update(&Vector3::zeros(), &roll(1.0), &Vector3::zeros(), false);
    let i = c.state().integral;
    for (omega, alpha, sp) in [
        (roll(f64::NAN), Vector3::zeros(), roll(1.0)),
        (Vector3::zeros(), roll(f64::INFINITY), roll(1.0)),
        (Vector3::zeros(), Vector3::zeros(), roll(f64::NAN)),
    ] {
        let out = c.update(&omega, &sp, &alpha, false);
        assert_eq!(out.torque, good.torque);
        assert!(out.fault.held);
        assert_eq!(c.state().integral, i, "integrator frozen");
    }
}

#[test]
fn thesis_table_3_2_values() {
    let c = RatePidConfig::<f64>::thesis_table_3_2();
    assert_eq!(c.gain_p, Vector3::new(0.08, 0.08, 0.2));
    assert_eq!(c.gain_i, Vector3::new(0.05, 0.05, 0.1));
    assert_eq!(c.gain_d, Vector3::new(0.0015, 0.0015, 0.0));
}

#[test]
fn negative_gain_is_rejected() {
    let mut cfg = RatePidConfig::<f64>::px4_default();
    cfg.gain_d.z = -0.1;
    let e = RatePid::new(cfg, SamplePeriod::new(DT).unwrap()).unwrap_err();
    assert_eq!(e.to_string(), "rate.gain_d[2]: must be >= 0 (got -0.1)");
}
