//! The host end of the link: handshake, configuration upload, lockstep or paced
//! exchanges with retransmission, link-loss handling, capture and the report.
//!
//! Rooms: the link's state and its frame machinery (send, receive, await an answer) here;
//! [`setup`] (handshake, configuration upload, commit), [`exchange`] (one control step:
//! sensor frame out, actuator command in, link loss, the held telemetry), [`report`]
//! (the counters printed after a run).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use controller::config_keys;
use controller::mission::{reference, Stage};
use controller::{
    Config, Faults, Measurements, Mode, NavConfig, NavTelemetry, Output, Sensors, Status, Telemetry,
};
use controller_node::node_keys;
use hil_protocol::capture::{Direction, FileHeader, Record, MAX_RECORD_DATA};
use hil_protocol::message::{capability, status_flags, CONFIG_BATCH_MAX};
use hil_protocol::{
    ActuatorCommand, ConfigCommit, ConfigEntry, ConfigSetBatch, Counters, Decoder, Encoder,
    FlightFrame, Heartbeat, Hello, Message, MessageType, NackReason, Role, SensorFrame, WireFloat,
    MAX_WIRE_FRAME_LEN, PROTOCOL_VERSION,
};

use super::inject::Injector;
use super::transport::Transport;
use super::Settings;
use crate::endpoint::{Endpoint, Reply};
use crate::error::LinkError;

mod exchange;
mod report;
mod setup;

/// Counters of the host end.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Control steps exchanged.
    pub steps: u64,
    /// Steps answered by the ActuatorCommand of the same `k`.
    pub answered: u64,
    /// Steps without an answer (zero torques, lockstep) or with a held command (paced).
    pub lost_steps: u64,
    /// Runs of consecutive lost steps.
    pub link_loss_events: u64,
    /// Longest run of lost steps.
    pub longest_loss: u64,
    /// Paced: the command of step `k` had not arrived at its deadline.
    pub deadline_misses: u64,
    /// Frames sent (retransmissions included).
    pub frames_sent: u64,
    /// Sensor frames sent again after a loss.
    pub retransmissions: u64,
    /// Retransmissions triggered by silence (no loss reported).
    pub timeouts: u64,
    /// Bytes written.
    pub bytes_sent: u64,
    /// Bytes received.
    pub bytes_received: u64,
    /// ActuatorCommands for an older step (repeats, duplicates): ignored.
    pub stale_answers: u64,
    /// Telemetry frames received.
    pub telemetry_received: u64,
    /// Steps whose telemetry was due but missing (held).
    pub telemetry_missing: u64,
    /// Heartbeats received from the node.
    pub heartbeats_received: u64,
    /// Housekeeping frames received.
    pub housekeeping_received: u64,
    /// Navigation frames received (the estimate of a flight step).
    pub navigation_received: u64,
    /// Flight steps whose estimate was due in the same step (telemetry every step) but
    /// missing (held).
    pub navigation_missing: u64,
    /// Event frames received.
    pub events_received: u64,
    /// Events received but not kept (the host's buffer full between two steps).
    pub events_lost: u64,
    /// Nacks received outside the setup.
    pub nacks: u64,
    /// Full configuration uploads started.
    pub uploads: u64,
    /// Answers whose status carried the WATCHDOG flag.
    pub watchdog_answers: u64,
    /// First step whose answer carried the WATCHDOG flag.
    pub first_watchdog_step: Option<u64>,
}

/// Setup answers kept while waiting for the one asked for.
const SETUP_BACKLOG: usize = 64;
/// Events held between two steps at most: a node sends at most
/// `controller_node::EVENTS_PER_STEP` a step, the controller's queue holds 16.
const EVENT_BACKLOG: usize = 256;

/// A wire event as the controller's.
fn event_of(e: &hil_protocol::Event) -> controller::Event<f64> {
    use controller::{EventId, Severity};
    controller::Event {
        id: EventId(e.id),
        // The decoder refused a severity out of range (`SEVERITY_MAX`).
        severity: Severity::from_code(e.severity).unwrap_or(Severity::Critical),
        step: e.step,
        t: e.t,
        arg: e.arg,
    }
}

fn inc(c: &mut u64) {
    *c += 1;
}

/// Which precision the periodic frames use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wire {
    /// SensorFrameF32 / ActuatorCommandF32.
    F32,
    /// SensorFrameF64 / ActuatorCommandF64 (bit-exact).
    F64,
}

struct Recorder {
    out: BufWriter<File>,
    start: Instant,
    /// The first write that failed (a full disk, `/dev/full`): nothing more is written,
    /// and [`crate::link::Link::finish_capture`] reports it.
    failed: Option<std::io::Error>,
}

impl Recorder {
    fn create(path: &Path, baud: u32) -> Result<Self, LinkError> {
        let io = |e| LinkError::io(path.display().to_string(), e);
        let f = File::create(path).map_err(io)?;
        let mut out = BufWriter::new(f);
        let mut head = [0u8; hil_protocol::capture::FILE_HEADER_LEN];
        FileHeader {
            protocol_version: PROTOCOL_VERSION,
            link_baud: baud,
        }
        .encode(&mut head)?;
        out.write_all(&head).map_err(io)?;
        Ok(Self {
            out,
            start: Instant::now(),
            failed: None,
        })
    }
    fn record(&mut self, direction: Direction, data: &[u8]) {
        let ts = self.start.elapsed().as_nanos() as u64;
        for chunk in data.chunks(MAX_RECORD_DATA) {
            let rec = Record {
                timestamp_ns: ts,
                direction,
                data: chunk,
            };
            let mut buf = vec![0u8; rec.encoded_len()];
            if self.failed.is_none() && rec.encode(&mut buf).is_ok() {
                if let Err(e) = self.out.write_all(&buf) {
                    self.failed = Some(e);
                }
            }
        }
    }
    /// Flushes the capture to the disk; the first write error, if any.
    fn finish(&mut self) -> std::io::Result<()> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        self.out.flush()?;
        match self.out.get_ref().sync_all() {
            // A device that cannot be synced (`/dev/null`) has taken every byte.
            Err(e) if e.kind() == std::io::ErrorKind::InvalidInput => Ok(()),
            r => r,
        }
    }
}

/// Latest answer seen.
#[derive(Clone, Copy, Debug)]
struct Answer {
    k: u32,
    tau: [f64; 7],
    stage: u8,
    flags: u16,
    faults: u32,
    margin: f64,
}

fn answer_of<T: WireFloat + Into<f64>>(a: &ActuatorCommand<T>) -> Answer {
    Answer {
        k: a.k,
        tau: a.tau.map(Into::into),
        stage: a.stage,
        flags: a.flags,
        faults: a.faults,
        margin: a.funnel_margin.into(),
    }
}

/// The host end of a link over transport `T`.
pub struct HostLink<T: Transport> {
    /// Nonzero `step_cost` values reported in Telemetry (the node's measured cost of a
    /// controller step, e.g. instructions on the firmware), in arrival order.
    step_costs: Vec<u32>,
    name: String,
    transport: T,
    settings: Settings,
    paced: bool,
    encoder: Encoder,
    decoder: Decoder,
    injector: Injector,
    recorder: Option<Recorder>,
    config: Config<f64>,
    stats: Stats,
    node_heartbeat: Option<Heartbeat>,
    node_rejected: u32,
    loss_signal: bool,
    answer: Option<Answer>,
    telemetry: Option<hil_protocol::Telemetry>,
    /// The last housekeeping record received.
    housekeeping: Option<hil_protocol::Housekeeping>,
    /// The navigation's last estimate received.
    navigation: Option<hil_protocol::Navigation>,
    /// Events received, not yet taken by the closed loop (bounded: [`EVENT_BACKLOG`]).
    events: Vec<controller::Event<f64>>,
    setup_msgs: Vec<(u16, Message)>,
    latched: Faults,
    losing: u64,
    /// A refusal of sensor frames was reported in the current run of lost steps.
    refusal_reported: bool,
    dead_since: Option<(Instant, u64)>,
    pace_origin: Option<Instant>,
    last_k: u64,
    opened: Instant,
    wall: Duration,
}

impl<T: Transport> std::fmt::Debug for HostLink<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HostLink")
            .field("name", &self.name)
            .field("stats", &self.stats)
            .finish()
    }
}

impl<T: Transport> HostLink<T> {
    /// Wraps a transport; [`HostLink::setup`] does the handshake and the upload.
    pub fn new(
        name: &str,
        transport: T,
        settings: Settings,
        paced: bool,
        injector: Injector,
        record: Option<&Path>,
        config: Config<f64>,
    ) -> Result<Self, LinkError> {
        let recorder = match record {
            Some(p) => Some(Recorder::create(
                p,
                if settings.wire == Wire::F32 && name.starts_with("serial") {
                    settings.baud
                } else {
                    0
                },
            )?),
            None => None,
        };
        Ok(Self {
            name: name.to_owned(),
            transport,
            settings,
            paced,
            encoder: Encoder::new(),
            decoder: Decoder::new(),
            injector,
            recorder,
            config,
            stats: Stats::default(),
            node_heartbeat: None,
            node_rejected: 0,
            housekeeping: None,
            navigation: None,
            events: Vec::new(),
            step_costs: Vec::new(),
            loss_signal: false,
            answer: None,
            telemetry: None,
            setup_msgs: Vec::new(),
            latched: Faults::NONE,
            losing: 0,
            refusal_reported: false,
            dead_since: None,
            pace_origin: None,
            last_k: 0,
            opened: Instant::now(),
            wall: Duration::ZERO,
        })
    }

    /// The transport (e.g. the loopback node).
    pub fn transport(&self) -> &T {
        &self.transport
    }
    /// Host counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
    /// The host decoder's counters (controller to host).
    pub fn decoder_counters(&self) -> &Counters {
        self.decoder.counters()
    }
    /// The last housekeeping record the node sent.
    pub fn housekeeping(&self) -> Option<&hil_protocol::Housekeeping> {
        self.housekeeping.as_ref()
    }

    /// The node's last heartbeat (its decoder's counters).
    pub fn node_heartbeat(&self) -> Option<&Heartbeat> {
        self.node_heartbeat.as_ref()
    }
    /// The injector.
    pub fn injector(&self) -> &Injector {
        &self.injector
    }

    fn send(&mut self, msg: &Message) -> Result<u16, LinkError> {
        let mut frame = [0u8; MAX_WIRE_FRAME_LEN + 1];
        let seq = self.encoder.next_seq();
        let n = self.encoder.encode(msg, &mut frame[1..])?;
        let mut wire = Vec::with_capacity(n + 2);
        self.injector.tx(&frame[..n + 1], &mut wire);
        let mut rx_due = Vec::new();
        self.injector.release(&mut wire, &mut rx_due);
        inc(&mut self.stats.frames_sent);
        self.write(&wire)?;
        if !rx_due.is_empty() {
            self.take(&rx_due);
        }
        Ok(seq)
    }

    fn write(&mut self, wire: &[u8]) -> Result<(), LinkError> {
        if wire.is_empty() {
            return Ok(());
        }
        self.stats.bytes_sent += wire.len() as u64;
        if let Some(r) = &mut self.recorder {
            r.record(Direction::HostToController, wire);
        }
        self.transport.send(wire)
    }

    /// Receives for up to `wait` and handles every frame.
    fn pump(&mut self, wait: Duration) -> Result<(), LinkError> {
        let wait = match self.injector.next_release() {
            Some(d) => wait.min(d),
            None => wait,
        };
        let mut raw = Vec::new();
        let res = self.transport.recv(wait, &mut raw);
        self.stats.bytes_received += raw.len() as u64;
        let mut seen = Vec::with_capacity(raw.len());
        self.injector.rx(&raw, &mut seen);
        let mut tx_due = Vec::new();
        self.injector.release(&mut tx_due, &mut seen);
        self.write(&tx_due)?;
        self.take(&seen);
        res
    }

    fn take(&mut self, seen: &[u8]) {
        if let Some(r) = &mut self.recorder {
            if !seen.is_empty() {
                r.record(Direction::ControllerToHost, seen);
            }
        }
        for &b in seen {
            match self.decoder.feed(b) {
                None => {}
                Some(Err(_)) => self.loss_signal = true,
                Some(Ok(f)) => self.on_frame(f.header.seq, f.message),
            }
        }
    }

    fn on_frame(&mut self, seq: u16, msg: Message) {
        match msg {
            Message::ActuatorCommandF64(a) => self.on_answer(answer_of(&a)),
            Message::ActuatorCommandF32(a) => self.on_answer(answer_of(&a)),
            Message::Telemetry(t) => {
                inc(&mut self.stats.telemetry_received);
                // One cost per step at most: a node repeating frames cannot grow the list
                // beyond the run's length.
                let newer = self.telemetry.is_none_or(|old| t.k > old.k);
                if t.step_cost > 0 && newer && (self.step_costs.len() as u64) < self.settings.steps
                {
                    self.step_costs.push(t.step_cost);
                }
                if self.telemetry.is_none_or(|old| t.k >= old.k) {
                    self.telemetry = Some(t);
                }
            }
            Message::Housekeeping(h) => {
                inc(&mut self.stats.housekeeping_received);
                self.housekeeping = Some(h);
            }
            Message::Navigation(n) => {
                inc(&mut self.stats.navigation_received);
                if self.navigation.is_none_or(|old| n.k >= old.k) {
                    self.navigation = Some(n);
                }
            }
            Message::Event(e) => {
                inc(&mut self.stats.events_received);
                // Bounded: a node flooding events between two steps keeps the oldest.
                if self.events.len() < EVENT_BACKLOG {
                    self.events.push(event_of(&e));
                } else {
                    inc(&mut self.stats.events_lost);
                }
            }
            Message::Heartbeat(h) => {
                inc(&mut self.stats.heartbeats_received);
                if h.frames_rejected != self.node_rejected {
                    self.node_rejected = h.frames_rejected;
                    self.loss_signal = true;
                }
                self.node_heartbeat = Some(h);
            }
            m @ (Message::HelloAck(_) | Message::ConfigAck(_) | Message::Nack(_)) => {
                if let Message::Nack(_) = m {
                    inc(&mut self.stats.nacks);
                }
                // Bounded: a node flooding answers keeps only the newest.
                if self.setup_msgs.len() >= SETUP_BACKLOG {
                    self.setup_msgs.remove(0);
                }
                self.setup_msgs.push((seq, m));
            }
            _ => {}
        }
    }

    fn on_answer(&mut self, a: Answer) {
        if self.answer.is_some_and(|old| a.k <= old.k) {
            inc(&mut self.stats.stale_answers);
            return;
        }
        self.answer = Some(a);
    }

    /// Waits for a setup answer to the frame `seq` of type `ty`, up to `wait`; `None`
    /// when it did not come or a loss was detected.
    fn await_reply(
        &mut self,
        ty: MessageType,
        seqs: &[u16],
        wait: Duration,
    ) -> Result<Option<Message>, LinkError> {
        let until = Instant::now() + wait;
        let mut pumped_once = false;
        loop {
            if let Some(i) = self.setup_msgs.iter().position(|(_, m)| match m {
                Message::HelloAck(_) => ty == MessageType::Hello,
                Message::ConfigAck(a) => a.ref_type == ty as u8 && seqs.contains(&a.ref_seq),
                Message::Nack(n) => n.ref_type == ty as u8 && seqs.contains(&n.ref_seq),
                _ => false,
            }) {
                return Ok(Some(self.setup_msgs.remove(i).1));
            }
            if std::mem::take(&mut self.loss_signal) {
                return Ok(None);
            }
            if !self.transport.asynchronous() && pumped_once {
                return Ok(None);
            }
            let now = Instant::now();
            if now >= until {
                return Ok(None);
            }
            self.pump((until - now).min(Duration::from_millis(1)))?;
            pumped_once = true;
        }
    }

    /// Sends `msg` until it is answered (ConfigAck, HelloAck or a Nack), up to the setup
    /// timeout.
    fn request(&mut self, msg: &Message, what: &'static str) -> Result<Message, LinkError> {
        let ty = msg.msg_type();
        let until = Instant::now() + self.settings.setup_timeout;
        let mut attempts = 0u32;
        // Every copy sent: on a link slower than the retry period the answer to an earlier
        // copy arrives after the next one went out, and answers it as well (the request
        // is idempotent).
        let mut seqs: Vec<u16> = Vec::new();
        loop {
            attempts += 1;
            seqs.push(self.send(msg)?);
            if let Some(reply) = self.await_reply(ty, &seqs, self.settings.retry)? {
                return Ok(reply);
            }
            if Instant::now() >= until || attempts >= self.settings.setup_attempts {
                return Err(LinkError::Timeout {
                    link: self.name.clone(),
                    waiting_for: what,
                    after_s: self.settings.setup_timeout.as_secs_f64(),
                    attempts,
                });
            }
        }
    }
}
