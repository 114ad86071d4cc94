//! The metrics of a set of runs as one serializable document: what `hybrid run --json`
//! prints, what an MCAP log stores as its `metrics.json` attachment, and what the Python
//! package returns. It is an interface: fields are added, never renamed or removed, and
//! `format` changes when a field's meaning does.
//!
//! ```json
//! {
//!   "format": "hybrid-attitude.report/1",
//!   "scenario": "yaw180_noise",
//!   "source": "scenarios/yaw180_noise.toml",
//!   "seed": 1,
//!   "duration_s": 3.0,
//!   "plant_hz": 1000,
//!   "log": "runs/yaw180_noise.mcap",
//!   "runs": [
//!     { "label": "baseline", "kind": "baseline", "status": "completed", "end_s": 2.999,
//!       "metrics": { "settle_time_10deg_s": 1.02, "jumps": 14, "jump_times_s": [..], .. } }
//!   ]
//! }
//! ```
//!
//! `metrics` holds every field of [`Metrics`] under its own name (units in the names; `null`
//! where a metric is undefined, e.g. a band never reached). `status` is `completed`,
//! `non_finite` (the plant state diverged at `end_s`) or `cancelled`. `log` is the path of
//! the MCAP log written with these results, or `null` (always `null` in the copy a log
//! stores of itself).

use crate::scenario::Scenario;
use crate::sim::engine::RunResult;
use crate::sim::metrics::Metrics;
use serde::Serialize;

/// The `format` tag of this version of the document.
pub const REPORT_FORMAT: &str = "hybrid-attitude.report/1";

/// The metrics of every run of one scenario and seed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report<'a> {
    /// [`REPORT_FORMAT`].
    pub format: &'static str,
    /// The scenario's `name`.
    pub scenario: &'a str,
    /// Where the scenario came from (a path, a bundled name, `<string>`).
    pub source: &'a str,
    /// The seed of every run.
    pub seed: u64,
    /// Simulated duration \[s\].
    pub duration_s: f64,
    /// Plant rate \[Hz\].
    pub plant_hz: u32,
    /// The MCAP log written with these results, if any.
    pub log: Option<String>,
    /// One entry per run, in run order.
    pub runs: Vec<RunReport<'a>>,
}

/// One controller's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport<'a> {
    /// The controller's label.
    pub label: &'a str,
    /// Its law (`baseline`, `hybrid`, ...).
    pub kind: &'static str,
    /// `completed`, `non_finite` or `cancelled`.
    pub status: &'static str,
    /// Time of the last simulated row \[s\] (where a diverged or cancelled run stopped).
    pub end_s: f64,
    /// The metrics.
    pub metrics: &'a Metrics,
}

impl<'a> Report<'a> {
    /// The report of `runs`, all made from `scenario` (its seed is the runs' seed).
    pub fn new(scenario: &'a Scenario, source: &'a str, runs: &'a [RunResult]) -> Self {
        Self {
            format: REPORT_FORMAT,
            scenario: &scenario.file.name,
            source,
            seed: scenario.seed(),
            duration_s: scenario.file.duration_s,
            plant_hz: scenario.timing.plant_hz,
            log: None,
            runs: runs
                .iter()
                .map(|r| RunReport {
                    label: &r.label,
                    kind: r.kind.name(),
                    status: r.status.name(),
                    end_s: r.end_s(),
                    metrics: &r.metrics,
                })
                .collect(),
        }
    }
}
