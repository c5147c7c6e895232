//! CDR encoding as ROS 2 puts it on the wire: a 4-byte encapsulation header, then the body.

use super::RosMessage;

/// Encapsulation header for little-endian plain CDR, what every ROS 2 (Fast DDS, Cyclone)
/// publisher on x86 and ARM writes.
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
const CDR_BE: [u8; 4] = [0x00, 0x00, 0x00, 0x00];

/// Why bytes could not be decoded as the expected message: the link and episode files are
/// input from outside, so this is an error to count, never a panic.
#[derive(Debug, thiserror::Error)]
pub enum MsgError {
    #[error("{type_name}: {len} bytes is too short for a CDR message")]
    TooShort { type_name: &'static str, len: usize },
    #[error("{type_name}: unsupported CDR encapsulation {header:02x?} (plain CDR LE/BE only)")]
    Encapsulation { type_name: &'static str, header: [u8; 2] },
    #[error("{type_name}: malformed CDR: {reason}")]
    Malformed { type_name: &'static str, reason: String },
    #[error("{type_name}: cannot encode: {reason}")]
    Encode { type_name: &'static str, reason: String },
}

/// Encodes a message with its encapsulation header.
pub fn encode<T: RosMessage>(msg: &T) -> Result<Vec<u8>, MsgError> {
    let mut out = Vec::with_capacity(64);
    encode_into(msg, &mut out)?;
    Ok(out)
}

/// Encodes into a reused buffer (cleared first), for the 30 Hz paths that should not allocate.
pub fn encode_into<T: RosMessage>(msg: &T, out: &mut Vec<u8>) -> Result<(), MsgError> {
    out.clear();
    out.extend_from_slice(&CDR_LE);
    // Alignment in CDR counts from the end of the header, so the body is encoded on its own.
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut *out, msg)
        .map_err(|e| MsgError::Encode { type_name: T::DEF.name, reason: e.to_string() })
}

/// Decodes a message, checking its encapsulation header.
pub fn decode<T: RosMessage>(bytes: &[u8]) -> Result<T, MsgError> {
    let type_name = T::DEF.name;
    if bytes.len() < 4 {
        return Err(MsgError::TooShort { type_name, len: bytes.len() });
    }
    let (header, body) = bytes.split_at(4);
    let malformed = |e: cdr_encoding::Error| MsgError::Malformed { type_name, reason: e.to_string() };
    let (msg, _) = if header[..2] == CDR_LE[..2] {
        cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body).map_err(malformed)?
    } else if header[..2] == CDR_BE[..2] {
        cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body).map_err(malformed)?
    } else {
        return Err(MsgError::Encapsulation { type_name, header: [header[0], header[1]] });
    };
    Ok(msg)
}
