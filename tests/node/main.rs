//! The controller node (crate controller-node) message by message: handshake, configuration
//! and its refusal reasons, sensor frames in both precisions, retransmission, the
//! watchdog, telemetry decimation, heartbeats and mode commands; the controller's records
//! (events and housekeeping) the node sends after its answers.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod configuration;
mod records;
mod session;
mod stepping;

use controller::config_keys;
use controller::{Config, Controller, Faults, Mode, Sensors};
use controller_node::{Node, NodeConfig};
use hil_protocol::message::status_flags;
use hil_protocol::{
    ConfigCommit, ConfigEntry, ConfigSetBatch, Decoder, Encoder, Hello, Message, MessageType,
    Mode as WireMode, NackReason, Role, SensorFrame, MAX_WIRE_FRAME_LEN, PROTOCOL_VERSION,
};

struct Host {
    enc: Encoder,
    dec: Decoder,
    node: Node<f64>,
    now: u64,
    /// The controller's records the node sent, kept apart from the answers (each in the
    /// order it came; `records_follow_the_answers` checks where they come).
    events: Vec<hil_protocol::Event>,
    housekeeping: Vec<hil_protocol::Housekeeping>,
}

impl Host {
    fn new(cfg: NodeConfig) -> Self {
        Self {
            enc: Encoder::new(),
            dec: Decoder::new(),
            node: Node::new(Config::paper(), cfg).unwrap(),
            now: 0,
            events: Vec::new(),
            housekeeping: Vec::new(),
        }
    }
    /// The node's answer to `bytes`, its records kept apart.
    fn raw(&mut self, bytes: &[u8]) -> Vec<Message> {
        let mut all = self.raw_all(bytes);
        all.retain(|m| match m {
            Message::Event(e) => {
                self.events.push(*e);
                false
            }
            Message::Housekeeping(h) => {
                self.housekeeping.push(*h);
                false
            }
            _ => true,
        });
        all
    }
    /// Everything the node sent for `bytes`, in order.
    fn raw_all(&mut self, bytes: &[u8]) -> Vec<Message> {
        let mut out = Vec::new();
        self.node
            .on_bytes(self.now, bytes, &mut |b: &[u8]| out.extend_from_slice(b));
        self.dec.push(&out).map(|f| f.unwrap().message).collect()
    }
    fn send(&mut self, m: &Message) -> (u16, Vec<Message>) {
        let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
        let seq = self.enc.next_seq();
        let n = self.enc.encode(m, &mut buf).unwrap();
        (seq, self.raw(&buf[..n]))
    }
    fn tick(&mut self, now: u64) -> Vec<Message> {
        self.now = now;
        let mut out = Vec::new();
        self.node
            .tick(now, &mut |b: &[u8]| out.extend_from_slice(b));
        self.dec.push(&out).map(|f| f.unwrap().message).collect()
    }
    fn hello(&mut self) -> Vec<Message> {
        self.send(&hello(PROTOCOL_VERSION)).1
    }
    /// Hello and an empty commit: the configuration in force, sensor frames served.
    fn session(&mut self) {
        assert!(matches!(self.hello().as_slice(), [Message::HelloAck(_)]));
        let (_, m) = self.send(&Message::ConfigCommit(ConfigCommit { count: 0 }));
        assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
        assert!(self.node.ready());
    }
    fn sensors(&mut self, k: u32) -> Vec<Message> {
        let s = sensors(k);
        self.send(&Message::SensorFrameF64(SensorFrame {
            k,
            q: s.q,
            qd: s.qd,
            fe: s.fe,
        }))
        .1
    }
}

fn hello(version: u8) -> Message {
    Message::Hello(Hello {
        protocol_version: version,
        role: Role::Host,
        capabilities: 0,
        build_id: 0,
        dictionary: Some(hil_protocol::DICTIONARY_HASH),
    })
}

fn sensors(k: u32) -> Sensors<f64> {
    let q0 = sim_core::scenario::Scenario::default().initial.q();
    Sensors {
        t: f64::from(k) * 1e-3,
        q: q0.into(),
        qd: [0.0; 9],
        fe: 0.0,
    }
}

fn quiet() -> NodeConfig {
    NodeConfig {
        watchdog_us: 5_000,
        telemetry_every: 0,
        heartbeat_every_us: 0,
        max_step_jump: controller_node::DEFAULT_MAX_STEP_JUMP,
        housekeeping_every: 0,
        f64_frames: true,
        build_id: 42,
    }
}

fn nack_reason(m: &[Message]) -> NackReason {
    match m {
        [Message::Nack(n)] => n.reason,
        other => panic!("expected one Nack, got {other:?}"),
    }
}

fn nack_of(m: &[Message]) -> (u8, NackReason) {
    match m {
        [Message::Nack(n)] => (n.ref_type, n.reason),
        other => panic!("expected one Nack, got {other:?}"),
    }
}

fn batch_of(entries: &[(u16, f64)]) -> Message {
    let mut b = ConfigSetBatch::default();
    for &(key, value) in entries {
        b.entries.push(ConfigEntry { key, value }).unwrap();
    }
    Message::ConfigSetBatch(b)
}
