//! The closed loop with the controller in a separate process (`controller-node` over a
//! pipe), lockstep, f64 wire: the same trace as in process, bit for bit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use controller::Controller;
use sim_core::closed_loop::fly;
use sim_core::endpoint::InProcess;
use sim_core::link::{self, LinkError, LinkOptions, LinkSpec};
use sim_core::scenario::Scenario;
use sim_core::summary::summarize;

fn options(spec: LinkSpec, record: Option<PathBuf>) -> LinkOptions {
    LinkOptions {
        spec,
        record,
        inject: None,
        paced: false,
    }
}

#[test]
fn pipe_lockstep_f64_reproduces_the_in_process_mission_bit_for_bit() {
    let scenario = Scenario::default();
    let mut reference = InProcess(Controller::new(scenario.controller).unwrap());
    let expected = fly(&scenario, &mut reference, |_, _| {}).unwrap();

    let capture = std::env::temp_dir().join(format!("link_pipe_{}.cap", std::process::id()));
    let opts = options(LinkSpec::Pipe, Some(capture.clone()));
    let (mut settings, faults) = link::parse_inject(None, &opts.spec, false).unwrap();
    settings.node = Some(PathBuf::from(env!("CARGO_BIN_EXE_controller-node")));
    // A loaded CI machine may stall the host; a watchdog trip would end the mission.
    settings.watchdog_ms = 2000.0;
    settings.dead_ms = 0.0;
    // Bit-identity is the claim, not timing: a step given up after 50 ms of a descheduled
    // node (zero torques) would break it on a loaded machine. Retransmission stays at 10 ms.
    settings.step_timeout = std::time::Duration::from_secs(5);
    let mut pipe = link::open_stream(&opts, settings, faults, &scenario).unwrap();
    let got = fly(&scenario, &mut pipe, |_, _| {}).unwrap();
    println!("{}", pipe.report_text());

    assert_eq!(got.rows.len(), expected.rows.len());
    let mut telemetry_off = 0u64;
    for (a, b) in got.rows.iter().zip(&expected.rows) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.tau), bits(&b.tau), "torques at t = {}", a.t);
        assert_eq!(bits(&a.q), bits(&b.q), "q at t = {}", a.t);
        assert_eq!(bits(&a.qd), bits(&b.qd), "qd at t = {}", a.t);
        assert_eq!(bits(&a.qt), bits(&b.qt), "target at t = {}", a.t);
        assert_eq!(a.stage, b.stage);
        assert_eq!(a.faults, b.faults);
        assert_eq!(a.mode, b.mode);
        assert_eq!(a.xd.map(f64::to_bits), b.xd.map(f64::to_bits));
        // Telemetry crosses as f32 (held when a Telemetry frame came late: counted).
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * (1.0 + y.abs());
        if !(0..4).all(|i| close(a.e[i], b.e[i]) && close(a.xc[i], b.xc[i])) || !close(a.mu, b.mu) {
            telemetry_off += 1;
        }
    }
    let s = *pipe.stats();
    // The controller's events cross the link whole and in order: the same as in process
    // (the motors started, stages 2 and 3 began), and one housekeeping record a second.
    let ids: Vec<_> = expected.events.events.iter().map(|e| e.id).collect();
    assert!(ids.contains(&controller::EventId::MODE_CHANGED), "{ids:?}");
    assert!(ids.contains(&controller::EventId::STAGE_CHANGED), "{ids:?}");
    // Over the link the setup's configuration upload is loaded first (step 0, no time yet).
    let (setup, flown) = got.events.events.split_at(1);
    assert_eq!(setup[0].id, controller::EventId::CONFIG_LOADED);
    assert_eq!((setup[0].step, setup[0].t.is_nan()), (0, true));
    assert_eq!(flown, expected.events.events.as_slice());
    assert_eq!((got.events.lost, expected.events.lost), (0, 0));
    assert_eq!(s.events_received, got.events.events.len() as u64);
    // k = 0, 1000, ..., 25000; the last may still be on its way when the flight ends.
    assert!((25..=26).contains(&s.housekeeping_received), "{s:?}");
    let hk = pipe.housekeeping().copied().unwrap();
    assert_eq!(hk.steps % 1000, 1, "{hk:?}");
    assert_eq!(
        (hk.refused, hk.mode, hk.stage, hk.activations),
        (0, 1, 3, 1)
    );
    assert!((hk.t - (hk.steps - 1) as f64 * 1e-3).abs() < 1e-9, "{hk:?}");
    assert_eq!(s.answered, s.steps);
    assert_eq!(s.lost_steps, 0);
    assert!(
        telemetry_off <= s.telemetry_missing,
        "{telemetry_off} rows off"
    );
    assert_eq!(pipe.decoder_counters().rejected(), 0);
    let summary = summarize(&scenario, "pipe", &got);
    println!("{}", summary.table());
    assert!(summary.all_pass());
    assert!(summary.inserted);

    // The capture replays through a decoder to the same frames.
    drop(pipe);
    let bytes = std::fs::read(&capture).unwrap();
    let head = hil_protocol::capture::FileHeader::decode(&bytes).unwrap();
    assert_eq!(head.protocol_version, hil_protocol::PROTOCOL_VERSION);
    let mut to_node = hil_protocol::Decoder::new();
    let mut to_host = hil_protocol::Decoder::new();
    let mut last_ts = 0;
    for rec in hil_protocol::capture::records(&bytes[hil_protocol::capture::FILE_HEADER_LEN..]) {
        let rec = rec.unwrap();
        assert!(rec.timestamp_ns >= last_ts);
        last_ts = rec.timestamp_ns;
        let d = match rec.direction {
            hil_protocol::capture::Direction::HostToController => &mut to_node,
            hil_protocol::capture::Direction::ControllerToHost => &mut to_host,
        };
        for f in d.push(rec.data) {
            f.unwrap();
        }
    }
    assert_eq!(u64::from(to_node.counters().frames_ok), s.frames_sent);
    assert!(u64::from(to_host.counters().frames_ok) >= 2 * s.steps);
    let _ = std::fs::remove_file(&capture);
}

#[test]
fn pipe_refuses_a_missing_node_with_a_clear_error() {
    let scenario = Scenario::default();
    let opts = options(LinkSpec::Pipe, None);
    let (mut settings, faults) = link::parse_inject(None, &opts.spec, false).unwrap();
    settings.node = Some(PathBuf::from("/nonexistent/controller-node"));
    let err = link::open_stream(&opts, settings, faults, &scenario).unwrap_err();
    match &err {
        LinkError::Spawn { program, source } => {
            assert_eq!(program, &PathBuf::from("/nonexistent/controller-node"));
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound, "{err}");
        }
        other => panic!("expected a spawn error, got {other}"),
    }
}

/// Kills the node started by a test when the test ends, pass or fail.
struct Reaped(std::process::Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn a_standalone_tcp_node_with_its_own_defaults_runs_the_hosts_settings() {
    use std::io::Read;
    // The node as a user starts it: its built-in defaults (watchdog 5 ms, telemetry every
    // 10 steps, heartbeat 1 s), unlike what the host expects of a TCP link.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .unwrap()
        .port();
    let addr = format!("127.0.0.1:{port}");
    let mut node = Reaped(
        std::process::Command::new(env!("CARGO_BIN_EXE_controller-node"))
            .args(["--tcp-listen", &addr])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let scenario = Scenario {
        duration: 0.5,
        ..Scenario::default()
    };
    let opts = options(LinkSpec::Tcp(addr.clone()), None);
    let (mut settings, faults) = link::parse_inject(None, &opts.spec, false).unwrap();
    // The host's defaults for TCP, except a watchdog a loaded CI machine cannot trip.
    assert_eq!(settings.telemetry_every, 1);
    settings.watchdog_ms = 2000.0;
    settings.dead_ms = 0.0;
    let until = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let mut tcp = loop {
        match link::open_stream(&opts, settings.clone(), faults.clone(), &scenario) {
            Ok(l) => break l,
            Err(LinkError::Connect { .. }) if std::time::Instant::now() < until => {
                std::thread::sleep(std::time::Duration::from_millis(50))
            }
            Err(e) => panic!("{e}"),
        }
    };
    let run = fly(&scenario, &mut tcp, |_, _| {}).unwrap();
    println!("{}", tcp.report_text());
    let s = *tcp.stats();
    assert_eq!(run.rows.len() as u64, s.steps);
    assert_eq!((s.answered, s.lost_steps), (s.steps, 0));
    // Every step's telemetry came (the node decimates by the host's 1, not its own 10),
    // and the node's watchdog is the host's.
    assert_eq!(s.telemetry_missing, 0, "{s:?}");
    assert_eq!(s.telemetry_received, s.steps);
    assert_eq!(s.watchdog_answers, 0);
    drop(tcp);
    let _ = node.0.kill();
    let mut log = String::new();
    node.0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut log)
        .unwrap();
    assert!(
        log.contains(
            "configuration committed (watchdog 2000 ms, telemetry every 1 steps, heartbeat 100 ms"
        ),
        "{log}"
    );
    assert!(!log.contains("WATCHDOG"), "{log}");
}

#[test]
fn frames_delayed_beyond_the_retry_period_still_set_up_and_fly() {
    // Every frame held back 25 ms each way, the host retrying after 10 ms: each request
    // reaches the node several times; the node must stage a retransmitted batch once.
    let scenario = Scenario {
        duration: 0.03,
        ..Scenario::default()
    };
    let mut opts = options(LinkSpec::Pipe, None);
    opts.inject = Some("delay_ms=25,step_timeout_ms=1000,telemetry_wait_ms=200".into());
    let (mut settings, faults) =
        link::parse_inject(opts.inject.as_deref(), &opts.spec, false).unwrap();
    settings.node = Some(PathBuf::from(env!("CARGO_BIN_EXE_controller-node")));
    settings.watchdog_ms = 2000.0;
    settings.dead_ms = 0.0;
    // Bit-identity is the claim, not timing: a step given up after 50 ms of a descheduled
    // node (zero torques) would break it on a loaded machine. Retransmission stays at 10 ms.
    settings.step_timeout = std::time::Duration::from_secs(5);
    let mut pipe = link::open_stream(&opts, settings, faults, &scenario).unwrap();
    let run = fly(&scenario, &mut pipe, |_, _| {}).unwrap();
    println!("{}", pipe.report_text());
    let s = *pipe.stats();
    assert_eq!(s.uploads, 1, "{s:?}");
    assert!(s.retransmissions > 0 && pipe.injector().tx_stats().delayed_frames > 0);
    assert_eq!((s.answered, s.lost_steps), (s.steps, 0));
    assert_eq!(run.rows.len() as u64, s.steps);
}
