//! Deterministic instruction counts of the host's flight (docs/PERFORMANCE.md, "The host
//! at the speed of its flight"): `plant` takes 1,000 plant steps from the capture state (the
//! plant bench's step), `flight` flies the 25 s paper mission as a campaign does
//! (summarized as it goes), `fly` as the mission bench does (rows kept). Run under
//! callgrind so that only the measured call is counted:
//!
//!     valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured*' \
//!         --callgrind-out-file=cg.out target/release/examples/flightcost plant
//!
//! and divide the total by 1,000 for one plant step.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use controller::model::RobotVector;
use controller::Controller;
use sim_core::closed_loop::{fly, fly_each, Verdict};
use sim_core::endpoint::InProcess;
use sim_core::plant::{default_target_velocity, paper_capture_configuration, Plant, PlantConfig};
use sim_core::scenario::Scenario;
use sim_core::summary::Summarizer;

/// Plant steps measured by `plant`.
const STEPS: usize = 1000;

#[inline(never)]
fn measured_plant(p: &mut Plant, tau: &[f64; 7]) {
    for _ in 0..STEPS {
        p.step(black_box(tau)).unwrap();
    }
}

#[inline(never)]
fn measured_flight(s: &Scenario) -> usize {
    let mut ep = InProcess(Controller::new(s.controller).unwrap());
    let mut sum = Summarizer::new(s);
    let f = fly_each(s, &mut ep, |_, _, row| {
        sum.push(row);
        Verdict::Continue
    })
    .unwrap();
    sum.finish("ppc", f.capture, f.wall_time).claims.len()
}

#[inline(never)]
fn measured_fly(s: &Scenario) -> usize {
    let mut ep = InProcess(Controller::new(s.controller).unwrap());
    fly(s, &mut ep, |_, _| {}).unwrap().rows.len()
}

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "plant".into());
    match what.as_str() {
        "plant" => {
            let (mut plant, _) = Plant::capture(
                PlantConfig::default(),
                &paper_capture_configuration(),
                &RobotVector::zeros(),
                &default_target_velocity(),
            )
            .unwrap();
            measured_plant(&mut plant, &[5.0, 1.0, -1.0, 0.5, -0.5, 1.0, 0.2]);
            // The final state, to compare builds bit for bit.
            let bits: Vec<u64> = plant
                .z()
                .iter()
                .chain(plant.zd().iter())
                .map(|v| v.to_bits())
                .collect();
            println!("{bits:x?}");
        }
        "flight" => println!("{}", black_box(measured_flight(&Scenario::default()))),
        "fly" => println!("{}", black_box(measured_fly(&Scenario::default()))),
        other => panic!("unknown measurement {other:?} (plant, flight, fly)"),
    }
}
