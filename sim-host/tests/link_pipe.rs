//! The closed loop with the controller in a separate process (`controller-node` over a
//! pipe), lockstep, f64 wire: the same trace as in process, bit for bit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use controller::Controller;
use sim_host::closed_loop::{fly, InProcess};
use sim_host::link::{self, LinkOptions, LinkSpec};
use sim_host::scenario::Scenario;
use sim_host::summary::summarize;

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
    assert!(err.contains("cannot start"), "{err}");
}
