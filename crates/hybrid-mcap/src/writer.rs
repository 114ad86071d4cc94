//! The MCAP writer of our logs: chunked, compressed, indexed files as the [MCAP
//! specification](https://mcap.dev/spec) has them, written for logs of many small messages.
//!
//! Why not the `mcap` crate's writer (which the readers of this crate, its tests and the
//! fuzzer still use): it streams every record into the chunk's compressor field by field
//! (seven writes per message, each through two CRC layers and a zstd streaming call); for
//! the 90,007 messages of `antx_circle`'s log that took 82.6 ms, against 31.1 ms for the same
//! file from a chunk built in memory and compressed in one call (2026-12-22, 2-core AMD EPYC,
//! zstd level 1, the same size within 0.2 %). Here a message is appended to the chunk's
//! buffer (its 31-byte record header, its data, an index entry), and a full chunk is
//! compressed once, its CRC taken once.
//!
//! The file: magic, header, the chunks each followed by its message indexes (the first
//! chunk starts with every schema and channel, so they are compressed too), then the
//! metadata and attachments, the data end (the data section's CRC); the summary (schemas,
//! channels, statistics, chunk, attachment and metadata indexes, each group listed in the
//! summary offsets), the footer (the summary's CRC) and the magic. Schema ids count from 1,
//! channel ids from 1, like the `mcap` crate's.

use mcap::Compression;
use std::collections::BTreeMap;
use std::io::{self, Seek, Write};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// The record opcodes of the specification.
mod op {
    pub(super) const HEADER: u8 = 0x01;
    pub(super) const FOOTER: u8 = 0x02;
    pub(super) const SCHEMA: u8 = 0x03;
    pub(super) const CHANNEL: u8 = 0x04;
    pub(super) const MESSAGE: u8 = 0x05;
    pub(super) const CHUNK: u8 = 0x06;
    pub(super) const MESSAGE_INDEX: u8 = 0x07;
    pub(super) const CHUNK_INDEX: u8 = 0x08;
    pub(super) const ATTACHMENT: u8 = 0x09;
    pub(super) const ATTACHMENT_INDEX: u8 = 0x0A;
    pub(super) const STATISTICS: u8 = 0x0B;
    pub(super) const METADATA: u8 = 0x0C;
    pub(super) const METADATA_INDEX: u8 = 0x0D;
    pub(super) const SUMMARY_OFFSET: u8 = 0x0E;
    pub(super) const DATA_END: u8 = 0x0F;
}

/// A record body being built: the specification's primitive types, little-endian.
#[derive(Default)]
struct Body(Vec<u8>);

impl Body {
    fn u8(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
    fn u16(&mut self, v: u16) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// A length prefix of `u32` (strings, byte arrays, maps and arrays).
    fn len32(&mut self, n: usize) -> io::Result<&mut Self> {
        let n = u32::try_from(n).map_err(|_| too_large("a string or map"))?;
        Ok(self.u32(n))
    }
    fn str(&mut self, s: &str) -> io::Result<&mut Self> {
        self.len32(s.len())?;
        self.0.extend_from_slice(s.as_bytes());
        Ok(self)
    }
    fn bytes32(&mut self, b: &[u8]) -> io::Result<&mut Self> {
        self.len32(b.len())?;
        self.0.extend_from_slice(b);
        Ok(self)
    }
    fn str_map(&mut self, map: &BTreeMap<String, String>) -> io::Result<&mut Self> {
        let mut entries = Body::default();
        for (k, v) in map {
            entries.str(k)?.str(v)?;
        }
        self.bytes32(&entries.0)
    }
    /// The record: opcode, `u64` length, this body.
    fn record(&self, opcode: u8) -> Vec<u8> {
        let mut r = Vec::with_capacity(9 + self.0.len());
        r.push(opcode);
        r.extend_from_slice(&(self.0.len() as u64).to_le_bytes());
        r.extend_from_slice(&self.0);
        r
    }
}

fn too_large(what: &str) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("{what} too large for MCAP"),
    )
}

/// How a chunk's records are compressed.
enum Compressor {
    None,
    Zstd(Box<zstd::bulk::Compressor<'static>>),
    Lz4(u32),
}

impl Compressor {
    fn new(compression: Option<Compression>, level: u32, threads: u32) -> io::Result<Self> {
        Ok(match compression {
            None => Self::None,
            Some(Compression::Zstd) => {
                let level = i32::try_from(level).map_err(|_| too_large("a zstd level"))?;
                let mut z = zstd::bulk::Compressor::new(level)?;
                if threads > 0 {
                    z.set_parameter(zstd::zstd_safe::CParameter::NbWorkers(threads))?;
                }
                Self::Zstd(Box::new(z))
            }
            Some(Compression::Lz4) => Self::Lz4(level),
        })
    }

    /// The chunk's `compression` field.
    fn name(&self) -> &'static str {
        match self {
            Self::None => "",
            Self::Zstd(_) => "zstd",
            Self::Lz4(_) => "lz4",
        }
    }

    /// `records` compressed (`None`: stored as they are).
    fn compress(&mut self, records: &[u8]) -> io::Result<Option<Vec<u8>>> {
        match self {
            Self::None => Ok(None),
            Self::Zstd(z) => z.compress(records).map(Some),
            Self::Lz4(level) => {
                // An LZ4 frame without block checksums (as the `mcap` crate writes it: the
                // chunk has its own CRC), in one write.
                let mut e = lz4::EncoderBuilder::new()
                    .level(*level)
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .build(Vec::with_capacity(records.len() / 2 + 64))?;
                e.write_all(records)?;
                let (out, result) = e.finish();
                result.map(|()| Some(out))
            }
        }
    }
}

/// The chunk being filled: its records, uncompressed, and their index.
#[derive(Default)]
struct Chunk {
    records: Vec<u8>,
    /// Earliest and latest log time \[ns\].
    bounds: Option<(u64, u64)>,
    /// Per channel id: the `(log_time, offset)` entries of its message index, encoded.
    index: Vec<Vec<u8>>,
}

/// Writes an MCAP file: [`Writer::create`], schemas and channels, messages, metadata and
/// attachments, then [`Writer::finish`].
pub(crate) struct Writer<W: Write + Seek> {
    out: W,
    /// Bytes written.
    pos: u64,
    /// CRC of the data section so far (from the magic on).
    data_crc: crc32fast::Hasher,
    compressor: Compressor,
    chunk_size: u64,
    chunk: Chunk,
    /// Schema records (`id`, the record), in id order.
    schemas: Vec<Vec<u8>>,
    /// Channel records, in id order (id = position + 1).
    channels: Vec<Vec<u8>>,
    /// Messages per channel id (index = id).
    counts: Vec<u64>,
    bounds: Option<(u64, u64)>,
    /// Summary records, encoded.
    chunk_indexes: Vec<u8>,
    chunk_count: u32,
    attachment_indexes: Vec<u8>,
    attachment_count: u32,
    metadata_indexes: Vec<u8>,
    metadata_count: u32,
}

impl<W: Write + Seek> Writer<W> {
    /// Start a file on `out` (at its current position): the magic and the header record.
    /// Chunks close at `chunk_size` uncompressed bytes and are compressed with `compression`
    /// at `level` (0: the compressor's default) on `threads` zstd workers (0: this thread).
    pub(crate) fn create(
        out: W,
        library: &str,
        compression: Option<Compression>,
        level: u32,
        threads: u32,
        chunk_size: u64,
    ) -> io::Result<Self> {
        let mut w = Self {
            out,
            pos: 0,
            data_crc: crc32fast::Hasher::new(),
            compressor: Compressor::new(compression, level, threads)?,
            chunk_size,
            chunk: Chunk::default(),
            schemas: Vec::new(),
            channels: Vec::new(),
            counts: Vec::new(),
            bounds: None,
            chunk_indexes: Vec::new(),
            chunk_count: 0,
            attachment_indexes: Vec::new(),
            attachment_count: 0,
            metadata_indexes: Vec::new(),
            metadata_count: 0,
        };
        w.data(MAGIC)?;
        let mut header = Body::default();
        header.str("")?.str(library)?;
        w.data(&header.record(op::HEADER))?;
        Ok(w)
    }

    /// Write `bytes` to the data section.
    fn data(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.data_crc.update(bytes);
        self.pos += bytes.len() as u64;
        Ok(())
    }

    /// Add a schema (into the chunk being filled); its id.
    pub(crate) fn add_schema(
        &mut self,
        name: &str,
        encoding: &str,
        data: &[u8],
    ) -> io::Result<u16> {
        let id = u16::try_from(self.schemas.len() + 1).map_err(|_| too_large("a schema id"))?;
        let mut b = Body::default();
        b.u16(id).str(name)?.str(encoding)?.bytes32(data)?;
        let record = b.record(op::SCHEMA);
        self.chunk.records.extend_from_slice(&record);
        self.schemas.push(record);
        Ok(id)
    }

    /// Add a channel on `topic` with schema `schema` (into the chunk being filled); its id.
    pub(crate) fn add_channel(
        &mut self,
        schema: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<u16> {
        let id = u16::try_from(self.channels.len() + 1).map_err(|_| too_large("a channel id"))?;
        let mut b = Body::default();
        b.u16(id)
            .u16(schema)
            .str(topic)?
            .str(message_encoding)?
            .str_map(metadata)?;
        let record = b.record(op::CHANNEL);
        self.chunk.records.extend_from_slice(&record);
        self.channels.push(record);
        self.counts.push(0);
        Ok(id)
    }

    /// Add a message on channel `channel` (an id [`Writer::add_channel`] gave), logged and
    /// published at `log_time` \[ns\].
    pub(crate) fn message(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        data: &[u8],
    ) -> io::Result<()> {
        let slot = usize::from(channel).wrapping_sub(1);
        let Some(count) = self.counts.get_mut(slot) else {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("message on unknown channel {channel}"),
            ));
        };
        *count += 1;
        let c = &mut self.chunk;
        if c.index.len() <= slot {
            c.index.resize_with(slot + 1, Vec::new);
        }
        let offset = c.records.len() as u64;
        let entry = &mut c.index[slot];
        entry.extend_from_slice(&log_time.to_le_bytes());
        entry.extend_from_slice(&offset.to_le_bytes());
        let r = &mut c.records;
        r.push(op::MESSAGE);
        r.extend_from_slice(&(22 + data.len() as u64).to_le_bytes());
        r.extend_from_slice(&channel.to_le_bytes());
        r.extend_from_slice(&sequence.to_le_bytes());
        r.extend_from_slice(&log_time.to_le_bytes());
        r.extend_from_slice(&log_time.to_le_bytes());
        r.extend_from_slice(data);
        c.bounds = Some(widen(c.bounds, log_time));
        self.bounds = Some(widen(self.bounds, log_time));
        if c.records.len() as u64 >= self.chunk_size {
            self.finish_chunk()?;
        }
        Ok(())
    }

    /// Write the chunk being filled, if any, and its message indexes; index it (its times
    /// are 0 if it holds schemas and channels only).
    fn finish_chunk(&mut self) -> io::Result<()> {
        if self.chunk.records.is_empty() {
            return Ok(());
        }
        let (start, end) = self.chunk.bounds.unwrap_or((0, 0));
        let uncompressed_size = self.chunk.records.len() as u64;
        let uncompressed_crc = crc32fast::hash(&self.chunk.records);
        let compression = self.compressor.name();
        let compressed = self.compressor.compress(&self.chunk.records)?;
        let stored = compressed.as_deref().unwrap_or(&self.chunk.records);
        let stored_len = stored.len() as u64;
        let mut head = Body::default();
        head.u64(start)
            .u64(end)
            .u64(uncompressed_size)
            .u32(uncompressed_crc)
            .str(compression)?
            .u64(stored_len);
        let chunk_start = self.pos;
        let mut record = Vec::with_capacity(9 + head.0.len());
        record.push(op::CHUNK);
        record.extend_from_slice(&(head.0.len() as u64 + stored_len).to_le_bytes());
        record.extend_from_slice(&head.0);
        // `stored` borrows the chunk: write through the fields, not `self.data`.
        for bytes in [record.as_slice(), stored] {
            self.out.write_all(bytes)?;
            self.data_crc.update(bytes);
        }
        self.pos += record.len() as u64 + stored_len;
        let chunk_length = self.pos - chunk_start;

        let indexes_start = self.pos;
        let mut offsets = Body::default();
        let index = std::mem::take(&mut self.chunk.index);
        for (slot, entries) in index.iter().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let channel = u16::try_from(slot + 1).map_err(|_| too_large("a channel id"))?;
            offsets.u16(channel).u64(self.pos);
            let mut b = Body::default();
            b.u16(channel).bytes32(entries)?;
            self.data(&b.record(op::MESSAGE_INDEX))?;
        }
        let mut ci = Body::default();
        ci.u64(start)
            .u64(end)
            .u64(chunk_start)
            .u64(chunk_length)
            .bytes32(&offsets.0)?
            .u64(self.pos - indexes_start)
            .str(compression)?
            .u64(stored_len)
            .u64(uncompressed_size);
        self.chunk_indexes.extend(ci.record(op::CHUNK_INDEX));
        self.chunk_count += 1;
        // keep the buffers' memory for the next chunk
        self.chunk.records.clear();
        self.chunk.index = index;
        self.chunk.index.iter_mut().for_each(Vec::clear);
        self.chunk.bounds = None;
        Ok(())
    }

    /// Write a metadata record (after the chunk being filled).
    pub(crate) fn write_metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        self.finish_chunk()?;
        let mut b = Body::default();
        b.str(name)?.str_map(metadata)?;
        let record = b.record(op::METADATA);
        let offset = self.pos;
        self.data(&record)?;
        let mut index = Body::default();
        index.u64(offset).u64(record.len() as u64).str(name)?;
        self.metadata_indexes
            .extend(index.record(op::METADATA_INDEX));
        self.metadata_count += 1;
        Ok(())
    }

    /// Write an attachment (log and create time 0; after the chunk being filled).
    pub(crate) fn attach(&mut self, name: &str, media_type: &str, data: &[u8]) -> io::Result<()> {
        self.finish_chunk()?;
        let mut b = Body::default();
        b.u64(0)
            .u64(0)
            .str(name)?
            .str(media_type)?
            .u64(data.len() as u64);
        b.0.extend_from_slice(data);
        let crc = crc32fast::hash(&b.0);
        b.u32(crc);
        let record = b.record(op::ATTACHMENT);
        let offset = self.pos;
        self.data(&record)?;
        let mut index = Body::default();
        index
            .u64(offset)
            .u64(record.len() as u64)
            .u64(0)
            .u64(0)
            .u64(data.len() as u64)
            .str(name)?
            .str(media_type)?;
        self.attachment_indexes
            .extend(index.record(op::ATTACHMENT_INDEX));
        self.attachment_count += 1;
        Ok(())
    }

    /// Close the file: the last chunk, the data end, the summary, the footer and the magic;
    /// hand back the stream and the bytes written.
    pub(crate) fn finish(mut self) -> io::Result<(W, u64)> {
        self.finish_chunk()?;
        let crc = std::mem::replace(&mut self.data_crc, crc32fast::Hasher::new()).finalize();
        let mut end = Body::default();
        end.u32(crc);
        self.data(&end.record(op::DATA_END))?;

        let summary_start = self.pos;
        let mut summary = Vec::new();
        let mut offsets = Body::default();
        let mut group = |opcode: u8, records: &[u8], summary: &mut Vec<u8>| {
            if !records.is_empty() {
                offsets
                    .u8(opcode)
                    .u64(summary_start + summary.len() as u64)
                    .u64(records.len() as u64);
                summary.extend_from_slice(records);
            }
        };
        group(op::SCHEMA, &self.schemas.concat(), &mut summary);
        group(op::CHANNEL, &self.channels.concat(), &mut summary);
        let (first, last) = self.bounds.unwrap_or((0, 0));
        let mut counts = Body::default();
        for (slot, &n) in self.counts.iter().enumerate().filter(|(_, n)| **n > 0) {
            let channel = u16::try_from(slot + 1).map_err(|_| too_large("a channel id"))?;
            counts.u16(channel).u64(n);
        }
        let mut stats = Body::default();
        stats
            .u64(self.counts.iter().sum())
            .u16(u16::try_from(self.schemas.len()).map_err(|_| too_large("a schema count"))?)
            .u32(u32::try_from(self.channels.len()).map_err(|_| too_large("a channel count"))?)
            .u32(self.attachment_count)
            .u32(self.metadata_count)
            .u32(self.chunk_count)
            .u64(first)
            .u64(last)
            .bytes32(&counts.0)?;
        group(op::STATISTICS, &stats.record(op::STATISTICS), &mut summary);
        group(op::CHUNK_INDEX, &self.chunk_indexes, &mut summary);
        group(op::ATTACHMENT_INDEX, &self.attachment_indexes, &mut summary);
        group(op::METADATA_INDEX, &self.metadata_indexes, &mut summary);
        let summary_offset_start = summary_start + summary.len() as u64;
        let mut groups = offsets.0.as_slice();
        while !groups.is_empty() {
            let (one, rest) = groups.split_at(17);
            summary.extend(Body(one.to_vec()).record(op::SUMMARY_OFFSET));
            groups = rest;
        }
        summary.push(op::FOOTER);
        summary.extend_from_slice(&20u64.to_le_bytes());
        summary.extend_from_slice(&summary_start.to_le_bytes());
        summary.extend_from_slice(&summary_offset_start.to_le_bytes());
        let summary_crc = crc32fast::hash(&summary);
        summary.extend_from_slice(&summary_crc.to_le_bytes());
        summary.extend_from_slice(MAGIC);
        self.out.write_all(&summary)?;
        self.pos += summary.len() as u64;
        self.out.flush()?;
        Ok((self.out, self.pos))
    }
}

/// `bounds` widened to hold `t`.
fn widen(bounds: Option<(u64, u64)>, t: u64) -> (u64, u64) {
    match bounds {
        None => (t, t),
        Some((a, b)) => (a.min(t), b.max(t)),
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

    #[test]
    fn a_file_without_messages_is_complete() {
        let bytes = file(Some(Compression::Zstd), 0, 1 << 20);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        // one chunk: the schemas and channels
        assert_eq!(summary.chunk_indexes.len(), 1);
        assert_eq!(summary.chunk_indexes[0].message_start_time, 0);
        assert!(summary.chunk_indexes[0].message_index_offsets.is_empty());
        assert_eq!(summary.stats.unwrap().message_count, 0);
        assert_eq!(summary.channels.len(), 3);
        assert_eq!(mcap::MessageStream::new(&bytes).unwrap().count(), 0);
    }

    #[test]
    fn every_crc_is_the_crc_of_what_it_covers() {
        for compression in [None, Some(Compression::Zstd), Some(Compression::Lz4)] {
            let bytes = file(compression, 300, 1024);
            let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
            for index in &summary.chunk_indexes {
                let start = index.chunk_start_offset as usize;
                let body = &bytes[start + 9..start + index.chunk_length as usize];
                let Ok(mcap::records::Record::Chunk { header, data }) =
                    mcap::read::parse_record(op::CHUNK, body)
                else {
                    panic!("not a chunk at {start}");
                };
                let records = match compression {
                    None => data.to_vec(),
                    Some(Compression::Zstd) => zstd::decode_all(&*data).unwrap(),
                    Some(Compression::Lz4) => {
                        let mut out = Vec::new();
                        io::Read::read_to_end(&mut lz4::Decoder::new(&*data).unwrap(), &mut out)
                            .unwrap();
                        out
                    }
                };
                assert_eq!(records.len() as u64, header.uncompressed_size);
                assert_eq!(crc32fast::hash(&records), header.uncompressed_crc);
            }
            let footer = mcap::read::footer(&bytes).unwrap();
            let summary_start = footer.summary_start as usize;
            // the data end record (opcode, length, CRC) just before the summary
            let data_end = summary_start - 13;
            assert_eq!(bytes[data_end], op::DATA_END);
            let data_crc =
                u32::from_le_bytes(bytes[data_end + 9..summary_start].try_into().unwrap());
            assert_eq!(data_crc, crc32fast::hash(&bytes[..data_end]));
            // the summary's CRC covers it up to the footer's CRC field
            let crc_at = bytes.len() - MAGIC.len() - 4;
            assert_eq!(
                footer.summary_crc,
                crc32fast::hash(&bytes[summary_start..crc_at])
            );
            let a = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
            assert_eq!(a.media_type, "application/toml");
        }
    }
}
