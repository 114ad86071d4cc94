//! The four shared PX4 logs read (topics, parameters, versions, appended data), and bad
//! files refused with an error naming the file: empty, wrong magic, truncated, damaged.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hybrid_ulog::{UlogError, read};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

const CONTROL: &[&str] = &[
    "vehicle_attitude",
    "vehicle_attitude_setpoint",
    "vehicle_rates_setpoint",
    "vehicle_angular_velocity",
    "sensor_combined",
    "actuator_controls_0",
    "vehicle_torque_setpoint",
];

#[test]
fn every_shared_log_reads_with_its_attitude_topics_and_gains() {
    // (file, version, airframe, samples of vehicle_attitude, MC_ROLL_P)
    let cases = [
        ("sample_log_small.ulg", Some("v1.11.2"), 13014.0),
        ("sample_px4_events.ulg", Some("v1.15.0"), 10017.0),
        ("sample.ulg", None, 10020.0),
        ("sample_appended_multiple.ulg", Some("v1.6.0"), 4001.0),
    ];
    for (name, version, airframe) in cases {
        let log = read(&data(name), CONTROL).unwrap_or_else(|e| panic!("{e}"));
        assert!(log.complete, "{name}");
        assert_eq!(
            log.px4_version().map(|v| v.to_string()),
            version.map(str::to_string),
            "{name}"
        );
        assert_eq!(log.parameter("SYS_AUTOSTART"), Some(airframe), "{name}");
        assert!(log.parameter("MC_ROLL_P").is_some(), "{name}");
        let att = log.topic("vehicle_attitude", 0).unwrap();
        assert!(att.len() > 100, "{name}: {} samples", att.len());
        // unit quaternions, time increasing
        let q: Vec<&[f64]> = (0..4)
            .map(|i| att.field(&format!("q[{i}]")).unwrap())
            .collect();
        let norms = (0..att.len()).map(|k| q.iter().map(|c| c[k] * c[k]).sum::<f64>());
        for (k, n) in norms.enumerate() {
            assert!((n - 1.0).abs() < 1e-3, "{name}: |q| = {n} at {k}");
        }
        assert!(att.timestamp_us.windows(2).all(|w| w[0] <= w[1]), "{name}");
        for topic in ["vehicle_attitude_setpoint", "vehicle_rates_setpoint"] {
            assert!(
                log.topic(topic, 0).is_some_and(|t| !t.is_empty()),
                "{name}: {topic}"
            );
        }
        let rates = log.topic("vehicle_rates_setpoint", 0).unwrap();
        for f in ["roll", "pitch", "yaw"] {
            assert!(
                rates.field(f).is_some(),
                "{name}: vehicle_rates_setpoint.{f}"
            );
        }
        // topics not asked for are listed, not read
        assert!(log.available.contains_key("vehicle_status"), "{name}");
        assert!(log.topic("vehicle_status", 0).is_none());
    }
}

#[test]
fn version_specific_topics_are_where_each_version_puts_them() {
    let small = read(&data("sample_log_small.ulg"), CONTROL).unwrap();
    assert!(small.topic("vehicle_angular_velocity", 0).is_some());
    assert_eq!(small.parameter("MC_YAW_WEIGHT"), Some(0.4));
    let events = read(&data("sample_px4_events.ulg"), CONTROL).unwrap();
    assert!(events.topic("vehicle_torque_setpoint", 0).is_some());
    assert!(events.topic("actuator_controls_0", 0).is_none());
    // timestamps of the simulator's log are Unix-epoch microseconds: kept as u64
    assert!(events.topic("vehicle_attitude", 0).unwrap().timestamp_us[0] > 1_000_000_000_000_000);
    let old = read(&data("sample.ulg"), CONTROL).unwrap();
    assert!(old.topic("vehicle_angular_velocity", 0).is_none());
    assert!(
        old.topic("sensor_combined", 0)
            .unwrap()
            .field("gyro_rad[2]")
            .is_some()
    );
    assert_eq!(old.parameter("MC_YAW_WEIGHT"), None);
    assert!(
        !old.parameter_changes.is_empty(),
        "sample.ulg changes parameters in flight"
    );
    let change = &old.parameter_changes[0];
    assert!(change.after_us > 0, "{change:?}");
}

#[test]
fn appended_data_is_read_and_a_cut_appended_log_is_truncated() {
    let log = read(&data("sample_appended_multiple.ulg"), &[]).unwrap();
    assert!(log.complete);
    // the appended sections hold the hardfault reports (multi-part info messages)
    assert!(
        log.multi_info.keys().any(|k| k.starts_with("hardfault")),
        "{:?}",
        log.multi_info
    );
    // the vehicle on the ground at yaw 80 deg, the setpoint near 0: the first yaw-rate
    // setpoint is the clipped -MC_YAWRATE_MAX
    let rates = log.topic("vehicle_rates_setpoint", 0).unwrap();
    let yaw0 = rates.field("yaw").unwrap()[0];
    let max = log.parameter("MC_YAWRATE_MAX").unwrap().to_radians();
    assert!((yaw0 + max).abs() < 1e-4, "{yaw0} vs -{max}");
    let dir = tempfile_dir();
    let bytes = std::fs::read(data("sample_appended_multiple.ulg")).unwrap();
    let cut = dir.join("cut.ulg");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let log = read(&cut, CONTROL).unwrap();
    assert!(!log.complete, "an appended log cut short is truncated");
}

fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hybrid-ulog-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn bad_files_are_refused_naming_the_file() {
    let dir = tempfile_dir();
    let bytes = std::fs::read(data("sample_log_small.ulg")).unwrap();
    let write = |name: &str, b: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, b).unwrap();
        p
    };
    let empty = write("empty.ulg", &[]);
    let e = read(&empty, &[]).unwrap_err();
    assert!(matches!(e, UlogError::NotUlog { .. }), "{e}");
    assert!(e.to_string().contains("empty.ulg") && e.to_string().contains("16-byte header"));
    let mut wrong = bytes.clone();
    wrong[0] = b'X';
    let e = read(&write("magic.ulg", &wrong), &[]).unwrap_err();
    assert!(e.to_string().contains("no ULog magic"), "{e}");
    // cut at half: read up to the last whole record, flagged
    let half = read(&write("half.ulg", &bytes[..bytes.len() / 2]), CONTROL).unwrap();
    assert!(!half.complete);
    let full = read(&data("sample_log_small.ulg"), CONTROL).unwrap();
    let (h, f) = (
        half.topic("vehicle_attitude", 0).unwrap(),
        full.topic("vehicle_attitude", 0).unwrap(),
    );
    assert!(h.len() < f.len() && h.timestamp_us[..] == f.timestamp_us[..h.len()]);
    // cut inside the definitions: no data
    let e = read(&write("short.ulg", &bytes[..1000]), &[]).unwrap_err();
    assert!(matches!(e, UlogError::Empty { .. }), "{e}");
    let missing = read(&dir.join("nope.ulg"), &[]).unwrap_err();
    assert!(matches!(missing, UlogError::Io { .. }), "{missing}");
    // damage every 97th byte after the header: an error or a read, never a panic
    let mut damaged = bytes.clone();
    for i in (200..damaged.len()).step_by(97) {
        damaged[i] ^= 0xA5;
    }
    let _ = read(&write("damaged.ulg", &damaged), CONTROL);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_gains_follow_each_version_and_its_law() {
    use hybrid_ulog::AttitudeLaw;
    let small = read(&data("sample_log_small.ulg"), &[])
        .unwrap()
        .attitude_gains();
    assert_eq!(small.law, AttitudeLaw::Quaternion);
    assert_eq!(small.kp, [Some(6.5), Some(6.5), Some(2.8)]);
    assert_eq!(small.yaw_weight, Some(0.4));
    // MC_ROLLRATE_MAX 60 deg/s in this log
    assert!((small.rate_limit_rad_s[0].unwrap() - 60f64.to_radians()).abs() < 1e-12);
    assert!(small.missing.is_empty(), "{:?}", small.missing);
    // v1.15: MC_ROLLRATE_K = 1.05 multiplies P, I and D, not FF
    let events = read(&data("sample_px4_events.ulg"), &[]).unwrap();
    let g = events.attitude_gains();
    let k = events.parameter("MC_ROLLRATE_K").unwrap();
    assert!((k - 1.05).abs() < 1e-12, "{k}");
    assert!((g.rate_p[0].unwrap() - 0.15 * 1.05).abs() < 1e-12);
    // the old firmware: the DCM law, no yaw weight parameter
    let old = read(&data("sample.ulg"), &[]).unwrap().attitude_gains();
    assert_eq!(old.law, AttitudeLaw::LegacyDcm);
    assert_eq!(old.yaw_weight, None);
    assert!(old.missing.contains(&"MC_RR_INT_LIM".to_string()));
}
