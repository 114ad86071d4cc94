//! # hybrid-mcap
//!
//! MCAP logs of simulation runs that open in [Foxglove](https://foxglove.dev) with no setup.
//! The `hybrid` command writes them (`hybrid run`), and so does the Python package; both
//! call [`write_file`].
//!
//! ## Why JSON channels with the `mcap` crate
//!
//! Every channel is `json`-encoded with a `jsonschema` schema. Foxglove's Plot panel plots any
//! numeric field of such messages, its 3D panel recognizes the well-known schemas by name
//! (`foxglove.FrameTransform`, `foxglove.PoseInFrame`, vendored in `schemas/foxglove/`), and
//! any reader (Python `json`, `jq`) decodes them without generated code. The official
//! `foxglove` SDK writes the well-known types as protobuf, which would leave our own
//! messages needing a second encoding and independent readers needing protobuf descriptors;
//! one encoding for every channel keeps the log and its checks simple. Our own schemas are
//! derived from the message structs ([`messages`]), so the documentation of every field,
//! with its unit, travels in the file.
//!
//! ## What a log holds
//!
//! For every controller with label `L`:
//!
//! | topic | schema | rate |
//! |---|---|---|
//! | `/L/attitude` | `hybrid_attitude.Attitude`: `q`, `q_meas`, `q_d`, `q_e`, `q_e_meas` (`w, x, y, z`), Euler angles and their setpoints \[deg\], error angle \[deg\] | every logged row |
//! | `/L/rates` | `hybrid_attitude.Rates`: `omega`, `omega_meas`, `omega_d`, `rate_sp` \[rad/s\] | every logged row |
//! | `/L/command` | `hybrid_attitude.Command`: `u.roll/pitch/yaw` and its `kind`; quadrotor: `thrust_sp`, `motor_thrust_n` | every logged row |
//! | `/L/logic` | `hybrid_attitude.Logic`: `h`, `j`, `eta_meas`, `eta`, `h_eta_meas` | every logged row |
//! | `/L/jump` | `hybrid_attitude.Jump`: hybrid time `(t, j)`, `(h, j)` before and after, `eta` and the flow state at the jump | one message per jump |
//! | `/L/vehicle` | `hybrid_attitude.Vehicle` (quadrotor only): position, setpoint, velocity NED \[m\], \[m/s\] | every logged row |
//! | `/L/tf` | `foxglove.FrameTransform`: `ned` -> `L/body` | scene rate |
//! | `/L/pose` | `foxglove.PoseInFrame`: the vehicle in `ned` | scene rate |
//! | `/L/setpoint` | `foxglove.PoseInFrame`: the setpoint (`q_d` at the position setpoint) in `ned` | scene rate |
//!
//! and `/world` (`foxglove.FrameTransform` `world` -> `ned`, once at t = 0): `world` is
//! z-up (x = East, y = North, z = Up), so Foxglove's 3D panel, which assumes z up, shows NED
//! the right way round. Attitude-only plants have no position: controller `i` sits
//! `1.5 i` m east of the origin so the vehicles stand side by side.
//!
//! "Every logged row" is every plant step unless [`LogOptions::state_every`] decimates; the
//! scene rate is at most [`LogOptions::scene_hz`]. Log time and publish time are the
//! simulated time in integer nanoseconds (`k * 10^9 / plant_hz` for plant step `k`): exact
//! and monotonic; messages are written in time order across all channels.
//!
//! Metadata records: `run` (scenario name, source, seed, version, controllers, rates,
//! decimation) and `metrics/L` per controller (every metric of [`quad_sim::Metrics`], JSON
//! values as strings). Attachments: `scenario.toml` (the scenario as run, seed included:
//! `hybrid run scenario.toml` reproduces the log) and `metrics.json` (the
//! [`quad_sim::Report`], the same document `hybrid run --json` prints).
//!
//! Files are chunked, zstd-compressed with CRCs, and written atomically: to a temporary
//! file beside the output, renamed over it only once complete.

mod log;
pub mod messages;
mod records;
mod topics;

use log::{Log, Schemas};
use mcap::{Compression, McapError};
use quad_sim::{RunResult, Scenario};
use records::write_records;
use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use topics::{Decimation, Track};

/// The `foxglove.FrameTransform` JSON schema (vendored from `@foxglove/schemas` 2.1.0).
pub const FRAME_TRANSFORM_SCHEMA: &str = include_str!("../schemas/foxglove/FrameTransform.json");
/// The `foxglove.PoseInFrame` JSON schema (vendored from `@foxglove/schemas` 2.1.0).
pub const POSE_IN_FRAME_SCHEMA: &str = include_str!("../schemas/foxglove/PoseInFrame.json");

/// Spacing of attitude-only vehicles in the 3D scene, along East \[m\].
pub const ATTITUDE_PLANT_SPACING_M: f64 = 1.5;

/// How much to log.
#[derive(Debug, Clone)]
pub struct LogOptions {
    /// Log the signal topics every this many plant steps (1: every step).
    pub state_every: u64,
    /// Highest rate of the 3D topics (`tf`, `pose`, `setpoint`) \[Hz\].
    pub scene_hz: f64,
    /// Chunk compression (`None`: uncompressed).
    pub compression: Option<Compression>,
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            state_every: 1,
            scene_hz: 50.0,
            compression: Some(Compression::Zstd),
        }
    }
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogStats {
    /// Messages written.
    pub messages: u64,
    /// Channels.
    pub channels: usize,
    /// File size \[bytes\].
    pub bytes: u64,
}

/// Why a log was not written (the output path is then untouched).
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// File system trouble.
    #[error("{path}: {source}")]
    Io {
        /// The output path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("writing MCAP: {0}")]
    Mcap(#[from] McapError),
    /// A message could not be encoded.
    #[error("encoding a message: {0}")]
    Json(#[from] serde_json::Error),
    /// Bad options.
    #[error("log options: {0}")]
    Options(String),
    /// Not a complete log written by this crate.
    #[error("{0}")]
    NotALog(String),
    /// The caller asked to stop.
    #[error("cancelled")]
    Cancelled,
}

/// Write the log of `runs` (all made from `scenario`, which came from `source`) to `path`,
/// atomically. `progress` is called every few thousand messages with the rows written so far
/// and the rows in all; when it returns `ControlFlow::Break` the temporary file is removed
/// and [`LogError::Cancelled`] returned.
pub fn write_file(
    path: &Path,
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    options: &LogOptions,
    progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
) -> Result<LogStats, LogError> {
    let io = |source| LogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let temp = temp_file_beside(path).map_err(io)?;
    let file = temp.as_file().try_clone().map_err(io)?;
    let (file, stats) = write(
        BufWriter::new(file),
        scenario,
        source,
        runs,
        options,
        progress,
    )?;
    let file = file.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    let bytes = file.metadata().map_err(io)?.len();
    temp.persist(path).map_err(|e| io(e.error))?;
    Ok(LogStats { bytes, ..stats })
}

/// An empty temporary file `.NAME.XXXXXX.part` in the directory of `path` (created if
/// missing), for [`write_file`] to rename over `path`; mode 0666 less the umask on Unix.
fn temp_file_beside(path: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "log".into());
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".part");
    #[cfg(unix)]
    {
        // A log is an ordinary file (0666 less the umask), not tempfile's private 0600.
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(&dir)
}

/// Write the log to any seekable writer and hand it back (`bytes` in the stats is the
/// stream position at the end); `progress` as for [`write_file`].
///
/// The steps, in file order: schemas, every controller's channels, `/world` and its static
/// frame, the timed topics row by row, then the metadata and attachments.
pub fn write<W: Write + Seek>(
    out: W,
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    options: &LogOptions,
    progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
) -> Result<(W, LogStats), LogError> {
    let plant_hz = scenario.timing.plant_hz;
    let every = Decimation::new(options, plant_hz)?;
    let mut log = Log::create(out, options.compression, progress)?;
    let schemas = Schemas::add(log.writer())?;
    let mut tracks = Track::add_all(&mut log, &schemas, runs)?;
    let world = log.channel(schemas.frame_transform, "/world")?;
    topics::write_world_frame(&mut log, world)?;
    Track::write_rows(&mut tracks, &mut log, every, plant_hz)?;
    write_records(log.writer(), scenario, source, runs, every)?;
    log.finish()
}

/// What a log stores about its own run: enough to run it again.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredRun {
    /// The `scenario.toml` attachment (seed included).
    pub scenario_toml: String,
    /// The `run` metadata: where the scenario came from.
    pub source: String,
    /// The `run` metadata: the labels of the controllers that ran, in order.
    pub controllers: Vec<String>,
}

/// Read the stored scenario and run description of a log written by [`write()`].
pub fn read_stored_run(mcap_bytes: &[u8]) -> Result<StoredRun, LogError> {
    let summary = mcap::Summary::read(mcap_bytes)?
        .ok_or_else(|| LogError::NotALog("no summary section: not a complete log".into()))?;
    let mut scenario_toml = None;
    for index in &summary.attachment_indexes {
        if index.name == "scenario.toml" {
            let a = mcap::read::attachment(mcap_bytes, index)?;
            scenario_toml = Some(String::from_utf8_lossy(&a.data).into_owned());
        }
    }
    let scenario_toml =
        scenario_toml.ok_or_else(|| LogError::NotALog("no `scenario.toml` attachment".into()))?;
    let mut run = BTreeMap::new();
    for index in &summary.metadata_indexes {
        if index.name == "run" {
            run = mcap::read::metadata(mcap_bytes, index)?.metadata;
        }
    }
    Ok(StoredRun {
        scenario_toml,
        source: run.get("source").cloned().unwrap_or_default(),
        controllers: run
            .get("controllers")
            .map(|c| {
                c.split(',')
                    .filter(|s| !s.is_empty())
                    .map(str::to_string)
                    .collect()
            })
            .unwrap_or_default(),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use std::io::Cursor;

    const SCENARIO: &str = r#"
        name = "flip"
        duration_s = 0.5
        [plant]
        kind = "antx_attitude"
        [initial]
        attitude_euler_deg = [0, 0, 0]
        [reference]
        kind = "hold"
        attitude_euler_deg = [0, 0, 90]
        [[controllers]]
        kind = "baseline"
        [[controllers]]
        kind = "hybrid"
        h0 = -1
    "#;

    fn log() -> (Vec<u8>, LogStats, Vec<RunResult>) {
        let scenario = Scenario::from_toml(SCENARIO).unwrap();
        let runs = quad_sim::run_all(&scenario).unwrap();
        let (out, stats) = write(
            Cursor::new(Vec::new()),
            &scenario,
            "<test>",
            &runs,
            &LogOptions::default(),
            &mut |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        (out.into_inner(), stats, runs)
    }

    #[test]
    fn every_row_every_jump_and_the_scene_are_logged_in_time_order() {
        let (bytes, stats, runs) = log();
        let rows = runs[0].record.len() as u64;
        assert_eq!(rows, 500);
        let jumps: u64 = runs.iter().map(|r| r.record.jumps.len() as u64).sum();
        // hybrid starts with h = -1 at eta = cos 45 deg: it jumps at the first tick
        assert_eq!(runs[1].metrics.jumps, 1);
        // 2 controllers x (4 signal topics x 500 rows + 3 scene topics x 25) + jumps + /world
        assert_eq!(stats.messages, 2 * (4 * rows + 3 * 25) + jumps + 1);
        assert_eq!(stats.channels, 2 * 8 + 1);
        let mut last = 0;
        let mut jump_msgs = Vec::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert!(m.log_time >= last, "time order");
            last = m.log_time;
            if m.channel.topic == "/hybrid/jump" {
                jump_msgs.push(serde_json::from_slice::<serde_json::Value>(&m.data).unwrap());
            }
        }
        assert_eq!(last, 499 * 1_000_000);
        assert_eq!(jump_msgs.len(), 1);
        let jm = &jump_msgs[0];
        assert_eq!(jm["t"], 0.0);
        assert_eq!(jm["j"], 1);
        assert_eq!(jm["before"]["h"], -1);
        assert_eq!(jm["after"]["h"], 1);
        assert_eq!(jm["after"]["j"], 1);
    }

    #[test]
    fn a_log_carries_its_scenario_and_reruns_to_the_same_bytes() {
        let (bytes, _, runs) = log();
        let stored = read_stored_run(&bytes).unwrap();
        assert_eq!(stored.controllers, ["baseline", "hybrid"]);
        assert_eq!(stored.source, "<test>");
        let again = Scenario::from_toml(&stored.scenario_toml).unwrap();
        let rerun = quad_sim::run_all(&again).unwrap();
        assert_eq!(rerun, runs);
    }

    #[test]
    fn the_same_run_gives_the_same_bytes() {
        assert_eq!(log().0, log().0);
    }

    #[test]
    fn cancelling_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.mcap");
        let scenario = Scenario::from_toml(SCENARIO).unwrap();
        let runs = quad_sim::run_all(&scenario).unwrap();
        let e = write_file(
            &path,
            &scenario,
            "<test>",
            &runs,
            &LogOptions::default(),
            &mut |_, _| ControlFlow::Break(()),
        );
        assert!(matches!(e, Err(LogError::Cancelled)), "{e:?}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let stats = write_file(
            &path,
            &scenario,
            "<test>",
            &runs,
            &LogOptions::default(),
            &mut |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().len(), stats.bytes);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
