//! The bundled campaigns (scenarios/campaigns/), run in full, and what they claim: the
//! thesis' robustness results as statistics over seeds and initial attitudes. The figures in
//! the comments are what this model gives (also in the issue note); the asserted bounds are
//! the claims, with margins for sampling, not fits.

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use quad_sim::experiment::campaign::{Campaign, GroupSummary, RunRow};
use std::ops::ControlFlow;

fn run(name: &str) -> (Campaign, Vec<RunRow>, Vec<GroupSummary>) {
    let (c, _) = Campaign::resolve(name).unwrap();
    let rows = c
        .run(0..c.len(), quad_sim::sim::batch::default_threads(), &|_| {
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
    // baseline: switches in almost every run (identified model: 99.3 %, median 9 switches;
    // the physical stand-in: 100 %, median 29: the faster yaw leaves the noise band sooner)
    assert!(base.jumped_share > 0.95, "{}", base.jumped_share);
    assert!(base.jumps_median >= 5.0, "{}", base.jumps_median);
    // settling: hybrid median 1.117 s vs baseline 1.147 s (stand-in: 1.520 vs 1.701 s); the
    // hybrid's worst case (1.140 s) still beats the baseline's median
    assert!(hyb.settle_median_s < base.settle_median_s - 0.015);
    assert!(hyb.settle_max_s < base.settle_median_s);
    // chattering: the yaw moment's total variation, median 34.4 vs 49.5 (stand-in: 30.6 vs
    // 85.6); over all three axes the two are close (165.5 vs 181.1: roll and pitch carry the
    // same noise for both laws)
    let yaw_tv = |controller: &str| {
        hybrid_tests::median(
            rows.iter()
                .filter(|r| r.controller == controller)
                .map(|r| r.metrics.moment_total_variation[2])
                .collect(),
        )
    };
    assert!(yaw_tv("hybrid") < 0.8 * yaw_tv("baseline"));
    assert!(hyb.total_variation_median < base.total_variation_median);
    // effort: the baseline spends twice the hybrid's (median 0.0889 vs 0.0438 u^2 s)
    assert!(hyb.effort_median < 0.6 * base.effort_median);
    // and the paired comparison: same seed, same noise; the hybrid is faster in most runs
    let n = c.seeds() as usize;
    let faster = (0..n)
        .filter(|&k| {
            rows[n + k].metrics.first_within_10deg_s.unwrap()
                < rows[k].metrics.first_within_10deg_s.unwrap()
        })
        .count();
    // (979 of 1000 on the identified model; 1000 on the stand-in)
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
        // settled within 10 deg by 1.214 s (0.1 s after the noise-free 1.114 s): the hybrid
        // in every run up to sigma 0.07 (then 98, 92.5, 84.5 %); no jump while the noise
        // bound sqrt(3) sigma stays below delta = 0.11
        if sigma <= 0.07 + 1e-9 {
            assert_eq!(hyb.success_rate, 1.0, "sigma {sigma}");
        }
        if sigma <= 0.05 + 1e-9 {
            assert_eq!(hyb.jumps_max, 0, "sigma {sigma}");
        }
        // the baseline lags more as the noise grows (identified model: 100, 99, 94.5, 91,
        // 89, 84, 80, 71, 64.5, 60 % from 0.01 to 0.1; median settling 11 to 92 ms behind
        // the noise-free response. On the stand-in: 40.5 % at 0.01 and 0 from 0.05 with a
        // 1.6 s criterion, 0.1 to 0.36 s behind)
        if i >= 1 {
            assert!(hyb.success_rate >= base.success_rate, "sigma {sigma}");
            assert!(hyb.settle_median_s < base.settle_median_s, "sigma {sigma}");
        }
        if i >= 3 {
            assert!(
                base.success_rate < hyb.success_rate,
                "sigma {sigma}: {}",
                base.success_rate
            );
            let prev = at("baseline", sigma - 0.01);
            assert!(base.success_rate <= prev.success_rate, "sigma {sigma}");
        }
        if i == 10 {
            assert!(base.success_rate < 0.75, "{}", base.success_rate);
        }
        // and switches more as the noise grows (mean 4.3 at 0.01 .. 20.8 at 0.1)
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
    // (model: 43.5 % of uniform initial attitudes; 0 % at delta = 0, 0.5 % at 0.1: one run
    // starting inside the hysteresis band, eta_e(0) = -0.090, rising by 10.3 deg)
    for g in hybrid.iter().filter(|g| delta(g) >= 1.0) {
        assert_eq!(g.jumps_max, 0);
        assert_eq!(g.long_way_share, large.long_way_share);
    }
    assert_eq!(hybrid[0].long_way_share, 0.0);
    assert!(small.long_way_share <= 0.01, "{}", small.long_way_share);
    assert!(large.long_way_share > 0.35, "{}", large.long_way_share);
    // unwinding (path beyond the geodesic): p95 73 deg at 0.1, 267 deg above 1 (stand-in:
    // 221 and 447 deg: its slower rate loop overshoots more)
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
    assert_eq!(base.long_way_share, 0.0);
    // The hybrid goes the long way only from inside its hysteresis band (eta_e(0) > -delta:
    // it keeps h = +1 by design), so its error rises by at most 2 asin(delta) = 12.6 deg plus
    // overshoot (model: 2 runs of 500, rises of 10.3 and 10.0 deg; none on the stand-in)
    assert!(hyb.long_way_share <= 0.01, "{}", hyb.long_way_share);
    for r in rows.iter().filter(|r| r.controller == "hybrid") {
        if r.metrics.error_rise_deg > 10.0 {
            assert!(r.initial_q_e[0] > -0.11, "run {}", r.run);
            assert!(r.metrics.error_rise_deg < 2.0 * 0.11f64.asin().to_degrees() + 1.0);
        }
    }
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
