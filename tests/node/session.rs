//! Handshake, dictionary, sessions and mode commands (Safe left only on command).

use super::*;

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
