//! The simulator's physics and bookkeeping: conservation laws of the torque-free rigid body,
//! exactness of the kinematic plant, determinism, the noise models' statistics, the
//! adversarial flip, delay and zero-order holds.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_core::nalgebra::{Matrix3, UnitQuaternion, Vector3};
use hybrid_core::quat::{error_quaternion, from_euler_zyx};
use quad_sim::model::plant::{Command, Inertia, Plant, PlantState};
use quad_sim::model::sensors::{
    AttitudeNoise, SensorConfig, Sensors, Truth, adversarial, seeded_rng,
};

fn truth(q: UnitQuaternion<f64>) -> Truth {
    Truth {
        q,
        omega: Vector3::zeros(),
        position: Vector3::zeros(),
        velocity: Vector3::zeros(),
    }
}
use quad_sim::{Scenario, run_all};

#[test]
fn torque_free_rigid_body_conserves_energy_and_momentum_for_100_s() {
    // Su's full inertia, a generic spin: RK4 at 1 kHz.
    let j = Matrix3::new(30.0, 10.0, 5.0, 10.0, 20.0, 3.0, 5.0, 3.0, 15.0);
    let plant = Plant::RigidBody {
        inertia: Inertia::new(j).unwrap(),
    };
    let mut s = PlantState::new(from_euler_zyx(0.3, -0.2, 1.0), Vector3::new(0.5, -0.3, 0.8));
    let energy = |s: &PlantState| 0.5 * s.omega.dot(&(j * s.omega));
    let momentum = |s: &PlantState| s.q.transform_vector(&(j * s.omega)); // in NED
    let (e0, h0) = (energy(&s), momentum(&s));
    let (mut de, mut dh) = (0f64, 0f64);
    for _ in 0..100_000 {
        s = plant.step(&s, &Command::Torque(Vector3::zeros()), 1e-3);
        de = de.max((energy(&s) - e0).abs() / e0);
        dh = dh.max((momentum(&s) - h0).norm() / h0.norm());
    }
    eprintln!("torque-free 100 s: max relative energy drift {de:.2e}, momentum drift {dh:.2e}");
    // Stated tolerance: 1e-9 relative for both.
    assert!(de < 1e-9 && dh < 1e-9, "energy {de:e}, momentum {dh:e}");
    assert!((s.q.norm() - 1.0).abs() < 1e-12);
}

#[test]
fn kinematic_plant_is_exact_for_a_held_rate() {
    let plant = Plant::Kinematic;
    let w = Vector3::new(0.3, -1.2, 0.7);
    let mut s = PlantState::new(UnitQuaternion::identity(), Vector3::zeros());
    for _ in 0..2000 {
        s = plant.step(&s, &Command::Rate(w), 1e-3);
    }
    let exact = UnitQuaternion::from_scaled_axis(w * 2.0);
    assert!((s.q.into_inner() - exact.into_inner()).norm() < 1e-12);
}

#[test]
fn antx_identified_axes_follow_the_first_order_rate_model() {
    // A held moment u from rest: omega_i(t) = (B_i u_i / -M_i) (1 - exp(M_i t)) on every
    // axis, the axes decoupled; the attitude follows the exact kinematics.
    let plant = Plant::antx();
    let Plant::AntxIdentified(axes) = &plant else {
        panic!("the default ANT-X plant is the identified model")
    };
    assert_eq!(axes.damping, Vector3::repeat(2.6478));
    assert_eq!(
        axes.moment_gain.xy(),
        hybrid_core::nalgebra::Vector2::repeat(450.71)
    );
    let u = Vector3::new(0.2, -0.1, 0.5);
    let mut s = PlantState::new(UnitQuaternion::identity(), Vector3::zeros());
    for _ in 0..50 {
        s = plant.step(&s, &Command::Moments(u), 1e-3);
    }
    let t = 0.05;
    for i in 0..3 {
        let (m, b) = (-axes.damping[i], axes.moment_gain[i]);
        let exact = b * u[i] / -m * (1.0 - (m * t).exp());
        assert!(
            (s.omega[i] - exact).abs() < 1e-9 * exact.abs(),
            "axis {i}: {} vs {exact}",
            s.omega[i]
        );
    }
    // Moments beyond +-1 are clamped by the plant.
    let big = plant.step(&s, &Command::Moments(Vector3::new(0.0, 0.0, 50.0)), 1e-3);
    let one = plant.step(&s, &Command::Moments(Vector3::new(0.0, 0.0, 1.0)), 1e-3);
    assert_eq!(big, one);
}

#[test]
fn antx_identified_yaw_gain_is_the_specs_derivation() {
    // B_z = 450.71 (0.047 / 0.166) (0.00307 / 0.00239) = 163.9 (our
    // assumption for yaw).
    let b_z = quad_sim::model::plant::ANTX_MOMENT_GAIN[2];
    assert!((b_z - 163.9).abs() < 0.05, "{b_z}");
}

#[test]
fn antx_identified_input_is_delayed_by_d_rate_loop_samples() {
    // A baseline cascade from a 10 deg roll error, noise off: the controller's first command
    // (tick 0) reaches the plant at tick d, so the rate stays exactly zero for d plant steps
    // (rate loop at the plant rate), then moves.
    for d in [0u32, 1, 3] {
        let toml = format!(
            r#"
            name = "delay"
            duration_s = 0.02
            [plant]
            kind = "antx_attitude"
            input_delay_samples = {d}
            [initial]
            attitude_euler_deg = [10, 0, 0]
            [reference]
            kind = "hold"
            attitude_euler_deg = [0, 0, 0]
            [[controllers]]
            kind = "baseline"
            "#
        );
        let s = Scenario::from_toml(&toml).unwrap();
        let r = &run_all(&s).unwrap()[0].record;
        let moved = r.omega.iter().position(|w| w[0] != 0.0).unwrap();
        // Row k holds the state at t_k, before step k: the command of tick 0 acts during
        // step d, so the rate first differs from zero in row d + 1.
        assert_eq!(moved, d as usize + 1, "d = {d}");
        assert!(
            r.command[0][0] < 0.0,
            "the first command already acts against the roll"
        );
    }
}

#[test]
fn antx_physical_actuator_lags_with_its_time_constant() {
    // A unit yaw moment step: the produced moment is 1 - exp(-t / 0.02).
    let plant = Plant::antx_physical();
    let mut s = PlantState::new(UnitQuaternion::identity(), Vector3::zeros());
    for _ in 0..20 {
        s = plant.step(&s, &Command::Moments(Vector3::new(0.0, 0.0, 1.0)), 1e-3);
    }
    // (RK4 of the lag at dt / tau = 0.05: 1e-7 error over the 20 steps.)
    assert!(
        (s.actuator.z - (1.0 - (-1.0f64).exp())).abs() < 1e-6,
        "{}",
        s.actuator.z
    );
    // Moments beyond +-1 are clamped by the plant.
    let t = plant.step(&s, &Command::Moments(Vector3::new(0.0, 0.0, 50.0)), 1e-3);
    let u = plant.step(&s, &Command::Moments(Vector3::new(0.0, 0.0, 1.0)), 1e-3);
    assert_eq!(t, u);
}

const YAW: &str = r#"
    name = "t"
    duration_s = 1.0
    seed = 7
    [plant]
    kind = "antx_attitude"
    [reference]
    kind = "hold"
    attitude_euler_deg = [0, 0, -180]
    [noise.attitude]
    kind = "uniform"
    sigma = 0.0349
    [[controllers]]
    kind = "baseline"
    [[controllers]]
    kind = "hybrid"
"#;

#[test]
fn same_scenario_and_seed_give_bit_identical_records() {
    let s = Scenario::from_toml(YAW).unwrap();
    let a = run_all(&s).unwrap();
    let b = run_all(&s).unwrap();
    assert_eq!(a, b);
    // another seed gives another realization
    let c = run_all(&s.with_seed(8)).unwrap();
    assert_ne!(a[0].record.q_meas, c[0].record.q_meas);
    // every controller saw the same noise: before the first command acts the measurements agree
    assert_eq!(a[0].record.q_meas[0], a[1].record.q_meas[0]);
}

#[test]
fn uniform_noise_has_the_thesis_variance() {
    // e_i ~ U(-sqrt(3) sigma, sqrt(3) sigma): variance sigma^2 per component. Measured on the
    // normalized output at the identity, the x, y, z components have variance ~ sigma^2.
    let sigma = 0.0349;
    for noise in [
        AttitudeNoise::Uniform { sigma },
        AttitudeNoise::Gaussian { sigma },
    ] {
        let mut sensors = Sensors::new(SensorConfig {
            attitude: noise,
            ..SensorConfig::default()
        });
        sensors.push_truth(truth(UnitQuaternion::identity()));
        let mut rng = seeded_rng(3);
        let n = 200_000;
        let (mut sum, mut sum2, mut max) = (0.0, 0.0, 0f64);
        for _ in 0..n {
            let q = sensors.attitude(&UnitQuaternion::identity(), &mut rng).q;
            sum += q.i;
            sum2 += q.i * q.i;
            max = max.max(q.i.abs());
        }
        let mean = sum / f64::from(n);
        let var = sum2 / f64::from(n) - mean * mean;
        let sd = var.sqrt();
        eprintln!("{noise:?}: mean {mean:.2e}, sd {sd:.5} (sigma {sigma}), max {max:.4}");
        assert!(mean.abs() < 5e-4);
        // normalization by |q + e| shrinks the spread by about 1 %
        assert!((sd / sigma - 1.0).abs() < 0.03, "sd {sd}");
        if let AttitudeNoise::Uniform { .. } = noise {
            // |e_i| <= a = sqrt(3) sigma, and |q + e| >= 1 - a at the identity
            let a = 3f64.sqrt() * sigma;
            assert!(max <= a / (1.0 - a), "uniform noise is bounded: {max}");
        }
    }
}

#[test]
fn adversarial_flip_follows_its_rule() {
    let q_d = UnitQuaternion::identity();
    // True error of 170 deg about z: eta = cos 85 deg = 0.087 <= alpha = 0.1.
    let q = from_euler_zyx(0.0, 0.0, 170f64.to_radians());
    // Turning towards eta = +1 (s > 0 like eta): flipped, error [-eta, eps].
    let toward = Vector3::new(0.0, 0.0, -1.0);
    let out = adversarial(&q, &toward, &q_d, 0.1, 0.1);
    let (e_true, e_meas) = (error_quaternion(&q_d, &q), error_quaternion(&q_d, &out.q));
    assert!(out.flipped);
    assert!((e_meas.w + e_true.w).abs() < 1e-12 && (e_meas.imag() - e_true.imag()).norm() < 1e-12);
    // Turning fast the other way, s < 0 < eta: no flip.
    let away = Vector3::new(0.0, 0.0, 10.0);
    assert!(!adversarial(&q, &away, &q_d, 0.1, 0.1).flipped);
    // Outside the band: no flip.
    let far = from_euler_zyx(0.0, 0.0, 90f64.to_radians());
    assert!(!adversarial(&far, &toward, &q_d, 0.1, 0.1).flipped);
}

#[test]
fn attitude_delay_shows_the_truth_of_n_steps_ago() {
    let mut sensors = Sensors::new(SensorConfig {
        attitude_delay_steps: 3,
        ..SensorConfig::default()
    });
    let mut rng = seeded_rng(0);
    let qs: Vec<_> = (0..10)
        .map(|k| from_euler_zyx(0.0, 0.0, 0.1 * f64::from(k)))
        .collect();
    for (k, q) in qs.iter().enumerate() {
        sensors.push_truth(truth(*q));
        let m = sensors.attitude(&UnitQuaternion::identity(), &mut rng).q;
        assert_eq!(m, qs[k.saturating_sub(3)], "step {k}");
    }
}

#[test]
fn controllers_are_zero_order_holds_at_their_rates() {
    // Rate loop 500 Hz over a 1 kHz plant: the command changes only on even steps; the
    // attitude sensor at 250 Hz: the measurement changes only every 4th step.
    let text = YAW.replace(
        "seed = 7",
        "seed = 7\n[rates]\nplant_hz = 1000\nrate_loop_hz = 500\nattitude_loop_hz = 250",
    );
    let s = Scenario::from_toml(&text).unwrap();
    let r = &run_all(&s).unwrap()[0].record;
    for k in 1..r.len() {
        if k % 2 == 1 {
            assert_eq!(r.command[k], r.command[k - 1], "step {k}");
        }
        if k % 4 != 0 {
            assert_eq!(r.q_meas[k], r.q_meas[k - 1], "step {k}");
        }
    }
    assert_eq!(r.t[1000 - 1], 0.999);
}
