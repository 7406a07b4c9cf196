//! The controller node (crate controller-node) message by message: handshake, configuration
//! and its refusal reasons, sensor frames in both precisions, retransmission, the
//! watchdog, telemetry decimation, heartbeats and mode commands; the controller's records
//! (events and housekeeping) the node sends after its answers.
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
fn a_peer_with_another_dictionary_gets_no_session() {
    let mut h = Host::new(quiet());
    let foreign = hil_protocol::DICTIONARY_HASH ^ 0x0000_0100;
    let other = |dictionary| {
        Message::Hello(Hello {
            protocol_version: PROTOCOL_VERSION,
            role: Role::Host,
            capabilities: 0,
            build_id: 0,
            dictionary,
        })
    };
    for (n, dictionary) in [Some(foreign), None].into_iter().enumerate() {
        // Answered with the node's own hash, so the host can name both; no session.
        match h.send(&other(dictionary)).1.as_slice() {
            [Message::HelloAck(a)] => {
                assert_eq!(a.dictionary, Some(hil_protocol::DICTIONARY_HASH));
                assert!(a.same_dictionary() && a.is_compatible());
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(h.node.counters().dictionary_mismatches, n as u32 + 1);
        assert_eq!(h.node.counters().hellos, 0);
        let (_, m) = h.send(&Message::ConfigCommit(ConfigCommit { count: 0 }));
        assert_eq!(nack_reason(&m), NackReason::NotInThisMode, "no session");
        assert_eq!(nack_reason(&h.sensors(0)), NackReason::NotInThisMode);
        assert!(!h.node.ready());
    }
    // The same dictionary opens a session as always.
    h.session();
    assert_eq!(h.node.counters().hellos, 1);
    assert_eq!(h.node.counters().dictionary_mismatches, 2);
    // A Hello with another dictionary ends the session it finds (the host restarted).
    assert!(matches!(
        h.send(&other(Some(foreign))).1.as_slice(),
        [Message::HelloAck(_)]
    ));
    assert!(!h.node.ready());
    assert_eq!(nack_reason(&h.sensors(1)), NackReason::NotInThisMode);
}

#[test]
fn configuration_is_staged_acked_and_applied_on_commit() {
    let mut h = Host::new(quiet());
    h.session();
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
    // The session's first (empty) commit and this one.
    assert_eq!(h.node.counters().commits, 2);
}

#[test]
fn configuration_refusal_reasons() {
    let mut h = Host::new(quiet());
    h.session();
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
    h.session();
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

/// The frame's `k` is the controller's step count (`Controller::step_at`): a `k` the host
/// skipped is a missed cycle, flagged `OFF_PERIOD` and taken (the same answer as the
/// controller stepped at that count); more than `input_limits.time_jump` (20) counts while
/// driving is refused with zero torques (and so is every later frame, until Safe: a host
/// that lost that many steps while driving starts over).
#[test]
fn a_skipped_step_is_a_missed_cycle_and_a_long_one_is_refused_while_driving() {
    let mut h = Host::new(quiet());
    h.session();
    let mut c = Controller::new(Config::<f64>::paper()).unwrap();
    for k in (0..=1600u32).chain([1602, 1622, 1643]) {
        let want = c.step_at(u64::from(k), &sensors(k));
        let answer = h.sensors(k);
        let [Message::ActuatorCommandF64(a)] = answer.as_slice() else {
            panic!("k = {k}: {answer:?}");
        };
        assert_eq!(a.tau.map(f64::to_bits), want.torques.map(f64::to_bits));
        assert_eq!(a.faults, want.status.faults.0, "k = {k}");
        let off = Faults(a.faults).contains(Faults::OFF_PERIOD);
        let jump = Faults(a.faults).contains(Faults::TIME_JUMP);
        match k {
            1602 | 1622 => assert!(off && !jump, "k = {k}: {:#x}", a.faults),
            1643 => assert!(jump && a.tau.iter().all(|t| *t == 0.0), "k = {k}"),
            _ => assert!(!off && !jump, "k = {k}: {:#x}", a.faults),
        }
    }
    assert_eq!(h.node.controller().counters().get(Faults::OFF_PERIOD), 2);
    assert_eq!(h.node.controller().mode(), Mode::Active);
}

#[test]
fn a_repeated_step_gets_the_same_answer_without_stepping_and_an_old_one_is_ignored() {
    let mut h = Host::new(quiet());
    h.session();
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
    h.session();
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
    h.session();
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
    h.session();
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

/// Issue 20, item 1, over the wire: the session's auto-enable acts once (after the
/// host's commit, as `sim-host`'s link setup needs); after Safe then Reset, or Disable
/// then a commit, the answers stay unflagged ENABLED with zero torques until Enable.
#[test]
fn safe_mode_is_left_only_on_a_mode_command() {
    let mut h = Host::new(NodeConfig {
        watchdog_us: 0,
        ..quiet()
    });
    h.session();
    let enabled = |m: &[Message]| match m {
        [Message::ActuatorCommandF64(a)] => {
            if a.flags & status_flags::ENABLED == 0 {
                assert_eq!(a.tau, [0.0; 7]);
            }
            a.flags & status_flags::ENABLED != 0
        }
        other => panic!("{other:?}"),
    };
    for k in 0..1500 {
        assert!(!enabled(&h.sensors(k)), "k = {k}");
    }
    assert!(enabled(&h.sensors(1500)), "auto-enable at motor_start");
    h.send(&Message::ModeCommand(WireMode::Safe));
    h.send(&Message::ModeCommand(WireMode::Reset));
    for k in 1501..1700 {
        assert!(!enabled(&h.sensors(k)), "after Safe, Reset: k = {k}");
    }
    h.send(&Message::ModeCommand(WireMode::Enable));
    assert!(enabled(&h.sensors(1700)));
    h.send(&Message::ModeCommand(WireMode::Disable));
    let (_, m) = h.send(&Message::ConfigCommit(ConfigCommit { count: 0 }));
    assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
    for k in 1701..1900 {
        assert!(!enabled(&h.sensors(k)), "after Disable, commit: k = {k}");
    }
    h.send(&Message::ModeCommand(WireMode::Enable));
    assert!(enabled(&h.sensors(1900)));
    assert_eq!(h.node.controller().activations(), 3);
    assert_eq!(h.node.counters().mode_commands, 5);
}

fn nack_of(m: &[Message]) -> (u8, NackReason) {
    match m {
        [Message::Nack(n)] => (n.ref_type, n.reason),
        other => panic!("expected one Nack, got {other:?}"),
    }
}

#[test]
fn sensor_frames_are_refused_until_hello_and_a_committed_configuration() {
    let mut h = Host::new(quiet());
    let f64_frame = MessageType::SensorFrameF64 as u8;
    // No session: refused with a reason, never stepped, the watchdog not armed.
    assert_eq!(
        nack_of(&h.sensors(0)),
        (f64_frame, NackReason::NotInThisMode)
    );
    let set = Message::ConfigSet(ConfigEntry {
        key: 0x0400,
        value: 0.6,
    });
    assert_eq!(nack_reason(&h.send(&set).1), NackReason::NotInThisMode);
    assert_eq!(
        nack_reason(&h.send(&Message::ConfigCommit(ConfigCommit { count: 0 })).1),
        NackReason::NotInThisMode
    );
    // Hello alone is not enough.
    assert!(matches!(h.hello().as_slice(), [Message::HelloAck(_)]));
    assert!(!h.node.ready());
    for k in 0..1600 {
        assert_eq!(
            nack_of(&h.sensors(k)),
            (f64_frame, NackReason::NotInThisMode)
        );
    }
    let c = *h.node.counters();
    assert_eq!((c.steps, c.unconfigured, c.actuator_sent), (0, 1601, 0));
    assert_eq!(h.node.last_k(), None);
    assert_eq!(h.node.controller().mode(), Mode::Standby);
    assert!(
        h.tick(10_000_000).is_empty(),
        "watchdog armed by a refused frame"
    );
    // Committed: served.
    let (_, m) = h.send(&Message::ConfigCommit(ConfigCommit { count: 0 }));
    assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
    assert!(matches!(h.sensors(0).as_slice(), [Message::ActuatorCommandF64(a)] if a.k == 0));
    // A new Hello closes the served session until the next commit.
    h.send(&Message::ModeCommand(WireMode::Disable));
    assert!(matches!(h.hello().as_slice(), [Message::HelloAck(_)]));
    assert_eq!(
        nack_of(&h.sensors(0)),
        (f64_frame, NackReason::NotInThisMode)
    );
    assert_eq!(h.node.counters().steps, 1);
}

#[test]
fn an_implausible_step_index_is_refused_and_never_reaches_the_controller() {
    // The defect: stepped directly, a first frame with k = 2^32 - 1 is at the end of the
    // mission; the controller enables in the docking stage and commands kilonewton metres.
    let mut bare = Controller::new(Config::<f64>::paper()).unwrap();
    let o = bare.step(&Sensors {
        t: f64::from(u32::MAX) * 1e-3,
        ..sensors(0)
    });
    assert!(o.status.enabled());
    assert!(
        o.torques.iter().any(|t| t.abs() > 1000.0),
        "{:?}",
        o.torques
    );

    let mut h = Host::new(quiet());
    h.session();
    let jump = controller_node::DEFAULT_MAX_STEP_JUMP;
    let f64_frame = MessageType::SensorFrameF64 as u8;
    // First frame of a session: k < max_step_jump.
    for k in [u32::MAX, jump] {
        assert_eq!(nack_of(&h.sensors(k)), (f64_frame, NackReason::OutOfRange));
    }
    assert_eq!(h.node.counters().steps, 0);
    assert_eq!(h.node.controller().mode(), Mode::Standby);
    assert_eq!(h.node.last_k(), None);
    h.now = 1_000;
    assert!(
        matches!(h.sensors(jump - 1).as_slice(), [Message::ActuatorCommandF64(a)] if a.k == jump - 1)
    );
    // Later frames: at most max_step_jump ahead of the last one served.
    let last = 2 * jump - 1;
    assert!(matches!(h.sensors(last).as_slice(), [Message::ActuatorCommandF64(a)] if a.k == last));
    // Refused frames do not feed the watchdog either.
    for (i, k) in [last + jump + 1, u32::MAX].into_iter().enumerate() {
        h.now = 1_000 + 1_000 * (i as u64 + 1);
        assert_eq!(nack_of(&h.sensors(k)), (f64_frame, NackReason::OutOfRange));
    }
    assert_eq!(h.node.last_k(), Some(last));
    let c = *h.node.counters();
    assert_eq!((c.steps, c.implausible_k), (2, 4));
    let m = h.tick(1_000 + 5_000);
    assert!(matches!(m.as_slice(), [Message::Heartbeat(_)]), "{m:?}");
    assert!(h.node.watchdog_tripped());

    // Configurable in NodeConfig.
    let mut h = Host::new(NodeConfig {
        max_step_jump: 3,
        ..quiet()
    });
    h.session();
    assert_eq!(nack_reason(&h.sensors(3)), NackReason::OutOfRange);
    assert!(matches!(
        h.sensors(2).as_slice(),
        [Message::ActuatorCommandF64(_)]
    ));
    assert_eq!(nack_reason(&h.sensors(6)), NackReason::OutOfRange);
    assert!(matches!(
        h.sensors(5).as_slice(),
        [Message::ActuatorCommandF64(_)]
    ));
}

fn batch_of(entries: &[(u16, f64)]) -> Message {
    let mut b = ConfigSetBatch::default();
    for &(key, value) in entries {
        b.entries.push(ConfigEntry { key, value }).unwrap();
    }
    Message::ConfigSetBatch(b)
}

#[test]
fn node_settings_are_negotiated_with_the_configuration_or_refused_out_of_range() {
    use controller_node::node_keys::{
        self, HEARTBEAT_PERIOD, MAX_STEP_JUMP, TELEMETRY_EVERY, WATCHDOG,
    };
    // The standalone node's built-in settings.
    let builtin = NodeConfig::default();
    let mut h = Host::new(builtin);
    h.hello();
    let want = [
        (WATCHDOG, 0.25),
        (TELEMETRY_EVERY, 1.0),
        (HEARTBEAT_PERIOD, 0.1),
        (MAX_STEP_JUMP, 50.0),
    ];
    assert!(matches!(
        h.send(&batch_of(&want)).1.as_slice(),
        [Message::ConfigAck(_)]
    ));
    assert_eq!(*h.node.node_config(), builtin, "staged, not yet in force");
    let (_, m) = h.send(&Message::ConfigCommit(ConfigCommit { count: 4 }));
    assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
    let n = *h.node.node_config();
    assert_eq!(
        (
            n.watchdog_us,
            n.telemetry_every,
            n.heartbeat_every_us,
            n.max_step_jump
        ),
        (250_000, 1, 100_000, 50)
    );
    for (key, value) in want {
        assert_eq!(node_keys::get(&n, key), Some(value));
    }
    // In force: telemetry every step, the watchdog at 250 ms.
    for k in 0..3 {
        h.now = u64::from(k) * 1000;
        let m = h.sensors(k);
        assert!(
            matches!(m.as_slice(), [Message::ActuatorCommandF64(_), Message::Telemetry(t)] if t.k == k),
            "{m:?}"
        );
    }
    assert!(h
        .tick(2_000 + 249_999)
        .iter()
        .all(|m| !matches!(m, Message::Heartbeat(_)) || !h.node.watchdog_tripped()));
    assert!(!h.node.watchdog_tripped());
    h.tick(2_000 + 250_000);
    assert!(h.node.watchdog_tripped());
    // Out of range, non-finite, not an integer: refused with the reason, nothing staged.
    for (key, value, reason) in [
        (WATCHDOG, -0.001, NackReason::OutOfRange),
        (WATCHDOG, 0.0005, NackReason::OutOfRange),
        (WATCHDOG, 11.0, NackReason::OutOfRange),
        (WATCHDOG, f64::NAN, NackReason::NonFinite),
        (TELEMETRY_EVERY, 1.5, NackReason::OutOfRange),
        (TELEMETRY_EVERY, -1.0, NackReason::OutOfRange),
        (TELEMETRY_EVERY, 5e9, NackReason::OutOfRange),
        (HEARTBEAT_PERIOD, 0.001, NackReason::OutOfRange),
        (HEARTBEAT_PERIOD, f64::INFINITY, NackReason::NonFinite),
        (MAX_STEP_JUMP, 0.0, NackReason::OutOfRange),
        (0xF0FF, 1.0, NackReason::UnknownKey),
    ] {
        let m = h.send(&batch_of(&[(0x0400, 0.6), (key, value)])).1;
        assert_eq!(nack_reason(&m), reason, "{key:#06x} = {value}");
        assert_eq!(h.node.staged(), 0);
    }
    // 0 switches the watchdog and the periodic heartbeat off.
    h.send(&Message::ModeCommand(WireMode::Reset));
    h.send(&batch_of(&[(WATCHDOG, 0.0), (HEARTBEAT_PERIOD, 0.0)]));
    h.send(&Message::ConfigCommit(ConfigCommit { count: 2 }));
    assert_eq!(
        (
            h.node.node_config().watchdog_us,
            h.node.node_config().heartbeat_every_us
        ),
        (0, 0)
    );
    // A new session starts from the built-in settings again.
    h.hello();
    assert_eq!(*h.node.node_config(), builtin);
}

#[test]
fn a_batch_staged_twice_by_a_retransmission_is_counted_once() {
    // A ConfigAck lost or late (delay beyond the host's retry period): the host sends the
    // batch again and the node stages it twice; the commit counts distinct keys.
    let mut h = Host::new(quiet());
    h.hello();
    let b = batch_of(&[(0x0400, 0.6), (0x0401, 0.02)]);
    h.send(&b);
    h.send(&b);
    assert_eq!(h.node.staged(), 2);
    let (_, m) = h.send(&Message::ConfigCommit(ConfigCommit { count: 2 }));
    assert!(matches!(m.as_slice(), [Message::ConfigAck(_)]), "{m:?}");
    assert_eq!(h.node.controller().config().funnel.mu0, 0.6);
    assert_eq!(h.node.controller().config().funnel.mu_inf, 0.02);
}

#[test]
fn the_icd_lists_the_node_keys() {
    use controller_node::node_keys;
    let doc = include_str!("../docs/PROTOCOL.md");
    for (key, name) in node_keys::KEYS.iter().zip(node_keys::NAMES) {
        assert!(
            doc.contains(&format!("| `{key:#06x}` | `{name}` |")),
            "{name} missing from PROTOCOL.md §14.1"
        );
    }
}

#[test]
fn records_follow_the_answers_within_the_line_budget() {
    use hil_protocol::budget::{line_len, BYTES_PER_STEP};
    let mut h = Host::new(NodeConfig {
        housekeeping_every: 2,
        telemetry_every: 3,
        ..quiet()
    });
    h.session();
    let step = |h: &mut Host, k: u32| {
        let s = sensors(k);
        let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
        let frame = Message::SensorFrameF64(SensorFrame {
            k,
            q: s.q,
            qd: s.qd,
            fe: s.fe,
        });
        let n = h.enc.encode(&frame, &mut buf).unwrap();
        h.raw_all(&buf[..n])
    };
    let mut ids = Vec::new();
    let mut records = Vec::new();
    // F64 answers (88 B on the line) leave room for two events only on steps with neither
    // telemetry (every 3) nor housekeeping (every 2): everything still goes out, later.
    for k in 0..30 {
        if k == 2 {
            // A burst of five events (three commands; Safe adds its mode change and latch).
            for cmd in [WireMode::Disable, WireMode::Enable, WireMode::Safe] {
                let (_, m) = h.send(&Message::ModeCommand(cmd));
                assert!(m.is_empty(), "{m:?}");
            }
        }
        let m = step(&mut h, k);
        // The answer first; then telemetry on its steps; then the records. Never more
        // than one step of line time (a UART at 2 Mbaud, 1 kHz).
        assert!(
            matches!(m.first(), Some(Message::ActuatorCommandF64(a)) if a.k == k),
            "{m:?}"
        );
        let line: usize = m.iter().map(|x| line_len(x.payload_len())).sum();
        assert!(
            line <= BYTES_PER_STEP,
            "step {k}: {line} B on the line: {m:?}"
        );
        let events = m.iter().filter(|x| matches!(x, Message::Event(_))).count();
        assert!(events <= controller_node::EVENTS_PER_STEP, "{m:?}");
        for x in &m {
            match x {
                Message::Event(e) => ids.push(e.id),
                Message::Housekeeping(r) => records.push((k, r.steps)),
                _ => {}
            }
        }
    }
    // Every event, oldest first, none lost: the configuration loaded by the empty commit,
    // then the burst.
    assert_eq!(ids, [0x0005, 0x0003, 0x0003, 0x0003, 0x0001, 0x0108]);
    // One record per due step (k even), at the latest one step late when the line was full.
    assert_eq!(records.len(), 15, "{records:?}");
    for (i, (k, steps)) in records.iter().enumerate() {
        let due = 2 * i as u32;
        assert!(*k == due || *k == due + 1, "{records:?}");
        assert_eq!(*steps, u64::from(*k) + 1);
    }
    let c = h.node.counters();
    assert_eq!((c.events_sent, c.housekeeping_sent), (6, 15));
    assert!(h.node.controller().events().is_empty());
}

#[test]
fn records_follow_every_step_without_a_line_rate() {
    // Telemetry every step: pipe or TCP (a UART needs 2 or more), no line time to keep.
    let mut h = Host::new(NodeConfig {
        housekeeping_every: 1,
        telemetry_every: 1,
        ..quiet()
    });
    h.session();
    let s = sensors(0);
    let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
    let n = h
        .enc
        .encode(
            &Message::SensorFrameF64(SensorFrame {
                k: 0,
                q: s.q,
                qd: s.qd,
                fe: s.fe,
            }),
            &mut buf,
        )
        .unwrap();
    let m = h.raw_all(&buf[..n]);
    assert!(
        matches!(
            m.as_slice(),
            [
                Message::ActuatorCommandF64(_),
                Message::Telemetry(_),
                Message::Housekeeping(r),
                Message::Event(e)
            ] if r.steps == 1 && e.id == 0x0005
        ),
        "{m:?}"
    );
}
