//! The dictionary (`dictionary/dsr.toml`) as typed Rust: the one machine-readable source of
//! the messages and their fields, the commands, modes, stages, status flags, faults, Nack
//! reasons, telemetry channels and configuration keys (docs/PROTOCOL.md, section 16).
//!
//! Nothing in the product is generated from it: its tests (`tests/`) hold the Rust tables,
//! the C header and the ICD tables to it and fail on any drift. The flight crates do not
//! depend on this one (it is `std`); they carry only the hash of the file
//! (`hil_protocol::DICTIONARY_HASH`).

mod range;
pub mod render;

pub use range::{Interval, Range, RangeError};
use serde::Deserialize;

/// The dictionary file, as committed.
pub const SOURCE: &str = include_str!("../dsr.toml");

/// Why the dictionary could not be read.
#[derive(Debug)]
pub enum Error {
    /// Not valid TOML, or not the dictionary's schema.
    Parse(toml::de::Error),
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Parse(e) => write!(f, "dictionary/dsr.toml: {e}"),
        }
    }
}

impl std::error::Error for Error {}

/// The whole dictionary.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dictionary {
    /// Name and versions.
    pub dictionary: Identity,
    /// Mode commands (ModeCommand `mode`, `DSR_COMMAND_*`).
    pub commands: Vec<Code>,
    /// Controller modes (`DSR_MODE_*`).
    pub modes: Vec<Code>,
    /// Mission stages (ActuatorCommand `stage`, `DSR_STAGE_*`).
    pub stages: Vec<Code>,
    /// ActuatorCommand `flags` bits.
    pub status_flags: Vec<Bit>,
    /// Fault bits (ActuatorCommand `faults`, `controller::Faults`, `DSR_FAULT_*`).
    pub faults: Vec<Fault>,
    /// Nack `reason` codes.
    pub nack_reasons: Vec<Code>,
    /// Events (`controller::events`, `DSR_EVENT_*`, the Event message).
    pub events: Vec<EventDef>,
    /// Message types and payload layouts.
    pub messages: Vec<MessageDef>,
    /// Telemetry channels.
    pub telemetry: Telemetry,
    /// The controller's configuration keys.
    pub config_keys: Vec<Key>,
    /// The protocol node's own keys.
    pub node_keys: Vec<Key>,
}

/// Name and versions of the dictionary.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    /// "dsr".
    pub name: String,
    /// Incremented with every published change.
    pub version: u32,
    /// The HIL protocol version described.
    pub protocol_version: u8,
}

/// An enumerated value.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Code {
    /// Its code.
    pub code: u32,
    /// Its name.
    pub name: String,
    /// What it means.
    pub meaning: String,
}

/// A bit of a bit set.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bit {
    /// Bit number.
    pub bit: u32,
    /// Its name.
    pub name: String,
    /// When it is set.
    pub meaning: String,
}

/// How grave a fault or an event is.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// A nominal change (events only).
    Info,
    /// The step is controlled, degraded.
    Warning,
    /// The step (or the start) is refused: safe output.
    Error,
    /// Safe mode latched: zero torques until Reset.
    Critical,
}

/// A fault: its stable ID is its bit number.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// Bit number = stable ID = counter index.
    pub bit: u32,
    /// Name (`Faults::NAME`, `DSR_FAULT_NAME`).
    pub name: String,
    /// How grave.
    pub severity: Severity,
    /// Whether it is one of `Faults::REFUSING`.
    pub refusing: bool,
    /// What it means.
    pub meaning: String,
}

/// An event: a change the controller reports once, with a stable ID.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventDef {
    /// Stable ID (`controller::EventId`, `DSR_EVENT_*`, the Event message's `id`).
    pub id: u16,
    /// Name.
    pub name: String,
    /// How grave.
    pub severity: Severity,
    /// What the 32-bit argument holds.
    pub arg: String,
    /// What it means.
    pub meaning: String,
}

/// A message type and its payload layout.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MessageDef {
    /// The header's `type` byte.
    #[serde(rename = "type")]
    pub type_code: u8,
    /// Name (`hil_protocol::MessageType`).
    pub name: String,
    /// Who sends it.
    pub direction: String,
    /// When.
    pub period: String,
    /// Payload length (the longest, for a variable one).
    pub payload: usize,
    /// Shortest accepted payload, when it varies.
    pub payload_min: Option<usize>,
    /// Fixed fields.
    pub fields: Vec<Field>,
    /// A repeated group (ConfigSetBatch).
    pub repeat: Option<Repeat>,
    /// The fields of one repeated entry (offsets within the entry).
    pub entries: Option<Vec<Field>>,
}

/// One field of a payload.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Field {
    /// Byte offset from the payload start.
    pub offset: usize,
    /// Bytes.
    pub size: usize,
    /// `u8`, `u16`, `u32`, `f32`, `f64` (little-endian).
    #[serde(rename = "type")]
    pub ty: String,
    /// Name; `q[3]` is element 3 of `q`.
    pub name: String,
    /// The coordinate it carries (docs/MODEL.md), if any.
    pub coordinate: Option<String>,
    /// SI unit, if the ICD gives one.
    pub unit: Option<String>,
    /// Accepted values of an enumerated field.
    pub range: Option<String>,
    /// The table of codes the field holds (`commands`, `stages`, `nack_reasons`).
    #[serde(rename = "enum")]
    pub enumeration: Option<String>,
    /// The table of bits the field holds (`status_flags`, `faults`).
    pub bits: Option<String>,
    /// What it means.
    pub meaning: String,
}

/// A repeated group of fields.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Repeat {
    /// The field holding the number of entries.
    pub count: String,
    /// Offset of the first entry.
    pub offset: usize,
    /// Bytes per entry.
    pub stride: usize,
    /// Most entries.
    pub max: usize,
}

/// The telemetry channels.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Telemetry {
    /// Every channel.
    pub channels: Vec<Channel>,
}

/// A telemetry channel: a named field of a controller -> host message.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// Channel name.
    pub name: String,
    /// Message (without the `F32`/`F64` suffix: both variants).
    pub message: String,
    /// Field of that message.
    pub field: String,
    /// Display group.
    pub group: String,
}

/// A configuration key.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Key {
    /// The `u16` key.
    pub id: u16,
    /// Field name (`model.links[0].mass`).
    pub name: String,
    /// `real`, `limit`, `bool`, `enum` or `u32`.
    #[serde(rename = "type")]
    pub ty: String,
    /// SI unit ("" for a pure number).
    pub unit: String,
    /// Accepted values ([`Range`] notation).
    pub range: String,
    /// Default (the paper configuration; the built-in node setting).
    pub default: f64,
    /// Names of an enum's values, by index.
    pub values: Option<Vec<String>>,
}

impl Dictionary {
    /// Parses a dictionary.
    pub fn parse(text: &str) -> Result<Self, Error> {
        toml::from_str(text).map_err(Error::Parse)
    }

    /// The committed dictionary.
    pub fn load() -> Result<Self, Error> {
        Self::parse(SOURCE)
    }

    /// The message named `name`.
    pub fn message(&self, name: &str) -> Option<&MessageDef> {
        self.messages.iter().find(|m| m.name == name)
    }
}

impl MessageDef {
    /// The field named `name`.
    pub fn field(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }
}
