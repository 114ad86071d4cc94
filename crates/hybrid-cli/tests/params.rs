//! End to end: `hybrid params LOG.ulg` prints a `[[controllers]]` entry that a scenario
//! takes as it is (the log's gains flown by the baseline); a bad log exits 2 with one line.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failed test

mod common;

use common::{hybrid, run};
use std::path::{Path, PathBuf};

fn log(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../hybrid-ulog/tests/data")
        .join(name)
}

#[test]
fn the_printed_entry_pastes_into_a_scenario_with_the_logs_gains() {
    for name in [
        "sample_log_small.ulg",
        "sample_px4_events.ulg",
        "sample.ulg",
        "sample_appended_multiple.ulg",
    ] {
        let o = run(hybrid().arg("params").arg(log(name)));
        assert_eq!(o.code, 0, "{name}: {}", o.stderr);
        assert!(o.stdout.starts_with("# From "), "{}", o.stdout);
        let scenario = format!(
            "name = \"from_log\"\nduration_s = 1.0\n[plant]\nkind = \"antx_attitude\"\n\
             [reference]\nkind = \"hold\"\nattitude_euler_deg = [0, 0, 10]\n{}",
            o.stdout
        );
        let s = quad_sim::Scenario::from_toml(&scenario)
            .unwrap_or_else(|e| panic!("{name}: {e}\n{scenario}"));
        assert_eq!(s.controllers[0].label, "px4_log");
        let run = quad_sim::sim::engine::run(&s, 0).unwrap();
        assert_eq!(run.status, quad_sim::ExitStatus::Completed, "{name}");
    }
    let small = run(hybrid().arg("params").arg(log("sample_log_small.ulg")));
    assert!(
        small.stdout.contains("kp = [6.5, 6.5, 2.8]"),
        "{}",
        small.stdout
    );
    assert!(
        small.stdout.contains("yaw_weight = 0.4"),
        "{}",
        small.stdout
    );
    assert!(small.stdout.contains("PX4 v1.11.2"), "{}", small.stdout);
    let old = run(hybrid().arg("params").arg(log("sample.ulg")));
    assert!(
        old.stdout.contains("older rotation-matrix attitude law"),
        "{}",
        old.stdout
    );
}

#[test]
fn a_bad_log_exits_2_with_one_line_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ulg");
    std::fs::write(&bad, b"not a log at all, just text").unwrap();
    let o = run(hybrid().arg("params").arg(&bad));
    assert_eq!(o.code, 2, "{}", o.stderr);
    let line = o.stderr.trim_end();
    assert_eq!(line.lines().count(), 1, "{line}");
    assert!(
        line.contains("bad.ulg") && line.contains("not a ULog file"),
        "{line}"
    );
}
