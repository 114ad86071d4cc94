//! Campaigns: the same numbers whatever the threads and shards, every run replayable alone,
//! the draws distributed as documented, statistics equal to hand-computed values, and bad
//! files named precisely.

#![allow(clippy::unwrap_used, clippy::panic)] // tests: a failed unwrap is a failed test

use quad_sim::experiment::campaign::{Campaign, RunRow, merge, quantile};
use quad_sim::{Scenario, ScenarioError, run};
use std::ops::ControlFlow;
use std::sync::atomic::AtomicBool;

fn go(_: &RunRow) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

/// A small campaign on the yaw-180 scenario, 1 s long.
fn small(extra: &str) -> Campaign {
    let text = format!(
        r#"
name = "small"
scenario = "yaw180_noise"
seeds = 6
first_seed = 40
{extra}
[overrides]
duration_s = 1.0
"#
    );
    Campaign::from_toml_named(&text, "small.toml", None).unwrap()
}

fn err(text: &str) -> String {
    match Campaign::from_toml_named(text, "c.toml", None) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_same_numbers_whatever_the_thread_count() {
    let c = small("delta = [0.0, 0.3]\n[initial_attitude]\nkind = \"uniform\"");
    // hybrid at 2 deltas, baseline once: 3 groups
    assert_eq!(c.groups.len(), 3);
    assert_eq!(c.len(), 18);
    let one = c.run(0..c.len(), 1, &go).unwrap();
    for threads in [2, 3, 8] {
        assert_eq!(c.run(0..c.len(), threads, &go).unwrap(), one, "{threads}");
    }
    for (i, r) in one.iter().enumerate() {
        assert_eq!(r.run, i as u64);
        assert_eq!(c.run_key(r.run), Some((r.group as usize, r.seed)));
    }
}

#[test]
fn shards_merged_are_the_whole_campaign() {
    let c = small("[noise]\nlevel = [0.0, 0.05]");
    let whole = c.run(0..c.len(), 2, &go).unwrap();
    for n in [1, 4, 7, 100] {
        let shards = c.shards(n);
        assert_eq!(shards.len() as u64, n.min(c.len()));
        assert_eq!(shards.first().unwrap().start, 0);
        assert_eq!(shards.last().unwrap().end, c.len());
        // in reverse order: merge sorts
        let parts: Vec<Vec<RunRow>> = shards
            .iter()
            .rev()
            .map(|r| c.run(r.clone(), 1, &go).unwrap())
            .collect();
        assert_eq!(merge(&c, parts).unwrap(), whole, "{n} shards");
    }
    let mut missing = whole.clone();
    missing.remove(3);
    let e = merge(&c, vec![missing]).unwrap_err().to_string();
    assert!(e.contains("run 3 is missing"), "{e}");
    let mut twice = whole.clone();
    twice[4] = whole[3].clone();
    let e = merge(&c, vec![twice]).unwrap_err().to_string();
    assert!(e.contains("run 3 is there twice"), "{e}");
}

#[test]
fn every_run_replays_alone_from_its_scenario_file() {
    let c = small(
        "delta = [0.05, 1.1]\n[initial_attitude]\nkind = \"error_band\"\nmin_error_deg = 150\nmax_error_deg = 210\n[initial_rate]\nnorm_rad_s = [0.0, 1.5]",
    );
    let stop = AtomicBool::new(false);
    for id in (0..c.len()).step_by(5) {
        let row = c.run_one(id, &stop).unwrap();
        let text = c.scenario(id).unwrap().to_toml();
        let alone = Scenario::from_toml(&text).unwrap();
        assert_eq!(alone.controllers.len(), 1);
        assert_eq!(alone.seed(), row.seed);
        let mut m = run(&alone, 0).unwrap().metrics;
        m.jump_times_s.clear();
        assert_eq!(m, row.metrics, "run {id}");
        assert_eq!(alone.controllers[0].label, row.controller);
    }
}

#[test]
fn the_self_contained_text_reproduces_the_campaign() {
    let c = small(
        "controllers = [\"hybrid\"]\n[noise]\nkind = [\"gaussian\", \"adversarial\"]\nlevel = 0.04",
    );
    let again = Campaign::from_toml_named(&c.to_toml(), "again.toml", None).unwrap();
    assert_eq!(again.groups, c.groups);
    assert_eq!(
        again.run(0..again.len(), 2, &go).unwrap(),
        c.run(0..c.len(), 2, &go).unwrap()
    );
    // the scenario is inline: no file or bundled name needed
    assert!(!c.to_toml().contains("scenario = \"yaw180_noise\""));
}

#[test]
fn the_draws_follow_their_distributions() {
    let text = |kind: &str| {
        format!(
            "name = \"d\"\nscenario = \"yaw180_noise\"\nseeds = 4000\ncontrollers = [\"hybrid\"]\n[initial_attitude]\n{kind}\n[initial_rate]\nnorm_rad_s = 2.0"
        )
    };
    let q_e0 = |c: &Campaign, id: u64| {
        let s = c.scenario(id).unwrap();
        let q_d0 = quad_sim::sim::engine::initial_attitude_setpoint(&s);
        (q_d0.inverse() * s.initial.q, s.initial.omega)
    };
    // uniform on S^3: E[w] = 0, E[w^2] = 1/4; the physical angle has CDF (t - sin t) / pi
    let c = Campaign::from_toml_named(&text("kind = \"uniform\""), "u", None).unwrap();
    let n = c.len() as f64;
    let (mut w1, mut w2, mut below_90, mut rate_mean) = (0.0, 0.0, 0.0, [0.0; 3]);
    for id in 0..c.len() {
        let (q, omega) = q_e0(&c, id);
        w1 += q.w / n;
        w2 += q.w * q.w / n;
        let physical = 2.0 * q.imag().norm().atan2(q.w.abs());
        if physical < std::f64::consts::FRAC_PI_2 {
            below_90 += 1.0 / n;
        }
        assert!((omega.norm() - 2.0).abs() < 1e-12);
        for a in 0..3 {
            rate_mean[a] += omega[a] / n;
        }
    }
    // 4000 draws: standard errors 0.008 (w), 0.003 (w^2), 0.006 (share), 0.018 (rate)
    assert!(w1.abs() < 0.04, "{w1}");
    assert!((w2 - 0.25).abs() < 0.015, "{w2}");
    let p90 = (std::f64::consts::FRAC_PI_2 - 1.0) / std::f64::consts::PI; // 0.1817
    assert!((below_90 - p90).abs() < 0.03, "{below_90} vs {p90}");
    assert!(rate_mean.iter().all(|m| m.abs() < 0.1), "{rate_mean:?}");
    // the same seed starts the same way in every group
    let two = small("delta = [0.1, 0.2]\n[initial_attitude]\nkind = \"uniform\"");
    assert_eq!(q_e0(&two, 0), q_e0(&two, two.seeds()));
    // error band: angles (of the representative, up to 360 deg) inside the band
    let c = Campaign::from_toml_named(
        &text("kind = \"error_band\"\nmin_error_deg = 150\nmax_error_deg = 200"),
        "b",
        None,
    )
    .unwrap();
    let mut above_180 = 0.0;
    for id in 0..c.len() {
        let (q, _) = q_e0(&c, id);
        let angle = 2.0 * q.imag().norm().atan2(q.w).to_degrees();
        assert!((150.0 - 1e-9..=200.0 + 1e-9).contains(&angle), "{angle}");
        if angle > 180.0 {
            above_180 += 1.0 / n;
        }
    }
    assert!((above_180 - 0.4).abs() < 0.04, "{above_180}"); // 20 of 50 deg
    // a row's initial_error_deg is that representative angle (above 180: eta_e(0) < 0)
    let stop = AtomicBool::new(false);
    let one = Campaign::from_toml_named(
        &text("kind = \"error_band\"\nmin_error_deg = 200\nmax_error_deg = 200")
            .replace("seeds = 4000", "seeds = 1"),
        "one",
        None,
    )
    .unwrap();
    let row = one.run_one(0, &stop).unwrap();
    assert!(
        (row.initial_error_deg - 200.0).abs() < 1e-9,
        "{}",
        row.initial_error_deg
    );
    assert!(row.initial_q_e[0] < 0.0);
    // yaw grid: exactly a rotation about body z, one group per angle
    let c = Campaign::from_toml_named(
        &text("kind = \"yaw_grid\"\nyaw_error_deg = { from = 90, to = 270, count = 3 }"),
        "y",
        None,
    )
    .unwrap();
    assert_eq!(c.groups.len(), 3);
    for (g, yaw) in [90.0_f64, 180.0, 270.0].iter().enumerate() {
        let (q, _) = q_e0(&c, g as u64 * c.seeds());
        let half = yaw.to_radians() / 2.0;
        assert!((q.w - half.cos()).abs() < 1e-12 && (q.k - half.sin()).abs() < 1e-12);
        assert!(q.i.abs() < 1e-12 && q.j.abs() < 1e-12);
    }
}

#[test]
fn quantiles_interpolate_like_numpy() {
    assert_eq!(quantile(&mut [3.0, 1.0, 4.0, 2.0], 0.5), 2.5);
    // sorted [1, 2, 3, 4]: position 0.95 * 3 = 2.85 -> 3 + 0.85 * (4 - 3)
    assert!((quantile(&mut [3.0, 1.0, 4.0, 2.0], 0.95) - 3.85).abs() < 1e-12);
    assert_eq!(quantile(&mut [5.0], 0.95), 5.0);
    let inf = f64::INFINITY;
    assert_eq!(quantile(&mut [1.0, inf, 2.0], 0.5), 2.0); // exactly the middle one
    assert_eq!(quantile(&mut [1.0, inf, 2.0], 0.95), inf); // needs the unsettled run
    assert_eq!(quantile(&mut [1.0, inf, 2.0], 1.0), inf);
    assert!(quantile(&mut [], 0.5).is_nan());
}

#[test]
fn the_summary_equals_hand_computed_statistics() {
    // One group (the hybrid), four seeds; metrics set by hand.
    let c = Campaign::from_toml_named(
        "name = \"h\"\nscenario = \"yaw180_noise\"\nseeds = 4\ncontrollers = [\"hybrid\"]\n[success]\nwithin_deg = 10\nby_s = 1.5",
        "h.toml",
        None,
    )
    .unwrap();
    let stop = AtomicBool::new(false);
    let template = c.run_one(0, &stop).unwrap();
    let settle = [Some(0.5), Some(1.0), None, Some(2.0)];
    let jumps = [0, 2, 5, 1];
    let unwinding = [10.0, 20.0, 30.0, 40.0];
    let final_err = [1.0, 3.0, 90.0, 2.0];
    let signs = [[1, 2, 3], [0, 0, 4], [10, 0, 0], [2, 2, 2]]; // sums 6, 4, 10, 6
    let rows: Vec<RunRow> = (0..4)
        .map(|i| {
            let mut r = template.clone();
            r.run = i as u64;
            r.seed = 100 + i as u64;
            r.metrics.settle_time_10deg_s = settle[i];
            r.metrics.jumps = jumps[i];
            r.metrics.unwinding_deg = unwinding[i];
            r.metrics.error_rise_deg = [0.0, 12.0, 3.0, 50.0][i];
            r.metrics.final_att_err_deg = final_err[i];
            r.metrics.moment_sign_changes = signs[i];
            r.metrics.effort = [1.0, 2.0, 3.0, 4.0][i];
            r.success = c.success.holds(true, &r.metrics);
            r
        })
        .collect();
    let s = &c.summarize(&rows)[0];
    assert_eq!((s.runs, s.successes), (4, 2)); // settled by 1.5 s: 0.5 and 1.0
    assert_eq!(s.success_rate, 0.5);
    // settle times sorted [0.5, 1.0, 2.0, inf]: median 1.5; p95 and max need the inf
    assert_eq!(s.settle_median_s, 1.5);
    assert_eq!(s.settle_p95_s, f64::INFINITY);
    assert_eq!(s.settle_max_s, f64::INFINITY);
    assert_eq!(
        (s.final_err_max_deg, s.worst_run, s.worst_seed),
        (90.0, 2, 102)
    );
    // jumps [0, 2, 5, 1]: mean 2, median 1.5, max 5, 3 of 4 jumped
    assert_eq!((s.jumps_mean, s.jumps_median, s.jumps_max), (2.0, 1.5, 5));
    assert_eq!(s.jumped_share, 0.75);
    assert_eq!(s.sign_changes_median, 6.0); // [4, 6, 6, 10]
    assert_eq!(s.effort_median, 2.5);
    // unwinding [10, 20, 30, 40]: median 25, p95 30 + 0.85 * 10
    assert_eq!(s.unwinding_median_deg, 25.0);
    assert!((s.unwinding_p95_deg - 38.5).abs() < 1e-12);
    assert_eq!(s.unwinding_max_deg, 40.0);
    assert_eq!(s.long_way_share, 0.5); // rises 12 and 50 above 10 deg
    assert_eq!(s.failed, vec![(2, 102), (3, 103)]);
}

#[test]
fn bad_campaigns_name_the_field() {
    let base = "name = \"c\"\nscenario = \"yaw180_noise\"\nseeds = 4\n";
    let with = |extra: &str| format!("{base}{extra}");
    for (text, expect) in [
        (
            with("delta = -1.0"),
            "c.toml: delta[0]: must be >= 0 (got -1)",
        ),
        (with("delta = [0.1, nan]"), "delta[1]: must be finite"),
        (
            with("[success]\nwithin_deg = 7"),
            "success.within_deg: must be 5 or 10",
        ),
        (
            with("[success]\nby_s = 9"),
            "success.by_s: must be in [0, duration_s = 3]",
        ),
        (with("colour = 1"), "unknown field `colour`"),
        (
            with("delta = { from = 0, to = 1, count = 0 }"),
            "delta.count: must be >= 1",
        ),
        (
            with("delta = \"big\""),
            "delta: a number, a list of numbers, or { from",
        ),
        (
            with("controllers = [\"pid\"]"),
            "controllers: pid: no such controller",
        ),
        (
            with("controllers = [\"baseline\"]\ndelta = 0.2"),
            "delta: none of the campaign's controllers has a delta",
        ),
        (
            with(
                "[initial_attitude]\nkind = \"error_band\"\nmin_error_deg = 170\nmax_error_deg = 150",
            ),
            "initial_attitude.max_error_deg: must be >= min_error_deg",
        ),
        (
            with("[initial_attitude]\nkind = \"uniform\"\nmin_error_deg = 1"),
            "initial_attitude.min_error_deg: not a parameter of this kind",
        ),
        (
            with("[noise]\nkind = \"adversarial\"\nlevel = 2.0"),
            "noise.level: an adversarial alpha must be <= 1",
        ),
        (
            with("[initial_rate]\nnorm_rad_s = -1"),
            "initial_rate.norm_rad_s[0]: must be >= 0",
        ),
        (
            with("[overrides]\nduration_s = -2.0"),
            "overrides.duration_s: must be > 0",
        ),
        (
            "name = \"c\"\nscenario = \"nope\"\nseeds = 4".to_string(),
            "c.toml: scenario: `nope`: no such file and no bundled scenario",
        ),
        (
            with("seeds = 0").replace("seeds = 4\n", ""),
            "seeds: must be >= 1",
        ),
        (with("controllers = []"), "controllers: must not be empty"),
        (
            with("controllers = [\"hybrid\", \"hybrid\"]"),
            "controllers[1]: `hybrid` is listed twice",
        ),
        (
            with("[noise]\nkind = \"none\"\nlevel = [0.1, 0.2]"),
            "noise.level: noise kind \"none\" takes no level",
        ),
        (
            base.replace("\"c\"", "\"../up\""),
            "name: must be 1 to 200 letters, digits",
        ),
        (
            base.replace("\"c\"", "\"\""),
            "name: must be 1 to 200 letters, digits",
        ),
        (
            with(
                "delta = { from = 0, to = 1, count = 100000 }\n[noise]\nlevel = { from = 0, to = 0.1, count = 100000 }",
            ),
            "the sweeps make more than 100000",
        ),
        (
            with("delta = { from = 0, to = 1, count = 5000 }")
                .replace("seeds = 4", "seeds = 10000"),
            "runs: at most 10000000 per campaign",
        ),
    ] {
        let e = err(&text);
        assert!(e.contains(expect), "{e}\n  expected: {expect}");
        assert!(!e.contains('\n'), "one line: {e}");
    }
    // the last seed may be u64::MAX
    let last = format!("{base}first_seed = {}\n", u64::MAX).replace("seeds = 4", "seeds = 1");
    let c = Campaign::from_toml_named(&last, "c.toml", None).unwrap();
    assert_eq!(c.run_key(c.len() - 1).unwrap().1, u64::MAX);
    let e = err("name = \"c\"\nscenario = \"yaw180_noise\"\nseeds = 4\nseeds = 5");
    assert!(e.contains("line 4"), "{e}");
    assert!(matches!(
        Campaign::resolve("no_such_campaign"),
        Err(ScenarioError::NotFound { .. })
    ));
}

#[test]
fn a_campaign_file_finds_its_scenario_beside_it() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = quad_sim::experiment::bundled::find("yaw180_noise")
        .unwrap()
        .replace("name = \"yaw180_noise\"", "name = \"mine\"");
    std::fs::write(dir.path().join("mine.toml"), scenario).unwrap();
    let path = dir.path().join("c.toml");
    std::fs::write(&path, "name = \"c\"\nscenario = \"mine.toml\"\nseeds = 2\n").unwrap();
    let c = Campaign::load(&path).unwrap();
    assert_eq!(c.base.file.name, "mine");
    assert!(c.scenario_source.ends_with("mine.toml"));
}
