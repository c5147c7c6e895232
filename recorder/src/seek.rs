//! Random access to an episode by its message indexes: open a file of any size in
//! milliseconds and read one message (a camera frame, a joint state) without reading the rest
//! — what the review page and `asa replay` need, where [`crate::scan`] reads everything.
//!
//! Opening walks the data section's top-level records by their length prefixes: it reads the
//! Chunk headers and the MessageIndex records after each chunk, seeking past the chunk
//! bodies, so it costs a few small reads per chunk and never the payload. The walk needs no
//! summary, so a `.mcap.partial` left by a crash opens too, as far as its last whole record,
//! and [`IndexEnd`] says where and why it ends. A chunk without message indexes (a writer
//! stopped between the two) is indexed by reading it.
//!
//! A chunk's body is read and its CRC checked the first time one of its messages is asked
//! for; the last few chunks stay in memory, so playing an episode forward reads each chunk
//! once. A damaged chunk is an error naming its offset, never garbage.

use std::collections::{BTreeMap, VecDeque};
use std::fs::File;
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use mcap::records::{self, Record};

use crate::error::{RecorderError, Result};
use crate::metadata::{EpisodeMetadata, METADATA_NAME};
use crate::scan::RECORD_LIMIT;
use crate::topics::Topic;

mod op {
    pub const HEADER: u8 = 0x01;
    pub const CHANNEL: u8 = 0x04;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const METADATA: u8 = 0x0C;
    pub const DATA_END: u8 = 0x0F;
    pub const MESSAGE: u8 = 0x05;
}

/// Chunks kept in memory after their first read (our chunks are about 1 MiB).
const CACHED_CHUNKS: usize = 6;

/// Where the readable part of a file ends.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct IndexEnd {
    /// The data section ended with its DataEnd record.
    pub data_end: bool,
    /// Why the walk stopped before DataEnd (truncation, a bad record), with the byte offset.
    pub stop_reason: Option<String>,
    /// Log time of the last indexed message (Unix ns), if any.
    pub last_ns: Option<u64>,
}

/// One message's place: its log time, its chunk, its offset in the chunk's records.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MessageRef {
    pub log_time: u64,
    chunk: u32,
    offset: u64,
}

/// One message read back.
#[derive(Debug, Clone, PartialEq)]
pub struct IndexedMessage {
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone)]
struct ChunkRef {
    /// The whole Chunk record (opcode and length included), for compressed chunks.
    record_at: u64,
    record_len: u64,
    /// File offset of the chunk's records (after its header fields).
    records_at: u64,
    records_len: u64,
    uncompressed_size: u64,
    uncompressed_crc: u32,
    compression: String,
    start_time: u64,
    end_time: u64,
}

/// An episode opened for random access. Cheap to share: reads take `&self`.
pub struct IndexedEpisode {
    path: PathBuf,
    file: File,
    size: u64,
    metadata: Option<EpisodeMetadata>,
    chunks: Vec<ChunkRef>,
    /// Per topic ([`Topic::index`]), in log-time order.
    messages: Vec<Vec<MessageRef>>,
    end: IndexEnd,
    cache: Mutex<VecDeque<(u32, Arc<Vec<u8>>)>>,
}

impl std::fmt::Debug for IndexedEpisode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("IndexedEpisode")
            .field("path", &self.path)
            .field("chunks", &self.chunks.len())
            .field("end", &self.end)
            .finish_non_exhaustive()
    }
}

impl IndexedEpisode {
    /// Opens `path` and builds its index. `Err` when it cannot be opened or is not MCAP;
    /// damage later ends the index there ([`IndexedEpisode::end`]).
    pub fn open(path: &Path) -> Result<Self> {
        let file = File::open(path).map_err(|e| RecorderError::io(path, e))?;
        let size = file.metadata().map_err(|e| RecorderError::io(path, e))?.len();
        let mut ep = Self {
            path: path.to_path_buf(),
            file,
            size,
            metadata: None,
            chunks: Vec::new(),
            messages: vec![Vec::new(); Topic::ALL.len()],
            end: IndexEnd::default(),
            cache: Mutex::new(VecDeque::new()),
        };
        ep.walk()?;
        for m in &mut ep.messages {
            m.sort_by_key(|r| (r.log_time, r.chunk, r.offset));
        }
        ep.end.last_ns = ep.messages.iter().filter_map(|m| m.last()).map(|r| r.log_time).max();
        Ok(ep)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The last `asa_episode` metadata record in the file (a relabel appends a newer one).
    pub fn metadata(&self) -> Option<&EpisodeMetadata> {
        self.metadata.as_ref()
    }

    pub fn end(&self) -> &IndexEnd {
        &self.end
    }

    pub fn size_bytes(&self) -> u64 {
        self.size
    }

    /// The indexed messages of `topic`, in log-time order.
    pub fn messages(&self, topic: Topic) -> &[MessageRef] {
        &self.messages[topic.index()]
    }

    pub fn count(&self, topic: Topic) -> usize {
        self.messages[topic.index()].len()
    }

    /// Index of the last message of `topic` logged at or before `t_ns` (the first one when
    /// all are later); `None` when the topic has none.
    pub fn at_or_before(&self, topic: Topic, t_ns: u64) -> Option<usize> {
        let m = &self.messages[topic.index()];
        if m.is_empty() {
            return None;
        }
        Some(m.partition_point(|r| r.log_time <= t_ns).saturating_sub(1))
    }

    /// Log times of the first and last indexed message of any topic.
    pub fn time_range(&self) -> Option<(u64, u64)> {
        let first = self.messages.iter().filter_map(|m| m.first()).map(|r| r.log_time).min()?;
        Some((first, self.end.last_ns.unwrap_or(first)))
    }

    /// Reads message `index` of `topic`: two small reads in an uncompressed chunk (the
    /// chunk's CRC is not checked: see [`IndexedEpisode::read_checked`]), the whole chunk
    /// once in a compressed one.
    pub fn read(&self, topic: Topic, index: usize) -> Result<IndexedMessage> {
        let r = self.message_ref(topic, index)?;
        let c = &self.chunks[r.chunk as usize];
        if !c.compression.is_empty() {
            return self.read_checked(topic, index);
        }
        let bad = |why: &str| self.bad_message(&r, why);
        let mut head = [0u8; 9];
        if r.offset + 9 > c.records_len {
            return Err(bad("past the chunk's end"));
        }
        self.file.read_exact_at(&mut head, c.records_at + r.offset).map_err(|e| RecorderError::io(&self.path, e))?;
        let len = u64_at(&head, 1);
        if head[0] != op::MESSAGE || r.offset + 9 + len > c.records_len {
            return Err(bad("not a message record that fits its chunk"));
        }
        let mut body = vec![0u8; len as usize];
        self.file
            .read_exact_at(&mut body, c.records_at + r.offset + 9)
            .map_err(|e| RecorderError::io(&self.path, e))?;
        parse_message(&body).map_err(|why| bad(&why))
    }

    /// Reads message `index` of `topic` through its whole chunk, CRC-checked (once per
    /// chunk; the last few chunks stay in memory): for readers that go through every message
    /// of a stretch (a replay), where a damaged chunk must end the stretch, not slip through.
    pub fn read_checked(&self, topic: Topic, index: usize) -> Result<IndexedMessage> {
        let r = self.message_ref(topic, index)?;
        let chunk = self.chunk_records(r.chunk)?;
        let bad = |why: &str| self.bad_message(&r, why);
        let at = usize::try_from(r.offset).map_err(|_| bad("offset out of range"))?;
        let head = chunk.get(at..at + 9).ok_or_else(|| bad("past the chunk's end"))?;
        if head[0] != op::MESSAGE {
            return Err(bad("not a message record"));
        }
        let len = u64_at(head, 1) as usize;
        let body = chunk.get(at + 9..at + 9 + len).ok_or_else(|| bad("runs past the chunk's end"))?;
        parse_message(body).map_err(|why| bad(&why))
    }

    fn message_ref(&self, topic: Topic, index: usize) -> Result<MessageRef> {
        self.messages[topic.index()].get(index).copied().ok_or_else(|| RecorderError::BadInput {
            path: self.path.clone(),
            reason: format!("{topic} has {} messages, no message {index}", self.count(topic)),
        })
    }

    fn bad_message(&self, r: &MessageRef, why: &str) -> RecorderError {
        let at = self.chunks.get(r.chunk as usize).map_or(0, |c| c.records_at);
        RecorderError::NotMcap {
            path: self.path.clone(),
            reason: format!("the message at offset {} of the chunk at byte {at}: {why}", r.offset),
        }
    }

    /// The uncompressed records of chunk `i`, CRC-checked on first read, then cached.
    fn chunk_records(&self, i: u32) -> Result<Arc<Vec<u8>>> {
        if let Ok(cache) = self.cache.lock()
            && let Some((_, c)) = cache.iter().find(|(k, _)| *k == i)
        {
            return Ok(c.clone());
        }
        let c = &self.chunks[i as usize];
        let damaged = |why: String| RecorderError::NotMcap {
            path: self.path.clone(),
            reason: format!("chunk at byte {}: {why}", c.records_at),
        };
        let records = if c.compression.is_empty() {
            let mut raw = vec![0u8; c.records_len as usize];
            self.file.read_exact_at(&mut raw, c.records_at).map_err(|e| RecorderError::io(&self.path, e))?;
            raw
        } else {
            if c.uncompressed_size as usize > RECORD_LIMIT {
                return Err(damaged(format!("claims {} uncompressed bytes", c.uncompressed_size)));
            }
            let mut raw = vec![0u8; c.record_len as usize];
            self.file.read_exact_at(&mut raw, c.record_at).map_err(|e| RecorderError::io(&self.path, e))?;
            decompress(&raw).map_err(damaged)?
        };
        if c.uncompressed_crc != 0 && crc32fast::hash(&records) != c.uncompressed_crc {
            return Err(damaged("CRC mismatch (the chunk is damaged)".into()));
        }
        let records = Arc::new(records);
        if let Ok(mut cache) = self.cache.lock() {
            if cache.len() >= CACHED_CHUNKS {
                cache.pop_front();
            }
            cache.push_back((i, records.clone()));
        }
        Ok(records)
    }

    fn walk(&mut self) -> Result<()> {
        let path = self.path.clone();
        let not_mcap = |reason: &str| RecorderError::NotMcap { path: path.clone(), reason: reason.into() };
        let mut magic = [0u8; 8];
        if self.size < 8 || self.file.read_exact_at(&mut magic, 0).is_err() || magic != *mcap::MAGIC {
            return Err(not_mcap("no MCAP magic at the start"));
        }
        let mut pos = 8u64;
        let mut saw_header = false;
        // Chunks read so far without message indexes after them.
        let mut unindexed: Vec<u32> = Vec::new();
        let mut channel_topics: BTreeMap<u16, Topic> = Topic::ALL.iter().map(|t| (t.channel_id(), *t)).collect();
        loop {
            let mut head = [0u8; 9];
            if pos + 9 > self.size {
                self.end.stop_reason = Some(format!("the file ends at byte {pos}, before its DataEnd record"));
                break;
            }
            self.file.read_exact_at(&mut head, pos).map_err(|e| RecorderError::io(&self.path, e))?;
            let (opcode, len) = (head[0], u64_at(&head, 1));
            let body_at = pos + 9;
            if body_at.checked_add(len).is_none_or(|e| e > self.size) {
                self.end.stop_reason =
                    Some(format!("the record at byte {pos} (opcode {opcode:#04x}) runs past the end of the file"));
                break;
            }
            if !saw_header && opcode != op::HEADER {
                return Err(not_mcap("the first record is not a header"));
            }
            let small = |this: &Self| -> std::result::Result<Vec<u8>, String> {
                if len as usize > RECORD_LIMIT {
                    return Err(format!("the record at byte {pos} claims {len} bytes"));
                }
                let mut b = vec![0u8; len as usize];
                this.file.read_exact_at(&mut b, body_at).map_err(|e| e.to_string())?;
                Ok(b)
            };
            match opcode {
                op::HEADER => saw_header = true,
                op::CHUNK => match self.chunk_header(body_at, len) {
                    Ok(c) => {
                        self.chunks.push(c);
                        unindexed.push(self.chunks.len() as u32 - 1);
                    }
                    Err(why) => {
                        self.end.stop_reason = Some(format!("bad chunk at byte {pos}: {why}"));
                        break;
                    }
                },
                op::MESSAGE_INDEX => {
                    let body = match small(self) {
                        Ok(b) => b,
                        Err(why) => {
                            self.end.stop_reason = Some(why);
                            break;
                        }
                    };
                    let Some(&chunk) = unindexed.last() else {
                        self.end.stop_reason = Some(format!("a message index at byte {pos} follows no chunk"));
                        break;
                    };
                    match mcap::parse_record(opcode, &body) {
                        Ok(Record::MessageIndex(mi)) => self.add_index(&channel_topics, chunk, &mi),
                        _ => {
                            self.end.stop_reason = Some(format!("unreadable message index at byte {pos}"));
                            break;
                        }
                    }
                    // The chunk is indexed; what follows belongs to the next one.
                    if next_opcode(&self.file, body_at + len, self.size) != Some(op::MESSAGE_INDEX) {
                        unindexed.pop();
                    }
                }
                op::CHANNEL | op::METADATA => {
                    let body = match small(self) {
                        Ok(b) => b,
                        Err(why) => {
                            self.end.stop_reason = Some(why);
                            break;
                        }
                    };
                    match mcap::parse_record(opcode, &body) {
                        Ok(Record::Channel(c)) => {
                            if let Some(t) = Topic::from_name(&c.topic) {
                                channel_topics.insert(c.id, t);
                            }
                        }
                        Ok(Record::Metadata(m)) if m.name == METADATA_NAME => {
                            if let Ok(parsed) = EpisodeMetadata::from_record(&m) {
                                self.metadata = Some(parsed);
                            }
                        }
                        _ => {}
                    }
                }
                op::DATA_END => {
                    self.end.data_end = true;
                    break;
                }
                _ => {}
            }
            // A chunk followed by anything but its indexes is indexed by reading it.
            if opcode == op::CHUNK && next_opcode(&self.file, body_at + len, self.size) == Some(op::MESSAGE_INDEX) {
                // indexes follow
            } else if opcode == op::CHUNK {
                let i = self.chunks.len() as u32 - 1;
                unindexed.retain(|&c| c != i);
                if let Err(e) = self.index_by_reading(&channel_topics, i) {
                    self.chunks.pop();
                    self.end.stop_reason = Some(format!("unreadable chunk at byte {pos}: {e}"));
                    break;
                }
            }
            pos = body_at + len;
        }
        Ok(())
    }

    fn chunk_header(&self, body_at: u64, len: u64) -> std::result::Result<ChunkRef, String> {
        let mut fixed = [0u8; 32];
        self.file.read_exact_at(&mut fixed, body_at).map_err(|e| e.to_string())?;
        let clen = u32::from_le_bytes([fixed[28], fixed[29], fixed[30], fixed[31]]) as u64;
        if clen > 64 {
            return Err(format!("compression name of {clen} bytes"));
        }
        let mut rest = vec![0u8; clen as usize + 8];
        self.file.read_exact_at(&mut rest, body_at + 32).map_err(|e| e.to_string())?;
        let compression = String::from_utf8(rest[..clen as usize].to_vec()).map_err(|e| e.to_string())?;
        let records_len = u64_at(&rest, clen as usize);
        let records_at = body_at + 32 + clen + 8;
        if records_at + records_len > body_at + len || records_len as usize > RECORD_LIMIT {
            return Err(format!("its records ({records_len} bytes) do not fit the record"));
        }
        Ok(ChunkRef {
            record_at: body_at - 9,
            record_len: len + 9,
            records_at,
            records_len,
            start_time: u64_at(&fixed, 0),
            end_time: u64_at(&fixed, 8),
            uncompressed_size: u64_at(&fixed, 16),
            uncompressed_crc: u32::from_le_bytes([fixed[24], fixed[25], fixed[26], fixed[27]]),
            compression,
        })
    }

    fn add_index(&mut self, topics: &BTreeMap<u16, Topic>, chunk: u32, mi: &records::MessageIndex) {
        if let Some(t) = topics.get(&mi.channel_id) {
            let v = &mut self.messages[t.index()];
            v.extend(mi.records.iter().map(|e| MessageRef { log_time: e.log_time, chunk, offset: e.offset }));
        }
    }

    fn index_by_reading(&mut self, topics: &BTreeMap<u16, Topic>, chunk: u32) -> Result<()> {
        let records = self.chunk_records(chunk)?;
        let mut at = 0usize;
        while at + 9 <= records.len() {
            let (opcode, len) = (records[at], u64_at(&records, at + 1) as usize);
            let Some(body) = records.get(at + 9..at + 9 + len) else { break };
            if opcode == op::MESSAGE && body.len() >= 14 {
                let channel = u16::from_le_bytes([body[0], body[1]]);
                if let Some(t) = topics.get(&channel) {
                    let log_time = u64_at(body, 6);
                    self.messages[t.index()].push(MessageRef { log_time, chunk, offset: at as u64 });
                }
            }
            at += 9 + len;
        }
        Ok(())
    }

    /// The time span of chunk `i` (for diagnostics and tests).
    pub fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    #[doc(hidden)]
    pub fn chunk_times(&self, i: usize) -> Option<(u64, u64)> {
        self.chunks.get(i).map(|c| (c.start_time, c.end_time))
    }
}

fn parse_message(body: &[u8]) -> std::result::Result<IndexedMessage, String> {
    match mcap::parse_record(op::MESSAGE, body) {
        Ok(Record::Message { header, data }) => {
            Ok(IndexedMessage { log_time: header.log_time, publish_time: header.publish_time, data: data.into_owned() })
        }
        Ok(_) => Err("not a message".into()),
        Err(e) => Err(e.to_string()),
    }
}

fn next_opcode(file: &File, at: u64, size: u64) -> Option<u8> {
    if at >= size {
        return None;
    }
    let mut b = [0u8; 1];
    file.read_exact_at(&mut b, at).ok()?;
    Some(b[0])
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut x = [0u8; 8];
    x.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(x)
}

/// A compressed chunk's records: the whole Chunk record fed to the mcap crate's sans-io
/// reader, its inner records re-framed with their opcode and length so that message-index
/// offsets point into the result.
fn decompress(record: &[u8]) -> std::result::Result<Vec<u8>, String> {
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_skip_end_magic(true)
        .with_record_length_limit(RECORD_LIMIT);
    let mut reader = LinearReader::new_with_options(options);
    let (mut out, mut rest) = (Vec::new(), record);
    while let Some(event) = reader.next_event() {
        match event.map_err(|e| e.to_string())? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { opcode, data } => {
                out.push(opcode);
                out.extend_from_slice(&(data.len() as u64).to_le_bytes());
                out.extend_from_slice(data);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metadata::EpisodeMetadata;
    use crate::writer::{EpisodeWriter, EpisodeWriterOptions};

    /// 300 messages on two topics, every 4th a 5 KB "frame", in small chunks.
    fn write(path: &Path, opts: &EpisodeWriterOptions) {
        let meta = EpisodeMetadata::new("t", "c");
        let w = EpisodeWriter::create_at(path, &meta, opts).expect("writer");
        for i in 0..300u64 {
            let (topic, data) = if i % 4 == 0 {
                (Topic::HeadCamera, vec![(i % 251) as u8; 5000])
            } else {
                (Topic::JointStates, i.to_le_bytes().repeat(8))
            };
            while !w.log(topic, 1_000 + i, 900 + i, data.clone()) {
                std::thread::yield_now();
            }
        }
        w.finish(meta).expect("finish");
    }

    fn check(ep: &IndexedEpisode, what: &str) {
        assert_eq!(ep.count(Topic::HeadCamera), 75, "{what}");
        assert_eq!(ep.count(Topic::JointStates), 225, "{what}");
        for (k, i) in (0..300u64).step_by(4).enumerate() {
            let m = ep.read(Topic::HeadCamera, k).expect("frame");
            assert_eq!((m.log_time, m.publish_time), (1_000 + i, 900 + i), "{what} frame {k}");
            assert_eq!(m.data, vec![(i % 251) as u8; 5000], "{what} frame {k}");
            assert_eq!(ep.read_checked(Topic::HeadCamera, k).expect("checked").data, m.data, "{what}");
        }
        let j = ep.read(Topic::JointStates, 10).expect("state");
        assert_eq!(j.data, 14u64.to_le_bytes().repeat(8), "{what}: the 11th state is message 14");
        assert_eq!(ep.at_or_before(Topic::HeadCamera, 1_009), Some(2), "{what}");
        assert!(ep.read(Topic::HeadCamera, 75).is_err(), "{what}: past the end is an error");
    }

    #[test]
    fn every_compression_reads_back_by_index() {
        let dir = tempfile::tempdir().expect("tmp");
        let base =
            EpisodeWriterOptions { chunk_size: 16 << 10, urdf: None, sync_on_finish: false, ..Default::default() };
        let cases = [
            ("none", base.clone()),
            ("zstd", EpisodeWriterOptions { compression: Some(mcap::Compression::Zstd), ..base.clone() }),
            ("lz4", EpisodeWriterOptions { compression: Some(mcap::Compression::Lz4), ..base.clone() }),
        ];
        for (name, opts) in cases {
            let path = dir.path().join(format!("{name}.mcap.partial"));
            write(&path, &opts);
            let done = crate::layout::finished_path(&path);
            let ep = IndexedEpisode::open(&done).expect(name);
            assert!(ep.end().data_end && ep.end().stop_reason.is_none(), "{name}: {:?}", ep.end());
            assert!(ep.chunk_count() > 3, "{name}: several chunks");
            assert!(ep.metadata().is_some(), "{name}: the metadata record");
            check(&ep, name);

            // Cut in the middle: it opens, says where it ends, and what is left reads back.
            let bytes = std::fs::read(&done).expect("bytes");
            let cut = dir.path().join(format!("{name}-cut.mcap"));
            std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
            let ep = IndexedEpisode::open(&cut).expect("a cut file opens");
            assert!(!ep.end().data_end && ep.end().stop_reason.is_some(), "{name}: {:?}", ep.end());
            let n = ep.count(Topic::HeadCamera);
            assert!(n > 5 && n < 75, "{name}: {n} frames before the cut");
            for k in 0..n {
                ep.read(Topic::HeadCamera, k).expect("a frame before the cut");
            }
        }
    }

    #[test]
    fn what_is_not_mcap_is_an_error() {
        let dir = tempfile::tempdir().expect("tmp");
        let p = dir.path().join("junk.mcap");
        std::fs::write(&p, b"definitely not mcap").expect("write");
        assert!(IndexedEpisode::open(&p).is_err());
        std::fs::write(&p, b"").expect("write");
        assert!(IndexedEpisode::open(&p).is_err());
    }
}
