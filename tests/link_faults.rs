//! The closed loop across the whole protocol (loopback: encoder, bytes, decoder, the node,
//! bytes, decoder) under seeded fault injection: 1 % byte corruption, a cut link.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use controller::{Faults, Mode};
use sim_core::closed_loop::fly;
use sim_core::endpoint::Endpoint;
use sim_core::error::LinkError;
use sim_core::link::{self, LinkOptions, LinkSpec};
use sim_core::scenario::Scenario;
use sim_core::summary::summarize;

fn loopback(
    inject: &str,
    scenario: &Scenario,
) -> sim_core::link::HostLink<sim_core::link::Loopback> {
    let opts = LinkOptions {
        spec: LinkSpec::Loopback,
        record: None,
        inject: Some(inject.to_owned()),
        paced: false,
    };
    let (settings, faults) = link::parse_inject(opts.inject.as_deref(), &opts.spec, false).unwrap();
    link::open_loopback(&opts, settings, faults, scenario).unwrap()
}

#[test]
fn one_percent_byte_corruption_still_docks_and_every_loss_is_counted() {
    let scenario = Scenario::default();
    let mut l = loopback("corrupt=0.01,seed=7", &scenario);
    let run = fly(&scenario, &mut l, |_, _| {}).unwrap();
    println!("{}", l.report_text());
    let summary = summarize(&scenario, "corrupt", &run);
    println!("{}", summary.table());
    assert!(summary.inserted, "the plug must be inserted");

    let tx = *l.injector().tx_stats();
    let rx = *l.injector().rx_stats();
    let node = *l.transport().node().decoder_counters();
    let host = *l.decoder_counters();
    // Something was injected in both directions...
    assert!(tx.damaged_frames > 1000 && rx.damaged_frames > 1000);
    // ...no damaged frame got through (CRC-32C), and each one was rejected: a bit flip
    // can split a frame in two (a new 0x00) or merge two (a lost delimiter).
    for (d, c) in [(tx, node), (rx, host)] {
        let rejected = u64::from(c.rejected());
        assert!(rejected > 0);
        assert!(rejected >= d.damaged_frames * 9 / 10, "{rejected} vs {d:?}");
        assert!(
            rejected <= d.damaged_frames + d.corrupted_bytes,
            "{rejected} vs {d:?}"
        );
        assert!(u64::from(c.frames_ok) <= d.frames - d.damaged_frames);
        assert!(u64::from(c.frames_ok) + d.corrupted_bytes >= d.frames - d.damaged_frames);
    }
    // The node stepped the controller exactly once per step despite retransmissions.
    let s = *l.stats();
    assert!(s.retransmissions > 0);
    assert_eq!(u64::from(l.transport().node().counters().steps), s.answered);
    assert!(s.answered * 100 >= s.steps * 99, "{s:?}");
    // The report names it all.
    let report = l.report_text();
    assert!(report.contains("bit-flipped") && report.contains("rejected"));
}

#[test]
fn a_cut_link_puts_the_controller_in_safe_mode_within_the_watchdog_time() {
    let scenario = Scenario {
        duration: 8.0,
        ..Scenario::default()
    };
    let cut_at = 6.0;
    // Watchdog 5 ms on the node's clock (the simulated time, which the host keeps
    // ticking while nothing reaches the node); never abort.
    let mut l = loopback(
        &format!("cut_at={cut_at},watchdog_ms=5,dead_ms=0"),
        &scenario,
    );
    let dt = scenario.controller.dt;
    let mut modes: Vec<(u64, Mode, bool)> = Vec::new();
    struct Probe<'a> {
        link: &'a mut sim_core::link::HostLink<sim_core::link::Loopback>,
        modes: &'a mut Vec<(u64, Mode, bool)>,
    }
    impl Endpoint for Probe<'_> {
        fn exchange(
            &mut self,
            k: u64,
            s: &controller::Sensors<f64>,
        ) -> Result<sim_core::endpoint::Reply, LinkError> {
            let out = self.link.exchange(k, s)?;
            let node = self.link.transport().node();
            self.modes
                .push((k, node.controller().mode(), node.watchdog_tripped()));
            Ok(out)
        }

        fn take_events(&mut self, log: &mut sim_core::endpoint::EventLog) {
            self.link.take_events(log);
        }
    }
    let run = fly(
        &scenario,
        &mut Probe {
            link: &mut l,
            modes: &mut modes,
        },
        |_, _| {},
    )
    .unwrap();
    println!("{}", l.report_text());
    let k_cut = (cut_at / dt).round() as u64;
    // Active right up to the cut.
    assert!(modes[..k_cut as usize]
        .iter()
        .filter(|(k, _, _)| *k as f64 * dt >= 2.0)
        .all(|(_, m, w)| *m == Mode::Active && !w));
    let safe_at = modes
        .iter()
        .find(|(_, m, _)| *m == Mode::Safe)
        .map(|(k, _, _)| *k)
        .expect("the controller must go safe");
    // The last frame the node got was step k_cut - 1; 5 ms later it is Safe.
    let tripped = l.transport().node().tripped_at().unwrap();
    assert_eq!(tripped, (k_cut - 1 + 5) * 1000);
    assert!(
        safe_at >= k_cut && safe_at <= k_cut + 5,
        "safe at step {safe_at}"
    );
    assert!(modes[safe_at as usize..]
        .iter()
        .all(|(_, m, w)| *m == Mode::Safe && *w));
    assert_eq!(l.transport().node().counters().watchdog_trips, 1);
    // The host saw the loss as one event, applied zero torques and kept flying.
    let s = *l.stats();
    assert_eq!(s.link_loss_events, 1);
    assert_eq!(s.lost_steps, s.steps - k_cut);
    assert_eq!(run.rows.len() as u64, s.steps);
    assert!(run.rows[k_cut as usize..].iter().all(|r| r.tau == [0.0; 7]));
    let _ = Faults::WATCHDOG;
}

#[test]
fn after_a_temporary_cut_the_host_sees_the_watchdog_in_the_next_answers() {
    let scenario = Scenario {
        duration: 4.0,
        ..Scenario::default()
    };
    let mut l = loopback("cut_at=3.0,cut_for=0.1,watchdog_ms=5,dead_ms=0", &scenario);
    let run = fly(&scenario, &mut l, |_, _| {}).unwrap();
    println!("{}", l.report_text());
    let s = *l.stats();
    assert_eq!(s.link_loss_events, 1);
    assert_eq!(s.lost_steps, 100);
    assert_eq!(s.first_watchdog_step, Some(3100));
    let first = &run.rows[3100];
    assert!(
        first.faults & Faults::WATCHDOG.0 != 0,
        "faults {:#x}",
        first.faults
    );
    assert!(run.rows[3100..]
        .iter()
        .all(|r| r.mode == 2 && r.tau == [0.0; 7]));
}

#[test]
fn frame_drops_duplicates_and_byte_drops_are_survived_and_counted() {
    let scenario = Scenario {
        duration: 3.0,
        ..Scenario::default()
    };
    let mut l = loopback(
        "frame_drop=0.05,duplicate=0.05,drop=0.001,seed=3",
        &scenario,
    );
    let run = fly(&scenario, &mut l, |_, _| {}).unwrap();
    println!("{}", l.report_text());
    let tx = *l.injector().tx_stats();
    assert!(tx.dropped_frames > 0 && tx.duplicated_frames > 0 && tx.dropped_bytes > 0);
    let node = l.transport().node();
    assert!(node.decoder_counters().seq_duplicates > 0);
    assert!(node.counters().duplicates > 0);
    assert_eq!(u64::from(node.counters().steps), l.stats().answered);
    assert_eq!(l.stats().answered, l.stats().steps);
    assert_eq!(run.rows.len() as u64, l.stats().steps);
}

#[test]
fn the_inject_grammar_refuses_what_it_does_not_know() {
    let spec = LinkSpec::Loopback;
    assert!(link::parse_inject(Some("corrupt=2"), &spec, false).is_err());
    assert!(link::parse_inject(Some("bogus=1"), &spec, false).is_err());
    assert!(link::parse_inject(Some("corrupt"), &spec, false).is_err());
    let (s, f) = link::parse_inject(Some("corrupt=0.5,wire=f32,seed=9"), &spec, false).unwrap();
    assert_eq!(s.wire, sim_core::link::Wire::F32);
    assert_eq!((f.corrupt, f.seed), (0.5, 9));
}

#[test]
fn a_delay_on_the_loopback_is_refused_up_front_with_the_links_that_take_it() {
    let scenario = Scenario {
        duration: 0.1,
        ..Scenario::default()
    };
    let opts = LinkOptions {
        spec: LinkSpec::Loopback,
        record: None,
        inject: Some("delay=0.5,delay_ms=5".to_owned()),
        paced: false,
    };
    let (settings, faults) = link::parse_inject(opts.inject.as_deref(), &opts.spec, false).unwrap();
    let err = link::open_loopback(&opts, settings, faults, &scenario).unwrap_err();
    assert!(matches!(err, LinkError::DelayOnLoopback), "{err}");
    assert!(err.is_input(), "refused as input, before anything flies");
}

#[test]
fn a_node_with_other_built_in_settings_runs_the_ones_the_host_uploads() {
    use controller_node::NodeConfig;
    use sim_core::link::inject::Injector;
    use sim_core::link::{HostLink, Loopback};
    // The node's built-in settings are the standalone node's (telemetry every 10 steps,
    // watchdog 5 ms, heartbeat 1 s, max step jump 1000); the host's loopback defaults
    // differ (telemetry every step, heartbeat 100 ms) and it asks for a jump bound of 200.
    let scenario = Scenario {
        duration: 0.5,
        ..Scenario::default()
    };
    let (mut settings, faults) =
        link::parse_inject(Some("max_step_jump=200"), &LinkSpec::Loopback, false).unwrap();
    settings.steps = 501;
    let node = Loopback::new(NodeConfig::default()).unwrap();
    let mut l = HostLink::new(
        "loopback",
        node,
        settings.clone(),
        false,
        Injector::new(faults),
        None,
        scenario.controller,
    )
    .unwrap();
    l.setup().unwrap();
    assert_eq!(*l.transport().node().node_config(), settings.node_config());
    let run = fly(&scenario, &mut l, |_, _| {}).unwrap();
    let s = *l.stats();
    assert_eq!(run.rows.len(), 501);
    assert_eq!(
        (s.answered, s.telemetry_received, s.telemetry_missing),
        (501, 501, 0)
    );
    assert_eq!(s.watchdog_answers, 0);
}

#[test]
fn a_loss_longer_than_the_step_jump_bound_ends_the_session_and_the_node_refuses_the_rest() {
    // 100 steps cut, the node accepting jumps of at most 50: once the link is back the
    // node refuses every frame (OutOfRange), never steps the controller with them, and
    // the host flies on with zero torques and says so.
    let scenario = Scenario {
        duration: 3.5,
        ..Scenario::default()
    };
    let mut l = loopback(
        "cut_at=3.0,cut_for=0.1,max_step_jump=50,watchdog_ms=5,dead_ms=0",
        &scenario,
    );
    let run = fly(&scenario, &mut l, |_, _| {}).unwrap();
    println!("{}", l.report_text());
    let node = l.transport().node();
    let s = *l.stats();
    assert_eq!(node.node_config().max_step_jump, 50);
    assert_eq!(node.last_k(), Some(2999));
    assert_eq!(u64::from(node.counters().steps), 3000);
    assert_eq!(u64::from(node.counters().implausible_k), s.steps - 3100);
    assert_eq!(
        (s.answered, s.lost_steps, s.link_loss_events),
        (3000, s.steps - 3000, 1)
    );
    assert!(run.rows[3000..].iter().all(|r| r.tau == [0.0; 7]));
    // A refusal is final: each refused step was sent once, not retransmitted.
    assert_eq!(s.nacks, s.steps - 3100);
}

/// A node built with another dictionary: it answers Hello with a HelloAck carrying its
/// own hash. The host refuses it and names both hashes.
#[test]
fn a_node_with_another_dictionary_is_refused_with_both_hashes() {
    use hil_protocol::{Decoder, Encoder, Hello, Message, Role, MAX_WIRE_FRAME_LEN};
    use sim_core::link::inject::Injector;
    use sim_core::link::Transport;
    use std::time::Duration;

    struct Foreign {
        dec: Decoder,
        enc: Encoder,
        outbox: Vec<u8>,
        hash: u32,
    }
    impl Transport for Foreign {
        fn send(&mut self, bytes: &[u8]) -> Result<(), LinkError> {
            let hellos = self
                .dec
                .push(bytes)
                .filter_map(|f| match f.map(|f| f.message) {
                    Ok(Message::Hello(h)) => Some(h),
                    _ => None,
                })
                .count();
            for _ in 0..hellos {
                let ack = Message::HelloAck(Hello {
                    protocol_version: hil_protocol::PROTOCOL_VERSION,
                    role: Role::Controller,
                    capabilities: u32::MAX,
                    build_id: 0,
                    dictionary: Some(self.hash),
                });
                let mut buf = [0u8; MAX_WIRE_FRAME_LEN];
                let n = self.enc.encode(&ack, &mut buf).unwrap();
                self.outbox.extend_from_slice(&buf[..n]);
            }
            Ok(())
        }
        fn recv(&mut self, _: Duration, buf: &mut Vec<u8>) -> Result<(), LinkError> {
            buf.append(&mut self.outbox);
            Ok(())
        }
        fn asynchronous(&self) -> bool {
            false
        }
    }

    let ours = hil_protocol::DICTIONARY_HASH;
    let theirs = ours.rotate_left(8) ^ 1;
    let (settings, faults) = link::parse_inject(None, &LinkSpec::Loopback, false).unwrap();
    let foreign = Foreign {
        dec: Decoder::new(),
        enc: Encoder::new(),
        outbox: Vec::new(),
        hash: theirs,
    };
    let mut l = link::HostLink::new(
        "foreign",
        foreign,
        settings,
        false,
        Injector::new(faults),
        None,
        Scenario::default().controller,
    )
    .unwrap();
    let err = l.setup().unwrap_err();
    assert!(
        matches!(err, LinkError::Dictionary { host, node: Some(node), .. } if host == ours && node == theirs),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.contains(&format!("{ours:#010x}")) && text.contains(&format!("{theirs:#010x}")),
        "{text}"
    );
}
