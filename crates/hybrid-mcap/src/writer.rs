//! The MCAP writer of our logs: the `mcap` crate's, behind the few calls the logs make
//! (so that the log code names messages by channel id and time, and builds no records).
//!
//! Measured before settling on the crate (2026-12-22, 2-core machine, `hybrid run
//! antx_circle` with its default log, medians of interleaved whole-process runs): a writer
//! of our own that builds each chunk in memory and compresses it in one call was 15 ms
//! faster in a run of about 95 ms (the crate streams every record into zstd field by field).
//! We keep the crate: the gain is smaller than the run-to-run spread, and a file format is
//! better written by the library its readers are tested with. See `docs/design/log-layout.md`.

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, McapResult, WriteOptions};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Writes an MCAP file: [`Writer::create`], schemas and channels, messages, metadata and
/// attachments, then [`Writer::finish`].
pub(crate) struct Writer<W: Write + Seek> {
    inner: mcap::Writer<W>,
}

impl<W: Write + Seek> Writer<W> {
    /// Start a file on `out`, its header naming `library`. Chunks close at `chunk_size`
    /// uncompressed bytes and are compressed with `compression` at `level` (0: the
    /// compressor's default) on `threads` zstd workers (0: this thread).
    pub(crate) fn create(
        out: W,
        library: &str,
        compression: Option<Compression>,
        level: u32,
        threads: u32,
        chunk_size: u64,
    ) -> McapResult<Self> {
        let inner = WriteOptions::new()
            .compression(compression)
            .compression_level(level)
            .compression_threads(threads)
            .chunk_size(Some(chunk_size))
            .library(library)
            .create(out)?;
        Ok(Self { inner })
    }

    /// Add a schema; its id.
    pub(crate) fn add_schema(
        &mut self,
        name: &str,
        encoding: &str,
        data: &[u8],
    ) -> McapResult<u16> {
        self.inner.add_schema(name, encoding, data)
    }

    /// Add a channel on `topic` with schema `schema`; its id.
    pub(crate) fn add_channel(
        &mut self,
        schema: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> McapResult<u16> {
        self.inner
            .add_channel(schema, topic, message_encoding, metadata)
    }

    /// Add a message on channel `channel` (an id [`Writer::add_channel`] gave), logged and
    /// published at `log_time` (ns).
    pub(crate) fn message(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        data: &[u8],
    ) -> McapResult<()> {
        let header = MessageHeader {
            channel_id: channel,
            sequence,
            log_time,
            publish_time: log_time,
        };
        self.inner.write_to_known_channel(&header, data)
    }

    /// Write a metadata record.
    pub(crate) fn write_metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> McapResult<()> {
        self.inner.write_metadata(&Metadata {
            name: name.to_string(),
            metadata: metadata.clone(),
        })
    }

    /// Write an attachment (log and create time 0).
    pub(crate) fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> McapResult<()> {
        self.inner.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: Cow::Borrowed(data),
        })
    }

    /// Close the file (the summary, the footer); hand back the stream and the bytes written.
    pub(crate) fn finish(mut self) -> McapResult<(W, u64)> {
        self.inner.finish()?;
        let mut out = self.inner.into_inner();
        let len = out.stream_position()?;
        Ok((out, len))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// A file of `n` messages on three channels (two schemas), chunks of `chunk_size`
    /// bytes, a metadata record and an attachment.
    fn file(compression: Option<Compression>, n: u64, chunk_size: u64) -> Vec<u8> {
        let mut w = Writer::create(
            Cursor::new(Vec::new()),
            "test",
            compression,
            0,
            0,
            chunk_size,
        )
        .unwrap();
        let a = w.add_schema("a", "jsonschema", b"{}").unwrap();
        let b = w.add_schema("b", "protobuf", &[1, 2, 3]).unwrap();
        let meta = BTreeMap::from([("u_kind".to_string(), "moments".to_string())]);
        let channels = [
            w.add_channel(a, "/x/one", "json", &BTreeMap::new())
                .unwrap(),
            w.add_channel(b, "/x/two", "protobuf", &meta).unwrap(),
            w.add_channel(b, "/y/two", "protobuf", &BTreeMap::new())
                .unwrap(),
        ];
        for i in 0..n {
            let ch = channels[(i % 3) as usize];
            let data = format!("{{\"i\": {i}}}").repeat(1 + (i % 5) as usize);
            w.message(ch, (i / 3) as u32, i * 1000, data.as_bytes())
                .unwrap();
        }
        w.write_metadata("run", &meta).unwrap();
        w.attach("scenario.toml", "application/toml", b"name = \"x\"")
            .unwrap();
        let (out, len) = w.finish().unwrap();
        let bytes = out.into_inner();
        assert_eq!(bytes.len() as u64, len);
        bytes
    }

    #[test]
    fn the_mcap_crate_reads_every_message_index_and_record_back() {
        for compression in [None, Some(Compression::Zstd), Some(Compression::Lz4)] {
            let n = 600;
            let bytes = file(compression, n, 2048);
            // every message, in order, on its channel
            let messages: Vec<_> = mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(Result::unwrap)
                .collect();
            assert_eq!(messages.len() as u64, n);
            for (i, m) in messages.iter().enumerate() {
                assert_eq!(m.log_time, i as u64 * 1000);
                assert_eq!(m.publish_time, m.log_time);
                assert_eq!(m.sequence, (i / 3) as u32);
                assert_eq!(m.channel.topic, ["/x/one", "/x/two", "/y/two"][i % 3]);
            }
            assert_eq!(messages[1].channel.metadata["u_kind"], "moments");
            assert_eq!(
                messages[1].channel.schema.as_ref().unwrap().data.as_ref(),
                [1, 2, 3]
            );
            // the summary, the chunk and message indexes point at the messages
            let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
            let stats = summary.stats.clone().unwrap();
            assert_eq!(stats.message_count, n);
            assert_eq!(
                (stats.schema_count, stats.channel_count),
                (2, 3),
                "{compression:?}"
            );
            assert_eq!((stats.attachment_count, stats.metadata_count), (1, 1));
            assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
            assert!(stats.chunk_count > 3, "{} chunks", stats.chunk_count);
            assert_eq!(
                (stats.message_start_time, stats.message_end_time),
                (0, (n - 1) * 1000)
            );
            assert_eq!(stats.channel_message_counts.values().sum::<u64>(), n);
            let mut indexed = 0;
            for chunk in &summary.chunk_indexes {
                assert_eq!(
                    chunk.compression,
                    compression.map_or("", |c| match c {
                        Compression::Zstd => "zstd",
                        Compression::Lz4 => "lz4",
                    })
                );
                let streamed: Vec<_> = summary
                    .stream_chunk(&bytes, chunk)
                    .unwrap()
                    .map(Result::unwrap)
                    .collect();
                assert_eq!(streamed.first().unwrap().log_time, chunk.message_start_time);
                assert_eq!(streamed.last().unwrap().log_time, chunk.message_end_time);
                for (channel, entries) in summary.read_message_indexes(&bytes, chunk).unwrap() {
                    for e in entries {
                        let m = summary.seek_message(&bytes, chunk, &e).unwrap();
                        assert_eq!((m.log_time, &m.channel.topic), (e.log_time, &channel.topic));
                        indexed += 1;
                    }
                }
            }
            assert_eq!(indexed, n);
            let attachment = &summary.attachment_indexes[0];
            let a = mcap::read::attachment(&bytes, attachment).unwrap();
            assert_eq!(
                (a.name.as_str(), a.data.as_ref()),
                ("scenario.toml", &b"name = \"x\""[..])
            );
            let m = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
            assert_eq!(
                (m.name.as_str(), m.metadata["u_kind"].as_str()),
                ("run", "moments")
            );
        }
    }
}
