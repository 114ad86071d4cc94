//! PX4 ULog flight logs read into columns: the topics asked for (each instance its own
//! [`Topic`]: timestamps in microseconds and one `f64` column per flattened field, `q[0]`,
//! `xyz[2]`), the parameters at start and their changes in flight, the info messages and
//! the PX4 version. The one module over the `px4-ulog` crate (PX4's own parser, chosen over
//! the alternatives in `docs/design/ulog-reader.md`), with the guards that crate needs:
//!
//! - it can panic on a malformed record: the read runs under `catch_unwind` and a panic
//!   becomes [`UlogError::Malformed`] (the samples read before it are dropped, not trusted);
//! - it reads an empty file as complete: a file shorter than the 16-byte header, or with no
//!   data, is refused;
//! - it reads an appended-data log cut short as complete: an appended offset of the flag
//!   bits at or past the file's end marks the log truncated.
//!
//! A truncated log (the classic power loss) is read up to its last whole record and flagged
//! ([`Ulog::complete`] false); a corrupted record ends the read with an error naming it.
//! ULog gives a parameter change no time of its own: [`ParameterChange::after_us`] is the
//! last data timestamp before it.

pub mod legacy;
pub mod replay;
pub mod writer;

use px4_ulog::stream_parser::model::{Completeness, FlattenedField, FlattenedFieldType};
use px4_ulog::stream_parser::{
    LittleEndianParser, LogStage, Message, ParameterMessage, SimpleCallbackResult,
};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// At most this many values (samples x fields, over all topics read) are kept: 400 MB of
/// columns.
pub const MAX_VALUES: usize = 50_000_000;

/// At most this many parameters, parameter changes and info messages together (a real log
/// has a few thousand): a log with more is refused as too large.
pub const MAX_ENTRIES: usize = 1_000_000;

/// Why a log cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum UlogError {
    /// The file cannot be opened or read.
    #[error("reading {file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        source: std::io::Error,
    },
    /// Not a ULog file (no `ULog` magic, or shorter than its 16-byte header).
    #[error("reading {file}: not a ULog file ({reason})")]
    NotUlog {
        /// The file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// A record inside the log is damaged.
    #[error("reading {file}: a damaged record ({reason})")]
    Malformed {
        /// The file.
        file: String,
        /// What the parser said.
        reason: String,
    },
    /// The log holds no data messages.
    #[error("reading {file}: the log holds no data")]
    Empty {
        /// The file.
        file: String,
    },
    /// The topics asked for would need more than [`MAX_VALUES`] values, or the log holds
    /// more than [`MAX_ENTRIES`] parameters, changes and info messages.
    #[error(
        "reading {file}: too large (more than {MAX_VALUES} values in the topics asked for, or \
         more than {MAX_ENTRIES} parameters, parameter changes and info messages)"
    )]
    TooLarge {
        /// The file.
        file: String,
    },
}

/// One instance of a logged topic, as columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Topic {
    /// The topic (`vehicle_attitude`).
    pub name: String,
    /// Its instance (`multi_id`).
    pub instance: u8,
    /// Flattened field names (`timestamp`, `q[0]`, ...), in the format's order.
    pub fields: Vec<String>,
    /// Each sample's `timestamp` \[us\].
    pub timestamp_us: Vec<u64>,
    /// One column per field (every type as `f64`; 64-bit integers beyond 2^53 lose digits).
    columns: Vec<Vec<f64>>,
}

impl Topic {
    /// The column of field `name` (`q[0]`), if the topic has it.
    pub fn field(&self, name: &str) -> Option<&[f64]> {
        let i = self.fields.iter().position(|f| f == name)?;
        self.columns.get(i).map(Vec::as_slice)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.timestamp_us.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.timestamp_us.is_empty()
    }
}

/// A parameter changed in flight.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterChange {
    /// The last data timestamp before the change \[us\] (0 before any data).
    pub after_us: u64,
    /// The parameter.
    pub name: String,
    /// Its new value.
    pub value: f64,
}

/// The PX4 version of `ver_sw_release` (`0xAABBCCTT`: major, minor, patch, type; type
/// 255 is a release, 0 a development build).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Px4Version {
    /// Major.
    pub major: u8,
    /// Minor.
    pub minor: u8,
    /// Patch.
    pub patch: u8,
    /// Type (255 release, 192 release candidate, 128 beta, 64 alpha, 0 development).
    pub kind: u8,
}

impl std::fmt::Display for Px4Version {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "v{}.{}.{}", self.major, self.minor, self.patch)
    }
}

/// A log as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Ulog {
    /// The file.
    pub file: String,
    /// False when the log ends partway through a record (read up to its last whole one).
    pub complete: bool,
    /// Info messages (`ver_sw`, `sys_name`, ...): text as text, numbers in decimal.
    pub info: BTreeMap<String, String>,
    /// Multi-part info messages (`hardfault_plain`, `perf_top_preflight`): each key's
    /// size in bytes, all parts together (their contents are not kept).
    pub multi_info: BTreeMap<String, usize>,
    /// Parameters at the start of the log.
    pub parameters: BTreeMap<String, f64>,
    /// Parameters changed in flight, in log order.
    pub parameter_changes: Vec<ParameterChange>,
    /// The topics read, by name then instance.
    pub topics: Vec<Topic>,
    /// Every topic that has data, with its instances (asked for or not).
    pub available: BTreeMap<String, Vec<u8>>,
}

impl Ulog {
    /// Instance `instance` of topic `name`, if it was read and has data.
    pub fn topic(&self, name: &str, instance: u8) -> Option<&Topic> {
        self.topics
            .iter()
            .find(|t| t.name == name && t.instance == instance)
    }

    /// `ver_sw_release` as a version, when the log has one.
    pub fn px4_version(&self) -> Option<Px4Version> {
        let v: u32 = self.info.get("ver_sw_release")?.parse().ok()?;
        let [major, minor, patch, kind] = v.to_be_bytes();
        Some(Px4Version {
            major,
            minor,
            patch,
            kind,
        })
    }

    /// A parameter's value at the start of the log.
    pub fn parameter(&self, name: &str) -> Option<f64> {
        self.parameters.get(name).copied()
    }
}

/// Keep the parser's own panics off stderr: [`read`] catches them and returns
/// [`UlogError::Malformed`], but the default panic hook prints each one first. Installs
/// (once) a hook that stays silent for panics raised inside the `px4-ulog` crate and hands
/// every other panic to the hook before it. The `hybrid` command and the Python module call
/// it at start.
pub fn quiet_parser_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let in_parser = info
                .location()
                .is_some_and(|l| l.file().contains("px4-ulog"));
            if !in_parser {
                previous(info);
            }
        }));
    });
}

/// Read `path`, keeping the topics named in `wanted` (every topic when empty).
pub fn read(path: &Path, wanted: &[&str]) -> Result<Ulog, UlogError> {
    let file = path.display().to_string();
    let bytes_len = check_header(path, &file)?;
    let appended_past_end = appended_offsets(path)
        .map(|offsets| offsets.iter().any(|&o| o != 0 && o >= bytes_len))
        .unwrap_or(false);
    let path_text = path.to_str().ok_or_else(|| UlogError::Io {
        file: file.clone(),
        source: std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "the path is not valid UTF-8",
        ),
    })?;
    let mut state = ReadState::new(wanted);
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        px4_ulog::stream_parser::read_file_with_simple_callback(path_text, &mut |m| state.take(m))
    }));
    let completeness = match outcome {
        Err(_) => {
            return Err(UlogError::Malformed {
                file,
                reason: "the parser failed on a record".into(),
            });
        }
        Ok(Err(e)) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(UlogError::Io { file, source: e });
        }
        Ok(Err(e)) => {
            return Err(UlogError::Malformed {
                file,
                reason: e.to_string(),
            });
        }
        Ok(Ok(c)) => c,
    };
    if state.too_large {
        return Err(UlogError::TooLarge { file });
    }
    let complete = match completeness {
        Completeness::Complete => !appended_past_end,
        Completeness::Truncated => false,
        Completeness::MalformedRecord(reason) => {
            return Err(UlogError::Malformed { file, reason });
        }
    };
    if state.samples == 0 {
        return Err(UlogError::Empty { file });
    }
    Ok(state.finish(file, complete))
}

/// The file's length, after checking its 16-byte header's magic (`ULog` 0x01 0x12 0x35).
fn check_header(path: &Path, file: &str) -> Result<u64, UlogError> {
    use std::io::Read;
    let io = |source| UlogError::Io {
        file: file.to_string(),
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io)?;
    let len = f.metadata().map_err(io)?.len();
    let mut header = [0u8; 16];
    let mut got = 0;
    while got < header.len() {
        match f.read(&mut header[got..]).map_err(io)? {
            0 => break,
            n => got += n,
        }
    }
    if got < header.len() {
        return Err(UlogError::NotUlog {
            file: file.to_string(),
            reason: format!("{got} bytes, shorter than the 16-byte header"),
        });
    }
    if header[..7] != [0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35] {
        return Err(UlogError::NotUlog {
            file: file.to_string(),
            reason: "no ULog magic at the start".into(),
        });
    }
    Ok(len)
}

/// The appended-data offsets of the flag-bits message, the first message after the header
/// when the log has one (`B`: 3-byte message header, 8 + 8 flag bytes, 3 x u64 offsets).
fn appended_offsets(path: &Path) -> Option<[u64; 3]> {
    use std::io::Read;
    let mut buf = [0u8; 16 + 3 + 16 + 24];
    std::fs::File::open(path).ok()?.read_exact(&mut buf).ok()?;
    if buf[18] != b'B' {
        return None;
    }
    let at = |i: usize| {
        let mut b = [0u8; 8];
        b.copy_from_slice(&buf[35 + 8 * i..43 + 8 * i]);
        u64::from_le_bytes(b)
    };
    Some([at(0), at(1), at(2)])
}

/// What the callback collects.
struct ReadState<'a> {
    wanted: &'a [&'a str],
    topics: BTreeMap<(String, u8), Topic>,
    available: BTreeMap<String, Vec<u8>>,
    info: BTreeMap<String, String>,
    multi_info: BTreeMap<String, usize>,
    parameters: BTreeMap<String, f64>,
    changes: Vec<ParameterChange>,
    last_us: u64,
    samples: u64,
    values: usize,
    /// Parameters, changes and info messages seen.
    entries: usize,
    too_large: bool,
}

impl<'a> ReadState<'a> {
    fn new(wanted: &'a [&'a str]) -> Self {
        Self {
            wanted,
            topics: BTreeMap::new(),
            available: BTreeMap::new(),
            info: BTreeMap::new(),
            multi_info: BTreeMap::new(),
            parameters: BTreeMap::new(),
            changes: Vec::new(),
            last_us: 0,
            samples: 0,
            values: 0,
            entries: 0,
            too_large: false,
        }
    }

    fn take(&mut self, m: &Message) -> SimpleCallbackResult {
        match m {
            Message::Data(d) => {
                let format = d.flattened_format;
                let name = format.message_name();
                let instance = d.multi_id.value();
                let t = format
                    .timestamp_field
                    .as_ref()
                    .map(|f| f.parse_timestamp(d.data));
                self.samples += 1;
                if let Some(t) = t {
                    self.last_us = self.last_us.max(t);
                }
                let seen = self.available.entry(name.to_string()).or_default();
                if !seen.contains(&instance) {
                    seen.push(instance);
                }
                if !self.wanted.is_empty() && !self.wanted.contains(&name) {
                    return SimpleCallbackResult::KeepReading;
                }
                let topic = self
                    .topics
                    .entry((name.to_string(), instance))
                    .or_insert_with(|| Topic {
                        name: name.to_string(),
                        instance,
                        fields: format
                            .fields
                            .iter()
                            .map(|f| f.flattened_field_name.clone())
                            .collect(),
                        timestamp_us: Vec::new(),
                        columns: vec![Vec::new(); format.fields.len()],
                    });
                self.values += format.fields.len();
                if self.values > MAX_VALUES {
                    self.too_large = true;
                    return SimpleCallbackResult::Stop;
                }
                topic.timestamp_us.push(t.unwrap_or(0));
                for (column, field) in topic.columns.iter_mut().zip(&format.fields) {
                    column.push(value(d.data, field));
                }
            }
            Message::ParameterMessage(_)
            | Message::InfoMessage(_)
            | Message::MultiInfoMessage(_)
                if self.entries >= MAX_ENTRIES =>
            {
                self.too_large = true;
                return SimpleCallbackResult::Stop;
            }
            Message::ParameterMessage(p) => {
                self.entries += 1;
                let (name, value, stage) = match p {
                    // a float parameter as the decimal it prints as (0.15, not the f32's
                    // 0.15000000596): what was set
                    ParameterMessage::Float(n, v, s) => {
                        (*n, v.to_string().parse().unwrap_or(f64::from(*v)), s)
                    }
                    ParameterMessage::Int32(n, v, s) => (*n, f64::from(*v), s),
                };
                match stage {
                    LogStage::Definitions => {
                        self.parameters.insert(name.to_string(), value);
                    }
                    LogStage::Data => self.changes.push(ParameterChange {
                        after_us: self.last_us,
                        name: name.to_string(),
                        value,
                    }),
                }
            }
            Message::InfoMessage(i) => {
                self.entries += 1;
                self.info
                    .insert(i.key.to_string(), info_text(i.type_str, i.value));
            }
            Message::MultiInfoMessage(i) => {
                self.entries += 1;
                *self.multi_info.entry(i.key.to_string()).or_default() += i.value.len();
            }
            _ => {}
        }
        SimpleCallbackResult::KeepReading
    }

    fn finish(self, file: String, complete: bool) -> Ulog {
        Ulog {
            file,
            complete,
            info: self.info,
            multi_info: self.multi_info,
            parameters: self.parameters,
            parameter_changes: self.changes,
            topics: self.topics.into_values().collect(),
            available: self.available,
        }
    }
}

/// A field's value in a message's bytes (`data` holds the message id first; the offsets
/// count from there, as the parser gives them).
fn value(data: &[u8], field: &FlattenedField) -> f64 {
    let at = &data[usize::from(field.offset)..];
    match field.field_type {
        FlattenedFieldType::Int8 => f64::from(i8::parse(at)),
        FlattenedFieldType::UInt8 | FlattenedFieldType::Char => f64::from(u8::parse(at)),
        FlattenedFieldType::Bool => f64::from(u8::parse(at) != 0),
        FlattenedFieldType::Int16 => f64::from(i16::parse(at)),
        FlattenedFieldType::UInt16 => f64::from(u16::parse(at)),
        FlattenedFieldType::Int32 => f64::from(i32::parse(at)),
        FlattenedFieldType::UInt32 => f64::from(u32::parse(at)),
        FlattenedFieldType::Int64 => i64::parse(at) as f64,
        FlattenedFieldType::UInt64 => u64::parse(at) as f64,
        FlattenedFieldType::Float => f64::from(f32::parse(at)),
        FlattenedFieldType::Double => f64::parse(at),
    }
}

/// An info message's value as text: `char[N]` as text (up to its first NUL), integers in
/// decimal, anything else as its byte count.
fn info_text(type_str: &str, value: &[u8]) -> String {
    let int = |n: usize| -> Option<[u8; 8]> {
        let mut b = [0u8; 8];
        b.get_mut(..n)?.copy_from_slice(value.get(..n)?);
        Some(b)
    };
    if type_str.starts_with("char") {
        let end = value.iter().position(|&b| b == 0).unwrap_or(value.len());
        return String::from_utf8_lossy(&value[..end]).into_owned();
    }
    match type_str {
        "uint32_t" => int(4).map(|b| u64::from_le_bytes(b).to_string()),
        "int32_t" => int(4).map(|b| (u64::from_le_bytes(b) as u32 as i32).to_string()),
        "uint64_t" => int(8).map(|b| u64::from_le_bytes(b).to_string()),
        "int64_t" => int(8).map(|b| i64::from_le_bytes(b).to_string()),
        _ => None,
    }
    .unwrap_or_else(|| format!("<{type_str}, {} bytes>", value.len()))
}

/// Which attitude law a log's firmware ran (see `docs/design/px4-attitude-versions.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttitudeLaw {
    /// The quaternion law with `MC_YAW_WEIGHT` (PX4 v1.8 on): hybrid-core's baseline.
    Quaternion,
    /// The older rotation-matrix law (yaw weight computed from the desired tilt, gains
    /// scaled by `0.2 / MC_*_TC`): not hybrid-core's baseline.
    LegacyDcm,
}

/// The attitude and rate-loop gains of a log's vehicle, as hybrid-attitude's cascade keys
/// take them (SI units; `None`: not in the log).
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeGains {
    /// The law its firmware ran: `MC_YAW_WEIGHT` present means the quaternion law.
    pub law: AttitudeLaw,
    /// Attitude P per axis [1/s] (`MC_ROLL_P`, `MC_PITCH_P`, `MC_YAW_P`; the legacy law's
    /// roll and pitch scaled by `0.2 / MC_*_TC` as it applies them).
    pub kp: [Option<f64>; 3],
    /// `MC_YAW_WEIGHT`.
    pub yaw_weight: Option<f64>,
    /// `MC_*RATE_MAX` [rad/s] (logged in deg/s).
    pub rate_limit_rad_s: [Option<f64>; 3],
    /// Rate PID P, I, D, FF per axis (`MC_*RATE_P/I/D/FF`, times `MC_*RATE_K` where logged:
    /// PX4 applies `K` to P, I and D).
    pub rate_p: [Option<f64>; 3],
    /// Rate I.
    pub rate_i: [Option<f64>; 3],
    /// Rate D.
    pub rate_d: [Option<f64>; 3],
    /// Rate feed-forward.
    pub rate_ff: [Option<f64>; 3],
    /// Rate integrator limits (`MC_RR_INT_LIM`, `MC_PR_INT_LIM`, `MC_YR_INT_LIM`).
    pub rate_integrator_limit: [Option<f64>; 3],
    /// The rate loop's rate \[Hz\] (`IMU_GYRO_RATEMAX`, PX4 v1.11 on; older firmware ran it at
    /// the gyro's rate).
    pub rate_loop_hz: Option<f64>,
    /// The attitude loop's rate \[Hz\]: the attitude estimate's (`IMU_INTEG_RATE`, v1.11 on).
    pub attitude_loop_hz: Option<f64>,
    /// The parameters looked for and not found (the loop rates' are not counted).
    pub missing: Vec<String>,
}

impl Ulog {
    /// The vehicle's attitude and rate-loop gains.
    pub fn attitude_gains(&self) -> AttitudeGains {
        let mut missing = Vec::new();
        let mut get = |name: String| {
            let v = self.parameter(&name);
            if v.is_none() {
                missing.push(name);
            }
            v
        };
        let axes = ["ROLL", "PITCH", "YAW"];
        let short = ["RR", "PR", "YR"];
        let law = if self.parameters.contains_key("MC_YAW_WEIGHT") {
            AttitudeLaw::Quaternion
        } else {
            AttitudeLaw::LegacyDcm
        };
        let yaw_weight = match law {
            AttitudeLaw::Quaternion => get("MC_YAW_WEIGHT".into()),
            AttitudeLaw::LegacyDcm => None,
        };
        let mut kp = axes.map(|a| get(format!("MC_{a}_P")));
        if law == AttitudeLaw::LegacyDcm {
            for (i, a) in axes.iter().take(2).enumerate() {
                if let (Some(p), Some(tc)) = (kp[i], self.parameter(&format!("MC_{a}_TC"))) {
                    kp[i] = Some(p * 0.2 / tc);
                }
            }
        }
        let rate_limit_rad_s = axes.map(|a| get(format!("MC_{a}RATE_MAX")).map(f64::to_radians));
        let k = axes.map(|a| self.parameter(&format!("MC_{a}RATE_K")).unwrap_or(1.0));
        let mut pid = |what: &str| {
            let mut out = [None; 3];
            for (i, a) in axes.iter().enumerate() {
                let scale = if what == "FF" { 1.0 } else { k[i] };
                out[i] = get(format!("MC_{a}RATE_{what}")).map(|v| v * scale);
            }
            out
        };
        let (rate_p, rate_i, rate_d, rate_ff) = (pid("P"), pid("I"), pid("D"), pid("FF"));
        let rate_integrator_limit = short.map(|s| get(format!("MC_{s}_INT_LIM")));
        AttitudeGains {
            law,
            kp,
            yaw_weight,
            rate_limit_rad_s,
            rate_p,
            rate_i,
            rate_d,
            rate_ff,
            rate_integrator_limit,
            rate_loop_hz: self.parameter("IMU_GYRO_RATEMAX").filter(|v| *v > 0.0),
            attitude_loop_hz: self.parameter("IMU_INTEG_RATE").filter(|v| *v > 0.0),
            missing,
        }
    }
}

/// A number as TOML (shortest form that reads back the same `f64`).
fn num(x: f64) -> String {
    let s = format!("{x}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

impl Ulog {
    /// The vehicle's gains as a `[[controllers]]` entry of a hybrid-attitude scenario file
    /// (the `baseline` cascade's keys, SI units), with comments: the PX4 version and
    /// airframe, the attitude law its firmware ran, the parameters the log lacks (what
    /// `hybrid params` prints).
    pub fn controller_toml(&self) -> String {
        let log = self;
        let g = log.attitude_gains();
        let mut out = String::new();
        let version = log
            .px4_version()
            .map_or_else(|| "no ver_sw_release".to_string(), |v| v.to_string());
        let sw = log.info.get("ver_sw").map_or("?", String::as_str);
        let airframe = log
            .parameter("SYS_AUTOSTART")
            .map_or_else(|| "?".to_string(), |a| format!("{a}"));
        let _ = writeln!(
            out,
            "# From {}: PX4 {version} (ver_sw {sw}), SYS_AUTOSTART {airframe}{}.",
            log.file,
            if log.complete { "" } else { ", log truncated" }
        );
        match g.law {
            AttitudeLaw::Quaternion => {
                let _ = writeln!(
                    out,
                    "# Its attitude law is the quaternion law with MC_YAW_WEIGHT, the baseline's."
                );
            }
            AttitudeLaw::LegacyDcm => {
                let _ = writeln!(
                    out,
                    "# Its firmware ran the older rotation-matrix attitude law (no MC_YAW_WEIGHT; yaw \
                 weight from the desired tilt), not the baseline's: kp below is that law's gain \
                 (roll/pitch MC_*_P x 0.2 / MC_*_TC), yaw_weight left to the default."
                );
            }
        }
        if !g.missing.is_empty() {
            let _ = writeln!(
                out,
                "# Not in the log (the defaults stand): {}",
                g.missing.join(", ")
            );
        }
        let _ = writeln!(
            out,
            "[[controllers]]\nkind = \"baseline\"\nlabel = \"px4_log\""
        );
        let vector = |out: &mut String, key: &str, v: &[Option<f64>; 3]| {
            if v.iter().all(Option::is_some) {
                let items: Vec<String> = v.iter().map(|x| num(x.unwrap_or_default())).collect();
                let _ = writeln!(out, "{key} = [{}]", items.join(", "));
            }
        };
        vector(&mut out, "kp", &g.kp);
        if let Some(w) = g.yaw_weight {
            let _ = writeln!(out, "yaw_weight = {}", num(w));
        }
        vector(&mut out, "rate_limit_rad_s", &g.rate_limit_rad_s);
        vector(&mut out, "rate_p", &g.rate_p);
        vector(&mut out, "rate_i", &g.rate_i);
        vector(&mut out, "rate_d", &g.rate_d);
        vector(&mut out, "rate_ff", &g.rate_ff);
        vector(&mut out, "rate_integrator_limit", &g.rate_integrator_limit);
        if g.rate_loop_hz.is_some() || g.attitude_loop_hz.is_some() {
            let _ = writeln!(
                out,
                "# The loops' rates, for the scenario's [rates] table (IMU_GYRO_RATEMAX, IMU_INTEG_RATE):"
            );
            if let Some(hz) = g.rate_loop_hz {
                let _ = writeln!(out, "# rate_loop_hz = {hz}");
            }
            if let Some(hz) = g.attitude_loop_hz {
                let _ = writeln!(out, "# attitude_loop_hz = {hz}");
            }
        }
        out
    }
}
