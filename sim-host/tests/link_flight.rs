//! The flight sensor suite across the link: the controller in a separate process
//! (`controller-node` over a pipe), lockstep, f64 wire, flying the nominal suite
//! (`flight-nominal.toml`) on FlightFrame messages: the same flight as in process, bit
//! for bit, with the navigation's estimate on the wire (protocol version 4).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;

use controller::Controller;
use sim_core::closed_loop::fly;
use sim_core::endpoint::InProcess;
use sim_core::link::{self, LinkOptions, LinkSpec};
use sim_core::scenario::Scenario;
use sim_core::summary::summarize;

fn flight_nominal() -> Scenario {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/flight-nominal.toml");
    Scenario::load(&path).unwrap()
}

#[test]
fn the_flight_suite_over_the_pipe_flies_the_in_process_mission_bit_for_bit() {
    let scenario = flight_nominal();
    assert!(scenario.flight.enabled);
    let mut reference = InProcess(Controller::new(scenario.controller).unwrap());
    let expected = fly(&scenario, &mut reference, |_, _| {}).unwrap();

    let opts = LinkOptions {
        spec: LinkSpec::Pipe,
        record: None,
        inject: None,
        paced: false,
    };
    let (mut settings, faults) = link::parse_inject(None, &opts.spec, false).unwrap();
    settings.node = Some(PathBuf::from(env!("CARGO_BIN_EXE_controller-node")));
    // Bit-identity is the claim, not timing (a loaded machine must not trip the watchdog
    // or give a step up).
    settings.watchdog_ms = 2000.0;
    settings.dead_ms = 0.0;
    settings.step_timeout = std::time::Duration::from_secs(5);
    let mut pipe = link::open_stream(&opts, settings, faults, &scenario).unwrap();
    let got = fly(&scenario, &mut pipe, |_, _| {}).unwrap();
    println!("{}", pipe.report_text());

    assert_eq!(got.rows.len(), expected.rows.len());
    let mut compared = 0u64;
    for (a, b) in got.rows.iter().zip(&expected.rows) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.tau), bits(&b.tau), "torques at t = {}", a.t);
        assert_eq!(bits(&a.q), bits(&b.q), "q at t = {}", a.t);
        assert_eq!(bits(&a.qd), bits(&b.qd), "qd at t = {}", a.t);
        assert_eq!((a.stage, a.faults, a.mode), (b.stage, b.faults, b.mode));
        // The estimate crosses as f32, every step on the pipe (telemetry every step).
        let (na, nb) = (a.nav.unwrap(), b.nav.unwrap());
        let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * (1.0 + y.abs());
        for j in 0..6 {
            assert!(
                close(na.estimate.joints[j], nb.estimate.joints[j], 1e-6),
                "t = {} j {j}: {} vs {}",
                a.t,
                na.estimate.joints[j],
                nb.estimate.joints[j]
            );
            assert!(close(na.estimate.offsets[j], nb.estimate.offsets[j], 1e-6));
            assert!(close(
                na.estimate.offset_std[j],
                nb.estimate.offset_std[j],
                1e-6
            ));
        }
        assert!(close(
            na.estimate.attitude[0],
            nb.estimate.attitude[0],
            1e-6
        ));
        assert!(close(na.estimate.gyro_bias, nb.estimate.gyro_bias, 1e-6));
        assert_eq!(na.estimate.flags, nb.estimate.flags, "t = {}", a.t);
        // What the wire does not carry is not invented.
        assert!(na.estimate.joint_std.iter().all(|v| v.is_nan()));
        compared += 1;
    }
    assert_eq!(compared, expected.rows.len() as u64);
    let s = pipe.stats();
    assert_eq!((s.answered, s.lost_steps), (s.steps, 0));
    assert_eq!(s.navigation_received, s.steps, "{s:?}");
    // Judged on the plant's truth: every claim, as in process.
    let summary = summarize(&scenario, "pipe", &got);
    let reference_summary = summarize(&scenario, "ppc", &expected);
    assert!(
        reference_summary.all_pass(),
        "{}",
        reference_summary.table()
    );
    assert!(summary.all_pass(), "{}", summary.table());
}
