//! [`McapOut`]: the episode writer's own MCAP writer for uncompressed chunks — the layout the
//! `mcap` crate writes (magic, header, schemas and channels, chunks each followed by their
//! message indexes, metadata and attachments between chunks, data end, a summary with
//! statistics and indexes, summary offsets, footer), built with one CRC pass per byte and one
//! vectored write per chunk (see [`crate::chunk`] for why).
//!
//! It never seeks: every offset is counted as bytes are handed to the sink, so it works on any
//! `Write`. Compressed chunks still go through the `mcap` crate (see [`crate::backend`]).

use std::collections::BTreeMap;
use std::io::{self, Write};

use mcap::records::{AttachmentIndex, ChunkIndex, MessageHeader, Metadata, MetadataIndex};

use crate::chunk::ChunkBuilder;
use crate::encode::{Rec, op};

pub(crate) struct McapOut<W: Write> {
    w: W,
    /// File offset of the next byte handed to `w`.
    pos: u64,
    chunk_size: u64,
    chunk: ChunkBuilder,
    /// Scratch for records written outside chunks.
    buf: Vec<u8>,
    /// Schema and Channel records as written, repeated in the summary.
    schemas: Vec<u8>,
    channels: Vec<u8>,
    schema_count: u16,
    channel_count: u32,
    next_schema_id: u16,
    chunk_indexes: Vec<ChunkIndex>,
    attachment_indexes: Vec<AttachmentIndex>,
    metadata_indexes: Vec<MetadataIndex>,
    channel_counts: BTreeMap<u16, u64>,
    bounds: Option<(u64, u64)>,
}

impl<W: Write> McapOut<W> {
    /// Writes the magic and the Header record.
    pub fn new(w: W, profile: &str, library: &str, chunk_size: u64) -> io::Result<Self> {
        let mut out = Self {
            w,
            pos: 0,
            chunk_size: chunk_size.max(1),
            chunk: ChunkBuilder::default(),
            buf: Vec::new(),
            schemas: Vec::new(),
            channels: Vec::new(),
            schema_count: 0,
            channel_count: 0,
            next_schema_id: 1,
            chunk_indexes: Vec::new(),
            attachment_indexes: Vec::new(),
            metadata_indexes: Vec::new(),
            channel_counts: BTreeMap::new(),
            bounds: None,
        };
        out.buf.extend_from_slice(mcap::MAGIC);
        Rec::begin(&mut out.buf, op::HEADER).str(profile).str(library).end();
        out.write_buf()?;
        Ok(out)
    }

    /// Writes a Schema record; returns its id.
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        let id = self.next_schema_id;
        self.next_schema_id = id.wrapping_add(1).max(1);
        let at = self.schemas.len();
        Rec::begin(&mut self.schemas, op::SCHEMA).u16(id).str(name).str(encoding).bytes32(data).end();
        self.buf.extend_from_slice(&self.schemas[at..]);
        self.schema_count += 1;
        self.write_buf()?;
        Ok(id)
    }

    /// Writes a Channel record with the caller's id.
    pub fn add_channel(
        &mut self,
        id: u16,
        schema_id: u16,
        topic: &str,
        encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<()> {
        let at = self.channels.len();
        Rec::begin(&mut self.channels, op::CHANNEL)
            .u16(id)
            .u16(schema_id)
            .str(topic)
            .str(encoding)
            .str_map(metadata)
            .end();
        self.buf.extend_from_slice(&self.channels[at..]);
        self.channel_count += 1;
        self.channel_counts.entry(id).or_insert(0);
        self.write_buf()
    }

    /// Adds a message to the open chunk, writing the chunk once it reaches the chunk size.
    /// Payload buffers the writer is done with go to `recycle`.
    pub fn write_message(
        &mut self,
        h: &MessageHeader,
        data: Vec<u8>,
        recycle: &mut dyn FnMut(Vec<u8>),
    ) -> io::Result<()> {
        *self.channel_counts.entry(h.channel_id).or_insert(0) += 1;
        self.bounds = Some(match self.bounds {
            None => (h.log_time, h.log_time),
            Some((a, b)) => (a.min(h.log_time), b.max(h.log_time)),
        });
        if let Some(copied) = self.chunk.push(h, data) {
            recycle(copied);
        }
        if self.chunk.size() >= self.chunk_size {
            self.finish_chunk(recycle)?;
        }
        Ok(())
    }

    /// Writes the open chunk, if any, and flushes the sink: everything logged so far is then
    /// in the file.
    pub fn flush(&mut self, recycle: &mut dyn FnMut(Vec<u8>)) -> io::Result<()> {
        self.finish_chunk(recycle)?;
        self.w.flush()
    }

    fn finish_chunk(&mut self, recycle: &mut dyn FnMut(Vec<u8>)) -> io::Result<()> {
        if self.chunk.is_empty() {
            return Ok(());
        }
        let (index, appended) = self.chunk.finish(&mut self.w, self.pos, recycle)?;
        self.pos += appended;
        self.chunk_indexes.push(index);
        Ok(())
    }

    /// Writes a Metadata record (after closing the open chunk, as the `mcap` crate does).
    pub fn write_metadata(&mut self, m: &Metadata, recycle: &mut dyn FnMut(Vec<u8>)) -> io::Result<()> {
        self.finish_chunk(recycle)?;
        let length = Rec::begin(&mut self.buf, op::METADATA).str(&m.name).str_map(&m.metadata).end();
        self.metadata_indexes.push(MetadataIndex { offset: self.pos, length, name: m.name.clone() });
        self.write_buf()
    }

    /// Writes an Attachment record (with its CRC) outside chunks.
    pub fn attach(&mut self, a: &mcap::Attachment<'_>, recycle: &mut dyn FnMut(Vec<u8>)) -> io::Result<()> {
        self.finish_chunk(recycle)?;
        let r = Rec::begin(&mut self.buf, op::ATTACHMENT)
            .u64(a.log_time)
            .u64(a.create_time)
            .str(&a.name)
            .str(&a.media_type)
            .u64(a.data.len() as u64)
            .raw(&a.data);
        let crc = crc32fast::hash(r.body());
        let length = r.u32(crc).end();
        self.attachment_indexes.push(AttachmentIndex {
            offset: self.pos,
            length,
            log_time: a.log_time,
            create_time: a.create_time,
            data_size: a.data.len() as u64,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
        });
        self.write_buf()
    }

    /// Writes the open chunk, the Data End record, the summary, summary offsets, footer and
    /// closing magic, and flushes the sink.
    pub fn finish(&mut self, recycle: &mut dyn FnMut(Vec<u8>)) -> io::Result<()> {
        self.finish_chunk(recycle)?;
        Rec::begin(&mut self.buf, op::DATA_END).u32(0).end();
        self.write_buf()?;

        let summary_start = self.pos;
        let s = &mut self.buf;
        let mut groups: Vec<(u8, u64, u64)> = Vec::new();
        let mut group = |s: &mut Vec<u8>, opcode: u8, fill: &mut dyn FnMut(&mut Vec<u8>)| {
            let start = s.len();
            fill(s);
            if s.len() > start {
                groups.push((opcode, summary_start + start as u64, (s.len() - start) as u64));
            }
        };
        group(s, op::SCHEMA, &mut |s| s.extend_from_slice(&self.schemas));
        group(s, op::CHANNEL, &mut |s| s.extend_from_slice(&self.channels));
        let (start, end) = self.bounds.unwrap_or((0, 0));
        group(s, op::STATISTICS, &mut |s| {
            Rec::begin(s, op::STATISTICS)
                .u64(self.channel_counts.values().sum())
                .u16(self.schema_count)
                .u32(self.channel_count)
                .u32(self.attachment_indexes.len() as u32)
                .u32(self.metadata_indexes.len() as u32)
                .u32(self.chunk_indexes.len() as u32)
                .u64(start)
                .u64(end)
                .map_u16_u64(&self.channel_counts)
                .end();
        });
        group(s, op::CHUNK_INDEX, &mut |s| {
            for c in &self.chunk_indexes {
                Rec::begin(s, op::CHUNK_INDEX)
                    .u64(c.message_start_time)
                    .u64(c.message_end_time)
                    .u64(c.chunk_start_offset)
                    .u64(c.chunk_length)
                    .map_u16_u64(&c.message_index_offsets)
                    .u64(c.message_index_length)
                    .str(&c.compression)
                    .u64(c.compressed_size)
                    .u64(c.uncompressed_size)
                    .end();
            }
        });
        group(s, op::ATTACHMENT_INDEX, &mut |s| {
            for a in &self.attachment_indexes {
                Rec::begin(s, op::ATTACHMENT_INDEX)
                    .u64(a.offset)
                    .u64(a.length)
                    .u64(a.log_time)
                    .u64(a.create_time)
                    .u64(a.data_size)
                    .str(&a.name)
                    .str(&a.media_type)
                    .end();
            }
        });
        group(s, op::METADATA_INDEX, &mut |s| {
            for m in &self.metadata_indexes {
                Rec::begin(s, op::METADATA_INDEX).u64(m.offset).u64(m.length).str(&m.name).end();
            }
        });
        let summary_offset_start = summary_start + s.len() as u64;
        for (opcode, start, length) in groups {
            Rec::begin(s, op::SUMMARY_OFFSET).u8(opcode).u64(start).u64(length).end();
        }
        Rec::begin(s, op::FOOTER).u64(summary_start).u64(summary_offset_start).raw(&[0; 4]).end();
        // The summary CRC covers the summary through the footer's summary_offset_start.
        let crc_end = s.len() - 4;
        let crc = crc32fast::hash(&s[..crc_end]);
        s[crc_end..].copy_from_slice(&crc.to_le_bytes());
        s.extend_from_slice(mcap::MAGIC);
        self.write_buf()?;
        self.w.flush()
    }

    /// The sink, for syncing or after a failure. Unwritten data (the open chunk) is dropped.
    pub fn into_inner(self) -> W {
        self.w
    }

    fn write_buf(&mut self) -> io::Result<()> {
        let r = self.w.write_all(&self.buf);
        if r.is_ok() {
            self.pos += self.buf.len() as u64;
        }
        self.buf.clear();
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What `mcap` (the crate our readers and recovery use) makes of our files: every message
    /// byte-identical and in order, chunk CRCs valid, summary, indexes and attachment intact.
    #[test]
    fn the_mcap_crate_reads_back_everything() {
        let mut out = McapOut::new(Vec::new(), "ros2", "test", 64 << 10).unwrap();
        let mut spent = 0usize;
        let mut recycle = |_: Vec<u8>| spent += 1;
        let s = out.add_schema("std_msgs/msg/ByteMultiArray", "ros2msg", b"uint8[] data").unwrap();
        out.add_channel(1, s, "/big", "cdr", &BTreeMap::new()).unwrap();
        out.add_channel(2, s, "/small", "cdr", &BTreeMap::new()).unwrap();
        let meta = Metadata { name: "m".into(), metadata: [("k".into(), "v".into())].into() };
        out.write_metadata(&meta, &mut recycle).unwrap();
        let payloads: Vec<Vec<u8>> =
            (0..300u32).map(|i| vec![i as u8; if i % 3 == 0 { 20_000 } else { 300 }]).collect();
        for (i, p) in payloads.iter().enumerate() {
            let h = MessageHeader {
                channel_id: if i % 3 == 0 { 1 } else { 2 },
                sequence: i as u32,
                log_time: 1000 + i as u64,
                publish_time: 500 + i as u64,
            };
            out.write_message(&h, p.clone(), &mut recycle).unwrap();
            if i == 150 {
                out.flush(&mut recycle).unwrap();
                let a = mcap::Attachment {
                    log_time: 7,
                    create_time: 8,
                    name: "robot_description".into(),
                    media_type: "application/xml".into(),
                    data: b"<robot/>".as_slice().into(),
                };
                out.attach(&a, &mut recycle).unwrap();
            }
        }
        out.finish(&mut recycle).unwrap();
        assert_eq!(spent, payloads.len(), "every buffer comes back");
        let bytes = out.into_inner();

        let read: Vec<_> = mcap::MessageStream::new(&bytes).unwrap().map(|m| m.unwrap()).collect();
        assert_eq!(read.len(), payloads.len());
        for (i, m) in read.iter().enumerate() {
            assert_eq!(m.data.as_ref(), payloads[i].as_slice());
            assert_eq!((m.sequence, m.log_time, m.publish_time), (i as u32, 1000 + i as u64, 500 + i as u64));
        }
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let stats = summary.stats.as_ref().unwrap();
        assert_eq!(stats.message_count, 300);
        assert_eq!((stats.message_start_time, stats.message_end_time), (1000, 1299));
        assert_eq!(stats.channel_message_counts[&1], 100);
        assert_eq!(stats.chunk_count as usize, summary.chunk_indexes.len());
        assert!(summary.chunk_indexes.len() > 3);
        let mut indexed = 0;
        for c in &summary.chunk_indexes {
            let idx = summary.read_message_indexes(&bytes, c).unwrap();
            indexed += idx.values().map(|v| v.len()).sum::<usize>();
        }
        assert_eq!(indexed, 300);
        let a = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
        assert_eq!(a.data.as_ref(), b"<robot/>");
        assert_eq!(mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap(), meta);
    }
}
