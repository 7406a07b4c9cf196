//! Configuration: staging, commit, refusal reasons, the node's own keys.

use super::*;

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
    let doc = include_str!("../../docs/PROTOCOL.md");
    for (key, name) in node_keys::KEYS.iter().zip(node_keys::NAMES) {
        assert!(
            doc.contains(&format!("| `{key:#06x}` | `{name}` |")),
            "{name} missing from PROTOCOL.md §14.1"
        );
    }
}
