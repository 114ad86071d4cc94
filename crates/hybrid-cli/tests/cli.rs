//! End to end: the `hybrid` binary as a user runs it. Every bundled scenario runs and logs
//! (the logs are left in `target/tmp/bundled-logs/` for the independent Python reader that
//! `scripts/test-all.sh` runs next); bad inputs give one clear message, exit code 2 and no
//! output; interrupted runs leave nothing at the output path.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests: a failed unwrap is a failed test

mod common;

use common::{hybrid, run};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const SHORT: &str = r#"
name = "short"
duration_s = 1.5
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

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

#[test]
fn every_bundled_scenario_runs_prints_its_table_and_logs() {
    let logs = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bundled-logs");
    let _ = std::fs::remove_dir_all(&logs);
    let list = run(hybrid().arg("list"));
    assert_eq!(list.code, 0, "{}", list.stderr);
    // the scenarios, then a blank line and the campaigns (tests/campaign.rs)
    let names: Vec<&str> = list
        .stdout
        .lines()
        .take_while(|l| !l.is_empty())
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(names.len(), 11, "{}", list.stdout);
    for name in &names {
        let path = logs.join(format!("{name}.mcap"));
        let o = run(hybrid().args(["run", name, "-o"]).arg(&path));
        assert_eq!(o.code, 0, "{name}: {}", o.stderr);
        let text = std::fs::read_to_string(repo().join(format!("scenarios/{name}.toml"))).unwrap();
        let scenario = quad_sim_labels(&text);
        // heading, then a Markdown table with one column per controller
        assert!(
            o.stdout
                .starts_with(&format!("{name} (bundled:{name}), seed ")),
            "{}",
            o.stdout
        );
        let header = o.stdout.lines().nth(1).unwrap();
        for label in &scenario {
            assert!(header.contains(label.as_str()), "{name}: {header}");
        }
        for metric in ["settle 10 deg [s]", "jumps", "unwinding [deg]"] {
            assert!(o.stdout.contains(metric), "{name}: {}", o.stdout);
        }
        assert!(o.stdout.contains("log: "), "{}", o.stdout);
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
    }
    assert_eq!(entries(&logs).len(), 11, "no temporary files left behind");
}

/// The controller labels of a scenario text (`label`, else `kind`), in order.
fn quad_sim_labels(text: &str) -> Vec<String> {
    let v: toml::Value = toml::from_str(text).unwrap();
    v["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c.get("label")
                .or_else(|| c.get("kind"))
                .unwrap()
                .as_str()
                .unwrap()
                .to_string()
        })
        .collect()
}

#[test]
fn json_output_is_the_documented_document_and_seeds_matter() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("short.toml");
    std::fs::write(&file, SHORT).unwrap();
    let json = |extra: &[&str]| {
        let o = run(hybrid()
            .arg("run")
            .arg(&file)
            .args(["--json", "--no-log"])
            .args(extra));
        assert_eq!(o.code, 0, "{}", o.stderr);
        serde_json::from_str::<serde_json::Value>(&o.stdout).unwrap()
    };
    let v = json(&[]);
    assert_eq!(v["format"], "hybrid-attitude.report/1");
    assert_eq!(v["scenario"], "short");
    assert_eq!(v["seed"], 0, "the default seed");
    assert_eq!(v["plant_hz"], 1000);
    assert_eq!(v["log"], serde_json::Value::Null);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["label"], "baseline");
    assert_eq!(runs[1]["kind"], "hybrid");
    assert_eq!(runs[1]["status"], "completed");
    for key in [
        "settle_time_10deg_s",
        "att_err_rms_deg",
        "jumps",
        "jump_times_s",
        "moment_sign_changes",
        "unwinding_deg",
        "pos_err_rms_m",
    ] {
        assert!(runs[0]["metrics"].get(key).is_some(), "{key}");
    }
    // a 90 deg yaw step without noise: no sign switch, within 10 deg within 1.5 s
    assert_eq!(runs[1]["metrics"]["jumps"], 0);
    assert!(runs[1]["metrics"]["first_within_10deg_s"].as_f64().unwrap() < 1.5);
    // only the named controller
    let one = json(&["--controller", "hybrid"]);
    assert_eq!(one["runs"].as_array().unwrap().len(), 1);
    assert_eq!(one["runs"][0]["metrics"], runs[1]["metrics"]);
    // the seed is applied (it is reported) and, without noise, changes nothing else
    let seeded = json(&["--seed", "7"]);
    assert_eq!(seeded["seed"], 7);
    assert_eq!(seeded["runs"][1]["metrics"], runs[1]["metrics"]);
}

#[test]
fn noisy_runs_depend_on_the_seed_and_reproduce_from_their_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("y.mcap");
    let metrics = |args: &[&str]| {
        let o = run(hybrid().args(args).args(["--json", "--quiet"]));
        assert_eq!(o.code, 0, "{}", o.stderr);
        let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        v["runs"].clone()
    };
    let a = metrics(&[
        "run",
        "yaw180_noise",
        "--seed",
        "3",
        "-o",
        log.to_str().unwrap(),
    ]);
    let b = metrics(&["run", "yaw180_noise", "--seed", "4", "--no-log"]);
    assert_ne!(a, b, "another seed, another noise realization");
    // `hybrid run LOG.mcap` runs the stored scenario (seed 3 included) again
    let again = metrics(&["run", log.to_str().unwrap(), "--no-log"]);
    assert_eq!(again, a);
}

fn assert_input_error(args: &[&str], dir: &Path, needles: &[&str]) {
    let out = dir.join("out.mcap");
    let o = run(hybrid().args(args).arg("-o").arg(&out));
    assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
    assert!(o.stdout.is_empty(), "{}", o.stdout);
    let line = o.stderr.trim_end();
    assert_eq!(line.lines().count(), 1, "one line: {line}");
    assert!(line.starts_with("error: "), "{line}");
    for n in needles {
        assert!(line.contains(n), "{args:?}: `{n}` not in: {line}");
    }
    assert!(!out.exists(), "nothing written after an input error");
}

#[test]
fn bad_inputs_name_file_place_and_reason_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let missing = dir.path().join("nope.toml");
    let missing = missing.to_str().unwrap();
    assert_input_error(&["run", missing], dir.path(), &[missing, "no such file"]);
    let f = write(
        "syntax.toml",
        &SHORT.replace("delta = 0.11", "delta = = 0.11"),
    );
    assert_input_error(
        &["run", &f],
        dir.path(),
        &[&f, "TOML syntax error at line 13, column 9"],
    );
    let f = write(
        "unknown.toml",
        &SHORT.replace("delta = 0.11", "deltaa = 0.11"),
    );
    assert_input_error(
        &["run", &f],
        dir.path(),
        &[&f, "controllers[1].deltaa", "unknown field", "line 13"],
    );
    let f = write(
        "type.toml",
        &SHORT.replace("duration_s = 1.5", "duration_s = \"long\""),
    );
    assert_input_error(&["run", &f], dir.path(), &[&f, "duration_s", "line 3"]);
    let f = write("nan.toml", &SHORT.replace("delta = 0.11", "delta = nan"));
    assert_input_error(
        &["run", &f],
        dir.path(),
        &[&f, "controllers[1].delta", "finite"],
    );
    let f = write("range.toml", &SHORT.replace("delta = 0.11", "delta = -0.5"));
    assert_input_error(&["run", &f], dir.path(), &[&f, "controllers[1].delta"]);
    let f = write("ok.toml", SHORT);
    assert_input_error(
        &["run", &f, "--controller", "hybird"],
        dir.path(),
        &[
            "--controller hybird",
            "no such controller",
            "baseline, hybrid",
        ],
    );
    // `check` says the same, without running
    let o = run(hybrid().args(["check", &f, missing]));
    assert_eq!(o.code, 2);
    assert!(o.stdout.contains("ok.toml: ok: `short`"), "{}", o.stdout);
    assert!(o.stderr.contains("no such file"), "{}", o.stderr);
    let o = run(hybrid().args(["check", "yaw180_noise", &f]));
    assert_eq!(o.code, 0, "{}", o.stderr);
    // usage errors are clap's, also exit 2
    assert_eq!(run(hybrid().args(["run"])).code, 2);
    assert_eq!(run(hybrid().args(["frobnicate"])).code, 2);
    assert_eq!(run(hybrid().args(["run", &f, "--truth-hz", "0"])).code, 2);
    assert_eq!(
        entries(dir.path())
            .iter()
            .filter(|n| n.ends_with(".mcap"))
            .count(),
        0
    );
}

/// A campaign file given by a bare name names the current directory when its scenario is
/// neither there nor bundled (it printed "no such file in  and ...").
#[test]
fn a_campaign_in_the_current_directory_says_where_its_scenario_was_looked_for() {
    let dir = tempfile::tempdir().unwrap();
    let text = "name = \"c\"\nscenario = \"nope\"\nseeds = 2\n";
    std::fs::write(dir.path().join("c.toml"), text).unwrap();
    let o = run(hybrid()
        .current_dir(dir.path())
        .args(["campaign", "c.toml", "-q", "--no-plots"]));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains(
            "c.toml: scenario: `nope`: no such file in the current directory and no bundled scenario"
        ),
        "{}",
        o.stderr
    );
    assert_eq!(entries(dir.path()), ["c.toml"], "nothing written");
}

/// `hybrid check` tells a campaign file (a top-level `scenario`) from a scenario file and
/// validates either; one bad argument is one line on stderr, several end with a count.
#[test]
fn check_validates_campaigns_too_and_says_one_line_per_error() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(hybrid().args(["check", "delta_sweep"]));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(
        o.stdout.trim(),
        "delta_sweep: ok: campaign `delta_sweep` (scenario bundled:yaw180_noise): 2800 runs = 14 groups x 200 seeds"
    );
    let campaign = dir.path().join("c.toml");
    std::fs::write(
        &campaign,
        "name = \"c\"\nscenario = \"yaw180_noise\"\nseeds = 3\ncontrollers = [\"hybrid\"]\n",
    )
    .unwrap();
    let c = campaign.to_str().unwrap();
    let o = run(hybrid().args(["check", c]));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains(
            ": ok: campaign `c` (scenario bundled:yaw180_noise): 3 runs = 1 groups x 3 seeds"
        ),
        "{}",
        o.stdout
    );
    // A campaign's own error, not a scenario parser's complaint about `controllers`.
    std::fs::write(
        &campaign,
        "name = \"c\"\nscenario = \"yaw180_noise\"\nseeds = 0\n",
    )
    .unwrap();
    let o = run(hybrid().args(["check", c]));
    assert_eq!(o.code, 2);
    assert_eq!(o.stderr.lines().count(), 1, "{}", o.stderr);
    assert!(
        o.stderr.starts_with(&format!("error: {c}: seeds")),
        "{}",
        o.stderr
    );
    // Several: each error, then the count.
    let o = run(hybrid().args(["check", c, "yaw180_noise", "absent.toml"]));
    assert_eq!(o.code, 2);
    let lines: Vec<&str> = o.stderr.lines().collect();
    assert_eq!(lines.len(), 3, "{}", o.stderr);
    assert_eq!(lines[2], "error: 2 of 3 files are not valid");
    assert!(
        o.stdout.contains("yaw180_noise: ok: `yaw180_noise`"),
        "{}",
        o.stdout
    );
}

/// `hybrid run SCENARIO -o OUT` (stderr piped), handed back once its temporary log file
/// exists beside `out`.
fn start_logging(scenario: &Path, out: &Path) -> std::process::Child {
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hybrid"))
        .arg("run")
        .arg(scenario)
        .arg("-o")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let dir = out.parent().unwrap();
    let started = Instant::now();
    while !entries(dir).iter().any(|n| n.ends_with(".part")) {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its log was being written; make it longer"
        );
        assert!(started.elapsed() < Duration::from_secs(300));
        std::thread::sleep(Duration::from_millis(2));
    }
    child
}

/// Start a run that takes a while to write its log, wait until its temporary file exists,
/// send `signal`, and return the exit status and the directory's contents.
fn interrupt_while_writing(signal: &str) -> (Option<i32>, Vec<String>) {
    let dir = tempfile::tempdir().unwrap();
    let scenario = circle_lasting(dir.path(), 90);
    let out = dir.path().join("long.mcap");
    let mut child = start_logging(&scenario, &out);
    let pid = child.id().to_string();
    let status = std::process::Command::new("kill")
        .args([signal, &pid])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    assert!(!out.exists(), "no file at the output path after {signal}");
    let left = entries(dir.path())
        .into_iter()
        .filter(|n| n != "circle90.toml")
        .collect();
    (code, left)
}

#[test]
fn ctrl_c_while_logging_exits_130_and_cleans_up() {
    let (code, left) = interrupt_while_writing("-INT");
    assert_eq!(code, Some(130));
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_killed_run_leaves_only_a_hidden_partial_file() {
    let (code, left) = interrupt_while_writing("-KILL");
    assert_eq!(code, None, "killed by the signal");
    assert!(
        left.iter()
            .all(|n| n.starts_with(".long.mcap.") && n.ends_with(".part")),
        "{left:?}"
    );
}

#[test]
fn plot_writes_png_and_svg_figures() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("short.toml");
    std::fs::write(&file, SHORT).unwrap();
    let figs = dir.path().join("figs");
    let o = run(hybrid().arg("plot").arg(&file).arg("-o").arg(&figs));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let written: Vec<&str> = o.stdout.lines().collect();
    for fig in ["quat-error", "euler", "rates", "command", "logic"] {
        for ext in ["png", "svg"] {
            let p = figs.join(format!("short-{fig}.{ext}"));
            assert!(
                written.contains(&p.to_str().unwrap()),
                "{p:?} in {written:?}"
            );
            assert!(std::fs::metadata(&p).unwrap().len() > 1000);
        }
    }
    assert!(!entries(&figs).iter().any(|n| n.starts_with('.')));
}

#[test]
fn bad_log_options_name_their_flag_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    assert_input_error(
        &["run", "yaw180_noise", "--compression-level", "23"],
        d,
        &["--compression-level", "23", "zstd", "0 to 22"],
    );
    assert_input_error(
        &[
            "run",
            "yaw180_noise",
            "--compression",
            "lz4",
            "--compression-level",
            "13",
        ],
        d,
        &["--compression-level", "lz4", "0 to 12"],
    );
    assert_input_error(
        &["run", "yaw180_noise", "--chunk-size", "0"],
        d,
        &["--chunk-size", "0 bytes", "out of range"],
    );
    // two bad options: the first one checked is the one named
    assert_input_error(
        &[
            "run",
            "yaw180_noise",
            "--chunk-size",
            "0",
            "--compression-level",
            "30",
        ],
        d,
        &["--chunk-size: chunk size 0 bytes"],
    );
    // clap's own refusals are usage errors too
    let o = run(hybrid().args(["run", "yaw180_noise", "--log-format", "xml"]));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("protobuf") && o.stderr.contains("json"),
        "{}",
        o.stderr
    );
}

#[test]
fn a_log_in_either_format_reruns_to_the_same_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let metrics = |args: &[&str]| {
        let o = run(hybrid().args(args).args(["--json", "--quiet"]));
        assert_eq!(o.code, 0, "{}", o.stderr);
        let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        v["runs"].clone()
    };
    for format in ["protobuf", "json"] {
        let log = dir.path().join(format!("{format}.mcap"));
        let log = log.to_str().unwrap();
        let first = metrics(&["run", "yaw180_noise", "-o", log, "--log-format", format]);
        let bytes = std::fs::read(log).unwrap();
        let stored = hybrid_mcap::read_stored_run(&bytes).unwrap();
        assert!(stored.scenario_toml.contains("yaw180_noise"));
        assert_eq!(metrics(&["run", log, "--no-log"]), first, "{format}");
    }
}

/// A scenario with an external controller entry: `check` accepts it, `run` refuses it
/// before writing anything (exit 2, naming the controller and how to bind it), `loops`
/// refuses it with the reason, and the scenario's own laws still run alone.
#[test]
fn an_external_entry_is_checked_but_not_run_by_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ext.toml");
    std::fs::write(
        &path,
        "name = \"ext\"\nduration_s = 0.1\n[plant]\nkind = \"antx_attitude\"\n[reference]\n\
         kind = \"hold\"\nattitude_euler_deg = [0, 0, 170]\n[[controllers]]\nkind = \"hybrid\"\n\
         [[controllers]]\nkind = \"external\"\nlabel = \"mine\"\nlevel = \"moments\"\n",
    )
    .unwrap();
    let o = run(hybrid().arg("check").arg(&path));
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("controllers: hybrid, mine"),
        "{}",
        o.stdout
    );
    let log = dir.path().join("ext.mcap");
    let o = run(hybrid().arg("run").arg(&path).arg("-o").arg(&log));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("controller `mine` is external"),
        "{}",
        o.stderr
    );
    assert!(
        o.stderr.contains("external={\"mine\": obj}"),
        "{}",
        o.stderr
    );
    assert_eq!(entries(dir.path()), ["ext.toml"], "nothing written");
    let o = run(hybrid().arg("loops").arg(&path));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("needs a linear model"), "{}", o.stderr);
    let o = run(hybrid()
        .args(["run", "--controller", "hybrid", "--no-log", "--quiet"])
        .arg(&path));
    assert_eq!(o.code, 0, "{}", o.stderr);
    // A missing level is one error naming the key.
    std::fs::write(
        &path,
        "name = \"ext\"\nduration_s = 0.1\n[plant]\nkind = \"antx_attitude\"\n[reference]\nkind = \"hold\"\nattitude_euler_deg = [0, 0, 90]\n\
         [[controllers]]\nkind = \"external\"\n",
    )
    .unwrap();
    let o = run(hybrid().arg("check").arg(&path));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("controllers[0].level: missing"),
        "{}",
        o.stderr
    );
}

/// `scenarios/antx_circle.toml` lasting `seconds`, written in `dir`; its path.
fn circle_lasting(dir: &Path, seconds: u64) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/antx_circle.toml")).unwrap();
    let path = dir.join(format!("circle{seconds}.toml"));
    let text = text.replace("duration_s = ", &format!("duration_s = {seconds} # was "));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_log_larger_than_its_disk_is_refused_before_the_run_starts() {
    // 9 10^6 s (9 10^9 plant steps, below the scenario's limit of 10^10): about 2 TB of
    // log, more than a test machine has free
    let dir = tempfile::tempdir().unwrap();
    let scenario = circle_lasting(dir.path(), 9_000_000);
    let out = dir.path().join("logs/huge.mcap");
    let started = Instant::now();
    let o = run(hybrid().arg("run").arg(&scenario).arg("-o").arg(&out));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "refused before the run"
    );
    let line = o.stderr.trim();
    assert_eq!(line.lines().count(), 1, "{line}");
    for words in [
        "huge.mcap: the log needs about ",
        " GB and its file system has ",
        " free; run with --no-log, a lower --truth-hz, or a shorter duration_s",
    ] {
        assert!(line.contains(words), "{words:?} in {line}");
    }
    assert!(!out.parent().unwrap().exists(), "nothing created");
    // the default output, runs/NAME.mcap relative to a directory without runs/ yet
    let o = run(hybrid()
        .current_dir(dir.path())
        .arg("run")
        .arg(scenario.file_name().unwrap()));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr
            .contains("runs/antx_circle.mcap: the log needs about "),
        "{}",
        o.stderr
    );
    assert!(!dir.path().join("runs").exists(), "nothing created");
}

#[test]
fn a_long_run_without_a_log_runs_and_ctrl_c_stops_it_with_130() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = circle_lasting(dir.path(), 1_000_000);
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hybrid"))
        .arg("run")
        .arg(&scenario)
        .arg("--no-log")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "still running");
    let pid = child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
}

/// A tmpfs of `size` mounted on a fresh directory, unmounted when dropped; `None` where
/// this process may not mount (not root, or in a container that forbids it).
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn mount(size: &str) -> Option<Self> {
        let dir = tempfile::tempdir().unwrap();
        let mounted = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        mounted.then_some(Self { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg(self.dir.path())
            .status();
    }
}

#[test]
fn a_disk_that_fills_up_during_the_run_is_an_output_error_and_leaves_nothing() {
    let Some(disk) = SmallDisk::mount("24m") else {
        // CI runs as root and sets this: there the test must run
        assert!(
            std::env::var_os("HYBRID_REQUIRE_MOUNT").is_none(),
            "HYBRID_REQUIRE_MOUNT is set but a tmpfs cannot be mounted"
        );
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // 60 s: about 15 MB of log, which fits when the run starts
    let scenario = circle_lasting(dir.path(), 60);
    let out = disk.path().join("circle.mcap");
    let child = start_logging(&scenario, &out);
    // then something else fills the disk
    let mut filler = std::fs::File::create(disk.path().join("filler")).unwrap();
    let block = vec![0u8; 1 << 20];
    while std::io::Write::write_all(&mut filler, &block).is_ok() {}
    drop(filler);
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "writing {}: no space left on device",
            out.display()
        )),
        "{stderr}"
    );
    assert_eq!(
        entries(disk.path()),
        ["filler"],
        "the partial log is removed"
    );
}
