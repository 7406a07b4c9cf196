//! The step's time (issue 20, "Time"): the counted step (`step_at`), the interval checked
//! against the period (`OFF_PERIOD`, the true interval integrated), and no precision
//! cliff in f32.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use controller::mission::paper_capture_configuration;
use controller::real::{c, Real};
use controller::{Config, Controller, Faults, Mode, Output, Sensors};

/// The closed capture configuration at rest, contact force `fe`, in `T`.
fn frame<T: Real>(fe: f64) -> Sensors<T> {
    let q: [f64; 9] = paper_capture_configuration().into();
    let p = Config::<f64>::paper().model;
    let (q, _) =
        controller::model::close_from_left(&p, &q.into(), controller::model::Elbow::Positive)
            .unwrap();
    let q: [f64; 9] = q.into();
    Sensors {
        t: T::zero(),
        q: q.map(c),
        qd: [T::zero(); 9],
        fe: c(fe),
    }
}

fn at<T: Real>(t: T, s: &Sensors<T>) -> Sensors<T> {
    Sensors { t, ..*s }
}

/// A controller driven (Active since 1.5 s) up to step `k` (counted).
fn driving(cfg: Config<f64>, k: u64) -> Controller<f64> {
    let mut ctl = Controller::new(cfg).unwrap();
    let s = frame(0.0);
    for i in 0..=k {
        ctl.step_at(i, &s);
    }
    assert_eq!(ctl.mode(), Mode::Active);
    ctl
}

fn refused<T: Real>(o: &Output<T>) -> bool {
    o.status.faults.contains(Faults::REFUSING)
}

/// In f64 the counted step at `k` is the float step at `t = k dt`, bit for bit (what the
/// node and the simulator's in-process loop rely on), and a float step after a counted
/// one (or the reverse) compares times.
#[test]
fn a_counted_step_is_the_float_step_at_k_dt_bit_for_bit() {
    let (mut counted, mut float) = (
        Controller::new(Config::<f64>::paper()).unwrap(),
        Controller::new(Config::<f64>::paper()).unwrap(),
    );
    let s = frame(0.0);
    for k in 0..3000u64 {
        let dt = float.config().dt;
        let a = counted.step_at(k, &s);
        let b = float.step(&at(k as f64 * dt, &s));
        assert_eq!(a.torques.map(f64::to_bits), b.torques.map(f64::to_bits));
        assert_eq!(a.status, b.status, "k = {k}");
        assert_eq!(counted.telemetry(), float.telemetry());
        assert!(!a.status.faults.contains(Faults::OFF_PERIOD), "k = {k}");
    }
    assert_eq!(counted.mode(), Mode::Active);
    // Mixed: a counted step after a float one compares times.
    let o = counted.step(&at(3.0, &s));
    assert!(!refused(&o) && o.status.faults.is_empty(), "{:?}", o.status);
    let o = counted.step_at(3000, &s);
    assert!(o.status.faults.contains(Faults::TIME_NOT_MONOTONIC));
    let o = counted.step_at(3001, &s);
    assert!(!refused(&o) && !o.status.faults.contains(Faults::OFF_PERIOD));
}

/// A missed cycle (every other count) is flagged, not refused, and integrated over its
/// true interval: every discrete state advances by 2 ms, so the torques are, bit for bit,
/// those of a controller configured with a 2 ms period stepped every count (same times).
#[test]
fn a_missed_cycle_is_flagged_and_integrated_over_its_true_interval() {
    let one = Config::<f64>::paper();
    let mut two = one;
    two.dt = 2.0 * one.dt;
    let (mut skipping, mut slow) = (Controller::new(one).unwrap(), Controller::new(two).unwrap());
    let s = frame(40.0);
    let (mut flagged, mut active) = (0u32, 0u32);
    // The first step has no interval: the nominal period of each. At rest with no force
    // reading it integrates nothing.
    let (a, b) = (
        skipping.step_at(0, &frame(0.0)),
        slow.step_at(0, &frame(0.0)),
    );
    assert_eq!((a, skipping.telemetry()), (b, slow.telemetry()));
    // To 16 s: the start, the stage-2 approach and the contact of stage 3 (impedance loop,
    // contact estimator, network).
    for j in 1..8000u64 {
        let a = skipping.step_at(2 * j, &s);
        let b = slow.step_at(j, &s);
        assert!(!refused(&a), "j = {j}: {:?}", a.status);
        assert_eq!(
            a.torques.map(f64::to_bits),
            b.torques.map(f64::to_bits),
            "j = {j}"
        );
        assert_eq!(skipping.telemetry(), slow.telemetry(), "j = {j}");
        flagged += u32::from(a.status.faults.contains(Faults::OFF_PERIOD));
        active += u32::from(a.status.enabled());
    }
    // Every step but the first (no earlier one to compare with) is off period.
    assert_eq!(flagged, 7999);
    assert_eq!(skipping.counters().get(Faults::OFF_PERIOD), 7999);
    assert!(active > 7000, "{active}");
    assert!(skipping.telemetry().w_norm > 0.0);
    // The states that integrate the interval moved: the admittance (stage 3), the force
    // sensor's bias estimate.
    let tel = skipping.telemetry();
    assert!((tel.xc[2] - tel.x_plan[2]).abs() > 1e-6, "{tel:?}");
    assert!(tel.contact.bias.abs() > 1.0, "{tel:?}");
}

/// The wheel held the last carrier torque over the whole interval: a missed cycle books a
/// second period of it, an early frame half a period less.
#[test]
fn the_wheel_books_the_held_torque_over_the_true_interval() {
    let mut ctl = driving(Config::paper(), 1600);
    let s = frame(0.0);
    let dt = ctl.config().dt;
    let last = ctl.step_at(1601, &s);
    let held = last.torques[0];
    assert!(held.abs() > 1.0, "a carrier torque to book: {held}");
    // Missed cycle: k 1601 -> 1603.
    let before = ctl.wheel_momentum();
    let o = ctl.step_at(1603, &s);
    assert_eq!(o.status.faults, Faults::OFF_PERIOD);
    let want = (before - held * (2.0 * dt - dt)) - o.torques[0] * dt;
    assert_eq!(ctl.wheel_momentum().to_bits(), want.to_bits());
    // Early frame (float time), half a period after the last.
    let (held, before) = (o.torques[0], ctl.wheel_momentum());
    let t = 1603.0 * dt + 0.5 * dt;
    let o = ctl.step(&at(t, &s));
    assert_eq!(o.status.faults, Faults::OFF_PERIOD);
    let interval = t - 1603.0 * dt;
    let want = (before - held * (interval - dt)) - o.torques[0] * dt;
    assert_eq!(ctl.wheel_momentum().to_bits(), want.to_bits());
}

/// Jitter within the tolerance (0.9 and 1.1 periods) is not flagged and not integrated:
/// the wheel books exactly one nominal period; 0.7 and 1.3 periods are flagged.
#[test]
fn jitter_within_the_tolerance_is_neither_flagged_nor_integrated() {
    let mut ctl = driving(Config::paper(), 1600);
    let s = frame(0.0);
    let dt = ctl.config().dt;
    let mut t = 1600.0 * dt;
    for (i, jitter) in [0.9, 1.1, 0.9, 1.1, 0.76, 1.24].into_iter().enumerate() {
        t += jitter * dt;
        let before = ctl.wheel_momentum();
        let o = ctl.step(&at(t, &s));
        assert!(o.status.faults.is_empty(), "{i}: {:?}", o.status);
        assert_eq!(
            ctl.wheel_momentum().to_bits(),
            (before - o.torques[0] * dt).to_bits()
        );
    }
    for jitter in [0.7, 1.3] {
        t += jitter * dt;
        let o = ctl.step(&at(t, &s));
        assert_eq!(o.status.faults, Faults::OFF_PERIOD, "{jitter}");
    }
    // The tolerance is a key: at 0.05, 1.1 periods is off period.
    let mut cfg = Config::paper();
    cfg.input_limits.period_tolerance = 0.05;
    let mut tight = driving(cfg, 1600);
    let o = tight.step(&at(1600.0 * dt + 1.1 * dt, &s));
    assert_eq!(o.status.faults, Faults::OFF_PERIOD);
    for bad in [0.0, 1.0, -0.1, f64::NAN] {
        cfg.input_limits.period_tolerance = bad;
        assert!(Controller::new(cfg).is_err(), "{bad}");
    }
}

/// On counts, a jump beyond `time_jump` periods while driving is refused (20 passes, 21
/// does not), and a count that does not advance or goes back is refused; the refused
/// steps leave the last count, so the next step's interval is from the last taken one.
#[test]
fn counts_that_jump_or_go_back_are_refused_exactly() {
    let mut ctl = driving(Config::paper(), 1600);
    let s = frame(0.0);
    for (k, fault) in [
        (1621, Faults::TIME_JUMP),
        (u64::MAX, Faults::TIME_JUMP),
        (1600, Faults::TIME_NOT_MONOTONIC),
        (3, Faults::TIME_NOT_MONOTONIC),
    ] {
        let o = ctl.step_at(k, &s);
        assert_eq!(o.status.faults, fault, "k = {k}");
        assert!(o.torques.iter().all(|x| *x == 0.0));
        assert_eq!(ctl.mode(), Mode::Active);
    }
    let o = ctl.step_at(1620, &s);
    assert_eq!(o.status.faults, Faults::OFF_PERIOD);
    let o = ctl.step_at(1621, &s);
    assert!(o.status.faults.is_empty(), "{:?}", o.status);
    // In Standby a pause is taken (flagged), its interval capped at time_jump periods.
    let mut idle = Controller::new(Config::<f64>::paper()).unwrap();
    idle.step_at(0, &s);
    let o = idle.step_at(1_000_000_000, &s);
    assert!(o.status.faults.contains(Faults::OFF_PERIOD) && !refused(&o));
}

/// Issue 20: in f32 from t = 16,384 s a float time cannot resolve one period (its ulp is
/// 1.95 ms): the float step refuses about half the steps, alternating with accepted
/// ones, so Safe never latches and the torques chatter. The counted step is exact there.
#[test]
fn the_counted_step_has_no_precision_cliff_in_f32() {
    let s = frame::<f32>(0.0);
    let k0 = 16_384_000u64;
    let mut counted = Controller::new(Config::<f32>::paper()).unwrap();
    let mut float = counted.clone();
    let (mut refused_float, mut off_float, mut zero_float) = (0, 0, 0);
    for k in k0..k0 + 3000 {
        let o = counted.step_at(k, &s);
        assert!(!refused(&o), "k = {k}: {:?}", o.status);
        assert!(!o.status.faults.contains(Faults::OFF_PERIOD), "k = {k}");
        assert!(o.torques.iter().all(|x| x.is_finite()));
        assert_ne!(o.status.mode, Mode::Safe);
        let t = c::<f32>(k as f64) * float.config().dt;
        let o = float.step(&at(t, &s));
        refused_float += usize::from(refused(&o));
        off_float += usize::from(o.status.faults.contains(Faults::OFF_PERIOD));
        zero_float += usize::from(o.torques.iter().all(|x| *x == 0.0));
    }
    assert_eq!(counted.mode(), Mode::Active);
    assert_eq!(counted.counters().get(Faults::REFUSING), 0);
    assert_eq!(counted.counters().get(Faults::OFF_PERIOD), 0);
    // The float step: about half refused (time not advancing), the others off period.
    assert!(refused_float > 1000, "{refused_float} refused");
    assert!(off_float > 1000, "{off_float} off period");
    assert_eq!(zero_float, refused_float);
    assert_ne!(float.mode(), Mode::Safe, "alternating: Safe never latches");
    println!(
        "f32 float time at 16,384 s: {refused_float} of 3000 steps refused, {off_float} off period"
    );
}

/// The flight input: `step_flight_at(k)` is `step_flight` at `t = k dt` bit for bit, and a
/// missed cycle propagates the navigation over its true interval (the attitude advances
/// by the gyro's rate times two periods).
#[test]
fn the_counted_flight_step_is_the_float_one_and_propagates_the_true_interval() {
    use controller::{Fresh, Measurements};
    let s = frame::<f64>(0.0);
    let rate = 0.01;
    let m = |k: u64| Measurements {
        t: k as f64 * 1e-3,
        gyro: rate,
        star: s.q[2] + rate * k as f64 * 1e-3,
        encoders: core::array::from_fn(|j| s.q[3 + j]),
        camera: [0.0; 3],
        fe: 0.0,
        // The star tracker only at the start (it aligns the attitude), then the gyro alone.
        fresh: if k < 100 {
            Fresh(Fresh::ALL.0 & !Fresh::CAMERA.0)
        } else {
            Fresh(Fresh::ALL.0 & !Fresh::CAMERA.0 & !Fresh::STAR.0)
        },
    };
    let mut counted = Controller::new(Config::<f64>::paper()).unwrap();
    let mut float = counted.clone();
    for k in 0..1700u64 {
        let a = counted.step_flight_at(
            k,
            &Measurements {
                t: f64::NAN,
                ..m(k)
            },
        );
        let b = float.step_flight(&m(k));
        assert_eq!(
            a.torques.map(f64::to_bits),
            b.torques.map(f64::to_bits),
            "k = {k}"
        );
        assert_eq!(a.status, b.status, "k = {k}");
        assert_eq!(counted.navigation(), float.navigation(), "k = {k}");
    }
    assert_eq!(counted.mode(), Mode::Active);
    let before = counted.navigation().attitude;
    let o = counted.step_flight_at(1701, &m(1701));
    assert!(
        o.status.faults.contains(Faults::OFF_PERIOD),
        "{:?}",
        o.status
    );
    assert!(!refused(&o));
    let after = counted.navigation().attitude;
    // Propagated with the held rate over 2 ms (no star sample: no correction).
    assert!(
        (after[0] - before[0] - after[1] * 2e-3).abs() < 1e-12,
        "{before:?} -> {after:?}"
    );
    let o = counted.step_flight_at(1701, &m(1701));
    assert!(o.status.faults.contains(Faults::TIME_NOT_MONOTONIC));
}
