//! End to end: `hybrid replay LOG.ulg` prints the agreement table, writes the MCAP overlay
//! (PX4 topic names, readable back), `--json`, `--plot`; bad logs exit 2 with one line.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failed test

mod common;

use common::{hybrid, run};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn log(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../hybrid-ulog/tests/data")
        .join(name)
}

/// Messages per topic of an MCAP file, and the `replay` metadata.
fn topics(path: &Path) -> (BTreeMap<String, usize>, BTreeMap<String, String>) {
    let bytes = std::fs::read(path).unwrap();
    let mut counts = BTreeMap::new();
    let mut last_time = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "json");
        assert!(m.log_time >= last_time, "messages in time order");
        last_time = m.log_time;
        let value: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        assert!(value.get("timestamp").is_some(), "{value}");
        *counts.entry(m.channel.topic.clone()).or_insert(0) += 1;
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut metadata = BTreeMap::new();
    for index in &summary.metadata_indexes {
        let m = mcap::read::metadata(&bytes, index).unwrap();
        if m.name == "replay" {
            metadata = m.metadata;
        }
    }
    (counts, metadata)
}

#[test]
fn the_small_log_prints_its_table_and_writes_the_overlay() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(hybrid()
        .current_dir(dir.path())
        .arg("replay")
        .arg(log("sample_log_small.ulg")));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("PX4 v1.11.2"), "{}", o.stdout);
    assert!(
        o.stdout.contains("semantics quaternion-v1.11"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("| roll  |"), "{}", o.stdout);
    assert!(o.stdout.contains("(44 samples)"), "{}", o.stdout);
    let mcap = dir.path().join("runs/replay/sample_log_small.mcap");
    assert!(
        o.stdout.contains("log: runs/replay/sample_log_small.mcap"),
        "{}",
        o.stdout
    );
    let (counts, metadata) = topics(&mcap);
    for topic in [
        "vehicle_rates_setpoint",
        "replay/vehicle_rates_setpoint",
        "replay/hybrid/vehicle_rates_setpoint",
        "replay/error",
        "replay/hybrid/logic",
    ] {
        assert_eq!(counts.get(topic), Some(&319), "{topic}: {counts:?}");
    }
    assert!(counts["vehicle_attitude"] > 300, "{counts:?}");
    assert!(counts["vehicle_attitude_setpoint"] > 10, "{counts:?}");
    assert!(!counts.contains_key("replay/baseline/vehicle_rates_setpoint"));
    assert_eq!(metadata["semantics"], "quaternion-v1.11");
    assert_eq!(metadata["delta"], "0.11");
    // nothing else left in the output directory
    let names: Vec<_> = std::fs::read_dir(dir.path().join("runs/replay"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn json_plot_and_options() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("legacy.mcap");
    let plots = dir.path().join("figs");
    let o = run(hybrid()
        .arg("replay")
        .arg(log("sample.ulg"))
        .arg("--json")
        .arg("-o")
        .arg(&out)
        .arg("--plot")
        .arg("--plot-dir")
        .arg(&plots)
        .arg("--format")
        .arg("svg"));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(v["semantics"], "legacy-dcm");
    assert_eq!(v["detected"]["semantics"], "legacy-dcm");
    assert_eq!(v["log"], out.display().to_string());
    assert!(v["agreement"][0]["within_tolerance"].as_f64().unwrap() > 0.98);
    assert!(v.get("samples").is_none(), "the summary holds no samples");
    let (counts, _) = topics(&out);
    assert_eq!(counts["replay/baseline/vehicle_rates_setpoint"], 6448);
    for figure in ["replay-rates", "replay-logic"] {
        let svg = std::fs::read_to_string(plots.join(format!("sample-{figure}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("sample.ulg"),
            "{figure}"
        );
    }

    // The synthetic flip: the hybrid differs, delta from the command line.
    let o = run(hybrid()
        .arg("replay")
        .arg(log("synthetic_adversarial.ulg"))
        .arg("--no-log")
        .arg("--delta")
        .arg("0.2"));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("Hybrid law (delta 0.2)"), "{}", o.stdout);
    assert!(!o.stdout.contains("log: "), "{}", o.stdout);

    // A semantics asked for is said to be asked for.
    let o = run(hybrid()
        .arg("replay")
        .arg(log("sample_px4_events.ulg"))
        .arg("--no-log")
        .arg("--semantics")
        .arg("quaternion-v1.11"));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout
            .contains("semantics quaternion-v1.11 (asked for; detected quaternion"),
        "{}",
        o.stdout
    );
}

fn one_line_exit_2(args: &[&std::ffi::OsStr], wants: &[&str]) {
    let o = run(hybrid().args(args));
    assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
    let text = o.stderr.trim_end();
    assert_eq!(text.lines().count(), 1, "{text}");
    for w in wants {
        assert!(text.contains(w), "{text} lacks {w}");
    }
}

#[test]
fn bad_logs_and_arguments_exit_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let os = |s: &str| std::ffi::OsString::from(s);
    let replay = os("replay");

    let magic = dir.path().join("magic.ulg");
    std::fs::write(&magic, b"ULog\x01\x13\x35\x01 and then nothing of a log").unwrap();
    one_line_exit_2(
        &[&replay, magic.as_os_str()],
        &["reading ", "magic.ulg", "not a ULog file"],
    );

    let bytes = std::fs::read(log("sample_log_small.ulg")).unwrap();
    let cut = dir.path().join("cut.ulg");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    one_line_exit_2(
        &[&replay, cut.as_os_str(), &os("--no-log")],
        &["replaying ", "cut.ulg", "truncated", "--allow-truncated"],
    );
    let o = run(hybrid()
        .arg("replay")
        .arg(&cut)
        .arg("--no-log")
        .arg("--allow-truncated"));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("(truncated: replayed up to"),
        "{}",
        o.stdout
    );

    // A damaged record inside (a format message's length field broken): the parser's
    // panic is caught and not printed.
    let mut damaged = bytes.clone();
    let at = damaged.windows(2).position(|w| w == [b'F', b'v']).unwrap();
    damaged[at - 2] = 0xff;
    damaged[at - 1] = 0xff;
    let damaged_path = dir.path().join("damaged.ulg");
    std::fs::write(&damaged_path, &damaged).unwrap();
    let o = run(hybrid().arg("replay").arg(&damaged_path).arg("--no-log"));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert_eq!(o.stderr.trim_end().lines().count(), 1, "{}", o.stderr);
    assert!(o.stderr.contains("damaged.ulg"), "{}", o.stderr);

    // A subscription record two bytes long makes the parser panic (a slice index): caught,
    // one line, no panic message or backtrace.
    let mut short = std::fs::read(log("synthetic_yaw180.ulg")).unwrap();
    let name = b"vehicle_control_mode";
    let at = (4..short.len() - name.len())
        .find(|&i| &short[i..i + name.len()] == name && short[i - 4] == b'A')
        .unwrap();
    short[at - 6] = 2;
    short[at - 5] = 0;
    let short_path = dir.path().join("short.ulg");
    std::fs::write(&short_path, &short).unwrap();
    one_line_exit_2(
        &[&replay, short_path.as_os_str()],
        &["reading ", "short.ulg", "a damaged record"],
    );

    // Topics missing: a log of the parameters only would be empty; the old log asked for
    // the v1.15 law lacks its parameter.
    one_line_exit_2(
        &[
            &replay,
            log("sample.ulg").as_os_str(),
            &os("--semantics"),
            &os("quaternion"),
        ],
        &["sample.ulg", "lacks the parameters MC_YAW_WEIGHT"],
    );
    one_line_exit_2(
        &[&replay, log("sample.ulg").as_os_str(), &os("--delta=-1")],
        &["--delta"],
    );
    one_line_exit_2(
        &[
            &replay,
            log("sample.ulg").as_os_str(),
            &os("--fresh-ms"),
            &os("nan"),
        ],
        &["--fresh-ms"],
    );
    one_line_exit_2(
        &[&replay, dir.path().join("absent.ulg").as_os_str()],
        &["absent.ulg"],
    );
}
