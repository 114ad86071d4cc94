//! Hostile input, end to end: names that would leave their output directory, records and
//! campaigns past the memory budget, damaged logs read (not written), stale temporary
//! files; each ends with exit 2 and one line naming the file, the field and the problem.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failed test

mod common;

use common::{hybrid, run};
use std::path::Path;

const SHORT: &str = r#"
name = "short"
duration_s = 0.05
[plant]
kind = "antx_attitude"
[reference]
kind = "hold"
attitude_euler_deg = [0, 0, 90]
[[controllers]]
kind = "baseline"
[[controllers]]
kind = "hybrid"
delta = 0.11
"#;

/// Exit 2, one line, containing every `want`.
fn refused(o: &common::Out, want: &[&str]) {
    assert_eq!(o.code, 2, "stdout {}\nstderr {}", o.stdout, o.stderr);
    let text = o.stderr.trim_end();
    assert_eq!(text.lines().count(), 1, "{text}");
    for w in want {
        assert!(text.contains(w), "{text}\nlacks {w:?}");
    }
}

/// Every file under `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

#[test]
fn scenario_names_cannot_leave_the_runs_directory() {
    let root = tempfile::tempdir().unwrap();
    let work = root.path().join("work");
    std::fs::create_dir(&work).unwrap();
    let long = "n".repeat(201);
    for name in [
        "../escape",
        "/tmp/abs",
        "a/b",
        ".hidden",
        "nul\\u0000x",
        "",
        &long,
    ] {
        let text = SHORT.replace("name = \"short\"", &format!("name = \"{name}\""));
        let file = work.join("s.toml");
        std::fs::write(&file, &text).unwrap();
        let o = run(hybrid().current_dir(&work).arg("run").arg("s.toml"));
        refused(&o, &["s.toml", "name: must be 1 to 200 letters, digits"]);
    }
    assert_eq!(
        files(root.path()),
        ["work/s.toml"],
        "nothing written anywhere"
    );
}

#[test]
fn a_stored_log_with_a_bad_name_is_refused_too() {
    let dir = tempfile::tempdir().unwrap();
    let mut scenario = quad_sim::Scenario::from_toml(SHORT).unwrap();
    let runs = quad_sim::run_all(&scenario).unwrap();
    scenario.file.name = "../../escape".into();
    let log = dir.path().join("evil.mcap");
    hybrid_mcap::write_file(
        &log,
        &scenario,
        "evil",
        &runs,
        &hybrid_mcap::LogOptions::default(),
        &mut |_, _| std::ops::ControlFlow::Continue(()),
    )
    .unwrap();
    let work = dir.path().join("work");
    std::fs::create_dir(&work).unwrap();
    let o = run(hybrid().current_dir(&work).arg("run").arg(&log));
    refused(&o, &["evil.mcap (stored scenario.toml)", "name: must be"]);
    assert!(files(dir.path()).iter().all(|f| !f.contains("escape")));
}

#[test]
fn a_damaged_log_is_said_to_be_read_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("good.mcap");
    let o = run(hybrid()
        .arg("run")
        .arg("-q")
        .arg(write_short(dir.path()))
        .arg("-o")
        .arg(&good));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = run(hybrid().arg("run").arg(&cut).arg("--no-log"));
    refused(&o, &["cut.mcap", "reading MCAP"]);
    assert!(!o.stderr.contains("writing"), "{}", o.stderr);
}

fn write_short(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("short.toml");
    std::fs::write(&path, SHORT).unwrap();
    path
}

#[test]
fn records_past_the_memory_budget_are_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let long = dir.path().join("long.toml");
    std::fs::write(
        &long,
        SHORT.replace("duration_s = 0.05", "duration_s = 1e6"),
    )
    .unwrap();
    // 1e9 steps x 297 bytes x 2 runs: 553 GiB.
    let o = run(hybrid()
        .arg("plot")
        .arg(&long)
        .arg("-o")
        .arg(dir.path().join("p")));
    refused(
        &o,
        &[
            "short: duration_s: recording 1000000000 plant steps of 2 runs would take 553.2 GiB",
            "memory budget of 8.0 GiB",
            "HYBRID_MEMORY_BUDGET",
        ],
    );
    // A small budget refuses a small run; a bad one is named.
    let short = write_short(dir.path());
    let o = run(hybrid()
        .env("HYBRID_MEMORY_BUDGET", "1KiB")
        .arg("plot")
        .arg(&short)
        .arg("-o")
        .arg(dir.path().join("p")));
    refused(&o, &["memory budget of 1.0 KiB"]);
    let o = run(hybrid()
        .env("HYBRID_MEMORY_BUDGET", "plenty")
        .arg("plot")
        .arg(&short)
        .arg("-o")
        .arg(dir.path().join("p")));
    refused(&o, &["HYBRID_MEMORY_BUDGET=\"plenty\" is not a size"]);
    // `hybrid run` keeps no record: the budget does not apply to it.
    let o = run(hybrid()
        .env("HYBRID_MEMORY_BUDGET", "1KiB")
        .arg("run")
        .arg("-q")
        .arg(&short)
        .arg("--no-log"));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!dir.path().join("p").exists());
}

#[test]
fn a_campaign_past_the_budget_is_refused_with_its_size() {
    let dir = tempfile::tempdir().unwrap();
    write_short(dir.path());
    let campaign = dir.path().join("c.toml");
    std::fs::write(
        &campaign,
        "name = \"c\"\nscenario = \"short.toml\"\nseeds = 1000\n[success]\nwithin_deg = 10\nby_s = 0.05\n",
    )
    .unwrap();
    let o = run(hybrid()
        .env("HYBRID_MEMORY_BUDGET", "100KiB")
        .arg("campaign")
        .arg(&campaign)
        .arg("-q")
        .arg("-o")
        .arg(dir.path().join("out")));
    refused(
        &o,
        &["seeds: 2000 runs would keep 5.9 MiB of rows", "100.0 KiB"],
    );
}

#[test]
fn stale_temporary_files_are_removed_and_never_read_as_output() {
    let dir = tempfile::tempdir().unwrap();
    let short = write_short(dir.path());
    let runs = dir.path().join("runs");
    std::fs::create_dir(&runs).unwrap();
    // A killed run's leftover (an hour and more old) and a live one's (fresh).
    let stale = runs.join(".out.mcap.AbCdEf.part");
    let fresh = runs.join(".out.mcap.GhIjKl.part");
    std::fs::write(&stale, b"half a log").unwrap();
    std::fs::write(&fresh, b"a log being written").unwrap();
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(2 * 3600);
    std::fs::File::options()
        .write(true)
        .open(&stale)
        .unwrap()
        .set_modified(old)
        .unwrap();
    let o = run(hybrid()
        .arg("run")
        .arg("-q")
        .arg(&short)
        .arg("-o")
        .arg(runs.join("out.mcap")));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!stale.exists(), "the stale leftover is removed");
    assert!(fresh.exists(), "a live write's file is left alone");
    // A .part file is not a log.
    let o = run(hybrid().arg("run").arg(&fresh).arg("--no-log"));
    assert_eq!(o.code, 2, "{}", o.stderr);
}
