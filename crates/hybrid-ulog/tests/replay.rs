//! `hybrid_ulog::replay` on the four shared PX4 logs (semantics detected per version, the
//! agreement with PX4's logged rate setpoints as measured, with a margin), on the two
//! synthetic logs with a yaw error near 180 deg (the hybrid's differences), and on logs
//! built here to check the in-flight parameter changes, the estimator-reset rotation, the
//! mode filter and the errors.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hybrid_core::nalgebra::{Quaternion, UnitQuaternion, Vector3};
use hybrid_core::{AttitudeConfig, AttitudeLaw, AttitudeSetpoint, SamplePeriod, SignRule};
use hybrid_ulog::replay::{REPLAY_TOPICS, Replay, ReplayError, ReplayOptions, Semantics, replay};
use hybrid_ulog::writer::{FieldType, UlogWriter};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn replay_file(name: &str) -> Replay {
    let log = hybrid_ulog::read(&data(name), REPLAY_TOPICS).unwrap();
    replay(&log, &ReplayOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn within(r: &Replay) -> [f64; 3] {
    r.agreement.map(|a| a.within_tolerance)
}

fn fresh_within(r: &Replay) -> [f64; 3] {
    r.fresh_agreement
        .expect("fresh samples")
        .map(|a| a.within_tolerance)
}

fn at_least(name: &str, got: [f64; 3], want: [f64; 3]) {
    for i in 0..3 {
        assert!(got[i] >= want[i], "{name} axis {i}: {got:?} < {want:?}");
    }
}

/// Measured 2026-12-17: every sample 98.9 / 99.0 / 99.2 % within 1e-3 rad/s, fresh
/// (1591) 99.2 / 99.4 / 99.4 %, medians 6e-8 rad/s: the legacy law, reproduced.
#[test]
fn the_2016_log_follows_the_legacy_rotation_matrix_law() {
    let r = replay_file("sample.ulg");
    assert_eq!(r.semantics, Semantics::LegacyDcm);
    assert_eq!(r.detected.reason, "no ver_sw_release; no MC_YAW_WEIGHT");
    assert_eq!(r.samples.len(), 6448);
    at_least("sample.ulg", within(&r), [0.98; 3]);
    assert!(r.fresh_samples >= 1500, "{}", r.fresh_samples);
    at_least("sample.ulg fresh", fresh_within(&r), [0.99; 3]);
    assert!(r.agreement.iter().all(|a| a.median < 1e-6));
    // The quaternion law (our baseline, w = 1) does not reproduce this firmware: the
    // detection matters.
    let ours = r
        .samples
        .iter()
        .filter(|s| (s.baseline[0] - s.logged[0]).abs() <= 1e-3)
        .count() as f64
        / r.samples.len() as f64;
    assert!(ours < 0.05, "baseline reproduces roll on {ours}");
}

/// Measured: every sample 31.8 / 51.8 / 100 % (the loop runs at gyro rate, the attitude
/// is logged every ~32 ms), the 19 fresh samples 100 % (medians 1.5e-8, 3e-8, 2.4e-7).
#[test]
fn the_v1_6_log_matches_the_legacy_law_where_its_inputs_were_logged() {
    let r = replay_file("sample_appended_multiple.ulg");
    assert_eq!(r.px4_version.as_deref(), Some("v1.6.0"));
    assert_eq!(r.semantics, Semantics::LegacyDcm);
    assert_eq!(r.fresh_samples, 19);
    at_least("v1.6 fresh", fresh_within(&r), [1.0; 3]);
    at_least("v1.6", within(&r), [0.25, 0.45, 0.99]);
}

/// Measured: every sample 88.4 / 75.2 / 34.2 % (the setpoint is logged at ~10 Hz while
/// Stabilized regenerates it every tick), the 44 fresh samples 100 % (medians <= 3e-8).
#[test]
fn the_v1_11_log_matches_the_quaternion_law_where_its_setpoint_was_logged() {
    let r = replay_file("sample_log_small.ulg");
    assert_eq!(r.px4_version.as_deref(), Some("v1.11.2"));
    assert_eq!(r.semantics, Semantics::QuaternionV1_11);
    assert_eq!(r.samples.len(), 319);
    assert_eq!(r.fresh_samples, 44);
    at_least("v1.11 fresh", fresh_within(&r), [1.0; 3]);
    assert!(r.fresh_agreement.unwrap().iter().all(|a| a.max < 1e-6));
    at_least("v1.11", within(&r), [0.85, 0.70, 0.30]);
    // The attitude that produced each setpoint is logged: 0.54 ms before it.
    assert!(r.attitude_age_ms.1 < 1.0, "{:?}", r.attitude_age_ms);
    assert_eq!(r.replayed_equals_baseline(), r.samples.len());
}

/// Measured: 75.3 / 72.2 / 97.9 % within 1e-3, medians 5.0e-4 / 5.1e-4 / 1.8e-4 rad/s; no
/// fresh sample (SITL logs the attitude every 48 ms, the loop ran at 250 Hz).
#[test]
fn the_v1_15_log_agrees_approximately_as_its_inputs_are_subsampled() {
    let r = replay_file("sample_px4_events.ulg");
    assert_eq!(r.px4_version.as_deref(), Some("v1.15.0"));
    assert_eq!(r.semantics, Semantics::Quaternion);
    assert_eq!(r.fresh_samples, 0);
    assert!(r.fresh_agreement.is_none());
    at_least("v1.15", within(&r), [0.70, 0.68, 0.95]);
    assert!(r.agreement.iter().all(|a| a.median < 1e-3));
    // Two estimator resets in the log; none of the flight comes near 180 deg.
    assert!(r.hybrid.max_error_deg < 5.0);
    assert_eq!(r.hybrid.samples_sign_differs, 0);
}

trait Same {
    fn replayed_equals_baseline(&self) -> usize;
}

impl Same for Replay {
    fn replayed_equals_baseline(&self) -> usize {
        self.samples
            .iter()
            .filter(|s| s.replayed == s.baseline)
            .count()
    }
}

/// The baseline's flight of `yaw180_noise` as PX4 v1.15 would log it: the replay
/// reproduces the simulated controller to f32 precision; the hybrid keeps its sign where
/// the baseline's chatters in the first 50 ms.
#[test]
fn a_simulated_yaw_flip_replays_exactly_and_shows_the_baseline_chattering() {
    let r = replay_file("synthetic_yaw180.ulg");
    assert_eq!(r.semantics, Semantics::Quaternion);
    assert_eq!(r.samples.len(), 750);
    assert!(
        r.agreement.iter().all(|a| a.max < 1e-5),
        "{:?}",
        r.agreement
    );
    let h = &r.hybrid;
    assert!(h.max_error_deg > 179.0);
    assert_eq!(h.hybrid_jumps, 0);
    assert!(h.baseline_sign_changes >= 4, "{}", h.baseline_sign_changes);
    assert!(h.samples_sign_differs >= 2, "{}", h.samples_sign_differs);
    let (first, last) = h.sign_differs_span_s.unwrap();
    assert!(first >= 1.0 && last < 1.2, "{first} {last}");
    // Where the signs differ the yaw rate setpoints point opposite ways.
    for s in r.samples.iter().filter(|s| s.hybrid_h != s.baseline_sign) {
        assert!(s.hybrid[2] * s.baseline[2] < 0.0, "{s:?}");
    }
}

/// The baseline's flight under the adversarial noise (held near 180 deg for 5 s): its sign
/// flips on almost every tick, the hybrid's never does.
#[test]
fn under_adversarial_noise_the_baseline_flips_every_tick_and_the_hybrid_holds() {
    let r = replay_file("synthetic_adversarial.ulg");
    assert_eq!(r.samples.len(), 1250);
    assert!(
        r.agreement.iter().all(|a| a.max < 1e-5),
        "{:?}",
        r.agreement
    );
    let h = &r.hybrid;
    assert_eq!(h.hybrid_jumps, 0);
    assert!(
        h.baseline_sign_changes > 1200,
        "{}",
        h.baseline_sign_changes
    );
    assert!(
        (550..700).contains(&h.samples_sign_differs),
        "{}",
        h.samples_sign_differs
    );
    assert!(h.rate_difference[2].max > 10.0);
    // With a larger delta nothing changes (eta_e stays within +-0.11); with delta 0 the
    // hybrid is the discontinuous law: it follows the baseline's sign exactly.
    let log = hybrid_ulog::read(&data("synthetic_adversarial.ulg"), REPLAY_TOPICS).unwrap();
    let zero = replay(
        &log,
        &ReplayOptions {
            delta: 0.0,
            ..ReplayOptions::default()
        },
    )
    .unwrap();
    assert_eq!(zero.hybrid.samples_sign_differs, 0);
}

// ---------------------------------------------------------------------------------------
// Logs built here.

const GAINS: [(&str, f32); 7] = [
    ("MC_ROLL_P", 6.5),
    ("MC_PITCH_P", 6.5),
    ("MC_YAW_P", 2.8),
    ("MC_YAW_WEIGHT", 0.4),
    ("MC_ROLLRATE_MAX", 220.0),
    ("MC_PITCHRATE_MAX", 220.0),
    ("MC_YAWRATE_MAX", 200.0),
];

fn yaw(deg: f64) -> [f64; 4] {
    let h = deg.to_radians() / 2.0;
    [h.cos(), 0.0, 0.0, h.sin()]
}

fn unit(q: [f64; 4]) -> UnitQuaternion<f32> {
    UnitQuaternion::try_new(
        Quaternion::new(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32),
        0.0,
    )
    .unwrap()
}

fn law(yaw_p: f32) -> AttitudeLaw<f32> {
    let deg = |d: f32| d.to_radians();
    AttitudeLaw::new(
        AttitudeConfig {
            kp: Vector3::new(6.5, 6.5, yaw_p),
            yaw_weight: 0.4,
            rate_limit: Vector3::new(deg(220.0), deg(220.0), deg(200.0)),
            sign_rule: SignRule::Px4Canonical,
        },
        SamplePeriod::new(0.004).unwrap(),
    )
    .unwrap()
}

fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let p = Quaternion::new(a[0], a[1], a[2], a[3]) * Quaternion::new(b[0], b[1], b[2], b[3]);
    [p.w, p.i, p.j, p.k]
}

struct Built {
    path: PathBuf,
}

impl Drop for Built {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// A v1.15 log of 40 ticks at 250 Hz: the attitude yaws from 0 to 39 deg, the setpoint
/// stays at 60 deg; `MC_YAW_P` changes from 2.8 to 4.0 after tick 19; an estimator reset
/// at tick 30 turns the attitude by 10 deg (its `delta_q_reset`) before the next setpoint
/// is published; attitude control is off for ticks 35-39. PX4's rates are made with
/// hybrid-core's law as PX4 would run it (the setpoint turned by the reset).
fn built_log(test: &str, with_rates: bool) -> Built {
    let path = std::env::temp_dir().join(format!(
        "hybrid-ulog-replay-{test}-{}.ulg",
        std::process::id()
    ));
    let mut w = UlogWriter::new(0);
    w.info_u32("ver_sw_release", 0x010F_00FF);
    for (name, value) in GAINS {
        w.parameter_f32(name, value);
    }
    use FieldType::{Bool, F32, U8};
    w.format(
        "vehicle_attitude",
        &[
            (F32, "q", 4),
            (F32, "delta_q_reset", 4),
            (U8, "quat_reset_counter", 1),
        ],
    )
    .unwrap();
    w.format(
        "vehicle_attitude_setpoint",
        &[(F32, "q_d", 4), (F32, "yaw_sp_move_rate", 1)],
    )
    .unwrap();
    w.format(
        "vehicle_rates_setpoint",
        &[(F32, "roll", 1), (F32, "pitch", 1), (F32, "yaw", 1)],
    )
    .unwrap();
    w.format(
        "vehicle_control_mode",
        &[(Bool, "flag_control_attitude_enabled", 1)],
    )
    .unwrap();
    let mode = w.subscribe("vehicle_control_mode", 0).unwrap();
    let att = w.subscribe("vehicle_attitude", 0).unwrap();
    let sp = w.subscribe("vehicle_attitude_setpoint", 0).unwrap();
    let rates = with_rates.then(|| w.subscribe("vehicle_rates_setpoint", 0).unwrap());
    let mut px4 = law(2.8);
    let reset = yaw(10.0);
    let t0 = 1_000_000u64;
    w.data(mode, t0, &[1.0]).unwrap();
    w.data(sp, t0, &[yaw(60.0)[0], 0.0, 0.0, yaw(60.0)[3], 0.0])
        .unwrap();
    for k in 0..40u64 {
        let t = t0 + 100 + 4000 * k;
        if k == 20 {
            w.parameter_change_f32("MC_YAW_P", 4.0);
            px4 = law(4.0);
        }
        if k == 35 {
            w.data(mode, t - 50, &[0.0]).unwrap();
        }
        let after_reset = k >= 30;
        let mut q = yaw(k as f64);
        if after_reset {
            q = quat_mul(reset, q);
        }
        let counter = if after_reset { 1.0 } else { 0.0 };
        let dq = if after_reset {
            reset
        } else {
            [1.0, 0.0, 0.0, 0.0]
        };
        w.data(
            att,
            t,
            &[q[0], q[1], q[2], q[3], dq[0], dq[1], dq[2], dq[3], counter],
        )
        .unwrap();
        // The setpoint held by PX4, turned by the reset.
        let q_d = if after_reset {
            quat_mul(reset, yaw(60.0))
        } else {
            yaw(60.0)
        };
        let out = px4.step(&unit(q), &AttitudeSetpoint::hold(unit(q_d)));
        if let Some(rates) = rates {
            let v = out.rate_sp_b;
            w.data(rates, t + 400, &[v.x.into(), v.y.into(), v.z.into()])
                .unwrap();
        }
    }
    w.write_file(&path).unwrap();
    Built { path }
}

#[test]
fn parameter_changes_resets_and_the_mode_are_applied_as_px4_does() {
    let built = built_log("applied", true);
    let log = hybrid_ulog::read(&built.path, REPLAY_TOPICS).unwrap();
    let r = replay(&log, &ReplayOptions::default()).unwrap();
    assert_eq!(r.rates_samples, 40);
    assert_eq!(r.skipped_inactive, 5, "attitude control off for 5 ticks");
    assert_eq!(r.samples.len(), 35);
    assert_eq!(r.parameter_changes, 1);
    for s in &r.samples {
        for i in 0..3 {
            assert!(
                (s.replayed[i] - s.logged[i]).abs() < 1e-6,
                "t {}: {:?} vs {:?}",
                s.t_us,
                s.replayed,
                s.logged
            );
        }
    }
    // Without the change the yaw rate after it would be off by the gain ratio.
    let yaw_after = r.samples[25].logged[2];
    assert!(yaw_after.abs() > 0.1);
}

#[test]
fn a_log_without_the_rate_setpoints_says_so() {
    let built = built_log("missing", false);
    let log = hybrid_ulog::read(&built.path, REPLAY_TOPICS).unwrap();
    let e = replay(&log, &ReplayOptions::default()).unwrap_err();
    assert!(
        matches!(&e, ReplayError::Missing { missing, .. } if missing == &["vehicle_rates_setpoint"])
    );
    let text = e.to_string();
    assert!(text.starts_with("replaying "), "{text}");
    assert!(text.contains(&built.path.display().to_string()), "{text}");
    assert!(
        text.ends_with("the log lacks vehicle_rates_setpoint"),
        "{text}"
    );
}

#[test]
fn bad_options_and_truncated_logs_are_refused() {
    let built = built_log("options", true);
    let log = hybrid_ulog::read(&built.path, REPLAY_TOPICS).unwrap();
    for delta in [f64::NAN, -0.1, f64::INFINITY] {
        let o = ReplayOptions {
            delta,
            ..ReplayOptions::default()
        };
        assert!(matches!(replay(&log, &o), Err(ReplayError::BadDelta(_))));
    }
    let o = ReplayOptions {
        fresh_age_s: -1.0,
        ..ReplayOptions::default()
    };
    assert!(matches!(replay(&log, &o), Err(ReplayError::BadFreshAge(_))));
    // The legacy semantics on a v1.15 log: its parameters are not there.
    let o = ReplayOptions {
        semantics: Some(Semantics::LegacyDcm),
        ..ReplayOptions::default()
    };
    let e = replay(&log, &o).unwrap_err().to_string();
    assert!(
        e.contains("MC_ROLL_TC, MC_PITCH_TC, MC_YAW_FF (legacy-dcm semantics)"),
        "{e}"
    );

    // Cut in the middle of the last record: refused unless allowed.
    let bytes = std::fs::read(&built.path).unwrap();
    let cut = Built {
        path: built.path.with_extension("cut.ulg"),
    };
    std::fs::write(&cut.path, &bytes[..bytes.len() - 5]).unwrap();
    let log = hybrid_ulog::read(&cut.path, REPLAY_TOPICS).unwrap();
    assert!(!log.complete);
    let e = replay(&log, &ReplayOptions::default()).unwrap_err();
    assert!(matches!(e, ReplayError::Truncated { .. }), "{e}");
    let r = replay(
        &log,
        &ReplayOptions {
            allow_truncated: true,
            ..ReplayOptions::default()
        },
    )
    .unwrap();
    assert!(!r.complete);
    assert_eq!(r.rates_samples, 39);
}

/// Samples with a NaN or zero attitude, or a NaN logged rate, are left out and counted;
/// samples in fixed-wing flight (a VTOL's `vehicle_type` 2) or with rattitude on are left
/// out as the attitude law's not running alone.
#[test]
fn damaged_samples_and_other_modes_are_left_out_and_counted() {
    let path = std::env::temp_dir().join(format!(
        "hybrid-ulog-replay-damaged-{}.ulg",
        std::process::id()
    ));
    let built = Built { path };
    let mut w = UlogWriter::new(0);
    w.info_u32("ver_sw_release", 0x010F_00FF);
    for (name, value) in GAINS {
        w.parameter_f32(name, value);
    }
    use FieldType::{Bool, F32, U8};
    w.format("vehicle_attitude", &[(F32, "q", 4)]).unwrap();
    w.format("vehicle_attitude_setpoint", &[(F32, "q_d", 4)])
        .unwrap();
    w.format(
        "vehicle_rates_setpoint",
        &[(F32, "roll", 1), (F32, "pitch", 1), (F32, "yaw", 1)],
    )
    .unwrap();
    w.format(
        "vehicle_control_mode",
        &[
            (Bool, "flag_control_attitude_enabled", 1),
            (Bool, "flag_control_rattitude_enabled", 1),
        ],
    )
    .unwrap();
    w.format("vehicle_status", &[(U8, "vehicle_type", 1)])
        .unwrap();
    let mode = w.subscribe("vehicle_control_mode", 0).unwrap();
    let status = w.subscribe("vehicle_status", 0).unwrap();
    let att = w.subscribe("vehicle_attitude", 0).unwrap();
    let sp = w.subscribe("vehicle_attitude_setpoint", 0).unwrap();
    let rates = w.subscribe("vehicle_rates_setpoint", 0).unwrap();
    w.data(mode, 0, &[1.0, 0.0]).unwrap();
    w.data(status, 0, &[1.0]).unwrap();
    w.data(sp, 0, &yaw(20.0)).unwrap();
    let mut px4 = law(2.8);
    for k in 0..30u64 {
        let t = 1000 + 4000 * k;
        match k {
            10 => w.data(mode, t - 10, &[1.0, 1.0]).unwrap(), // rattitude on
            15 => w.data(mode, t - 10, &[1.0, 0.0]).unwrap(),
            20 => w.data(status, t - 10, &[2.0]).unwrap(), // fixed wing
            25 => w.data(status, t - 10, &[1.0]).unwrap(),
            _ => {}
        }
        let q = match k {
            3 => [f64::NAN, 0.0, 0.0, 1.0],
            4 => [0.0; 4],
            _ => yaw(k as f64),
        };
        w.data(att, t, &q).unwrap();
        let mut v = if k == 3 || k == 4 {
            [0.0; 3]
        } else {
            let out = px4.step(&unit(q), &AttitudeSetpoint::hold(unit(yaw(20.0))));
            [out.rate_sp_b.x, out.rate_sp_b.y, out.rate_sp_b.z].map(f64::from)
        };
        if k == 7 {
            v[1] = f64::NAN;
        }
        w.data(rates, t + 300, &v).unwrap();
    }
    w.write_file(&built.path).unwrap();
    let log = hybrid_ulog::read(&built.path, REPLAY_TOPICS).unwrap();
    let r = replay(&log, &ReplayOptions::default()).unwrap();
    assert_eq!(r.rates_samples, 30);
    assert_eq!(
        r.skipped_bad_input, 3,
        "NaN and zero attitude, NaN logged rate"
    );
    assert_eq!(r.skipped_inactive, 10, "5 rattitude + 5 fixed wing");
    assert_eq!(r.samples.len(), 17);
    assert!(
        r.agreement.iter().all(|a| a.max < 1e-6),
        "{:?}",
        r.agreement
    );
    for a in r.agreement.iter().chain(&r.hybrid.rate_difference) {
        assert!(
            a.median.is_finite() && a.p95.is_finite() && a.max.is_finite(),
            "{a:?}"
        );
    }
}
