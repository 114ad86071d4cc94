//! The MCAP writer with its bookkeeping (sequence numbers, counts, progress), and the ids of
//! a log's schemas and channels.

use crate::messages::{Attitude, Command, Jump, Logic, Rates, Vehicle};
use crate::proto::{LogMessage, descriptor_set};
use crate::{
    FRAME_TRANSFORM_SCHEMA, LogError, LogFormat, LogOptions, LogStats, POSE_IN_FRAME_SCHEMA,
};
use mcap::records::MessageHeader;
use mcap::{WriteOptions, Writer};
use prost::Message;
use schemars::JsonSchema;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::mpsc;

/// How often the writer reports progress (and may be stopped) \[messages\].
const CANCEL_POLL_MESSAGES: u64 = 4096;

/// Encoded messages handed to the writer thread at once \[bytes\].
const BATCH_BYTES: usize = 64 * 1024;

/// Batches queued between the encoding thread and the writer thread: with [`BATCH_BYTES`]
/// and the batches being filled, sent and written, about 0.7 MiB of messages at most are in
/// flight, whatever the run's length.
const QUEUE_BATCHES: usize = 8;

/// The header of one message of a [`Batch`]: its channel, sequence, log time \[ns\] and
/// the length of its data.
#[derive(Debug, Clone, Copy)]
struct Entry {
    channel: u16,
    sequence: u32,
    log_time: u64,
    len: u32,
}

/// Encoded messages on their way to the MCAP writer, in file order.
#[derive(Debug, Default)]
struct Batch {
    data: Vec<u8>,
    entries: Vec<Entry>,
}

/// The MCAP writer before and after the messages (schemas, channels, metadata,
/// attachments), with the count of channels added.
pub(crate) struct Setup<W: Write + Seek> {
    writer: Writer<W>,
    channels: usize,
    /// One more than the largest channel id.
    channel_ids: usize,
    format: LogFormat,
}

impl<W: Write + Seek> Setup<W> {
    /// Start a file on `out` with the format, compression and chunk size of `options` (its
    /// header names this crate as the writing library).
    pub(crate) fn create(out: W, options: &LogOptions) -> Result<Self, LogError> {
        let writer = WriteOptions::new()
            .compression(options.compression)
            .compression_level(options.compression_level)
            .compression_threads(options.compression_threads)
            .chunk_size(Some(options.chunk_size))
            .library(format!("hybrid-attitude {}", env!("CARGO_PKG_VERSION")))
            .create(out)?;
        Ok(Self {
            writer,
            channels: 0,
            channel_ids: 0,
            format: options.format,
        })
    }

    /// The MCAP writer itself, for schemas, metadata and attachments.
    pub(crate) fn writer(&mut self) -> &mut Writer<W> {
        &mut self.writer
    }

    /// Add a channel on `topic` with schema id `schema`, in the log's message encoding; its
    /// channel id.
    pub(crate) fn channel(&mut self, schema: u16, topic: &str) -> Result<u16, LogError> {
        let encoding = self.format.message_encoding();
        let id = self
            .writer
            .add_channel(schema, topic, encoding, &BTreeMap::new())?;
        self.channels += 1;
        self.channel_ids = self.channel_ids.max(usize::from(id) + 1);
        Ok(id)
    }

    /// Write the messages `produce` makes: it encodes them on this thread into a [`Log`]
    /// while a second thread writes them into the file (framing, chunking, compression), a
    /// bounded queue between the two. Hands back what `produce` returned.
    pub(crate) fn messages<R>(
        &mut self,
        progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
        produce: impl FnOnce(&mut Log<'_>) -> Result<R, LogError>,
    ) -> Result<(R, u64), LogError>
    where
        W: Send,
    {
        let (sender, receiver) = mpsc::sync_channel::<Batch>(QUEUE_BATCHES);
        let writer = &mut self.writer;
        let mut log = Log {
            format: self.format,
            batch: Batch::default(),
            sender,
            sequence: vec![0; self.channel_ids],
            messages: 0,
            progress,
            row: 0,
            rows: 0,
        };
        std::thread::scope(|scope| {
            let drain = scope.spawn(move || write_batches(writer, receiver));
            let produced = produce(&mut log).and_then(|r| log.flush().map(|()| r));
            let messages = log.messages;
            drop(log);
            let written = drain.join().unwrap_or(Err(LogError::WriterGone));
            match (produced, written) {
                // the writer's own error explains a failed send
                (Err(LogError::WriterGone), Err(e)) | (Ok(_), Err(e)) => Err(e),
                (Err(e), _) => Err(e),
                (Ok(r), Ok(())) => Ok((r, messages)),
            }
        })
    }

    /// Write the summary section and footer; hand back the stream and what was written
    /// (`bytes`: the stream position at the end).
    pub(crate) fn finish(mut self, messages: u64) -> Result<(W, LogStats), LogError> {
        self.writer.finish()?;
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

/// The writer thread: every batch's messages into the MCAP writer, in order.
fn write_batches<W: Write + Seek>(
    writer: &mut Writer<W>,
    receiver: mpsc::Receiver<Batch>,
) -> Result<(), LogError> {
    for batch in receiver {
        let mut at = 0;
        for e in &batch.entries {
            let end = at + e.len as usize;
            writer.write_to_known_channel(
                &MessageHeader {
                    channel_id: e.channel,
                    sequence: e.sequence,
                    log_time: e.log_time,
                    publish_time: e.log_time,
                },
                &batch.data[at..end],
            )?;
            at = end;
        }
    }
    Ok(())
}

/// The encoding side of a log being written: the format, the batch being filled, the next
/// sequence number of every channel, what was written so far and whom to tell.
pub(crate) struct Log<'c> {
    format: LogFormat,
    batch: Batch,
    sender: mpsc::SyncSender<Batch>,
    /// Next sequence number per channel id.
    sequence: Vec<u32>,
    messages: u64,
    progress: &'c mut dyn FnMut(u64, u64) -> ControlFlow<()>,
    /// Rows written so far, of `rows`.
    row: u64,
    rows: u64,
}

impl Log<'_> {
    /// The progress total: `rows` rows (plant steps times controllers) will be written.
    pub(crate) fn expect_rows(&mut self, rows: u64) {
        self.rows = rows;
    }

    /// Count one more row towards the progress.
    pub(crate) fn next_row(&mut self) {
        self.row += 1;
    }

    /// Write `msg` in the log's format on `channel`, logged and published at `log_time`
    /// \[ns\]; every [`CANCEL_POLL_MESSAGES`] messages ask `progress` whether to go on.
    pub(crate) fn message<T: LogMessage>(
        &mut self,
        channel: u16,
        log_time: u64,
        msg: &T,
    ) -> Result<(), LogError> {
        let start = self.batch.data.len();
        match self.format {
            LogFormat::Protobuf => msg.to_proto().encode_raw(&mut self.batch.data),
            LogFormat::Json => serde_json::to_writer(&mut self.batch.data, msg)?,
        }
        let slot = &mut self.sequence[usize::from(channel)];
        let sequence = *slot;
        *slot = slot.wrapping_add(1);
        self.batch.entries.push(Entry {
            channel,
            sequence,
            log_time,
            len: u32::try_from(self.batch.data.len() - start).unwrap_or(u32::MAX),
        });
        if self.batch.data.len() >= BATCH_BYTES {
            self.flush()?;
        }
        self.messages += 1;
        if self.messages.is_multiple_of(CANCEL_POLL_MESSAGES)
            && (self.progress)(self.row, self.rows).is_break()
        {
            return Err(LogError::Cancelled);
        }
        Ok(())
    }

    /// Hand the batch so far to the writer thread.
    fn flush(&mut self) -> Result<(), LogError> {
        if self.batch.entries.is_empty() {
            return Ok(());
        }
        let batch = Batch {
            data: Vec::with_capacity(BATCH_BYTES + 4096),
            entries: Vec::with_capacity(self.batch.entries.len()),
        };
        let full = std::mem::replace(&mut self.batch, batch);
        self.sender.send(full).map_err(|_| LogError::WriterGone)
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

/// Add the schema of our message `T` under `name`: its descriptor set (protobuf), or its
/// JSON Schema derived from [`crate::messages`] with `name` as its `title` (JSON).
fn own_schema<T: JsonSchema, W: Write + Seek>(
    w: &mut Writer<W>,
    format: LogFormat,
    name: &str,
) -> Result<u16, LogError> {
    match format {
        LogFormat::Protobuf => protobuf_schema(w, name),
        LogFormat::Json => json_schema::<T, W>(w, name),
    }
}

/// Add the JSON Schema of `T` (derived with schemars) under `name`, with `name` as its
/// `title`.
pub(crate) fn json_schema<T: JsonSchema, W: Write + Seek>(
    w: &mut Writer<W>,
    name: &str,
) -> Result<u16, LogError> {
    let mut schema = serde_json::to_value(schemars::schema_for!(T))?;
    if let Some(obj) = schema.as_object_mut() {
        obj.insert("title".into(), name.into());
    }
    Ok(w.add_schema(name, "jsonschema", &serde_json::to_vec(&schema)?)?)
}

/// Add Foxglove's well-known schema `name`: its descriptor set, or the vendored JSON Schema.
fn foxglove_schema<W: Write + Seek>(
    w: &mut Writer<W>,
    format: LogFormat,
    name: &str,
    json_schema: &str,
) -> Result<u16, LogError> {
    match format {
        LogFormat::Protobuf => protobuf_schema(w, name),
        LogFormat::Json => Ok(w.add_schema(name, "jsonschema", json_schema.as_bytes())?),
    }
}

fn protobuf_schema<W: Write + Seek>(w: &mut Writer<W>, name: &str) -> Result<u16, LogError> {
    let set = descriptor_set(name)
        .ok_or_else(|| LogError::Options(format!("no protobuf descriptor for {name}")))?;
    Ok(w.add_schema(name, "protobuf", set)?)
}

impl Schemas {
    /// Add every schema of a log in `format`: ours, then Foxglove's.
    pub(crate) fn add<W: Write + Seek>(
        w: &mut Writer<W>,
        format: LogFormat,
    ) -> Result<Self, LogError> {
        Ok(Self {
            attitude: own_schema::<Attitude, W>(w, format, "hybrid_attitude.Attitude")?,
            rates: own_schema::<Rates, W>(w, format, "hybrid_attitude.Rates")?,
            command: own_schema::<Command, W>(w, format, "hybrid_attitude.Command")?,
            logic: own_schema::<Logic, W>(w, format, "hybrid_attitude.Logic")?,
            jump: own_schema::<Jump, W>(w, format, "hybrid_attitude.Jump")?,
            vehicle: own_schema::<Vehicle, W>(w, format, "hybrid_attitude.Vehicle")?,
            frame_transform: foxglove_schema(
                w,
                format,
                "foxglove.FrameTransform",
                FRAME_TRANSFORM_SCHEMA,
            )?,
            pose_in_frame: foxglove_schema(
                w,
                format,
                "foxglove.PoseInFrame",
                POSE_IN_FRAME_SCHEMA,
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
        log: &mut Setup<W>,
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
