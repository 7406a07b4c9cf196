//! The controller node (crate controller-node) message by message: handshake, configuration
//! and its refusal reasons, sensor frames in both precisions, retransmission, the
//! watchdog, telemetry decimation, heartbeats and mode commands.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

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
}

impl Host {
    fn new(cfg: NodeConfig) -> Self {
        Self {
            enc: Encoder::new(),
            dec: Decoder::new(),
            node: Node::new(Config::paper(), cfg).unwrap(),
            now: 0,
        }
    }
    fn raw(&mut self, bytes: &[u8]) -> Vec<Message> {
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
    })
}

fn sensors(k: u32) -> Sensors<f64> {
    let q0 = sim_host::scenario::Scenario::default().initial.q();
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

#[test]
fn hello_is_answered_and_a_foreign_version_is_refused() {
    let mut h = Host::new(quiet());
    match h.hello().as_slice() {
        [Message::HelloAck(a)] => {
            assert_eq!(a.role, Role::Controller);
            assert_eq!(a.protocol_version, PROTOCOL_VERSION);
            assert_eq!(a.build_id, 42);
        }
        other => panic!("{other:?}"),
    }
    let (seq, m) = h.send(&hello(PROTOCOL_VERSION + 1));
    assert_eq!(nack_reason(&m), NackReason::VersionMismatch);
    if let [Message::Nack(n)] = m.as_slice() {
        assert_eq!((n.ref_type, n.ref_seq), (MessageType::Hello as u8, seq));
    }
    assert_eq!(h.node.counters().version_mismatches, 1);
}

#[test]
fn configuration_is_staged_acked_and_applied_on_commit() {
    let mut h = Host::new(quiet());
    h.hello();
    let mut want = Config::<f64>::paper();
    want.funnel.mu0 = 0.7;
    want.law = controller::LawKind::Pd;
    want.fault_limit = 9;
    let mut count = 0;
    for chunk in config_keys::KEYS.chunks(16) {
        let mut b = ConfigSetBatch::default();
        for &key in chunk {
            b.entries
                .push(ConfigEntry {
                    key,
                    value: config_keys::get(&want, key).unwrap(),
                })
                .unwrap();
        }
        let (seq, m) = h.send(&Message::ConfigSetBatch(b));
        match m.as_slice() {
            [Message::ConfigAck(a)] => {
                assert_eq!(
                    (a.ref_type, a.ref_seq),
                    (MessageType::ConfigSetBatch as u8, seq)
                )
            }
            other => panic!("{other:?}"),
        }
        count += chunk.len() as u16;
    }
    assert_eq!(h.node.staged(), count);
    // Pending is flagged in the answers until the commit.
    match h.sensors(0).as_slice() {
        [Message::ActuatorCommandF64(a)] => assert!(a.flags & status_flags::CONFIG_PENDING != 0),
        other => panic!("{other:?}"),
    }
    assert_ne!(*h.node.controller().config(), want);
    let (_, m) = h.send(&Message::ConfigCommit(ConfigCommit { count }));
    assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
    assert_eq!(*h.node.controller().config(), want);
    assert_eq!(h.node.counters().commits, 1);
}

#[test]
fn configuration_refusal_reasons() {
    let mut h = Host::new(quiet());
    h.hello();
    let set = |key: u16, value: f64| Message::ConfigSet(ConfigEntry { key, value });
    assert_eq!(
        nack_reason(&h.send(&set(0xBEEF, 1.0)).1),
        NackReason::UnknownKey
    );
    assert_eq!(
        nack_reason(&h.send(&set(0x0400, f64::NAN)).1),
        NackReason::NonFinite
    );
    assert_eq!(
        nack_reason(&h.send(&set(0x0400, f64::INFINITY)).1),
        NackReason::NonFinite
    );
    assert_eq!(
        nack_reason(&h.send(&set(0x0004, 7.0)).1),
        NackReason::OutOfRange
    );
    assert_eq!(
        nack_reason(&h.send(&set(0x0003, 0.5)).1),
        NackReason::OutOfRange
    );
    assert_eq!(
        nack_reason(&h.send(&set(0x0006, -1.0)).1),
        NackReason::OutOfRange
    );
    // A batch with one bad entry is ignored entirely.
    let mut b = ConfigSetBatch::default();
    b.entries
        .push(ConfigEntry {
            key: 0x0400,
            value: 0.9,
        })
        .unwrap();
    b.entries
        .push(ConfigEntry {
            key: 0x7777,
            value: 0.9,
        })
        .unwrap();
    assert_eq!(
        nack_reason(&h.send(&Message::ConfigSetBatch(b)).1),
        NackReason::UnknownKey
    );
    assert_eq!(h.node.staged(), 0);
    // Individually fine, jointly invalid (mu0 <= mu_inf): Inconsistent at the commit,
    // with the field kept for the log.
    assert!(matches!(
        h.send(&set(0x0400, 0.001)).1.as_slice(),
        [Message::ConfigAck(_)]
    ));
    let m = h.send(&Message::ConfigCommit(ConfigCommit { count: 1 })).1;
    assert_eq!(nack_reason(&m), NackReason::Inconsistent);
    assert_eq!(h.node.last_config_error().unwrap().field, "funnel.mu0");
    assert_eq!(h.node.staged(), 0, "a refused set is discarded");
    assert_eq!(h.node.controller().config().funnel.mu0, 0.5);
    // Count mismatch (an entry lost on the way): Inconsistent.
    h.send(&set(0x0400, 0.6));
    let m = h.send(&Message::ConfigCommit(ConfigCommit { count: 2 })).1;
    assert_eq!(nack_reason(&m), NackReason::Inconsistent);
    // Busy while Active; kept, and applied once disabled.
    for k in 0..=1600 {
        h.sensors(k);
    }
    assert_eq!(h.node.controller().mode(), Mode::Active);
    h.send(&set(0x0400, 0.6));
    let m = h.send(&Message::ConfigCommit(ConfigCommit { count: 1 })).1;
    assert_eq!(nack_reason(&m), NackReason::Busy);
    h.send(&Message::ModeCommand(WireMode::Disable));
    assert_eq!(h.node.controller().mode(), Mode::Standby);
    let m = h.send(&Message::ConfigCommit(ConfigCommit { count: 1 })).1;
    assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
    assert_eq!(h.node.controller().config().funnel.mu0, 0.6);
}

#[test]
fn sensor_frames_are_answered_in_their_precision_like_the_controller_itself() {
    let mut h = Host::new(quiet());
    h.hello();
    let mut c = Controller::new(Config::<f64>::paper()).unwrap();
    for k in 0..1700u32 {
        let want = c.step(&sensors(k));
        match h.sensors(k).as_slice() {
            [Message::ActuatorCommandF64(a)] => {
                assert_eq!(a.k, k);
                assert_eq!(a.tau.map(f64::to_bits), want.torques.map(f64::to_bits));
                assert_eq!(a.faults, want.status.faults.0);
                assert_eq!(a.stage, want.status.stage as u8);
                assert_eq!(a.flags & status_flags::ENABLED != 0, want.status.enabled());
            }
            other => panic!("{other:?}"),
        }
    }
    let s = sensors(1700);
    let m = h
        .send(&Message::SensorFrameF32(SensorFrame {
            k: 1700,
            q: s.q.map(|v| v as f32),
            qd: s.qd.map(|v| v as f32),
            fe: s.fe as f32,
        }))
        .1;
    assert!(
        matches!(m.as_slice(), [Message::ActuatorCommandF32(a)] if a.k == 1700),
        "{m:?}"
    );
}

#[test]
fn a_repeated_step_gets_the_same_answer_without_stepping_and_an_old_one_is_ignored() {
    let mut h = Host::new(quiet());
    h.hello();
    let a = h.sensors(0);
    let b = h.sensors(1);
    let again = h.sensors(1);
    assert_eq!(b, again);
    assert_ne!(a, b);
    assert!(h.sensors(0).is_empty());
    let c = h.node.counters();
    assert_eq!((c.steps, c.repeats, c.stale), (2, 1, 1));
}

#[test]
fn the_watchdog_trips_after_its_timeout_and_the_next_answer_says_so() {
    let mut h = Host::new(quiet());
    h.hello();
    // Not armed before the first sensor frame.
    assert!(h.tick(1_000_000).is_empty());
    for k in 0..1600u32 {
        h.now = u64::from(k) * 1000;
        h.sensors(k);
    }
    assert_eq!(h.node.controller().mode(), Mode::Active);
    let last = 1599 * 1000;
    assert!(h.tick(last + 4_999).is_empty());
    assert!(!h.node.watchdog_tripped());
    let m = h.tick(last + 5_000);
    assert!(matches!(m.as_slice(), [Message::Heartbeat(_)]), "{m:?}");
    assert!(h.node.watchdog_tripped());
    assert_eq!(h.node.controller().mode(), Mode::Safe);
    assert_eq!(h.node.counters().watchdog_trips, 1);
    // Frames resume: zero torques, SAFE_MODE | WATCHDOG, the fault once.
    h.now = last + 20_000;
    for (i, k) in [1620u32, 1621].iter().enumerate() {
        match h.sensors(*k).as_slice() {
            [Message::ActuatorCommandF64(a)] => {
                assert_eq!(a.tau, [0.0; 7]);
                assert!(a.flags & status_flags::SAFE_MODE != 0);
                assert!(a.flags & status_flags::WATCHDOG != 0);
                assert_eq!(a.faults & Faults::WATCHDOG.0 != 0, i == 0);
            }
            other => panic!("{other:?}"),
        }
    }
    // Reset clears it (and disarms until the next frame); Enable closes the loop again.
    h.send(&Message::ModeCommand(WireMode::Reset));
    assert!(!h.node.watchdog_tripped());
    assert_eq!(h.node.controller().mode(), Mode::Standby);
    assert!(h.tick(h.now + 100_000).is_empty());
    h.send(&Message::ModeCommand(WireMode::Enable));
    match h.sensors(1700).as_slice() {
        [Message::ActuatorCommandF64(a)] => {
            assert!(a.flags & status_flags::ENABLED != 0);
            assert!(a.flags & status_flags::WATCHDOG == 0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn telemetry_every_n_steps_heartbeats_periodic_and_on_garbage() {
    let mut h = Host::new(NodeConfig {
        telemetry_every: 4,
        heartbeat_every_us: 10_000,
        ..quiet()
    });
    h.hello();
    let mut tel = 0;
    for k in 0..12u32 {
        let m = h.sensors(k);
        assert!(matches!(m[0], Message::ActuatorCommandF64(_)));
        if let Some(Message::Telemetry(t)) = m.get(1) {
            assert_eq!(t.k % 4, 0);
            tel += 1;
        }
    }
    assert_eq!(tel, 3);
    assert!(h.tick(5_000).is_empty() || h.node.counters().heartbeats_sent == 1);
    let m = h.tick(30_000);
    assert!(matches!(m.as_slice(), [Message::Heartbeat(_)]), "{m:?}");
    // Garbage: rejected, and a heartbeat reports it at once.
    let m = h.raw(&[0x00, 0x05, 0x01, 0x02, 0x03, 0x04, 0x00]);
    match m.as_slice() {
        [Message::Heartbeat(hb)] => assert_eq!(hb.frames_rejected, 1),
        other => panic!("{other:?}"),
    }
    // A host heartbeat is answered.
    let (_, m) = h.send(&Message::Heartbeat(Default::default()));
    assert!(matches!(m.as_slice(), [Message::Heartbeat(_)]), "{m:?}");
}

#[test]
fn mode_commands_reach_the_controller_and_hello_while_active_is_busy() {
    let mut h = Host::new(quiet());
    h.hello();
    let mut cfg = Config::<f64>::paper();
    cfg.auto_enable = false;
    h.send(&Message::ConfigSet(ConfigEntry {
        key: 0x0003,
        value: 0.0,
    }));
    h.send(&Message::ConfigCommit(ConfigCommit { count: 1 }));
    assert_eq!(*h.node.controller().config(), cfg);
    for k in 0..1600 {
        h.sensors(k);
    }
    assert_eq!(h.node.controller().mode(), Mode::Standby);
    h.send(&Message::ModeCommand(WireMode::Enable));
    h.sensors(1600);
    assert_eq!(h.node.controller().mode(), Mode::Active);
    assert_eq!(nack_reason(&h.hello()), NackReason::Busy);
    h.send(&Message::ModeCommand(WireMode::Safe));
    assert_eq!(h.node.controller().mode(), Mode::Safe);
    assert!(matches!(h.hello().as_slice(), [Message::HelloAck(_)]));
    assert_eq!(h.node.controller().mode(), Mode::Standby);
    assert_eq!(h.node.counters().mode_commands, 2);
    // Frames the node never accepts.
    let m = h.send(&Message::Telemetry(Default::default())).1;
    assert_eq!(nack_reason(&m), NackReason::Unsupported);
}
