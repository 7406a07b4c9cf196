//! Per-step cost harness for deterministic instruction counts on the host.
//!
//! Run under callgrind so that every call of `measured_step` is collected and dumped on
//! its own (docs/PERFORMANCE.md):
//!
//!     valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_step*' \
//!         --dump-after='*measured_step*' --callgrind-out-file=cg.out.%p \
//!         target/release/examples/stepcost ppc
//!
//! Each dump is then one `Controller::step`. The harness measures every 50th step of the
//! default mission, then the adversarial cases, and prints the order of the measured calls
//! so the dumps can be labelled.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use controller::{Controller, LawKind, Output, Sensors};
use sim_core::closed_loop::fly;
use sim_core::endpoint::{Endpoint, Reply};
use sim_core::error::LinkError;
use sim_core::scenario::Scenario;

#[inline(never)]
fn measured_step(c: &mut Controller<f64>, s: &Sensors<f64>) -> Output<f64> {
    c.step(black_box(s))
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
            measured_step(&mut self.ctrl, s)
        } else {
            self.ctrl.step(s)
        };
        Ok(Reply {
            output,
            telemetry: *self.ctrl.telemetry(),
        })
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
            black_box(measured_step(&mut c, &s));
            if s.t > 5.0 {
                s.t += 1e-3;
            }
        }
    }
    for (i, l) in labels.iter().enumerate() {
        println!("{} {}", i + 1, l);
    }
}
