//! The controller node: the [`Controller`] behind the HIL link protocol (`hil-protocol`),
//! the same logic for the std `controller-node` binary and for the flight firmware.
//!
//! `no_std`, no allocation, fixed-size buffers, no panics. The node owns the controller,
//! one [`Decoder`] (host to controller) and one [`Encoder`] (controller to host), the
//! pending configuration, the sensor watchdog, telemetry decimation and heartbeats.
//!
//! Driving it: feed received bytes with [`Node::on_bytes`] (from a read loop, or byte by
//! byte from a UART interrupt) and call [`Node::tick`] periodically (it runs the
//! watchdog and the heartbeats; `on_bytes` calls it too). Both take `now`, the caller's
//! monotonic clock in microseconds ([`Clock`]), and hand every outgoing frame, already
//! COBS-encoded, to `out` (write it to the link, or push it into a transmit queue). Each
//! outgoing frame is preceded by one `0x00` (a "flush" delimiter, see PROTOCOL.md §2), so
//! a receiver whose previous frame lost its delimiter loses only that frame.
//!
//! Behaviour (PROTOCOL.md §15): Hello answers HelloAck (or Nack VersionMismatch, or Nack
//! Busy while Active) and starts a session with a fresh controller and the node's
//! built-in settings; ConfigSet and ConfigSetBatch stage values, controller keys and the
//! node's own keys ([`node_keys`]) alike (ConfigAck, or Nack UnknownKey / NonFinite /
//! OutOfRange, the batch then ignored entirely; NotInThisMode before Hello);
//! ConfigCommit validates and applies them atomically (ConfigAck, or Nack Inconsistent /
//! Busy); ModeCommand goes to [`Controller::command`] (before Hello: Nack NotInThisMode). Sensor frames are served only in a
//! session with a committed configuration (else Nack NotInThisMode) and only when their
//! step index is plausible: at most [`NodeConfig::max_step_jump`] ahead of the last one
//! (of −1 for the first frame of a session; else Nack OutOfRange); a refused frame never
//! reaches the controller nor feeds the watchdog. Each served SensorFrame with a new step
//! `k` is one [`Controller::step`], answered by an ActuatorCommand of the same precision
//! (f32 frame, f32 answer; f64 frame, f64 answer) and, every `telemetry_every` steps, a
//! Telemetry frame; a repeat of the last `k` (the host retransmitting after a loss) is
//! answered with the same command again without stepping; an older `k` is ignored. No new
//! sensor frame within `watchdog_us`: the controller is commanded Safe (zero torques),
//! `Faults::WATCHDOG` is raised in the next answer and the `WATCHDOG` status flag stays
//! set until Reset.
//!
//! Rooms: this file holds the [`Node`] and the dispatch of each received frame;
//! `handshake` (Hello, mode commands), `config_upload` (ConfigSet / Batch / Commit),
//! `stepping` (sensor frames to actuator commands), `telemetry`, `watchdog` (and
//! heartbeats), `counters`, `settings` ([`NodeConfig`]) and [`node_keys`].

#![no_std]

use hil_protocol::{
    ConfigAck, Counters, DecodeError, Decoder, Encoder, Frame, Header, Message, Nack, NackReason,
    SeqCheck, MAX_WIRE_FRAME_LEN,
};

use controller::config::{Config, ConfigError};
use controller::controller::Controller;
use controller::real::Real;

mod config_upload;
mod counters;
mod handshake;
pub mod node_keys;
mod records;
mod settings;
mod stepping;
mod telemetry;
mod watchdog;

pub use counters::NodeCounters;
pub use records::EVENTS_PER_STEP;
pub use settings::{NodeConfig, DEFAULT_HOUSEKEEPING_EVERY, DEFAULT_MAX_STEP_JUMP};

use config_upload::MARK_WORDS;
use counters::inc;
use stepping::{Answer, Received};

/// The caller's monotonic clock, microseconds since an arbitrary epoch.
pub type Clock = u64;

/// Where a session is: sensor frames are served only when `Ready`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Session {
    /// No Hello answered yet.
    Closed,
    /// HelloAck sent, no configuration committed in this session yet.
    Open,
    /// A configuration was committed in this session.
    Ready,
}

/// The controller behind the protocol.
#[derive(Debug)]
pub struct Node<T: Real> {
    controller: Controller<T>,
    pending: Config<T>,
    staged: u16,
    /// Which keys are staged (see [`MARK_WORDS`]).
    marks: [u32; MARK_WORDS],
    last_config_error: Option<ConfigError>,
    decoder: Decoder,
    encoder: Encoder,
    /// Node settings in force.
    cfg: NodeConfig,
    /// The built-in node settings (given to [`Node::new`]), restored by Hello.
    defaults: NodeConfig,
    /// Node settings staged with the configuration.
    pending_node: NodeConfig,
    session: Session,
    last_k: Option<u32>,
    answer: Option<Answer>,
    last_frame_at: Option<Clock>,
    watchdog: bool,
    watchdog_event: bool,
    tripped_at: Option<Clock>,
    next_heartbeat: Option<Clock>,
    rejected_seen: u32,
    counters: NodeCounters,
    /// Cost of the last step as measured by the platform (instructions or cycles).
    step_cost: u32,
    /// A housekeeping record is due and waits for a step with room on the line.
    housekeeping_due: bool,
    /// The navigation's estimate is due (after a flight step's telemetry) and waits for a
    /// step with room on the line.
    navigation_due: bool,
}

impl<T: Real> Node<T> {
    /// A node in Standby around a controller with `config`.
    pub fn new(config: Config<T>, node: NodeConfig) -> Result<Self, ConfigError> {
        let controller = Controller::new(config)?;
        Ok(Self {
            pending: *controller.config(),
            controller,
            staged: 0,
            marks: [0; MARK_WORDS],
            last_config_error: None,
            decoder: Decoder::new(),
            encoder: Encoder::new(),
            cfg: node,
            defaults: node,
            pending_node: node,
            session: Session::Closed,
            last_k: None,
            answer: None,
            last_frame_at: None,
            watchdog: false,
            watchdog_event: false,
            tripped_at: None,
            next_heartbeat: None,
            rejected_seen: 0,
            counters: NodeCounters::default(),
            step_cost: 0,
            housekeeping_due: false,
            navigation_due: false,
        })
    }

    /// Records the cost of the last controller step as the platform measured it
    /// (instructions or cycles); the next Telemetry frame carries it as `step_cost`.
    pub fn set_step_cost(&mut self, cost: u32) {
        self.step_cost = cost;
    }

    /// The controller.
    pub fn controller(&self) -> &Controller<T> {
        &self.controller
    }

    /// The node settings in force.
    pub fn node_config(&self) -> &NodeConfig {
        &self.cfg
    }

    /// Whether sensor frames are served: a Hello was answered and a configuration
    /// committed since.
    pub fn ready(&self) -> bool {
        self.session == Session::Ready
    }

    /// What the node did.
    pub fn counters(&self) -> &NodeCounters {
        &self.counters
    }

    /// The receive counters of the host-to-controller decoder.
    pub fn decoder_counters(&self) -> &Counters {
        self.decoder.counters()
    }

    /// Whether the watchdog has tripped since the last Hello or Reset.
    pub fn watchdog_tripped(&self) -> bool {
        self.watchdog
    }

    /// Clock value of the last watchdog trip.
    pub fn tripped_at(&self) -> Option<Clock> {
        self.tripped_at
    }

    /// The last step `k` used.
    pub fn last_k(&self) -> Option<u32> {
        self.last_k
    }

    /// Distinct keys staged since the last commit.
    pub fn staged(&self) -> u16 {
        self.staged
    }

    /// Why the last ConfigCommit was refused as invalid (the field is not on the wire).
    pub fn last_config_error(&self) -> Option<ConfigError> {
        self.last_config_error
    }

    /// Feeds received bytes; answers go to `out`. Also runs [`Node::tick`].
    pub fn on_bytes<F: FnMut(&[u8])>(&mut self, now: Clock, bytes: &[u8], out: &mut F) {
        for &b in bytes {
            if let Some(outcome) = self.decoder.feed(b) {
                self.handle(now, outcome, out);
            }
        }
        let rejected = self.decoder.counters().rejected();
        if rejected != self.rejected_seen {
            // Tell the host at once that something it sent was lost.
            self.rejected_seen = rejected;
            self.heartbeat(now, out);
        }
        self.tick(now, out);
    }

    fn send<F: FnMut(&[u8])>(&mut self, msg: &Message, out: &mut F) {
        // One leading 0x00 (flush), then the frame.
        let mut buf = [0u8; MAX_WIRE_FRAME_LEN + 1];
        let Some(frame) = buf.get_mut(1..) else {
            return;
        };
        match self.encoder.encode(msg, frame) {
            Ok(n) => {
                if let Some(bytes) = buf.get(..n + 1) {
                    out(bytes);
                }
            }
            Err(_) => inc(&mut self.counters.encode_errors),
        }
    }

    fn nack<F: FnMut(&[u8])>(&mut self, h: &Header, reason: NackReason, out: &mut F) {
        inc(&mut self.counters.nacks);
        let nack = Nack {
            ref_type: h.msg_type,
            ref_seq: h.seq,
            reason,
        };
        self.send(&Message::Nack(nack), out);
    }

    fn ack<F: FnMut(&[u8])>(&mut self, h: &Header, out: &mut F) {
        inc(&mut self.counters.config_acks);
        let ack = ConfigAck {
            ref_type: h.msg_type,
            ref_seq: h.seq,
        };
        self.send(&Message::ConfigAck(ack), out);
    }

    fn handle<F: FnMut(&[u8])>(
        &mut self,
        now: Clock,
        outcome: Result<Frame, DecodeError>,
        out: &mut F,
    ) {
        // Rejections are counted by the decoder and reported by a heartbeat.
        let Ok(frame) = outcome else { return };
        if frame.seq == SeqCheck::Duplicate {
            inc(&mut self.counters.duplicates);
            return;
        }
        let h = frame.header;
        match frame.message {
            Message::Hello(hello) => self.on_hello(&h, &hello, out),
            Message::ConfigSet(e) => self.on_config(&h, core::slice::from_ref(&e), out),
            Message::ConfigSetBatch(b) => self.on_config(&h, &b.entries, out),
            Message::ConfigCommit(c) => self.on_commit(&h, c.count, out),
            // A mode command belongs to a session too: before Hello it is refused, so a
            // host that has not said who it is cannot enable or reset the controller.
            Message::ModeCommand(_) if self.session == Session::Closed => {
                self.nack(&h, NackReason::NotInThisMode, out)
            }
            Message::ModeCommand(m) => self.on_mode(m),
            Message::SensorFrameF32(s) => self.on_sensors(now, &h, Received::full(&s, false), out),
            Message::FlightFrameF32(f) => {
                self.on_sensors(now, &h, Received::flight(&f, false), out)
            }
            // The f64 frames only where the node accepts them (pipe, TCP).
            Message::SensorFrameF64(_) | Message::FlightFrameF64(_) if !self.cfg.f64_frames => {
                inc(&mut self.counters.unsupported);
                self.nack(&h, NackReason::Unsupported, out);
            }
            Message::SensorFrameF64(s) => self.on_sensors(now, &h, Received::full(&s, true), out),
            Message::FlightFrameF64(f) => self.on_sensors(now, &h, Received::flight(&f, true), out),
            Message::Heartbeat(_) => self.heartbeat(now, out),
            Message::HelloAck(_)
            | Message::ConfigAck(_)
            | Message::ActuatorCommandF32(_)
            | Message::ActuatorCommandF64(_)
            | Message::Telemetry(_)
            | Message::Housekeeping(_)
            | Message::Event(_)
            | Message::Navigation(_) => {
                inc(&mut self.counters.unsupported);
                self.nack(&h, NackReason::Unsupported, out);
            }
            // Never answer a Nack with a Nack.
            Message::Nack(_) => inc(&mut self.counters.unsupported),
        }
    }
}
