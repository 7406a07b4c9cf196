//! Criterion benchmarks of the controller's hot path: one `step()` (PPC and PD) and the
//! model evaluation inside it, at a mid-mission state. Run: `cargo bench -p controller`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use controller::model::closure::{close_from_left, Elbow};
use controller::model::{reduced_model, task_model, RobotVector};
use controller::{Config, Controller, LawKind, Sensors};
use criterion::{criterion_group, criterion_main, Criterion};

/// The capture configuration, closed, with a small motion.
fn state() -> (RobotVector<f64>, RobotVector<f64>) {
    let q0 = controller::mission::paper_capture_configuration();
    let p = controller::model::Params::<f64>::paper();
    let (q, _) = close_from_left(&p, &q0, Elbow::of(&q0)).unwrap();
    let qd = RobotVector::from([0.01, -0.02, 0.001, 0.01, -0.02, 0.01, 0.0, 0.0, 0.0]);
    (q, qd)
}

/// A controller enabled and in stage 2 (impedance loop on), and the time of its next step.
fn enabled(law: LawKind) -> (Controller<f64>, Sensors<f64>) {
    let mut cfg = Config::paper();
    cfg.law = law;
    let mut c = Controller::new(cfg).unwrap();
    let (q, qd) = state();
    let mut s = Sensors {
        t: 0.0,
        q: q.into(),
        qd: qd.into(),
        fe: 0.0,
    };
    for k in 0..6000 {
        s.t = k as f64 * 1e-3;
        c.step(&s);
    }
    (c, s)
}

fn bench(c: &mut Criterion) {
    let p = controller::model::Params::<f64>::paper();
    let (q, qd) = state();
    c.bench_function("model: reduced + task space (f64)", |b| {
        b.iter(|| {
            let r = reduced_model(&p, black_box(&q), black_box(&qd)).unwrap();
            task_model(&p, &q, &qd, &r).unwrap()
        })
    });
    let pf = controller::model::Params::<f32>::paper();
    let (qf, qdf) = (q.map(|v| v as f32), qd.map(|v| v as f32));
    c.bench_function("model: reduced + task space (f32)", |b| {
        b.iter(|| {
            let r = reduced_model(&pf, black_box(&qf), black_box(&qdf)).unwrap();
            task_model(&pf, &qf, &qdf, &r).unwrap()
        })
    });
    for (name, law) in [
        ("step: PPC (f64)", LawKind::Ppc),
        ("step: PD (f64)", LawKind::Pd),
    ] {
        let (mut ctrl, mut s) = enabled(law);
        c.bench_function(name, |b| {
            b.iter(|| {
                s.t += 1e-3;
                black_box(ctrl.step(black_box(&s)))
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(60).measurement_time(std::time::Duration::from_secs(4));
    targets = bench
}
criterion_main!(benches);
