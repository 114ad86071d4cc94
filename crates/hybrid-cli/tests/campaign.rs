//! End to end: `hybrid campaign` as a user runs it. Every bundled campaign runs (with few
//! seeds) and writes its files; CSV and Parquet hold the same table; the numbers depend
//! neither on the thread count nor on where the campaign comes from; a replayed run and a
//! failed run's scenario file give the campaign row's metrics bit for bit; bad input exits 2
//! with one line and writes nothing; Ctrl-C exits 130 and writes nothing.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failed test

mod common;

use common::{Out, hybrid, run};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

/// `hybrid campaign ARGS -o DIR -q`, which must succeed.
fn campaign(args: &[&str], dir: &Path) -> Out {
    let o = run(hybrid()
        .arg("campaign")
        .args(args)
        .arg("-o")
        .arg(dir)
        .arg("-q"));
    assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
    o
}

/// A CSV file as its header and its records.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_string)
        .collect();
    let rows = reader
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// The column names `quad_sim::experiment::campaign::columns` gives.
fn column_names() -> Vec<String> {
    quad_sim::experiment::campaign::columns(&[])
        .into_iter()
        .map(|c| c.name)
        .collect()
}

fn groups(name: &str) -> usize {
    quad_sim::Campaign::resolve(name).unwrap().0.groups.len()
}

#[test]
fn every_bundled_campaign_runs_and_writes_its_files() {
    let root = tempfile::tempdir().unwrap();
    assert_eq!(quad_sim::experiment::bundled::CAMPAIGNS.len(), 7);
    for (name, _) in quad_sim::experiment::bundled::CAMPAIGNS {
        let dir = root.path().join(name);
        let o = campaign(&[name, "--seeds", "8"], &dir);
        let n = groups(name);
        let first = o.stdout.lines().next().unwrap();
        assert!(
            first.starts_with(&format!("{name} (bundled:{name}")),
            "{first}"
        );
        assert!(
            first.contains(&format!("{} runs = {n} groups x 8 seeds", n * 8)),
            "{first}"
        );
        assert!(first.contains("success: within"), "{first}");
        assert!(o.stdout.contains("| success % |"), "{}", o.stdout);
        assert!(o.stdout.contains("runs/s"), "{}", o.stdout);
        assert!(o.stdout.contains(&format!("wrote {}", dir.display())));

        let (header, rows) = read_csv(&dir.join("runs.csv"));
        // a column per [sweep] path, after the named settings
        let mut expected_columns = column_names();
        let at = expected_columns
            .iter()
            .position(|c| c == "rate_norm_rad_s")
            .unwrap();
        let resolved = quad_sim::Campaign::resolve(name).unwrap().0;
        for (k, (path, _)) in resolved.groups[0].setting.parameters.iter().enumerate() {
            expected_columns.insert(at + 1 + k, path.clone());
        }
        assert_eq!(header, expected_columns, "{name}");
        assert_eq!(rows.len(), n * 8, "{name}");
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(row[0], i.to_string(), "run ids in order");
        }
        let (summary_header, summary) = read_csv(&dir.join("summary.csv"));
        assert_eq!(summary.len(), n, "{name}");
        assert_eq!(summary_header[0], "group");
        assert!(summary_header.contains(&"failed_seeds".to_string()));
        let toml = std::fs::read_to_string(dir.join("campaign.toml")).unwrap();
        let again = quad_sim::Campaign::from_toml_named(&toml, "campaign.toml", None).unwrap();
        assert_eq!(again.seeds(), 8);
        assert_eq!(again.groups.len(), n);

        let plots = dir.join("plots");
        let mut expected = vec!["settle_cdf.png"];
        if again.swept.noise_level {
            expected.push("success_vs_noise.png");
        }
        if again.swept.delta {
            expected.push("delta_tradeoff.png");
        }
        if !again.swept.parameters.is_empty() {
            expected.push("success_vs_sweep.png");
        }
        if again.file.initial_attitude.is_some() {
            expected.push("error_vs_initial.png");
        }
        let mut found = entries(&plots);
        found.sort();
        expected.sort();
        assert_eq!(found, expected, "{name}");
        for f in &found {
            assert!(std::fs::metadata(plots.join(f)).unwrap().len() > 10_000);
        }
        assert!(
            !entries(&dir).iter().any(|n| n.starts_with('.')),
            "no temporary files left"
        );
    }
}

fn entries(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(d) => d
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// A Parquet field as the CSV writes it.
fn field_text(f: &parquet::record::Field) -> String {
    use parquet::record::Field;
    match f {
        Field::Null => String::new(),
        Field::Bool(b) => b.to_string(),
        Field::ULong(x) => x.to_string(),
        Field::Double(x) => x.to_string(),
        Field::Str(s) => s.clone(),
        other => panic!("unexpected field {other:?}"),
    }
}

#[test]
fn parquet_holds_the_csv_table() {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let root = tempfile::tempdir().unwrap();
    let (csv_dir, pq_dir) = (root.path().join("csv"), root.path().join("pq"));
    // the baseline has no delta: null in Parquet, empty in CSV
    campaign(&["delta_sweep", "--seeds", "3", "--no-plots"], &csv_dir);
    campaign(
        &[
            "delta_sweep",
            "--seeds",
            "3",
            "--no-plots",
            "--format",
            "parquet",
        ],
        &pq_dir,
    );
    assert!(!pq_dir.join("runs.csv").exists());
    let (header, rows) = read_csv(&csv_dir.join("runs.csv"));
    let file = std::fs::File::open(pq_dir.join("runs.parquet")).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let meta = reader.metadata().file_metadata();
    assert_eq!(meta.num_rows() as usize, rows.len());
    let names: Vec<String> = meta
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(names, header);
    let toml = meta
        .key_value_metadata()
        .unwrap()
        .iter()
        .find(|kv| kv.key == "hybrid_attitude.campaign")
        .and_then(|kv| kv.value.clone())
        .unwrap();
    assert_eq!(
        toml,
        std::fs::read_to_string(csv_dir.join("campaign.toml")).unwrap()
    );
    let mut n = 0;
    let mut nulls = 0;
    for (i, row) in reader.get_row_iter(None).unwrap().enumerate() {
        let row = row.unwrap();
        let cells: Vec<String> = row
            .get_column_iter()
            .map(|(_, f)| {
                nulls += usize::from(matches!(f, parquet::record::Field::Null));
                field_text(f)
            })
            .collect();
        assert_eq!(cells, rows[i], "row {i}");
        n += 1;
    }
    assert_eq!(n, rows.len());
    assert!(nulls > 0, "undefined values are nulls");
}

#[test]
fn the_numbers_depend_neither_on_threads_nor_on_where_the_campaign_comes_from() {
    let root = tempfile::tempdir().unwrap();
    let one = root.path().join("one");
    let two = root.path().join("two");
    campaign(
        &[
            "noise_sweep",
            "--seeds",
            "4",
            "--threads",
            "1",
            "--no-plots",
        ],
        &one,
    );
    campaign(
        &[
            "noise_sweep",
            "--seeds",
            "4",
            "--threads",
            "2",
            "--plot-format",
            "svg",
        ],
        &two,
    );
    let bytes = |dir: &Path, f: &str| std::fs::read(dir.join(f)).unwrap();
    assert_eq!(bytes(&one, "runs.csv"), bytes(&two, "runs.csv"));
    assert_eq!(bytes(&one, "summary.csv"), bytes(&two, "summary.csv"));
    assert!(!one.join("plots").exists(), "--no-plots");
    let mut svgs = entries(&two.join("plots"));
    svgs.sort();
    assert_eq!(svgs, ["settle_cdf.svg", "success_vs_noise.svg"]);
    // the written campaign.toml is self-contained: it reruns to the same numbers
    let again = root.path().join("again");
    let toml = two.join("campaign.toml");
    let o = campaign(&[toml.to_str().unwrap(), "--no-plots"], &again);
    assert!(
        o.stdout
            .starts_with(&format!("noise_sweep ({}", toml.display())),
        "{}",
        o.stdout
    );
    assert_eq!(bytes(&one, "runs.csv"), bytes(&again, "runs.csv"));
    assert_eq!(bytes(&one, "summary.csv"), bytes(&again, "summary.csv"));
}

/// The metrics of a `--json` report's first run, as CSV column name -> cell.
fn json_metrics(stdout: &str) -> BTreeMap<String, String> {
    let v: serde_json::Value = serde_json::from_str(stdout).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1);
    let mut out = BTreeMap::new();
    for (k, value) in runs[0]["metrics"].as_object().unwrap() {
        let text = |x: &serde_json::Value| match x {
            serde_json::Value::Null => String::new(),
            serde_json::Value::Number(n) if n.is_u64() => n.to_string(),
            serde_json::Value::Number(n) => n.as_f64().unwrap().to_string(),
            other => panic!("{k}: {other}"),
        };
        match value {
            serde_json::Value::Array(_) if k == "jump_times_s" => {}
            serde_json::Value::Array(a) => {
                assert_eq!(a.len(), 3, "{k}");
                for (axis, x) in ["roll", "pitch", "yaw"].iter().zip(a) {
                    out.insert(format!("{k}_{axis}"), text(x));
                }
            }
            x => {
                out.insert(k.clone(), text(x));
            }
        }
    }
    out
}

/// Compare a run's JSON metrics with its campaign row, bit for bit (floats are written in
/// their shortest round-trip form by both).
fn assert_same_metrics(json: &BTreeMap<String, String>, header: &[String], row: &[String]) {
    let mut compared = 0;
    for (k, v) in json {
        let i = header.iter().position(|h| h == k);
        let Some(i) = i else {
            panic!("metric {k} is not a column of runs.csv");
        };
        let (a, b) = (v.parse::<f64>(), row[i].parse::<f64>());
        match (a, b) {
            (Ok(a), Ok(b)) => assert_eq!(a.to_bits(), b.to_bits(), "{k}: {v} vs {}", row[i]),
            _ => assert_eq!(v, &row[i], "{k}"),
        }
        compared += 1;
    }
    assert!(compared > 20, "{compared} metrics");
}

#[test]
fn replayed_runs_and_failed_scenarios_give_the_campaign_rows_metrics() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("band");
    let o = campaign(&["adversarial_band", "--seeds", "8", "--no-plots"], &dir);
    let (header, rows) = read_csv(&dir.join("runs.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let failed: Vec<&Vec<String>> = rows
        .iter()
        .filter(|r| r[col("success")] == "false")
        .collect();
    assert!(
        failed.iter().any(|r| r[col("controller")] == "baseline"),
        "the adversary holds the baseline in some runs: {}",
        o.stdout
    );
    assert!(o.stdout.contains("failed: baseline: "), "{}", o.stdout);
    assert!(
        o.stdout
            .contains("replay one: hybrid campaign adversarial_band --seeds 8 --replay "),
        "{}",
        o.stdout
    );
    // failed/run-ID.toml: plain scenarios, one per failed run (at most 10 per group)
    let files = entries(&dir.join("failed"));
    assert_eq!(files.len(), failed.len().min(10));
    for r in failed.iter().take(2) {
        let id = &r[col("run")];
        let file = dir.join("failed").join(format!("run-{id}.toml"));
        assert!(files.contains(&format!("run-{id}.toml")));
        let o = run(hybrid()
            .arg("run")
            .arg(&file)
            .args(["--json", "--no-log", "-q"]));
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert_same_metrics(&json_metrics(&o.stdout), &header, r);
    }
    // --replay: a failed baseline run and a hybrid run
    let hybrid_row = rows
        .iter()
        .find(|r| r[col("controller")] == "hybrid")
        .unwrap();
    for r in [failed[0], hybrid_row] {
        let id = &r[col("run")];
        let log = root.path().join(format!("replay-{id}.mcap"));
        let o = run(hybrid()
            .args([
                "campaign",
                "adversarial_band",
                "--seeds",
                "8",
                "--replay",
                id,
            ])
            .args(["--json", "-q", "--log"])
            .arg(&log));
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert_same_metrics(&json_metrics(&o.stdout), &header, r);
        assert!(std::fs::metadata(&log).unwrap().len() > 1000);
    }
    // the replay's table is `hybrid run`'s
    let id = &failed[0][col("run")];
    let table = run(hybrid()
        .args([
            "campaign",
            "adversarial_band",
            "--seeds",
            "8",
            "--replay",
            id,
        ])
        .args(["-q", "--no-log"]));
    assert_eq!(table.code, 0, "{}", table.stderr);
    let file = dir.join("failed").join(format!("run-{id}.toml"));
    let alone = run(hybrid().arg("run").arg(&file).args(["--no-log", "-q"]));
    assert!(
        table.stdout.starts_with(&format!(
            "adversarial_band-run{id} (bundled:adversarial_band run {id}), seed "
        )),
        "{}",
        table.stdout
    );
    let body = |s: &str| s.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&table.stdout), body(&alone.stdout));
    assert!(table.stdout.contains("| jumps "), "{}", table.stdout);
}

/// `hybrid campaign ARGS -o DIR`: exit 2, one line naming each of `needles`, nothing written.
fn assert_input_error(args: &[&str], needles: &[&str]) {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let o = run(hybrid().arg("campaign").args(args).arg("-o").arg(&out));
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

const SMALL: &str = r#"
name = "small"
scenario = "yaw180_noise"
seeds = 2
delta = [0.05, 0.11]

[success]
within_deg = 10
"#;

#[test]
fn bad_input_exits_2_with_one_line_naming_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let ok = write("ok.toml", SMALL);
    let unknown = write(
        "unknown.toml",
        &SMALL.replace("seeds = 2", "seedz = 2\nseeds = 2"),
    );
    assert_input_error(&[&unknown], &[&unknown, "seedz", "unknown field"]);
    let negative = write("negative.toml", &SMALL.replace("[0.05, 0.11]", "-1"));
    assert_input_error(&[&negative], &[&negative, "delta", "must be >= 0"]);
    let band = write(
        "band.toml",
        &SMALL.replace("within_deg = 10", "within_deg = 7"),
    );
    assert_input_error(&[&band], &[&band, "success.within_deg", "5 or 10"]);
    let scenario = write("scenario.toml", &SMALL.replace("yaw180_noise", "nonesuch"));
    assert_input_error(&[&scenario], &[&scenario, "scenario", "nonesuch"]);
    assert_input_error(&["nonesuch"], &["nonesuch", "no bundled campaign"]);
    assert_input_error(&[&ok, "--seeds", "0"], &[&ok, "seeds", "--seeds 0", ">= 1"]);
    assert_input_error(
        &["yaw180_seeds", "--seeds", "0"],
        &["scenarios/campaigns/yaw180_seeds.toml (bundled)", "seeds"],
    );
    let o = run(hybrid().args(["campaign", &ok, "--replay", "99", "--no-log"]));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("--replay 99: no such run"),
        "{}",
        o.stderr
    );
    // usage errors are clap's, also exit 2
    assert_eq!(
        run(hybrid().args(["campaign", &ok, "--threads", "0"])).code,
        2
    );
    assert_eq!(
        run(hybrid().args(["campaign", &ok, "--log", "x.mcap"])).code,
        2
    );
    // an output directory that is a file
    let o = run(hybrid().args(["campaign", &ok, "-o", &ok]));
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("is a file"), "{}", o.stderr);
}

#[test]
fn list_shows_the_bundled_campaigns() {
    let o = run(hybrid().arg("list"));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let (_, campaigns) = o.stdout.split_once("\n\n").unwrap();
    let names: Vec<&str> = campaigns
        .lines()
        .skip(1)
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    let bundled: Vec<&str> = quad_sim::experiment::bundled::CAMPAIGNS
        .iter()
        .map(|(n, _)| *n)
        .collect();
    assert_eq!(names, bundled);
    assert!(o.stdout.contains("runs)"), "{}", o.stdout);
}

#[test]
fn ctrl_c_stops_a_campaign_with_130_and_writes_nothing() {
    let root = tempfile::tempdir().unwrap();
    let out: PathBuf = root.path().join("out");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("hybrid"))
        .args(["campaign", "yaw180_seeds", "--seeds", "100000", "-o"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "still running");
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130));
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "stopped promptly"
    );
    assert!(!out.exists(), "nothing written");
}
