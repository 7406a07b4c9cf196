//! One test per status code, through the exported `extern "C"` functions exactly as C
//! calls them (raw pointers, caller storage). `c/dsr_api_test.c` does the same from C.
#![allow(unsafe_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use core::ffi::c_void;
use core::ptr::{null, null_mut};

use controller_ffi::*;

/// 8-aligned caller storage.
/// Room for either precision's controller (as the C programs and examples give it).
const STORAGE_BYTES: usize = 16384;

#[repr(C, align(8))]
struct Storage([u8; STORAGE_BYTES]);

fn storage() -> Box<Storage> {
    Box::new(Storage([0; STORAGE_BYTES]))
}

fn config() -> dsr_config {
    let mut cfg = core::mem::MaybeUninit::<dsr_config>::uninit();
    assert_eq!(unsafe { dsr_config_init(cfg.as_mut_ptr()) }, DSR_OK);
    unsafe { cfg.assume_init() }
}

fn err() -> dsr_config_error {
    dsr_config_error {
        reason: 99,
        key: 0,
        reserved: 0,
        field: [0; 48],
    }
}

fn init(s: &mut Storage, cfg: &dsr_config) -> *mut dsr_controller_f64 {
    let mut c = null_mut();
    let st = unsafe { dsr_init_f64(s.0.as_mut_ptr().cast(), s.0.len(), cfg, &mut err(), &mut c) };
    assert_eq!(st, DSR_OK);
    c
}

/// The paper's capture configuration at rest, at time `t`.
fn sensors(t: f64) -> dsr_sensors_f64 {
    let q = controller::mission::paper_capture_configuration::<f64>();
    dsr_sensors_f64 {
        t,
        q: core::array::from_fn(|i| q[i]),
        qd: [0.0; 9],
        fe: 0.0,
    }
}

fn field(e: &dsr_config_error) -> String {
    let bytes: Vec<u8> = e
        .field
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8)
        .collect();
    String::from_utf8(bytes).unwrap()
}

#[test]
fn ok_and_a_valid_step() {
    let mut s = storage();
    let c = init(&mut s, &config());
    let mut out = dsr_output_f64::default();
    assert_eq!(unsafe { dsr_step_f64(c, &sensors(0.0), &mut out) }, DSR_OK);
    assert_eq!(out.mode, DSR_MODE_STANDBY);
    assert_eq!(out.stage, DSR_STAGE_STABILIZE);
}

#[test]
fn step_input_non_finite_gives_the_safe_output() {
    let mut s = storage();
    let c = init(&mut s, &config());
    let mut out = dsr_output_f64 {
        torques: [7.0; 7],
        ..Default::default()
    };
    for bad in [f64::NAN, f64::INFINITY] {
        let mut x = sensors(1.6);
        x.qd[3] = bad;
        assert_eq!(
            unsafe { dsr_step_f64(c, &x, &mut out) },
            DSR_STEP_INPUT_NON_FINITE
        );
        assert_eq!(out.torques, [0.0; 7]);
        assert_ne!(out.faults & DSR_FAULT_INPUT_NON_FINITE, 0);
    }
}

#[test]
fn step_refused_when_time_does_not_advance() {
    let mut s = storage();
    let c = init(&mut s, &config());
    let mut out = dsr_output_f64::default();
    assert_eq!(unsafe { dsr_step_f64(c, &sensors(2.0), &mut out) }, DSR_OK);
    assert_eq!(
        unsafe { dsr_step_f64(c, &sensors(2.0), &mut out) },
        DSR_STEP_REFUSED
    );
    assert_ne!(out.faults & DSR_FAULT_TIME_NOT_MONOTONIC, 0);
    assert_eq!(out.torques, [0.0; 7]);
}

#[test]
fn null_pointers() {
    let mut s = storage();
    let cfg = config();
    let mut c = null_mut();
    let p: *mut c_void = s.0.as_mut_ptr().cast();
    unsafe {
        assert_eq!(
            dsr_init_f64(null_mut(), STORAGE_BYTES, &cfg, null_mut(), &mut c),
            DSR_E_NULL
        );
        assert_eq!(
            dsr_init_f64(p, STORAGE_BYTES, null(), null_mut(), &mut c),
            DSR_E_NULL
        );
        assert_eq!(
            dsr_init_f64(p, STORAGE_BYTES, &cfg, null_mut(), null_mut()),
            DSR_E_NULL
        );
        let c = init(&mut s, &cfg);
        let mut out = dsr_output_f64::default();
        assert_eq!(
            dsr_step_f64(null_mut(), &sensors(0.0), &mut out),
            DSR_E_NULL
        );
        assert_eq!(dsr_step_f64(c, null(), &mut out), DSR_E_NULL);
        assert_eq!(dsr_step_f64(c, &sensors(0.0), null_mut()), DSR_E_NULL);
        assert_eq!(dsr_command_f64(null_mut(), DSR_COMMAND_ENABLE), DSR_E_NULL);
        assert_eq!(dsr_get_telemetry_f64(c, null_mut()), DSR_E_NULL);
        assert_eq!(dsr_config_set(null_mut(), 0x0400, 1.0), DSR_E_NULL);
        assert_eq!(
            dsr_node_tick_f64(null_mut(), 0, None, null_mut()),
            DSR_E_NULL
        );
    }
}

#[test]
fn misaligned_storage_handle_and_structs() {
    let mut s = storage();
    let cfg = config();
    let mut c = null_mut();
    let base = s.0.as_mut_ptr();
    for off in [1usize, 2, 4] {
        let p: *mut c_void = base.wrapping_add(off).cast();
        assert_eq!(
            unsafe { dsr_init_f64(p, 4096, &cfg, null_mut(), &mut c) },
            DSR_E_MISALIGNED
        );
    }
    let c = init(&mut s, &cfg);
    let mut out = dsr_output_f64::default();
    let odd = (c as *mut u8).wrapping_add(4).cast::<dsr_controller_f64>();
    assert_eq!(
        unsafe { dsr_step_f64(odd, &sensors(0.0), &mut out) },
        DSR_E_MISALIGNED
    );
    // A sensor frame at an odd address (read from a packed packet without copying).
    let mut raw = [0u8; 200];
    let p = raw.as_mut_ptr().wrapping_add(1).cast::<dsr_sensors_f64>();
    assert_eq!(unsafe { dsr_step_f64(c, p, &mut out) }, DSR_E_MISALIGNED);
}

#[test]
fn storage_too_small() {
    let mut s = storage();
    let mut c = null_mut();
    let n = dsr_storage_size_f64();
    assert!(n <= STORAGE_BYTES && dsr_storage_align_f64() <= 8);
    let st = unsafe {
        dsr_init_f64(
            s.0.as_mut_ptr().cast(),
            n - 1,
            &config(),
            null_mut(),
            &mut c,
        )
    };
    assert_eq!(st, DSR_E_STORAGE_TOO_SMALL);
    assert!(c.is_null());
}

#[test]
fn not_initialized_and_wrong_precision() {
    let mut s = storage();
    let mut out = dsr_output_f64::default();
    let raw = s.0.as_mut_ptr().cast::<dsr_controller_f64>();
    assert_eq!(
        unsafe { dsr_step_f64(raw, &sensors(0.0), &mut out) },
        DSR_E_NOT_INITIALIZED
    );
    let c = init(&mut s, &config());
    let mut o32 = dsr_output_f32::default();
    let s32 = dsr_sensors_f32::default();
    let as32 = c.cast::<dsr_controller_f32>();
    assert_eq!(
        unsafe { dsr_step_f32(as32, &s32, &mut o32) },
        DSR_E_NOT_INITIALIZED
    );
}

#[test]
fn invalid_config_names_the_field() {
    let mut s = storage();
    let mut cfg = config();
    // mu0 below mu_inf: each value fine alone, inconsistent together.
    assert_eq!(unsafe { dsr_config_set(&mut cfg, 0x0400, 0.001) }, DSR_OK);
    let mut e = err();
    let mut c = null_mut();
    let st = unsafe { dsr_init_f64(s.0.as_mut_ptr().cast(), STORAGE_BYTES, &cfg, &mut e, &mut c) };
    assert_eq!(st, DSR_E_INVALID_CONFIG);
    assert_eq!(e.reason, DSR_CONFIG_REASON_INCONSISTENT);
    assert_eq!(field(&e), "funnel.mu0");
    // A control period of zero, written into the struct by hand (not via config_set).
    let mut cfg = config();
    cfg.entries[0] = dsr_config_entry {
        key: 0x0001,
        reserved: [0; 3],
        value: 0.0,
    };
    cfg.count = 1;
    let st = unsafe { dsr_init_f64(s.0.as_mut_ptr().cast(), STORAGE_BYTES, &cfg, &mut e, &mut c) };
    assert_eq!(st, DSR_E_INVALID_CONFIG);
    assert_eq!(e.reason, DSR_CONFIG_REASON_NON_POSITIVE);
    assert_eq!(field(&e), "dt");
}

#[test]
fn unknown_key() {
    let mut cfg = config();
    assert_eq!(
        unsafe { dsr_config_set(&mut cfg, 0x7FFF, 1.0) },
        DSR_E_UNKNOWN_KEY
    );
    let mut v = 0.0;
    assert_eq!(
        unsafe { dsr_config_get(&cfg, 0x7FFF, &mut v) },
        DSR_E_UNKNOWN_KEY
    );
    // Written by hand into the table image: refused at init with the key named.
    cfg.entries[0].key = 0x7FFF;
    cfg.count = 1;
    let mut s = storage();
    let (mut e, mut c) = (err(), null_mut());
    let st = unsafe { dsr_init_f64(s.0.as_mut_ptr().cast(), STORAGE_BYTES, &cfg, &mut e, &mut c) };
    assert_eq!(st, DSR_E_UNKNOWN_KEY);
    assert_eq!((e.key, e.reason), (0x7FFF, DSR_CONFIG_REASON_UNKNOWN_KEY));
}

#[test]
fn non_finite_value() {
    let mut cfg = config();
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(
            unsafe { dsr_config_set(&mut cfg, 0x0400, v) },
            DSR_E_NON_FINITE_VALUE
        );
    }
    assert_eq!(cfg.count, 0);
}

#[test]
fn out_of_range_value() {
    let mut cfg = config();
    // `auto_enable` is a bool, `law` an enum index, `fault_limit` an integer.
    for (key, v) in [
        (0x0003u16, 2.0),
        (0x0003, 0.5),
        (0x0004, 7.0),
        (0x0006, -1.0),
        (0x0006, 1.5),
    ] {
        let name = {
            let mut b = [0 as core::ffi::c_char; 64];
            unsafe { dsr_config_key_name(key, b.as_mut_ptr(), b.len()) };
            b.iter()
                .take_while(|c| **c != 0)
                .map(|c| *c as u8 as char)
                .collect::<String>()
        };
        assert_eq!(
            unsafe { dsr_config_set(&mut cfg, key, v) },
            DSR_E_OUT_OF_RANGE,
            "{name} = {v}"
        );
    }
}

#[test]
fn config_full() {
    let mut cfg = config();
    cfg.count = DSR_CONFIG_MAX_ENTRIES;
    for e in cfg.entries.iter_mut() {
        e.key = 0x0400;
    }
    // Replacing an existing key still works; a new key does not fit.
    assert_eq!(unsafe { dsr_config_set(&mut cfg, 0x0400, 0.4) }, DSR_OK);
    assert_eq!(
        unsafe { dsr_config_set(&mut cfg, 0x0402, 4.0) },
        DSR_E_CONFIG_FULL
    );
}

#[test]
fn busy_while_active() {
    let mut s = storage();
    let cfg = config();
    let c = init(&mut s, &cfg);
    let mut out = dsr_output_f64::default();
    assert_eq!(unsafe { dsr_step_f64(c, &sensors(1.6), &mut out) }, DSR_OK);
    assert_eq!(out.mode, DSR_MODE_ACTIVE);
    assert_eq!(
        unsafe { dsr_reconfigure_f64(c, &cfg, null_mut()) },
        DSR_E_BUSY
    );
    assert_eq!(unsafe { dsr_command_f64(c, DSR_COMMAND_DISABLE) }, DSR_OK);
    assert_eq!(unsafe { dsr_reconfigure_f64(c, &cfg, null_mut()) }, DSR_OK);
}

#[test]
fn invalid_argument() {
    let mut s = storage();
    let c = init(&mut s, &config());
    for cmd in [4u32, 99, u32::MAX] {
        assert_eq!(unsafe { dsr_command_f64(c, cmd) }, DSR_E_INVALID_ARGUMENT);
    }
    let mut key = 0u16;
    assert_eq!(
        unsafe { dsr_config_key_at(dsr_config_key_count(), &mut key) },
        DSR_E_INVALID_ARGUMENT
    );
    let mut cfg = config();
    cfg.count = DSR_CONFIG_MAX_ENTRIES + 1;
    let (mut e, mut h) = (err(), null_mut());
    let st = unsafe { dsr_init_f64(s.0.as_mut_ptr().cast(), STORAGE_BYTES, &cfg, &mut e, &mut h) };
    assert_eq!(st, DSR_E_INVALID_ARGUMENT);
}

#[test]
fn struct_size() {
    let mut s = storage();
    let c = init(&mut s, &config());
    let mut t = dsr_telemetry_f64 {
        struct_size: DSR_TELEMETRY_F64_V1_SIZE - 8,
        ..Default::default()
    };
    assert_eq!(
        unsafe { dsr_get_telemetry_f64(c, &mut t) },
        DSR_E_STRUCT_SIZE
    );
    t.struct_size = core::mem::size_of::<dsr_telemetry_f64>() as u32;
    assert_eq!(unsafe { dsr_get_telemetry_f64(c, &mut t) }, DSR_OK);
    assert_eq!(t.struct_size, DSR_TELEMETRY_F64_V1_SIZE);
    let mut cfg = config();
    cfg.struct_size = 16;
    assert_eq!(
        unsafe { dsr_config_set(&mut cfg, 0x0400, 0.4) },
        DSR_E_STRUCT_SIZE
    );
}

/// An f32 controller in `s`: one step at 1.6 s (Active), then one with a NaN force
/// (refused); the handle and the refused step's output.
fn f32_active_then_nan(s: &mut Storage) -> (*mut dsr_controller_f32, dsr_output_f32) {
    let mut c = null_mut();
    let st = unsafe {
        dsr_init_f32(
            s.0.as_mut_ptr().cast(),
            STORAGE_BYTES,
            &config(),
            null_mut(),
            &mut c,
        )
    };
    assert_eq!(st, DSR_OK);
    let x = sensors(1.6);
    let mut s32 = dsr_sensors_f32 {
        t: x.t as f32,
        q: x.q.map(|v| v as f32),
        qd: [0.0; 9],
        fe: 0.0,
    };
    let mut out = dsr_output_f32::default();
    assert_eq!(unsafe { dsr_step_f32(c, &s32, &mut out) }, DSR_OK);
    assert_eq!(out.mode, DSR_MODE_ACTIVE);
    s32.t = 1.601;
    s32.fe = f32::NAN;
    assert_eq!(
        unsafe { dsr_step_f32(c, &s32, &mut out) },
        DSR_STEP_INPUT_NON_FINITE
    );
    (c, out)
}

#[test]
fn f32_variant_steps_and_refuses_nan() {
    let mut s = storage();
    let (_, out) = f32_active_then_nan(&mut s);
    assert_eq!(out.torques, [0.0; 7]);
}

#[test]
fn f32_housekeeping_and_events() {
    let mut s = storage();
    let (c, _) = f32_active_then_nan(&mut s);
    let mut hk = dsr_housekeeping_f32 {
        struct_size: DSR_HOUSEKEEPING_F32_V1_SIZE - 1,
        ..Default::default()
    };
    assert_eq!(
        unsafe { dsr_get_housekeeping_f32(c, &mut hk) },
        DSR_E_STRUCT_SIZE
    );
    hk.struct_size = DSR_HOUSEKEEPING_F32_V1_SIZE;
    assert_eq!(unsafe { dsr_get_housekeeping_f32(c, &mut hk) }, DSR_OK);
    assert_eq!((hk.steps, hk.refused, hk.t), (2, 1, 1.6f32));
    assert_eq!(
        (hk.mode, hk.activations, hk.events_pending),
        (DSR_MODE_ACTIVE, 1, 2)
    );
    assert_eq!(hk.latched, DSR_FAULT_INPUT_NON_FINITE);
    let mut ev = dsr_event_f32::default();
    assert_eq!(unsafe { dsr_pop_event_f32(c, &mut ev) }, DSR_OK);
    assert_eq!(
        (ev.id, ev.severity, ev.arg, ev.step),
        (
            DSR_EVENT_MODE_CHANGED,
            DSR_SEVERITY_INFO,
            DSR_MODE_STANDBY | DSR_MODE_ACTIVE << 8,
            1
        )
    );
    assert_eq!(unsafe { dsr_pop_event_f32(c, &mut ev) }, DSR_OK);
    assert_eq!((ev.id, ev.step, ev.t), (DSR_EVENT_FAULT_BASE, 2, 1.6f32));
    assert_eq!(unsafe { dsr_pop_event_f32(c, &mut ev) }, DSR_NO_EVENT);
    assert_eq!(
        unsafe { dsr_pop_event_f32(null_mut(), &mut ev) },
        DSR_E_NULL
    );
}
