//! Capture files of raw link traffic (`--record-link FILE`).
//!
//! ```text
//! file   := file_header record*
//! file_header (16 B) := magic "HIL-CAP\n" | format_version u16 | protocol_version u8
//!                        | reserved u8 (0) | link_baud u32 (0 = not a UART)
//! record := timestamp_ns u64 | direction u8 | reserved u8 (0) | len u16 | data[len]
//! ```
//! Little-endian. `data` is the link bytes exactly as sent or received (COBS
//! frames with delimiters, possibly split across records), so a capture can be
//! replayed through a [`Decoder`](crate::Decoder), garbage included.
//! Codecs work on slices; a `std` reader reads [`RECORD_HEADER_LEN`] bytes,
//! parses a [`RecordHeader`], then reads `len` bytes.

use crate::wire::{Reader, Writer};

/// First 8 bytes of every capture file.
pub const CAPTURE_MAGIC: [u8; 8] = *b"HIL-CAP\n";
/// Version of the capture format described here.
pub const CAPTURE_FORMAT_VERSION: u16 = 1;
/// Length of [`FileHeader`] on disk.
pub const FILE_HEADER_LEN: usize = 16;
/// Length of [`RecordHeader`] on disk.
pub const RECORD_HEADER_LEN: usize = 12;
/// Most data bytes in one record.
pub const MAX_RECORD_DATA: usize = u16::MAX as usize;

/// Errors of the capture codecs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaptureError {
    /// Output buffer shorter than `needed`.
    BufferTooSmall {
        /// Bytes required.
        needed: usize,
    },
    /// Input ends inside a header or record; `needed` bytes would complete it.
    Truncated {
        /// Bytes required from the start of the given slice.
        needed: usize,
    },
    /// Not a capture file.
    BadMagic,
    /// Capture format version this crate does not read.
    UnsupportedVersion(u16),
    /// Direction byte is neither 0 nor 1.
    BadDirection(u8),
    /// Record data longer than [`MAX_RECORD_DATA`].
    TooLong(usize),
}

impl core::fmt::Display for CaptureError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BufferTooSmall { needed } => write!(f, "buffer too small, need {needed} bytes"),
            Self::Truncated { needed } => write!(f, "truncated, need {needed} bytes"),
            Self::BadMagic => f.write_str("not a HIL capture file"),
            Self::UnsupportedVersion(v) => write!(f, "unsupported capture format version {v}"),
            Self::BadDirection(d) => write!(f, "bad direction byte {d}"),
            Self::TooLong(n) => write!(f, "record of {n} bytes exceeds {MAX_RECORD_DATA}"),
        }
    }
}

impl core::error::Error for CaptureError {}

/// Capture file header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FileHeader {
    /// [`PROTOCOL_VERSION`](crate::PROTOCOL_VERSION) of the recording side.
    pub protocol_version: u8,
    /// UART line rate (bit/s), 0 for pipe/TCP links.
    pub link_baud: u32,
}

impl FileHeader {
    /// Writes the 16-byte header; returns [`FILE_HEADER_LEN`].
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, CaptureError> {
        let err = |_| CaptureError::BufferTooSmall {
            needed: FILE_HEADER_LEN,
        };
        let mut w = Writer::new(out);
        w.bytes(&CAPTURE_MAGIC).map_err(err)?;
        w.u16(CAPTURE_FORMAT_VERSION).map_err(err)?;
        w.u8(self.protocol_version).map_err(err)?;
        w.u8(0).map_err(err)?;
        w.u32(self.link_baud).map_err(err)?;
        Ok(w.len())
    }

    /// Parses the header at the start of `bytes`; the records follow at
    /// offset [`FILE_HEADER_LEN`].
    pub fn decode(bytes: &[u8]) -> Result<Self, CaptureError> {
        let err = |_| CaptureError::Truncated {
            needed: FILE_HEADER_LEN,
        };
        let mut r = Reader::new(bytes);
        let magic: [u8; 8] = r.array().map_err(err)?;
        if magic != CAPTURE_MAGIC {
            return Err(CaptureError::BadMagic);
        }
        let version = r.u16().map_err(err)?;
        if version != CAPTURE_FORMAT_VERSION {
            return Err(CaptureError::UnsupportedVersion(version));
        }
        let protocol_version = r.u8().map_err(err)?;
        let _reserved = r.u8().map_err(err)?;
        let link_baud = r.u32().map_err(err)?;
        Ok(Self {
            protocol_version,
            link_baud,
        })
    }
}

/// Which way the recorded bytes travelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Direction {
    /// Host simulator to controller.
    HostToController = 0,
    /// Controller to host simulator.
    ControllerToHost = 1,
}

/// Fixed part of a record.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RecordHeader {
    /// Time the bytes were seen, ns since an arbitrary epoch (monotonic clock).
    pub timestamp_ns: u64,
    /// Which way they travelled.
    pub direction: Direction,
    /// Data bytes following the header.
    pub len: u16,
}

impl RecordHeader {
    /// Writes the 12-byte record header.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, CaptureError> {
        let err = |_| CaptureError::BufferTooSmall {
            needed: RECORD_HEADER_LEN,
        };
        let mut w = Writer::new(out);
        w.u64(self.timestamp_ns).map_err(err)?;
        w.u8(self.direction as u8).map_err(err)?;
        w.u8(0).map_err(err)?;
        w.u16(self.len).map_err(err)?;
        Ok(w.len())
    }

    /// Parses a record header from the start of `bytes`.
    pub fn decode(bytes: &[u8]) -> Result<Self, CaptureError> {
        let err = |_| CaptureError::Truncated {
            needed: RECORD_HEADER_LEN,
        };
        let mut r = Reader::new(bytes);
        let timestamp_ns = r.u64().map_err(err)?;
        let direction = match r.u8().map_err(err)? {
            0 => Direction::HostToController,
            1 => Direction::ControllerToHost,
            d => return Err(CaptureError::BadDirection(d)),
        };
        let _reserved = r.u8().map_err(err)?;
        let len = r.u16().map_err(err)?;
        Ok(Self {
            timestamp_ns,
            direction,
            len,
        })
    }
}

/// One capture record: a chunk of link bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Record<'a> {
    /// Time the bytes were seen (ns).
    pub timestamp_ns: u64,
    /// Which way they travelled.
    pub direction: Direction,
    /// The bytes, at most [`MAX_RECORD_DATA`].
    pub data: &'a [u8],
}

impl<'a> Record<'a> {
    /// Bytes this record takes on disk.
    pub fn encoded_len(&self) -> usize {
        RECORD_HEADER_LEN.saturating_add(self.data.len())
    }

    /// Writes header and data into `out`; returns the bytes written.
    pub fn encode(&self, out: &mut [u8]) -> Result<usize, CaptureError> {
        let len =
            u16::try_from(self.data.len()).map_err(|_| CaptureError::TooLong(self.data.len()))?;
        let needed = self.encoded_len();
        if out.len() < needed {
            return Err(CaptureError::BufferTooSmall { needed });
        }
        let header = RecordHeader {
            timestamp_ns: self.timestamp_ns,
            direction: self.direction,
            len,
        };
        let (head, rest) = out.split_at_mut(RECORD_HEADER_LEN);
        header.encode(head)?;
        let mut w = Writer::new(rest);
        w.bytes(self.data)
            .map_err(|_| CaptureError::BufferTooSmall { needed })?;
        Ok(needed)
    }

    /// Parses the record at the start of `bytes`; returns it and the bytes consumed.
    pub fn decode(bytes: &'a [u8]) -> Result<(Self, usize), CaptureError> {
        let header = RecordHeader::decode(bytes)?;
        let total = RECORD_HEADER_LEN + usize::from(header.len);
        let data = bytes
            .get(RECORD_HEADER_LEN..total)
            .ok_or(CaptureError::Truncated { needed: total })?;
        Ok((
            Self {
                timestamp_ns: header.timestamp_ns,
                direction: header.direction,
                data,
            },
            total,
        ))
    }
}

/// Iterates over the records in `bytes` (the file content after the
/// [`FileHeader`]). Stops after the first error.
pub fn records(bytes: &[u8]) -> Records<'_> {
    Records { rest: bytes }
}

/// Iterator returned by [`records`].
#[derive(Clone, Debug)]
pub struct Records<'a> {
    rest: &'a [u8],
}

impl<'a> Iterator for Records<'a> {
    type Item = Result<Record<'a>, CaptureError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.rest.is_empty() {
            return None;
        }
        match Record::decode(self.rest) {
            Ok((record, used)) => {
                self.rest = self.rest.get(used..).unwrap_or_default();
                Some(Ok(record))
            }
            Err(e) => {
                self.rest = &[];
                Some(Err(e))
            }
        }
    }
}
