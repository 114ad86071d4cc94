//! The MCAP writer with its bookkeeping (sequence numbers, counts, progress), and the ids of
//! a log's schemas and channels.

use crate::messages::{Attitude, Command, Jump, Logic, Rates, Vehicle};
use crate::{FRAME_TRANSFORM_SCHEMA, LogError, LogStats, POSE_IN_FRAME_SCHEMA};
use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions, Writer};
use schemars::JsonSchema;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::ops::ControlFlow;
use std::path::PathBuf;

/// How often the writer reports progress (and may be stopped) \[messages\].
const CANCEL_POLL_MESSAGES: u64 = 4096;

/// An MCAP file being written: the writer, the next sequence number of every channel, what
/// was written so far and whom to tell.
pub(crate) struct Log<'c, W: Write + Seek> {
    writer: Writer<W>,
    /// The JSON of the message being written (reused).
    buffer: Vec<u8>,
    /// Next sequence number per channel id.
    sequence: Vec<u32>,
    messages: u64,
    channels: usize,
    progress: &'c mut dyn FnMut(u64, u64) -> ControlFlow<()>,
    /// Rows written so far, of `rows`.
    row: u64,
    rows: u64,
}

impl<'c, W: Write + Seek> Log<'c, W> {
    /// Start a file on `out` (its header names this crate as the writing library).
    pub(crate) fn create(
        out: W,
        compression: Option<Compression>,
        progress: &'c mut dyn FnMut(u64, u64) -> ControlFlow<()>,
    ) -> Result<Self, LogError> {
        Ok(Self {
            writer: WriteOptions::new()
                .compression(compression)
                .library(format!("hybrid-attitude {}", env!("CARGO_PKG_VERSION")))
                .create(out)?,
            buffer: Vec::with_capacity(1024),
            sequence: Vec::new(),
            messages: 0,
            channels: 0,
            progress,
            row: 0,
            rows: 0,
        })
    }

    /// The MCAP writer itself, for schemas, metadata and attachments.
    pub(crate) fn writer(&mut self) -> &mut Writer<W> {
        &mut self.writer
    }

    /// Add a `json` channel on `topic` with schema id `schema`; its channel id.
    pub(crate) fn channel(&mut self, schema: u16, topic: &str) -> Result<u16, LogError> {
        let id = self
            .writer
            .add_channel(schema, topic, "json", &BTreeMap::new())?;
        self.channels += 1;
        let needed = usize::from(id) + 1;
        if self.sequence.len() < needed {
            self.sequence.resize(needed, 0);
        }
        Ok(id)
    }

    /// The progress total: `rows` rows (plant steps times controllers) will be written.
    pub(crate) fn expect_rows(&mut self, rows: u64) {
        self.rows = rows;
    }

    /// Count one more row towards the progress.
    pub(crate) fn next_row(&mut self) {
        self.row += 1;
    }

    /// Write `msg` as JSON on `channel`, logged and published at `log_time` \[ns\]; every
    /// [`CANCEL_POLL_MESSAGES`] messages ask `progress` whether to go on.
    pub(crate) fn message<T: Serialize>(
        &mut self,
        channel: u16,
        log_time: u64,
        msg: &T,
    ) -> Result<(), LogError> {
        self.buffer.clear();
        serde_json::to_writer(&mut self.buffer, msg)?;
        let slot = &mut self.sequence[usize::from(channel)];
        let sequence = *slot;
        *slot = slot.wrapping_add(1);
        self.writer.write_to_known_channel(
            &MessageHeader {
                channel_id: channel,
                sequence,
                log_time,
                publish_time: log_time,
            },
            &self.buffer,
        )?;
        self.messages += 1;
        if self.messages.is_multiple_of(CANCEL_POLL_MESSAGES)
            && (self.progress)(self.row, self.rows).is_break()
        {
            return Err(LogError::Cancelled);
        }
        Ok(())
    }

    /// Write the summary section and footer; hand back the stream and what was written
    /// (`bytes`: the stream position at the end).
    pub(crate) fn finish(mut self) -> Result<(W, LogStats), LogError> {
        self.writer.finish()?;
        let messages = self.messages;
        let channels = self.channels;
        let mut out = self.writer.into_inner();
        let bytes = out.stream_position().map_err(|source| LogError::Io {
            path: PathBuf::from("<stream>"),
            source,
        })?;
        Ok((
            out,
            LogStats {
                messages,
                channels,
                bytes,
            },
        ))
    }
}

/// Schema ids.
pub(crate) struct Schemas {
    attitude: u16,
    rates: u16,
    command: u16,
    logic: u16,
    jump: u16,
    vehicle: u16,
    /// `foxglove.FrameTransform` (`/L/tf` and `/world`).
    pub(crate) frame_transform: u16,
    pose_in_frame: u16,
}

/// Add the schema of our message `T` under `name` (also its JSON Schema `title`).
fn own_schema<T: JsonSchema, W: Write + Seek>(
    w: &mut Writer<W>,
    name: &str,
) -> Result<u16, LogError> {
    let mut schema = serde_json::to_value(schemars::schema_for!(T))?;
    if let Some(obj) = schema.as_object_mut() {
        obj.insert("title".into(), name.into());
    }
    Ok(w.add_schema(name, "jsonschema", &serde_json::to_vec(&schema)?)?)
}

impl Schemas {
    /// Add every schema of a log: ours, derived from [`crate::messages`], then Foxglove's.
    pub(crate) fn add<W: Write + Seek>(w: &mut Writer<W>) -> Result<Self, LogError> {
        Ok(Self {
            attitude: own_schema::<Attitude, W>(w, "hybrid_attitude.Attitude")?,
            rates: own_schema::<Rates, W>(w, "hybrid_attitude.Rates")?,
            command: own_schema::<Command, W>(w, "hybrid_attitude.Command")?,
            logic: own_schema::<Logic, W>(w, "hybrid_attitude.Logic")?,
            jump: own_schema::<Jump, W>(w, "hybrid_attitude.Jump")?,
            vehicle: own_schema::<Vehicle, W>(w, "hybrid_attitude.Vehicle")?,
            frame_transform: w.add_schema(
                "foxglove.FrameTransform",
                "jsonschema",
                FRAME_TRANSFORM_SCHEMA.as_bytes(),
            )?,
            pose_in_frame: w.add_schema(
                "foxglove.PoseInFrame",
                "jsonschema",
                POSE_IN_FRAME_SCHEMA.as_bytes(),
            )?,
        })
    }
}

/// Channel ids of one controller (topics `/L/...`, `L` its label).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Channels {
    pub(crate) attitude: u16,
    pub(crate) rates: u16,
    pub(crate) command: u16,
    pub(crate) logic: u16,
    pub(crate) jump: u16,
    /// Quadrotors only.
    pub(crate) vehicle: Option<u16>,
    pub(crate) tf: u16,
    pub(crate) pose: u16,
    pub(crate) setpoint: u16,
}

impl Channels {
    /// Add the channels of the controller labelled `label` (`/L/vehicle` if `vehicle`).
    pub(crate) fn add<W: Write + Seek>(
        log: &mut Log<'_, W>,
        s: &Schemas,
        label: &str,
        vehicle: bool,
    ) -> Result<Self, LogError> {
        let topic = |leaf: &str| format!("/{label}/{leaf}");
        Ok(Self {
            attitude: log.channel(s.attitude, &topic("attitude"))?,
            rates: log.channel(s.rates, &topic("rates"))?,
            command: log.channel(s.command, &topic("command"))?,
            logic: log.channel(s.logic, &topic("logic"))?,
            jump: log.channel(s.jump, &topic("jump"))?,
            vehicle: if vehicle {
                Some(log.channel(s.vehicle, &topic("vehicle"))?)
            } else {
                None
            },
            tf: log.channel(s.frame_transform, &topic("tf"))?,
            pose: log.channel(s.pose_in_frame, &topic("pose"))?,
            setpoint: log.channel(s.pose_in_frame, &topic("setpoint"))?,
        })
    }
}
