//! Little-endian encoding of the MCAP records [`crate::mcap_out`] writes (mcap.dev/spec):
//! each record is an opcode, a `u64` body length and the body. Records are built in a `Vec`
//! and handed to the file in large writes, so encoding never touches the disk.

use std::collections::BTreeMap;

pub(crate) use mcap::records::op;

/// Bytes of a Message record before its payload: opcode, length, channel id, sequence,
/// log time, publish time.
pub(crate) const MESSAGE_HEADER_LEN: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// Bytes of an uncompressed Chunk record before its records: opcode, length, start and end
/// time, uncompressed size, CRC, empty compression string, records length.
pub(crate) const CHUNK_HEADER_LEN: usize = 1 + 8 + 8 + 8 + 8 + 4 + 4 + 8;

/// One record being appended to `buf`; [`Rec::end`] fills in its length.
pub(crate) struct Rec<'a> {
    buf: &'a mut Vec<u8>,
    len_at: usize,
}

impl<'a> Rec<'a> {
    pub fn begin(buf: &'a mut Vec<u8>, opcode: u8) -> Self {
        buf.push(opcode);
        let len_at = buf.len();
        buf.extend_from_slice(&[0; 8]);
        Self { buf, len_at }
    }

    pub fn u8(self, v: u8) -> Self {
        self.buf.push(v);
        self
    }

    pub fn u16(self, v: u16) -> Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub fn u32(self, v: u32) -> Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    pub fn u64(self, v: u64) -> Self {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// A string or byte array with a `u32` length prefix.
    pub fn bytes32(self, v: &[u8]) -> Self {
        self.u32(len32(v.len())).raw(v)
    }

    pub fn str(self, v: &str) -> Self {
        self.bytes32(v.as_bytes())
    }

    /// Bytes without a length prefix.
    pub fn raw(self, v: &[u8]) -> Self {
        self.buf.extend_from_slice(v);
        self
    }

    /// A `map<string, string>`: `u32` byte length, then key/value pairs.
    pub fn str_map(self, m: &BTreeMap<String, String>) -> Self {
        let at = self.buf.len();
        let mut r = self.u32(0);
        for (k, v) in m {
            r = r.str(k).str(v);
        }
        r.patch_len32(at)
    }

    /// A `map<uint16, uint64>`: `u32` byte length, then pairs.
    pub fn map_u16_u64<'m>(self, pairs: impl IntoIterator<Item = (&'m u16, &'m u64)>) -> Self {
        let at = self.buf.len();
        let mut r = self.u32(0);
        for (k, v) in pairs {
            r = r.u16(*k).u64(*v);
        }
        r.patch_len32(at)
    }

    /// Bytes of this record's body so far.
    pub fn body_len(&self) -> usize {
        self.buf.len() - self.len_at - 8
    }

    /// This record's body so far (for records that end in a CRC of their fields).
    pub fn body(&self) -> &[u8] {
        &self.buf[self.len_at + 8..]
    }

    fn patch_len32(self, at: usize) -> Self {
        let n = len32(self.buf.len() - at - 4);
        self.buf[at..at + 4].copy_from_slice(&n.to_le_bytes());
        self
    }

    /// Writes the body length; returns the whole record's length (opcode and length included).
    pub fn end(self) -> u64 {
        let body = self.body_len() as u64;
        self.buf[self.len_at..self.len_at + 8].copy_from_slice(&body.to_le_bytes());
        body + 9
    }
}

/// Lengths inside our records (strings, schema texts, maps) are far below 4 GiB; a larger one
/// would be a bug upstream, and saturating keeps the writer from panicking on it.
fn len32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// The header of a Message record (everything but the payload).
pub(crate) fn message_header(h: &mcap::records::MessageHeader, data_len: usize) -> [u8; MESSAGE_HEADER_LEN] {
    let mut b = [0u8; MESSAGE_HEADER_LEN];
    b[0] = op::MESSAGE;
    b[1..9].copy_from_slice(&((MESSAGE_HEADER_LEN - 9 + data_len) as u64).to_le_bytes());
    b[9..11].copy_from_slice(&h.channel_id.to_le_bytes());
    b[11..15].copy_from_slice(&h.sequence.to_le_bytes());
    b[15..23].copy_from_slice(&h.log_time.to_le_bytes());
    b[23..31].copy_from_slice(&h.publish_time.to_le_bytes());
    b
}

/// The header of an uncompressed Chunk record whose records are `size` bytes with `crc`.
pub(crate) fn chunk_header(start: u64, end: u64, size: u64, crc: u32) -> [u8; CHUNK_HEADER_LEN] {
    let mut b = Vec::with_capacity(CHUNK_HEADER_LEN);
    let r = Rec::begin(&mut b, op::CHUNK).u64(start).u64(end).u64(size).u32(crc).str("").u64(size);
    // The length covers the records that follow the header, written separately.
    let body = r.body_len() as u64 + size;
    b[1..9].copy_from_slice(&body.to_le_bytes());
    let mut out = [0u8; CHUNK_HEADER_LEN];
    out.copy_from_slice(&b);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_have_their_length_filled_in() {
        let mut buf = Vec::new();
        let n = Rec::begin(&mut buf, op::HEADER).str("ros2").str("x").end();
        assert_eq!(n as usize, buf.len());
        assert_eq!(u64::from_le_bytes(buf[1..9].try_into().unwrap()), 4 + 4 + 4 + 1);
        match mcap::parse_record(op::HEADER, &buf[9..]).unwrap() {
            mcap::records::Record::Header(h) => assert_eq!((h.profile.as_str(), h.library.as_str()), ("ros2", "x")),
            r => panic!("{r:?}"),
        }
    }

    #[test]
    fn maps_parse_back() {
        let mut buf = Vec::new();
        let m: BTreeMap<String, String> = [("a".into(), "1".into()), ("bb".into(), "22".into())].into();
        Rec::begin(&mut buf, op::METADATA).str("meta").str_map(&m).end();
        match mcap::parse_record(op::METADATA, &buf[9..]).unwrap() {
            mcap::records::Record::Metadata(md) => {
                assert_eq!(md.name, "meta");
                assert_eq!(md.metadata, m);
            }
            r => panic!("{r:?}"),
        }
    }
}
