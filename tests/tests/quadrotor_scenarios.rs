//! The full quadrotor (thesis 3.3, 4.2): hover equilibrium, the step scenarios, the circle,
//! and the hybrid kinematic cascade coinciding with the baseline where no noise flips h.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_tests::{by_label, distance, scenario};
use quad_sim::{RunResult, Scenario, run_all};
use std::f64::consts::{PI, TAU};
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
c_i = [18, 18, 4]
c_d = [0.1, 0.1, 0.2]
c_p = 0.8
"#;

/// The time after `from` \[s\] at which the position error enters `band` \[m\] for good.
fn settle_time(r: &RunResult, band: f64, from: f64) -> f64 {
    let rec = &r.record;
    (0..rec.len())
        .rev()
        .find(|&k| distance(&rec.position[k], &rec.position_sp[k]) > band)
        .map_or(0.0, |k| rec.t[k] - from)
}

/// Mean phase lag \[rad\] of the vehicle behind the setpoint, seen from the circle's centre
/// (the origin in N, E), over `[t0, t1)` s.
fn phase_lag(r: &RunResult, t0: f64, t1: f64) -> f64 {
    let rec = &r.record;
    let (mut sum, mut n) = (0.0, 0.0);
    for k in 0..rec.len() {
        if rec.t[k] >= t0 && rec.t[k] < t1 {
            let (p, s) = (rec.position[k], rec.position_sp[k]);
            let d = s[1].atan2(s[0]) - p[1].atan2(p[0]);
            sum += (d + PI).rem_euclid(TAU) - PI;
            n += 1.0;
        }
    }
    sum / n
}

/// The bundled scenario `name` with its `[[controllers]]` replaced by `controllers`.
fn with_controllers(name: &str, controllers: &str) -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    let text = std::fs::read_to_string(path).unwrap();
    let cut = text.find("[[controllers]]").unwrap();
    Scenario::from_toml(&format!("{}{controllers}", &text[..cut])).unwrap()
}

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
        // into 5 cm (5 % of the step) for good 3.8 to 3.9 s after the step (measured), no limit
        // cycle left
        let t5 = settle_time(r, 0.05, 1.0);
        assert!(
            t5 > 2.0 && t5 < 4.5,
            "{}: settles into 5 cm after {t5} s",
            r.label
        );
        // last second: steady, within 5 mm (PX4's velocity integrator leaves a slow tail)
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
        let eul = r.record.euler();
        let yaw = eul.last().unwrap()[2].to_degrees();
        assert!((yaw - 90.0).abs() < 1.0, "{}: yaw {yaw}", r.label);
        // within 5 % (4.5 deg) for good: the cascades 1.0 s after the step, the hybrid PID
        // (our yaw C_i = 4) 3.3 s (measured)
        let k = (0..eul.len())
            .rev()
            .find(|&k| (eul[k][2].to_degrees() - 90.0).abs() > 4.5)
            .unwrap();
        let settle = r.record.t[k] - 1.0;
        let bound = if r.label == "antx_hybrid_pid" {
            4.0
        } else {
            1.5
        };
        assert!(
            settle < bound,
            "{}: yaw settles {settle} s after the step",
            r.label
        );
    }
}

#[test]
fn thesis_hybrid_pid_gains_do_not_fly_the_full_quadrotor() {
    // The thesis' ANT-X hybrid PID gains (C_i = diag(18, 18, 0.003), C_d = diag(0.1, 0.1,
    // 0.2), c_p = 0.008, the constructor's defaults) on the full quadrotor: roll/pitch have a
    // pole pair near -0.06 +- 2.9j rad/s (damping 0.02, linearized with the motor lag), and
    // the 1 m step makes the vehicle diverge; yaw barely moves.
    let pid = "[[controllers]]\nkind = \"antx_hybrid_pid\"\n";
    let step = run_all(&with_controllers("antx_position_step", pid)).unwrap();
    let m = &step[0].metrics;
    assert!(m.att_err_max_deg > 90.0, "tilt {}", m.att_err_max_deg);
    assert!(m.final_pos_err_m.unwrap() > 10.0, "{:?}", m.final_pos_err_m);
    let yaw = run_all(&with_controllers("antx_yaw_step", pid)).unwrap();
    let final_yaw = yaw[0].record.euler().last().unwrap()[2].to_degrees();
    // 7 s after a 90 deg step, yaw has moved by less than 20 deg (measured: 11 deg)
    assert!(final_yaw > 0.0 && final_yaw < 20.0, "yaw {final_yaw} deg");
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
    // thesis 4.2: the flight starts on the circle, at (1, 0, -1.5) m
    for r in &runs {
        assert!(distance(&r.record.position[0], &[1.0, 0.0, -1.5]) < 1e-3);
    }
    // On the circle (1 s to 1 + 3 pi s), every controller lags the setpoint by about 1 rad
    // (no feed-forward). The thesis reports that the hybrid PID "introduces delay": here it
    // does not, it lags slightly less than the baseline (measured 1.048 against 1.073 rad).
    let lag = |label: &str| phase_lag(by_label(&runs, label), 1.0, 1.0 + 1.5 * TAU);
    let (b, h, p) = (lag("baseline"), lag("hybrid"), lag("antx_hybrid_pid"));
    eprintln!("antx_circle phase lag: baseline {b:.3} hybrid {h:.3} hybrid PID {p:.3} rad");
    assert!(b > 0.9 && b < 1.2, "baseline lag {b} rad");
    assert_eq!(b, h);
    assert!(p < b, "hybrid PID {p} rad vs baseline {b} rad");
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
        // measured: 0.22 m against 0.80 m (baseline), 0.18 m against 0.76 m (hybrid PID);
        // the start, where the velocity feed-forward steps from 0 to R w at once, and the
        // corner into the way back dominate what is left
        assert!(
            m < 0.4 * w,
            "{}: rms {m} m with feed-forward vs {w} m without",
            r.label
        );
    }
}
