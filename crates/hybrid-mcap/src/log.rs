//! The MCAP writer with its bookkeeping (sequence numbers, counts, progress), and the ids of
//! a log's schemas and channels.
//!
//! Two threads share a log's work: the caller's makes the messages (and runs the
//! simulation, for a run logged as it runs), a writer thread encodes the high-rate ones
//! (`Control`, `AttitudeSample`, `Truth`: [`Deferred`]), frames, chunks, compresses and
//! writes them, a bounded queue between the two. The rare messages (logic, jumps, the
//! scene) are encoded on the caller's thread. Measured on `antx_circle` (2-core machine,
//! 2026-12-22): with every message encoded on the caller's thread, encoding was a third of
//! that thread's time and the writer thread idled a third of the run.

use crate::messages::{AttitudeSample, Control, Jump, Logic, Truth};
use crate::proto::{FastEncode, LogMessage, descriptor_set};
use crate::writer::Writer;
use crate::{
    FRAME_TRANSFORM_SCHEMA, LogError, LogFormat, LogOptions, LogStats, POSE_IN_FRAME_SCHEMA,
};
use prost::Message;
use schemars::JsonSchema;
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::ops::ControlFlow;
use std::sync::mpsc;

/// How often the writer reports progress (and may be stopped) \[rows: plant steps times
/// controllers\].
const CANCEL_POLL_ROWS: u64 = 512;

/// Encoded messages handed to the writer thread at once \[bytes\].
const BATCH_BYTES: usize = 64 * 1024;

/// Messages handed to the writer thread at once, at most (an [`Entry`] is about 300 bytes).
const BATCH_MESSAGES: usize = 256;

/// Batches queued between the two threads: with [`BATCH_MESSAGES`] and the batches being
/// filled, written and handed back, about 1 MiB of messages at most are in flight (the
/// high-rate ones hold no encoded bytes: [`BATCH_BYTES`] is for the rare ones), whatever the
/// run's length.
const QUEUE_BATCHES: usize = 8;

/// A message the writer thread encodes.
#[derive(Debug, Clone)]
pub(crate) enum Deferred {
    /// `/L/control`.
    Control(Control),
    /// `/L/attitude_sample`.
    AttitudeSample(AttitudeSample),
    /// `/L/truth`.
    Truth(Truth),
}

/// One message of a [`Batch`]: its channel, sequence, log time \[ns\] and its data (the
/// length of its bytes in [`Batch::data`], or the message to encode).
#[derive(Debug, Clone)]
struct Entry {
    channel: u16,
    sequence: u32,
    log_time: u64,
    body: Body,
}

// Not boxed: a batch is a `Vec` of entries, and a box would allocate once per message.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Body {
    Encoded(u32),
    Deferred(Deferred),
}

/// Messages on their way to the MCAP writer, in file order.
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
        let writer = Writer::create(
            out,
            &format!("hybrid-attitude {}", env!("CARGO_PKG_VERSION")),
            options.compression,
            options.compression_level,
            options.compression_threads,
            options.chunk_size,
        )?;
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
        self.channel_with(schema, topic, &BTreeMap::new())
    }

    /// [`Setup::channel`] with the channel's `metadata`.
    pub(crate) fn channel_with(
        &mut self,
        schema: u16,
        topic: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16, LogError> {
        let encoding = self.format.message_encoding();
        let id = self.writer.add_channel(schema, topic, encoding, metadata)?;
        self.channels += 1;
        self.channel_ids = self.channel_ids.max(usize::from(id) + 1);
        Ok(id)
    }

    /// Write the messages `produce` makes: it hands them to a [`Log`] on this thread while
    /// a second thread encodes the [`Deferred`] ones and writes them all into the file
    /// (framing, chunking, compression), a bounded queue between the two. Hands back what
    /// `produce` returned.
    pub(crate) fn messages<R>(
        &mut self,
        progress: &mut dyn FnMut(u64, u64) -> ControlFlow<()>,
        produce: impl FnOnce(&mut Log<'_>) -> Result<R, LogError>,
    ) -> Result<(R, u64), LogError>
    where
        W: Send,
    {
        let (sender, receiver) = mpsc::sync_channel::<Batch>(QUEUE_BATCHES);
        // written batches come back empty to be filled again (no allocation per batch)
        let (recycle, recycled) = mpsc::sync_channel::<Batch>(QUEUE_BATCHES + 2);
        let writer = &mut self.writer;
        let format = self.format;
        let mut log = Log {
            format: self.format,
            batch: Batch::default(),
            sender,
            recycled,
            sequence: vec![0; self.channel_ids],
            messages: 0,
            progress,
            row: 0,
            rows: 0,
        };
        std::thread::scope(|scope| {
            let drain = scope.spawn(move || write_batches(writer, receiver, &recycle, format));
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
    /// (`bytes`: the bytes of the file).
    pub(crate) fn finish(self, messages: u64) -> Result<(W, LogStats), LogError> {
        let channels = self.channels;
        let (out, bytes) = self.writer.finish()?;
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

/// The writer thread: every batch's messages into the MCAP writer, in order, the deferred
/// ones encoded in `format` first; each batch written goes back empty to `recycle`.
fn write_batches<W: Write + Seek>(
    writer: &mut Writer<W>,
    receiver: mpsc::Receiver<Batch>,
    recycle: &mpsc::SyncSender<Batch>,
    format: LogFormat,
) -> Result<(), LogError> {
    let mut scratch = Vec::with_capacity(1024);
    for batch in receiver {
        let mut at = 0;
        for e in &batch.entries {
            let data = match &e.body {
                Body::Encoded(len) => {
                    let end = at + *len as usize;
                    let data = &batch.data[at..end];
                    at = end;
                    data
                }
                Body::Deferred(msg) => {
                    scratch.clear();
                    match msg {
                        Deferred::Control(m) => encode_deferred(format, m, &mut scratch)?,
                        Deferred::AttitudeSample(m) => {
                            encode_deferred(format, m, &mut scratch)?;
                        }
                        Deferred::Truth(m) => encode_deferred(format, m, &mut scratch)?,
                    }
                    &scratch
                }
            };
            writer.message(e.channel, e.sequence, e.log_time, data)?;
        }
        let mut empty = batch;
        empty.data.clear();
        empty.entries.clear();
        // the producer may be gone, or have enough batches: then this one is dropped
        let _ = recycle.try_send(empty);
    }
    Ok(())
}

/// Append the high-rate `msg` encoded in `format` to `buf` (protobuf: directly, the bytes
/// prost writes).
fn encode_deferred<T: LogMessage + FastEncode>(
    format: LogFormat,
    msg: &T,
    buf: &mut Vec<u8>,
) -> Result<(), LogError> {
    match format {
        LogFormat::Protobuf => msg.encode_to(buf),
        LogFormat::Json => serde_json::to_writer(buf, msg)?,
    }
    Ok(())
}

/// Append `msg` encoded in `format` to `buf`.
fn encode<T: LogMessage>(format: LogFormat, msg: &T, buf: &mut Vec<u8>) -> Result<(), LogError> {
    match format {
        LogFormat::Protobuf => msg.to_proto().encode_raw(buf),
        LogFormat::Json => serde_json::to_writer(buf, msg)?,
    }
    Ok(())
}

/// The encoding side of a log being written: the format, the batch being filled, the next
/// sequence number of every channel, what was written so far and whom to tell.
pub(crate) struct Log<'c> {
    format: LogFormat,
    batch: Batch,
    sender: mpsc::SyncSender<Batch>,
    /// Empty batches the writer thread has written.
    recycled: mpsc::Receiver<Batch>,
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

    /// Count one more row towards the progress; every [`CANCEL_POLL_ROWS`] rows ask
    /// `progress` whether to go on.
    pub(crate) fn next_row(&mut self) -> Result<(), LogError> {
        self.row += 1;
        if self.row.is_multiple_of(CANCEL_POLL_ROWS)
            && (self.progress)(self.row, self.rows).is_break()
        {
            return Err(LogError::Cancelled);
        }
        Ok(())
    }

    /// Write `msg` in the log's format on `channel`, logged and published at `log_time`
    /// \[ns\] (encoded here).
    pub(crate) fn message<T: LogMessage>(
        &mut self,
        channel: u16,
        log_time: u64,
        msg: &T,
    ) -> Result<(), LogError> {
        let start = self.batch.data.len();
        encode(self.format, msg, &mut self.batch.data)?;
        let len = u32::try_from(self.batch.data.len() - start).unwrap_or(u32::MAX);
        self.push(channel, log_time, Body::Encoded(len))
    }

    /// Write `msg` on `channel` at `log_time` \[ns\], encoded on the writer thread.
    pub(crate) fn deferred(
        &mut self,
        channel: u16,
        log_time: u64,
        msg: Deferred,
    ) -> Result<(), LogError> {
        self.push(channel, log_time, Body::Deferred(msg))
    }

    /// Queue a message with the next sequence number of `channel`.
    fn push(&mut self, channel: u16, log_time: u64, body: Body) -> Result<(), LogError> {
        let slot = &mut self.sequence[usize::from(channel)];
        let sequence = *slot;
        *slot = slot.wrapping_add(1);
        self.batch.entries.push(Entry {
            channel,
            sequence,
            log_time,
            body,
        });
        self.messages += 1;
        if self.batch.data.len() >= BATCH_BYTES || self.batch.entries.len() >= BATCH_MESSAGES {
            self.flush()?;
        }
        Ok(())
    }

    /// Hand the batch so far to the writer thread.
    fn flush(&mut self) -> Result<(), LogError> {
        if self.batch.entries.is_empty() {
            return Ok(());
        }
        let batch = self.recycled.try_recv().unwrap_or_else(|_| Batch {
            data: Vec::with_capacity(16 * 1024),
            entries: Vec::with_capacity(BATCH_MESSAGES),
        });
        let full = std::mem::replace(&mut self.batch, batch);
        self.sender.send(full).map_err(|_| LogError::WriterGone)
    }
}

/// Schema ids.
pub(crate) struct Schemas {
    truth: u16,
    attitude_sample: u16,
    control: u16,
    logic: u16,
    jump: u16,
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
            truth: own_schema::<Truth, W>(w, format, "hybrid_attitude.Truth")?,
            attitude_sample: own_schema::<AttitudeSample, W>(
                w,
                format,
                "hybrid_attitude.AttitudeSample",
            )?,
            control: own_schema::<Control, W>(w, format, "hybrid_attitude.Control")?,
            logic: own_schema::<Logic, W>(w, format, "hybrid_attitude.Logic")?,
            jump: own_schema::<Jump, W>(w, format, "hybrid_attitude.Jump")?,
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
    pub(crate) truth: u16,
    pub(crate) attitude_sample: u16,
    pub(crate) control: u16,
    pub(crate) logic: u16,
    pub(crate) jump: u16,
    pub(crate) tf: u16,
    pub(crate) setpoint: u16,
}

impl Channels {
    /// Add the channels of the controller labelled `label`, whose command `u` is a
    /// `u_kind` (`moments`, `torque` or `rate`: the metadata of `/L/control`).
    pub(crate) fn add<W: Write + Seek>(
        log: &mut Setup<W>,
        s: &Schemas,
        label: &str,
        u_kind: &str,
    ) -> Result<Self, LogError> {
        let topic = |leaf: &str| format!("/{label}/{leaf}");
        let u_kind = BTreeMap::from([("u_kind".to_string(), u_kind.to_string())]);
        Ok(Self {
            truth: log.channel(s.truth, &topic("truth"))?,
            attitude_sample: log.channel(s.attitude_sample, &topic("attitude_sample"))?,
            control: log.channel_with(s.control, &topic("control"), &u_kind)?,
            logic: log.channel(s.logic, &topic("logic"))?,
            jump: log.channel(s.jump, &topic("jump"))?,
            tf: log.channel(s.frame_transform, &topic("tf"))?,
            setpoint: log.channel(s.pose_in_frame, &topic("setpoint"))?,
        })
    }
}
