//! Error types of the encoders and decoders.

use crate::MessageType;

/// Why a message could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The output buffer is shorter than `needed` bytes.
    BufferTooSmall {
        /// Bytes the encoding needs.
        needed: usize,
    },
    /// A ConfigSetBatch must carry at least one entry.
    EmptyBatch,
}

/// Why a received frame was rejected. Each variant has a counter in
/// [`Counters`](crate::Counters).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The bytes between two delimiters are not valid COBS.
    Cobs,
    /// More bytes than the largest frame arrived before a delimiter; they were
    /// discarded up to the next delimiter.
    Overlong,
    /// The decoded frame is shorter than header + CRC.
    TooShort {
        /// Decoded length.
        len: usize,
    },
    /// CRC-32C over header and payload does not match the trailer.
    Crc {
        /// CRC carried by the frame.
        received: u32,
        /// CRC computed over the received bytes.
        computed: u32,
    },
    /// The header's payload length differs from the bytes present.
    LengthMismatch {
        /// Length field of the header.
        header: u16,
        /// Payload bytes actually present.
        actual: usize,
    },
    /// Header protocol version differs from [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION)
    /// (reported for every type except Hello/HelloAck, which are delivered).
    VersionMismatch {
        /// Version byte of the header.
        received: u8,
    },
    /// Header type byte is not a [`MessageType`].
    UnknownType(u8),
    /// Payload length is not valid for the type.
    BadLength {
        /// Type of the frame.
        msg_type: MessageType,
        /// Payload length.
        len: usize,
    },
    /// An enumerated field (role, mode, reason, batch count) holds an undefined value.
    InvalidField {
        /// Type of the frame.
        msg_type: MessageType,
    },
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BufferTooSmall { needed } => {
                write!(f, "output buffer too small, need {needed} bytes")
            }
            Self::EmptyBatch => f.write_str("empty ConfigSetBatch"),
        }
    }
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Cobs => f.write_str("invalid COBS encoding"),
            Self::Overlong => f.write_str("frame longer than the largest message"),
            Self::TooShort { len } => {
                write!(f, "frame of {len} bytes is shorter than header + CRC")
            }
            Self::Crc { received, computed } => {
                write!(
                    f,
                    "CRC mismatch: received {received:#010x}, computed {computed:#010x}"
                )
            }
            Self::LengthMismatch { header, actual } => {
                write!(f, "header length {header} but {actual} payload bytes")
            }
            Self::VersionMismatch { received } => write!(f, "protocol version {received}"),
            Self::UnknownType(t) => write!(f, "unknown message type {t:#04x}"),
            Self::BadLength { msg_type, len } => write!(f, "bad length {len} for {msg_type:?}"),
            Self::InvalidField { msg_type } => write!(f, "invalid field value in {msg_type:?}"),
        }
    }
}

impl core::error::Error for EncodeError {}
impl core::error::Error for DecodeError {}
