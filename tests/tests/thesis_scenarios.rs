//! The thesis' attitude results (SPEC section 5), asserted on the bundled scenario files.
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
    // continuous law over 30 s (SPEC guessed about 360 and 460; see the issue note).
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
    eprintln!(
        "yaw180_noise, {seeds} seeds: hybrid first to 10 deg in {hybrid_first}; \
         median first-within-10deg baseline {tb:.3} s, hybrid {th:.3} s; \
         median yaw TV baseline {mb:.1}, hybrid {mh:.1}; \
         median yaw sign changes in the first 0.5 s baseline {eb}, hybrid {eh}; \
         baseline chattered (>3 sign switches) in {baseline_chattered}"
    );
    // In at least 90% of seeds the hybrid reaches 10 deg first.
    assert!(
        hybrid_first * 10 >= seeds * 9,
        "hybrid first in {hybrid_first}/{seeds}"
    );
    // The baseline's yaw moment chatters: median total variation at least twice the hybrid's.
    assert!(mb >= 2.0 * mh, "median yaw TV baseline {mb} vs hybrid {mh}");
    // Early chattering at the sample rate: many yaw sign changes in the first 0.5 s for the
    // baseline (median 34.5 measured), few for the hybrid (median 4: noise on the rate
    // setpoint once the yaw rate has caught up with it, not a sign decision).
    assert!(
        eb >= 10.0 && eb >= 4.0 * eh,
        "early sign changes baseline {eb}, hybrid {eh}"
    );
    assert!(baseline_chattered * 10 >= seeds * 9);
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

#[test]
fn antx_tracking_baseline_tracks_thesis_hybrid_pid_gains_unstable_on_our_plant() {
    let runs = run_all(&scenario("antx_tracking")).unwrap();
    let b = by_label(&runs, "baseline");
    // The baseline tracks the filtered reference (RMS 2.4 deg, final 1.7 deg measured).
    assert!(b.metrics.att_err_rms_deg < 5.0);
    assert!(b.metrics.final_att_err_deg < 3.0);
    assert_eq!(b.metrics.jumps, 0);
    // The ANT-X hybrid PID with the thesis' gains does NOT track on our stand-in plant: with
    // J = 0.00307 kg m^2 and tau_max = 0.166 N m, roll is J s^3 + D s^2 + P s + I with
    // D = 0.1 tau_max, P = (J C_i + c_p) tau_max / 2, I = C_i C_d tau_max / 2, and
    // D P = 8.7e-5 < J I = 4.6e-4: Routh-unstable. The thesis' identified model (not
    // published) must differ in its normalization. Assert the instability, not a fit.
    let p = by_label(&runs, "antx_hybrid_pid");
    assert!(
        p.metrics.att_err_max_deg > 90.0,
        "max error {}",
        p.metrics.att_err_max_deg
    );
}
