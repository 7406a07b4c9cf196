//! Per-step cost harness for deterministic instruction counts on the host.
//!
//! Run under callgrind so that every call of `measured_step` is collected and dumped on
//! its own (docs/PERFORMANCE.md):
//!
//!     valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_step*' \
//!         --dump-after='*measured_step*' --callgrind-out-file=cg.out.%p \
//!         target/release/examples/stepcost ppc
//!
//! Each dump is then one `Controller::step` (or `step_flight`). The harness measures every
//! 50th step of the default mission, every 50th step of the nominal flight on the sensor
//! suite (`scenarios/flight-nominal.toml`: navigation, squeeze regulation and the bounded
//! distribution), then the adversarial cases, and prints the order of the measured calls so
//! the dumps can be labelled.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use controller::{Controller, LawKind, Measurements, NavConfig, NavTelemetry, Output, Sensors};
use sim_core::closed_loop::fly;
use sim_core::endpoint::{Endpoint, Reply};
use sim_core::error::LinkError;
use sim_core::scenario::Scenario;

/// What one measured step is fed: the full state, or the flight suite's frame.
#[derive(Clone, Copy)]
enum Input<'a> {
    Full(&'a Sensors<f64>),
    Flight(u64, &'a Measurements<f64>),
}

#[inline(never)]
fn measured_step(c: &mut Controller<f64>, input: Input<'_>) -> Output<f64> {
    match black_box(input) {
        Input::Full(s) => c.step(s),
        Input::Flight(k, m) => c.step_flight_at(k, m),
    }
}

struct Sampler {
    ctrl: Controller<f64>,
    every: u64,
    labels: Vec<String>,
}

impl Endpoint for Sampler {
    fn exchange(&mut self, k: u64, s: &Sensors<f64>) -> Result<Reply, LinkError> {
        let output = if k.is_multiple_of(self.every) {
            self.labels.push(format!("mission t={:.3}", s.t));
            measured_step(&mut self.ctrl, Input::Full(s))
        } else {
            self.ctrl.step(s)
        };
        Ok(Reply {
            output,
            telemetry: *self.ctrl.telemetry(),
        })
    }

    fn exchange_flight(&mut self, k: u64, m: &Measurements<f64>) -> Result<Reply, LinkError> {
        let output = if k.is_multiple_of(self.every) {
            self.labels.push(format!("flight t={:.3}", m.t));
            measured_step(&mut self.ctrl, Input::Flight(k, m))
        } else {
            self.ctrl.step_flight_at(k, m)
        };
        Ok(Reply {
            output,
            telemetry: *self.ctrl.telemetry(),
        })
    }

    fn navigation(&self) -> Option<NavTelemetry<f64>> {
        Some(self.ctrl.navigation())
    }

    fn configure_navigation(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
        self.ctrl
            .set_navigation(*nav)
            .map_err(LinkError::Navigation)
    }

    fn take_events(&mut self, log: &mut sim_core::endpoint::EventLog) {
        while let Some(e) = self.ctrl.pop_event() {
            log.push(e);
        }
    }
}

fn main() {
    let law = match std::env::args().nth(1).as_deref() {
        Some("pd") => LawKind::Pd,
        _ => LawKind::Ppc,
    };
    let mut scenario = Scenario::default();
    scenario.controller.law = law;
    let mut sampler = Sampler {
        ctrl: Controller::new(scenario.controller).unwrap(),
        every: 50,
        labels: Vec::new(),
    };
    let record = fly(&scenario, &mut sampler, |_, _| {}).unwrap();
    let mut labels = sampler.labels;

    // The nominal flight on the sensor suite: the navigation before the laws.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/flight-nominal.toml");
    let mut flight = Scenario::load(&path).unwrap();
    flight.controller.law = law;
    let mut flown = Sampler {
        ctrl: Controller::new(flight.controller).unwrap(),
        every: 50,
        labels,
    };
    fly(&flight, &mut flown, |_, _| {}).unwrap();
    labels = flown.labels;

    // Adversarial cases from a mid-mission state (t = 10 s), each on a fresh copy.
    let mid = record.rows.iter().find(|r| r.t >= 10.0).unwrap();
    let base = Sensors {
        t: 10.0,
        q: mid.q,
        qd: mid.qd,
        fe: 0.0,
    };
    let mut warm = Controller::new(scenario.controller).unwrap();
    for k in 0..=10_000u32 {
        let mut s = base;
        s.t = f64::from(k) * 1e-3;
        warm.step(&s);
    }
    let next = |mut s: Sensors<f64>| {
        s.t = 10.001;
        s
    };
    let mut cases: Vec<(&str, Controller<f64>, Sensors<f64>)> = Vec::new();
    let mut s = next(base);
    s.q[4] += 0.05; // 5 cm-scale error at mu = 0.01: beyond the funnel edge, clamped
    cases.push(("funnel edge", warm.clone(), s));
    let mut s = next(base);
    s.q[4] = 1e-6; // th2 near its singularity (above the 1e-9 refusal threshold)
    cases.push(("near-singular left elbow", warm.clone(), s));
    let mut s = next(base);
    s.q[7] = 1e-6; // th5 near its singularity
    cases.push(("near-singular right elbow", warm.clone(), s));
    let mut limited = scenario.controller;
    limited.torque_limit = [1.0; 7];
    let mut sat = Controller::new(limited).unwrap();
    for k in 0..=10_000u32 {
        let mut s = base;
        s.t = f64::from(k) * 1e-3;
        sat.step(&s);
    }
    let mut s = next(base);
    s.qd[3] = 1.0;
    cases.push(("saturation", sat, s));
    // The full state's coordinates and rates tracked with the model within the flight
    // profile's limits.
    let mut tracked = scenario.controller;
    tracked.filter.rate_noise = 2e-3;
    tracked.filter.angle_noise = 1e-4;
    tracked.torque_limit = [10.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0];
    let mut trk = Controller::new(tracked).unwrap();
    for k in 0..=10_000u32 {
        let mut s = base;
        s.t = f64::from(k) * 1e-3;
        trk.step(&s);
    }
    cases.push(("tracked", trk, next(base)));
    let mut s = next(base);
    s.qd[5] = f64::NAN;
    cases.push(("fault: NaN input", warm.clone(), s));
    let mut s = next(base);
    s.t = 1.0;
    cases.push(("fault: time backwards", warm.clone(), s));
    let mut s = next(base);
    s.q[4] = 0.0;
    cases.push(("fault: singular (refused)", warm.clone(), s));
    for (label, mut c, mut s) in cases {
        for _ in 0..3 {
            labels.push(label.to_owned());
            black_box(measured_step(&mut c, Input::Full(&s)));
            if s.t > 5.0 {
                s.t += 1e-3;
            }
        }
    }
    for (i, l) in labels.iter().enumerate() {
        println!("{} {}", i + 1, l);
    }
}
