//! # hybrid-mcap
//!
//! MCAP logs of simulation runs that open in [Foxglove](https://foxglove.dev) with no setup.
//! The `hybrid` command writes them as it runs (`hybrid run`: [`run_and_write_file`]), the
//! Python package from recorded runs ([`write_file`]): the same bytes for the same runs.
//!
//! ## Protobuf channels, with `prost`
//!
//! Every channel is `protobuf`-encoded by default, its schema record holding the
//! `FileDescriptorSet` of its message (the message's `.proto` file and its imports), so
//! Foxglove, the Python `mcap` reader with `mcap-protobuf-support`, and any MCAP tool decode
//! it without help. The messages are declared once, in `proto/` (ours in
//! `proto/hybrid_attitude/`, Foxglove's well-known `FrameTransform` and `PoseInFrame` with
//! their names and field numbers in `proto/foxglove/`); the build compiles them with
//! `protox` (no `protoc` needed) into Rust types (`prost-build`) and the descriptor sets
//! ([`proto`]). We chose `prost` over the `foxglove` SDK: the SDK's writer owns the file,
//! while ours writes metadata and attachments and needs our own messages. Signals are
//! single precision (7 significant digits, like PX4's logs), `t` and Foxglove's messages
//! double; `LogFormat::Json` writes JSON channels (JSON Schema derived from [`messages`])
//! with the same topics and fields, in full double precision.
//!
//! The file is written and read by the `mcap` crate (`writer.rs` names the few calls the
//! log makes; the design notes say why not a writer of our own). The caller's thread makes the messages and a second thread encodes the
//! high-rate ones and frames, chunks, compresses and writes them all, a bounded queue
//! between the two; [`run_and_write_file`] logs runs as they run, keeping no record, so
//! memory stays bounded whatever the duration.
//!
//! ## What a log holds: each value once, when it is made
//!
//! For every controller with label `L`:
//!
//! | topic | schema | when |
//! |---|---|---|
//! | `/L/control` | `hybrid_attitude.Control`: the controller's inputs and outputs: gyro sample `omega_meas`, setpoint `q_d` (with `euler_d_deg`) and `omega_d`, its error `q_e_meas` and `h_eta_meas`, `rate_sp`, command `u` (channel metadata `u_kind`: `moments`, `torque` or `rate`); quadrotor: `thrust_sp`, `motor_thrust_n` | every rate-loop tick |
//! | `/L/attitude_sample` | `hybrid_attitude.AttitudeSample`: the attitude sensor's sample `q_meas` | every attitude-sensor sample |
//! | `/L/logic` | `hybrid_attitude.Logic`: `h`, `j`: the hybrid arc of the logic variable | at the start, on both sides of every jump (the same `t`), at the run's last row (its last step, or the step at which it diverged) |
//! | `/L/jump` | `hybrid_attitude.Jump`: hybrid time `(t, j)`, `(h, j)` before and after, `eta` and the flow state at the jump | one message per jump |
//! | `/L/truth` | `hybrid_attitude.Truth`: true `q`, `euler_deg`, `omega`, error `q_e` from the setpoint in force, `att_err_deg`; quadrotor: `position`, `velocity`, `position_sp`, `pos_err_m` (NED \[m\], \[m/s\]) | the truth rate, [`LogOptions::truth_hz`] (100 Hz by default), and the run's last row |
//! | `/L/tf` | `foxglove.FrameTransform`: `ned` -> `L/body`, the vehicle | the scene rate, [`LogOptions::scene_hz`] (50 Hz), and the run's last row |
//! | `/L/setpoint` | `foxglove.PoseInFrame`: the setpoint (`q_d` at the position setpoint) in `ned` | as `/L/tf` |
//!
//! and `/world` (`foxglove.FrameTransform` `world` -> `ned`, once at t = 0): `world` is
//! z-up (x = East, y = North, z = Up), so Foxglove's 3D panel, which assumes z up, shows NED
//! the right way round. Attitude-only plants have no position: controller `i` sits
//! `1.5 i` m east of the origin so the vehicles stand side by side.
//!
//! The rates are the scenario's (`rates.rate_loop_hz`, `rates.attitude_loop_hz`) for the
//! values the loops make, the log's for the truth and the scene: a truth or scene rate is an
//! upper bound, every `ceil(plant_hz / rate)` plant steps, so a truth rate at or above the
//! plant rate logs the true state at every plant step. A value held between two ticks is
//! not logged again in between (the zero-order hold is the reader's to draw); the held
//! values a controller reads at every tick (its setpoint, its error from the last attitude
//! sample, a cascade's `rate_sp`) are in every `/L/control` message: measured on
//! `antx_circle`, they cost 7 of its 40 compressed bytes, less than a topic of their own
//! would (16 bytes of message index per message alone). Log time and publish time are the
//! simulated time in integer nanoseconds (`k * 10^9 / plant_hz` for plant step `k`): exact
//! and monotonic; messages are written in time order across all channels.
//!
//! Metadata records: `run` (scenario name, source, seed, version, controllers, rates, the
//! period of each timed topic in plant steps: `rate_every_steps`, `attitude_every_steps`,
//! `truth_every_steps`, `scene_every_steps`) and `metrics/L` per controller (every metric
//! of [`quad_sim::Metrics`], JSON values as strings). Attachments: `scenario.toml` (the
//! scenario as run, seed included: `hybrid run scenario.toml` reproduces the runs and their
//! metrics, and with the same log options the log) and
//! `metrics.json` (the [`quad_sim::Report`], the same document `hybrid run --json` prints).
//!
//! Files are chunked (1 MiB by default), zstd-compressed at level 1 by default (lz4 or none
//! on request, see [`LogOptions`]) with CRCs, and written atomically: to a temporary file
//! beside the output, renamed over it only once complete and synced.

mod files;
mod log;
pub mod messages;
pub mod proto;
mod records;
pub mod replay;
mod topics;
mod writer;

use files::with_temp_file;
pub use files::{STALE_PART_AGE, part_file_beside};
use log::{Schemas, Setup};
pub use mcap::Compression;
use mcap::McapError;
use quad_sim::sim::engine::{RunOptions, run_lockstep};
use quad_sim::{RunResult, Scenario};
use records::write_records;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use topics::{Decimation, Track};

/// The `foxglove.FrameTransform` JSON schema (vendored from `@foxglove/schemas` 2.1.0).
pub const FRAME_TRANSFORM_SCHEMA: &str = include_str!("../schemas/foxglove/FrameTransform.json");
/// The `foxglove.PoseInFrame` JSON schema (vendored from `@foxglove/schemas` 2.1.0).
pub const POSE_IN_FRAME_SCHEMA: &str = include_str!("../schemas/foxglove/PoseInFrame.json");

/// Spacing of attitude-only vehicles in the 3D scene, along East \[m\].
pub const ATTITUDE_PLANT_SPACING_M: f64 = 1.5;

/// How the messages of a log are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogFormat {
    /// `protobuf` channels, each schema record holding its `FileDescriptorSet` (`proto/`).
    #[default]
    Protobuf,
    /// `json` channels with `jsonschema` schemas.
    Json,
}

impl LogFormat {
    /// The channels' `message_encoding`.
    pub fn message_encoding(self) -> &'static str {
        match self {
            Self::Protobuf => "protobuf",
            Self::Json => "json",
        }
    }
}

/// How much to log, and how.
#[derive(Debug, Clone)]
pub struct LogOptions {
    /// Highest rate of `/L/truth`, the plant's true state \[Hz\]: every
    /// `ceil(plant_hz / truth_hz)` plant steps, so any rate at or above the plant rate logs
    /// every plant step.
    pub truth_hz: f64,
    /// Highest rate of the 3D topics (`tf`, `setpoint`) \[Hz\].
    pub scene_hz: f64,
    /// Message encoding.
    pub format: LogFormat,
    /// Chunk compression (`None`: uncompressed).
    pub compression: Option<Compression>,
    /// Compression level (0: the compressor's default, zstd 3; the default 1 writes zstd
    /// about 1 % larger than level 3, measured on `antx_circle`, and faster).
    pub compression_level: u32,
    /// Worker threads of zstd's own (0, the default: compress on the log's writer thread,
    /// which was faster on 2 cores than handing every record to a worker; other counts may
    /// write other bytes).
    pub compression_threads: u32,
    /// Uncompressed chunk size at which a chunk is closed \[bytes\].
    pub chunk_size: u64,
}

/// The default rate of `/L/truth` \[Hz\] ([`LogOptions::truth_hz`]).
pub const DEFAULT_TRUTH_HZ: f64 = 100.0;

/// The default chunk size \[bytes\] (the `mcap` crate's).
pub const DEFAULT_CHUNK_SIZE: u64 = mcap::WriteOptions::DEFAULT_CHUNK_SIZE;

/// The largest chunk size [`LogOptions::check`] accepts \[bytes\]: chunks are held in
/// memory while they fill.
pub const MAX_CHUNK_SIZE: u64 = 256 * 1024 * 1024;

impl LogOptions {
    /// Refuse options no log can be written with, in this order: a truth rate, then a scene
    /// rate, that is not a positive number (the reason does not name the option: callers
    /// prefix their own name for it, a flag or a keyword), a chunk size of 0 or over [`MAX_CHUNK_SIZE`], a
    /// compression level out of the compressor's range (zstd 0 to 22, lz4 0 to 12). The
    /// error says which option ([`LogError::BadOption`]).
    pub fn check(&self) -> Result<(), LogError> {
        let bad = |option, reason: String| Err(LogError::BadOption { option, reason });
        if !(self.truth_hz.is_finite() && self.truth_hz > 0.0) {
            return bad(
                LogOption::TruthHz,
                format!("must be a positive number of Hz (got {})", self.truth_hz),
            );
        }
        if !(self.scene_hz.is_finite() && self.scene_hz > 0.0) {
            return bad(
                LogOption::SceneHz,
                format!("must be a positive number of Hz (got {})", self.scene_hz),
            );
        }
        if self.chunk_size == 0 || self.chunk_size > MAX_CHUNK_SIZE {
            return bad(
                LogOption::ChunkSize,
                format!(
                    "chunk size {} bytes is out of range (1 to {MAX_CHUNK_SIZE})",
                    self.chunk_size
                ),
            );
        }
        // the level of no compression is ignored
        let max_level = match self.compression {
            Some(Compression::Zstd) => 22,
            Some(Compression::Lz4) => 12,
            None => u32::MAX,
        };
        if self.compression_level > max_level {
            return bad(
                LogOption::CompressionLevel,
                format!(
                    "compression level {} is out of range for {} (0 to {max_level}; 0 is the \
                 compressor's default)",
                    self.compression_level,
                    compression_name(self.compression)
                ),
            );
        }
        Ok(())
    }
}

/// The option of [`LogOptions`] a [`LogError::BadOption`] is about (the CLI and Python name
/// it their way: a flag, a keyword).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogOption {
    /// [`LogOptions::truth_hz`].
    TruthHz,
    /// [`LogOptions::scene_hz`].
    SceneHz,
    /// [`LogOptions::format`].
    Format,
    /// [`LogOptions::compression`].
    Compression,
    /// [`LogOptions::compression_level`].
    CompressionLevel,
    /// [`LogOptions::chunk_size`].
    ChunkSize,
}

/// The name of a chunk compression: `zstd`, `lz4` or `none`.
pub fn compression_name(compression: Option<Compression>) -> &'static str {
    match compression {
        Some(Compression::Zstd) => "zstd",
        Some(Compression::Lz4) => "lz4",
        None => "none",
    }
}

/// The chunk compression named `name` (`zstd`, `lz4` or `none`).
pub fn compression_from_name(name: &str) -> Result<Option<Compression>, LogError> {
    match name {
        "zstd" => Ok(Some(Compression::Zstd)),
        "lz4" => Ok(Some(Compression::Lz4)),
        "none" => Ok(None),
        other => Err(LogError::BadOption {
            option: LogOption::Compression,
            reason: format!("compression `{other}` is not one of zstd, lz4, none"),
        }),
    }
}

impl LogFormat {
    /// The format named `name` (`protobuf` or `json`).
    pub fn from_name(name: &str) -> Result<Self, LogError> {
        match name {
            "protobuf" => Ok(Self::Protobuf),
            "json" => Ok(Self::Json),
            other => Err(LogError::BadOption {
                option: LogOption::Format,
                reason: format!("log format `{other}` is not one of protobuf, json"),
            }),
        }
    }
}

impl Default for LogOptions {
    fn default() -> Self {
        Self {
            truth_hz: DEFAULT_TRUTH_HZ,
            scene_hz: 50.0,
            format: LogFormat::Protobuf,
            compression: Some(Compression::Zstd),
            compression_level: 1,
            compression_threads: 0,
            chunk_size: DEFAULT_CHUNK_SIZE,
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
    /// File system trouble while writing a log.
    #[error("writing {}: {source}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("writing MCAP: {0}")]
    Mcap(#[from] McapError),
    /// An MCAP file could not be read (damaged, cut short, not MCAP).
    #[error("reading MCAP: {0}")]
    Read(McapError),
    /// A message could not be encoded.
    #[error("encoding a message: {0}")]
    Json(#[from] serde_json::Error),
    /// An option no log can be written with.
    #[error("{reason}")]
    BadOption {
        /// Which option.
        option: LogOption,
        /// What is wrong with it.
        reason: String,
    },
    /// The log's own definitions are inconsistent (a bug).
    #[error("{0}")]
    Options(String),
    /// Not a complete log written by this crate.
    #[error("{0}")]
    NotALog(String),
    /// The log would not fit: its estimated size ([`estimated_log_bytes`]) is more than
    /// the free space of the output's file system. Nothing was written.
    #[error(
        "{}: the log needs about {} and its file system has {} free",
        path.display(),
        megabytes(*needed),
        megabytes(*free)
    )]
    NoRoom {
        /// The output path.
        path: PathBuf,
        /// The log's estimated size (bytes).
        needed: u64,
        /// Free space on the output's file system (bytes).
        free: u64,
    },
    /// The disk filled up during the write; the partial file was removed and the output
    /// path left untouched.
    #[error("writing {}: no space left on device (the partial log was removed)", path.display())]
    NoSpace {
        /// The output path.
        path: PathBuf,
    },
    /// The caller asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// The writer thread stopped early (its own error is reported when it has one; this
    /// means it failed without one).
    #[error("the log writer thread stopped unexpectedly")]
    WriterGone,
    /// The simulation could not start.
    #[error("{0}")]
    Sim(#[from] quad_sim::sim::engine::SimError),
}

/// `bytes` in MB (10^6 bytes) or, from 10 GB on, in GB, one decimal.
fn megabytes(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= 1e10 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.1} MB", b / 1e6)
    }
}

/// Compressed bytes per message of `/L/truth` and of every other topic, in `format` with
/// `compression` at its level 1 (level 0 and higher levels write smaller files), the
/// record header and the message index included. Measured on `antx_circle`'s log (full
/// quadrotor, 2026-12-22) from two logs that differ only in `--truth-hz` (100 and 1000 Hz);
/// an attitude-only plant's messages are smaller (no vehicle fields), so its estimate is
/// high.
fn bytes_per_message(format: LogFormat, compression: Option<Compression>) -> (f64, f64) {
    match (format, compression) {
        (LogFormat::Protobuf, Some(Compression::Zstd)) => (71.0, 51.5),
        (LogFormat::Protobuf, Some(Compression::Lz4)) => (86.0, 60.0),
        (LogFormat::Protobuf, None) => (196.0, 166.0),
        (LogFormat::Json, Some(Compression::Zstd)) => (130.0, 84.0),
        (LogFormat::Json, Some(Compression::Lz4)) => (247.0, 141.0),
        (LogFormat::Json, None) => (775.0, 665.0),
    }
}

/// The estimated size (bytes) of the log of `controllers` controllers of `scenario`
/// written with `options`: the messages the layout writes at its rates (the logic's few
/// points left out) times the bytes per message measured for its format and compression,
/// plus 64 KiB for the schemas, metadata, attachments and summary. How well a log compresses depends on its signals (a smooth
/// hover compresses better than a noisy flight): on the bundled scenarios, 2 s of each, the
/// estimate was 0.6 to 2.4 times the file (a test holds it within 0.5 to 2.5).
pub fn estimated_log_bytes(
    scenario: &Scenario,
    controllers: usize,
    options: &LogOptions,
) -> Result<u64, LogError> {
    let every = Decimation::new(options, &scenario.timing)?;
    let (truth, other) = every.messages_per_controller(scenario.timing.steps);
    let (truth_bytes, other_bytes) = bytes_per_message(options.format, options.compression);
    let per_controller = truth as f64 * truth_bytes + other as f64 * other_bytes;
    Ok((per_controller * controllers as f64) as u64 + (64 << 10))
}

impl From<std::io::Error> for LogError {
    /// A write that failed (the output path is then untouched).
    fn from(e: std::io::Error) -> Self {
        Self::Mcap(McapError::Io(e))
    }
}

/// Write the log of `runs` (all made from `scenario`, which came from `source`) to `path`,
/// atomically. `progress` is called every 512 rows (plant steps times controllers) with the rows written so far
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
    let needed = estimated_log_bytes(scenario, runs.len(), options)?;
    let (stats, ()) = with_temp_file(path, needed, |file| {
        let (file, stats) = write(file, scenario, source, runs, options, progress)?;
        Ok((file, stats, ()))
    })?;
    Ok(stats)
}

/// Run controllers `indices` of `scenario` (from `source`) and write their log to `path` as
/// they run, atomically: the runs keep no record (only their metrics), so memory stays
/// bounded whatever the duration, and the file is the one [`write_file`] writes for the
/// same runs recorded. `progress` as for [`write_file`] (rows simulated and logged).
pub fn run_and_write_file(
    path: &Path,
    scenario: &Scenario,
    source: &str,
    indices: &[usize],
    options: &LogOptions,
    progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
) -> Result<(Vec<RunResult>, LogStats), LogError> {
    let needed = estimated_log_bytes(scenario, indices.len(), options)?;
    let (stats, runs) = with_temp_file(path, needed, |file| {
        run_and_write(file, scenario, source, indices, options, progress)
    })?;
    Ok((runs, stats))
}

/// Write the log of the recorded `runs` to any seekable writer and hand it back (`bytes` in
/// the stats is the stream position at the end); `progress` as for [`write_file`].
///
/// The steps, in file order: schemas, every controller's channels, `/world` and its static
/// frame, the timed topics row by row, then the metadata and attachments.
pub fn write<W: Write + Seek + Send>(
    out: W,
    scenario: &Scenario,
    source: &str,
    runs: &[RunResult],
    options: &LogOptions,
    progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
) -> Result<(W, LogStats), LogError> {
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    let (out, stats, _) = write_log(
        out,
        scenario,
        source,
        &labels,
        options,
        progress,
        |tracks, log, every| {
            Track::write_recorded(tracks, runs, log, every, scenario.timing.plant_hz)?;
            Ok(runs)
        },
    )?;
    Ok((out, stats))
}

/// [`run_and_write_file`] to any seekable writer: the stream, what was written and the
/// runs (metrics, no record).
pub fn run_and_write<W: Write + Seek + Send>(
    out: W,
    scenario: &Scenario,
    source: &str,
    indices: &[usize],
    options: &LogOptions,
    progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
) -> Result<(W, LogStats, Vec<RunResult>), LogError> {
    let labels = indices
        .iter()
        .map(|&i| {
            scenario
                .controllers
                .get(i)
                .map(|c| c.label.as_str())
                .ok_or_else(|| quad_sim::sim::engine::SimError::UnknownController(i.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let plant_hz = scenario.timing.plant_hz;
    write_log(
        out,
        scenario,
        source,
        &labels,
        options,
        progress,
        |tracks, log, every| {
            log.expect_rows(scenario.timing.steps * tracks.len() as u64);
            let mut failure = None;
            let runs =
                run_lockstep(
                    scenario,
                    indices,
                    RunOptions { record: false },
                    &mut |r| match tracks[r.controller].write_live(log, &r, every, plant_hz) {
                        Ok(()) => ControlFlow::Continue(()),
                        Err(e) => {
                            failure = Some(e);
                            ControlFlow::Break(())
                        }
                    },
                )?;
            match failure {
                Some(e) => Err(e),
                None => Ok(runs),
            }
        },
    )
}

/// The steps every log goes through, `produce` writing the timed topics.
fn write_log<W: Write + Seek + Send, R: std::borrow::Borrow<[RunResult]>>(
    out: W,
    scenario: &Scenario,
    source: &str,
    labels: &[&str],
    options: &LogOptions,
    progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
    produce: impl FnOnce(&mut [Track], &mut log::Log<'_>, Decimation) -> Result<R, LogError>,
) -> Result<(W, LogStats, R), LogError> {
    let every = Decimation::new(options, &scenario.timing)?;
    let mut setup = Setup::create(out, options)?;
    let schemas = Schemas::add(setup.writer(), options.format)?;
    let mut tracks = Track::add_all(&mut setup, &schemas, scenario, labels)?;
    let world = setup.channel(schemas.frame_transform, "/world")?;
    let (runs, messages) = setup.messages(progress, |log| {
        topics::write_world_frame(log, world)?;
        produce(&mut tracks, log, every)
    })?;
    write_records(setup.writer(), scenario, source, runs.borrow(), every)?;
    let (out, stats) = setup.finish(messages)?;
    Ok((out, stats, runs))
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
    let summary = mcap::Summary::read(mcap_bytes)
        .map_err(LogError::Read)?
        .ok_or_else(|| LogError::NotALog("no summary section: not a complete log".into()))?;
    // The mcap crate slices `offset..offset + length` without checking that the sum does
    // not wrap (a crafted index panics it): every index is checked here first.
    let fits = |offset: u64, length: u64| {
        offset
            .checked_add(length)
            .is_some_and(|end| end <= mcap_bytes.len() as u64)
    };
    let bad_index =
        |what: &str| LogError::NotALog(format!("a {what} index points outside the file"));
    let mut scenario_toml = None;
    for index in &summary.attachment_indexes {
        if !fits(index.offset, index.length) {
            return Err(bad_index("attachment"));
        }
        if index.name == "scenario.toml" {
            let a = mcap::read::attachment(mcap_bytes, index).map_err(LogError::Read)?;
            scenario_toml = Some(String::from_utf8_lossy(&a.data).into_owned());
        }
    }
    let scenario_toml =
        scenario_toml.ok_or_else(|| LogError::NotALog("no `scenario.toml` attachment".into()))?;
    let mut run = BTreeMap::new();
    for index in &summary.metadata_indexes {
        if !fits(index.offset, index.length) {
            return Err(bad_index("metadata"));
        }
        if index.name == "run" {
            run = mcap::read::metadata(mcap_bytes, index)
                .map_err(LogError::Read)?
                .metadata;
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

    fn log_with(options: &LogOptions) -> (Vec<u8>, LogStats, Vec<RunResult>) {
        let scenario = Scenario::from_toml(SCENARIO).unwrap();
        let runs = quad_sim::run_all(&scenario).unwrap();
        let (out, stats) = recorded_log(&scenario, &runs, options);
        (out, stats, runs)
    }

    /// The log of the recorded `runs` of `scenario`.
    fn recorded_log(
        scenario: &Scenario,
        runs: &[RunResult],
        options: &LogOptions,
    ) -> (Vec<u8>, LogStats) {
        let (out, stats) = write(
            Cursor::new(Vec::new()),
            scenario,
            "<test>",
            runs,
            options,
            &mut |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        (out.into_inner(), stats)
    }

    /// The log of controllers 0 and 1 of `scenario` written as they run.
    fn live_log(scenario: &Scenario, options: &LogOptions) -> (Vec<u8>, LogStats, Vec<RunResult>) {
        live_log_of(scenario, &[0, 1], options)
    }

    /// The log of controllers `indices` of `scenario` written as they run.
    fn live_log_of(
        scenario: &Scenario,
        indices: &[usize],
        options: &LogOptions,
    ) -> (Vec<u8>, LogStats, Vec<RunResult>) {
        let (out, stats, runs) = run_and_write(
            Cursor::new(Vec::new()),
            scenario,
            "<test>",
            indices,
            options,
            &mut |_, _| ControlFlow::Continue(()),
        )
        .unwrap();
        (out.into_inner(), stats, runs)
    }

    fn log() -> (Vec<u8>, LogStats, Vec<RunResult>) {
        log_with(&LogOptions::default())
    }

    /// The messages of `bytes` on topic `topic`, decoded as `T`.
    fn decoded<T: prost::Message + Default>(bytes: &[u8], topic: &str) -> Vec<(u64, T)> {
        mcap::MessageStream::new(bytes)
            .unwrap()
            .map(Result::unwrap)
            .filter(|m| m.channel.topic == topic)
            .map(|m| (m.log_time, T::decode(&*m.data).unwrap()))
            .collect()
    }

    #[test]
    fn each_topic_is_written_at_its_own_rate_in_time_order() {
        // GIVEN 0.5 s at 1 kHz, rate loop 1 kHz, attitude 250 Hz, truth 100 Hz, scene 50 Hz
        let (bytes, stats, runs) = log();
        let rows = runs[0].record.len() as u64;
        assert_eq!(rows, 500);
        // hybrid starts with h = -1 at eta = cos 45 deg: it jumps at the first tick
        assert_eq!(runs[1].metrics.jumps, 1);
        // THEN per controller: control every row, the attitude sample every 4th, the truth
        // every 10th and at the last row, 2 scene topics every 20th and at the last row; the
        // logic's arc: baseline start and end, hybrid (0, -1, 0), (0, 1, 1) and the end; one
        // jump; and /world
        let per_controller = rows + rows / 4 + (rows / 10 + 1) + 2 * (rows / 20 + 1);
        assert_eq!(stats.messages, 2 * per_controller + 2 + 3 + 1 + 1);
        assert_eq!(stats.channels, 2 * 7 + 1);
        let mut last = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            assert!(m.log_time >= last, "time order");
            last = m.log_time;
            assert_eq!(m.channel.message_encoding, "protobuf");
        }
        assert_eq!(last, 499 * 1_000_000);
        use proto::hybrid_attitude as pb;
        let times = |topic| -> Vec<u64> {
            mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(Result::unwrap)
                .filter(|m| m.channel.topic == topic)
                .map(|m| m.log_time)
                .collect()
        };
        let every = |ms: u64, n: u64| (0..n).map(|i| i * ms * 1_000_000).collect::<Vec<_>>();
        assert_eq!(times("/hybrid/control"), every(1, 500));
        assert_eq!(times("/hybrid/attitude_sample"), every(4, 125));
        let and_the_last = |mut t: Vec<u64>| {
            t.push(499 * 1_000_000);
            t
        };
        assert_eq!(times("/hybrid/truth"), and_the_last(every(10, 50)));
        assert_eq!(times("/hybrid/tf"), and_the_last(every(20, 25)));
        let control = decoded::<pb::Control>(&bytes, "/hybrid/control");
        let (_, c) = &control[3];
        assert_eq!(c.t, 0.003);
        assert_eq!(
            c.motor_thrust_n,
            Vec::<f32>::new(),
            "an attitude plant has no motors"
        );
        let sample = decoded::<pb::AttitudeSample>(&bytes, "/hybrid/attitude_sample");
        assert_eq!(sample[1].1.q_meas, quat_of(runs[1].record.q_meas[4]));
        let truth = decoded::<pb::Truth>(&bytes, "/hybrid/truth");
        assert_eq!(truth[2].1.q, quat_of(runs[1].record.q[20]));
        assert!(truth[2].1.position.is_none());

        let jumps = decoded::<pb::Jump>(&bytes, "/hybrid/jump");
        assert_eq!(jumps.len(), 1);
        let jm = &jumps[0].1;
        assert_eq!(jm.t, 0.0);
        assert_eq!(jm.j, 1);
        assert_eq!(jm.before.unwrap().h, -1);
        assert_eq!(jm.after.unwrap().h, 1);
        assert_eq!(jm.after.unwrap().j, 1);
        let arc = |topic| -> Vec<(u64, i32, u32)> {
            decoded::<pb::Logic>(&bytes, topic)
                .into_iter()
                .map(|(t, l)| (t, l.h, l.j))
                .collect()
        };
        assert_eq!(arc("/baseline/logic"), [(0, 1, 0), (499_000_000, 1, 0)]);
        assert_eq!(
            arc("/hybrid/logic"),
            [(0, -1, 0), (0, 1, 1), (499_000_000, 1, 1)]
        );
        let control_metadata = mcap::Summary::read(&bytes)
            .unwrap()
            .unwrap()
            .channels
            .values()
            .find(|c| c.topic == "/hybrid/control")
            .unwrap()
            .metadata
            .clone();
        assert_eq!(control_metadata["u_kind"], "moments");
    }

    fn quat_of(q: [f64; 4]) -> Option<proto::hybrid_attitude::Quat> {
        Some(proto::hybrid_attitude::Quat {
            w: q[0] as f32,
            x: q[1] as f32,
            y: q[2] as f32,
            z: q[3] as f32,
        })
    }

    #[test]
    fn the_truth_at_the_plant_rate_is_every_plant_step_and_the_other_topics_do_not_change() {
        let (default, default_stats, _) = log();
        for truth_hz in [1000.0, 5000.0] {
            let (bytes, stats, _) = log_with(&LogOptions {
                truth_hz,
                ..LogOptions::default()
            });
            // 500 instead of 50 and the last row's
            assert_eq!(stats.messages, default_stats.messages + 2 * (500 - 51));
            let n = |b: &[u8], topic: &str| {
                mcap::MessageStream::new(b)
                    .unwrap()
                    .filter(|m| m.as_ref().unwrap().channel.topic == topic)
                    .count()
            };
            assert_eq!(n(&bytes, "/baseline/truth"), 500);
            assert_eq!(
                n(&bytes, "/baseline/control"),
                n(&default, "/baseline/control")
            );
        }
        let e = log_options_error(LogOptions {
            truth_hz: 0.0,
            ..LogOptions::default()
        });
        assert!(
            matches!(
                e,
                LogError::BadOption {
                    option: LogOption::TruthHz,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    fn log_options_error(options: LogOptions) -> LogError {
        options.check().unwrap_err()
    }

    #[test]
    fn a_quadrotor_log_carries_the_position_and_the_motors() {
        let scenario = Scenario::from_toml(
            &std::fs::read_to_string(
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/antx_circle.toml"),
            )
            .unwrap()
            .replace("duration_s = 20.0", "duration_s = 0.05"),
        )
        .unwrap();
        let (bytes, _, runs) = live_log_of(&scenario, &[0], &LogOptions::default());
        let label = &runs[0].label;
        use proto::hybrid_attitude as pb;
        let truth = decoded::<pb::Truth>(&bytes, &format!("/{label}/truth"));
        let t = &truth[1].1;
        assert!(t.position.is_some() && t.velocity.is_some() && t.position_sp.is_some());
        assert!(t.pos_err_m.unwrap() >= 0.0);
        let control = decoded::<pb::Control>(&bytes, &format!("/{label}/control"));
        assert_eq!(control[0].1.motor_thrust_n.len(), 4);
        assert!(control[0].1.thrust_sp.unwrap() > 0.0);
    }

    #[test]
    fn logging_a_run_as_it_runs_writes_the_bytes_of_its_record_and_the_same_metrics() {
        for format in [LogFormat::Protobuf, LogFormat::Json] {
            let options = LogOptions {
                format,
                truth_hz: 300.0,
                ..LogOptions::default()
            };
            let (recorded, stats, runs) = log_with(&options);
            let scenario = Scenario::from_toml(SCENARIO).unwrap();
            let (live, live_stats, live_runs) = live_log(&scenario, &options);
            assert!(live == recorded, "{format:?}: the bytes differ");
            assert_eq!(live_stats, stats);
            for (live, recorded) in live_runs.iter().zip(&runs) {
                assert!(live.record.is_empty());
                assert_eq!(live.metrics, recorded.metrics);
                assert_eq!(live.status, recorded.status);
                assert_eq!(live.end_s(), recorded.end_s());
            }
        }
    }

    #[test]
    fn every_protobuf_message_decodes_with_its_schema_to_the_json_message_values() {
        use prost_reflect::{DescriptorPool, DynamicMessage, ReflectMessage, Value};
        // a JSON value of a decoded protobuf message, timestamps spelled as in JSON
        fn to_json(m: &DynamicMessage) -> serde_json::Value {
            if m.descriptor().full_name() == "google.protobuf.Timestamp" {
                let field = |n| {
                    m.get_field_by_name(n)
                        .and_then(|v| v.as_i64().or(v.as_i32().map(i64::from)))
                };
                return serde_json::json!({"sec": field("seconds"), "nsec": field("nanos")});
            }
            let mut obj = serde_json::Map::new();
            for f in m.descriptor().fields() {
                if f.supports_presence() && !m.has_field(&f) {
                    continue;
                }
                let v = m.get_field(&f);
                // an empty repeated field is the JSON's absent optional
                if matches!(&*v, Value::List(l) if l.is_empty()) {
                    continue;
                }
                obj.insert(f.name().to_string(), value(&v));
            }
            serde_json::Value::Object(obj)
        }
        fn value(v: &Value) -> serde_json::Value {
            match v {
                Value::F32(x) => serde_json::json!(f64::from(*x)),
                Value::F64(x) => serde_json::json!(x),
                Value::I32(x) => serde_json::json!(x),
                Value::U32(x) => serde_json::json!(x),
                Value::String(x) => serde_json::json!(x),
                Value::List(l) => l.iter().map(value).collect(),
                Value::Message(m) => to_json(m),
                other => panic!("unexpected {other:?}"),
            }
        }
        // the JSON log's numbers rounded to single precision, as protobuf stores signals
        fn single(v: &serde_json::Value, key: &str) -> serde_json::Value {
            match v {
                serde_json::Value::Object(o) => o
                    .iter()
                    .map(|(k, v)| (k.clone(), single(v, k)))
                    .collect::<serde_json::Map<_, _>>()
                    .into(),
                serde_json::Value::Array(a) => a.iter().map(|x| single(x, key)).collect(),
                serde_json::Value::Number(n) if n.is_f64() && key != "t" => {
                    serde_json::json!(f64::from(n.as_f64().unwrap() as f32))
                }
                other => other.clone(),
            }
        }
        let (protobuf, _, _) = log();
        let (json, _, _) = log_with(&LogOptions {
            format: LogFormat::Json,
            ..LogOptions::default()
        });
        let pb: Vec<_> = mcap::MessageStream::new(&protobuf)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        let js: Vec<_> = mcap::MessageStream::new(&json)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(pb.len(), js.len());
        for (p, j) in pb.iter().zip(&js) {
            assert_eq!(
                (&p.channel.topic, p.log_time),
                (&j.channel.topic, j.log_time)
            );
            let schema = p.channel.schema.as_ref().unwrap();
            assert_eq!(schema.encoding, "protobuf");
            let pool = DescriptorPool::decode(&*schema.data).unwrap();
            let descriptor = pool.get_message_by_name(&schema.name).unwrap();
            let decoded = DynamicMessage::decode(descriptor, &*p.data).unwrap();
            let expected: serde_json::Value = serde_json::from_slice(&j.data).unwrap();
            let got = to_json(&decoded);
            // foxglove's frame transforms are double; their JSON is compared as is
            let want = if schema.name.starts_with("foxglove.") {
                expected
            } else {
                single(&expected, "")
            };
            assert_eq!(got, want, "{} at {}", p.channel.topic, p.log_time);
        }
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

    /// A run whose state diverges (a torque step of 1.7e308 N m at 0.2055 s) ends its
    /// log at the step it diverged: the logic's arc closes there and the truth and the
    /// scene have that row (the last finite state), logged as it runs or from the record.
    #[test]
    fn a_diverged_run_ends_its_log_at_its_last_finite_row() {
        let text = SCENARIO.replacen(
            "[[controllers]]",
            "[[disturbances.torque_body_n_m]]\nkind = \"step\"\nstart_s = 0.2055\n\
             value = [1.7e308, 0, 0]\n[[controllers]]",
            1,
        );
        let scenario = Scenario::from_toml(&text).unwrap();
        let runs = quad_sim::run_all(&scenario).unwrap();
        let end = runs[0].end_s();
        assert!(
            matches!(runs[0].status, quad_sim::ExitStatus::NonFinite { .. }) && end < 0.21,
            "{:?} at {end}",
            runs[0].status
        );
        let options = LogOptions::default();
        let (bytes, _) = recorded_log(&scenario, &runs, &options);
        let (live, _, _) = live_log(&scenario, &options);
        assert!(live == bytes, "live and recorded bytes differ");
        use proto::hybrid_attitude as pb;
        let end_ns = (end * 1e9).round() as u64;
        for label in ["baseline", "hybrid"] {
            let logic = decoded::<pb::Logic>(&bytes, &format!("/{label}/logic"));
            assert_eq!(
                logic.last().unwrap().1.t,
                end,
                "{label}: the arc ends at the divergence"
            );
            for topic in ["truth", "tf", "setpoint"] {
                let times: Vec<u64> = mcap::MessageStream::new(&bytes)
                    .unwrap()
                    .map(Result::unwrap)
                    .filter(|m| m.channel.topic == format!("/{label}/{topic}"))
                    .map(|m| m.log_time)
                    .collect();
                assert_eq!(times.last(), Some(&end_ns), "{label}/{topic}");
            }
            let truth = decoded::<pb::Truth>(&bytes, &format!("/{label}/truth"));
            let q = truth.last().unwrap().1.q.unwrap();
            assert!([q.w, q.x, q.y, q.z].iter().all(|x| x.is_finite()));
        }
    }

    /// The estimate that refuses a log too large for its disk stays within 0.5 to 2.5
    /// times the file actually written (0.6 to 2.4 when measured), on every bundled scenario
    /// shortened to 2 s, in both formats and the three compressions.
    #[test]
    fn the_size_estimate_is_close_to_the_file_written() {
        let names = quad_sim::experiment::bundled::SCENARIOS.iter().map(|s| s.0);
        for name in names {
            let (bundled, _) = quad_sim::experiment::bundled::scenario(name)
                .unwrap()
                .unwrap();
            let mut file = bundled.file.clone();
            file.duration_s = file.duration_s.min(2.0);
            let scenario = Scenario::from_file_model(file).unwrap();
            let indices: Vec<usize> = (0..scenario.controllers.len()).collect();
            for format in [LogFormat::Protobuf, LogFormat::Json] {
                for compression in [Some(Compression::Zstd), Some(Compression::Lz4), None] {
                    let options = LogOptions {
                        format,
                        compression,
                        ..LogOptions::default()
                    };
                    let (_, stats, _) = live_log_of(&scenario, &indices, &options);
                    let estimate = estimated_log_bytes(&scenario, indices.len(), &options).unwrap();
                    let ratio = estimate as f64 / stats.bytes as f64;
                    assert!(
                        (0.5..2.5).contains(&ratio),
                        "{name} {format:?} {compression:?}: estimate {estimate} B, file {} B",
                        stats.bytes
                    );
                }
            }
        }
    }

    /// A log larger than its disk's free space is refused before anything is written.
    #[test]
    #[cfg(target_os = "linux")]
    fn a_log_larger_than_the_free_space_is_refused_before_it_starts() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/flip.mcap");
        assert!(files::free_bytes(dir.path()).is_some());
        let e = with_temp_file(&path, u64::MAX, |_| -> Result<_, LogError> {
            panic!("nothing is written")
        })
        .map(|(_, ())| ())
        .unwrap_err();
        let LogError::NoRoom { needed, free, .. } = &e else {
            panic!("{e}");
        };
        assert!(needed > free, "{e}");
        assert!(
            e.to_string().contains("flip.mcap: the log needs about"),
            "{e}"
        );
        assert!(!path.parent().unwrap().exists(), "nothing created");
        // a relative path whose directories do not exist yet (runs/NAME.mcap in a fresh
        // checkout): the working directory's file system
        assert!(files::free_bytes(Path::new("runs-not-made-yet/a/b")).is_some());
        assert!(files::free_bytes(Path::new("")).is_some());
    }
}
