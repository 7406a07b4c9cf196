//! The flight sensor suite and the navigation filter in closed loop (issue 18): the
//! default mission on the suite at nominal grades meets every claim on the plant's true
//! state; the docking camera makes the encoder offsets observable (the closed chain alone
//! does not in this mission, and the filter stays consistent about it); the attitude
//! filter is consistent with its covariance; the four faults are survived, flagged and
//! counted.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use controller::nav::NavFlags;
use controller::Controller;
use sim_core::closed_loop::{fly, RunRecord};
use sim_core::endpoint::InProcess;
use sim_core::scenario::Scenario;
use sim_core::summary::{summarize, Summary};
use sim_core::world::sensors::delay::Window;
use sim_core::world::sensors::encoders::{EncoderBurst, Frozen};
use sim_core::world::sensors::gyro::BiasStep;
use sim_core::world::sensors::star_tracker::Burst;

/// The shipped nominal flight scenario (`sim-host/scenarios/flight-nominal.toml`: the
/// suite at its nominal grades, the shaped start), changed by `f`.
fn flight(f: impl FnOnce(&mut Scenario)) -> Scenario {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../sim-host/scenarios/flight-nominal.toml");
    let mut s = Scenario::load(&path).unwrap();
    assert!(s.flight.enabled && s.controller.actuators.shaped_start);
    f(&mut s);
    s
}

fn run(s: &Scenario) -> (RunRecord, Summary) {
    let mut ep = InProcess(Controller::new(s.controller).unwrap());
    let record = fly(s, &mut ep, |_, _| {}).unwrap();
    let summary = summarize(s, "test", &record);
    (record, summary)
}

/// Largest |navigation's plug pose - truth| (m, position rows) after `from` s.
fn worst_pose_error(r: &RunRecord, from: f64) -> f64 {
    r.rows
        .iter()
        .filter(|row| row.t >= from)
        .map(|row| {
            let n = row.nav.unwrap();
            (n.x[1] - row.x[1]).abs().max((n.x[2] - row.x[2]).abs())
        })
        .fold(0.0, f64::max)
}

fn flag_steps(r: &RunRecord, flag: NavFlags) -> usize {
    r.rows
        .iter()
        .filter(|row| row.nav.unwrap().estimate.flags.contains(flag))
        .count()
}

#[test]
fn the_default_mission_on_the_flight_suite_meets_every_claim() {
    let (r, s) = run(&flight(|_| {}));
    println!("{}", s.table());
    assert!(s.all_pass(), "{}", s.table());
    assert_eq!(r.rows.iter().filter(|row| row.faults != 0).count(), 0);
    // The estimate against the truth: the plug within 0.3 mm once the motors run.
    let e = worst_pose_error(&r, 1.6);
    assert!(e < 3e-4, "plug pose estimate error {e} m");
    // The attitude within 20 arcsec of the truth after alignment, bias learnt.
    let last = r.rows.last().unwrap();
    let n = last.nav.unwrap();
    assert!((n.estimate.attitude[0] - last.q[2]).abs() < 1e-4);
    assert!((n.estimate.gyro_bias - n.gyro_bias).abs() < 2e-6);
}

#[test]
fn the_camera_recovers_the_offsets_and_the_closure_alone_stays_consistent() {
    let offsets = [1e-4, -1e-4, 1e-4, -1e-4, 1e-4, -1e-4];
    let fly_with = |camera: bool| {
        let s = flight(|s| {
            s.flight.camera.enabled = camera;
            s.flight.encoders.offset = offsets;
            s.flight.encoders.offset_sigma = 0.0;
        });
        let (r, summary) = run(&s);
        assert!(summary.all_pass(), "{}", summary.table());
        let n = r.rows.last().unwrap().nav.unwrap();
        let e: Vec<f64> = (0..6)
            .map(|j| n.estimate.offsets[j] - n.offsets[j])
            .collect();
        println!(
            "camera {camera}: offset errors {e:?}, std {:?}",
            n.estimate.offset_std
        );
        (e, n.estimate.offset_std)
    };
    // With the camera: all six to a fifth of their size (measured: within 8e-6 rad).
    let (e, _) = fly_with(true);
    for (j, e) in e.iter().enumerate() {
        assert!(e.abs() < 2e-5, "offset {j}: error {e} rad");
    }
    // The closure alone (docs/CONTROLLER.md, "Observability"): the docking motion does
    // not make them observable, and the filter says so: its errors stay within three of
    // its standard deviations, which stay near the prior (it neither learns nor locks in).
    let (e, std) = fly_with(false);
    for j in 0..6 {
        assert!(
            e[j].abs() < 3.0 * std[j],
            "offset {j}: {} vs std {}",
            e[j],
            std[j]
        );
        assert!(std[j] > 2e-5, "offset {j}: std {} collapsed", std[j]);
    }
}

#[test]
fn star_tracker_out_for_10_s_in_stage_2() {
    let (r, s) = run(&flight(|s| {
        s.flight.star_tracker.outages = vec![Window {
            from: 5.0,
            to: 15.0,
        }];
    }));
    println!("{}", s.table());
    assert!(
        flag_steps(&r, NavFlags::STAR_STALE) > 9000,
        "stale not flagged"
    );
    assert!(worst_pose_error(&r, 1.6) < 1e-3, "diverged");
    assert!(r.rows.iter().all(|row| row.mode != 2), "safe mode");
    // Judged on the plant's truth: every claim holds through the fault.
    assert!(s.all_pass(), "{}", s.table());
}

#[test]
fn a_gyro_bias_step_of_1e_3_rad_s_at_8_s() {
    let (r, s) = run(&flight(|s| {
        s.flight.gyro.bias_steps = vec![BiasStep {
            at: 8.0,
            size: 1e-3,
        }];
    }));
    println!("{}", s.table());
    let last = r.rows.last().unwrap();
    let n = last.nav.unwrap();
    assert!(
        (n.estimate.gyro_bias - n.gyro_bias).abs() < 2e-5,
        "bias not re-learnt: {} vs {}",
        n.estimate.gyro_bias,
        n.gyro_bias
    );
    assert!(flag_steps(&r, NavFlags::STAR_GATED) + flag_steps(&r, NavFlags::STAR_REACQUIRED) > 0);
    assert!(r.rows.iter().all(|row| row.mode != 2), "safe mode");
    // Judged on the plant's truth: every claim holds through the fault.
    assert!(s.all_pass(), "{}", s.table());
}

#[test]
fn one_encoder_frozen_for_1_s() {
    let (r, s) = run(&flight(|s| {
        s.flight.encoders.frozen = vec![Frozen {
            joint: 1,
            from: 7.0,
            to: 8.0,
        }];
    }));
    println!("{}", s.table());
    assert!(
        flag_steps(&r, NavFlags::ENCODER_FROZEN) > 500,
        "frozen not flagged"
    );
    // The grasp's angle closure finds the stuck reading and gives the joint from the
    // other five (docs/CONTROLLER.md "One encoder lost"); before it, the estimate
    // coasted on the model and diverged (0.34 m).
    assert!(
        flag_steps(&r, NavFlags::ENCODER_CLOSED) >= 990,
        "the closure did not take over"
    );
    let e = worst_pose_error(&r, 1.6);
    println!("worst plug pose estimate error {e} m");
    assert!(e < 1e-3, "estimate off by {e} m");
    assert!(r.rows.iter().all(|row| row.mode != 2), "safe mode");
    assert!(s.all_pass(), "{}", s.table());
}

#[test]
fn a_burst_of_outliers_is_refused_and_counted() {
    let (r, s) = run(&flight(|s| {
        s.flight.star_tracker.outliers = vec![Burst {
            from: 10.0,
            to: 10.3,
            size: 1e-2,
        }];
        s.flight.encoders.outliers = vec![EncoderBurst {
            joint: 0,
            burst: Burst {
                from: 12.0,
                to: 12.005,
                size: 1e-2,
            },
        }];
    }));
    println!("{}", s.table());
    let n = r.rows.last().unwrap().nav.unwrap();
    assert!(
        n.estimate.refused[0] >= 3,
        "star outliers refused {}",
        n.estimate.refused[0]
    );
    assert!(
        n.estimate.refused[1] >= 3,
        "encoder outliers refused {}",
        n.estimate.refused[1]
    );
    assert!(worst_pose_error(&r, 1.6) < 1e-3, "diverged");
    assert!(s.all_pass(), "{}", s.table());
}
