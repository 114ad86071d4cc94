//! PX4's `PositionControl` against values computed by hand: hover equilibrium, the P and
//! velocity-P chain, the tilt limit, vertical priority, both anti-windups, the attitude from
//! the thrust direction (`bodyzToAttitude` and its corner cases), bad input, config errors.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use approx::assert_relative_eq;
use hybrid_core::nalgebra::{UnitQuaternion, Vector2, Vector3};
use hybrid_core::position::{
    GRAVITY, body_z_to_attitude, constrain_xy, limit_tilt, thrust_to_attitude,
};
use hybrid_core::quat::{body_z_in_ned, from_euler_zyx};
use hybrid_core::{
    ConfigProblem, Controller, PositionConfig, PositionController, PositionMeasurement,
    PositionSetpoint, PositionState, SamplePeriod,
};
use proptest::prelude::*;

const DT: f64 = 0.01; // 100 Hz, the position loop's default
const G: f64 = GRAVITY;

fn controller() -> PositionController<f64> {
    PositionController::new(
        PositionConfig::px4_default(),
        SamplePeriod::new(DT).unwrap(),
    )
    .unwrap()
}

fn at_rest(p: Vector3<f64>) -> PositionMeasurement<f64> {
    PositionMeasurement::new(p, Vector3::zeros())
}

fn hover_point() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -1.5)
}

/// The rotation angle between two attitudes (sign of the quaternions ignored) [rad].
fn angle(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    hybrid_core::quat::rotation_angle(&(a.inverse() * b))
}

/// A unit vector along (x, y, z).
fn unit3(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z).try_normalize(0.0).unwrap()
}

/// Angle of a thrust vector from vertical (up) [rad].
fn tilt(thrust: &Vector3<f64>) -> f64 {
    thrust.xy().norm().atan2(-thrust.z)
}

// ---------------------------------------------------------------------------------------------
// Equilibrium and the P -> velocity P chain
// ---------------------------------------------------------------------------------------------

#[test]
fn hover_equilibrium_is_hover_thrust_and_level_with_the_yaw() {
    // GIVEN the vehicle at the setpoint, at rest, yaw setpoint 0.3 rad
    let mut c = controller();
    let sp = PositionSetpoint::hold(hover_point(), 0.3);
    for _ in 0..50 {
        let out = c.step(&at_rest(hover_point()), &sp);
        // THEN hover thrust straight up, level with the heading, nothing integrates
        assert_eq!(out.thrust_ned, Vector3::new(0.0, 0.0, -0.5));
        assert_eq!(out.collective_thrust, 0.5);
        assert!(angle(&out.q_d, &from_euler_zyx(0.0, 0.0, 0.3)) < 1e-12);
        assert_eq!(out.velocity_sp, Vector3::zeros());
        assert_eq!(out.acceleration_sp, Vector3::zeros());
        assert_eq!(out.integral, Vector3::zeros());
        assert!(!out.fault.any());
    }
}

#[test]
fn small_horizontal_error_goes_through_position_p_then_velocity_p() {
    // GIVEN 1 m north of the vehicle, at rest, integrator zero
    let mut c = controller();
    let sp = PositionSetpoint::hold(Vector3::new(1.0, 0.0, -1.5), 0.0);
    let out = c.step(&at_rest(hover_point()), &sp);
    // THEN v_sp = 0.95 * 1 m/s (MPC_XY_P), a_sp = 1.8 * 0.95 = 1.71 m/s^2 (MPC_XY_VEL_P_ACC)
    assert_relative_eq!(
        out.velocity_sp,
        Vector3::new(0.95, 0.0, 0.0),
        epsilon = 1e-15
    );
    assert_relative_eq!(
        out.acceleration_sp,
        Vector3::new(1.71, 0.0, 0.0),
        epsilon = 1e-15
    );
    // thrust = (-a_x, 0, g) * (0 - h) / g: x = 1.71 * 0.5 / 9.81, z = -0.5 (vertical kept)
    let tx = 1.71 * 0.5 / 9.81;
    assert_relative_eq!(out.thrust_ned, Vector3::new(tx, 0.0, -0.5), epsilon = 1e-15);
    assert_relative_eq!(
        out.collective_thrust,
        (tx * tx + 0.25).sqrt(),
        epsilon = 1e-15
    );
    // nose down by atan(1.71 / 9.81) = 9.888 deg, heading kept
    let pitch = -(1.71f64 / 9.81).atan();
    assert!(angle(&out.q_d, &from_euler_zyx(0.0, pitch, 0.0)) < 1e-12);
    assert_relative_eq!(pitch.to_degrees(), -9.888, epsilon = 1e-3);
    // i = 0.95 * 0.4 (MPC_XY_VEL_I_ACC) * 0.01 s
    assert_relative_eq!(
        out.integral,
        Vector3::new(0.0038, 0.0, 0.0),
        epsilon = 1e-15
    );

    // AND the next step uses that integrator, with the velocity and D terms
    let meas = PositionMeasurement {
        position_ned: hover_point(),
        velocity_ned: Vector3::new(0.2, 0.0, 0.0),
        acceleration_ned: Vector3::new(0.5, 0.0, 0.0),
    };
    let out = c.step(&meas, &sp);
    // a = 1.8 (0.95 - 0.2) + 0.0038 - 0.2 * 0.5
    assert_relative_eq!(
        out.acceleration_sp.x,
        1.8 * 0.75 + 0.0038 - 0.1,
        epsilon = 1e-15
    );
    assert_relative_eq!(out.integral.x, 0.0038 + 0.75 * 0.4 * DT, epsilon = 1e-15);
}

#[test]
fn small_vertical_error_and_feed_forwards() {
    // GIVEN 0.5 m below the setpoint (NED: setpoint z smaller), feed-forwards on
    let mut c = controller();
    let sp = PositionSetpoint {
        position_ned: Vector3::new(0.0, 0.0, -2.0),
        velocity_ff_ned: Vector3::new(0.0, 0.3, -0.1),
        acceleration_ff_ned: Vector3::new(0.0, 0.0, -0.2),
        yaw: 0.0,
    };
    let out = c.step(&at_rest(hover_point()), &sp);
    // THEN v_sp = (0, 0.3, 1.0 * -0.5 - 0.1), a = (0, 1.8 * 0.3, 4 * -0.6 - 0.2)
    assert_relative_eq!(
        out.velocity_sp,
        Vector3::new(0.0, 0.3, -0.6),
        epsilon = 1e-15
    );
    assert_relative_eq!(
        out.acceleration_sp,
        Vector3::new(0.0, 0.54, -2.6),
        epsilon = 1e-15
    );
    // thrust = (-a_x, -a_y, g) (a_z h/g - h) / g
    let k = (-2.6 * 0.5 / G - 0.5) / G;
    assert_relative_eq!(
        out.thrust_ned,
        Vector3::new(0.0, -0.54 * k, G * k),
        epsilon = 1e-15
    );
}

#[test]
fn horizontal_velocity_limit_keeps_the_p_part_first() {
    // constrainXY: P part alone beyond the limit -> scaled to it
    let v = constrain_xy(&Vector2::new(20.0, 0.0), &Vector2::new(0.0, 5.0), 12.0);
    assert_relative_eq!(v, Vector2::new(12.0, 0.0), epsilon = 1e-12);
    // P part fits: the feed-forward fills up to the limit along its own direction
    let v = constrain_xy(&Vector2::new(6.0, 0.0), &Vector2::new(0.0, 20.0), 10.0);
    assert_relative_eq!(v, Vector2::new(6.0, 8.0), epsilon = 1e-12);
    // sum inside: unchanged
    let v = constrain_xy(&Vector2::new(1.0, 2.0), &Vector2::new(3.0, -1.0), 10.0);
    assert_eq!(v, Vector2::new(4.0, 1.0));
    // zero P part: the feed-forward scaled to the limit
    let v = constrain_xy(&Vector2::zeros(), &Vector2::new(0.0, -20.0), 10.0);
    assert_relative_eq!(v, Vector2::new(0.0, -10.0), epsilon = 1e-12);
    // zero limit, zero vectors: zero, not NaN
    assert_eq!(
        constrain_xy(&Vector2::zeros(), &Vector2::new(1.0, 0.0), 0.0),
        Vector2::new(0.0, 0.0)
    );

    // AND in the controller, vertical limits 3 m/s up, 1.5 m/s down (NED)
    let mut c = controller();
    let out = c.step(
        &at_rest(hover_point()),
        &PositionSetpoint::hold(Vector3::new(0.0, 0.0, -50.0), 0.0),
    );
    assert_eq!(out.velocity_sp.z, -3.0);
    let out = c.step(
        &at_rest(hover_point()),
        &PositionSetpoint::hold(Vector3::new(0.0, 0.0, 50.0), 0.0),
    );
    assert_eq!(out.velocity_sp.z, 1.5);
}

// ---------------------------------------------------------------------------------------------
// Thrust limits
// ---------------------------------------------------------------------------------------------

#[test]
fn tilt_limit_clamps_a_large_horizontal_demand_to_tilt_max_exactly() {
    // GIVEN 100 m north-east: v_sp at 12 m/s, a = 21.6 m/s^2, atan(21.6 / 9.81) = 65.6 deg
    let mut c = controller();
    let sp = PositionSetpoint::hold(Vector3::new(100.0, 100.0, -1.5), 0.0);
    let out = c.step(&at_rest(hover_point()), &sp);
    assert_relative_eq!(out.velocity_sp.xy().norm(), 12.0, epsilon = 1e-12);
    assert_relative_eq!(out.acceleration_sp.xy().norm(), 21.6, epsilon = 1e-12);
    // THEN the thrust is tilted exactly 45 deg (MPC_TILTMAX_AIR), towards north-east
    assert_relative_eq!(tilt(&out.thrust_ned), 45f64.to_radians(), epsilon = 1e-12);
    assert_relative_eq!(out.thrust_ned.x, out.thrust_ned.y, epsilon = 1e-12);
    // the vertical part still hovers: collective h / cos 45 deg
    assert_relative_eq!(out.thrust_ned.z, -0.5, epsilon = 1e-12);
    assert_relative_eq!(out.collective_thrust, 0.5 * 2f64.sqrt(), epsilon = 1e-12);
    // q_d tilted by 45 deg too
    assert_relative_eq!(
        body_z_in_ned(&out.q_d).z,
        45f64.to_radians().cos(),
        epsilon = 1e-12
    );

    // limit_tilt itself: inside the limit untouched, beyond it rotated in the same plane
    let z = Vector3::z();
    let inside = unit3(0.1, -0.2, 1.0);
    assert_eq!(limit_tilt(&inside, &z, 0.5), inside);
    let beyond = unit3(3.0, -4.0, 1.0);
    let limited = limit_tilt(&beyond, &z, 0.5);
    assert_relative_eq!(limited.norm(), 1.0, epsilon = 1e-15);
    assert_relative_eq!(limited.z, 0.5f64.cos(), epsilon = 1e-15);
    assert_relative_eq!(limited.y / limited.x, -4.0 / 3.0, epsilon = 1e-12);
}

#[test]
fn vertical_priority_when_thrust_max_is_hit() {
    // GIVEN a climb demand (v_sp,z = -3 m/s, a_z = -12 m/s^2) and 5 m north (a_x = 8.55)
    let mut c = controller();
    let sp = PositionSetpoint::hold(Vector3::new(5.0, 0.0, -101.5), 0.0);
    let out = c.step(&at_rest(hover_point()), &sp);
    assert_relative_eq!(
        out.acceleration_sp,
        Vector3::new(8.55, 0.0, -12.0),
        epsilon = 1e-12
    );
    // Unlimited: c = -12 * 0.5 / 9.81 - 0.5 = -1.1116 -> thrust (0.9689, 0, -1.1116), |.| > 1.
    // THEN the vertical part takes sqrt(1 - 0.3^2) = 0.95394, leaving exactly the 0.3 margin
    // (MPC_THR_XY_MARG) to the horizontal; |thrust| = MPC_THR_MAX = 1
    assert_relative_eq!(out.thrust_ned.z, -(1.0f64 - 0.09).sqrt(), epsilon = 1e-12);
    assert_relative_eq!(out.thrust_ned.x, 0.3, epsilon = 1e-12);
    assert_eq!(out.thrust_ned.y, 0.0);
    assert_relative_eq!(out.collective_thrust, 1.0, epsilon = 1e-12);

    // AND with a small horizontal part (below the margin) the horizontal is kept whole
    let mut c = controller();
    let sp = PositionSetpoint::hold(Vector3::new(1.0, 0.0, -101.5), 0.0);
    let out = c.step(&at_rest(hover_point()), &sp);
    let tx = 1.71 * (12.0 * 0.5 / G + 0.5) / G;
    assert_relative_eq!(out.thrust_ned.x, tx, epsilon = 1e-12);
    assert_relative_eq!(out.thrust_ned.z, -(1.0 - tx * tx).sqrt(), epsilon = 1e-12);
}

#[test]
fn thrust_min_is_kept_when_descending_hard() {
    // GIVEN a strong downward acceleration feed-forward: c = 20 * 0.5 / 9.81 - 0.5 > 0
    let mut c = controller();
    let mut sp = PositionSetpoint::hold(hover_point(), 0.0);
    sp.acceleration_ff_ned.z = 20.0;
    let out = c.step(&at_rest(hover_point()), &sp);
    // THEN the collective is MPC_THR_MIN, still pointing up
    assert_relative_eq!(
        out.thrust_ned,
        Vector3::new(0.0, 0.0, -0.12),
        epsilon = 1e-15
    );
}

// ---------------------------------------------------------------------------------------------
// Anti-windup
// ---------------------------------------------------------------------------------------------

#[test]
fn vertical_integrator_stops_only_when_integrating_into_saturation() {
    let z_integral = |pos_z: f64, acc_ff_z: f64| {
        let mut c = controller();
        let mut sp = PositionSetpoint::hold(Vector3::new(0.0, 0.0, pos_z), 0.0);
        sp.acceleration_ff_ned.z = acc_ff_z;
        c.step(&at_rest(hover_point()), &sp).integral.z
    };
    // At thrust max (ff -20 m/s^2 up): asking for more up freezes it...
    assert_eq!(z_integral(-2.0, -20.0), 0.0);
    // ...asking for less (0.5 m below the vehicle: v_sp = 0.5 m/s down) integrates,
    // i = 0.5 * 2.0 (MPC_Z_VEL_I_ACC) * 0.01
    assert_relative_eq!(z_integral(-1.0, -20.0), 0.01, epsilon = 1e-15);
    // At thrust min (ff +20 m/s^2 down): asking for less thrust freezes it...
    assert_eq!(z_integral(-1.0, 20.0), 0.0);
    // ...asking for more integrates
    assert_relative_eq!(z_integral(-2.0, 20.0), -0.01, epsilon = 1e-15);
    // Unsaturated: plain integration both ways
    assert_relative_eq!(z_integral(-1.6, 0.0), -0.1 * 2.0 * DT, epsilon = 1e-15);
    assert_relative_eq!(z_integral(-1.4, 0.0), 0.1 * 2.0 * DT, epsilon = 1e-15);
}

#[test]
fn horizontal_tracking_anti_windup_runs_only_while_saturated() {
    // GIVEN the tilt-limited demand (a_x = 21.6, produced 0.5 * 9.81 / 0.5 = 9.81 m/s^2)
    let mut c = controller();
    let out = c.step(
        &at_rest(hover_point()),
        &PositionSetpoint::hold(Vector3::new(100.0, 0.0, -1.5), 0.0),
    );
    // THEN the integrated error is 12 - 2 / 1.8 * (21.6 - 9.81) = -1.1: it unwinds although
    // the velocity error is +12 m/s
    let e = 12.0 - 2.0 / 1.8 * (21.6 - 0.5 * G / 0.5);
    assert_relative_eq!(e, -1.1, epsilon = 1e-12);
    assert_relative_eq!(out.integral.x, e * 0.4 * DT, epsilon = 1e-15);
    assert!(out.integral.x < 0.0);

    // AND at vertical priority with a cut horizontal part (0.3 of 0.9689)
    let mut c = controller();
    let out = c.step(
        &at_rest(hover_point()),
        &PositionSetpoint::hold(Vector3::new(5.0, 0.0, -101.5), 0.0),
    );
    let e = 4.75 - 2.0 / 1.8 * (8.55 - 0.3 * G / 0.5);
    assert_relative_eq!(out.integral.x, e * 0.4 * DT, epsilon = 1e-12);
    assert_eq!(out.integral.z, 0.0); // and the vertical one frozen at thrust max

    // AND unsaturated (the small error of above): plain integration
    let mut c = controller();
    let out = c.step(
        &at_rest(hover_point()),
        &PositionSetpoint::hold(Vector3::new(1.0, 0.0, -1.5), 0.0),
    );
    assert_relative_eq!(out.integral.x, 0.95 * 0.4 * DT, epsilon = 1e-15);
}

#[test]
fn vertical_integrator_is_limited_to_g() {
    let mut c = controller();
    let mut state = c.state();
    for z in [50.0, -50.0] {
        state.integral = Vector3::new(0.0, 0.0, z);
        c.reset(state);
        let out = c.step(
            &at_rest(hover_point()),
            &PositionSetpoint::hold(Vector3::new(0.0, 0.0, -1.6), 0.0),
        );
        assert_eq!(out.integral.z, z.signum() * G);
    }
}

#[test]
fn new_hover_thrust_moves_the_integrator_to_keep_the_thrust() {
    // GIVEN a tick with a_z = 4 * -0.1 = -0.4 m/s^2 (0.1 m below the setpoint), then the
    // integrator zeroed for a clean check
    let mut c = controller();
    let sp = PositionSetpoint::hold(Vector3::new(0.0, 0.0, -1.6), 0.0);
    let before = c.step(&at_rest(hover_point()), &sp);
    let a = before.acceleration_sp.z;
    assert_relative_eq!(a, -0.4, epsilon = 1e-15);
    let mut state = c.state();
    state.integral.z = 0.0;
    c.reset(state);
    // WHEN the hover thrust changes 0.5 -> 0.4 (PX4 updateHoverThrust)
    let mut cfg = *c.config();
    cfg.hover_thrust = 0.4;
    c.set_config(cfg).unwrap();
    // THEN i_z = (a - g) 0.5 / 0.4 + g - a, and the next step gives the same thrust
    let expected = (a - G) * 0.5 / 0.4 + G - a;
    assert_relative_eq!(c.state().integral.z, expected, epsilon = 1e-15);
    let after = c.step(&at_rest(hover_point()), &sp);
    assert_relative_eq!(after.thrust_ned, before.thrust_ned, epsilon = 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Attitude from the thrust direction
// ---------------------------------------------------------------------------------------------

#[test]
fn body_z_to_attitude_level_yaw_90_points_the_nose_east() {
    let q = body_z_to_attitude(&Vector3::new(0.0, 0.0, 1.0), 90f64.to_radians());
    assert_relative_eq!(
        q * Vector3::x(),
        Vector3::new(0.0, 1.0, 0.0),
        epsilon = 1e-15
    );
    assert_relative_eq!(
        q * Vector3::y(),
        Vector3::new(-1.0, 0.0, 0.0),
        epsilon = 1e-15
    );
    assert_relative_eq!(q * Vector3::z(), Vector3::z(), epsilon = 1e-15);
    // PX4's representative: trace > 0, so w > 0
    assert!(q.w > 0.0);
}

#[test]
fn body_z_to_attitude_inverted_keeps_the_nose_on_the_heading() {
    // Thrust straight down in NED: body z up
    for yaw in [0.0, 90f64.to_radians(), -2.0] {
        let (q, collective) = thrust_to_attitude(&Vector3::new(0.0, 0.0, 0.7), yaw);
        assert_relative_eq!(collective, 0.7);
        assert_relative_eq!(q * Vector3::z(), -Vector3::z(), epsilon = 1e-15);
        let nose = Vector3::new(yaw.cos(), yaw.sin(), 0.0);
        assert_relative_eq!(q * Vector3::x(), nose, epsilon = 1e-15);
    }
    // yaw 0 inverted is a 180 deg roll: q = +-(0, 1, 0, 0)
    let (q, _) = thrust_to_attitude(&Vector3::new(0.0f64, 0.0, 1.0), 0.0);
    assert_relative_eq!(q.i.abs(), 1.0, epsilon = 1e-15);
}

#[test]
fn body_z_to_attitude_horizontal_thrust_points_body_x_down() {
    // Thrust towards north: body z points south, body x down; the yaw is not used
    for yaw in [0.0, 1.0, -2.5] {
        let (q, collective) = thrust_to_attitude(&Vector3::new(0.8, 0.0, 0.0), yaw);
        assert_relative_eq!(collective, 0.8);
        assert_relative_eq!(q * Vector3::z(), -Vector3::x(), epsilon = 1e-15);
        assert_relative_eq!(q * Vector3::x(), Vector3::z(), epsilon = 1e-15);
        assert_relative_eq!(q * Vector3::y(), Vector3::y(), epsilon = 1e-15);
        // that is pitch -90 deg
        assert!(angle(&q, &from_euler_zyx(0.0, -90f64.to_radians(), 0.0)) < 1e-12);
    }
}

#[test]
fn zero_or_bad_thrust_gives_level_with_the_yaw() {
    let (q, c) = thrust_to_attitude(&Vector3::zeros(), 0.4);
    assert_eq!(c, 0.0);
    assert!(angle(&q, &from_euler_zyx(0.0, 0.0, 0.4)) < 1e-12);
    let (q, c) = thrust_to_attitude(&Vector3::new(f64::NAN, 0.0, -1.0), f64::INFINITY);
    assert_eq!(c, 0.0);
    assert!(angle(&q, &UnitQuaternion::identity()) < 1e-12);
}

prop_compose! {
    fn thrust_vec()(x in -2.0..2.0f64, y in -2.0..2.0f64, z in -2.0..2.0f64)
        -> Vector3<f64> { Vector3::new(x, y, z) }
}

proptest! {
    #[test]
    fn q_d_body_z_is_against_the_thrust(t in thrust_vec(), yaw in -7.0..7.0f64) {
        prop_assume!(t.norm() > 1e-3);
        let (q, collective) = thrust_to_attitude(&t, yaw);
        prop_assert!((collective - t.norm()).abs() < 1e-12);
        prop_assert!((body_z_in_ned(&q) + t / t.norm()).norm() < 1e-9);
        // the heading: body x in the vertical plane of the yaw (when not horizontal)
        if t.z.abs() / t.norm() > 1e-3 {
            let x = q * Vector3::x();
            let side = Vector3::new(-yaw.sin(), yaw.cos(), 0.0);
            prop_assert!(x.dot(&side).abs() < 1e-9);
            prop_assert!(x.dot(&Vector3::new(yaw.cos(), yaw.sin(), 0.0)) > 0.0);
        }
    }

    #[test]
    fn controller_q_d_matches_its_thrust_and_never_nan(
        p in thrust_vec(), v in thrust_vec(), a in thrust_vec(), yaw in -4.0..4.0f64,
        err in thrust_vec(),
    ) {
        let mut c = controller();
        let meas = PositionMeasurement { position_ned: p, velocity_ned: v, acceleration_ned: a };
        let sp = PositionSetpoint::hold(p + err * 10.0, yaw);
        for _ in 0..3 {
            let out = c.step(&meas, &sp);
            prop_assert!(out.thrust_ned.iter().all(|x| x.is_finite()));
            prop_assert!(out.collective_thrust <= 1.0 + 1e-12);
            prop_assert!(out.collective_thrust >= 0.12 * 0.7);
            prop_assert!(tilt(&out.thrust_ned) <= 45f64.to_radians() + 1e-12);
            let dir = out.thrust_ned / out.collective_thrust;
            prop_assert!((body_z_in_ned(&out.q_d) + dir).norm() < 1e-9);
        }
    }
}

#[test]
fn q_d_stays_in_the_hemisphere_of_the_last_output() {
    // A yaw setpoint sweep through +-180 deg: PX4's representative flips sign on the way,
    // the controller's output does not.
    let mut c = controller();
    let mut last: Option<(UnitQuaternion<f64>, UnitQuaternion<f64>)> = None;
    let mut px4_flips = 0;
    for k in 0..=720 {
        let yaw = (k as f64).to_radians();
        let out = c.step(
            &at_rest(hover_point()),
            &PositionSetpoint::hold(hover_point(), yaw),
        );
        let (px4, _) = thrust_to_attitude(&out.thrust_ned, yaw);
        assert!(angle(&out.q_d, &from_euler_zyx(0.0, 0.0, yaw)) < 1e-9);
        if let Some((prev, prev_px4)) = last {
            assert!(out.q_d.quaternion().dot(prev.quaternion()) > 0.99);
            if px4.quaternion().dot(prev_px4.quaternion()) < 0.0 {
                px4_flips += 1;
            }
        }
        last = Some((out.q_d, px4));
    }
    assert!(
        px4_flips >= 1,
        "PX4's representative should flip on the sweep"
    );
}

// ---------------------------------------------------------------------------------------------
// Bad input and configs
// ---------------------------------------------------------------------------------------------

#[test]
fn nan_inputs_never_give_nan() {
    let mut c = controller();
    let sp = PositionSetpoint::hold(Vector3::new(1.0, -1.0, -2.0), 0.5);
    let good = c.step(&at_rest(hover_point()), &sp);
    let nan = f64::NAN;

    // measured position, velocity, acceleration, setpoint position: hold, flagged
    let cases = [
        (
            PositionMeasurement::new(Vector3::new(nan, 0.0, 0.0), Vector3::zeros()),
            sp,
        ),
        (
            PositionMeasurement::new(hover_point(), Vector3::new(0.0, f64::INFINITY, 0.0)),
            sp,
        ),
        (
            PositionMeasurement {
                acceleration_ned: Vector3::new(0.0, 0.0, nan),
                ..at_rest(hover_point())
            },
            sp,
        ),
        (
            at_rest(hover_point()),
            PositionSetpoint::hold(Vector3::new(nan, 0.0, 0.0), 0.5),
        ),
    ];
    for (i, (meas, sp)) in cases.iter().enumerate() {
        let before = c.state();
        let out = c.step(meas, sp);
        assert!(out.fault.held, "case {i}");
        assert_eq!(out.thrust_ned, good.thrust_ned, "case {i}");
        assert_eq!(out.q_d, good.q_d, "case {i}");
        assert_eq!(c.state(), before, "case {i}: integrator frozen");
    }
    let flags = |k: usize| {
        let mut c = controller();
        c.step(&cases[k].0, &cases[k].1).fault
    };
    assert!(flags(0).attitude && !flags(0).rates && !flags(0).setpoint);
    assert!(flags(1).rates && !flags(1).attitude);
    assert!(flags(2).rates);
    assert!(flags(3).setpoint && !flags(3).attitude && !flags(3).rates);

    // NaN feed-forwards are ignored, a NaN yaw keeps the last valid one; not held
    let mut bad = sp;
    bad.velocity_ff_ned.x = nan;
    bad.acceleration_ff_ned.z = nan;
    bad.yaw = nan;
    let mut c2 = controller();
    c2.step(&at_rest(hover_point()), &sp);
    let out = c2.step(&at_rest(hover_point()), &bad);
    assert!(out.fault.setpoint && !out.fault.held);
    assert_eq!(out.yaw_sp, 0.5);
    let mut c3 = controller();
    c3.step(&at_rest(hover_point()), &sp);
    let reference = c3.step(&at_rest(hover_point()), &sp);
    assert_eq!(out.thrust_ned, reference.thrust_ned);

    // overflowing arithmetic: held, never NaN
    let huge = PositionSetpoint::hold(Vector3::new(1e308, -1e308, 1e308), 0.0);
    let mut c4 = controller();
    let out = c4.step(&at_rest(hover_point()), &huge);
    assert!(out.thrust_ned.iter().all(|x| x.is_finite()));
    assert!(out.q_d.coords.iter().all(|x| x.is_finite()));
    // before any valid tick the held output is hover, level
    let mut c5 = controller();
    let out = c5.step(&cases[0].0, &cases[0].1);
    assert_eq!(out.thrust_ned, Vector3::new(0.0, 0.0, -0.5));
    assert_eq!(out.q_d, UnitQuaternion::identity());
}

#[test]
fn f32_hover_and_step() {
    let mut c = PositionController::<f32>::new(
        PositionConfig::antx(),
        SamplePeriod::from_hz(100.0).unwrap(),
    )
    .unwrap();
    let p = Vector3::new(0.0f32, 0.0, -1.5);
    let out = c.step(
        &PositionMeasurement::new(p, Vector3::zeros()),
        &PositionSetpoint::hold(p, 0.0),
    );
    // ANT-X hover: 0.24 * 9.81 / (4 * 1.47)
    assert!((out.collective_thrust - 0.400_408_2).abs() < 1e-6);
    let out = c.step(
        &PositionMeasurement::new(p, Vector3::zeros()),
        &PositionSetpoint::hold(p + Vector3::new(0.0, 1.0, 0.0), 0.0),
    );
    assert!(out.thrust_ned.y > 0.0 && !out.fault.any());
}

#[test]
fn config_errors_name_the_field() {
    let period = SamplePeriod::new(DT).unwrap();
    let err = |f: &dyn Fn(&mut PositionConfig<f64>)| {
        let mut cfg = PositionConfig::px4_default();
        f(&mut cfg);
        PositionController::new(cfg, period).unwrap_err()
    };
    let e = err(&|c| c.tilt_max = 1.6);
    assert_eq!(e.field, "position.tilt_max");
    assert!(matches!(e.problem, ConfigProblem::OutOfRange { .. }));
    let e = err(&|c| c.gain_vel_p.x = 0.0);
    assert_eq!((e.field, e.axis), ("position.gain_vel_p", Some(0)));
    assert_eq!(e.problem, ConfigProblem::NotPositive);
    let e = err(&|c| c.gain_pos_p.z = f64::NAN);
    assert_eq!((e.field, e.axis), ("position.gain_pos_p", Some(2)));
    assert_eq!(e.problem, ConfigProblem::NotFinite);
    let e = err(&|c| c.gain_vel_i.y = -1.0);
    assert_eq!((e.field, e.axis), ("position.gain_vel_i", Some(1)));
    assert_eq!(err(&|c| c.gain_vel_d.x = -0.1).field, "position.gain_vel_d");
    assert_eq!(err(&|c| c.vel_max_xy = -1.0).field, "position.vel_max_xy");
    assert_eq!(
        err(&|c| c.vel_max_up = f64::INFINITY).field,
        "position.vel_max_up"
    );
    assert_eq!(
        err(&|c| c.vel_max_down = -0.5).field,
        "position.vel_max_down"
    );
    assert_eq!(
        err(&|c| c.hover_thrust = 0.0).field,
        "position.hover_thrust"
    );
    assert_eq!(
        err(&|c| c.hover_thrust = 1.2).field,
        "position.hover_thrust"
    );
    assert_eq!(err(&|c| c.thrust_min = -0.1).field, "position.thrust_min");
    assert_eq!(err(&|c| c.thrust_max = 0.1).field, "position.thrust_max");
    assert_eq!(err(&|c| c.thrust_max = 1.1).field, "position.thrust_max");
    assert_eq!(
        err(&|c| c.thrust_xy_margin = 0.9 + c.thrust_max).field,
        "position.thrust_xy_margin"
    );
    assert_eq!(
        format!("{}", err(&|c| c.tilt_max = -0.1)).split(':').next(),
        Some("position.tilt_max")
    );

    // set_config rejects and keeps the old config
    let mut c = controller();
    let mut bad = PositionConfig::px4_default();
    bad.thrust_min = 2.0;
    assert_eq!(c.set_config(bad).unwrap_err().field, "position.thrust_min");
    assert_eq!(*c.config(), PositionConfig::px4_default());

    // state round trip
    let s = PositionState::hover(0.5);
    c.reset(s);
    assert_eq!(c.state(), s);
}
