//! Streaming decoder: bytes in, frames or typed errors out.

use crate::frame::{decode_frame, Header, DELIMITER, MAX_WIRE_FRAME_LEN, PROTOCOL_VERSION};
use crate::{DecodeError, Message};

/// COBS bytes of the largest frame, delimiter excluded.
const BUF_LEN: usize = MAX_WIRE_FRAME_LEN - 1;

/// Receive counters, one per outcome. All saturate instead of wrapping, so a
/// non-zero value is never lost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Counters {
    /// Frames delivered (including Hello/HelloAck with a foreign version).
    pub frames_ok: u32,
    /// Rejected: invalid COBS.
    pub cobs_errors: u32,
    /// Rejected: no delimiter within the largest frame length.
    pub overlong: u32,
    /// Rejected: shorter than header + CRC.
    pub too_short: u32,
    /// Rejected: CRC mismatch.
    pub crc_errors: u32,
    /// Rejected: header length field disagrees with the frame.
    pub length_mismatch: u32,
    /// Rejected: header version differs from [`PROTOCOL_VERSION`] (any type
    /// but Hello/HelloAck).
    pub version_mismatch: u32,
    /// Hello/HelloAck whose header version differs from [`PROTOCOL_VERSION`]:
    /// counted here *and* delivered, so the application can answer
    /// `Nack(VersionMismatch)`. Also counted in `frames_ok`.
    pub handshake_version_mismatch: u32,
    /// Rejected: unknown message type.
    pub unknown_type: u32,
    /// Rejected: payload length invalid for the type.
    pub bad_length: u32,
    /// Rejected: enumerated field out of range.
    pub invalid_field: u32,
    /// Delivered frames whose sequence number skipped ahead or went back.
    pub seq_gaps: u32,
    /// Delivered frames repeating the previous sequence number.
    pub seq_duplicates: u32,
}

impl Counters {
    /// Frames rejected for any reason (sequence events excluded: those frames
    /// were delivered).
    pub fn rejected(&self) -> u32 {
        [
            self.cobs_errors,
            self.overlong,
            self.too_short,
            self.crc_errors,
            self.length_mismatch,
            self.unknown_type,
            self.bad_length,
            self.invalid_field,
            self.version_mismatch,
        ]
        .iter()
        .fold(0, |a: u32, &b| a.saturating_add(b))
    }

    fn count(&mut self, e: &DecodeError) {
        let c = match e {
            DecodeError::Cobs => &mut self.cobs_errors,
            DecodeError::Overlong => &mut self.overlong,
            DecodeError::TooShort { .. } => &mut self.too_short,
            DecodeError::Crc { .. } => &mut self.crc_errors,
            DecodeError::LengthMismatch { .. } => &mut self.length_mismatch,
            DecodeError::VersionMismatch { .. } => &mut self.version_mismatch,
            DecodeError::UnknownType(_) => &mut self.unknown_type,
            DecodeError::BadLength { .. } => &mut self.bad_length,
            DecodeError::InvalidField { .. } => &mut self.invalid_field,
        };
        *c = c.saturating_add(1);
    }
}

/// How a delivered frame's sequence number relates to the previous one.
/// Informational only: no frame is rejected for its sequence number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SeqCheck {
    /// First frame since start/reset, or a Hello/HelloAck (which restart the
    /// peer's numbering): the new baseline.
    First,
    /// Previous + 1 (wrapping).
    InOrder,
    /// Same number as the previous frame.
    Duplicate,
    /// Anything else; `expected` is what previous + 1 would have been.
    Gap {
        /// Previous sequence number + 1.
        expected: u16,
    },
}

/// A delivered frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The header as received.
    pub header: Header,
    /// The decoded message.
    pub message: Message,
    /// Sequence check result (already counted).
    pub seq: SeqCheck,
}

/// Streaming decoder for one receive direction.
///
/// Memory is one buffer of the largest wire frame. Garbage is discarded up to
/// the next 0x00; empty frames (consecutive delimiters) are ignored without
/// counting, so a sender may prefix frames with 0x00 to flush the receiver.
#[derive(Clone, Debug)]
pub struct Decoder {
    buf: [u8; BUF_LEN],
    len: usize,
    /// Bytes were dropped since the last delimiter: the frame is overlong.
    overflowed: bool,
    last_seq: Option<u16>,
    counters: Counters,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// An empty decoder with zeroed counters.
    pub const fn new() -> Self {
        Self {
            buf: [0; BUF_LEN],
            len: 0,
            overflowed: false,
            last_seq: None,
            counters: Counters {
                frames_ok: 0,
                cobs_errors: 0,
                overlong: 0,
                too_short: 0,
                crc_errors: 0,
                length_mismatch: 0,
                version_mismatch: 0,
                handshake_version_mismatch: 0,
                unknown_type: 0,
                bad_length: 0,
                invalid_field: 0,
                seq_gaps: 0,
                seq_duplicates: 0,
            },
        }
    }

    /// Counters since construction.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Drops any partial frame and forgets the last sequence number; counters are kept.
    pub fn reset(&mut self) {
        self.len = 0;
        self.overflowed = false;
        self.last_seq = None;
    }

    /// Feeds one byte; returns the outcome when it completed a frame.
    pub fn feed(&mut self, byte: u8) -> Option<Result<Frame, DecodeError>> {
        if byte != DELIMITER {
            match self.buf.get_mut(self.len) {
                Some(slot) => {
                    *slot = byte;
                    self.len += 1;
                }
                None => self.overflowed = true,
            }
            return None;
        }
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.overflowed) {
            return Some(self.reject(DecodeError::Overlong));
        }
        if len == 0 {
            return None;
        }
        let encoded = self.buf.get_mut(..len)?;
        Some(match decode_frame(encoded) {
            Ok((header, message)) => Ok(self.accept(header, message)),
            Err(e) => self.reject(e),
        })
    }

    /// Feeds a chunk; the iterator yields the outcome of every frame completed
    /// by it. Bytes not consumed when the iterator is dropped are not fed.
    pub fn push<'d, 'b>(&'d mut self, bytes: &'b [u8]) -> Frames<'d, 'b> {
        Frames {
            decoder: self,
            rest: bytes.iter(),
        }
    }

    fn reject(&mut self, e: DecodeError) -> Result<Frame, DecodeError> {
        self.counters.count(&e);
        Err(e)
    }

    fn accept(&mut self, header: Header, message: Message) -> Frame {
        let c = &mut self.counters;
        c.frames_ok = c.frames_ok.saturating_add(1);
        let handshake = message.msg_type().is_handshake();
        if header.version != PROTOCOL_VERSION {
            // Only handshakes get here with a foreign version (decode_frame).
            c.handshake_version_mismatch = c.handshake_version_mismatch.saturating_add(1);
        }
        let seq = match self.last_seq {
            _ if handshake => SeqCheck::First,
            None => SeqCheck::First,
            Some(last) if header.seq == last.wrapping_add(1) => SeqCheck::InOrder,
            Some(last) if header.seq == last => {
                c.seq_duplicates = c.seq_duplicates.saturating_add(1);
                SeqCheck::Duplicate
            }
            Some(last) => {
                c.seq_gaps = c.seq_gaps.saturating_add(1);
                SeqCheck::Gap {
                    expected: last.wrapping_add(1),
                }
            }
        };
        self.last_seq = Some(header.seq);
        Frame {
            header,
            message,
            seq,
        }
    }
}

/// Iterator returned by [`Decoder::push`].
#[derive(Debug)]
pub struct Frames<'d, 'b> {
    decoder: &'d mut Decoder,
    rest: core::slice::Iter<'b, u8>,
}

impl Iterator for Frames<'_, '_> {
    type Item = Result<Frame, DecodeError>;

    fn next(&mut self) -> Option<Self::Item> {
        for &b in self.rest.by_ref() {
            if let Some(outcome) = self.decoder.feed(b) {
                return Some(outcome);
            }
        }
        None
    }
}
