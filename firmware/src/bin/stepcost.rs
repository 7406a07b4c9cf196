//! Step-cost and stack harness: runs `Controller::step` (PPC and PD, the build's scalar)
//! through a fixed, deterministic input sequence and reports per category the instructions
//! per step (min / median / max) and the peak stack use of `step()`.
//!
//! Counting: SysTick on the 25 MHz core clock under QEMU `-icount shift=0` ticks once per
//! 40 guest instructions, so each figure is `ticks * 40` with a resolution of 40
//! instructions (the fixed cost of reading the counter is measured and subtracted).
//! No interrupt is enabled, so nothing but the step runs between the two reads.
//!
//! Categories:
//! - `standby`: motors off before the 1.5 s auto-enable (recorded nominal inputs);
//! - `mission`: the recorded closed-loop mission (sim-host, PPC, default scenario) in four
//!   windows: the enable and funnel convergence (1.45-2.95 s), the force onset (9.9 s),
//!   the stage 2 -> 3 switch (14.9 s) and the end (24.5 s) (`data/mission.bin`);
//! - `funnel-edge`: the tracking error pushed to the funnel boundary, 1 % inside to 1 %
//!   outside (the clamped transformation);
//! - `near-singular`: `th2` or `th5` at 1e-3 .. 2e-9 rad (just above the 1e-9 threshold),
//!   and at 5e-10 (refused: singular);
//! - `saturation`: the mission's first window with every torque limited to 0.05 N m;
//! - `tracked`: the same window with the full state's coordinates and rates tracked with
//!   the model (`filter.rate_noise` 2e-3 rad/s, `filter.angle_noise` 1e-4 rad: the
//!   three-state filter, its longest path) within 10 N m on the carrier and 50 N m on the
//!   joints;
//! - `distribution-worst`: the same window under the flight configuration
//!   (`Config::flight`: the momentum check at enable, the wheel's one-sided bound, the
//!   mismatch observer; the shaped start off, which these limits would refuse) with the
//!   limits at 0.05 N m, so that every step runs all three redistribution passes;
//! - `fault`: NaN / infinite / out-of-range inputs, time going backwards or standing
//!   still, 50 refusals in a row latching Safe, then valid inputs while Safe;
//! - `flight`: `Controller::step_flight` (the navigation, then the laws on its estimate)
//!   in the flight configuration with the squeeze regulator on, over the first window:
//!   the sensor suite's frames made from the recorded state at its nominal rates (gyro,
//!   encoders and force every step, the star tracker at 10 Hz with 100 ms latency, the
//!   camera at 20 Hz with 50 ms latency: every 100th step has every sample fresh).
#![no_std]
#![no_main]

use controller::model::closure::{close_from_left, Elbow};
use controller::model::{task_vector, Params, RobotVector};
use controller::{Config, Controller, Faults, Fresh, LawKind, Measurements, Mode, Output, Sensors};
use cortex_m_rt::entry;
use firmware::stack::{self, Usage};
use firmware::{clock, exit, Scalar, INSTRUCTIONS_PER_TICK, SCALAR};

type S = Scalar;

/// Recorded nominal inputs: per step 19 f32 (q[9], qd[9], fe), see tools/mission_table.py.
static MISSION: &[u8] = include_bytes!("../../data/mission.bin");
const ROW: usize = 19 * 4;
/// (first step = t / 1 ms, steps): must match tools/mission_table.py.
const WINDOWS: [(u32, u32); 4] = [(1450, 1500), (9900, 500), (14900, 500), (24500, 500)];
const DT: f64 = 1e-3;

/// Largest category (samples kept for the median).
const CAP: usize = 3000;

/// Samples of one category.
struct Category {
    name: &'static str,
    samples: [u32; CAP],
    n: usize,
    stack: Usage,
    faults: Faults,
    /// Steps whose torques were scaled down to the limits.
    saturated: u32,
}

impl Category {
    fn new(name: &'static str) -> Self {
        Self {
            name,
            samples: [0; CAP],
            n: 0,
            stack: Usage {
                bytes: 0,
                saturated: false,
            },
            faults: Faults::NONE,
            saturated: 0,
        }
    }

    fn push(&mut self, m: &Measured) {
        if let Some(slot) = self.samples.get_mut(self.n) {
            *slot = m.instructions;
            self.n += 1;
        }
        if m.stack.bytes > self.stack.bytes {
            self.stack = m.stack;
        }
        self.faults |= m.out.status.faults;
        if m.out.status.saturated() {
            self.saturated += 1;
        }
    }

    fn values(&self) -> impl Iterator<Item = u32> + '_ {
        self.samples.iter().take(self.n).copied()
    }

    /// Lower median by bisection on the value (no sort: no index arithmetic to prove).
    fn median(&self) -> u32 {
        let want = (self.n as u32).saturating_add(1) / 2;
        let (mut lo, mut hi) = (0u32, self.values().max().unwrap_or(0));
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            let at_most = self.values().filter(|&v| v <= mid).count() as u32;
            if at_most >= want {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    fn report(&self, law: &'static str) {
        let min = self.values().min().unwrap_or(0);
        let max = self.values().max().unwrap_or(0);
        defmt::println!(
            "STEPCOST scalar={=str} law={=str} category={=str} n={=u32} min={=u32} median={=u32} max={=u32} stack={=u32}{=str} faults={=u32:#x} saturated={=u32}",
            SCALAR,
            law,
            self.name,
            self.n as u32,
            min,
            self.median(),
            max,
            self.stack.bytes as u32,
            if self.stack.saturated { "+(window)" } else { "" },
            self.faults.0,
            self.saturated
        );
    }
}

/// One measured step.
struct Measured {
    out: Output<S>,
    instructions: u32,
    stack: Usage,
}

/// The input of one measured step: the full state, or the flight sensor suite's frame.
#[derive(Clone, Copy)]
enum Input<'a> {
    Full(&'a Sensors<S>),
    Flight(&'a Measurements<S>),
}

/// One full-state step, measured.
fn measured_step(c: &mut Controller<S>, s: &Sensors<S>, overhead: u32) -> Measured {
    measured(c, Input::Full(s), overhead)
}

/// Runs one step with the stack painted below this frame and SysTick read around it.
#[inline(never)]
fn measured(c: &mut Controller<S>, input: Input<'_>, overhead: u32) -> Measured {
    // Each law's steps open with a marker of their own (the profile's tables per law).
    let begin: extern "C" fn() = match c.config().law {
        LawKind::Pd => firmware::stepcost_profile_begin_pd,
        LawKind::Ppc => firmware::stepcost_profile_begin,
    };
    let sp = stack::sp();
    let painted = stack::paint(sp);
    let input = core::hint::black_box(input);
    core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
    let t0 = clock::ticks();
    begin();
    let out = match input {
        Input::Full(s) => c.step(s),
        Input::Flight(m) => c.step_flight(m),
    };
    firmware::stepcost_profile_end();
    let t1 = clock::ticks();
    core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
    let out = core::hint::black_box(out);
    let stack = stack::usage(painted, sp);
    let ticks = clock::elapsed(t0, t1).saturating_sub(overhead);
    Measured {
        out,
        instructions: ticks.saturating_mul(INSTRUCTIONS_PER_TICK),
        stack,
    }
}

/// Ticks of an empty measurement (the counter reads themselves), minimum of a few.
#[inline(never)]
fn counter_overhead() -> u32 {
    let mut best = u32::MAX;
    for _ in 0..8 {
        core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
        let t0 = clock::ticks();
        let t1 = clock::ticks();
        core::sync::atomic::compiler_fence(core::sync::atomic::Ordering::SeqCst);
        best = best.min(clock::elapsed(t0, t1));
    }
    best
}

/// The recorded nominal input of step `j` of `MISSION` at time `t`.
fn recorded(j: usize, t: S) -> Option<Sensors<S>> {
    let row = MISSION.get(j * ROW..(j + 1) * ROW)?;
    let mut v = [0.0 as S; 19];
    for (d, b) in v.iter_mut().zip(row.chunks_exact(4)) {
        *d = f32::from_le_bytes(<[u8; 4]>::try_from(b).unwrap_or([0; 4])) as S;
    }
    let mut s = Sensors {
        t,
        q: [0.0; 9],
        qd: [0.0; 9],
        fe: v[18],
    };
    for (d, x) in s.q.iter_mut().zip(v.iter()) {
        *d = *x;
    }
    for (d, x) in s.qd.iter_mut().zip(v.iter().skip(9)) {
        *d = *x;
    }
    Some(s)
}

/// Every recorded step `(j, t)` of window `w`.
fn window(w: usize) -> impl Iterator<Item = (usize, S)> {
    let before: u32 = WINDOWS.iter().take(w).map(|&(_, n)| n).sum();
    let (start, n) = WINDOWS.get(w).copied().unwrap_or((0, 0));
    (0..n).map(move |i| ((before + i) as usize, ((start + i) as f64 * DT) as S))
}

fn config(law: LawKind) -> Config<S> {
    let mut cfg = Config::<S>::paper();
    cfg.law = law;
    // The windows jump the clock forward while driving: the time-jump limit is lifted
    // (its check costs the same either way).
    cfg.input_limits.time_jump = 1e9;
    cfg
}

/// `base` moved along a fixed direction of the left arm and the base (`scale` = 1: 0.05
/// rad), re-closed so that the chain stays consistent; the target, and so the task-space
/// error, moves with it.
fn perturbed(base: &Sensors<S>, scale: S) -> Sensors<S> {
    let p = Params::<S>::paper();
    let dir: [S; 9] = [0.0, 0.0, 0.3, 1.0, -0.7, 0.0, 0.0, 0.0, 0.0];
    let mut q = base.q;
    for (x, d) in q.iter_mut().zip(dir) {
        *x += 0.05 * scale * d;
    }
    let qv = RobotVector::from(q);
    let q = match close_from_left(&p, &qv, Elbow::of(&qv)) {
        Ok((closed, _)) => closed.into(),
        Err(_) => q,
    };
    Sensors { q, ..*base }
}

fn margin_at(base: &Controller<S>, s: &Sensors<S>) -> S {
    base.clone().step(s).status.funnel_margin
}

/// A category of its own configuration (torque limits, a filter's or an estimator's
/// settings, ...): the recorded mission's window `w` flown from the start by a fresh
/// controller with `cfg`, its active steps measured. A feature whose worst case needs its
/// own settings adds one line in `run_law`: `finish(&replayed("name", cfg, w, overhead), ..)`
/// (docs/PERFORMANCE.md, "Adding a category"); `tools/summary.py` reports any category.
fn replayed(name: &'static str, cfg: Config<S>, w: usize, overhead: u32) -> Category {
    let mut cat = Category::new(name);
    if let Ok(mut c) = Controller::new(cfg) {
        for (j, t) in window(w) {
            if let Some(s) = recorded(j, t) {
                let m = measured_step(&mut c, &s, overhead);
                if m.out.status.mode == Mode::Active {
                    cat.push(&m);
                }
            }
        }
    }
    cat
}

/// Star tracker and camera latencies (steps) and periods (steps) of the nominal suite
/// (`NavConfig::nominal`, docs/MODEL.md "Flight sensor suite").
const STAR: (usize, usize) = (100, 100);
const CAMERA: (usize, usize) = (50, 50);

/// The flight sensor suite's frame at step `i` of a window (recorded step `j`, time
/// `t`): gyro, encoders and force as recorded; the star tracker's and the camera's samples
/// those of their latency before (the window's first step at its start), fresh at their
/// rates. Noise-free: the filter's work per step does not depend on the values.
fn suite(i: usize, j: usize, t: S, p: &Params<S>) -> Option<Measurements<S>> {
    let now = recorded(j, t)?;
    let first = j.saturating_sub(i);
    let star = recorded(first + i.saturating_sub(STAR.0), t)?;
    let seen = recorded(first + i.saturating_sub(CAMERA.0), t)?;
    let x = task_vector(p, &RobotVector::from(seen.q));
    let mut fresh = Fresh(Fresh::GYRO.0 | Fresh::FORCE.0);
    for e in 0..6 {
        fresh.0 |= Fresh::encoder(e).0;
    }
    if i % STAR.1 == 0 {
        fresh.0 |= Fresh::STAR.0;
    }
    if i % CAMERA.1 == 0 {
        fresh.0 |= Fresh::CAMERA.0;
    }
    Some(Measurements {
        t,
        gyro: now.qd[2],
        star: star.q[2],
        encoders: [now.q[3], now.q[4], now.q[5], now.q[6], now.q[7], now.q[8]],
        camera: [x[1], x[2], x[3]],
        fe: now.fe,
        fresh,
    })
}

/// Runs every category for one law; returns the largest step cost seen.
fn run_law(law: LawKind, name: &'static str, overhead: u32, ok: &mut bool) -> u32 {
    let mut worst = 0u32;
    let finish = |c: &Category, worst: &mut u32, ok: &mut bool| {
        c.report(name);
        *worst = (*worst).max(c.values().max().unwrap_or(0));
        if c.stack.saturated {
            *ok = false;
        }
    };

    // Nominal: the recorded mission; the controller carries on across the windows (time
    // jumps forward, which the controller accepts).
    let Ok(mut ctrl) = Controller::new(config(law)) else {
        defmt::println!("paper configuration refused");
        *ok = false;
        return 0;
    };
    let mut standby = Category::new("standby");
    let mut nominal = Category::new("mission");
    let mut base: Option<(Controller<S>, Sensors<S>)> = None;
    for w in 0..WINDOWS.len() {
        for (j, t) in window(w) {
            let Some(s) = recorded(j, t) else { continue };
            let m = measured_step(&mut ctrl, &s, overhead);
            if m.out.status.mode == Mode::Standby {
                standby.push(&m);
            } else {
                nominal.push(&m);
            }
        }
        if w == 0 {
            // The adversarial cases start from the end of the first window: active,
            // funnel converged, RBF weights trained.
            let (j, t) = window(0).last().unwrap_or((0, 0.0));
            if let Some(s) = recorded(j, t) {
                base = Some((ctrl.clone(), s));
            }
        }
    }
    finish(&standby, &mut worst, ok);
    finish(&nominal, &mut worst, ok);
    let refusing = nominal.faults.0 & Faults::REFUSING.0;
    if refusing != 0 {
        defmt::println!(
            "nominal mission refused steps: faults {=u32:#x}",
            nominal.faults.0
        );
        *ok = false;
    }
    let Some((base, last)) = base else {
        *ok = false;
        return worst;
    };
    let next = |k: u32| Sensors {
        t: last.t + (k as S) * (DT as S),
        ..last
    };

    // Funnel edge: find the perturbation that puts the error on the funnel boundary
    // (bisection on the margin), then sweep 1 % inside to 1 % outside of it.
    let s1 = next(1);
    let mut hi: S = 1.0;
    while margin_at(&base, &perturbed(&s1, hi)) > 0.0 && hi < 64.0 {
        hi *= 2.0;
    }
    let mut lo: S = 0.0;
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if margin_at(&base, &perturbed(&s1, mid)) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut edge = Category::new("funnel-edge");
    for k in 0..200u32 {
        let scale = lo * (0.99 + 0.02 * (k as S) / 199.0);
        let mut c = base.clone();
        edge.push(&measured_step(&mut c, &perturbed(&s1, scale), overhead));
    }
    finish(&edge, &mut worst, ok);

    // Near-singular arms: th2 (q[4], left elbow) or th5 (q[7], right elbow) near 0, five
    // steps each; the last value is below the 1e-9 threshold (refused as singular).
    let mut singular = Category::new("near-singular");
    for joint in [4usize, 7] {
        for v in [1e-3, 1e-5, 1e-7, 1e-8, 2e-9, 5e-10] {
            let mut c = base.clone();
            for k in 1..=5u32 {
                let mut s = next(k);
                if let Some(x) = s.q.get_mut(joint) {
                    *x = v as S;
                }
                singular.push(&measured_step(&mut c, &s, overhead));
            }
        }
    }
    finish(&singular, &mut worst, ok);

    // Saturation: the first window with every torque limited to 0.05 N m.
    let mut cfg = config(law);
    cfg.torque_limit = [0.05; 7];
    finish(&replayed("saturation", cfg, 0, overhead), &mut worst, ok);

    // The full state's coordinates and rates tracked with the model (`filter.rate_noise`,
    // `filter.angle_noise`) within the flight profile's limits: the first window.
    let mut cfg = config(law);
    cfg.filter.rate_noise = 2e-3;
    cfg.filter.angle_noise = 1e-4;
    cfg.torque_limit = [10.0, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0];
    finish(&replayed("tracked", cfg, 0, overhead), &mut worst, ok);

    // Squeeze regulation on (docs/CONTROLLER.md): the first window.
    let mut cfg = config(law);
    cfg.squeeze.enabled = true;
    let mut squeeze = Category::new("squeeze");
    if let Ok(mut c) = Controller::new(cfg) {
        for (j, t) in window(0) {
            if let Some(s) = recorded(j, t) {
                let m = measured_step(&mut c, &s, overhead);
                if m.out.status.mode == Mode::Active {
                    squeeze.push(&m);
                }
            }
        }
    }
    finish(&squeeze, &mut worst, ok);

    // The bounded distribution's worst case: the flight configuration, all three passes.
    let mut flight = Config::<S>::flight();
    flight.law = law;
    flight.torque_limit = [0.05; 7];
    // At these limits the shaped start would be refused (no transition fits before
    // stage 2): its cost at enable is one step's, the passes are every step's.
    flight.actuators.shaped_start = false;
    let mut dist = Category::new("distribution-worst");
    if let Ok(mut c) = Controller::new(flight) {
        for (j, t) in window(0) {
            if let Some(s) = recorded(j, t) {
                let m = measured_step(&mut c, &s, overhead);
                if m.out.status.mode == Mode::Active {
                    dist.push(&m);
                }
            }
        }
    }
    finish(&dist, &mut worst, ok);

    // The flight input: the navigation, then the laws, in the flight configuration with
    // the squeeze regulator on (the most every step does).
    let mut cfg = Config::<S>::flight();
    cfg.law = law;
    cfg.squeeze.enabled = true;
    let p = Params::<S>::paper();
    let mut nav = Category::new("flight");
    if let Ok(mut c) = Controller::new(cfg) {
        for (i, (j, t)) in window(0).enumerate() {
            if let Some(m) = suite(i, j, t, &p) {
                let m = measured(&mut c, Input::Flight(&m), overhead);
                if m.out.status.mode == Mode::Active {
                    nav.push(&m);
                }
            }
        }
    }
    finish(&nav, &mut worst, ok);

    // Faults: refused inputs of every kind, then refusals up to the Safe latch, then valid
    // inputs while latched Safe.
    let mut fault = Category::new("fault");
    let mut c = base.clone();
    let nan = S::NAN;
    let mut k = 1u32;
    let mut bad: [Sensors<S>; 9] = [next(k); 9];
    bad[0].q[0] = nan;
    bad[1].q[4] = nan;
    bad[2].qd[8] = nan;
    bad[3].fe = nan;
    bad[4].q[2] = S::INFINITY;
    bad[5].q[0] = 1e5;
    bad[6].qd[3] = 1e3;
    bad[7].t = last.t - 0.5; // backwards
    bad[8].t = last.t; // standing still
    for s in &bad {
        fault.push(&measured_step(&mut c, s, overhead));
    }
    for _ in 0..50 {
        let mut s = next(k);
        s.q[3] = nan;
        fault.push(&measured_step(&mut c, &s, overhead));
    }
    for _ in 0..50 {
        k += 1;
        fault.push(&measured_step(&mut c, &next(k), overhead));
    }
    if c.mode() != Mode::Safe {
        defmt::println!("fault sequence did not latch Safe");
        *ok = false;
    }
    finish(&fault, &mut worst, ok);
    worst
}

#[entry]
fn main() -> ! {
    firmware::panic_detection_canary();
    let Some(cp) = cortex_m::Peripherals::take() else {
        exit(2)
    };
    // No interrupts: nothing but the step runs between the counter reads.
    clock::start(cp.SYST);
    let overhead = counter_overhead();
    defmt::println!(
        "STEPCOST-SETUP scalar={=str} instructions_per_tick={=u32} overhead_ticks={=u32} stack_window={=u32}",
        SCALAR,
        INSTRUCTIONS_PER_TICK,
        overhead,
        stack::WINDOW as u32
    );
    let mut ok = true;
    for (law, name) in [(LawKind::Ppc, "ppc"), (LawKind::Pd, "pd")] {
        let worst = run_law(law, name, overhead, &mut ok);
        defmt::println!(
            "STEPCOST-WORST scalar={=str} law={=str} max={=u32}",
            SCALAR,
            name,
            worst
        );
    }
    exit(if ok { 0 } else { 1 })
}
