//! The identity of the dictionary this crate was built with (`dictionary/dsr.toml`, the
//! single machine-readable source of the messages, commands, faults, channels and keys:
//! docs/PROTOCOL.md, section 16).

use crate::frame::CRC32C;

/// The dictionary file, exactly as committed (LF line endings: `.gitattributes`).
pub const DICTIONARY: &[u8] = include_bytes!("../../dictionary/dsr.toml");

/// CRC-32C of the dictionary file's bytes, computed at build time. Carried in Hello and
/// HelloAck: a peer built with another dictionary is refused (PROTOCOL.md, section 7.1). The
/// file's bytes are its canonical form (the dictionary's tests keep it free of CR, tabs
/// and trailing blanks), so any tool recomputes the hash from the file alone.
pub const DICTIONARY_HASH: u32 = CRC32C.checksum(DICTIONARY);
