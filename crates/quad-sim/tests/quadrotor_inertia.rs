//! The ANT-X quadrotor preset against the lab's identified axis model: the inertia recomputed
//! from the mass breakdown of `QuadrotorParams::antx` (its docs), the authority it gives, the
//! rate damping, and the thesis' circle (starting on the circle, or from the centre).

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use quad_sim::hybrid_core::nalgebra::{UnitQuaternion, Vector3};
use quad_sim::model::quadrotor::{
    ANTX_QUADROTOR_INERTIA_DIAG, Quadrotor, QuadrotorParams, QuadrotorState,
};
use quad_sim::setpoint::trajectory::{CircleEntry, Trajectory};
use std::f64::consts::{SQRT_2, TAU};

/// Identified roll/pitch authority: rad/s^2 per unit normalized moment.
const B_IDENTIFIED: f64 = 450.71;
/// Our yaw assumption, rad/s^2 per unit normalized yaw moment.
const B_YAW_ASSUMED: f64 = 163.9;

/// Inertia `(J_xx, J_yy, J_zz)` [kg m^2] and mass [kg] of the breakdown, recomputed here from
/// the shapes (not from the preset).
fn breakdown() -> ([f64; 3], f64) {
    let b = 0.08; // arm, centre to rotor [m]
    let mut j = [0.0; 3];
    let mut mass = 0.0;
    let mut add = |m: f64, jj: [f64; 3]| {
        mass += m;
        for i in 0..3 {
            j[i] += jj[i];
        }
    };
    // 4 motors with propellers, 24 g each, points on the diagonals at x = y = b / sqrt2
    let r = b / SQRT_2;
    add(
        4.0 * 0.024,
        [
            4.0 * 0.024 * r * r,
            4.0 * 0.024 * r * r,
            4.0 * 0.024 * b * b,
        ],
    );
    // box of mass m and sides (a along x, w along y, h along z)
    let boxed = |m: f64, a: f64, w: f64, h: f64| {
        [
            m * (w * w + h * h) / 12.0,
            m * (a * a + h * h) / 12.0,
            m * (a * a + w * w) / 12.0,
        ]
    };
    // battery (Table 4.1: 70 g), 64 x 31 x 21 mm, long side forward
    add(0.070, boxed(0.070, 0.064, 0.031, 0.021));
    // central stack, 58 g, 70 x 70 x 20 mm
    add(0.058, boxed(0.058, 0.070, 0.070, 0.020));
    // 4 arms of 4 g, rods from the centre to a motor on the diagonals
    let rod_z = 4.0 * 0.004 * b * b / 3.0;
    add(4.0 * 0.004, [rod_z / 2.0, rod_z / 2.0, rod_z]);
    (j, mass)
}

#[test]
fn the_preset_inertia_is_the_mass_breakdown() {
    let (j, mass) = breakdown();
    let p = QuadrotorParams::antx();
    assert!((mass - p.mass).abs() < 1e-12, "parts add up to {mass} kg");
    let diag = p.inertia.matrix().diagonal();
    for i in 0..3 {
        // the preset states the breakdown to 3 significant digits
        assert!(
            (diag[i] - j[i]).abs() < 0.002 * j[i],
            "axis {i}: preset {} vs breakdown {}",
            diag[i],
            j[i]
        );
        assert_eq!(diag[i], ANTX_QUADROTOR_INERTIA_DIAG[i]);
    }
    // the off-diagonal terms are zero (every part symmetric about the body axes)
    let m = p.inertia.matrix();
    assert_eq!(m[(0, 1)] + m[(0, 2)] + m[(1, 2)], 0.0);
}

#[test]
fn the_inertia_gives_the_identified_authority() {
    let p = QuadrotorParams::antx();
    let quad = Quadrotor::new(p).unwrap();
    let tau_max = quad.mixer().torque_max();
    // the mixer's unit moment: sqrt2 b T_max on roll/pitch, 2 k T_max on yaw
    assert!((tau_max[0] - SQRT_2 * 0.08 * 1.47).abs() < 1e-12);
    assert!((tau_max[0] - 0.166).abs() < 0.001);
    assert!((tau_max[2] - 0.047).abs() < 0.001);
    let j = p.inertia.matrix().diagonal();
    // roll and pitch within 3.5 % of the identified B = 450.71 rad/s^2 (roll 464.6, +3.1 %;
    // pitch 442.0, -1.9 %)
    for i in 0..2 {
        let b = tau_max[i] / j[i];
        assert!(
            (b / B_IDENTIFIED - 1.0).abs() < 0.035,
            "axis {i}: {b} rad/s^2 per unit moment"
        );
    }
    // yaw: a flat quad X has J_zz near J_xx + J_yy (perpendicular axes), not (3.7)'s
    // J_zz < J_xx; its unit yaw moment gives about 65 rad/s^2, well under the assumed
    // B_z = 163.9 (which scales (3.7)'s ratio)
    assert!((j[2] / (j[0] + j[1]) - 1.0).abs() < 0.05);
    let b_z = tau_max[2] / j[2];
    assert!(b_z > 60.0 && b_z < 70.0, "yaw {b_z} rad/s^2");
    assert!(b_z < 0.5 * B_YAW_ASSUMED);
}

/// Hovering rotors (no net moment), body rate `omega0`, integrated for `t` s at 1 kHz.
fn spin_down(params: QuadrotorParams, omega0: Vector3<f64>, t: f64) -> Vector3<f64> {
    let quad = Quadrotor::new(params).unwrap();
    let hover = params.hover_thrust() * params.mixer.thrust_max_n;
    let mut x = QuadrotorState {
        position: Vector3::zeros(),
        velocity: Vector3::zeros(),
        q: UnitQuaternion::identity(),
        omega: omega0,
        rotor_speed: [params.rotor_speed_for(hover); 4],
    };
    for _ in 0..(t * 1000.0).round() as usize {
        x = quad.step(&x, &[hover; 4], 1e-3);
    }
    x.omega
}

#[test]
fn rate_damping_is_the_identified_pole() {
    // about one principal axis at a time the gyroscopic term vanishes: omega = e^(-d t)
    let p = QuadrotorParams::antx();
    for axis in 0..3 {
        let mut w0 = Vector3::zeros();
        w0[axis] = 1.0;
        let w = spin_down(p, w0, 0.5);
        let expected = (-p.angular_damping[axis] * 0.5).exp();
        assert!(
            (w[axis] - expected).abs() < 1e-6,
            "axis {axis}: {} vs {expected}",
            w[axis]
        );
        assert!((expected - (-2.6478_f64 * 0.5).exp()).abs() < 1e-12);
    }
    // without it the spin is kept
    let undamped = QuadrotorParams {
        angular_damping: Vector3::zeros(),
        ..p
    };
    let w = spin_down(undamped, Vector3::new(1.0, 0.0, 0.0), 0.5);
    assert!((w[0] - 1.0).abs() < 1e-9);
}

fn circle(entry: CircleEntry) -> Trajectory {
    Trajectory::Circle {
        centre: Vector3::new(0.0, 0.0, -1.5),
        radius: 1.0,
        rate: 1.0,
        turns: 1.5,
        hold: 1.0,
        entry,
        yaw: 0.0,
        feed_forward: true,
    }
}

#[test]
fn the_circle_starts_on_the_circle_turns_and_goes_to_the_centre() {
    let c = circle(CircleEntry::default());
    let at = |t: f64| c.sample(t).position;
    let near = |a: Vector3<f64>, b: [f64; 3]| (a - Vector3::from(b)).norm() < 1e-9;
    // thesis 4.2: the start (and the vehicle's initial position) is (1, 0, -1.5) m
    assert!(near(c.start().position, [1.0, 0.0, -1.5]));
    assert!(near(at(0.99), [1.0, 0.0, -1.5]));
    // on the circle: a quarter turn after the hover, (0, 1); N = R cos(w t'), E = R sin(w t')
    assert!(near(at(1.0 + TAU / 4.0), [0.0, 1.0, -1.5]));
    // 1.5 turns end at (-1, 0), then straight to the centre at R w = 1 m/s, in 1 s
    let end = 1.0 + 1.5 * TAU;
    assert!((at(end - 1e-9) - Vector3::new(-1.0, 0.0, -1.5)).norm() < 1e-6);
    assert!(near(at(end + 0.5), [-0.5, 0.0, -1.5]));
    assert!(near(at(end + 1.0), [0.0, 0.0, -1.5]));
    assert!(near(at(end + 30.0), [0.0, 0.0, -1.5]));
    // the feed-forward on the circle is the circle's velocity: R w tangential
    let v = c.sample(1.0 + TAU / 4.0).velocity;
    assert!((v - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-9);
}

#[test]
fn from_centre_hovers_at_the_centre_and_flies_out_first() {
    let on = circle(CircleEntry::OnCircle);
    let out = circle(CircleEntry::FromCentre);
    assert!((out.start().position - Vector3::new(0.0, 0.0, -1.5)).norm() < 1e-12);
    // half-way out at R w: (0.5, 0, -1.5) half a second after the hover
    assert!((out.sample(1.5).position - Vector3::new(0.5, 0.0, -1.5)).norm() < 1e-12);
    // then the same circle, one leg (1 / w = 1 s) later
    for t in [1.0, 2.0, 5.0, 9.0, 11.0, 40.0] {
        let d = (out.sample(t + 1.0).position - on.sample(t).position).norm();
        assert!(d < 1e-9, "t = {t}: {d} m apart");
    }
}
