//! The MCAP log of a PX4 flight-log replay (`hybrid replay`): the logged signals and the
//! replayed ones under PX4's topic names and field names, so Foxglove's Plot panel
//! overlays `vehicle_rates_setpoint.roll` and `replay/vehicle_rates_setpoint.roll` with no
//! setup. JSON channels with JSON Schemas (a replay log is small: one message per logged
//! sample and topic).
//!
//! | topic | fields | when |
//! |---|---|---|
//! | `vehicle_attitude` | `timestamp` \[us\], `q` (`w, x, y, z`, body -> NED) | each logged attitude the replay used, at its own time |
//! | `vehicle_attitude_setpoint` | `timestamp`, `q_d`, `yaw_sp_move_rate` \[rad/s\] | each setpoint used, at its own time, once (as first used: turned by a reset that came before it was) |
//! | `vehicle_rates_setpoint` | `timestamp`, `roll`, `pitch`, `yaw` \[rad/s\] | PX4's, each replayed sample |
//! | `replay/vehicle_rates_setpoint` | same | the firmware's law replayed |
//! | `replay/baseline/vehicle_rates_setpoint` | same | hybrid-core's baseline (legacy logs only: otherwise it is the line above) |
//! | `replay/hybrid/vehicle_rates_setpoint` | same | the hybrid law |
//! | `replay/error` | `timestamp`, `roll`, `pitch`, `yaw` | replayed - logged \[rad/s\] |
//! | `replay/hybrid/logic` | `timestamp`, `h`, `baseline_sign`, `jumped`, `eta_e`, `error_deg` | each replayed sample |
//!
//! Log time is PX4's timestamp in nanoseconds. Metadata `replay` (file, version,
//! semantics, delta); attachment `replay.json` (the summary `hybrid replay --json` prints).
//! Written atomically like every log of this crate.

use crate::log::{Setup, json_schema};
use crate::writer::Writer;
use crate::{LogError, LogFormat, LogOptions, LogStats};
use hybrid_ulog::replay::{Replay, ReplaySample};
use schemars::JsonSchema;
use serde::Serialize;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};
use std::io::{Seek, Write};
use std::path::Path;

/// `vehicle_attitude`.
#[derive(Serialize, JsonSchema)]
struct VehicleAttitude {
    /// \[us\]
    timestamp: u64,
    /// `w, x, y, z`, body -> NED.
    q: [f64; 4],
}

/// `vehicle_attitude_setpoint`.
#[derive(Serialize, JsonSchema)]
struct VehicleAttitudeSetpoint {
    /// \[us\]
    timestamp: u64,
    /// `w, x, y, z`, body -> NED.
    q_d: [f64; 4],
    /// \[rad/s\]
    yaw_sp_move_rate: f64,
}

/// `vehicle_rates_setpoint` (body rates \[rad/s\]).
#[derive(Serialize, JsonSchema)]
struct VehicleRatesSetpoint {
    /// \[us\]
    timestamp: u64,
    roll: f64,
    pitch: f64,
    yaw: f64,
}

/// The hybrid's logic against the baseline's sign.
#[derive(Serialize, JsonSchema)]
struct ReplayLogic {
    /// \[us\]
    timestamp: u64,
    /// The hybrid's `h` (+1 or -1).
    h: i8,
    /// The baseline's sign.
    baseline_sign: i8,
    /// Whether `h` jumped at this sample.
    jumped: bool,
    /// Scalar part of the error quaternion.
    eta_e: f64,
    /// Attitude error angle `2 acos|eta_e|` \[deg\].
    error_deg: f64,
}

/// Messages waiting to be written: `(log time [us], arrival, channel, data)`, oldest first.
type Pending = BinaryHeap<Reverse<(u64, u64, u16, Vec<u8>)>>;

fn rates(t: u64, v: [f64; 3]) -> VehicleRatesSetpoint {
    VehicleRatesSetpoint {
        timestamp: t,
        roll: v[0],
        pitch: v[1],
        yaw: v[2],
    }
}

/// JSON of a message (the replay's samples are finite: the replay leaves out the others).
fn json<T: Serialize>(m: &T) -> Result<Vec<u8>, LogError> {
    Ok(serde_json::to_vec(m)?)
}

/// Write the replay's log to `path`, atomically (a temporary file beside it, renamed once
/// complete).
pub fn write_replay_file(path: &Path, replay: &Replay) -> Result<LogStats, LogError> {
    let (stats, ()) = crate::files::with_temp_file(path, 0, |file| {
        let (file, stats) = write_replay(file, replay)?;
        Ok((file, stats, ()))
    })?;
    Ok(stats)
}

/// Write the replay's log to any seekable writer and hand it back.
pub fn write_replay<W: Write + Seek>(out: W, replay: &Replay) -> Result<(W, LogStats), LogError> {
    // The run logs' writer setup (zstd level 1 on the writer thread, the default chunk
    // size), in JSON.
    let options = LogOptions {
        format: LogFormat::Json,
        ..LogOptions::default()
    };
    let mut setup = Setup::create(out, &options)?;
    let legacy = replay.semantics == hybrid_ulog::replay::Semantics::LegacyDcm;
    let attitude_schema =
        json_schema::<VehicleAttitude, _>(setup.writer(), "px4.vehicle_attitude")?;
    let setpoint_schema =
        json_schema::<VehicleAttitudeSetpoint, _>(setup.writer(), "px4.vehicle_attitude_setpoint")?;
    let rates_schema =
        json_schema::<VehicleRatesSetpoint, _>(setup.writer(), "px4.vehicle_rates_setpoint")?;
    let logic_schema =
        json_schema::<ReplayLogic, _>(setup.writer(), "hybrid_attitude.ReplayLogic")?;
    let ch_attitude = setup.channel(attitude_schema, "vehicle_attitude")?;
    let ch_setpoint = setup.channel(setpoint_schema, "vehicle_attitude_setpoint")?;
    let ch_logged = setup.channel(rates_schema, "vehicle_rates_setpoint")?;
    let ch_replayed = setup.channel(rates_schema, "replay/vehicle_rates_setpoint")?;
    let ch_baseline = if legacy {
        Some(setup.channel(rates_schema, "replay/baseline/vehicle_rates_setpoint")?)
    } else {
        None
    };
    let ch_hybrid = setup.channel(rates_schema, "replay/hybrid/vehicle_rates_setpoint")?;
    let ch_error = setup.channel(rates_schema, "replay/error")?;
    let ch_logic = setup.channel(logic_schema, "replay/hybrid/logic")?;
    let w = setup.writer();

    // Streamed in time order through a small reorder buffer: the attitudes and setpoints
    // used come in time order, each at or before its sample, but a setpoint can be older
    // than the previous sample (v1.11 uses it a tick late). Every later message is at or
    // after the current sample's oldest input, so whatever is older than that can go out.
    // A setpoint is written once, as first used.
    let mut sequence: BTreeMap<u16, u32> = BTreeMap::new();
    let mut messages = 0u64;
    let mut pending: Pending = BinaryHeap::new();
    let mut order = 0u64;
    let mut push = |pending: &mut BinaryHeap<_>, t: u64, ch: u16, data: Vec<u8>| {
        order += 1;
        pending.push(Reverse((t, order, ch, data)));
    };
    let mut flush =
        |w: &mut Writer<W>, pending: &mut Pending, until: u64| -> Result<(), LogError> {
            while pending.peek().is_some_and(|m| m.0.0 <= until) {
                let Some(Reverse((t, _, channel_id, data))) = pending.pop() else {
                    break;
                };
                let seq = sequence.entry(channel_id).or_default();
                *seq = seq.wrapping_add(1);
                messages += 1;
                let ns = t.saturating_mul(1000);
                w.message(channel_id, *seq, ns, &data)?;
            }
            Ok(())
        };
    let (mut last_attitude, mut last_setpoint) = (None, None);
    for s in &replay.samples {
        let ReplaySample { t_us: t, .. } = *s;
        let t_att = t.saturating_sub(s.attitude_age_us);
        let t_sp = t.saturating_sub(s.setpoint_age_us);
        flush(w, &mut pending, t_att.min(t_sp).saturating_sub(1))?;
        if last_attitude != Some(t_att) {
            last_attitude = Some(t_att);
            let m = VehicleAttitude {
                timestamp: t_att,
                q: s.q,
            };
            push(&mut pending, t_att, ch_attitude, json(&m)?);
        }
        if last_setpoint != Some(t_sp) {
            last_setpoint = Some(t_sp);
            let m = VehicleAttitudeSetpoint {
                timestamp: t_sp,
                q_d: s.q_d,
                yaw_sp_move_rate: s.yaw_rate,
            };
            push(&mut pending, t_sp, ch_setpoint, json(&m)?);
        }
        push(&mut pending, t, ch_logged, json(&rates(t, s.logged))?);
        push(&mut pending, t, ch_replayed, json(&rates(t, s.replayed))?);
        if let Some(ch) = ch_baseline {
            push(&mut pending, t, ch, json(&rates(t, s.baseline))?);
        }
        push(&mut pending, t, ch_hybrid, json(&rates(t, s.hybrid))?);
        let error: [f64; 3] = std::array::from_fn(|i| s.replayed[i] - s.logged[i]);
        push(&mut pending, t, ch_error, json(&rates(t, error))?);
        let logic = ReplayLogic {
            timestamp: t,
            h: s.hybrid_h,
            baseline_sign: s.baseline_sign,
            jumped: s.hybrid_jumped,
            eta_e: s.eta_e,
            error_deg: (2.0 * s.eta_e.abs().min(1.0).acos()).to_degrees(),
        };
        push(&mut pending, t, ch_logic, json(&logic)?);
    }
    flush(w, &mut pending, u64::MAX)?;
    let mut metadata = BTreeMap::new();
    metadata.insert("file".to_string(), replay.file.clone());
    metadata.insert(
        "px4_version".to_string(),
        replay.px4_version.clone().unwrap_or_default(),
    );
    metadata.insert(
        "ver_sw".to_string(),
        replay.ver_sw.clone().unwrap_or_default(),
    );
    metadata.insert("semantics".to_string(), replay.semantics.name().to_string());
    metadata.insert("delta".to_string(), replay.hybrid.delta.to_string());
    w.write_metadata("replay", &metadata)?;
    let summary = serde_json::to_vec_pretty(replay)?;
    w.attach("replay.json", "application/json", &summary)?;
    setup.finish(messages)
}
