//! A small, dependency-free writer of PX4 ULog files (format version 1, the layout in
//! <https://docs.px4.io/main/en/dev_log/ulog_file_format.html>), for synthetic flight logs
//! in tests (a yaw error near 180 deg, which no recorded log has) and for users who want a
//! log to test with. The file is built in memory and read back by [`crate::read`].
//!
//! ```
//! use hybrid_ulog::writer::{FieldType, UlogWriter};
//!
//! # fn main() -> Result<(), hybrid_ulog::writer::WriterError> {
//! let mut w = UlogWriter::new(1_000);
//! w.info_u32("ver_sw_release", 0x010F_00FF)
//!     .parameter_f32("MC_ROLL_P", 6.5);
//! w.format(
//!     "vehicle_attitude",
//!     &[(FieldType::F32, "q", 4), (FieldType::U8, "quat_reset_counter", 1)],
//! )?;
//! let id = w.subscribe("vehicle_attitude", 0)?;
//! w.data(id, 2_000, &[1.0, 0.0, 0.0, 0.0, 0.0])?;
//! let bytes = w.try_finish()?;
//! assert_eq!(&bytes[..4], b"ULog");
//! # Ok(())
//! # }
//! ```
//!
//! Layout written: the 16-byte header (magic, version 1, start timestamp), a Flag Bits
//! (`B`) message with every flag and appended offset zero, the definitions section (every
//! `F`, `I` and `P` message, in call order) and then the data section (`A` subscriptions,
//! `D` samples and in-flight `P` changes, in call order). Because the two sections are
//! kept apart until [`UlogWriter::finish`], formats, info and start parameters may be
//! declared at any time, also after data was written: they still land in the definitions
//! section, ahead of every subscription, as every reader requires. No padding fields are
//! written (ULog does not need them; PX4 adds them only to mirror its C structs).
//!
//! Every name (topic, field, info key, parameter) must be a C identifier: ASCII letters,
//! digits and `_`, not starting with a digit. The chaining methods (`info_*`,
//! `parameter_*`) cannot return an error: a name or value they cannot encode leaves their
//! message out and is kept as [`UlogWriter::error`], which [`UlogWriter::try_finish`] and
//! [`UlogWriter::write_file`] report.

use std::collections::{BTreeMap, BTreeSet};
use std::ffi::OsString;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The largest message payload ULog can frame (its size is a `u16`) \[bytes\].
pub const MAX_PAYLOAD: usize = u16::MAX as usize;

/// The largest key of an info or parameter message (`"float MC_ROLL_P"`; its length is a
/// `u8`) \[bytes\].
pub const MAX_KEY: usize = u8::MAX as usize;

/// The longest array a format can declare (the reader parses the length as an `i16`).
pub const MAX_ARRAY_LEN: usize = i16::MAX as usize;

/// The ULog file magic, the first 7 bytes of the header.
const MAGIC: [u8; 7] = [0x55, 0x4c, 0x6f, 0x67, 0x01, 0x12, 0x35];

/// Field types of a format (the ULog type names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldType {
    /// `uint8_t`.
    U8,
    /// `int8_t`.
    I8,
    /// `uint16_t`.
    U16,
    /// `int16_t`.
    I16,
    /// `uint32_t`.
    U32,
    /// `int32_t`.
    I32,
    /// `uint64_t`.
    U64,
    /// `int64_t`.
    I64,
    /// `float` (IEEE 754 single).
    F32,
    /// `double` (IEEE 754 double).
    F64,
    /// `bool` (one byte, 0 or 1).
    Bool,
}

impl FieldType {
    /// The ULog type name (`"uint8_t"`, `"float"`, `"double"`, `"bool"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            FieldType::U8 => "uint8_t",
            FieldType::I8 => "int8_t",
            FieldType::U16 => "uint16_t",
            FieldType::I16 => "int16_t",
            FieldType::U32 => "uint32_t",
            FieldType::I32 => "int32_t",
            FieldType::U64 => "uint64_t",
            FieldType::I64 => "int64_t",
            FieldType::F32 => "float",
            FieldType::F64 => "double",
            FieldType::Bool => "bool",
        }
    }

    /// The size of one value \[bytes\].
    pub fn size(self) -> usize {
        match self {
            FieldType::U8 | FieldType::I8 | FieldType::Bool => 1,
            FieldType::U16 | FieldType::I16 => 2,
            FieldType::U32 | FieldType::I32 | FieldType::F32 => 4,
            FieldType::U64 | FieldType::I64 | FieldType::F64 => 8,
        }
    }

    /// Whether a value of this type is an integer (or bool), which NaN cannot become.
    fn is_integer(self) -> bool {
        !matches!(self, FieldType::F32 | FieldType::F64)
    }

    /// Append `v` converted to this type, little endian: integers rounded to nearest
    /// (ties away from zero) and saturated at the type's range, floats rounded to nearest
    /// `f32` (overflowing to infinity), bool `v != 0`.
    fn encode(self, v: f64, out: &mut Vec<u8>) {
        // `as` from f64 to an integer saturates (and maps NaN to 0, refused before here).
        let r = v.round();
        match self {
            FieldType::U8 => out.push(r as u8),
            FieldType::I8 => out.extend_from_slice(&(r as i8).to_le_bytes()),
            FieldType::U16 => out.extend_from_slice(&(r as u16).to_le_bytes()),
            FieldType::I16 => out.extend_from_slice(&(r as i16).to_le_bytes()),
            FieldType::U32 => out.extend_from_slice(&(r as u32).to_le_bytes()),
            FieldType::I32 => out.extend_from_slice(&(r as i32).to_le_bytes()),
            FieldType::U64 => out.extend_from_slice(&(r as u64).to_le_bytes()),
            FieldType::I64 => out.extend_from_slice(&(r as i64).to_le_bytes()),
            FieldType::F32 => out.extend_from_slice(&(v as f32).to_le_bytes()),
            FieldType::F64 => out.extend_from_slice(&v.to_le_bytes()),
            FieldType::Bool => out.push(u8::from(v != 0.0)),
        }
    }
}

/// Why the writer refused a call.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WriterError {
    /// A subscription names a topic with no format declared.
    #[error("no format declared for topic {0}")]
    UnknownTopic(String),
    /// A data sample names a `msg_id` no subscription returned.
    #[error("no subscription has msg_id {0}")]
    UnknownMsgId(u16),
    /// A data sample has a different number of values than its format has scalars.
    #[error("topic {topic}: {got} values for {expected} scalar fields")]
    WrongValueCount {
        /// The topic.
        topic: String,
        /// Scalars in its format (array elements counted, `timestamp` not).
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A topic's format was declared twice.
    #[error("topic {0} has a format already")]
    DuplicateFormat(String),
    /// A name is not a C identifier (ASCII letters, digits, `_`, not starting with a
    /// digit), or is reserved (a field `timestamp`, which every format has first, or
    /// `_padding*`, which readers skip).
    #[error("{kind} name {name:?} is not a C identifier or is reserved")]
    InvalidName {
        /// What the name names (`"topic"`, `"field"`, `"info key"`, `"parameter"`).
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A format names one field twice.
    #[error("topic {topic}: field {field} declared twice")]
    DuplicateField {
        /// The topic.
        topic: String,
        /// The field.
        field: String,
    },
    /// A format field's array length is 0 or above [`MAX_ARRAY_LEN`] (1 is a scalar).
    #[error(
        "topic {topic}: field {field} has length {len} (1 for a scalar, 2..={MAX_ARRAY_LEN} for an array)"
    )]
    BadArrayLength {
        /// The topic.
        topic: String,
        /// The field.
        field: String,
        /// The length given.
        len: usize,
    },
    /// A message would exceed what ULog can frame: a payload above [`MAX_PAYLOAD`]
    /// bytes or a key above [`MAX_KEY`] bytes.
    #[error("{what}: {bytes} bytes, more than the {max} ULog allows")]
    TooLarge {
        /// Which message or key.
        what: String,
        /// Its size \[bytes\].
        bytes: usize,
        /// The limit \[bytes\].
        max: usize,
    },
    /// The instance `multi_id` of a topic is subscribed already.
    #[error("topic {topic} instance {multi_id} is subscribed already")]
    DuplicateSubscription {
        /// The topic.
        topic: String,
        /// The instance.
        multi_id: u8,
    },
    /// Every `msg_id` (0..=65535) is taken.
    #[error("more than 65536 subscriptions")]
    TooManySubscriptions,
    /// NaN given for an integer or bool field (it has no nearest integer).
    #[error("topic {topic}: NaN for integer field {field}")]
    NanForInteger {
        /// The topic.
        topic: String,
        /// The flattened field (`q[2]`).
        field: String,
    },
}

/// A declared format, flattened: one entry per scalar after the leading `timestamp`.
#[derive(Debug, Clone)]
struct Format {
    /// (type, flattened name `q[0]`) per scalar, in order.
    scalars: Vec<(FieldType, String)>,
    /// A data message's payload size: msg_id, timestamp and the scalars \[bytes\].
    payload: usize,
}

/// A ULog file built in memory: [`UlogWriter::new`], then formats, info, parameters,
/// subscriptions and data in any order (see the module documentation for where each
/// lands), then [`UlogWriter::finish`] or [`UlogWriter::write_file`].
#[derive(Debug, Clone)]
pub struct UlogWriter {
    /// Header and Flag Bits.
    header: Vec<u8>,
    /// `F`, `I`, `P` messages.
    definitions: Vec<u8>,
    /// `A`, `D` and in-flight `P` messages.
    data: Vec<u8>,
    /// Parameter changes made before the first subscription, written right after it.
    pending_changes: Vec<u8>,
    /// Formats by topic.
    formats: BTreeMap<String, Format>,
    /// (topic, multi_id) per msg_id, in msg_id order.
    subscriptions: Vec<(String, u8)>,
    /// The (topic, multi_id) pairs subscribed.
    subscribed: BTreeSet<(String, u8)>,
    /// The first problem a chaining method met.
    first_error: Option<WriterError>,
}

impl UlogWriter {
    /// A log that started at `start_timestamp_us` \[us, the logger's clock\]: the header
    /// (magic `ULog` 0x01 0x12 0x35, version 1, the timestamp) and a Flag Bits message
    /// with all flags zero (no appended data).
    pub fn new(start_timestamp_us: u64) -> Self {
        let mut header = Vec::with_capacity(16 + 3 + 40);
        header.extend_from_slice(&MAGIC);
        header.push(1);
        header.extend_from_slice(&start_timestamp_us.to_le_bytes());
        // compat_flags[8], incompat_flags[8], appended_offsets[3] (u64): all zero
        push_message(&mut header, b'B', &[0u8; 40]);
        Self {
            header,
            definitions: Vec::new(),
            data: Vec::new(),
            pending_changes: Vec::new(),
            formats: BTreeMap::new(),
            subscriptions: Vec::new(),
            subscribed: BTreeSet::new(),
            first_error: None,
        }
    }

    /// An info message (`I`) `uint32_t key` (`ver_sw_release`, `0xAABBCCTT`), in the
    /// definitions section.
    pub fn info_u32(&mut self, key: &str, value: u32) -> &mut Self {
        self.keyed(
            b'I',
            "info key",
            "uint32_t",
            key,
            &value.to_le_bytes(),
            false,
        );
        self
    }

    /// An info message (`I`) `char[N] key` with `value`'s N UTF-8 bytes (`ver_sw`, the git
    /// hash; no terminating NUL, as ULog stores strings; the reader stops at an interior
    /// NUL), in the definitions section.
    pub fn info_str(&mut self, key: &str, value: &str) -> &mut Self {
        let ty = format!("char[{}]", value.len());
        self.keyed(b'I', "info key", &ty, key, value.as_bytes(), false);
        self
    }

    /// A parameter's value at the start of the log (`P` `float NAME`, in the definitions
    /// section, also when called after data). The reader reports it in
    /// [`crate::Ulog::parameters`] as the decimal the `f32` prints as.
    pub fn parameter_f32(&mut self, name: &str, value: f32) -> &mut Self {
        self.keyed(
            b'P',
            "parameter",
            "float",
            name,
            &value.to_le_bytes(),
            false,
        );
        self
    }

    /// A parameter's value at the start of the log (`P` `int32_t NAME`, in the
    /// definitions section, also when called after data).
    pub fn parameter_i32(&mut self, name: &str, value: i32) -> &mut Self {
        self.keyed(
            b'P',
            "parameter",
            "int32_t",
            name,
            &value.to_le_bytes(),
            false,
        );
        self
    }

    /// A parameter changed in flight: a `P` `float NAME` in the data section, after every
    /// sample written so far (the reader reports it in [`crate::Ulog::parameter_changes`],
    /// after the last data timestamp before it). A change made before the first
    /// subscription is written right after that subscription, where the data section
    /// begins (a `P` before it would read as a start value).
    pub fn parameter_change_f32(&mut self, name: &str, value: f32) -> &mut Self {
        self.keyed(b'P', "parameter", "float", name, &value.to_le_bytes(), true);
        self
    }

    /// A parameter changed in flight: `P` `int32_t NAME`, as
    /// [`UlogWriter::parameter_change_f32`].
    pub fn parameter_change_i32(&mut self, name: &str, value: i32) -> &mut Self {
        self.keyed(
            b'P',
            "parameter",
            "int32_t",
            name,
            &value.to_le_bytes(),
            true,
        );
        self
    }

    /// Declare a topic's format (`F`, in the definitions section, also when called after
    /// data): `fields` as (type, name, length) after the implicit leading
    /// `uint64_t timestamp` \[us\]; length 1 is a scalar (`float yaw`), more an array
    /// (`(F32, "q", 4)` is `float[4] q`, read back as `q[0]`..`q[3]`).
    pub fn format(
        &mut self,
        topic: &str,
        fields: &[(FieldType, &str, usize)],
    ) -> Result<(), WriterError> {
        check_name("topic", topic)?;
        if self.formats.contains_key(topic) {
            return Err(WriterError::DuplicateFormat(topic.to_string()));
        }
        let mut text = format!("{topic}:uint64_t timestamp;");
        let mut names = BTreeSet::new();
        let mut scalars = Vec::new();
        let mut payload = 2 + 8;
        for &(ty, name, len) in fields {
            check_name("field", name)?;
            if name == "timestamp" || name.starts_with("_padding") {
                return Err(WriterError::InvalidName {
                    kind: "field",
                    name: name.to_string(),
                });
            }
            if !names.insert(name) {
                return Err(WriterError::DuplicateField {
                    topic: topic.to_string(),
                    field: name.to_string(),
                });
            }
            match len {
                1 => {
                    let _ = write!(text, "{} {name};", ty.name());
                    scalars.push((ty, name.to_string()));
                }
                2..=MAX_ARRAY_LEN => {
                    let _ = write!(text, "{}[{len}] {name};", ty.name());
                    scalars.extend((0..len).map(|i| (ty, format!("{name}[{i}]"))));
                }
                _ => {
                    return Err(WriterError::BadArrayLength {
                        topic: topic.to_string(),
                        field: name.to_string(),
                        len,
                    });
                }
            }
            payload += ty.size() * len;
        }
        if payload > MAX_PAYLOAD {
            return Err(WriterError::TooLarge {
                what: format!("a {topic} data message"),
                bytes: payload,
                max: MAX_PAYLOAD,
            });
        }
        if text.len() > MAX_PAYLOAD {
            return Err(WriterError::TooLarge {
                what: format!("the {topic} format"),
                bytes: text.len(),
                max: MAX_PAYLOAD,
            });
        }
        push_message(&mut self.definitions, b'F', text.as_bytes());
        self.formats
            .insert(topic.to_string(), Format { scalars, payload });
        Ok(())
    }

    /// Subscribe (`A`, in the data section) instance `multi_id` of a declared topic;
    /// returns its `msg_id` (0, 1, 2, ... in subscription order), for
    /// [`UlogWriter::data`].
    pub fn subscribe(&mut self, topic: &str, multi_id: u8) -> Result<u16, WriterError> {
        if !self.formats.contains_key(topic) {
            return Err(WriterError::UnknownTopic(topic.to_string()));
        }
        let key = (topic.to_string(), multi_id);
        if self.subscribed.contains(&key) {
            return Err(WriterError::DuplicateSubscription {
                topic: topic.to_string(),
                multi_id,
            });
        }
        let msg_id = u16::try_from(self.subscriptions.len())
            .map_err(|_| WriterError::TooManySubscriptions)?;
        let mut payload = Vec::with_capacity(3 + topic.len());
        payload.push(multi_id);
        payload.extend_from_slice(&msg_id.to_le_bytes());
        payload.extend_from_slice(topic.as_bytes());
        push_message(&mut self.data, b'A', &payload);
        if msg_id == 0 {
            let pending = std::mem::take(&mut self.pending_changes);
            self.data.extend_from_slice(&pending);
        }
        self.subscribed.insert(key.clone());
        self.subscriptions.push(key);
        Ok(msg_id)
    }

    /// A data sample (`D`) of subscription `msg_id` at `timestamp_us` \[us, the logger's
    /// clock\]: `values` one per scalar in field order (array elements expanded), each
    /// converted to its field's type: integers rounded to nearest (ties away from zero)
    /// and saturated at the type's range (NaN refused; 64-bit values beyond 2^53 are not
    /// exact in an `f64`), `float` rounded to the nearest `f32`, `bool` `value != 0`.
    pub fn data(
        &mut self,
        msg_id: u16,
        timestamp_us: u64,
        values: &[f64],
    ) -> Result<(), WriterError> {
        let (topic, _) = self
            .subscriptions
            .get(usize::from(msg_id))
            .ok_or(WriterError::UnknownMsgId(msg_id))?;
        let format = self
            .formats
            .get(topic)
            .ok_or_else(|| WriterError::UnknownTopic(topic.clone()))?;
        if values.len() != format.scalars.len() {
            return Err(WriterError::WrongValueCount {
                topic: topic.clone(),
                expected: format.scalars.len(),
                got: values.len(),
            });
        }
        if let Some(((_, field), _)) = format
            .scalars
            .iter()
            .zip(values)
            .find(|((ty, _), v)| ty.is_integer() && v.is_nan())
        {
            return Err(WriterError::NanForInteger {
                topic: topic.clone(),
                field: field.clone(),
            });
        }
        let mut payload = Vec::with_capacity(format.payload);
        payload.extend_from_slice(&msg_id.to_le_bytes());
        payload.extend_from_slice(&timestamp_us.to_le_bytes());
        for ((ty, _), &v) in format.scalars.iter().zip(values) {
            ty.encode(v, &mut payload);
        }
        push_message(&mut self.data, b'D', &payload);
        Ok(())
    }

    /// The first problem met by a chaining method (`info_*`, `parameter_*`), whose
    /// message was left out; `None` when every message was written.
    pub fn error(&self) -> Option<&WriterError> {
        self.first_error.as_ref()
    }

    /// The file's bytes: header, definitions, data. Messages a chaining method could not
    /// encode are missing (see [`UlogWriter::error`]; [`UlogWriter::try_finish`] refuses
    /// instead).
    pub fn finish(self) -> Vec<u8> {
        let mut out = self.header;
        out.reserve(self.definitions.len() + self.data.len() + self.pending_changes.len());
        out.extend_from_slice(&self.definitions);
        out.extend_from_slice(&self.data);
        // changes with no subscription ever made: they read as start values
        out.extend_from_slice(&self.pending_changes);
        out
    }

    /// The file's bytes, or the first problem a chaining method met.
    pub fn try_finish(self) -> Result<Vec<u8>, WriterError> {
        match self.first_error {
            Some(e) => Err(e),
            None => Ok(self.finish()),
        }
    }

    /// Write the file to `path` atomically: into `path` with `.part` appended (beside it,
    /// so on the same file system), flushed to disk, then renamed over `path`. A reader
    /// never sees a partial file; on failure the `.part` file is removed. Refused
    /// (`InvalidInput`, nothing written) when a chaining method met a problem.
    pub fn write_file(self, path: &Path) -> std::io::Result<()> {
        let bytes = self
            .try_finish()
            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
        let part = part_path(path)?;
        let written = (|| {
            let mut f = std::fs::File::create(&part)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            drop(f);
            std::fs::rename(&part, path)
        })();
        if written.is_err() {
            let _ = std::fs::remove_file(&part);
        }
        written
    }

    /// Append an info or parameter message `kind` (`I`/`P`): key `"{ty} {name}"`, then
    /// `value`; into the data section when `in_flight`, else the definitions. A problem
    /// leaves the message out and is kept (the first one) in `first_error`.
    fn keyed(
        &mut self,
        kind: u8,
        what: &'static str,
        ty: &str,
        name: &str,
        value: &[u8],
        in_flight: bool,
    ) {
        match keyed_payload(what, ty, name, value) {
            Ok(payload) => {
                let section = if !in_flight {
                    &mut self.definitions
                } else if self.subscriptions.is_empty() {
                    &mut self.pending_changes
                } else {
                    &mut self.data
                };
                push_message(section, kind, &payload);
            }
            Err(e) => {
                if self.first_error.is_none() {
                    self.first_error = Some(e);
                }
            }
        }
    }
}

/// The payload of an info or parameter message: `u8` key length, key `"{ty} {name}"`,
/// value.
fn keyed_payload(
    what: &'static str,
    ty: &str,
    name: &str,
    value: &[u8],
) -> Result<Vec<u8>, WriterError> {
    check_name(what, name)?;
    let key = format!("{ty} {name}");
    let key_len = u8::try_from(key.len()).map_err(|_| WriterError::TooLarge {
        what: format!("the {what} key {name:?}"),
        bytes: key.len(),
        max: MAX_KEY,
    })?;
    let size = 1 + key.len() + value.len();
    if size > MAX_PAYLOAD {
        return Err(WriterError::TooLarge {
            what: format!("the {what} {name}"),
            bytes: size,
            max: MAX_PAYLOAD,
        });
    }
    let mut payload = Vec::with_capacity(size);
    payload.push(key_len);
    payload.extend_from_slice(key.as_bytes());
    payload.extend_from_slice(value);
    Ok(payload)
}

/// Refuse a name that is not a C identifier.
fn check_name(kind: &'static str, name: &str) -> Result<(), WriterError> {
    let mut chars = name.chars();
    let ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(WriterError::InvalidName {
            kind,
            name: name.to_string(),
        })
    }
}

/// Append a message: `u16` payload size, `u8` type, payload (its size checked by the
/// callers to fit [`MAX_PAYLOAD`]).
fn push_message(out: &mut Vec<u8>, kind: u8, payload: &[u8]) {
    let size = u16::try_from(payload.len()).unwrap_or(u16::MAX);
    out.extend_from_slice(&size.to_le_bytes());
    out.push(kind);
    out.extend_from_slice(payload);
}

/// `path` with `.part` appended to its file name.
fn part_path(path: &Path) -> std::io::Result<PathBuf> {
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("{} names no file", path.display()),
        )
    })?;
    let mut part = OsString::from(name);
    part.push(".part");
    Ok(path.with_file_name(part))
}
