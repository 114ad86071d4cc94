//! End to end: `hybrid loops` prints a table per controller, the same figures as JSON,
//! Bode plots with `--plot`, and clear one-line errors for bad input.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

mod common;

use common::{hybrid, run};

#[test]
fn loops_prints_tables_json_and_plots() {
    let o = run(hybrid().args(["loops", "yaw180_noise"]));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("baseline (baseline): stable"),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("hybrid (hybrid): stable"), "{}", o.stdout);
    for col in [
        "crossover [rad/s]",
        "PM [deg]",
        "delay margin [ms]",
        "dominant closed-loop poles",
    ] {
        assert!(o.stdout.contains(col), "{col}");
    }
    // JSON: the same numbers, one controller selected
    let o = run(hybrid().args(["loops", "antx_tracking", "--json", "-c", "antx_hybrid_pid"]));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let doc: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let c = &doc["controllers"][0];
    assert_eq!(c["label"], "antx_hybrid_pid");
    assert_eq!(c["stable"], true);
    let roll = &c["axes"][0];
    assert_eq!(roll["axis"], "roll");
    let wc = roll["rate"]["crossover_rad_s"].as_f64().unwrap();
    assert!((wc - 45.0).abs() < 1.0, "C_d B = 45 rad/s: {wc}");
    let slow = roll["poles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["im"].as_f64().unwrap() > 0.0)
        .unwrap();
    assert!((slow["im"].as_f64().unwrap() - 2.92).abs() < 0.1, "{slow}");
    // the physical stand-in: the thesis' ANT-X PID is flagged unstable
    let dir = tempfile::tempdir().unwrap();
    let text = quad_sim::experiment::bundled::SCENARIOS
        .iter()
        .find(|(n, _)| *n == "antx_tracking")
        .unwrap()
        .1
        .replace(
            "kind = \"antx_attitude\"",
            "kind = \"antx_attitude\"\nmodel = \"physical\"",
        );
    let file = dir.path().join("physical.toml");
    std::fs::write(&file, text).unwrap();
    let o = run(hybrid().arg("loops").arg(&file));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout
            .contains("antx_hybrid_pid (antx_hybrid_pid): UNSTABLE"),
        "{}",
        o.stdout
    );
    // plots, atomically written
    let figs = dir.path().join("figs");
    let o = run(hybrid()
        .args(["loops", "yaw180_noise", "--plot", "-o"])
        .arg(&figs));
    assert_eq!(o.code, 0, "{}", o.stderr);
    for label in ["baseline", "hybrid"] {
        for ext in ["png", "svg"] {
            let p = figs.join(format!("yaw180_noise-bode-{label}.{ext}"));
            assert!(o.stdout.contains(p.to_str().unwrap()), "{p:?}");
            assert!(std::fs::metadata(&p).unwrap().len() > 1000);
        }
    }
    let hidden = std::fs::read_dir(&figs)
        .unwrap()
        .any(|e| e.unwrap().file_name().to_string_lossy().starts_with('.'));
    assert!(!hidden);
}

#[test]
fn loops_bad_input_is_one_line_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\nduration_s = 1\n[plant]\nkind = \"antx_attitude\"\nmoment_gain_rad_s2 = [450, -1, 160]\n[reference]\nkind = \"hold\"\n[[controllers]]\nkind = \"baseline\"\n",
    )
    .unwrap();
    for (args, needle) in [
        (
            vec!["loops".to_string(), bad.display().to_string()],
            "moment_gain_rad_s2".to_string(),
        ),
        (
            vec!["loops".into(), "no_such_scenario".into()],
            "no_such_scenario".into(),
        ),
        (
            vec![
                "loops".into(),
                "yaw180_noise".into(),
                "-c".into(),
                "nope".into(),
            ],
            "--controller nope".into(),
        ),
    ] {
        let o = run(hybrid().args(&args));
        assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
        assert!(o.stdout.is_empty());
        let line = o.stderr.trim_end();
        assert_eq!(line.lines().count(), 1, "{line}");
        assert!(
            line.starts_with("error: ") && line.contains(&needle),
            "{line}"
        );
    }
}
