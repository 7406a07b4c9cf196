//! The controller's reaction to bad input and edge cases: garbage sensor frames (10^5,
//! property-based), safe mode, funnel edge, initial error outside the funnel, and the
//! configuration validator.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use controller::config::{ConfigErrorReason, InitialFunnelPolicy};
use controller::mission::paper_capture_configuration;
use controller::{Command, Config, Controller, Faults, Mode, Sensors};
use proptest::prelude::*;

fn nominal_sensors(t: f64) -> Sensors<f64> {
    let q: [f64; 9] = paper_capture_configuration().into();
    let p = Config::<f64>::paper().model;
    let (q, _) =
        controller::model::close_from_left(&p, &q.into(), controller::model::Elbow::Positive)
            .unwrap();
    Sensors {
        t,
        q: q.into(),
        qd: [0.0; 9],
        fe: 0.0,
    }
}

/// Active since 1.5 s, at 1.6 s. The tests that use it jump the clock on purpose (to a
/// funnel width, a stage), so its time-jump limit is off; the limit has its own test.
fn enabled_controller() -> Controller<f64> {
    let mut cfg = Config::paper();
    cfg.input_limits.time_jump = 1e9;
    let mut c = Controller::new(cfg).unwrap();
    for k in 0..=1600 {
        c.step(&nominal_sensors(k as f64 * 1e-3));
    }
    assert_eq!(c.mode(), Mode::Active);
    c
}

/// Any f64, with the special values over-represented.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -5.0..5.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(0.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 100_000, failure_persistence: None, ..ProptestConfig::default() })]

    /// 10^5 random or garbage frames on an enabled controller: never a panic, always
    /// finite torques, a refused frame always gives the safe (zero) output, and a
    /// non-finite value is always flagged.
    #[test]
    fn step_never_panics_and_always_outputs_finite_torques(
        good_time in proptest::bool::weighted(0.8),
        dt in any_value(),
        q in proptest::array::uniform9(any_value()),
        qd in proptest::array::uniform9(any_value()),
        fe in any_value(),
        near_nominal in any::<bool>(),
    ) {
        thread_local! {
            static CTRL: std::cell::RefCell<(Controller<f64>, f64)> = std::cell::RefCell::new((enabled_controller(), 1.6));
        }
        CTRL.with(|cell| {
            let (c, clock) = &mut *cell.borrow_mut();
            // Most frames advance time (so they reach the control law); some carry garbage time.
            let t = if good_time { *clock += 1e-3; *clock } else { *clock + dt };
            // Half the frames are plausible states near the nominal one, half anything.
            let base = nominal_sensors(t);
            let frame = if near_nominal {
                let jitter = |x: f64, lim: f64| if x.is_finite() { x.clamp(-lim, lim) } else { x };
                Sensors {
                    t,
                    q: core::array::from_fn(|i| base.q[i] + jitter(q[i], 1.0) * 0.3),
                    qd: core::array::from_fn(|i| jitter(qd[i], 5.0)),
                    fe: jitter(fe, 100.0),
                }
            } else {
                Sensors { t, q, qd, fe }
            };
            let out = c.step(&frame);
            prop_assert!(out.torques.iter().all(|t| t.is_finite()), "non-finite torque for {frame:?}");
            if out.status.faults.contains(Faults::REFUSING) || out.status.mode != Mode::Active {
                prop_assert!(out.torques.iter().all(|t| *t == 0.0));
            }
            if !frame.q.iter().chain(&frame.qd).chain([frame.t, frame.fe].iter()).all(|v| v.is_finite()) {
                prop_assert!(out.status.faults.contains(Faults::INPUT_NON_FINITE));
            }
            // Keep the controller usable for the next case.
            if c.mode() == Mode::Safe {
                c.command(Command::Reset);
                c.command(Command::Enable);
            }
            Ok(())
        })?;
    }
}

#[test]
fn refused_frames_are_counted_and_latch_safe_mode_after_the_fault_limit() {
    let mut c = enabled_controller();
    let limit = c.config().fault_limit;
    let mut bad = nominal_sensors(2.0);
    bad.qd[4] = f64::NAN;
    for i in 0..limit {
        bad.t = 2.0 + f64::from(i) * 1e-3;
        let out = c.step(&bad);
        assert!(out.torques.iter().all(|t| *t == 0.0));
        assert!(out.status.faults.contains(Faults::INPUT_NON_FINITE));
    }
    assert_eq!(c.mode(), Mode::Safe);
    assert_eq!(c.counters().get(Faults::INPUT_NON_FINITE), limit);
    assert_eq!(c.counters().get(Faults::SAFE_MODE), 1);
    // Good frames do not leave safe mode by themselves.
    let out = c.step(&nominal_sensors(3.0));
    assert_eq!(out.status.mode, Mode::Safe);
    assert!(out.torques.iter().all(|t| *t == 0.0));
    // Reset clears the latch but does not restart the motors; an Enable does.
    c.command(Command::Reset);
    let out = c.step(&nominal_sensors(3.001));
    assert_eq!(out.status.mode, Mode::Standby);
    assert!(out.status.latched.is_empty());
    c.command(Command::Enable);
    assert_eq!(c.step(&nominal_sensors(3.002)).status.mode, Mode::Active);
}

/// Issue 20, item 1: auto-enable acts once, from the initial Standby; after Safe, Reset,
/// Disable or a configuration load that follows one of them, only an Enable starts the
/// motors, and every start is counted.
#[test]
fn safe_mode_is_left_only_on_command() {
    let standby_for = |c: &mut Controller<f64>, from: f64| {
        for k in 0..200 {
            let out = c.step(&nominal_sensors(from + f64::from(k) * 1e-3));
            assert_eq!(out.status.mode, Mode::Standby, "t = {from} + {k} ms");
            assert!(out.torques.iter().all(|t| *t == 0.0));
        }
    };
    // A configuration load in the initial Standby keeps the auto-enable (the host's
    // link setup and the C application's table load rely on it).
    let mut c = Controller::new(Config::paper()).unwrap();
    c.step(&nominal_sensors(0.0));
    c.reconfigure(Config::paper()).unwrap();
    assert_eq!(c.step(&nominal_sensors(1.5)).status.mode, Mode::Active);
    assert_eq!(c.activations(), 1);

    // Safe, then Reset: Standby, well past motor_start, until Enable.
    c.command(Command::Safe);
    assert_eq!(c.step(&nominal_sensors(1.6)).status.mode, Mode::Safe);
    c.command(Command::Enable);
    assert_eq!(
        c.step(&nominal_sensors(1.601)).status.mode,
        Mode::Safe,
        "Enable in Safe is ignored"
    );
    c.command(Command::Reset);
    standby_for(&mut c, 1.7);
    // A configuration load after it does not re-arm the auto-enable either.
    c.reconfigure(Config::paper()).unwrap();
    standby_for(&mut c, 2.0);
    assert_eq!(c.activations(), 1);
    c.command(Command::Enable);
    assert_eq!(c.step(&nominal_sensors(2.5)).status.mode, Mode::Active);
    assert_eq!(c.activations(), 2);

    // Disable, then a configuration load: Standby until Enable.
    c.command(Command::Disable);
    c.reconfigure(Config::paper()).unwrap();
    standby_for(&mut c, 2.6);
    c.command(Command::Enable);
    assert_eq!(c.step(&nominal_sensors(2.9)).status.mode, Mode::Active);
    assert_eq!(c.activations(), 3);

    // Reset in the initial Standby ends it too; so does a latched Safe.
    let mut c = Controller::new(Config::paper()).unwrap();
    c.command(Command::Reset);
    standby_for(&mut c, 1.5);
    let mut c = Controller::new(Config::paper()).unwrap();
    let mut bad = nominal_sensors(0.0);
    bad.qd[0] = f64::NAN;
    for k in 0..c.config().fault_limit {
        bad.t = f64::from(k) * 1e-3;
        c.step(&bad);
    }
    assert_eq!(c.mode(), Mode::Safe);
    c.command(Command::Reset);
    standby_for(&mut c, 1.5);
    assert_eq!(c.activations(), 0);
    // Without auto_enable, the initial Standby waits for Enable as well.
    let mut cfg = Config::paper();
    cfg.auto_enable = false;
    let mut c = Controller::new(cfg).unwrap();
    standby_for(&mut c, 1.5);
    c.command(Command::Enable);
    assert_eq!(c.step(&nominal_sensors(1.8)).status.mode, Mode::Active);
}

#[test]
fn out_of_range_and_time_faults_are_distinguished() {
    let mut c = enabled_controller();
    let mut f = nominal_sensors(2.0);
    f.qd[0] = 1e3;
    assert!(c
        .step(&f)
        .status
        .faults
        .contains(Faults::INPUT_OUT_OF_RANGE));
    // Taken; 401 periods after the last taken step (1.6 s, the jump limit lifted): off
    // period, not refused.
    let ok = c.step(&nominal_sensors(2.001));
    assert_eq!(
        ok.status.faults,
        Faults::OFF_PERIOD,
        "{:?}",
        ok.status.faults
    );
    let again = c.step(&nominal_sensors(2.001));
    assert!(again.status.faults.contains(Faults::TIME_NOT_MONOTONIC));
    let mut sing = nominal_sensors(2.002);
    sing.q[4] = 0.0; // th2 = 0: left arm stretched, JBt singular
    assert!(c.step(&sing).status.faults.contains(Faults::MODEL_SINGULAR));
    let mut sing = nominal_sensors(2.003);
    sing.q[7] = 0.0; // th5 = 0: right arm stretched
    assert!(c.step(&sing).status.faults.contains(Faults::MODEL_SINGULAR));
}

#[test]
fn an_error_at_the_funnel_edge_is_clamped_flagged_and_finite() {
    let mut c = enabled_controller();
    let mut f = nominal_sensors(4.0);
    // 5 cm off in yBt at t = 4 s, where mu = 0.01: far outside the funnel.
    f.q[4] += 0.02;
    f.q[5] -= 0.02;
    let out = c.step(&f);
    assert!(out.status.faults.contains(Faults::FUNNEL_EDGE));
    assert!(out.status.funnel_margin < 0.0);
    assert!(out.torques.iter().all(|t| t.is_finite()));
    assert!(
        out.torques.iter().any(|t| *t != 0.0),
        "the controller keeps pushing back"
    );
}

#[test]
fn an_initial_error_outside_the_funnel_widens_mu0_or_is_clamped_as_configured() {
    let mut cfg = Config::paper();
    cfg.funnel.mu0 = 0.02; // smaller than the drift error at 1.5 s
    let far = |c: &mut Controller<f64>| {
        let mut last = None;
        for k in 0..=1500 {
            let mut f = nominal_sensors(k as f64 * 1e-3);
            f.q[4] += 0.05;
            f.q[5] -= 0.05;
            last = Some(c.step(&f));
        }
        (last.unwrap(), c.telemetry().mu)
    };
    let mut widen = Controller::new(cfg).unwrap();
    let (out, mu) = far(&mut widen);
    assert!(out.status.faults.contains(Faults::FUNNEL_WIDENED));
    assert!(mu > 0.02 && out.status.funnel_margin > 0.0);
    cfg.funnel.initial_policy = InitialFunnelPolicy::Clamp;
    let mut clamp = Controller::new(cfg).unwrap();
    let (out, mu) = far(&mut clamp);
    assert!(!out.status.faults.contains(Faults::FUNNEL_WIDENED));
    assert!(out.status.faults.contains(Faults::FUNNEL_EDGE));
    assert_eq!(mu, 0.02);
}

#[test]
fn safe_and_disable_commands_zero_the_torques() {
    let mut c = enabled_controller();
    assert!(c.step(&nominal_sensors(2.0)).status.enabled());
    c.command(Command::Disable);
    let out = c.step(&nominal_sensors(2.001));
    assert_eq!(out.status.mode, Mode::Standby);
    assert!(out.torques.iter().all(|t| *t == 0.0));
    // Auto-enable is spent: it stays off until commanded.
    assert_eq!(c.step(&nominal_sensors(2.002)).status.mode, Mode::Standby);
    c.command(Command::Enable);
    assert_eq!(c.step(&nominal_sensors(2.0025)).status.mode, Mode::Active);
    c.command(Command::Safe);
    let out = c.step(&nominal_sensors(2.003));
    assert_eq!(out.status.mode, Mode::Safe);
    assert!(out.torques.iter().all(|t| *t == 0.0));
    assert!(
        c.reconfigure(Config::paper()).is_ok(),
        "reconfigure allowed in safe mode"
    );
}

#[test]
fn the_configuration_validator_names_the_bad_field() {
    let check = |f: &dyn Fn(&mut Config<f64>), field: &str, reason: ConfigErrorReason| {
        let mut c = Config::paper();
        f(&mut c);
        let e = c.validated().unwrap_err();
        assert_eq!((e.field, e.reason), (field, reason), "{e}");
        assert!(Controller::new(c).is_err());
        assert!(e.to_string().contains(field));
    };
    check(
        &|c| c.funnel.mu0 = 0.005,
        "funnel.mu0",
        ConfigErrorReason::Inconsistent,
    );
    check(
        &|c| c.funnel.mu_inf = f64::NAN,
        "funnel.mu_inf",
        ConfigErrorReason::NonFinite,
    );
    check(
        &|c| c.funnel.kappa_hi[2] = 0.0,
        "funnel.kappa_hi[2]",
        ConfigErrorReason::NonPositive,
    );
    check(
        &|c| c.funnel.edge = 1.0,
        "funnel.edge",
        ConfigErrorReason::OutOfRange,
    );
    check(
        &|c| c.ppc.k[0] = -15.0,
        "ppc.k[0]",
        ConfigErrorReason::NonPositive,
    );
    check(
        &|c| c.ppc.slope[3] = 0.0,
        "ppc.slope[3]",
        ConfigErrorReason::NonPositive,
    );
    check(
        &|c| c.rbf.width = f64::INFINITY,
        "rbf.width",
        ConfigErrorReason::NonFinite,
    );
    check(
        &|c| c.impedance.mass[1] = 0.0,
        "impedance.mass[1]",
        ConfigErrorReason::NonPositive,
    );
    check(
        &|c| c.pd.kd[0] = -1.0,
        "pd.kd[0]",
        ConfigErrorReason::Negative,
    );
    check(
        &|c| c.torque_limit[4] = f64::NAN,
        "torque_limit[4]",
        ConfigErrorReason::NonFinite,
    );
    check(
        &|c| c.torque_limit[4] = 0.0,
        "torque_limit[4]",
        ConfigErrorReason::NonPositive,
    );
    check(&|c| c.dt = 0.0, "dt", ConfigErrorReason::NonPositive);
    check(
        &|c| c.model.links[1].length = 0.0,
        "model.links[1].length",
        ConfigErrorReason::NonPositive,
    );
    check(
        &|c| c.fault_limit = 0,
        "fault_limit",
        ConfigErrorReason::NonPositive,
    );
    let mut limited = Config::<f64>::paper();
    limited.torque_limit = [50.0; 7];
    assert!(limited.validated().is_ok());
}

#[test]
fn torque_limits_scale_the_command_and_flag_saturation() {
    let mut cfg = Config::paper();
    cfg.torque_limit = [5.0; 7];
    let mut c = Controller::new(cfg).unwrap();
    let mut f = nominal_sensors(0.0);
    let mut saturated = 0;
    for k in 0..=1700 {
        f.t = k as f64 * 1e-3;
        let out = c.step(&f);
        assert!(out.torques.iter().all(|t| t.abs() <= 5.0 + 1e-12));
        saturated += usize::from(out.status.saturated());
    }
    assert!(saturated > 0);
}

/// Issue 19: while driving, a frame whose time goes back or jumps by more than
/// `input_limits.time_jump` periods is refused with zero torques, the reference does not
/// follow it, and the next plausible frame is controlled as if nothing had come; in
/// Standby the clock may resynchronize; a clock that stays jumped latches Safe.
#[test]
fn time_that_jumps_or_goes_back_is_refused_while_driving() {
    fn check<T: controller::real::Real>(to: fn(f64) -> T) {
        let sensors = |t: f64| {
            let n = nominal_sensors(t);
            Sensors {
                t: to(t),
                q: n.q.map(to),
                qd: n.qd.map(to),
                fe: to(n.fe),
            }
        };
        let mut c = Controller::<T>::new(Config::<T>::paper()).unwrap();
        // Standby: a pause between frames (0 -> 1 s) is accepted (flagged off period).
        assert!(c.step(&sensors(0.0)).status.faults.is_empty());
        assert_eq!(c.step(&sensors(1.0)).status.faults, Faults::OFF_PERIOD);
        for k in 1500..=1600 {
            c.step(&sensors(f64::from(k) * 1e-3));
        }
        assert_eq!(c.mode(), Mode::Active);
        let plan = c.telemetry().x_plan;
        let mut twin = c.clone();
        for (t, fault) in [
            (24.0, Faults::TIME_JUMP),
            (1e300, Faults::TIME_JUMP),
            (1.6 + 21e-3, Faults::TIME_JUMP),
            (1.0, Faults::TIME_NOT_MONOTONIC),
            (1.6, Faults::TIME_NOT_MONOTONIC),
        ] {
            let out = c.step(&sensors(t));
            // In f32, 1e300 is not finite: refused as such.
            let fault = if !to(t).is_finite() {
                Faults::INPUT_NON_FINITE
            } else {
                fault
            };
            assert!(
                out.status.faults.contains(fault),
                "t = {t}: {:?}",
                out.status
            );
            assert!(out.torques.iter().all(|x| *x == T::zero()), "t = {t}");
            assert_eq!(out.status.mode, Mode::Active);
            assert_eq!(c.telemetry().x_plan, plan, "the reference must not move");
        }
        // The next plausible frame: exactly what a controller that never saw them does.
        let next = sensors(1.6 + 19e-3);
        assert_eq!(c.step(&next).torques, twin.step(&next).torques);
        // A clock that stays jumped: refused until Safe latches.
        for k in 0..c.config().fault_limit {
            let out = c.step(&sensors(30.0 + f64::from(k) * 1e-3));
            assert!(out.torques.iter().all(|x| *x == T::zero()));
        }
        assert_eq!(c.mode(), Mode::Safe);
        let jumped = if to(1e300).is_finite() { 3 } else { 2 };
        assert_eq!(
            c.counters().get(Faults::TIME_JUMP),
            c.config().fault_limit + jumped
        );
    }
    check::<f64>(|x| x);
    check::<f32>(|x| x as f32);
}
