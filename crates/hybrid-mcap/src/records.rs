//! The records that make a log self-contained: the `run` and `metrics/L` metadata and the
//! `scenario.toml` and `metrics.json` attachments (written after the messages).

use crate::LogError;
use crate::topics::Decimation;
use crate::writer::Writer;
use quad_sim::{Report, RunResult, Scenario};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Write the metadata (`run`, then `metrics/L` per controller) and the attachments
/// (`scenario.toml`, the scenario as run, seed included; then `metrics.json`, the
/// [`Report`] of the runs pretty-printed: what `hybrid run --json` prints).
pub(crate) fn write_records<W: Write + Seek>(
    w: &mut Writer<W>,
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    every: Decimation,
) -> Result<(), LogError> {
    w.write_metadata("run", &run_metadata(scenario, source, runs, every))?;
    for run in runs {
        w.write_metadata(&format!("metrics/{}", run.label), &metrics_metadata(run)?)?;
    }
    w.attach(
        "scenario.toml",
        "application/toml",
        scenario.to_toml().as_bytes(),
    )?;
    let report = Report::new(scenario, source, runs);
    w.attach(
        "metrics.json",
        "application/json",
        &serde_json::to_vec_pretty(&report)?,
    )?;
    Ok(())
}

/// `run`: the scenario's name and `source`, seed, crate version, controller labels
/// (comma-separated, in order), plant rate \[Hz\], duration \[s\], how often each timed
/// topic is written \[plant steps\] (`/L/control`, `/L/attitude_sample`, `/L/truth`, the
/// scene) and the report format.
fn run_metadata(
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    every: Decimation,
) -> BTreeMap<String, String> {
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    [
        ("scenario", scenario.file.name.clone()),
        ("source", source.to_string()),
        ("seed", scenario.seed().to_string()),
        (
            "hybrid_attitude_version",
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("controllers", labels.join(",")),
        ("plant_hz", scenario.timing.plant_hz.to_string()),
        ("duration_s", scenario.file.duration_s.to_string()),
        ("rate_every_steps", every.rate_every.to_string()),
        ("attitude_every_steps", every.attitude_every.to_string()),
        ("truth_every_steps", every.truth_every.to_string()),
        ("scene_every_steps", every.scene_every.to_string()),
        (
            "report_format",
            quad_sim::sim::report::REPORT_FORMAT.to_string(),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// `metrics/L`: every metric of the run, its JSON value as a string, and its `status`.
fn metrics_metadata(run: &RunResult) -> Result<BTreeMap<String, String>, LogError> {
    let value = serde_json::to_value(&run.metrics)?;
    let mut metrics = BTreeMap::new();
    if let Some(obj) = value.as_object() {
        for (k, v) in obj {
            metrics.insert(k.clone(), v.to_string());
        }
    }
    metrics.insert("status".into(), run.status.name().into());
    Ok(metrics)
}
