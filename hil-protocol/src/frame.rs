//! Frame layer: header, CRC-32C trailer and COBS framing with 0x00 delimiters.
//!
//! ```text
//! wire:  COBS( header[6] | payload[n] | crc32c[4] ) 0x00
//! header: version u8 | type u8 | seq u16 | payload_len u16   (little-endian)
//! ```

use crate::wire::{Reader, Writer};
use crate::{DecodeError, EncodeError, Message, MessageType, MAX_PAYLOAD_LEN};
use crc::{Crc, CRC_32_ISCSI};

/// Protocol version carried in every header. 2: the dictionary hash in Hello/HelloAck and
/// the mode codes of the dictionary (0 Enable ... 3 Safe, as in the C header). 3: the
/// controller's Housekeeping and Event messages (0x51, 0x52). 4: the flight sensor frame
/// (0x32, 0x33) and the navigation's estimate (0x53).
pub const PROTOCOL_VERSION: u8 = 4;
/// Frame delimiter; COBS guarantees it never occurs inside a frame.
pub const DELIMITER: u8 = 0x00;
/// Header length.
pub const HEADER_LEN: usize = 6;
/// CRC trailer length.
pub const CRC_LEN: usize = 4;
/// Header + CRC.
pub const FRAME_OVERHEAD: usize = HEADER_LEN + CRC_LEN;
/// Largest frame before COBS (header + largest payload + CRC).
pub const MAX_RAW_FRAME_LEN: usize = FRAME_OVERHEAD + MAX_PAYLOAD_LEN;
/// Largest frame on the wire, COBS overhead and delimiter included.
pub const MAX_WIRE_FRAME_LEN: usize = wire_len(MAX_PAYLOAD_LEN);

// COBS adds exactly one byte to any frame of at most 254 bytes, so every
// message type has a fixed wire length; `wire_len` relies on it.
const _: () = assert!(MAX_RAW_FRAME_LEN <= 254);

/// Bytes on the wire for a payload of `payload_len` bytes: header, payload,
/// CRC, one COBS overhead byte and the delimiter. Exact for every frame of
/// this protocol (raw frames never exceed 254 bytes).
pub const fn wire_len(payload_len: usize) -> usize {
    crate::cobs::max_encoded_len(FRAME_OVERHEAD + payload_len)
}

/// CRC-32C (Castagnoli): poly 0x1EDC6F41, init 0xFFFFFFFF, refin/refout true,
/// xorout 0xFFFFFFFF, check 0xE3069283.
pub const CRC32C: Crc<u32> = Crc::<u32>::new(&CRC_32_ISCSI);

/// CRC-32C of `bytes`.
pub fn crc32c(bytes: &[u8]) -> u32 {
    CRC32C.checksum(bytes)
}

/// Frame header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Header {
    /// Protocol version of the sender.
    pub version: u8,
    /// Raw type byte (see [`MessageType`]).
    pub msg_type: u8,
    /// Per-direction sequence counter, wrapping.
    pub seq: u16,
    /// Payload length in bytes.
    pub payload_len: u16,
}

impl Header {
    fn parse(bytes: [u8; HEADER_LEN]) -> Self {
        let [version, msg_type, s0, s1, l0, l1] = bytes;
        Self {
            version,
            msg_type,
            seq: u16::from_le_bytes([s0, s1]),
            payload_len: u16::from_le_bytes([l0, l1]),
        }
    }
}

/// Encodes `msg` as a complete wire frame (COBS + trailing delimiter) with
/// sequence number `seq` into `out`; returns the bytes written.
pub fn encode_frame(msg: &Message, seq: u16, out: &mut [u8]) -> Result<usize, EncodeError> {
    let payload_len = msg.payload_len();
    let needed = wire_len(payload_len);
    if out.len() < needed {
        return Err(EncodeError::BufferTooSmall { needed });
    }
    let mut raw = [0u8; MAX_RAW_FRAME_LEN];
    let (head, rest) = raw.split_at_mut(HEADER_LEN);
    let n = msg.encode_payload(rest)?;
    // n <= MAX_PAYLOAD_LEN < u16::MAX.
    let len16 = u16::try_from(n).map_err(|_| EncodeError::BufferTooSmall { needed })?;
    let mut w = Writer::new(head);
    let header_ok = w
        .u8(PROTOCOL_VERSION)
        .and_then(|()| w.u8(msg.msg_type() as u8))
        .and_then(|()| w.u16(seq))
        .and_then(|()| w.u16(len16));
    header_ok.map_err(|_| EncodeError::BufferTooSmall { needed })?;
    let body_len = HEADER_LEN + n;
    let body = raw
        .get(..body_len)
        .ok_or(EncodeError::BufferTooSmall { needed })?;
    let crc = crc32c(body).to_le_bytes();
    raw.get_mut(body_len..body_len + CRC_LEN)
        .ok_or(EncodeError::BufferTooSmall { needed })?
        .copy_from_slice(&crc);
    let frame = raw
        .get(..body_len + CRC_LEN)
        .ok_or(EncodeError::BufferTooSmall { needed })?;
    crate::cobs::encode(frame, out).ok_or(EncodeError::BufferTooSmall { needed })
}

/// Decodes one frame given its COBS bytes *without* the delimiter. The
/// buffer is used as scratch (decoded in place).
///
/// Checks, in order: COBS, minimum length, CRC, header length field, protocol
/// version (not for Hello/HelloAck), type, payload length, field values.
pub fn decode_frame(encoded: &mut [u8]) -> Result<(Header, Message), DecodeError> {
    let n = crate::cobs::decode_in_place(encoded).map_err(|_| DecodeError::Cobs)?;
    let raw = encoded.get(..n).ok_or(DecodeError::Cobs)?;
    if n < FRAME_OVERHEAD {
        return Err(DecodeError::TooShort { len: n });
    }
    let (body, trailer) = raw.split_at(n - CRC_LEN);
    let received = u32::from_le_bytes(
        Reader::new(trailer)
            .array()
            .map_err(|_| DecodeError::TooShort { len: n })?,
    );
    let computed = crc32c(body);
    if received != computed {
        return Err(DecodeError::Crc { received, computed });
    }
    let (head, payload) = body.split_at(HEADER_LEN);
    let header = Header::parse(
        Reader::new(head)
            .array()
            .map_err(|_| DecodeError::TooShort { len: n })?,
    );
    if usize::from(header.payload_len) != payload.len() {
        return Err(DecodeError::LengthMismatch {
            header: header.payload_len,
            actual: payload.len(),
        });
    }
    let ty = MessageType::from_u8(header.msg_type);
    let handshake = ty.is_some_and(MessageType::is_handshake);
    if header.version != PROTOCOL_VERSION && !handshake {
        return Err(DecodeError::VersionMismatch {
            received: header.version,
        });
    }
    let ty = ty.ok_or(DecodeError::UnknownType(header.msg_type))?;
    let msg = Message::decode_payload(ty, payload)?;
    Ok((header, msg))
}

/// Sending side of one direction: owns the wrapping sequence counter.
#[derive(Clone, Debug, Default)]
pub struct Encoder {
    next_seq: u16,
}

impl Encoder {
    /// An encoder whose first frame has sequence number 0.
    pub const fn new() -> Self {
        Self { next_seq: 0 }
    }

    /// Sequence number the next frame will carry.
    pub const fn next_seq(&self) -> u16 {
        self.next_seq
    }

    /// Encodes `msg` into `out` (see [`encode_frame`]); the sequence counter
    /// advances only when a frame was produced.
    pub fn encode(&mut self, msg: &Message, out: &mut [u8]) -> Result<usize, EncodeError> {
        let n = encode_frame(msg, self.next_seq, out)?;
        self.next_seq = self.next_seq.wrapping_add(1);
        Ok(n)
    }
}
