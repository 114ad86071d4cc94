//! The bundled campaigns (scenarios/campaigns/), run in full, and what they claim: the
//! thesis' robustness results as statistics over seeds and initial attitudes. The figures in
//! the comments are what this model gives (also in the issue note); the asserted bounds are
//! the claims, with margins for sampling, not fits.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use quad_sim::campaign::{Campaign, GroupSummary, RunRow};
use std::ops::ControlFlow;

fn run(name: &str) -> (Campaign, Vec<RunRow>, Vec<GroupSummary>) {
    let (c, _) = Campaign::resolve(name).unwrap();
    let rows = c
        .run(0..c.len(), quad_sim::batch::default_threads(), &|_| {
            ControlFlow::Continue(())
        })
        .unwrap();
    let summary = c.summarize(&rows);
    (c, rows, summary)
}

fn group<'a>(s: &'a [GroupSummary], controller: &str) -> &'a GroupSummary {
    s.iter().find(|g| g.controller == controller).unwrap()
}

#[test]
fn yaw180_over_1000_seeds_the_hybrid_never_jumps_and_settles_sooner() {
    let (c, rows, s) = run("yaw180_seeds");
    assert_eq!(rows.len(), 2000);
    let (base, hyb) = (group(&s, "baseline"), group(&s, "hybrid"));
    // hybrid: 1000 of 1000 within 10 deg from 2.5 s on, no jump in any run
    assert_eq!(hyb.success_rate, 1.0, "{:?}", hyb.failed);
    assert_eq!(hyb.jumps_max, 0);
    // baseline: switches in almost every run (model: 99.9 %, median 29 switches)
    assert!(base.jumped_share > 0.95, "{}", base.jumped_share);
    assert!(base.jumps_median >= 10.0, "{}", base.jumps_median);
    // settling: hybrid median 1.52 s vs baseline 1.70 s; its worst case beats the median
    assert!(hyb.settle_median_s < base.settle_median_s - 0.1);
    assert!(hyb.settle_max_s < base.settle_median_s);
    // chattering: the command's total variation (yaw dominated) is much lower
    assert!(hyb.total_variation_median < 0.7 * base.total_variation_median);
    // and the paired comparison: same seed, same noise; the hybrid is faster in most runs
    let n = c.seeds() as usize;
    let faster = (0..n)
        .filter(|&k| {
            rows[n + k].metrics.first_within_10deg_s.unwrap()
                < rows[k].metrics.first_within_10deg_s.unwrap()
        })
        .count();
    assert!(faster > n * 9 / 10, "{faster} of {n}");
}

#[test]
fn noise_sweep_the_hybrid_stays_robust_while_the_baseline_switches_more() {
    let (_, _, s) = run("noise_sweep");
    let at = |controller: &str, sigma: f64| {
        s.iter()
            .find(|g| {
                g.controller == controller && (g.setting.noise_level.unwrap() - sigma).abs() < 1e-9
            })
            .unwrap()
    };
    for i in 0..=10 {
        let sigma = 0.01 * f64::from(i);
        let (hyb, base) = (at("hybrid", sigma), at("baseline", sigma));
        // settled within 10 deg by 1.6 s (0.1 s after the noise-free 1.517 s): the hybrid
        // in every run while the noise bound sqrt(3) sigma stays below delta = 0.11
        // (model: 100 % up to 0.06, then 84.5, 58, 29.5, 16.5 %)
        if sigma <= 0.06 + 1e-9 {
            assert_eq!(hyb.success_rate, 1.0, "sigma {sigma}");
        }
        if sigma <= 0.05 + 1e-9 {
            assert_eq!(hyb.jumps_max, 0, "sigma {sigma}");
        }
        // the baseline lags from the smallest noise on (model: 40.5 % at 0.01, 0 from 0.05)
        if i >= 1 {
            assert!(
                base.success_rate <= 0.5,
                "sigma {sigma}: {}",
                base.success_rate
            );
            assert!(hyb.success_rate > base.success_rate, "sigma {sigma}");
            assert!(hyb.settle_median_s < base.settle_median_s, "sigma {sigma}");
        }
        // and switches more as the noise grows (mean 18 at 0.01 .. 54 at 0.1)
        if i >= 2 {
            let prev = at("baseline", sigma - 0.01);
            assert!(base.jumps_mean > prev.jumps_mean, "sigma {sigma}");
            assert!(hyb.jumps_mean < 0.25 * base.jumps_mean, "sigma {sigma}");
        }
    }
}

#[test]
fn delta_sweep_trades_jumps_for_unwinding_as_delta_passes_one() {
    let (_, _, s) = run("delta_sweep");
    let hybrid: Vec<&GroupSummary> = s.iter().filter(|g| g.controller == "hybrid").collect();
    assert_eq!(hybrid.len(), 13);
    let delta = |g: &GroupSummary| g.setting.delta.unwrap();
    for w in hybrid.windows(2) {
        // more hysteresis: fewer jumps, more runs that go the long way round
        assert!(
            w[1].long_way_share >= w[0].long_way_share,
            "{}",
            delta(w[1])
        );
        assert!(
            w[1].jumps_mean <= w[0].jumps_mean + 1e-12,
            "{}",
            delta(w[1])
        );
    }
    let small = hybrid[1]; // delta 0.1
    let large = hybrid[12]; // delta 1.2
    // delta >= 1: never a jump, and the runs that start with eta_e(0) < 0 go the long way
    // (model: 43.5 % of uniform initial attitudes; 0 % at delta <= 0.1)
    for g in hybrid.iter().filter(|g| delta(g) >= 1.0) {
        assert_eq!(g.jumps_max, 0);
        assert_eq!(g.long_way_share, large.long_way_share);
    }
    assert_eq!(small.long_way_share, 0.0);
    assert!(large.long_way_share > 0.35, "{}", large.long_way_share);
    // unwinding (path beyond the geodesic): p95 217 deg at 0.1, 447 deg above 1
    assert!(large.unwinding_p95_deg > 1.5 * small.unwinding_p95_deg);
    // delta = 0 is the discontinuous law: as many switches as the baseline
    let base = group(&s, "baseline");
    assert_eq!(hybrid[0].jumps_mean, base.jumps_mean);
    assert!(hybrid[0].jumps_mean > small.jumps_mean);
    // everyone still converges within 5 s
    assert!(s.iter().all(|g| g.success_rate == 1.0));
}

#[test]
fn uniform_initial_attitudes_only_the_continuous_cascade_unwinds() {
    let (_, rows, s) = run("uniform_so3");
    let (base, hyb, cont) = (
        group(&s, "baseline"),
        group(&s, "hybrid"),
        group(&s, "continuous"),
    );
    for g in [base, hyb, cont] {
        assert_eq!(g.success_rate, 1.0, "{}", g.controller);
    }
    assert_eq!(hyb.long_way_share, 0.0);
    assert_eq!(base.long_way_share, 0.0);
    // half of uniform quaternions have eta_e(0) < 0, less the 5.5 % within 10 deg of
    // 180 deg (those rise by less than 10 deg): 44.5 % expected (model: 42.6 %, 500 runs,
    // standard error 2.2 %)
    assert!(
        (0.35..0.55).contains(&cont.long_way_share),
        "{}",
        cont.long_way_share
    );
    // the hybrid jumps at most once (at the start, when eta_e(0) < -delta)
    assert!(hyb.jumps_max <= 1);
    let hybrid_rows = rows.iter().filter(|r| r.controller == "hybrid");
    for r in hybrid_rows {
        if r.initial_q_e[0] < -0.2 {
            assert_eq!(r.metrics.jumps, 1, "run {}", r.run);
        }
    }
}

#[test]
fn adversarial_noise_traps_the_baseline_from_near_180_deg_but_not_the_hybrid() {
    let (_, rows, s) = run("adversarial_band");
    let (base, hyb) = (group(&s, "baseline"), group(&s, "hybrid"));
    // hybrid (delta 0.11 > alpha 0.1): every run converges, no jump
    assert_eq!(hyb.success_rate, 1.0, "{:?}", hyb.failed);
    assert_eq!(hyb.jumps_max, 0);
    // baseline: trapped in 40.2 % of runs (model); the adversary acts for errors above
    // 2 acos(alpha) = 168.5 deg, 38 % of a uniform 150-180 deg band, and the baseline is
    // trapped exactly when it starts there (model: every one of the 201, none below)
    let trapped = 1.0 - base.success_rate;
    assert!((0.30..0.50).contains(&trapped), "{trapped}");
    let edge = 2.0 * 0.1_f64.acos().to_degrees();
    for r in rows.iter().filter(|r| r.controller == "baseline") {
        if r.success {
            assert!(r.initial_error_deg < edge + 0.5, "run {} escaped", r.run);
            continue;
        }
        assert!(r.initial_error_deg > edge - 0.5, "run {}", r.run);
        assert!(
            r.metrics.final_att_err_deg > 170.0,
            "run {}: held near 180",
            r.run
        );
    }
}
