//! The records that make a log self-contained: the `run` and `metrics/L` metadata and the
//! `scenario.toml` and `metrics.json` attachments (written after the messages).

use crate::LogError;
use crate::topics::Decimation;
use mcap::records::Metadata;
use mcap::{Attachment, Writer};
use quad_sim::{Report, RunResult, Scenario};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Write the metadata (`run`, then `metrics/L` per controller) and the attachments
/// (`scenario.toml`, then `metrics.json`).
pub(crate) fn write_records<W: Write + Seek>(
    w: &mut Writer<W>,
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    every: Decimation,
) -> Result<(), LogError> {
    w.write_metadata(&run_metadata(scenario, source, runs, every))?;
    for run in runs {
        w.write_metadata(&metrics_metadata(run)?)?;
    }
    w.attach(&scenario_attachment(scenario))?;
    w.attach(&report_attachment(scenario, source, runs)?)?;
    Ok(())
}

/// `run`: the scenario's name and `source`, seed, crate version, controller labels
/// (comma-separated, in order), plant rate \[Hz\], duration \[s\], decimation \[plant steps\]
/// and the report format.
fn run_metadata(
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    every: Decimation,
) -> Metadata {
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    let run: BTreeMap<String, String> = [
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
        ("state_every_steps", every.state_every.to_string()),
        ("scene_every_steps", every.scene_every.to_string()),
        (
            "report_format",
            quad_sim::sim::report::REPORT_FORMAT.to_string(),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    Metadata {
        name: "run".into(),
        metadata: run,
    }
}

/// `metrics/L`: every metric of the run, its JSON value as a string, and its `status`.
fn metrics_metadata(run: &RunResult) -> Result<Metadata, LogError> {
    let value = serde_json::to_value(&run.metrics)?;
    let mut metrics = BTreeMap::new();
    if let Some(obj) = value.as_object() {
        for (k, v) in obj {
            metrics.insert(k.clone(), v.to_string());
        }
    }
    metrics.insert("status".into(), run.status.name().into());
    Ok(Metadata {
        name: format!("metrics/{}", run.label),
        metadata: metrics,
    })
}

/// `scenario.toml`: the scenario as run, seed included.
fn scenario_attachment(scenario: &Scenario) -> Attachment<'static> {
    Attachment {
        log_time: 0,
        create_time: 0,
        name: "scenario.toml".into(),
        media_type: "application/toml".into(),
        data: Cow::Owned(scenario.to_toml().into_bytes()),
    }
}

/// `metrics.json`: the [`Report`] of the runs, pretty-printed (what `hybrid run --json`
/// prints).
fn report_attachment(
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
) -> Result<Attachment<'static>, LogError> {
    let report = Report::new(scenario, source, runs);
    Ok(Attachment {
        log_time: 0,
        create_time: 0,
        name: "metrics.json".into(),
        media_type: "application/json".into(),
        data: Cow::Owned(serde_json::to_vec_pretty(&report)?),
    })
}
