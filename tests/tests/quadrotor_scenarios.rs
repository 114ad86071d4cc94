//! The full quadrotor (thesis 3.3, 4.2): hover equilibrium, the step scenarios, the circle,
//! and the hybrid kinematic cascade coinciding with the baseline where no noise flips h.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_tests::{by_label, distance, scenario};
use quad_sim::{RunResult, Scenario, run_all};
use std::path::PathBuf;

fn summary(name: &str, runs: &[RunResult]) {
    for r in runs {
        let m = &r.metrics;
        eprintln!(
            "{name} {:<16} pos err rms {:.4} m max {:.4} m final {:.4} m | att err rms {:.2} deg max {:.2} deg final {:.3} deg | jumps {} | effort {:.3}",
            r.label,
            m.pos_err_rms_m.unwrap(),
            m.pos_err_max_m.unwrap(),
            m.final_pos_err_m.unwrap(),
            m.att_err_rms_deg,
            m.att_err_max_deg,
            m.final_att_err_deg,
            m.jumps,
            m.effort,
        );
    }
}

const HOVER: &str = r#"
name = "hover"
duration_s = 10.0
[plant]
kind = "quadrotor"
[trajectory]
kind = "hold"
position_ned_m = [0.5, -0.2, -1.5]
yaw_deg = 30
[[controllers]]
kind = "baseline"
[[controllers]]
kind = "hybrid"
[[controllers]]
kind = "antx_hybrid_pid"
c_i = [18, 18, 18]
c_d = [0.5, 0.5, 0.5]
c_p = 4.2
"#;

#[test]
fn hover_is_an_equilibrium() {
    // Each motor at m g / 4 = 0.24 * 9.81 / 4 = 0.5886 N, no drift over 10 s; the initial
    // attitude defaults to level at the trajectory's yaw (30 deg here).
    let s = Scenario::from_toml(HOVER).unwrap();
    for r in run_all(&s).unwrap() {
        let rec = &r.record;
        for m in &rec.motor_thrust {
            for t in m {
                assert!((t - 0.5886).abs() < 1e-9, "{}: motor thrust {t}", r.label);
            }
        }
        let p0 = rec.position[0];
        let drift = rec
            .position
            .iter()
            .map(|p| distance(p, &p0))
            .fold(0.0, f64::max);
        assert!(drift < 1e-9, "{}: drift {drift} m", r.label);
        assert!(r.metrics.att_err_max_deg < 1e-6, "{}", r.label);
        assert_eq!(r.metrics.jumps, 0);
    }
}

#[test]
fn position_step_settles_with_zero_steady_error() {
    let runs = run_all(&scenario("antx_position_step")).unwrap();
    summary("antx_position_step", &runs);
    for r in &runs {
        let m = &r.metrics;
        assert!(
            m.final_pos_err_m.unwrap() < 0.005,
            "{}: final error {:?}",
            r.label,
            m.final_pos_err_m
        );
        // the setpoint jumps by 1 m: the error starts at 1 m and never exceeds it by much
        assert!(m.pos_err_max_m.unwrap() < 1.1, "{}", r.label);
        assert_eq!(m.jumps, 0, "{}", r.label);
        // last second: steady, within 5 mm (PX4's velocity integrator leaves a slow tail:
        // 5 mm at 11 s, 2 mm at 15 s after a 1 m step at 1 s)
        let n = r.record.len();
        for k in n - 1000..n {
            let e = distance(&r.record.position[k], &r.record.position_sp[k]);
            assert!(e < 0.005, "{}: {e} m at row {k}", r.label);
        }
    }
}

#[test]
fn yaw_step_settles() {
    let runs = run_all(&scenario("antx_yaw_step")).unwrap();
    summary("antx_yaw_step", &runs);
    for r in &runs {
        let m = &r.metrics;
        assert!(
            m.final_att_err_deg < 1.0,
            "{}: final attitude error {}",
            r.label,
            m.final_att_err_deg
        );
        assert!(m.final_pos_err_m.unwrap() < 0.01, "{}", r.label);
        let yaw = r.record.euler().last().unwrap()[2].to_degrees();
        assert!((yaw - 90.0).abs() < 1.0, "{}: yaw {yaw}", r.label);
    }
}

#[test]
fn circle_stays_within_bounds_for_all_three() {
    let runs = run_all(&scenario("antx_circle")).unwrap();
    summary("antx_circle", &runs);
    for r in &runs {
        let m = &r.metrics;
        // Without feed-forward (as on ANT-X) PX4's P-on-position loop lags the circle: with
        // MPC_XY_P = 0.95 at w = 1 rad/s the linear error is |s / (s + 0.95)| R = 0.73 m, more
        // with the velocity loop's lag. Bounded, not small.
        assert!(
            m.pos_err_max_m.unwrap() < 1.25,
            "{}: max {:?}",
            r.label,
            m.pos_err_max_m
        );
        assert!(
            m.final_pos_err_m.unwrap() < 0.05,
            "{}: back at the centre",
            r.label
        );
        assert_eq!(m.jumps, 0, "{}", r.label);
    }
}

#[test]
fn hybrid_kinematic_coincides_with_the_baseline_without_noise() {
    // Thesis 3.3.1: with no noise the hybrid never leaves h = +1 and eta_e stays positive,
    // so the hybrid cascade computes the baseline's commands: the flights coincide.
    for name in ["antx_position_step", "antx_yaw_step", "antx_circle"] {
        let runs = run_all(&scenario(name)).unwrap();
        let (b, h) = (by_label(&runs, "baseline"), by_label(&runs, "hybrid"));
        let worst = b
            .record
            .position
            .iter()
            .zip(&h.record.position)
            .map(|(p, q)| distance(p, q))
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "{name}: hybrid and baseline differ by {worst} m"
        );
    }
}

#[test]
fn noisy_circle_stays_bounded() {
    let runs = run_all(&scenario("antx_circle_noisy")).unwrap();
    summary("antx_circle_noisy", &runs);
    for r in &runs {
        let m = &r.metrics;
        assert!(
            m.pos_err_max_m.unwrap() < 1.25,
            "{}: max {:?}",
            r.label,
            m.pos_err_max_m
        );
        assert!(m.final_pos_err_m.unwrap() < 0.1, "{}", r.label);
    }
    // the hybrid does not jump under this noise (eta_e stays far from the band)
    assert_eq!(by_label(&runs, "hybrid").metrics.jumps, 0);
}

#[test]
fn circle_with_feed_forward_tracks_closely() {
    // The same circle with the trajectory's velocity and acceleration fed forward.
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenarios/antx_circle.toml");
    let text = std::fs::read_to_string(path)
        .unwrap()
        .replace("feed_forward = false", "feed_forward = true");
    let runs = run_all(&Scenario::from_toml(&text).unwrap()).unwrap();
    summary("antx_circle+ff", &runs);
    for r in &runs {
        let without = run_all(&scenario("antx_circle")).unwrap();
        let w = by_label(&without, &r.label).metrics.pos_err_rms_m.unwrap();
        let m = r.metrics.pos_err_rms_m.unwrap();
        // measured: 0.30 m against 0.95 m (baseline); the entry corner, where the velocity
        // feed-forward turns by 90 deg at once, dominates what is left
        assert!(
            m < 0.4 * w,
            "{}: rms {m} m with feed-forward vs {w} m without",
            r.label
        );
    }
}
