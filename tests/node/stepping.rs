//! Sensor frames and answers: precision, step counts, repeats, the watchdog, telemetry and heartbeats.

use super::*;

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
