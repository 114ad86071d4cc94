//! End to end: `hybrid margins` as a user runs it. The bundled margin campaign prints its
//! table and writes its files (the per-seed table, the summary, the campaign, two plots);
//! `--json` prints the summaries; bad input exits 2 with one line and writes nothing.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // tests: a panic is a failed test

mod common;

use common::{hybrid, run};

#[test]
fn the_bundled_margin_campaign_prints_its_table_and_writes_its_files() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("m");
    let o = run(hybrid()
        .args(["margins", "robustness_margins", "--seeds", "1", "-q", "-o"])
        .arg(&dir));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let lines: Vec<&str> = o.stdout.lines().collect();
    assert!(lines[0].starts_with("robustness_margins (bundled:robustness_margins"));
    assert!(lines[0].contains("6 families x 3 groups x 1 seeds = 18 searches"));
    assert!(lines[1].starts_with("family") && lines[1].contains("baseline"));
    for family in [
        "noise",
        "adversarial",
        "delay",
        "wind",
        "inertia",
        "motor_loss",
    ] {
        assert!(
            lines.iter().any(|l| l.starts_with(family)),
            "{family}: {}",
            o.stdout
        );
    }
    let csv = std::fs::read_to_string(dir.join("margins.csv")).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("family,parameter,group,controller,seed,margin,bracket,runs")
    );
    assert_eq!(csv.lines().count(), 1 + 18);
    let summary = std::fs::read_to_string(dir.join("margin_summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 18);
    let again = quad_sim::Campaign::from_toml_named(
        &std::fs::read_to_string(dir.join("campaign.toml")).unwrap(),
        "campaign.toml",
        None,
    )
    .unwrap();
    assert_eq!(again.margins.len(), 6);
    for plot in ["margins_box.png", "margins_survival.png"] {
        assert!(
            std::fs::metadata(dir.join("plots").join(plot))
                .unwrap()
                .len()
                > 10_000
        );
    }
    // --json: the summaries, one per family and group
    let j = run(hybrid()
        .args([
            "margins",
            "robustness_margins",
            "--seeds",
            "1",
            "-q",
            "--json",
            "--no-plots",
            "-o",
        ])
        .arg(root.path().join("j")));
    assert_eq!(j.code, 0, "{}", j.stderr);
    let v: serde_json::Value = serde_json::from_str(&j.stdout).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 18);
    assert!(list[0].get("median").is_some() && list[0].get("family").is_some());
}

#[test]
fn bad_margin_input_exits_2_with_one_line_and_writes_nothing() {
    let root = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str]); 6] = [
        (
            "name = \"x\"\nscenario = \"yaw180_noise\"\nseeds = 1\n",
            &["no [[margins]]"],
        ),
        (
            "name = \"x\"\nscenario = \"yaw180_noise\"\nseeds = 1\n[[margins]]\nname = \"d\"\n\
             parameter = \"disturbances.actuator.delay_s\"\nfrom = 0\nto = 0.0105\n",
            &["margins[0].to", "whole number of plant steps"],
        ),
        (
            "name = \"x\"\nscenario = \"yaw180_noise\"\nseeds = 1\n[[margins]]\nname = \"d\"\n\
             parameter = \"noise.attitude.sigma\"\nfrom = 0\nto = 0\n",
            &["margins[0].to", "must differ"],
        ),
        (
            "name = \"x\"\nscenario = \"yaw180_noise\"\nseeds = 1\n[[margins]]\nname = \"d\"\n\
             parameter = \"noise.attitude.sigma\"\nfrom = 0\nto = 1\nresolution = 1e-9\n",
            &["margins[0].resolution", "at most 1000000"],
        ),
        (
            // the default resolution (0.2 / 128) is not whole plant steps of the delay
            "name = \"x\"\nscenario = \"yaw180_noise\"\nseeds = 1\n[[margins]]\nname = \"d\"\n\
             parameter = \"disturbances.actuator.delay_s\"\nfrom = 0\nto = 0.2\n",
            &["margins[0].resolution", "whole number of plant steps"],
        ),
        (
            "name = \"x\"\nscenario = \"yaw180_noise\"\nseeds = 1\n[sweep]\nseed = [1, 2]\n",
            &["sweep.\"seed\"", "first_seed"],
        ),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let file = root.path().join(format!("bad{i}.toml"));
        std::fs::write(&file, text).unwrap();
        let out = root.path().join(format!("out{i}"));
        let o = run(hybrid().arg("margins").arg(&file).arg("-o").arg(&out));
        assert_eq!(o.code, 2, "{text}: {}", o.stderr);
        let line = o.stderr.trim_end();
        assert_eq!(line.lines().count(), 1, "one line: {line}");
        assert!(line.contains(&file.display().to_string()), "{line}");
        for n in *needles {
            assert!(line.contains(n), "`{n}` not in: {line}");
        }
        assert!(!out.exists(), "nothing written");
    }
}
