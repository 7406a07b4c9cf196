//! The flight sensor suite through the C ABI (since 1.4): the closed loop flies the
//! nominal suite (`sim-host/scenarios/flight-nominal.toml`) with the controller behind
//! `dsr_step_flight_at_*`, configured by the `nav.*` keys (`dsr_config_set`), exactly as C
//! calls it (raw pointers, caller storage). In double precision the same flight as in
//! process, bit for bit; in single precision (the Cortex-M4F's arithmetic) every claim, and
//! the same flight as the host's f32 controller (`run --f32`).
#![allow(unsafe_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use core::ptr::null_mut;
use std::path::PathBuf;

use controller::config_keys;
use controller::mission::Stage;
use controller::{Controller, Faults, Mode, NavConfig, NavTelemetry, Output, Status, Telemetry};
use controller_ffi::*;
use sim_core::closed_loop::fly;
use sim_core::endpoint::{EventLog, InProcess, InProcessF32, Reply};
use sim_core::error::LinkError;
use sim_core::scenario::Scenario;
use sim_core::summary::summarize;

const STORAGE_BYTES: usize = 16384;

#[repr(C, align(8))]
struct Storage([u8; STORAGE_BYTES]);

fn flight_nominal() -> Scenario {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../sim-host/scenarios/flight-nominal.toml");
    Scenario::load(&path).unwrap()
}

/// The scenario's controller configuration with the suite's navigation tuning, as C
/// builds it: every key of the table set from the Rust configuration.
fn c_config(s: &Scenario) -> (dsr_config, NavConfig<f64>) {
    let mut cfg = s.controller;
    cfg.nav = s.flight.nav_config(&cfg.nav, cfg.dt);
    let mut c = core::mem::MaybeUninit::<dsr_config>::uninit();
    assert_eq!(unsafe { dsr_config_init(c.as_mut_ptr()) }, DSR_OK);
    let mut c = unsafe { c.assume_init() };
    for &key in config_keys::KEYS.iter() {
        let v = config_keys::get(&cfg, key).unwrap();
        assert_eq!(
            unsafe { dsr_config_set(&mut c, key, v) },
            DSR_OK,
            "key {key:#06x}"
        );
    }
    (c, cfg.nav)
}

fn stage(code: u32) -> Stage {
    match code {
        2 => Stage::Close,
        3 => Stage::Dock,
        _ => Stage::Stabilize,
    }
}

fn mode(code: u32) -> Mode {
    match code {
        DSR_MODE_ACTIVE => Mode::Active,
        DSR_MODE_SAFE => Mode::Safe,
        _ => Mode::Standby,
    }
}

/// The controller behind the C ABI, in either precision.
macro_rules! c_endpoint {
    ($name:ident, $t:ty, $init:ident, $step:ident, $nav:ident, $get_nav:ident, $m:ident,
     $out:ident, $tel:ident, $get_tel:ident, $nav_v1:expr, $tel_v1:expr) => {
        struct $name {
            _storage: Box<Storage>,
            c: *mut dsr_controller_f64,
            nav: NavConfig<f64>,
        }

        impl $name {
            fn new(s: &Scenario) -> Self {
                let (cfg, nav) = c_config(s);
                let mut storage = Box::new(Storage([0; STORAGE_BYTES]));
                let mut c = null_mut();
                let mut err = core::mem::MaybeUninit::<dsr_config_error>::zeroed();
                let st = unsafe {
                    $init(
                        storage.0.as_mut_ptr().cast(),
                        STORAGE_BYTES,
                        &cfg,
                        err.as_mut_ptr(),
                        &mut c,
                    )
                };
                assert_eq!(st, DSR_OK);
                Self {
                    _storage: storage,
                    c: c.cast(),
                    nav,
                }
            }
        }

        impl sim_core::endpoint::Endpoint for $name {
            fn exchange(
                &mut self,
                _: u64,
                _: &controller::Sensors<f64>,
            ) -> Result<Reply, LinkError> {
                Err(LinkError::Invariant(
                    "this endpoint flies the flight suite only",
                ))
            }

            fn exchange_flight(
                &mut self,
                k: u64,
                m: &controller::Measurements<f64>,
            ) -> Result<Reply, LinkError> {
                // The f64 struct has a `reserved` word the f32 one does not.
                #[allow(clippy::needless_update)]
                let frame = $m {
                    gyro: m.gyro as $t,
                    star: m.star as $t,
                    encoders: m.encoders.map(|v| v as $t),
                    camera: m.camera.map(|v| v as $t),
                    fe: m.fe as $t,
                    fresh: u32::from(m.fresh.0),
                    ..Default::default()
                };
                let mut out = $out::default();
                let st = unsafe { $step(self.c.cast(), k, &frame, &mut out) };
                assert!(st >= 0, "step {k}: status {st}");
                let mut tel = $tel {
                    struct_size: $tel_v1,
                    ..Default::default()
                };
                assert_eq!(unsafe { $get_tel(self.c.cast(), &mut tel) }, DSR_OK);
                let f4 = |v: [$t; 4]| v.map(f64::from);
                Ok(Reply {
                    output: Output {
                        torques: out.torques.map(f64::from),
                        status: Status {
                            stage: stage(out.stage),
                            mode: mode(out.mode),
                            funnel_margin: f64::from(out.funnel_margin),
                            saturation: f64::from(out.saturation),
                            faults: Faults(out.faults),
                            latched: Faults(out.latched),
                        },
                    },
                    telemetry: Telemetry {
                        x: f4(tel.x),
                        x_d: f4(tel.x_d),
                        x_plan: f4(tel.x_plan),
                        xc: f4(tel.xc),
                        e: f4(tel.e),
                        e_d: f4(tel.e_d),
                        mu: f64::from(tel.mu),
                        s: f4(tel.s),
                        w_norm: f64::from(tel.w_norm),
                        rho: f4(tel.rho),
                        fe: f64::from(tel.fe),
                        fd: f64::from(tel.fd),
                        tau_x: f4(tel.tau_x),
                        contact: controller::ContactTelemetry::unknown(),
                    },
                })
            }

            fn navigation(&self) -> Option<NavTelemetry<f64>> {
                let mut n = $nav {
                    struct_size: $nav_v1,
                    ..Default::default()
                };
                assert_eq!(unsafe { $get_nav(self.c.cast(), &mut n) }, DSR_OK);
                assert_eq!(n.struct_size, $nav_v1);
                let f = |v: $t| f64::from(v);
                Some(NavTelemetry {
                    attitude: n.attitude.map(f),
                    gyro_bias: f(n.gyro_bias),
                    attitude_std: n.attitude_std.map(f),
                    joints: n.joints.map(f),
                    joint_rates: n.joint_rates.map(f),
                    joint_std: n.joint_std.map(f),
                    velocity: n.velocity.map(f),
                    offsets: n.offsets.map(f),
                    offset_std: n.offset_std.map(f),
                    flags: controller::nav::NavFlags(n.flags),
                    refused: n.refused,
                })
            }

            fn configure_navigation(&mut self, nav: &NavConfig<f64>) -> Result<(), LinkError> {
                // Configured by the keys at init.
                assert_eq!(*nav, self.nav);
                Ok(())
            }

            fn take_events(&mut self, _: &mut EventLog) {}
        }
    };
}

c_endpoint!(
    CFlightF64,
    f64,
    dsr_init_f64,
    dsr_step_flight_at_f64,
    dsr_navigation_f64,
    dsr_get_navigation_f64,
    dsr_measurements_f64,
    dsr_output_f64,
    dsr_telemetry_f64,
    dsr_get_telemetry_f64,
    DSR_NAVIGATION_F64_V1_SIZE,
    DSR_TELEMETRY_F64_V1_SIZE
);
c_endpoint!(
    CFlightF32,
    f32,
    dsr_init_f32,
    dsr_step_flight_at_f32,
    dsr_navigation_f32,
    dsr_get_navigation_f32,
    dsr_measurements_f32,
    dsr_output_f32,
    dsr_telemetry_f32,
    dsr_get_telemetry_f32,
    DSR_NAVIGATION_F32_V1_SIZE,
    DSR_TELEMETRY_F32_V1_SIZE
);

#[test]
fn the_flight_suite_through_the_c_abi_is_the_in_process_flight_bit_for_bit() {
    let scenario = flight_nominal();
    assert!(scenario.flight.enabled);
    let mut reference = InProcess(Controller::new(scenario.controller).unwrap());
    let expected = fly(&scenario, &mut reference, |_, _| {}).unwrap();
    let mut c = CFlightF64::new(&scenario);
    let got = fly(&scenario, &mut c, |_, _| {}).unwrap();
    assert_eq!(got.rows.len(), expected.rows.len());
    for (a, b) in got.rows.iter().zip(&expected.rows) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.tau), bits(&b.tau), "torques at t = {}", a.t);
        assert_eq!(bits(&a.q), bits(&b.q), "q at t = {}", a.t);
        let (na, nb) = (a.nav.unwrap().estimate, b.nav.unwrap().estimate);
        assert_eq!(bits(&na.joints), bits(&nb.joints), "t = {}", a.t);
        assert_eq!(bits(&na.offset_std), bits(&nb.offset_std), "t = {}", a.t);
        assert_eq!((na.flags, na.refused), (nb.flags, nb.refused));
    }
    let summary = summarize(&scenario, "c-abi", &got);
    assert!(summary.all_pass(), "{}", summary.table());
}

#[test]
fn the_flight_suite_in_single_precision_through_the_c_abi_meets_every_claim() {
    let scenario = flight_nominal();
    let mut c = CFlightF32::new(&scenario);
    let got = fly(&scenario, &mut c, |_, _| {}).unwrap();
    // The host's own f32 controller (`run --f32`) flies the same flight.
    let mut f32 = InProcessF32::new(&scenario.controller).unwrap();
    let same = fly(&scenario, &mut f32, |_, _| {}).unwrap();
    assert_eq!(got.rows.len(), same.rows.len());
    for (a, b) in got.rows.iter().zip(&same.rows) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a.tau), bits(&b.tau), "torques at t = {}", a.t);
    }
    let summary = summarize(&scenario, "c-abi-f32", &got);
    println!("{}", summary.table());
    assert!(summary.all_pass(), "{}", summary.table());
}
