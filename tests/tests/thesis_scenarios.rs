//! The thesis' attitude results, asserted on the bundled scenario files.
//! Every figure quoted in a comment was measured on this model; where the model does not
//! show the thesis' claim, the test asserts what it does show and says why.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use hybrid_tests::{by_label, median, scenario};
use quad_sim::{RunResult, run_all};

/// Sign changes of the yaw command while `t < until` [s].
fn early_yaw_sign_changes(run: &RunResult, until: f64) -> u32 {
    let r = &run.record;
    let mut last = 0.0f64;
    let mut n = 0;
    for (t, u) in r.t.iter().zip(&r.command) {
        if *t >= until {
            break;
        }
        if u[2] != 0.0 {
            if last != 0.0 && u[2].signum() != last.signum() {
                n += 1;
            }
            last = u[2];
        }
    }
    n
}

fn final_eta(run: &RunResult) -> f64 {
    run.record.q_e.last().unwrap()[0]
}

#[test]
fn mayhew_stabilization_no_jump_eta_dips_and_returns() {
    let runs = run_all(&scenario("mayhew_stabilization")).unwrap();
    let plus = by_label(&runs, "h0_plus");
    // h never jumps; eta dips (min 0.23 measured) but stays above -delta; back to +1.
    assert_eq!(plus.metrics.jumps, 0);
    let min_eta = plus.record.q_e.iter().map(|q| q[0]).fold(1.0, f64::min);
    assert!(min_eta < 0.5 && min_eta > -0.11, "min eta {min_eta}");
    assert!(final_eta(plus) > 0.999_99, "final eta {}", final_eta(plus));
    let w = plus.record.omega.last().unwrap();
    let w2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let w2_0 = plus.record.omega[0].iter().map(|x| x * x).sum::<f64>();
    assert!((w2_0 - 4.0).abs() < 1e-12, "|omega(0)|^2 = 4");
    assert!(w2 < 1e-6, "|omega|^2 at 30 s = {w2}");
    // Variant h(0) = -1: exactly one jump, at the first tick; then the same motion.
    let minus = by_label(&runs, "h0_minus");
    assert_eq!(minus.metrics.jump_times_s, [0.0]);
    assert_eq!(minus.record.q, plus.record.q);
}

#[test]
fn mayhew_unwinding_hybrid_completes_the_turn_continuous_reverses() {
    let runs = run_all(&scenario("mayhew_unwinding")).unwrap();
    let hybrid = by_label(&runs, "hybrid");
    let cont = by_label(&runs, "continuous");
    // Hybrid: one jump (h eta crosses -delta, at 2.57 s measured), settles at eta = -1.
    assert_eq!(hybrid.metrics.jumps, 1);
    assert!(
        final_eta(hybrid) < -0.99,
        "hybrid final eta {}",
        final_eta(hybrid)
    );
    // Continuous: never jumps, is dragged back to eta = +1 (min h eta -0.42 measured).
    assert_eq!(cont.metrics.jumps, 0);
    assert!(cont.metrics.min_h_eta < -0.11);
    assert!(
        final_eta(cont) > 0.98,
        "continuous final eta {}",
        final_eta(cont)
    );
    // The unwinding, measured: 533 deg of path for the hybrid against 609 deg for the
    // continuous law over 30 s (an earlier guess was about 360 and 460).
    let (ph, pc) = (hybrid.metrics.path_length_deg, cont.metrics.path_length_deg);
    assert!(
        pc > ph + 50.0,
        "path hybrid {ph:.0} deg, continuous {pc:.0} deg"
    );
}

#[test]
fn yaw180_noise_over_30_seeds() {
    let base = scenario("yaw180_noise");
    let seeds = 30;
    let mut hybrid_first = 0;
    let mut tv_base = Vec::new();
    let mut tv_hyb = Vec::new();
    let mut early_base = Vec::new();
    let mut early_hyb = Vec::new();
    let mut t10_base = Vec::new();
    let mut t10_hyb = Vec::new();
    let mut baseline_chattered = 0;
    let mut jumps_base = Vec::new();
    for seed in 0..seeds {
        let runs = run_all(&base.with_seed(1000 + seed)).unwrap();
        let b = by_label(&runs, "baseline");
        let h = by_label(&runs, "hybrid");
        // In every seed the hybrid never jumps.
        assert_eq!(h.metrics.jumps, 0, "seed {seed}: hybrid jumped");
        let fb = b.metrics.first_within_10deg_s.unwrap_or(f64::INFINITY);
        let fh = h.metrics.first_within_10deg_s.unwrap_or(f64::INFINITY);
        if fh < fb {
            hybrid_first += 1;
        }
        jumps_base.push(f64::from(b.metrics.jumps));
        if b.metrics.jumps > 3 {
            baseline_chattered += 1;
        }
        t10_base.push(fb);
        t10_hyb.push(fh);
        tv_base.push(b.metrics.moment_total_variation[2]);
        tv_hyb.push(h.metrics.moment_total_variation[2]);
        early_base.push(f64::from(early_yaw_sign_changes(b, 0.5)));
        early_hyb.push(f64::from(early_yaw_sign_changes(h, 0.5)));
        // Both end near the setpoint within 3 s.
        assert!(h.metrics.final_att_err_deg < 10.0, "seed {seed}");
    }
    let (mb, mh) = (median(tv_base), median(tv_hyb));
    let (eb, eh) = (median(early_base), median(early_hyb));
    let (tb, th) = (median(t10_base), median(t10_hyb));
    let jb = median(jumps_base);
    eprintln!(
        "yaw180_noise, {seeds} seeds: hybrid first to 10 deg in {hybrid_first}; \
         median first-within-10deg baseline {tb:.3} s, hybrid {th:.3} s; \
         median yaw TV baseline {mb:.1}, hybrid {mh:.1}; \
         median yaw sign changes in the first 0.5 s baseline {eb}, hybrid {eh}; \
         baseline chattered (>3 sign switches) in {baseline_chattered}, median {jb} switches"
    );
    // The thesis' claims (3.1.2), as the identified ANT-X model gives them (figures
    // measured; the physical stand-in's in brackets). They hold, but far weaker: with 8 times
    // the control authority the yaw leaves the noise band |eta_e| < sqrt(3) sigma within a
    // few tens of ms, so the baseline's sign switching lasts only that long.
    // In at least 90 % of seeds the hybrid reaches 10 deg first (29 of 30 [30]), by a median
    // 30 ms (1.143 vs 1.113 s [0.46 s]).
    assert!(
        hybrid_first * 10 >= seeds * 9,
        "hybrid first in {hybrid_first}/{seeds}"
    );
    assert!(tb - th > 0.015, "baseline {tb} s, hybrid {th} s");
    // The baseline switches sign more than 3 times in at least 90 % of seeds (measured: all
    // 30; median 9 switches; seed 1: 6 [71]).
    assert!(baseline_chattered * 10 >= seeds * 9);
    assert!(jb >= 4.0, "median baseline switches {jb}");
    // Its yaw moment varies more: median total variation 49.7 vs 34.1 [5.5 times].
    assert!(
        mb >= 1.25 * mh,
        "median yaw TV baseline {mb} vs hybrid {mh}"
    );
    // Early chattering at the sample rate no longer tells them apart: yaw sign changes in
    // the first 0.5 s, median 28 for the baseline, 25 for the hybrid [34.5 and 4]; the
    // hybrid's are noise on the rate setpoint once the fast yaw rate has caught up with it.
    // Assert what the model gives: the baseline's count is at least the hybrid's.
    assert!(eb >= eh, "early sign changes baseline {eb}, hybrid {eh}");
}

#[test]
fn adversarial_noise_holds_the_baseline_hybrid_converges() {
    let runs = run_all(&scenario("adversarial_noise")).unwrap();
    let b = by_label(&runs, "baseline");
    let h = by_label(&runs, "hybrid");
    // Baseline held near 180 deg error for the whole run (never below 150 deg).
    let min_err = b
        .record
        .att_err
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
        .to_degrees();
    assert!(min_err > 150.0, "baseline min error {min_err} deg");
    assert!(b.metrics.final_att_err_deg > 170.0);
    // Hybrid (delta 0.11 > alpha 0.1) converges and never jumps.
    assert_eq!(h.metrics.jumps, 0);
    assert!(
        h.metrics.final_att_err_deg < 2.0,
        "hybrid final {}",
        h.metrics.final_att_err_deg
    );
    assert!(h.metrics.settle_time_10deg_s.unwrap() < 2.0);
}

#[test]
fn su_tracking_jumps_once_and_tracks_minus_q_d() {
    let runs = run_all(&scenario("su_tracking")).unwrap();
    let r = &runs[0];
    // h jumps once, at the start (eta_e(0) = -0.5 < -delta with h(0) = +1).
    assert_eq!(r.metrics.jump_times_s, [0.0]);
    // q tracks -q_d: the error quaternion goes to -1, the rate error to zero.
    assert!(final_eta(r) < -0.9999, "final eta {}", final_eta(r));
    assert!(r.metrics.final_att_err_deg < 0.5);
    assert!(r.metrics.final_rate_err_rad_s < 1e-3);
    // and stays there over the last 20 s of the 60 s run
    let n = r.record.len();
    let tail = &r.record.att_err[n - 20_000..];
    assert!(tail.iter().all(|e| e.to_degrees() < 1.0));
}

/// Per-axis Euler error (roll, pitch, yaw) of row `k` [deg], wrapped to (-180, 180].
fn euler_error_deg(run: &RunResult, k: usize) -> [f64; 3] {
    let (e, d) = (run.record.euler_at(k), run.record.euler_d_at(k));
    let wrap = |x: f64| (x + 180.0).rem_euclid(360.0) - 180.0;
    [0, 1, 2].map(|i| wrap((e[i] - d[i]).to_degrees()))
}

/// Last time [s] the axis' Euler error was outside `band_deg` (0 if never).
fn axis_settle_s(run: &RunResult, axis: usize, band_deg: f64) -> f64 {
    let n = run.record.len();
    (0..n)
        .rev()
        .find(|&k| euler_error_deg(run, k)[axis].abs() > band_deg)
        .map_or(0.0, |k| run.record.t[k])
}

/// RMS of the axis' Euler error over `[from, to)` s [deg].
fn axis_rms_deg(run: &RunResult, axis: usize, from: f64, to: f64) -> f64 {
    let r = &run.record;
    let ks: Vec<usize> = (0..r.len())
        .filter(|&k| r.t[k] >= from && r.t[k] < to)
        .collect();
    let sum: f64 = ks
        .iter()
        .map(|&k| euler_error_deg(run, k)[axis].powi(2))
        .sum();
    (sum / ks.len() as f64).sqrt()
}

/// The delay [s] (0 to 1 s, in plant steps) that best aligns the axis' Euler angle with its
/// desired angle `tau` earlier over `[from, end)`: how far the response lags the reference.
fn axis_lag_s(run: &RunResult, axis: usize, from: f64) -> f64 {
    let r = &run.record;
    let dt = r.t[1] - r.t[0];
    let start = (from / dt) as usize;
    let angle = |k: usize| r.euler_at(k)[axis];
    let desired = |k: usize| r.euler_d_at(k)[axis];
    let cost = |shift: usize| -> f64 {
        (start..r.len())
            .map(|k| {
                let d = angle(k) - desired(k - shift);
                d * d
            })
            .sum()
    };
    let best = (0..=(1.0 / dt) as usize)
        .step_by(5)
        .min_by(|a, b| cost(*a).total_cmp(&cost(*b)))
        .unwrap();
    best as f64 * dt
}

/// Integral of |u|^2 dt over `[0, until)` s.
fn effort_until(run: &RunResult, until: f64) -> f64 {
    let r = &run.record;
    let dt = r.t[1] - r.t[0];
    r.t.iter()
        .zip(&r.command)
        .filter(|(t, _)| **t < until)
        .map(|(_, u)| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * dt)
        .sum()
}

#[test]
fn antx_tracking_thesis_gains_track_on_the_identified_plant() {
    let runs = run_all(&scenario("antx_tracking")).unwrap();
    let b = by_label(&runs, "baseline");
    let p = by_label(&runs, "antx_hybrid_pid");
    let names = ["roll", "pitch", "yaw"];
    for run in [b, p] {
        let m = &run.metrics;
        eprintln!(
            "antx_tracking {}: RMS {:.2} deg, max {:.2}, final {:.2}, settle10 {:?}, settle5 {:?}, effort {:.5} (first 2 s {:.5}, first 5 s {:.5}), jumps {}",
            run.label,
            m.att_err_rms_deg,
            m.att_err_max_deg,
            m.final_att_err_deg,
            m.settle_time_10deg_s,
            m.settle_time_5deg_s,
            m.effort,
            effort_until(run, 2.0),
            effort_until(run, 5.0),
            m.jumps
        );
        for (axis, name) in names.iter().enumerate() {
            eprintln!(
                "  {name}: settle 2 deg {:.2} s, 1 deg {:.2} s; RMS 0-5 s {:.2} deg, 5-20 s {:.2} deg, 15-20 s {:.2} deg; lag {:.3} s",
                axis_settle_s(run, axis, 2.0),
                axis_settle_s(run, axis, 1.0),
                axis_rms_deg(run, axis, 0.0, 5.0),
                axis_rms_deg(run, axis, 5.0, 20.0),
                axis_rms_deg(run, axis, 15.0, 20.0),
                axis_lag_s(run, axis, 5.0),
            );
        }
    }
    // Both track (thesis 3.2.2). The baseline: RMS 1.96 deg, final 1.55 deg (measured).
    assert!(b.metrics.att_err_rms_deg < 3.0 && b.metrics.final_att_err_deg < 3.0);
    assert_eq!(b.metrics.jumps, 0);
    // The ANT-X hybrid PID with the thesis' own gains (3.5)-(3.7) is stable on the
    // identified plant (it diverged on the stand-in): the error never grows past its
    // initial 16.8 deg, no jump, roll and pitch errors shrink (RMS 6.8 / 6.6 deg over the
    // first 5 s, 2.7 / 3.3 deg over the last 5 s), yaw stays bounded (4.7 deg RMS at the
    // end: its mode is at 0.037 rad/s, see below).
    assert!(
        p.metrics.att_err_max_deg < 17.0,
        "{}",
        p.metrics.att_err_max_deg
    );
    assert_eq!(p.metrics.jumps, 0);
    for axis in [0, 1] {
        let (early, late) = (
            axis_rms_deg(p, axis, 0.0, 5.0),
            axis_rms_deg(p, axis, 15.0, 20.0),
        );
        assert!(late < 0.6 * early, "{}: {early} -> {late}", names[axis]);
    }
    assert!(axis_rms_deg(p, 2, 15.0, 20.0) < 8.0);
    // Roll and pitch settle later with the hybrid (thesis): within 2 deg at 19.6 / 19.8 s
    // against 0.17 / 0.15 s. The thesis' gains leave a lightly damped roll/pitch pair: with
    // omega_dot = M omega + B u, (2.34) per axis is s^3 + (B c_d - M) s^2 + B (J c_i + c_p)/2 s
    // + B c_i c_d / 2 = s^3 + 47.7 s^2 + 14.3 s + 405.6, roots -47.6 and -0.060 +- 2.92j rad/s
    // (damping 0.02, decay time 16 s): the slow ringing these settling times show.
    for axis in [0, 1] {
        assert!(axis_settle_s(p, axis, 2.0) > 10.0 * axis_settle_s(b, axis, 2.0));
    }
    // Yaw: the baseline lags the desired yaw (thesis): a P attitude loop over a fast rate
    // loop lags a slow reference by 1 / K_P = 1 / 2.8 = 0.357 s; measured 0.345 s (roll and
    // pitch, K_P = 10: 0.125 / 0.075 s). The thesis' other yaw claim, that the hybrid
    // stabilizes yaw faster, does NOT show on this model: with c_i,z = 0.003 its yaw pair is
    // at -0.009 +- 0.036j rad/s (0.037 rad/s, damping 0.25; B_z = 163.9, our assumption), and its yaw RMS over 5-20 s is 3.86 deg
    // against the baseline's 1.47 deg.
    let yaw_lag = axis_lag_s(b, 2, 5.0);
    assert!(
        (yaw_lag - 1.0 / 2.8).abs() < 0.15 / 2.8,
        "baseline yaw lag {yaw_lag} s"
    );
    assert!(axis_lag_s(b, 0, 5.0) < 0.5 * yaw_lag);
    assert!(axis_rms_deg(p, 2, 5.0, 20.0) > axis_rms_deg(b, 2, 5.0, 20.0));
    // The baseline spends more control energy in the first seconds (thesis): 0.00051 against
    // 0.00005 u^2 s over the first 2 s (10 times; measured).
    assert!(effort_until(b, 2.0) > 5.0 * effort_until(p, 2.0));
}
