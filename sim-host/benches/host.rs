//! Criterion benchmarks of the host at the speed of its flight (docs/PERFORMANCE.md): the
//! 25 s paper mission as a campaign flies it (summarized as it goes, no rows kept) and as
//! `sim-host run` does (rows kept, trace.csv written on its writer thread, summary, the
//! figures drawn in parallel). Run:
//! `cargo bench -p sim-host --bench host`; the real-time factor is 25 s / the time.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::hint::black_box;

use controller::Controller;
use criterion::{criterion_group, criterion_main, Criterion};
use sim_core::closed_loop::{fly_each, fly_observed, Verdict};
use sim_core::endpoint::InProcess;
use sim_core::scenario::Scenario;
use sim_core::summary::{summarize, Summarizer};
use sim_host::commands::trace_thread::TraceThread;
use sim_host::results::{write_figures, Finished};

fn host(c: &mut Criterion) {
    let mut g = c.benchmark_group("host");
    g.sample_size(10);
    let s = Scenario::default();
    g.bench_function(
        "campaign flight: 25 s mission, summarized as it goes",
        |b| {
            b.iter(|| {
                let mut ep = InProcess(Controller::new(s.controller).unwrap());
                let mut sum = Summarizer::new(&s);
                let f = fly_each(&s, &mut ep, |_, _, row| {
                    sum.push(row);
                    Verdict::Continue
                })
                .unwrap();
                black_box(sum.finish("ppc", f.capture, f.wall_time).claims.len())
            })
        },
    );
    let dir = std::env::temp_dir().join(format!("sim-host-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    g.bench_function("run: 25 s mission, trace.csv, summary and figures", |b| {
        b.iter(|| {
            let mut ep = InProcess(Controller::new(s.controller).unwrap());
            // As `sim-host run` writes it: formatted on the writer thread.
            let mut trace = TraceThread::create(&dir.join("trace.csv"), false).unwrap();
            let flight = fly_observed(&s, &mut ep, |_, _, row| {
                trace.row(row).unwrap();
                Verdict::Continue
            })
            .unwrap();
            trace.finish().unwrap();
            let summary = summarize(&s, "ppc", &flight.record);
            let run = Finished {
                scenario: s.clone(),
                record: flight.record,
                summary,
            };
            black_box(
                write_figures(&dir, std::slice::from_ref(&run))
                    .unwrap()
                    .len(),
            )
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, host);
criterion_main!(benches);
