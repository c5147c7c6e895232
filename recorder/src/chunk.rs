//! [`ChunkBuilder`]: the open chunk of an uncompressed episode file, held in memory until it
//! is closed and then written with one vectored write.
//!
//! Why not the `mcap` crate's writer: for an uncompressed chunk it hashes every byte twice
//! (around its compressor and around its sink, the second hash only being needed for
//! compressed chunks) and hands the file several small writes per message. Here each byte is
//! hashed once, large payloads are not copied in user space (the kernel reads them straight
//! from the buffers the control loop filled), and a whole chunk with its message indexes
//! costs about one `writev`.
//!
//! Crash model: the open chunk is lost on a crash either way (a half-written chunk fails its
//! CRC and recovery stops before it); holding it in memory only means a crash leaves no
//! half-written chunk at the end of the file.

use std::collections::BTreeMap;
use std::io::{self, IoSlice, Write};

use mcap::records::{ChunkIndex, MessageHeader};

use crate::encode::{self, Rec, op};

/// Payloads below this are copied next to their record header (one iovec for a run of small
/// messages); larger ones are written from their own buffer, uncopied.
const INLINE_MAX: usize = 4096;

/// One contiguous piece of the chunk's records, in file order.
enum Piece {
    /// `inline[previous Inline end .. end]`.
    Inline(usize),
    /// `large[i]`.
    Large(usize),
}

#[derive(Default)]
pub(crate) struct ChunkBuilder {
    /// Message record headers and small payloads.
    inline: Vec<u8>,
    /// Large payloads, owned until the chunk is written.
    large: Vec<Vec<u8>>,
    pieces: Vec<Piece>,
    crc: crc32fast::Hasher,
    /// Bytes of records so far (the chunk's uncompressed size).
    size: u64,
    bounds: Option<(u64, u64)>,
    /// Per channel: (log time, offset of the message record within the chunk's records).
    index: BTreeMap<u16, Vec<(u64, u64)>>,
    /// Message index records, rebuilt at each write.
    tail: Vec<u8>,
}

impl ChunkBuilder {
    /// Appends a Message record. Returns `data` when it was copied (so the caller can reuse
    /// the buffer at once); large payloads are kept until [`Self::finish`].
    pub fn push(&mut self, h: &MessageHeader, data: Vec<u8>) -> Option<Vec<u8>> {
        self.index.entry(h.channel_id).or_default().push((h.log_time, self.size));
        self.bounds = Some(match self.bounds {
            None => (h.log_time, h.log_time),
            Some((a, b)) => (a.min(h.log_time), b.max(h.log_time)),
        });
        let head = encode::message_header(h, data.len());
        self.crc.update(&head);
        self.crc.update(&data);
        self.size += (head.len() + data.len()) as u64;
        self.inline.extend_from_slice(&head);
        if data.len() < INLINE_MAX {
            self.inline.extend_from_slice(&data);
            return Some(data);
        }
        self.pieces.push(Piece::Inline(self.inline.len()));
        self.pieces.push(Piece::Large(self.large.len()));
        self.large.push(data);
        None
    }

    /// Bytes of records in the open chunk.
    pub fn size(&self) -> u64 {
        self.size
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// Writes the Chunk record and its Message Index records with one vectored write (`pos`
    /// is the file offset of `w`), hands the large buffers to `recycle`, and empties the
    /// builder. Returns the chunk's index entry and the bytes written.
    pub fn finish<W: Write>(
        &mut self,
        w: &mut W,
        pos: u64,
        recycle: &mut dyn FnMut(Vec<u8>),
    ) -> io::Result<(ChunkIndex, u64)> {
        let start = pos;
        let (t0, t1) = self.bounds.unwrap_or((0, 0));
        let chunk_length = encode::CHUNK_HEADER_LEN as u64 + self.size;
        let chunk_end = start + chunk_length;
        let mut message_index_offsets = BTreeMap::new();
        self.tail.clear();
        for (channel, entries) in &self.index {
            message_index_offsets.insert(*channel, chunk_end + self.tail.len() as u64);
            let mut r = Rec::begin(&mut self.tail, op::MESSAGE_INDEX).u16(*channel).u32((entries.len() * 16) as u32);
            for (t, off) in entries {
                r = r.u64(*t).u64(*off);
            }
            r.end();
        }
        let header = encode::chunk_header(t0, t1, self.size, self.crc.clone().finalize());
        self.write_pieces(w, &header)?;
        let appended = chunk_length + self.tail.len() as u64;
        let index = ChunkIndex {
            message_start_time: t0,
            message_end_time: t1,
            chunk_start_offset: start,
            chunk_length,
            message_index_offsets,
            message_index_length: self.tail.len() as u64,
            compression: String::new(),
            compressed_size: self.size,
            uncompressed_size: self.size,
        };
        self.release(recycle);
        self.crc = crc32fast::Hasher::new();
        self.size = 0;
        self.bounds = None;
        self.index.clear();
        Ok((index, appended))
    }

    /// One vectored write: the chunk header, the records, the message indexes.
    fn write_pieces<W: Write>(&self, w: &mut W, header: &[u8]) -> io::Result<()> {
        let mut slices = Vec::with_capacity(self.pieces.len() + 3);
        slices.push(IoSlice::new(header));
        let mut from = 0;
        for p in &self.pieces {
            match *p {
                Piece::Inline(to) => {
                    if to > from {
                        slices.push(IoSlice::new(&self.inline[from..to]));
                    }
                    from = to;
                }
                Piece::Large(i) => slices.push(IoSlice::new(&self.large[i])),
            }
        }
        if self.inline.len() > from {
            slices.push(IoSlice::new(&self.inline[from..]));
        }
        slices.push(IoSlice::new(&self.tail));
        write_all_vectored(w, &mut slices)
    }

    /// Forgets the written records, handing the large buffers to `recycle`.
    fn release(&mut self, recycle: &mut dyn FnMut(Vec<u8>)) {
        self.inline.clear();
        self.pieces.clear();
        for b in self.large.drain(..) {
            recycle(b);
        }
    }
}

/// `Write::write_all_vectored` (unstable in std): retries short writes and interruptions.
fn write_all_vectored<W: Write>(w: &mut W, mut bufs: &mut [IoSlice<'_>]) -> io::Result<()> {
    IoSlice::advance_slices(&mut bufs, 0);
    while !bufs.is_empty() {
        match w.write_vectored(bufs) {
            Ok(0) => return Err(io::ErrorKind::WriteZero.into()),
            Ok(n) => IoSlice::advance_slices(&mut bufs, n),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}
