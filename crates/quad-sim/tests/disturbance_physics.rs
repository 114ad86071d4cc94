//! The disturbances against physics worked by hand (issue 17, "physics checks"): steady wind
//! gives the drag force expected at hover, and the tilt that holds position against it; a
//! motor at efficiency k gives exactly k of its thrust; a torque step gives the analytic rate
//! ramp (rigid body) and first-order response (identified ANT-X model); a mismatched inertia
//! scales the response as the linear model says; the sensor faults act as specified. The
//! Dryden spectrum is `dryden_spectrum.rs`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use quad_sim::hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use quad_sim::hybrid_core::position::GRAVITY;
use quad_sim::model::disturbance::{DisturbanceRun, Disturbances};
use quad_sim::model::plant::{Exogenous, IdentifiedAxes, Inertia};
use quad_sim::model::quadrotor::{Quadrotor, QuadrotorParams, QuadrotorState};
use quad_sim::{Command, Plant, PlantState, Scenario};

fn quad(rotor_drag: f64, body_drag: f64, linear: [f64; 3]) -> Quadrotor {
    let mut p = QuadrotorParams::antx();
    p.rotor_drag = rotor_drag;
    p.body_drag = body_drag;
    p.linear_drag = Vector3::from(linear);
    Quadrotor::new(p).unwrap()
}

/// Hovering level at rest: every rotor at the speed whose thrust is `m g / 4`.
fn hover(q: &Quadrotor) -> (QuadrotorState, [f64; 4]) {
    let t = q.params.mass * GRAVITY / 4.0;
    let w = q.params.rotor_speed_for(t);
    (
        QuadrotorState {
            position: Vector3::new(0.0, 0.0, -1.5),
            velocity: Vector3::zeros(),
            q: UnitQuaternion::identity(),
            omega: Vector3::zeros(),
            rotor_speed: [w; 4],
        },
        [t; 4],
    )
}

#[test]
fn steady_wind_at_hover_gives_the_analytic_drag_force() {
    let (c_r, c_b, d) = (0.08, 0.006, [0.01, 0.02, 0.03]);
    let q = quad(c_r, c_b, d);
    let (x, thrust) = hover(&q);
    let wind = Vector3::new(3.0, -1.0, 0.5);
    let exo = Exogenous {
        wind_ned: wind,
        ..Exogenous::default()
    };
    // level, at rest: the air moves at -wind relative to the body, so the drag pushes along
    // the wind: D w + c_r (w_x, w_y, 0) + c_b |w| w
    let expected = Vector3::new(d[0] * wind.x, d[1] * wind.y, d[2] * wind.z)
        + Vector3::new(wind.x, wind.y, 0.0) * c_r
        + wind * (c_b * wind.norm());
    let drag = q.drag(&x.q, &(x.velocity - wind));
    assert!((drag - expected).norm() < 1e-15, "{drag} vs {expected}");
    // through the plant: hover thrust cancels gravity, the velocity change is F / m dt
    let dt = 1e-5;
    let next = q.step_with(&x, &thrust, dt, &exo);
    let accel = next.velocity / dt;
    let rel = (accel - expected / q.params.mass).norm() / (expected.norm() / q.params.mass);
    assert!(
        rel < 1e-4,
        "acceleration {accel}, expected {}",
        expected / q.params.mass
    );
}

#[test]
fn a_hovering_quadrotor_in_steady_wind_tilts_by_atan_of_drag_over_weight() {
    // closed loop: PX4's position loop holds the point, the vehicle leans into the wind
    let text = r#"
        name = "steady_wind"
        duration_s = 20.0
        [plant]
        kind = "quadrotor"
        rotor_drag_kg_s = 0.08
        body_drag_kg_m = 0.006
        [trajectory]
        kind = "hold"
        position_ned_m = [0, 0, -1.5]
        [disturbances.wind]
        mean_ned_m_s = [3, 0, 0]
        [[controllers]]
        kind = "baseline"
    "#;
    let s = Scenario::from_toml(text).unwrap();
    let run = quad_sim::sim::engine::run(&s, 0).unwrap();
    let q = run.record.q.last().unwrap();
    let q = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    let (_, pitch, _) = q.euler_angles();
    let v = 3.0_f64;
    let m_g = 0.24 * GRAVITY;
    // at rest in the wind, pitched by theta: the rotor plane sees the wind's component
    // along it, v cos(theta), and its drag c_r v cos(theta) acts along the tilted body x
    // axis (cos, 0, -sin) in NED; the body drag c_b v^2 acts along the wind. Balance
    // horizontally T sin = c_r v cos^2 + c_b v^2 and vertically T cos + c_r v cos sin = m g:
    // tan(theta) = (c_r v cos^2 + c_b v^2) / (m g - c_r v cos sin), solved by fixed point
    let mut theta = 0.0_f64;
    for _ in 0..100 {
        let (s, c) = theta.sin_cos();
        theta = ((0.08 * v * c * c + 0.006 * v * v) / (m_g - 0.08 * v * c * s)).atan();
    }
    let pos = run.record.position.last().unwrap();
    println!(
        "pitch {:.4} deg, expected {:.4} deg; position {pos:?}",
        pitch.to_degrees(),
        theta.to_degrees()
    );
    // nose up (positive pitch) tilts the thrust south, against the drag pushing north
    assert!(
        (pitch - theta).abs() < 0.002 * theta,
        "pitch {pitch} vs {theta}"
    );
    assert!(pos[0].abs() < 0.05, "held within 5 cm: {pos:?}");
}

#[test]
fn a_motor_at_efficiency_k_gives_exactly_k_of_its_thrust() {
    let q = quad(0.0, 0.0, [0.0; 3]);
    let (x, thrust) = hover(&q);
    let dt = 1e-6;
    for k in [1.0, 0.7, 0.25, 0.0] {
        let exo = Exogenous {
            motor_efficiency: [1.0, 1.0, k, 1.0],
            ..Exogenous::default()
        };
        let next = q.step_with(&x, &thrust, dt, &exo);
        // vertical: g - (3 + k) T / m, T = m g / 4: so a_z = g (1 - (3 + k) / 4)
        let a_z = next.velocity.z / dt;
        let expected = GRAVITY * (1.0 - (3.0 + k) / 4.0);
        assert!(
            (a_z - expected).abs() < 1e-6,
            "k = {k}: a_z {a_z} vs {expected}"
        );
        // the moments are the mixer's wrench of the thrusts with motor 3 at k T
        let t = thrust[0];
        let (_, m) = q.mixer().wrench(&[t, t, k * t, t]);
        let expected_w = q.params.inertia.inverse() * m;
        let w_dot = next.omega / dt;
        assert!(
            // the rate damping -d omega acts within the step: 1e-5 of it
            (w_dot - expected_w).norm() < 1e-5 * expected_w.norm().max(1.0),
            "k = {k}: {w_dot} vs {expected_w}"
        );
    }
}

#[test]
fn a_torque_step_on_the_rigid_body_gives_the_analytic_rate_ramp() {
    let j = Matrix3::from_diagonal(&Vector3::new(4.35, 4.33, 3.664));
    let plant = Plant::RigidBody {
        inertia: Inertia::new(j).unwrap(),
    };
    let tau = Vector3::new(0.0, 0.5, 0.0);
    let exo = Exogenous {
        torque_body: tau,
        ..Exogenous::default()
    };
    let mut x = PlantState::new(UnitQuaternion::identity(), Vector3::zeros());
    let dt = 0.001;
    for _ in 0..2000 {
        x = plant.step_with(&x, &Command::Torque(Vector3::zeros()), dt, &exo);
    }
    // about a principal axis: omega = tau / J t, angle = tau / (2 J) t^2
    let t = 2.0;
    let w = tau.y / 4.33 * t;
    assert!((x.omega.y - w).abs() < 1e-12, "{} vs {w}", x.omega.y);
    assert!(x.omega.x.abs() < 1e-15 && x.omega.z.abs() < 1e-15);
    let angle = 2.0 * x.q.j.atan2(x.q.w);
    let expected = tau.y / (2.0 * 4.33) * t * t;
    assert!((angle - expected).abs() < 1e-9, "{angle} vs {expected}");
}

#[test]
fn a_torque_on_the_identified_model_acts_through_tau_max_over_b() {
    let axes = IdentifiedAxes::antx();
    let plant = Plant::AntxIdentified(axes);
    let tau = Vector3::new(0.01, 0.0, 0.0);
    let exo = Exogenous {
        torque_body: tau,
        ..Exogenous::default()
    };
    let mut x = PlantState::new(UnitQuaternion::identity(), Vector3::zeros());
    let dt = 0.001;
    for _ in 0..500 {
        x = plant.step_with(&x, &Command::Moments(Vector3::zeros()), dt, &exo);
    }
    // omega_dot = -d omega + tau / J, J = 0.166 / 450.71: omega = tau / (J d) (1 - e^-dt)
    let j = 0.166 / 450.71;
    let d = 2.6478;
    let expected = tau.x / (j * d) * (1.0 - (-d * 0.5_f64).exp());
    assert!(
        (x.omega.x - expected).abs() < 1e-9 * expected,
        "{} vs {expected}",
        x.omega.x
    );
}

#[test]
fn an_inertia_mismatch_scales_the_open_loop_response_by_its_inverse() {
    // identified model, a unit roll moment: omega = B / (s d) (1 - e^-d t) for inertia
    // scale s, so the mismatched response is the nominal one over s at every time
    let nominal = Plant::antx();
    let s = 2.5;
    let mismatch = quad_sim::model::disturbance::Mismatch {
        inertia: Vector3::new(s, 1.0, 1.0),
        ..Default::default()
    };
    let actual = nominal.with_mismatch(&mismatch);
    let u = Command::Moments(Vector3::new(0.2, 0.0, 0.0));
    let mut a = PlantState::new(UnitQuaternion::identity(), Vector3::zeros());
    let mut b = a;
    for k in 1..=1000 {
        a = nominal.step(&a, &u, 0.001);
        b = actual.step(&b, &u, 0.001);
        if k % 100 == 0 {
            let ratio = a.omega.x / b.omega.x;
            assert!(
                (ratio - s).abs() < 1e-9,
                "t = {} s: ratio {ratio}",
                k as f64 * 1e-3
            );
        }
    }
    let t = 1.0_f64;
    let expected = 0.2 * 450.71 / (s * 2.6478) * (1.0 - (-2.6478 * t).exp());
    assert!((b.omega.x - expected).abs() < 1e-8 * expected);
    // the quadrotor: J scaled on the simulated plant, the controllers' mixer unchanged
    let q = Plant::Quadrotor(Quadrotor::new(QuadrotorParams::antx()).unwrap());
    let Plant::Quadrotor(scaled) = q.with_mismatch(&mismatch) else {
        panic!("a quadrotor")
    };
    let j = scaled.params.inertia.matrix();
    assert!((j[(0, 0)] - s * 3.58e-4).abs() < 1e-15 && (j[(1, 1)] - 3.76e-4).abs() < 1e-15);
}

#[test]
fn a_closed_rate_loop_with_mismatched_inertia_matches_its_linear_model() {
    // the loop analysis linearizes the simulated (mismatched) plant: its prediction of a
    // small roll step agrees with the engine, and the crossover moves down as B / s does
    let text = |scale: f64| {
        format!(
            r#"
            name = "mismatch_step"
            duration_s = 3.0
            [plant]
            kind = "antx_attitude"
            [initial]
            attitude_euler_deg = [2, 0, 0]
            [reference]
            kind = "hold"
            attitude_euler_deg = [0, 0, 0]
            [disturbances.mismatch]
            inertia_scale = {scale}
            [[controllers]]
            kind = "baseline"
            "#
        )
    };
    let nominal = Scenario::from_toml(&text(1.0)).unwrap();
    let heavy = Scenario::from_toml(&text(3.0)).unwrap();
    let wc = |s: &Scenario| {
        quad_sim::experiment::loops::analyze(s, 0).unwrap().axes[0]
            .rate
            .as_ref()
            .unwrap()
            .margins
            .crossover_rad_s
            .unwrap()
    };
    let (w1, w3) = (wc(&nominal), wc(&heavy));
    println!("rate-loop crossover: nominal {w1:.2} rad/s, 3x inertia {w3:.2} rad/s");
    assert!(w3 < w1 / 1.5, "the crossover falls with the authority");
    let sim = quad_sim::sim::engine::run(&heavy, 0).unwrap();
    let lin = quad_sim::experiment::loops::step_response(
        &heavy,
        0,
        Vector3::new(2f64.to_radians(), 0.0, 0.0),
        heavy.timing.steps,
    )
    .unwrap();
    let worst = sim
        .record
        .q_e
        .iter()
        .zip(&lin.theta)
        .map(|(q, th)| (2.0 * q[1].atan2(q[0]) - th.x).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.02 * 2f64.to_radians(), "worst error {worst} rad");
}

#[test]
fn sensor_faults_hold_bias_and_rotate_the_samples_as_specified() {
    let text = r#"
        name = "sensor_faults"
        duration_s = 2.0
        [plant]
        kind = "antx_attitude"
        [initial]
        attitude_euler_deg = [0, 0, 30]
        [reference]
        kind = "hold"
        attitude_euler_deg = [0, 0, 0]
        [disturbances.sensor]
        gyro_bias_step_rad_s = [0.1, 0, 0]
        gyro_bias_step_s = 1.0
        [[disturbances.sensor.attitude_dropouts]]
        start_s = 0.5
        duration_s = 0.2
        [[controllers]]
        kind = "baseline"
    "#;
    let s = Scenario::from_toml(text).unwrap();
    let r = quad_sim::sim::engine::run(&s, 0).unwrap().record;
    let at = |t: f64| r.t.iter().position(|x| (*x - t).abs() < 1e-9).unwrap();
    // the dropout holds the sample of 0.496 s (the last attitude tick before 0.5 s)
    let held = r.q_meas[at(0.496)];
    for k in at(0.5)..at(0.7) {
        assert_eq!(r.q_meas[k], held, "t = {}", r.t[k]);
    }
    assert_ne!(r.q_meas[at(0.7)], held);
    // the gyro reads the truth plus the bias from 1 s on
    for k in [at(0.5), at(0.999)] {
        assert_eq!(r.omega_meas[k][0], r.omega[k][0]);
    }
    for k in [at(1.0), at(1.5)] {
        assert!((r.omega_meas[k][0] - r.omega[k][0] - 0.1).abs() < 1e-15);
    }
    // outliers: a share of the samples about the probability, each rotated by the size
    let mut run = DisturbanceRun::new(
        &Disturbances {
            sensor: quad_sim::model::disturbance::SensorFaults {
                outliers: Some(quad_sim::model::disturbance::Outliers {
                    probability: 0.1,
                    size: 30f64.to_radians(),
                }),
                ..Default::default()
            },
            ..Default::default()
        },
        0.001,
        3,
    );
    let q = UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3);
    let n = 20_000;
    let mut hits = 0;
    for _ in 0..n {
        let out = run.outlier(q);
        if out != q {
            hits += 1;
            assert!((out.angle_to(&q) - 30f64.to_radians()).abs() < 1e-9);
        }
    }
    let share = hits as f64 / n as f64;
    assert!((share - 0.1).abs() < 0.01, "outlier share {share}");
}

#[test]
fn an_added_actuator_delay_of_d_steps_delays_the_torque_response_by_d_steps() {
    // rigid body, an open-loop controller would be needed to isolate it: instead compare the
    // first motion of the plant after a step of the setpoint, with and without 5 ms of delay
    let text = |delay: f64| {
        format!(
            r#"
            name = "delay"
            duration_s = 0.05
            [plant]
            kind = "antx_attitude"
            input_delay_samples = 0
            [initial]
            attitude_euler_deg = [5, 0, 0]
            [reference]
            kind = "hold"
            attitude_euler_deg = [0, 0, 0]
            [disturbances.actuator]
            delay_s = {delay}
            [[controllers]]
            kind = "baseline"
            "#
        )
    };
    let a = quad_sim::sim::engine::run(&Scenario::from_toml(&text(0.0)).unwrap(), 0)
        .unwrap()
        .record;
    let b = quad_sim::sim::engine::run(&Scenario::from_toml(&text(0.005)).unwrap(), 0)
        .unwrap()
        .record;
    let first_motion = |r: &quad_sim::Record| r.omega.iter().position(|w| w[0] != 0.0).unwrap();
    assert_eq!(
        first_motion(&a),
        1,
        "the first command acts in the first step"
    );
    assert_eq!(first_motion(&b), 6, "5 plant steps later");
    // until the delayed command arrives, the plant holds still
    assert_eq!(b.omega[5], [0.0; 3]);
}

#[test]
fn a_motor_constant_mismatch_alone_acts_on_the_quadrotor() {
    // the quadrotor's motor constant is a motor efficiency: with nothing else disturbed the
    // run must still see it (a hover at 80 % thrust per command sinks until the loop answers)
    let text = |scale: f64| {
        format!(
            r#"
            name = "kt"
            duration_s = 1.0
            [plant]
            kind = "quadrotor"
            [trajectory]
            kind = "hold"
            position_ned_m = [0, 0, -1.5]
            [disturbances.mismatch]
            motor_constant_scale = {scale}
            [[controllers]]
            kind = "baseline"
            "#
        )
    };
    let sink = |scale: f64| {
        let s = Scenario::from_toml(&text(scale)).unwrap();
        let r = quad_sim::sim::engine::run(&s, 0).unwrap().record;
        r.position
            .iter()
            .map(|p| p[2])
            .fold(f64::NEG_INFINITY, f64::max)
            + 1.5
    };
    assert!(sink(1.0).abs() < 1e-9);
    assert!(sink(0.8) > 0.01, "sank {} m", sink(0.8));
    // the rigid body has no motors: said so
    let e = Scenario::from_toml(
        r#"
        name = "rb"
        duration_s = 1.0
        [plant]
        kind = "rigid_body"
        inertia_kg_m2 = 1.0
        [reference]
        kind = "hold"
        attitude_euler_deg = [0, 0, 0]
        [disturbances.mismatch]
        motor_constant_scale = 0.5
        [[controllers]]
        kind = "mayhew"
        "#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("disturbances.mismatch.motor_constant_scale"),
        "{e}"
    );
}
