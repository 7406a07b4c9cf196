//! The simulation core's errors, as data: what failed and with what, so that a caller can
//! match on the kind (retry a connection, map it to an exit code) and never on the text.
//! Defined below every module that returns them (the endpoint, the link, the world
//! models), so none of those depends on another for its error.

use std::fmt;
use std::io;
use std::path::PathBuf;

use hil_protocol::capture::CaptureError;
use hil_protocol::{EncodeError, NackReason};

/// Why the link to a controller (another process, a TCP peer, a serial device, QEMU, the
/// loopback node) could not be opened, set up or kept.
#[derive(Debug)]
#[non_exhaustive]
pub enum LinkError {
    /// A `--link` value that names no link: nothing was opened.
    Spec {
        /// The value given.
        value: String,
    },
    /// An `--inject` key given a value out of its range: nothing was opened.
    Inject {
        /// The key, e.g. `retry_ms`.
        key: String,
        /// The value given.
        value: String,
        /// What the key takes.
        expected: String,
    },
    /// An `--inject` item that is not `key=value`.
    InjectSyntax {
        /// The item.
        item: String,
    },
    /// An `--inject` key that is neither a fault nor a link setting.
    InjectUnknown {
        /// The key.
        key: String,
    },
    /// `--inject delay` on the loopback link, whose node answers at once on the simulated
    /// clock (every request would time out and be retransmitted).
    DelayOnLoopback,
    /// `--inject`, `--record-link` or `--paced` with `--link inproc` (no link to act on).
    NeedsLink,
    /// The flight sensor suite over an endpoint that does not carry its frame yet.
    NoFlightFrame,
    /// The controller refused the navigation's tuning.
    Navigation(controller::nav::NavConfigError),
    /// A link that is not a byte stream where one is needed.
    NotAStream {
        /// The link asked for.
        spec: String,
    },
    /// The node program (or QEMU) could not be started.
    Spawn {
        /// The program.
        program: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// No `controller-node` executable was found.
    NodeNotFound {
        /// The executable looked for.
        name: String,
        /// Beside this executable.
        next_to: PathBuf,
    },
    /// A TCP connection to the node could not be made.
    Connect {
        /// `HOST:PORT`.
        addr: String,
        /// Why.
        source: io::Error,
    },
    /// Reading, writing or opening the link's stream or files failed.
    Io {
        /// What was being done, e.g. a path or `write to controller node`.
        what: String,
        /// Why.
        source: io::Error,
    },
    /// QEMU did not serve its UART.
    Qemu(String),
    /// The other end closed the stream.
    Closed,
    /// A frame could not be encoded (a message too large for the wire).
    Encode(EncodeError),
    /// The capture file's header could not be encoded.
    Capture(CaptureError),
    /// The controller configuration to upload is invalid.
    Config(controller::config::ConfigError),
    /// No answer to a setup request within the setup timeout.
    Timeout {
        /// The link's name.
        link: String,
        /// The request not answered, e.g. `Hello`.
        waiting_for: &'static str,
        /// The setup timeout (s).
        after_s: f64,
        /// Copies sent.
        attempts: u32,
    },
    /// The node speaks another protocol version.
    Version {
        /// The link's name.
        link: String,
        /// The node's version (this host's is `hil_protocol::PROTOCOL_VERSION`).
        node: u8,
    },
    /// The node was built with another dictionary (`dictionary/dsr.toml`): its HelloAck
    /// carries another hash, and it opened no session (PROTOCOL.md, section 7.1).
    Dictionary {
        /// The link's name.
        link: String,
        /// This host's dictionary hash (`hil_protocol::DICTIONARY_HASH`).
        host: u32,
        /// The node's, from its HelloAck (`None`: a HelloAck without the field).
        node: Option<u32>,
    },
    /// The node does not accept `f64` sensor frames.
    NoF64Frames {
        /// The link's name.
        link: String,
    },
    /// The node refused a request.
    Nack {
        /// The link's name.
        link: String,
        /// The request refused.
        request: &'static str,
        /// The node's reason.
        reason: NackReason,
    },
    /// The node refused the batch of its own settings (a node that predates them).
    NodeSettingsRefused {
        /// The link's name.
        link: String,
        /// The node's reason.
        reason: NackReason,
        /// The settings asked, by name.
        asked: Vec<(&'static str, f64)>,
    },
    /// The node refused a batch of the controller's configuration.
    BatchRefused {
        /// The link's name.
        link: String,
        /// The batch's first key.
        first_key: u16,
        /// The node's reason.
        reason: NackReason,
    },
    /// An answer of another type than the request's.
    Unexpected {
        /// The link's name.
        link: String,
        /// The request.
        request: &'static str,
    },
    /// Every configuration upload was refused as inconsistent.
    UploadFailed {
        /// The link's name.
        link: String,
        /// Uploads tried.
        uploads: u32,
    },
    /// A step index the wire cannot carry (beyond `u32`).
    StepIndex(u64),
    /// A defect of this host (an invariant broken), named.
    Invariant(&'static str),
    /// No answer for longer than `dead_ms`: the run is aborted.
    Dead {
        /// The link's name.
        link: String,
        /// How long it has been silent (ms).
        silent_ms: f64,
        /// The limit (ms).
        limit_ms: f64,
        /// The first step without an answer.
        since_step: u64,
        /// The link's report at that moment.
        report: String,
    },
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use hil_protocol::PROTOCOL_VERSION;
        match self {
            LinkError::Spec { value } => write!(
                f,
                "--link `{value}`: expected inproc, loopback, pipe, tcp:HOST:PORT, serial:PATH or qemu:ELF"
            ),
            LinkError::Inject {
                key,
                value,
                expected,
            } => write!(f, "--inject {key}={value}: {expected}"),
            LinkError::InjectSyntax { item } => write!(
                f,
                "--inject `{item}`: expected key=value (see docs/PROTOCOL.md §15.6)"
            ),
            LinkError::InjectUnknown { key } => write!(
                f,
                "--inject: unknown key `{key}`; faults: corrupt, drop, frame_drop, duplicate, delay, delay_ms, cut_at, cut_for, seed; link: wire, retry_ms, step_timeout_ms, attempts, dead_ms, telemetry_every, telemetry_wait_ms, watchdog_ms, heartbeat_ms, max_step_jump, housekeeping_every, setup_timeout_ms, baud, node"
            ),
            LinkError::DelayOnLoopback => f.write_str(
                "--inject delay/delay_ms: not on --link loopback, whose node answers at once on the simulated clock (a wall-clock delay makes every request time out and be retransmitted); use --link pipe or tcp:HOST:PORT to delay frames",
            ),
            LinkError::NoFlightFrame => f.write_str(
                "the flight sensor suite (`flight.enabled`) runs in process only: this link carries the full-state frame",
            ),
            LinkError::Navigation(e) => write!(f, "{e}"),
            LinkError::NeedsLink => {
                f.write_str("--inject, --record-link and --paced need a --link other than inproc")
            }
            LinkError::NotAStream { spec } => write!(f, "--link {spec} is not a byte stream"),
            LinkError::Spawn { program, source } => {
                write!(f, "cannot start {}: {source}", program.display())
            }
            LinkError::NodeNotFound { name, next_to } => write!(
                f,
                "cannot find the {name} executable next to {} (build it with `cargo build -p sim-host --bin controller-node`, or set CONTROLLER_NODE or --inject node=PATH)",
                next_to.display()
            ),
            LinkError::Connect { addr, source } => {
                write!(f, "cannot connect to controller node at {addr}: {source}")
            }
            LinkError::Io { what, source } => write!(f, "{what}: {source}"),
            LinkError::Qemu(why) => f.write_str(why),
            LinkError::Closed => f.write_str("controller node closed the link"),
            LinkError::Encode(e) => write!(f, "{e}"),
            LinkError::Capture(e) => write!(f, "capture: {e}"),
            LinkError::Config(e) => write!(f, "{e}"),
            LinkError::Timeout {
                link,
                waiting_for,
                after_s,
                attempts,
            } => write!(
                f,
                "{link}: no answer to {waiting_for} from the controller node within {after_s:.1} s ({attempts} attempts)"
            ),
            LinkError::Version { link, node } => write!(
                f,
                "{link}: controller node speaks protocol version {node}, this host {PROTOCOL_VERSION}"
            ),
            LinkError::Dictionary { link, host, node } => match node {
                Some(node) => write!(
                    f,
                    "{link}: the controller node's dictionary {node:#010x} differs from this host's {host:#010x} (dictionary/dsr.toml): refused"
                ),
                None => write!(
                    f,
                    "{link}: the controller node's HelloAck carries no dictionary hash (this host's {host:#010x}): refused"
                ),
            },
            LinkError::NoF64Frames { link } => write!(
                f,
                "{link}: the controller node does not accept f64 frames (use wire=f32)"
            ),
            LinkError::Nack {
                link,
                request,
                reason,
            } if *request == "Hello" => write!(f, "{link}: Hello refused: {reason:?}"),
            LinkError::Nack {
                link,
                request,
                reason,
            } => write!(f, "{link}: controller node refused {request}: {reason:?}"),
            LinkError::NodeSettingsRefused {
                link,
                reason,
                asked,
            } => {
                write!(
                    f,
                    "{link}: controller node refused its settings ({}): {reason:?}; the values asked: ",
                    controller_node::node_keys::NAMES.join(", ")
                )?;
                for (i, (name, value)) in asked.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{name} = {value}")?;
                }
                f.write_str(" (a node without these keys predates their negotiation: update it)")
            }
            LinkError::BatchRefused {
                link,
                first_key,
                reason,
            } => write!(
                f,
                "{link}: controller node refused the configuration batch starting at key {first_key:#06x} ({}): {reason:?}",
                controller::config_keys::name(*first_key).unwrap_or("?")
            ),
            LinkError::Unexpected { link, request } => {
                write!(f, "{link}: unexpected answer to {request}")
            }
            LinkError::UploadFailed { link, uploads } => {
                write!(f, "{link}: configuration upload failed {uploads} times")
            }
            LinkError::StepIndex(k) => write!(f, "step index {k} beyond u32"),
            LinkError::Invariant(what) => write!(f, "defect of the host link: {what}"),
            LinkError::Dead {
                link,
                silent_ms,
                limit_ms,
                since_step,
                report,
            } => write!(
                f,
                "link {link} dead for {silent_ms:.0} ms (limit dead_ms={limit_ms}) since step {since_step} — aborting\n{report}"
            ),
        }
    }
}

impl std::error::Error for LinkError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LinkError::Spawn { source, .. }
            | LinkError::Connect { source, .. }
            | LinkError::Io { source, .. } => Some(source),
            LinkError::Encode(e) => Some(e),
            LinkError::Capture(e) => Some(e),
            LinkError::Navigation(e) => Some(e),
            _ => None,
        }
    }
}

impl From<CaptureError> for LinkError {
    fn from(e: CaptureError) -> Self {
        LinkError::Capture(e)
    }
}

impl From<EncodeError> for LinkError {
    fn from(e: EncodeError) -> Self {
        LinkError::Encode(e)
    }
}

impl From<controller::config::ConfigError> for LinkError {
    fn from(e: controller::config::ConfigError) -> Self {
        LinkError::Config(e)
    }
}

impl LinkError {
    /// An invalid `--link` / `--inject` value (the caller's input, not the link's doing).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            LinkError::Spec { .. }
                | LinkError::Inject { .. }
                | LinkError::InjectSyntax { .. }
                | LinkError::InjectUnknown { .. }
                | LinkError::DelayOnLoopback
                | LinkError::NeedsLink
                | LinkError::NotAStream { .. }
        )
    }

    /// An `--inject key=value` out of range.
    pub fn inject(key: &str, value: &str, expected: impl Into<String>) -> Self {
        LinkError::Inject {
            key: key.to_owned(),
            value: value.to_owned(),
            expected: expected.into(),
        }
    }

    /// `Io` with its context.
    pub fn io(what: impl Into<String>, source: io::Error) -> Self {
        LinkError::Io {
            what: what.into(),
            source,
        }
    }
}

/// Why a world model's or a scenario's setting is refused.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum WorldError {
    /// A setting out of its range.
    Setting {
        /// The scenario key, e.g. `sensors.gyro_noise`.
        key: String,
        /// What is required of it.
        expected: String,
    },
}

impl WorldError {
    /// A setting `key` that must be `expected`.
    pub fn setting(key: impl Into<String>, expected: impl Into<String>) -> Self {
        WorldError::Setting {
            key: key.into(),
            expected: expected.into(),
        }
    }
}

impl fmt::Display for WorldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WorldError::Setting { key, expected } => write!(f, "`{key}` {expected}"),
        }
    }
}

impl std::error::Error for WorldError {}

/// Why a configuration could not be converted to `f32` (the single-precision controller).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum F32ConfigError {
    /// A key of the table has no value in the `f64` configuration (a defect of the table).
    Missing {
        /// The key.
        key: u16,
    },
    /// The `f32` configuration refused a key's value.
    Refused {
        /// The key.
        key: u16,
        /// Why.
        reason: controller::config_keys::KeyError,
    },
    /// The converted configuration is invalid.
    Config(controller::config::ConfigError),
}

impl fmt::Display for F32ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = |key: &u16| controller::config_keys::name(*key).unwrap_or("?");
        match self {
            F32ConfigError::Missing { key } => write!(f, "config key {} missing", name(key)),
            F32ConfigError::Refused { key, reason } => {
                write!(f, "config key {}: {reason:?}", name(key))
            }
            F32ConfigError::Config(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for F32ConfigError {}
