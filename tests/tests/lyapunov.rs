//! The Lyapunov facts on random initial states, closed loop:
//! - kinematic loop (2.14), the hybrid attitude law at 1 kHz (zero-order hold) driving the
//!   exact exponential map: `V = 2 (1 - h eta_e)` (2.17) never increases along flows (2.18)
//!   and drops by at least `4 delta` at a jump (2.19);
//! - torque law (2.20)-(2.25) on a rigid body: `V_d = c V + 1/2 omega^T J omega` (2.22)
//!   never increases along flows (2.24) and drops by at least `4 c delta` at a jump (2.25).

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_core::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use hybrid_core::quat::{antipode, error_quaternion, exp_map_step, from_euler_zyx, safe_normalize};
use hybrid_core::{
    AttitudeConfig, AttitudeLaw, AttitudeLawState, AttitudeSetpoint, Controller, LogicState,
    LogicVar, MayhewConfig, MayhewLaw, MayhewState, Measurement, SamplePeriod, SignRule,
    mayhew::hybrid_torque,
};
use proptest::prelude::*;
use quad_sim::model::rigid_body::rk4_step;

const DT: f64 = 0.001;

fn arb_quat() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
        .prop_filter("non-degenerate", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 1e-3
        })
        .prop_map(|(w, x, y, z)| safe_normalize(&Quaternion::new(w, x, y, z)).unwrap())
}

fn v(h: LogicVar, q_e: &UnitQuaternion<f64>) -> f64 {
    2.0 * (1.0 - h.sign::<f64>() * q_e.w)
}

/// Runs the kinematic loop for `steps` ticks; returns (jump ticks, final V).
fn kinematic_run(
    q0: UnitQuaternion<f64>,
    q_d: UnitQuaternion<f64>,
    h0: LogicVar,
    delta: f64,
    steps: usize,
) -> (Vec<usize>, f64) {
    let cfg = AttitudeConfig::thesis(SignRule::Hysteresis { delta });
    let mut law = AttitudeLaw::new(cfg, SamplePeriod::new(DT).unwrap()).unwrap();
    law.reset(AttitudeLawState::new(h0));
    let sp = AttitudeSetpoint::hold(q_d);
    let mut q = q0;
    let mut h = h0;
    let mut jumps = Vec::new();
    let mut v_prev = v(h, &error_quaternion(&q_d, &q));
    for k in 0..steps {
        let out = law.step(&q, &sp);
        let q_e = error_quaternion(&q_d, &q);
        if out.jumped {
            // (2.19): V(g(x)) - V(x) = 4 h eta <= -4 delta
            let drop = v(out.h, &q_e) - v(h, &q_e);
            assert!(drop <= -4.0 * delta + 1e-12, "jump drop {drop} at tick {k}");
            jumps.push(k);
        }
        h = out.h;
        let v_now = v(h, &q_e);
        assert!(
            v_now <= v_prev + 1e-12,
            "V rose from {v_prev} to {v_now} at tick {k}"
        );
        q = exp_map_step(&q, &out.rate_sp_b, DT);
        v_prev = v(h, &error_quaternion(&q_d, &q));
        assert!(v_prev <= v_now + 1e-12, "V rose along the flow at tick {k}");
    }
    (jumps, v_prev)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn kinematic_loop_v_decreases_and_jumps_drop_it(
        q0 in arb_quat(), q_d in arb_quat(), neg in any::<bool>(), delta in 0.0f64..0.9
    ) {
        let h0 = if neg { LogicVar::Neg } else { LogicVar::Pos };
        let (jumps, v_end) = kinematic_run(q0, q_d, h0, delta, 4000);
        // Along flows h eta only grows, so the only possible jump is at the first tick.
        prop_assert!(jumps.is_empty() || jumps == [0], "jumps at {:?}", jumps);
        // 4 s with K_z = 2.8: converged to q_e = h 1
        prop_assert!(v_end < 1e-6, "V(end) = {}", v_end);
    }
}

#[test]
fn kinematic_grid_with_antipodal_starts() {
    // PX4-style grid of start/goal attitudes, the start's sign flipped every other case.
    let angles = [-170.0f64, -90.0, 0.0, 45.0, 135.0, 180.0];
    let mut flip = false;
    for &roll in &angles {
        for &yaw in &angles {
            let mut q0 = from_euler_zyx(roll.to_radians(), 0.3, yaw.to_radians());
            if flip {
                q0 = antipode(&q0);
            }
            flip = !flip;
            let q_d = from_euler_zyx(0.2, -0.4, 1.0);
            let (jumps, v_end) = kinematic_run(q0, q_d, LogicVar::Pos, 0.11, 4000);
            assert!(jumps.len() <= 1, "roll {roll} yaw {yaw}: {jumps:?}");
            assert!(v_end < 1e-6, "roll {roll} yaw {yaw}: V(end) = {v_end}");
        }
    }
}

fn mayhew_inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(4.35, 4.33, 3.664))
}

fn v_d(c: f64, j: &Matrix3<f64>, h: LogicVar, q_e: &UnitQuaternion<f64>, w: &Vector3<f64>) -> f64 {
    c * v(h, q_e) + 0.5 * w.dot(&(j * w))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn torque_law_flow_is_non_increasing_and_jumps_drop_v_d(
        q0 in arb_quat(), wx in -2.0f64..2.0, wy in -2.0f64..2.0, wz in -2.0f64..2.0,
        neg in any::<bool>(), delta in 0.05f64..0.5
    ) {
        // The flow map (2.23) evaluated inside every RK4 stage (h held), the jump map
        // sampled once per 1 ms tick: the hybrid system (2.20) itself.
        let (c, k_omega) = (1.0, Matrix3::identity() * 2.0);
        let rule = SignRule::Hysteresis { delta };
        let j = mayhew_inertia();
        let j_inv = j.try_inverse().unwrap();
        let q_d = UnitQuaternion::identity();
        let mut logic = LogicState::new(if neg { LogicVar::Neg } else { LogicVar::Pos });
        let (mut q, mut w) = (q0, Vector3::new(wx, wy, wz));
        let mut jumps = 0;
        let v_d0 = v_d(c, &j, logic.h, &error_quaternion(&q_d, &q), &w);
        for k in 0..20_000 {
            let q_e = error_quaternion(&q_d, &q);
            let before = v_d(c, &j, logic.h, &q_e, &w);
            if logic.update(&rule, q_e.w, q_e.quaternion()) {
                let after = v_d(c, &j, logic.h, &q_e, &w);
                prop_assert!(after - before <= -4.0 * c * delta + 1e-12, "jump at {}", k);
                jumps += 1;
            }
            let h = logic.h;
            let v0 = v_d(c, &j, h, &q_e, &w);
            (q, w) = rk4_step(&j, &j_inv, &q, &w, DT, |q, w| {
                let (p, d) = hybrid_torque(c, &k_omega, h, &error_quaternion(&q_d, q), w);
                p + d
            });
            let v1 = v_d(c, &j, h, &error_quaternion(&q_d, &q), &w);
            prop_assert!(v1 <= v0 + 1e-10 * (1.0 + v0), "V_d rose {} -> {} at {}", v0, v1, k);
        }
        // Every jump costs at least 4 c delta of V_d >= 0: a bound on the number of jumps.
        prop_assert!(f64::from(jumps) <= v_d0 / (4.0 * c * delta), "{} jumps from V_d {}", jumps, v_d0);
        prop_assert!(w.norm() < 0.05, "|omega| = {} after 20 s", w.norm());
    }
}

#[test]
fn sampled_torque_law_decreases_v_d_overall() {
    // The controller as it runs (zero-order hold at 1 kHz): V_d may rise by O(dt^2) at the
    // turnarounds of omega, but never by more than 1e-5, and it decays overall.
    let j = mayhew_inertia();
    let j_inv = j.try_inverse().unwrap();
    let cfg = MayhewConfig::thesis();
    let v_hat = Vector3::new(3.0, -4.0, 5.0) / 50f64.sqrt();
    for h0 in [LogicVar::Pos, LogicVar::Neg] {
        let mut law = MayhewLaw::new(cfg, SamplePeriod::new(DT).unwrap()).unwrap();
        law.reset(MayhewState::new(h0));
        let (mut q, mut w) = (UnitQuaternion::identity(), v_hat * 2.0);
        let q_d = UnitQuaternion::identity();
        let mut worst_rise: f64 = 0.0;
        let v_start = v_d(1.0, &j, LogicVar::Pos, &q, &w);
        let mut v_prev = f64::INFINITY;
        for _ in 0..20_000 {
            let out = law.step(&Measurement::new(q, w), &q_d);
            let v_now = v_d(1.0, &j, out.h, &error_quaternion(&q_d, &q), &w);
            if !out.jumped {
                worst_rise = worst_rise.max(v_now - v_prev);
            }
            v_prev = v_now;
            (q, w) = rk4_step(&j, &j_inv, &q, &w, DT, |_, _| out.torque_b);
        }
        assert!(worst_rise < 1e-5, "h0 {h0:?}: worst rise {worst_rise}");
        assert!(
            v_prev < 1e-3 * v_start,
            "h0 {h0:?}: V_d {v_start} -> {v_prev}"
        );
        assert_eq!(law.state().logic.jumps, u32::from(h0 == LogicVar::Neg));
    }
}
