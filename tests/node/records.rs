//! The controller's records (events, housekeeping) after the answers, within the line budget.

use super::*;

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

#[test]
fn the_navigation_estimate_follows_flight_steps_within_the_line_budget() {
    use controller::Fresh;
    use hil_protocol::budget::{line_len, BYTES_PER_STEP};
    use hil_protocol::FlightFrame;
    // The UART configuration: f32 frames, telemetry every 4 steps.
    let mut h = Host::new(NodeConfig {
        telemetry_every: 4,
        ..quiet()
    });
    h.session();
    let mut navigation = Vec::new();
    for k in 0..40u32 {
        let s = sensors(k);
        let frame = Message::FlightFrameF32(FlightFrame {
            k,
            gyro: s.qd[2] as f32,
            star: s.q[2] as f32,
            encoders: core::array::from_fn(|j| s.q[3 + j] as f32),
            camera: [0.0; 3],
            fe: 0.0,
            // A star sample every 10 steps; no camera.
            fresh: (Fresh::ALL.0 & !Fresh::CAMERA.0 & !Fresh::STAR.0)
                | if k % 10 == 0 { Fresh::STAR.0 } else { 0 },
        });
        let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
        let n = h.enc.encode(&frame, &mut buf).unwrap();
        let m = h.raw_all(&buf[..n]);
        assert!(
            matches!(m.first(), Some(Message::ActuatorCommandF32(a)) if a.k == k),
            "{m:?}"
        );
        let line: usize = m.iter().map(|x| line_len(x.payload_len())).sum();
        assert!(line <= BYTES_PER_STEP, "step {k}: {line} B: {m:?}");
        for x in &m {
            if let Message::Navigation(n) = x {
                assert_eq!(n.k, k, "the estimate of the step it goes out with");
                assert!(n.joints.iter().all(|v| v.is_finite()), "{n:?}");
                navigation.push(k);
            }
        }
    }
    // After each telemetry step (k = 0, 4, ..., 36), the next step carries the estimate:
    // the answer and the telemetry leave no room for it in the same step.
    let expected: Vec<u32> = (0..10).map(|i| 4 * i + 1).collect();
    assert_eq!(navigation, expected);
    assert_eq!(h.node.counters().navigation_sent, 10);
}
