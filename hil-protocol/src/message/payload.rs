//! The payloads: one type per message, each with its fixed layout (docs/PROTOCOL.md).

use super::float::{get_array, put_all};
use super::*;

/// Role of the node sending a [`Hello`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Role {
    /// The simulator (plant side).
    Host = 1,
    /// The flight controller.
    Controller = 2,
}

impl Role {
    /// Parses a role byte.
    pub const fn from_u8(byte: u8) -> Option<Self> {
        match byte {
            1 => Some(Self::Host),
            2 => Some(Self::Controller),
            _ => None,
        }
    }
}

/// Capability bits carried in [`Hello::capabilities`]. Undefined bits are sent
/// as 0 and ignored on reception.
pub mod capability {
    /// The node accepts and sends the f64 frame variants.
    pub const F64_FRAMES: u32 = 1 << 0;
    /// The node sends (controller) or consumes (host) [`Telemetry`](super::Telemetry).
    pub const TELEMETRY: u32 = 1 << 1;
    /// The node accepts ConfigSetBatch.
    pub const CONFIG_BATCH: u32 = 1 << 2;
}

/// Payload of Hello and HelloAck: the version handshake.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Hello {
    /// Protocol version the sender speaks ([`crate::PROTOCOL_VERSION`]).
    pub protocol_version: u8,
    /// Who is sending.
    pub role: Role,
    /// [`capability`] bits.
    pub capabilities: u32,
    /// Opaque build identifier (e.g. the first 4 bytes of the commit hash).
    pub build_id: u32,
    /// The sender's dictionary hash ([`crate::DICTIONARY_HASH`]); `None` in a version-1
    /// Hello, which has no such field (encoded as [`HELLO_V1_LEN`] bytes).
    pub dictionary: Option<u32>,
}

impl Hello {
    /// Whether the peer speaks this crate's protocol version.
    pub const fn is_compatible(&self) -> bool {
        self.protocol_version == crate::PROTOCOL_VERSION
    }

    /// Whether the peer's dictionary is this crate's ([`crate::DICTIONARY_HASH`]).
    pub const fn same_dictionary(&self) -> bool {
        matches!(self.dictionary, Some(h) if h == crate::DICTIONARY_HASH)
    }
}

/// One configuration parameter: the payload of ConfigSet and an element of
/// [`ConfigSetBatch`]. The key table belongs to the controller.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ConfigEntry {
    /// Parameter key.
    pub key: u16,
    /// New value, SI units as the key table defines. Not validated here.
    pub value: f64,
}

/// Several configuration parameters in one frame.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ConfigSetBatch {
    /// 1..=[`CONFIG_BATCH_MAX`] entries; an empty batch does not encode.
    pub entries: heapless::Vec<ConfigEntry, CONFIG_BATCH_MAX>,
}

/// Applies the parameters set since the previous commit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct ConfigCommit {
    /// Number of distinct keys the host saw acknowledged (ConfigAck) since the previous
    /// commit; a controller that staged a different number of distinct keys answers
    /// Nack(Inconsistent). Keys, not frames: a batch staged twice (a retransmission)
    /// counts once.
    pub count: u16,
}

/// Positive answer to ConfigSet, ConfigSetBatch or ConfigCommit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct ConfigAck {
    /// Type byte of the acknowledged message.
    pub ref_type: u8,
    /// Sequence number of the acknowledged frame.
    pub ref_seq: u16,
}

/// Controller modes requested by ModeCommand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Mode {
    /// Close the loop (from Standby, at or after `motor_start`; ignored in Safe). The only
    /// way to start the motors again after Safe, Reset or Disable: auto-enable acts once,
    /// from a session's initial Standby (PROTOCOL.md, ModeCommand).
    Enable = 0,
    /// Open the loop, zero torque.
    Disable = 1,
    /// Clear state and faults, then Standby (zero torque) until an Enable.
    Reset = 2,
    /// Safe mode (also entered by the controller on its own, e.g. watchdog).
    Safe = 3,
}

impl Mode {
    /// Every mode command, in code order (the dictionary's `commands`).
    pub const ALL: [Mode; 4] = [Self::Enable, Self::Disable, Self::Reset, Self::Safe];

    /// Parses a mode byte: the codes of the dictionary's `commands` table, which the C
    /// header's `DSR_COMMAND_*` share (`dictionary/dsr.toml`).
    pub const fn from_u8(byte: u8) -> Option<Self> {
        match byte {
            0 => Some(Self::Enable),
            1 => Some(Self::Disable),
            2 => Some(Self::Reset),
            3 => Some(Self::Safe),
            _ => None,
        }
    }
}

/// Host -> controller, once per 1 ms step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SensorFrame<T: WireFloat> {
    /// Step index; time = k * 1 ms.
    pub k: u32,
    /// Generalized positions `q = [x0, y0, th0, th1 .. th6]` (m, m, rad ..; PROTOCOL.md §6).
    pub q: [T; 9],
    /// Generalized velocities, the rates of `q` (m/s or rad/s).
    pub qd: [T; 9],
    /// Measured contact force of the jack on the plug along carrier +y (N, >= 0).
    pub fe: T,
}

impl<T: WireFloat> SensorFrame<T> {
    /// Payload length.
    pub const LEN: usize = 4 + 19 * T::SIZE;

    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u32(self.k)?;
        put_all(w, &self.q)?;
        put_all(w, &self.qd)?;
        self.fe.put(w)
    }

    pub(super) fn get(r: &mut Reader<'_>) -> Result<Self, Underflow> {
        Ok(Self {
            k: r.u32()?,
            q: get_array(r)?,
            qd: get_array(r)?,
            fe: T::get(r)?,
        })
    }
}

/// Bits of [`ActuatorCommand::flags`].
pub mod status_flags {
    /// The control loop is closed.
    pub const ENABLED: u16 = 1 << 0;
    /// At least one torque was clipped to its limit.
    pub const SATURATED: u16 = 1 << 1;
    /// The controller is in safe mode.
    pub const SAFE_MODE: u16 = 1 << 2;
    /// Safe mode was entered because sensor frames stopped (watchdog).
    pub const WATCHDOG: u16 = 1 << 3;
    /// Parameters were set but not committed yet.
    pub const CONFIG_PENDING: u16 = 1 << 4;
}

/// Controller -> host, once per step, answering the sensor frame with the same `k`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ActuatorCommand<T: WireFloat> {
    /// Echo of [`SensorFrame::k`].
    pub k: u32,
    /// Torques `[tau0 (carrier), tau1 .. tau6 (joints)]` (N m).
    pub tau: [T; 7],
    /// Mission stage: 1 Stabilize, 2 Close, 3 Dock (PROTOCOL.md §6).
    pub stage: u8,
    /// [`status_flags`] bits.
    pub flags: u16,
    /// Fault bits (`controller::Faults`, tabled in PROTOCOL.md §6).
    pub faults: u32,
    /// Funnel margin (dimensionless, > 0 inside the funnel).
    pub funnel_margin: T,
}

impl<T: WireFloat> ActuatorCommand<T> {
    /// Payload length.
    pub const LEN: usize = 4 + 7 * T::SIZE + 1 + 2 + 4 + T::SIZE;

    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u32(self.k)?;
        put_all(w, &self.tau)?;
        w.u8(self.stage)?;
        w.u16(self.flags)?;
        w.u32(self.faults)?;
        self.funnel_margin.put(w)
    }

    pub(super) fn get(r: &mut Reader<'_>) -> Result<Self, Underflow> {
        Ok(Self {
            k: r.u32()?,
            tau: get_array(r)?,
            stage: r.u8()?,
            flags: r.u16()?,
            faults: r.u32()?,
            funnel_margin: T::get(r)?,
        })
    }
}

/// Decimated controller telemetry (controller -> host), f32 only.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Telemetry {
    /// Step index of the sample.
    pub k: u32,
    /// Tracking error `e = X - Xc`, over the task vector `X = [th0, xBt, yBt, thBt]`.
    pub e: [f32; 4],
    /// Funnel width.
    pub mu: f32,
    /// Sliding surface.
    pub s: [f32; 4],
    /// Norm of the disturbance estimate.
    pub w_norm: f32,
    /// Task-space state.
    pub x: [f32; 4],
    /// Commanded task-space state.
    pub xc: [f32; 4],
    /// Measured contact force (N).
    pub fe: f32,
    /// Desired contact force (N).
    pub fd: f32,
    /// Cost of the previous control step as the node measured it (instructions on the
    /// firmware); 0 = not measured.
    pub step_cost: u32,
}

impl Telemetry {
    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u32(self.k)?;
        put_all(w, &self.e)?;
        w.f32(self.mu)?;
        put_all(w, &self.s)?;
        w.f32(self.w_norm)?;
        put_all(w, &self.x)?;
        put_all(w, &self.xc)?;
        w.f32(self.fe)?;
        w.f32(self.fd)?;
        w.u32(self.step_cost)
    }

    pub(super) fn get(r: &mut Reader<'_>) -> Result<Self, Underflow> {
        Ok(Self {
            k: r.u32()?,
            e: get_array(r)?,
            mu: r.f32()?,
            s: get_array(r)?,
            w_norm: r.f32()?,
            x: get_array(r)?,
            xc: get_array(r)?,
            fe: r.f32()?,
            fd: r.f32()?,
            step_cost: r.u32()?,
        })
    }
}

/// Liveness message, either direction, with a snapshot of the sender's
/// receive counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Heartbeat {
    /// Milliseconds of the sender's clock (the node: the `now` it is driven with / 1000;
    /// the host: wall-clock time since it opened the link); wraps. Not a step count.
    pub uptime_ms: u32,
    /// [`Counters::frames_ok`](crate::Counters::frames_ok) of the sender's decoder.
    pub frames_ok: u32,
    /// [`Counters::rejected`](crate::Counters::rejected) of the sender's decoder.
    pub frames_rejected: u32,
    /// [`Counters::seq_gaps`](crate::Counters::seq_gaps) of the sender's decoder.
    pub seq_gaps: u32,
    /// [`Counters::seq_duplicates`](crate::Counters::seq_duplicates) of the sender's decoder.
    pub seq_duplicates: u32,
}

impl Heartbeat {
    /// Builds a heartbeat from a decoder's counters.
    pub fn from_counters(uptime_ms: u32, c: &crate::Counters) -> Self {
        Self {
            uptime_ms,
            frames_ok: c.frames_ok,
            frames_rejected: c.rejected(),
            seq_gaps: c.seq_gaps,
            seq_duplicates: c.seq_duplicates,
        }
    }
}

/// Why a request was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum NackReason {
    /// ConfigSet key not in the controller's table.
    UnknownKey = 1,
    /// Value is NaN or infinite.
    NonFinite = 2,
    /// Value outside the key's allowed range; for a sensor frame, a step index beyond
    /// the node's plausible jump (PROTOCOL.md §7.4).
    OutOfRange = 3,
    /// Values individually valid but jointly inconsistent, or ConfigCommit count mismatch.
    Inconsistent = 4,
    /// Controller cannot process the request now; retry later.
    Busy = 5,
    /// Request not allowed in the current state: configuration before Hello, a sensor
    /// frame before Hello and a committed configuration (PROTOCOL.md §7.4).
    NotInThisMode = 6,
    /// Peer's protocol version is not supported.
    VersionMismatch = 7,
    /// Message type valid but not supported by this node (e.g. f64 frames on UART).
    Unsupported = 8,
}

impl NackReason {
    /// Parses a reason byte.
    pub const fn from_u8(byte: u8) -> Option<Self> {
        Some(match byte {
            1 => Self::UnknownKey,
            2 => Self::NonFinite,
            3 => Self::OutOfRange,
            4 => Self::Inconsistent,
            5 => Self::Busy,
            6 => Self::NotInThisMode,
            7 => Self::VersionMismatch,
            8 => Self::Unsupported,
            _ => return None,
        })
    }
}

/// Negative answer to the frame `(ref_type, ref_seq)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Nack {
    /// Type byte of the refused message.
    pub ref_type: u8,
    /// Sequence number of the refused frame.
    pub ref_seq: u16,
    /// Why.
    pub reason: NackReason,
}
