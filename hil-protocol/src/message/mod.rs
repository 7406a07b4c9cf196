//! Message types and the encoding of their payloads.
//!
//! Every payload has a fixed layout (little-endian, no padding) and, except for
//! [`ConfigSetBatch`], a fixed length. `docs/PROTOCOL.md` gives the byte offsets.

use crate::wire::{Overflow, Reader, Underflow, Writer};
use crate::{DecodeError, EncodeError};

mod flight;
mod float;
mod payload;
mod records;

pub use flight::{FlightFrame, Navigation, FRESH_MASK, NAVIGATION_LEN, NAV_FLAGS_MASK};
pub use float::WireFloat;
pub use payload::*;
pub use records::{Event, Housekeeping, EVENT_LEN, HOUSEKEEPING_LEN, MODE_MAX, SEVERITY_MAX};

/// Message type identifiers (header byte 1).
///
/// The two precisions of the periodic frames are distinct types, so a decoder
/// never has to guess the layout from the length.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum MessageType {
    /// Version handshake request.
    Hello = 0x01,
    /// Version handshake answer.
    HelloAck = 0x02,
    /// Set one configuration parameter.
    ConfigSet = 0x10,
    /// Set up to [`CONFIG_BATCH_MAX`] configuration parameters.
    ConfigSetBatch = 0x11,
    /// Apply the parameters set since the last commit.
    ConfigCommit = 0x12,
    /// Positive answer to a configuration message.
    ConfigAck = 0x13,
    /// Change the controller mode.
    ModeCommand = 0x20,
    /// Sensor frame, f32 fields (UART).
    SensorFrameF32 = 0x30,
    /// Sensor frame, f64 fields (pipe/TCP, bit-exact).
    SensorFrameF64 = 0x31,
    /// Flight sensor frame, f32 fields (UART; since version 4).
    FlightFrameF32 = 0x32,
    /// Flight sensor frame, f64 fields (pipe/TCP, bit-exact; since version 4).
    FlightFrameF64 = 0x33,
    /// Actuator command, f32 fields (UART).
    ActuatorCommandF32 = 0x40,
    /// Actuator command, f64 fields (pipe/TCP, bit-exact).
    ActuatorCommandF64 = 0x41,
    /// Decimated controller telemetry.
    Telemetry = 0x50,
    /// The controller's housekeeping record (since version 3).
    Housekeeping = 0x51,
    /// One controller event (since version 3).
    Event = 0x52,
    /// The navigation's estimate (since version 4).
    Navigation = 0x53,
    /// Liveness and error-counter snapshot.
    Heartbeat = 0x60,
    /// Negative answer with a reason code.
    Nack = 0x7F,
}

impl MessageType {
    /// Every defined type, in identifier order.
    pub const ALL: [MessageType; 19] = [
        Self::Hello,
        Self::HelloAck,
        Self::ConfigSet,
        Self::ConfigSetBatch,
        Self::ConfigCommit,
        Self::ConfigAck,
        Self::ModeCommand,
        Self::SensorFrameF32,
        Self::SensorFrameF64,
        Self::FlightFrameF32,
        Self::FlightFrameF64,
        Self::ActuatorCommandF32,
        Self::ActuatorCommandF64,
        Self::Telemetry,
        Self::Housekeeping,
        Self::Event,
        Self::Navigation,
        Self::Heartbeat,
        Self::Nack,
    ];

    /// Parses a header type byte.
    pub const fn from_u8(byte: u8) -> Option<Self> {
        Some(match byte {
            0x01 => Self::Hello,
            0x02 => Self::HelloAck,
            0x10 => Self::ConfigSet,
            0x11 => Self::ConfigSetBatch,
            0x12 => Self::ConfigCommit,
            0x13 => Self::ConfigAck,
            0x20 => Self::ModeCommand,
            0x30 => Self::SensorFrameF32,
            0x31 => Self::SensorFrameF64,
            0x32 => Self::FlightFrameF32,
            0x33 => Self::FlightFrameF64,
            0x40 => Self::ActuatorCommandF32,
            0x41 => Self::ActuatorCommandF64,
            0x50 => Self::Telemetry,
            0x51 => Self::Housekeeping,
            0x52 => Self::Event,
            0x53 => Self::Navigation,
            0x60 => Self::Heartbeat,
            0x7F => Self::Nack,
            _ => return None,
        })
    }

    /// Largest payload length of this type.
    pub const fn max_payload_len(self) -> usize {
        match self {
            Self::Hello | Self::HelloAck => HELLO_LEN,
            Self::ConfigSet => CONFIG_ENTRY_LEN,
            Self::ConfigSetBatch => config_batch_len(CONFIG_BATCH_MAX),
            Self::ConfigCommit => CONFIG_COMMIT_LEN,
            Self::ConfigAck => CONFIG_ACK_LEN,
            Self::ModeCommand => MODE_COMMAND_LEN,
            Self::SensorFrameF32 => SENSOR_F32_LEN,
            Self::SensorFrameF64 => SENSOR_F64_LEN,
            Self::FlightFrameF32 => FLIGHT_F32_LEN,
            Self::FlightFrameF64 => FLIGHT_F64_LEN,
            Self::ActuatorCommandF32 => ACTUATOR_F32_LEN,
            Self::ActuatorCommandF64 => ACTUATOR_F64_LEN,
            Self::Telemetry => TELEMETRY_LEN,
            Self::Housekeeping => HOUSEKEEPING_LEN,
            Self::Event => EVENT_LEN,
            Self::Navigation => NAVIGATION_LEN,
            Self::Heartbeat => HEARTBEAT_LEN,
            Self::Nack => NACK_LEN,
        }
    }

    /// Whether `len` is a valid payload length for this type.
    pub const fn accepts_len(self, len: usize) -> bool {
        match self {
            // 1 count byte + 1..=CONFIG_BATCH_MAX entries.
            Self::ConfigSetBatch => {
                len >= config_batch_len(1)
                    && len <= config_batch_len(CONFIG_BATCH_MAX)
                    && (len - 1).is_multiple_of(CONFIG_ENTRY_LEN)
            }
            // The frozen version-1 prefix alone (a peer of version 1), or with the hash.
            Self::Hello | Self::HelloAck => len == HELLO_V1_LEN || len == HELLO_LEN,
            _ => len == self.max_payload_len(),
        }
    }

    /// Hello and HelloAck keep their first [`HELLO_V1_LEN`] bytes in every protocol
    /// version, so they are delivered even when the header version differs (that is how a
    /// mismatch is detected and answered).
    pub const fn is_handshake(self) -> bool {
        matches!(self, Self::Hello | Self::HelloAck)
    }
}

/// Payload length of [`Hello`] / HelloAck.
pub const HELLO_LEN: usize = 14;
/// Payload length of a version-1 Hello / HelloAck: the prefix frozen across all versions
/// (without the dictionary hash).
pub const HELLO_V1_LEN: usize = 10;
/// Payload length of ConfigSet (one [`ConfigEntry`]).
pub const CONFIG_ENTRY_LEN: usize = 10;
/// Most entries in one [`ConfigSetBatch`].
pub const CONFIG_BATCH_MAX: usize = 16;
/// Payload length of [`ConfigCommit`].
pub const CONFIG_COMMIT_LEN: usize = 2;
/// Payload length of [`ConfigAck`].
pub const CONFIG_ACK_LEN: usize = 3;
/// Payload length of ModeCommand.
pub const MODE_COMMAND_LEN: usize = 1;
/// Payload length of SensorFrameF32.
pub const SENSOR_F32_LEN: usize = SensorFrame::<f32>::LEN;
/// Payload length of SensorFrameF64.
pub const SENSOR_F64_LEN: usize = SensorFrame::<f64>::LEN;
/// Payload length of FlightFrameF32.
pub const FLIGHT_F32_LEN: usize = FlightFrame::<f32>::LEN;
/// Payload length of FlightFrameF64.
pub const FLIGHT_F64_LEN: usize = FlightFrame::<f64>::LEN;
/// Payload length of ActuatorCommandF32.
pub const ACTUATOR_F32_LEN: usize = ActuatorCommand::<f32>::LEN;
/// Payload length of ActuatorCommandF64.
pub const ACTUATOR_F64_LEN: usize = ActuatorCommand::<f64>::LEN;
/// Payload length of [`Telemetry`].
pub const TELEMETRY_LEN: usize = 88;
/// Payload length of [`Heartbeat`].
pub const HEARTBEAT_LEN: usize = 20;
/// Payload length of [`Nack`].
pub const NACK_LEN: usize = 4;

/// Payload length of a [`ConfigSetBatch`] with `n` entries.
pub const fn config_batch_len(n: usize) -> usize {
    1 + n * CONFIG_ENTRY_LEN
}

/// Largest payload of any message type.
pub const MAX_PAYLOAD_LEN: usize = {
    let mut max = 0;
    let mut i = 0;
    while i < MessageType::ALL.len() {
        let len = MessageType::ALL[i].max_payload_len();
        if len > max {
            max = len;
        }
        i += 1;
    }
    max
};

/// Every message of the protocol.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// Handshake request.
    Hello(Hello),
    /// Handshake answer (same layout as Hello).
    HelloAck(Hello),
    /// Set one parameter.
    ConfigSet(ConfigEntry),
    /// Set several parameters.
    ConfigSetBatch(ConfigSetBatch),
    /// Apply parameters.
    ConfigCommit(ConfigCommit),
    /// Configuration accepted.
    ConfigAck(ConfigAck),
    /// Mode change.
    ModeCommand(Mode),
    /// Sensor frame, f32.
    SensorFrameF32(SensorFrame<f32>),
    /// Sensor frame, f64.
    SensorFrameF64(SensorFrame<f64>),
    /// Flight sensor frame, f32.
    FlightFrameF32(FlightFrame<f32>),
    /// Flight sensor frame, f64.
    FlightFrameF64(FlightFrame<f64>),
    /// Actuator command, f32.
    ActuatorCommandF32(ActuatorCommand<f32>),
    /// Actuator command, f64.
    ActuatorCommandF64(ActuatorCommand<f64>),
    /// Telemetry sample.
    Telemetry(Telemetry),
    /// Housekeeping record.
    Housekeeping(Housekeeping),
    /// One event.
    Event(Event),
    /// The navigation's estimate.
    Navigation(Navigation),
    /// Liveness.
    Heartbeat(Heartbeat),
    /// Refusal.
    Nack(Nack),
}

impl Message {
    /// The type identifier written in the header.
    pub fn msg_type(&self) -> MessageType {
        match self {
            Self::Hello(_) => MessageType::Hello,
            Self::HelloAck(_) => MessageType::HelloAck,
            Self::ConfigSet(_) => MessageType::ConfigSet,
            Self::ConfigSetBatch(_) => MessageType::ConfigSetBatch,
            Self::ConfigCommit(_) => MessageType::ConfigCommit,
            Self::ConfigAck(_) => MessageType::ConfigAck,
            Self::ModeCommand(_) => MessageType::ModeCommand,
            Self::SensorFrameF32(_) => MessageType::SensorFrameF32,
            Self::SensorFrameF64(_) => MessageType::SensorFrameF64,
            Self::FlightFrameF32(_) => MessageType::FlightFrameF32,
            Self::FlightFrameF64(_) => MessageType::FlightFrameF64,
            Self::ActuatorCommandF32(_) => MessageType::ActuatorCommandF32,
            Self::ActuatorCommandF64(_) => MessageType::ActuatorCommandF64,
            Self::Telemetry(_) => MessageType::Telemetry,
            Self::Housekeeping(_) => MessageType::Housekeeping,
            Self::Event(_) => MessageType::Event,
            Self::Navigation(_) => MessageType::Navigation,
            Self::Heartbeat(_) => MessageType::Heartbeat,
            Self::Nack(_) => MessageType::Nack,
        }
    }

    /// Payload length this message encodes to.
    pub fn payload_len(&self) -> usize {
        match self {
            Self::ConfigSetBatch(b) => config_batch_len(b.entries.len()),
            Self::Hello(h) | Self::HelloAck(h) if h.dictionary.is_none() => HELLO_V1_LEN,
            other => other.msg_type().max_payload_len(),
        }
    }

    /// Writes the payload (no header, no CRC) into `out` and returns its length.
    pub fn encode_payload(&self, out: &mut [u8]) -> Result<usize, EncodeError> {
        if let Self::ConfigSetBatch(b) = self {
            if b.entries.is_empty() {
                return Err(EncodeError::EmptyBatch);
            }
        }
        let mut w = Writer::new(out);
        self.put(&mut w)
            .map_err(|Overflow| EncodeError::BufferTooSmall {
                needed: self.payload_len(),
            })?;
        Ok(w.len())
    }

    fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        match self {
            Self::Hello(h) | Self::HelloAck(h) => {
                w.u8(h.protocol_version)?;
                w.u8(h.role as u8)?;
                w.u32(h.capabilities)?;
                w.u32(h.build_id)?;
                match h.dictionary {
                    Some(hash) => w.u32(hash),
                    None => Ok(()),
                }
            }
            Self::ConfigSet(e) => put_entry(w, e),
            Self::ConfigSetBatch(b) => {
                // The Vec capacity (16) fits in a u8.
                w.u8(b.entries.len() as u8)?;
                b.entries.iter().try_for_each(|e| put_entry(w, e))
            }
            Self::ConfigCommit(c) => w.u16(c.count),
            Self::ConfigAck(a) => {
                w.u8(a.ref_type)?;
                w.u16(a.ref_seq)
            }
            Self::ModeCommand(m) => w.u8(*m as u8),
            Self::SensorFrameF32(s) => s.put(w),
            Self::SensorFrameF64(s) => s.put(w),
            Self::FlightFrameF32(f) => f.put(w),
            Self::FlightFrameF64(f) => f.put(w),
            Self::ActuatorCommandF32(a) => a.put(w),
            Self::ActuatorCommandF64(a) => a.put(w),
            Self::Telemetry(t) => t.put(w),
            Self::Housekeeping(h) => h.put(w),
            Self::Event(e) => e.put(w),
            Self::Navigation(n) => n.put(w),
            Self::Heartbeat(h) => {
                w.u32(h.uptime_ms)?;
                w.u32(h.frames_ok)?;
                w.u32(h.frames_rejected)?;
                w.u32(h.seq_gaps)?;
                w.u32(h.seq_duplicates)
            }
            Self::Nack(n) => {
                w.u8(n.ref_type)?;
                w.u16(n.ref_seq)?;
                w.u8(n.reason as u8)
            }
        }
    }

    /// Parses a payload of type `ty`. The length must be valid for the type
    /// ([`DecodeError::BadLength`]) and enumerated fields must hold defined
    /// values ([`DecodeError::InvalidField`]).
    pub fn decode_payload(ty: MessageType, payload: &[u8]) -> Result<Self, DecodeError> {
        if !ty.accepts_len(payload.len()) {
            return Err(DecodeError::BadLength {
                msg_type: ty,
                len: payload.len(),
            });
        }
        let mut r = Reader::new(payload);
        let msg = Self::get(ty, &mut r, payload.len())?;
        // Lengths are checked above, so a leftover would be a layout bug; still
        // report it rather than silently ignore bytes.
        if r.remaining() != 0 {
            return Err(DecodeError::BadLength {
                msg_type: ty,
                len: payload.len(),
            });
        }
        Ok(msg)
    }

    fn get(ty: MessageType, r: &mut Reader<'_>, len: usize) -> Result<Self, DecodeError> {
        let bad_len = |Underflow| DecodeError::BadLength { msg_type: ty, len };
        let invalid = DecodeError::InvalidField { msg_type: ty };
        Ok(match ty {
            MessageType::Hello | MessageType::HelloAck => {
                let protocol_version = r.u8().map_err(bad_len)?;
                let role = Role::from_u8(r.u8().map_err(bad_len)?).ok_or(invalid)?;
                let hello = Hello {
                    protocol_version,
                    role,
                    capabilities: r.u32().map_err(bad_len)?,
                    build_id: r.u32().map_err(bad_len)?,
                    dictionary: if len == HELLO_LEN {
                        Some(r.u32().map_err(bad_len)?)
                    } else {
                        None
                    },
                };
                if ty == MessageType::Hello {
                    Self::Hello(hello)
                } else {
                    Self::HelloAck(hello)
                }
            }
            MessageType::ConfigSet => Self::ConfigSet(get_entry(r).map_err(bad_len)?),
            MessageType::ConfigSetBatch => {
                let count = usize::from(r.u8().map_err(bad_len)?);
                if config_batch_len(count) != r.remaining().saturating_add(1) {
                    return Err(invalid);
                }
                let mut entries = heapless::Vec::new();
                for _ in 0..count {
                    let e = get_entry(r).map_err(bad_len)?;
                    entries.push(e).map_err(|_| invalid)?;
                }
                Self::ConfigSetBatch(ConfigSetBatch { entries })
            }
            MessageType::ConfigCommit => Self::ConfigCommit(ConfigCommit {
                count: r.u16().map_err(bad_len)?,
            }),
            MessageType::ConfigAck => Self::ConfigAck(ConfigAck {
                ref_type: r.u8().map_err(bad_len)?,
                ref_seq: r.u16().map_err(bad_len)?,
            }),
            MessageType::ModeCommand => {
                Self::ModeCommand(Mode::from_u8(r.u8().map_err(bad_len)?).ok_or(invalid)?)
            }
            MessageType::SensorFrameF32 => {
                Self::SensorFrameF32(SensorFrame::get(r).map_err(bad_len)?)
            }
            MessageType::SensorFrameF64 => {
                Self::SensorFrameF64(SensorFrame::get(r).map_err(bad_len)?)
            }
            MessageType::FlightFrameF32 => {
                Self::FlightFrameF32(FlightFrame::get(r).map_err(bad_len)?.ok_or(invalid)?)
            }
            MessageType::FlightFrameF64 => {
                Self::FlightFrameF64(FlightFrame::get(r).map_err(bad_len)?.ok_or(invalid)?)
            }
            MessageType::ActuatorCommandF32 => {
                Self::ActuatorCommandF32(ActuatorCommand::get(r).map_err(bad_len)?)
            }
            MessageType::ActuatorCommandF64 => {
                Self::ActuatorCommandF64(ActuatorCommand::get(r).map_err(bad_len)?)
            }
            MessageType::Telemetry => Self::Telemetry(Telemetry::get(r).map_err(bad_len)?),
            MessageType::Housekeeping => {
                Self::Housekeeping(Housekeeping::get(r).map_err(bad_len)?.ok_or(invalid)?)
            }
            MessageType::Event => Self::Event(Event::get(r).map_err(bad_len)?.ok_or(invalid)?),
            MessageType::Navigation => Self::Navigation(Navigation::get(r).map_err(bad_len)?),
            MessageType::Heartbeat => Self::Heartbeat(Heartbeat {
                uptime_ms: r.u32().map_err(bad_len)?,
                frames_ok: r.u32().map_err(bad_len)?,
                frames_rejected: r.u32().map_err(bad_len)?,
                seq_gaps: r.u32().map_err(bad_len)?,
                seq_duplicates: r.u32().map_err(bad_len)?,
            }),
            MessageType::Nack => {
                let ref_type = r.u8().map_err(bad_len)?;
                let ref_seq = r.u16().map_err(bad_len)?;
                let reason = NackReason::from_u8(r.u8().map_err(bad_len)?).ok_or(invalid)?;
                Self::Nack(Nack {
                    ref_type,
                    ref_seq,
                    reason,
                })
            }
        })
    }
}

fn put_entry(w: &mut Writer<'_>, e: &ConfigEntry) -> Result<(), Overflow> {
    w.u16(e.key)?;
    w.f64(e.value)
}

fn get_entry(r: &mut Reader<'_>) -> Result<ConfigEntry, Underflow> {
    Ok(ConfigEntry {
        key: r.u16()?,
        value: r.f64()?,
    })
}

const _: () = assert!(SENSOR_F32_LEN == 80 && SENSOR_F64_LEN == 156);
const _: () = assert!(ACTUATOR_F32_LEN == 43 && ACTUATOR_F64_LEN == 75);
