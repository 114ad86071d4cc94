//! Synthetic logs written by `hybrid_ulog::writer` and read back by `hybrid_ulog::read`:
//! every value round-trips (f32 exactly), instances stay apart, a cut file reads as
//! truncated with its earlier samples, and the writer refuses what it cannot encode.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use hybrid_ulog::writer::{FieldType, MAX_KEY, UlogWriter, WriterError};
use hybrid_ulog::{Px4Version, Ulog, read};
use std::path::PathBuf;

/// A file in the temp dir, unique to this process and test; removed on drop.
struct TempFile(PathBuf);

impl TempFile {
    fn new(test: &str) -> Self {
        let name = format!("hybrid-ulog-writer-{}-{test}.ulg", std::process::id());
        let path = std::env::temp_dir().join(name);
        let _ = std::fs::remove_file(&path);
        Self(path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// The f64 an f32 field reads back as.
fn as_f32(v: f64) -> f64 {
    f64::from(v as f32)
}

/// A yaw-only quaternion [w, x, y, z] for `yaw_deg`.
fn yaw_quaternion(yaw_deg: f64) -> [f64; 4] {
    let h = yaw_deg.to_radians() / 2.0;
    [h.cos(), 0.0, 0.0, h.sin()]
}

/// One sample of each topic of the attitude log.
struct Sample {
    t_us: u64,
    q: [f64; 4],
    reset: f64,
    q_d: [f64; 4],
    yaw_sp_move_rate: f64,
    rates: [[f64; 3]; 2],
}

const N: usize = 12;
const CHANGE_AFTER: usize = 7;
const VER_SW: &str = "2b2d2f8f0f7b4e1a9c8d7e6f5a4b3c2d1e0f9a8b";

fn samples() -> Vec<Sample> {
    (0..N)
        .map(|i| {
            let k = i as f64;
            Sample {
                t_us: 1_000_000 + 4_000 * i as u64,
                // attitude yaw 178 .. 179.9 deg, setpoint at -179.5 deg: a yaw error near 180
                q: yaw_quaternion(178.0 + 0.17 * k),
                reset: (i / 5) as f64,
                q_d: yaw_quaternion(-179.5),
                yaw_sp_move_rate: 0.1 * k - 0.3,
                rates: [
                    [0.01 * k, -0.02 * k, 1.7 + 0.001 * k],
                    [-0.5 * k, 0.25 * k, -3.3],
                ],
            }
        })
        .collect()
}

/// The attitude log: info, parameters, three topics (vehicle_rates_setpoint twice), one
/// parameter change after sample `CHANGE_AFTER`.
fn attitude_log(samples: &[Sample]) -> UlogWriter {
    let mut w = UlogWriter::new(112_500_176);
    w.info_u32("ver_sw_release", 0x010F_00FF)
        .info_str("ver_sw", VER_SW)
        .info_str("sys_name", "PX4")
        .parameter_f32("MC_ROLL_P", 6.5)
        .parameter_f32("MC_YAW_P", 2.8)
        .parameter_f32("MC_YAW_WEIGHT", 0.4)
        .parameter_i32("SYS_AUTOSTART", 4001)
        .parameter_i32("MC_AIRMODE", -1);
    w.format(
        "vehicle_attitude",
        &[
            (FieldType::F32, "q", 4),
            (FieldType::U8, "quat_reset_counter", 1),
        ],
    )
    .unwrap();
    w.format(
        "vehicle_attitude_setpoint",
        &[
            (FieldType::F32, "q_d", 4),
            (FieldType::F32, "yaw_sp_move_rate", 1),
        ],
    )
    .unwrap();
    w.format(
        "vehicle_rates_setpoint",
        &[
            (FieldType::F32, "roll", 1),
            (FieldType::F32, "pitch", 1),
            (FieldType::F32, "yaw", 1),
        ],
    )
    .unwrap();
    let att = w.subscribe("vehicle_attitude", 0).unwrap();
    let sp = w.subscribe("vehicle_attitude_setpoint", 0).unwrap();
    let rates = [
        w.subscribe("vehicle_rates_setpoint", 0).unwrap(),
        w.subscribe("vehicle_rates_setpoint", 1).unwrap(),
    ];
    assert_eq!((att, sp, rates), (0, 1, [2, 3]));
    for (i, s) in samples.iter().enumerate() {
        for (id, r) in rates.iter().zip(&s.rates) {
            w.data(*id, s.t_us, r).unwrap();
        }
        let mut sp_values = s.q_d.to_vec();
        sp_values.push(s.yaw_sp_move_rate);
        w.data(sp, s.t_us, &sp_values).unwrap();
        let mut att_values = s.q.to_vec();
        att_values.push(s.reset);
        // the attitude sample last, so the file ends in a vehicle_attitude message
        w.data(att, s.t_us, &att_values).unwrap();
        if i == CHANGE_AFTER {
            w.parameter_change_f32("MC_YAW_P", 3.15);
        }
    }
    w
}

/// Every sample of `samples` is in `log`, exactly.
fn assert_samples(log: &Ulog, samples: &[Sample]) {
    let times: Vec<u64> = samples.iter().map(|s| s.t_us).collect();

    let att = log.topic("vehicle_attitude", 0).expect("vehicle_attitude");
    assert_eq!(
        att.fields,
        [
            "timestamp",
            "q[0]",
            "q[1]",
            "q[2]",
            "q[3]",
            "quat_reset_counter"
        ]
    );
    assert_eq!(att.timestamp_us, times);
    for k in 0..4 {
        let want: Vec<f64> = samples.iter().map(|s| as_f32(s.q[k])).collect();
        assert_eq!(att.field(&format!("q[{k}]")).unwrap(), want, "q[{k}]");
    }
    let want: Vec<f64> = samples.iter().map(|s| s.reset).collect();
    assert_eq!(att.field("quat_reset_counter").unwrap(), want);

    let sp = log
        .topic("vehicle_attitude_setpoint", 0)
        .expect("vehicle_attitude_setpoint");
    assert_eq!(sp.timestamp_us, times);
    for k in 0..4 {
        let want: Vec<f64> = samples.iter().map(|s| as_f32(s.q_d[k])).collect();
        assert_eq!(sp.field(&format!("q_d[{k}]")).unwrap(), want, "q_d[{k}]");
    }
    let want: Vec<f64> = samples.iter().map(|s| as_f32(s.yaw_sp_move_rate)).collect();
    assert_eq!(sp.field("yaw_sp_move_rate").unwrap(), want);

    for instance in 0..2u8 {
        let r = log
            .topic("vehicle_rates_setpoint", instance)
            .unwrap_or_else(|| panic!("vehicle_rates_setpoint {instance}"));
        assert_eq!(r.instance, instance);
        assert_eq!(r.timestamp_us, times);
        for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
            let want: Vec<f64> = samples
                .iter()
                .map(|s| as_f32(s.rates[usize::from(instance)][k]))
                .collect();
            assert_eq!(
                r.field(axis).unwrap(),
                want,
                "{axis} of instance {instance}"
            );
        }
    }
}

#[test]
fn a_synthetic_attitude_log_round_trips_through_the_reader() {
    let samples = samples();
    let file = TempFile::new("round-trip");
    attitude_log(&samples).write_file(&file.0).unwrap();
    let mut part = file.0.clone().into_os_string();
    part.push(".part");
    assert!(
        !PathBuf::from(part).exists(),
        "the .part file is renamed away"
    );

    let log = read(&file.0, &[]).unwrap();
    assert!(log.complete);

    // info
    assert_eq!(
        log.info.get("ver_sw_release").map(String::as_str),
        Some("17760511")
    );
    assert_eq!(
        log.px4_version(),
        Some(Px4Version {
            major: 1,
            minor: 15,
            patch: 0,
            kind: 255
        })
    );
    assert_eq!(log.px4_version().unwrap().to_string(), "v1.15.0");
    assert_eq!(log.info.get("ver_sw").map(String::as_str), Some(VER_SW));
    assert_eq!(log.info.get("sys_name").map(String::as_str), Some("PX4"));

    // parameters (the reader gives a float parameter as the decimal it prints as)
    assert_eq!(log.parameters.len(), 5);
    assert_eq!(log.parameter("MC_ROLL_P"), Some(6.5));
    assert_eq!(log.parameter("MC_YAW_P"), Some(2.8));
    assert_eq!(log.parameter("MC_YAW_WEIGHT"), Some(0.4));
    assert_eq!(log.parameter("SYS_AUTOSTART"), Some(4001.0));
    assert_eq!(log.parameter("MC_AIRMODE"), Some(-1.0));
    assert_eq!(log.parameter_changes.len(), 1);
    let change = &log.parameter_changes[0];
    assert_eq!(change.name, "MC_YAW_P");
    assert_eq!(change.value, 3.15);
    assert_eq!(change.after_us, samples[CHANGE_AFTER].t_us);

    // topics and instances
    assert_eq!(log.topics.len(), 4);
    assert_eq!(log.available["vehicle_rates_setpoint"], [0, 1]);
    assert_eq!(log.available["vehicle_attitude"], [0]);
    assert_samples(&log, &samples);

    // the yaw error the log was made for: attitude at 179.87 deg, setpoint at -179.5 deg
    let att = log.topic("vehicle_attitude", 0).unwrap();
    let (w, z) = (
        att.field("q[0]").unwrap()[N - 1],
        att.field("q[3]").unwrap()[N - 1],
    );
    let yaw = 2.0 * z.atan2(w).to_degrees();
    assert!((yaw - 179.87).abs() < 1e-4, "{yaw}");
}

#[test]
fn a_log_cut_in_its_last_data_message_reads_incomplete_with_the_earlier_samples() {
    let samples = samples();
    let bytes = attitude_log(&samples).finish();
    // the last message is a vehicle_attitude sample: 3-byte header, msg_id, timestamp,
    // float[4], uint8_t
    let last = 3 + 2 + 8 + 16 + 1;
    assert_eq!(bytes[bytes.len() - last + 2], b'D');
    assert_eq!(
        u16::from_le_bytes([bytes[bytes.len() - last], bytes[bytes.len() - last + 1]]),
        (last - 3) as u16
    );

    let file = TempFile::new("cut");
    std::fs::write(&file.0, &bytes[..bytes.len() - last / 2]).unwrap();
    let log = read(&file.0, &[]).unwrap();
    assert!(!log.complete);
    assert_eq!(log.topic("vehicle_attitude", 0).unwrap().len(), N - 1);
    // every topic written before the cut is whole: the attitude one lacks its last sample
    let att_samples = &samples[..N - 1];
    let att = log.topic("vehicle_attitude", 0).unwrap();
    assert_eq!(
        att.timestamp_us,
        att_samples.iter().map(|s| s.t_us).collect::<Vec<_>>()
    );
    for k in 0..4 {
        let want: Vec<f64> = att_samples.iter().map(|s| as_f32(s.q[k])).collect();
        assert_eq!(att.field(&format!("q[{k}]")).unwrap(), want);
    }
    for (topic, instance) in [
        ("vehicle_attitude_setpoint", 0),
        ("vehicle_rates_setpoint", 0),
        ("vehicle_rates_setpoint", 1),
    ] {
        assert_eq!(log.topic(topic, instance).unwrap().len(), N, "{topic}");
    }
    assert_eq!(log.parameter_changes.len(), 1);

    // and cut at the message boundary it is complete, one sample short
    std::fs::write(&file.0, &bytes[..bytes.len() - last]).unwrap();
    let log = read(&file.0, &[]).unwrap();
    assert!(log.complete);
    assert_eq!(log.topic("vehicle_attitude", 0).unwrap().len(), N - 1);
}

#[test]
fn definitions_declared_after_data_still_precede_it() {
    let mut w = UlogWriter::new(0);
    w.format("vehicle_attitude", &[(FieldType::F32, "q", 4)])
        .unwrap();
    let att = w.subscribe("vehicle_attitude", 0).unwrap();
    w.data(att, 100, &[1.0, 0.0, 0.0, 0.0]).unwrap();
    // a topic, an info and a start parameter declared after data
    w.format("vehicle_rates_setpoint", &[(FieldType::F32, "yaw", 1)])
        .unwrap();
    w.info_str("sys_name", "PX4")
        .parameter_i32("SYS_AUTOSTART", 4001);
    let rates = w.subscribe("vehicle_rates_setpoint", 0).unwrap();
    w.data(rates, 200, &[0.5]).unwrap();
    w.parameter_change_f32("MC_YAW_P", 3.0);

    let file = TempFile::new("late-definitions");
    w.write_file(&file.0).unwrap();
    let log = read(&file.0, &[]).unwrap();
    assert!(log.complete);
    assert_eq!(log.parameter("SYS_AUTOSTART"), Some(4001.0));
    assert_eq!(log.info.get("sys_name").map(String::as_str), Some("PX4"));
    let r = log.topic("vehicle_rates_setpoint", 0).unwrap();
    assert_eq!(
        (r.timestamp_us.as_slice(), r.field("yaw").unwrap()),
        (&[200u64][..], &[0.5][..])
    );
    assert_eq!(log.parameter_changes.len(), 1);
    assert_eq!(log.parameter_changes[0].after_us, 200);
}

#[test]
fn a_change_before_any_subscription_is_written_where_the_data_section_begins() {
    let mut w = UlogWriter::new(0);
    w.parameter_f32("MC_YAW_P", 2.8)
        .parameter_change_f32("MC_YAW_P", 3.0);
    w.format("vehicle_rates_setpoint", &[(FieldType::F32, "yaw", 1)])
        .unwrap();
    let id = w.subscribe("vehicle_rates_setpoint", 0).unwrap();
    w.data(id, 10, &[0.25]).unwrap();
    let file = TempFile::new("early-change");
    w.write_file(&file.0).unwrap();
    let log = read(&file.0, &[]).unwrap();
    assert_eq!(log.parameter("MC_YAW_P"), Some(2.8));
    assert_eq!(log.parameter_changes.len(), 1);
    assert_eq!(log.parameter_changes[0].value, 3.0);
    assert_eq!(log.parameter_changes[0].after_us, 0);
}

#[test]
fn values_convert_to_every_field_type_rounded_and_saturated() {
    use FieldType::*;
    let types = [U8, I8, U16, I16, U32, I32, U64, I64, F32, F64, Bool];
    let names = [
        "u8_", "i8_", "u16_", "i16_", "u32_", "i32_", "u64_", "i64_", "f32_", "f64_", "b",
    ];
    let fields: Vec<(FieldType, &str, usize)> =
        types.iter().zip(names).map(|(&t, n)| (t, n, 1)).collect();
    let mut w = UlogWriter::new(0);
    w.format("all_types", &fields).unwrap();
    let id = w.subscribe("all_types", 0).unwrap();
    // (written, read back) per field, per sample
    let rows: [[(f64, f64); 11]; 3] = [
        [
            (2.6, 3.0),
            (-2.5, -3.0),
            (65_534.4, 65_534.0),
            (-0.4, 0.0),
            (4e9, 4e9),
            (-7.5, -8.0),
            (2f64.powi(53), 2f64.powi(53)),
            (-12.0, -12.0),
            (0.1, f64::from(0.1f32)),
            (0.1, 0.1),
            (0.0, 0.0),
        ],
        [
            (300.0, 255.0),
            (200.0, 127.0),
            (1e9, 65_535.0),
            (-1e9, -32_768.0),
            (-5.0, 0.0),
            (f64::INFINITY, f64::from(i32::MAX)),
            (1e30, u64::MAX as f64),
            (f64::NEG_INFINITY, i64::MIN as f64),
            (1e39, f64::INFINITY),
            (f64::MIN_POSITIVE, f64::MIN_POSITIVE),
            (0.5, 1.0),
        ],
        [
            (-1.0, 0.0),
            (-200.0, -128.0),
            (0.5, 1.0),
            (32_767.49, 32_767.0),
            (u32::MAX as f64 + 0.6, u32::MAX as f64),
            (i32::MIN as f64 - 9.0, i32::MIN as f64),
            (-1.0, 0.0),
            (i64::MAX as f64, i64::MAX as f64),
            (-3.0e38, -3.0e38f32 as f64),
            (-0.0, -0.0),
            (-2.0, 1.0),
        ],
    ];
    for (t, row) in rows.iter().enumerate() {
        let values: Vec<f64> = row.iter().map(|(v, _)| *v).collect();
        w.data(id, t as u64, &values).unwrap();
    }
    // NaN passes into a float field, not into an integer one
    let mut nan = vec![0.0; 11];
    nan[8] = f64::NAN;
    nan[9] = f64::NAN;
    w.data(id, 3, &nan).unwrap();
    nan[4] = f64::NAN;
    assert_eq!(
        w.data(id, 4, &nan),
        Err(WriterError::NanForInteger {
            topic: "all_types".into(),
            field: "u32_".into()
        })
    );

    let file = TempFile::new("types");
    w.write_file(&file.0).unwrap();
    let log = read(&file.0, &[]).unwrap();
    let topic = log.topic("all_types", 0).unwrap();
    assert_eq!(topic.len(), 4);
    for (k, name) in names.iter().enumerate() {
        let column = topic.field(name).unwrap();
        for (t, row) in rows.iter().enumerate() {
            let (written, want) = row[k];
            let got = column[t];
            assert!(
                got == want && got.is_sign_negative() == want.is_sign_negative(),
                "{name}: wrote {written}, read {got}, want {want}"
            );
        }
        let last = column[3];
        if k == 8 || k == 9 {
            assert!(last.is_nan(), "{name}");
        } else {
            assert_eq!(last, 0.0, "{name}");
        }
    }
}

#[test]
fn the_bytes_follow_the_ulog_layout() {
    let mut w = UlogWriter::new(0x0102_0304_0506_0708);
    w.info_u32("ver_sw_release", 0x010F_00FF);
    w.format(
        "vehicle_attitude",
        &[
            (FieldType::F32, "q", 4),
            (FieldType::U8, "quat_reset_counter", 1),
        ],
    )
    .unwrap();
    let id = w.subscribe("vehicle_attitude", 3).unwrap();
    w.data(id, 9, &[1.0, 0.0, 0.0, 0.0, 2.0]).unwrap();
    let b = w.finish();

    let mut want = b"ULog\x01\x12\x35\x01".to_vec();
    want.extend_from_slice(&0x0102_0304_0506_0708u64.to_le_bytes());
    // Flag Bits: 40 zero bytes
    want.extend_from_slice(&[40, 0, b'B']);
    want.extend_from_slice(&[0; 40]);
    // Info: key length, "uint32_t ver_sw_release", value
    let key = b"uint32_t ver_sw_release";
    want.extend_from_slice(&[(1 + key.len() + 4) as u8, 0, b'I', key.len() as u8]);
    want.extend_from_slice(key);
    want.extend_from_slice(&0x010F_00FFu32.to_le_bytes());
    // Format
    let format = b"vehicle_attitude:uint64_t timestamp;float[4] q;uint8_t quat_reset_counter;";
    want.extend_from_slice(&[format.len() as u8, 0, b'F']);
    want.extend_from_slice(format);
    // Subscription: multi_id, msg_id, name
    want.extend_from_slice(&[3 + 16, 0, b'A', 3, 0, 0]);
    want.extend_from_slice(b"vehicle_attitude");
    // Data: msg_id, timestamp, q, counter
    want.extend_from_slice(&[2 + 8 + 16 + 1, 0, b'D', 0, 0]);
    want.extend_from_slice(&9u64.to_le_bytes());
    for q in [1.0f32, 0.0, 0.0, 0.0] {
        want.extend_from_slice(&q.to_le_bytes());
    }
    want.push(2);
    assert_eq!(b, want);
}

#[test]
fn the_writer_refuses_what_it_cannot_encode() {
    let mut w = UlogWriter::new(0);
    w.format("vehicle_attitude", &[(FieldType::F32, "q", 4)])
        .unwrap();
    assert_eq!(
        w.format("vehicle_attitude", &[]),
        Err(WriterError::DuplicateFormat("vehicle_attitude".into()))
    );
    assert!(matches!(
        w.format("bad topic", &[]),
        Err(WriterError::InvalidName { kind: "topic", .. })
    ));
    for field in ["timestamp", "_padding0", "q;x", "", "1q", "q[0]"] {
        assert!(
            matches!(
                w.format("t", &[(FieldType::F32, field, 1)]),
                Err(WriterError::InvalidName { kind: "field", .. })
            ),
            "{field:?}"
        );
    }
    assert_eq!(
        w.format("t", &[(FieldType::F32, "x", 1), (FieldType::U8, "x", 2)]),
        Err(WriterError::DuplicateField {
            topic: "t".into(),
            field: "x".into()
        })
    );
    assert_eq!(
        w.format("t", &[(FieldType::F32, "x", 0)]),
        Err(WriterError::BadArrayLength {
            topic: "t".into(),
            field: "x".into(),
            len: 0
        })
    );
    assert!(matches!(
        w.format("t", &[(FieldType::F64, "x", 10_000)]),
        Err(WriterError::TooLarge { .. })
    ));
    assert_eq!(
        w.subscribe("t", 0),
        Err(WriterError::UnknownTopic("t".into())),
        "the refused formats declared nothing"
    );
    let id = w.subscribe("vehicle_attitude", 0).unwrap();
    assert_eq!(
        w.subscribe("vehicle_attitude", 0),
        Err(WriterError::DuplicateSubscription {
            topic: "vehicle_attitude".into(),
            multi_id: 0
        })
    );
    assert_eq!(
        w.data(id + 1, 0, &[]),
        Err(WriterError::UnknownMsgId(id + 1))
    );
    assert_eq!(
        w.data(id, 0, &[1.0, 0.0, 0.0]),
        Err(WriterError::WrongValueCount {
            topic: "vehicle_attitude".into(),
            expected: 4,
            got: 3
        })
    );
    w.data(id, 0, &[1.0, 0.0, 0.0, 0.0]).unwrap();
    assert_eq!(w.error(), None);

    // the chaining methods leave the message out and keep the first problem
    w.parameter_f32("MC ROLL_P", 1.0)
        .info_str(&"k".repeat(MAX_KEY), "v")
        .parameter_i32("SYS_AUTOSTART", 4001);
    assert_eq!(
        w.error(),
        Some(&WriterError::InvalidName {
            kind: "parameter",
            name: "MC ROLL_P".into()
        })
    );
    let file = TempFile::new("refused");
    let e = w.clone().write_file(&file.0).unwrap_err();
    assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
    assert!(!file.0.exists());
    assert!(w.clone().try_finish().is_err());
    // finish writes what could be encoded: the log reads, without the refused messages
    std::fs::write(&file.0, w.finish()).unwrap();
    let log = read(&file.0, &[]).unwrap();
    assert_eq!(log.parameters.len(), 1);
    assert_eq!(log.parameter("SYS_AUTOSTART"), Some(4001.0));
    assert!(log.info.is_empty());

    let mut w = UlogWriter::new(0);
    w.info_str("ver_sw", &"x".repeat(70_000));
    assert!(matches!(w.error(), Some(WriterError::TooLarge { .. })));
}
