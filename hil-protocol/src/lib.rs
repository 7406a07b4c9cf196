//! Framed serial protocol between the host simulator and the flight controller.
//!
//! `no_std`, no heap, fixed-size buffers, no panics on any input. The
//! interface control document is `docs/PROTOCOL.md`.
//!
//! * [`frame`]: header, CRC-32C, COBS framing; [`encode_frame`], [`Encoder`].
//! * [`message`]: the [`Message`] enum and payload layouts.
//! * [`decoder`]: the streaming [`Decoder`] and its [`Counters`].
//! * [`capture`]: the capture-file format for link recordings.
//! * [`budget`]: UART link budget constants.
//! * [`dictionary`]: the hash of the dictionary (`dictionary/dsr.toml`) carried in Hello.
//!
//! ```
//! use hil_protocol::{Decoder, Encoder, Message, Mode, MAX_WIRE_FRAME_LEN};
//!
//! let mut tx = Encoder::new();
//! let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
//! let n = tx.encode(&Message::ModeCommand(Mode::Enable), &mut buf).unwrap();
//!
//! let mut rx = Decoder::new();
//! let frames: Vec<_> = rx.push(&buf[..n]).collect();
//! assert_eq!(frames.len(), 1);
//! assert_eq!(frames[0].as_ref().unwrap().message, Message::ModeCommand(Mode::Enable));
//! assert_eq!(rx.counters().frames_ok, 1);
//! ```
#![no_std]

pub mod budget;
pub mod capture;
pub mod cobs;
pub mod decoder;
pub mod dictionary;
mod error;
pub mod frame;
pub mod message;
mod wire;

pub use decoder::{Counters, Decoder, Frame, Frames, SeqCheck};
pub use dictionary::DICTIONARY_HASH;
pub use error::{DecodeError, EncodeError};
pub use frame::{
    crc32c, decode_frame, encode_frame, wire_len, Encoder, Header, MAX_WIRE_FRAME_LEN,
    PROTOCOL_VERSION,
};
pub use message::{
    ActuatorCommand, ConfigAck, ConfigCommit, ConfigEntry, ConfigSetBatch, Event, FlightFrame,
    Heartbeat, Hello, Housekeeping, Message, MessageType, Mode, Nack, NackReason, Navigation, Role,
    SensorFrame, Telemetry, WireFloat, MAX_PAYLOAD_LEN,
};
