//! The controller API, generic over the scalar, and its f64 and f32 entry points.

use core::ffi::c_void;
use core::mem::{align_of, size_of};

use controller::controller::ReconfigureError;
use controller::{Command, Controller, Faults, Mode, Output, Real, Sensors, Telemetry};

use crate::config::{build_config, config_error, report};
use crate::status::*;
use crate::types::*;

// Implementation, generic over the scalar

/// What lives in the caller's storage: a tag that tells an initialised controller from
/// anything else (first: `repr(C)`), and the controller (the last step's telemetry is in it).
#[repr(C)]
#[derive(Debug)]
pub(crate) struct Handle<T: Real> {
    magic: u64,
    pub(crate) controller: Controller<T>,
}

/// "DSRCTL" + "64" / "32": written by `dsr_init_*`, checked by every call.
const MAGIC_F64: u64 = 0x4453_5243_544C_3634;
const MAGIC_F32: u64 = 0x4453_5243_544C_3332;

/// The C types of one scalar, and how they map to the controller's.
pub(crate) trait Abi: Real {
    type CSensors: Copy;
    type COutput: Copy;
    type CTelemetry: Copy;
    type CController;
    const MAGIC: u64;
    const TELEMETRY_V1_SIZE: u32;
    fn sensors(s: &Self::CSensors) -> Sensors<Self>;
    fn output(o: &Output<Self>) -> Self::COutput;
    fn telemetry(t: &Telemetry<Self>) -> Self::CTelemetry;
}

pub(crate) fn mode_code(m: Mode) -> u32 {
    match m {
        Mode::Standby => DSR_MODE_STANDBY,
        Mode::Active => DSR_MODE_ACTIVE,
        Mode::Safe => DSR_MODE_SAFE,
    }
}

macro_rules! abi {
    ($t:ty, $sensors:ident, $output:ident, $telemetry:ident, $controller:ident, $magic:expr, $v1:expr) => {
        impl Abi for $t {
            type CSensors = $sensors;
            type COutput = $output;
            type CTelemetry = $telemetry;
            type CController = $controller;
            const MAGIC: u64 = $magic;
            const TELEMETRY_V1_SIZE: u32 = $v1;
            fn sensors(s: &$sensors) -> Sensors<$t> {
                Sensors {
                    t: s.t,
                    q: s.q,
                    qd: s.qd,
                    fe: s.fe,
                }
            }
            fn output(o: &Output<$t>) -> $output {
                let st = &o.status;
                $output {
                    torques: o.torques,
                    funnel_margin: st.funnel_margin,
                    saturation: st.saturation,
                    stage: st.stage as u32,
                    mode: mode_code(st.mode),
                    faults: st.faults.0,
                    latched: st.latched.0,
                }
            }
            fn telemetry(t: &Telemetry<$t>) -> $telemetry {
                $telemetry {
                    struct_size: $v1,
                    reserved: 0,
                    x: t.x,
                    x_d: t.x_d,
                    x_plan: t.x_plan,
                    xc: t.xc,
                    e: t.e,
                    e_d: t.e_d,
                    mu: t.mu,
                    s: t.s,
                    w_norm: t.w_norm,
                    rho: t.rho,
                    fe: t.fe,
                    fd: t.fd,
                    tau_x: t.tau_x,
                }
            }
        }
    };
}
abi!(
    f64,
    dsr_sensors_f64,
    dsr_output_f64,
    dsr_telemetry_f64,
    dsr_controller_f64,
    MAGIC_F64,
    DSR_TELEMETRY_F64_V1_SIZE
);
abi!(
    f32,
    dsr_sensors_f32,
    dsr_output_f32,
    dsr_telemetry_f32,
    dsr_controller_f32,
    MAGIC_F32,
    DSR_TELEMETRY_F32_V1_SIZE
);

/// The handle behind `c`, checked: non-null, aligned, initialised for this scalar.
///
/// # Safety
/// `c` is null or points to at least `size_of::<Handle<T>>()` readable bytes (the
/// storage given to `dsr_init_*`), not accessed by anyone else during the call.
pub(crate) unsafe fn handle<'a, T: Abi>(
    c: *mut T::CController,
) -> Result<&'a mut Handle<T>, dsr_status> {
    let h = c.cast::<Handle<T>>();
    check_ptr(h)?;
    // SAFETY: non-null and aligned (checked); the caller provides the storage. The tag is
    // read as a plain u64 before the rest is trusted.
    let magic = unsafe { core::ptr::read(h.cast::<u64>()) };
    if magic != T::MAGIC {
        return Err(DSR_E_NOT_INITIALIZED);
    }
    // SAFETY: the tag says `dsr_init_*` of this scalar wrote a `Handle<T>` here.
    Ok(unsafe { &mut *h })
}

/// # Safety
/// See [`dsr_init_f64`].
pub(crate) unsafe fn init<T: Abi>(
    storage: *mut c_void,
    storage_size: usize,
    cfg: *const dsr_config,
    err: *mut dsr_config_error,
    out: *mut *mut T::CController,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        check_ptr(cfg)?;
        let h = storage.cast::<Handle<T>>();
        check_ptr(h)?;
        if storage_size < size_of::<Handle<T>>() {
            return Err(DSR_E_STORAGE_TOO_SMALL);
        }
        // SAFETY: non-null and aligned (checked); a readable dsr_config per the contract.
        let cfg = unsafe { &*cfg };
        let config = match build_config::<T>(cfg) {
            Ok(c) => c,
            Err((code, e)) => {
                // SAFETY: `err` is null or writable per the contract.
                unsafe { report(err, e) };
                return Err(code);
            }
        };
        let controller = match Controller::new(config) {
            Ok(c) => c,
            Err(e) => {
                // SAFETY: as above.
                unsafe { report(err, config_error(&e)) };
                return Err(DSR_E_INVALID_CONFIG);
            }
        };
        // SAFETY: `storage` is non-null, aligned for Handle<T> and at least its size
        // (checked), writable and owned by the caller for the controller's lifetime.
        unsafe {
            core::ptr::write(
                h,
                Handle {
                    magic: T::MAGIC,
                    controller,
                },
            );
            core::ptr::write(out, storage.cast::<T::CController>());
        }
        // SAFETY: `err` is null or writable per the contract.
        unsafe {
            report(
                err,
                dsr_config_error {
                    reason: DSR_CONFIG_REASON_NONE,
                    key: 0,
                    reserved: 0,
                    field: [0; 48],
                },
            )
        };
        Ok(DSR_OK)
    };
    status_of(run())
}

/// # Safety
/// See [`dsr_step_f64`]; `k`: the step count of [`dsr_step_at_f64`], `None` for the float
/// time.
pub(crate) unsafe fn step<T: Abi>(
    c: *mut T::CController,
    k: Option<u64>,
    sensors: *const T::CSensors,
    out: *mut T::COutput,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(sensors)?;
        check_ptr(out)?;
        // SAFETY: contract of dsr_step_*.
        let h = unsafe { handle::<T>(c) }?;
        // SAFETY: non-null and aligned (checked), readable per the contract.
        let s = T::sensors(unsafe { &*sensors });
        let o = match k {
            Some(k) => h.controller.step_at(k, &s),
            None => h.controller.step(&s),
        };
        // SAFETY: non-null and aligned (checked), writable per the contract.
        unsafe { core::ptr::write(out, T::output(&o)) };
        Ok(step_status(o.status.faults))
    };
    status_of(run())
}

/// A step's status from its faults: a non-finite input, a refused step, or taken.
pub(crate) fn step_status(f: Faults) -> dsr_status {
    if f.contains(Faults::INPUT_NON_FINITE) {
        DSR_STEP_INPUT_NON_FINITE
    } else if f.contains(Faults::REFUSING) {
        DSR_STEP_REFUSED
    } else {
        DSR_OK
    }
}

/// # Safety
/// See [`dsr_get_telemetry_f64`].
pub(crate) unsafe fn get_telemetry<T: Abi>(
    c: *mut T::CController,
    out: *mut T::CTelemetry,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        // SAFETY: contract of dsr_get_telemetry_*.
        let h = unsafe { handle::<T>(c) }?;
        // SAFETY: `out` checked non-null and aligned, writable per the contract.
        unsafe {
            write_versioned(
                out,
                T::TELEMETRY_V1_SIZE,
                T::telemetry(h.controller.telemetry()),
            )
        }
    };
    status_of(run())
}

/// Fills a caller's versioned struct (first field its `u32` `struct_size`) with `value`,
/// whose own size is `v1`, the smallest a caller may declare: `DSR_E_STRUCT_SIZE` below
/// it. A larger struct (a newer header) gets the fields this library knows; its tail is
/// left as the caller set it, and `struct_size` (written with `value`) says where ours end.
///
/// # Safety
/// `out` is non-null, aligned, and writable for the `struct_size` bytes it declares.
pub(crate) unsafe fn write_versioned<U: Copy>(
    out: *mut U,
    v1: u32,
    value: U,
) -> Result<dsr_status, dsr_status> {
    // SAFETY: non-null and aligned (the caller's contract); the first field is the u32
    // struct_size.
    let size = unsafe { core::ptr::read(out.cast::<u32>()) };
    if size < v1 {
        return Err(DSR_E_STRUCT_SIZE);
    }
    // SAFETY: the caller's struct has at least `v1` bytes (its own declaration), which is
    // the size of `U` (asserted at compile time beside each versioned struct: the
    // telemetry's in types.rs, the housekeeping's in housekeeping.rs).
    unsafe { core::ptr::write(out, value) };
    Ok(DSR_OK)
}

pub(crate) fn command_of(code: u32) -> Option<Command> {
    match code {
        DSR_COMMAND_ENABLE => Some(Command::Enable),
        DSR_COMMAND_DISABLE => Some(Command::Disable),
        DSR_COMMAND_RESET => Some(Command::Reset),
        DSR_COMMAND_SAFE => Some(Command::Safe),
        _ => None,
    }
}

/// # Safety
/// See [`dsr_command_f64`].
pub(crate) unsafe fn apply_command<T: Abi>(c: *mut T::CController, code: u32) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        // SAFETY: contract of dsr_command_*.
        let h = unsafe { handle::<T>(c) }?;
        let cmd = command_of(code).ok_or(DSR_E_INVALID_ARGUMENT)?;
        h.controller.command(cmd);
        Ok(DSR_OK)
    };
    status_of(run())
}

/// # Safety
/// See [`dsr_reconfigure_f64`].
pub(crate) unsafe fn reconfigure<T: Abi>(
    c: *mut T::CController,
    cfg: *const dsr_config,
    err: *mut dsr_config_error,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(cfg)?;
        // SAFETY: contract of dsr_reconfigure_*.
        let h = unsafe { handle::<T>(c) }?;
        // SAFETY: non-null and aligned (checked), readable per the contract.
        let config = match build_config::<T>(unsafe { &*cfg }) {
            Ok(c) => c,
            Err((code, e)) => {
                // SAFETY: `err` is null or writable per the contract.
                unsafe { report(err, e) };
                return Err(code);
            }
        };
        match h.controller.reconfigure(config) {
            Ok(()) => Ok(DSR_OK),
            Err(ReconfigureError::Busy) => Err(DSR_E_BUSY),
            Err(ReconfigureError::Invalid(e)) => {
                // SAFETY: as above.
                unsafe { report(err, config_error(&e)) };
                Err(DSR_E_INVALID_CONFIG)
            }
        }
    };
    status_of(run())
}

/// # Safety
/// See [`dsr_fault_counts_f64`].
pub(crate) unsafe fn fault_counts<T: Abi>(
    c: *mut T::CController,
    counts: *mut u32,
    n: usize,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(counts)?;
        // SAFETY: contract of dsr_fault_counts_*.
        let h = unsafe { handle::<T>(c) }?;
        let all = &h.controller.counters().0;
        for (i, v) in all.iter().take(n).enumerate() {
            // SAFETY: `counts` has `n` writable u32 per the contract, and i < n.
            unsafe { core::ptr::write(counts.add(i), *v) };
        }
        Ok(DSR_OK)
    };
    status_of(run())
}

// ----------------------------------------------------------------------------------------
// f64 API

/// Bytes of storage a double-precision controller needs.
#[no_mangle]
pub extern "C" fn dsr_storage_size_f64() -> usize {
    size_of::<Handle<f64>>()
}

/// Alignment (bytes) that storage must have.
#[no_mangle]
pub extern "C" fn dsr_storage_align_f64() -> usize {
    align_of::<Handle<f64>>()
}

/// Builds a controller in `storage` (`storage_size` bytes, aligned to
/// `dsr_storage_align_f64()`) from `cfg`, in Standby; `*out` is its handle (= `storage`).
/// Not real-time: it validates the configuration. On `DSR_E_INVALID_CONFIG`,
/// `DSR_E_UNKNOWN_KEY`, `DSR_E_NON_FINITE_VALUE` or `DSR_E_OUT_OF_RANGE`, `*err` (optional,
/// may be NULL) names the offending key or field.
///
/// # Safety
/// `storage` is null or has `storage_size` writable bytes that the caller keeps, and does
/// not touch, for as long as the controller is used; `cfg` is null or readable; `err` and
/// `out` are null or writable.
#[no_mangle]
pub unsafe extern "C" fn dsr_init_f64(
    storage: *mut c_void,
    storage_size: usize,
    cfg: *const dsr_config,
    err: *mut dsr_config_error,
    out: *mut *mut dsr_controller_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { init::<f64>(storage, storage_size, cfg, err, out) }
}

/// One control step: `sensors` in, `out` written. Bounded time, no allocation. Returns
/// `DSR_OK`, or `DSR_STEP_INPUT_NON_FINITE` / `DSR_STEP_REFUSED` with the safe output
/// written, or a negative code with `out` untouched.
///
/// # Safety
/// `c` is null or the handle from `dsr_init_f64` (or any pointer to at least
/// `dsr_storage_size_f64()` readable bytes), not used concurrently; `sensors` null or
/// readable; `out` null or writable.
#[no_mangle]
pub unsafe extern "C" fn dsr_step_f64(
    c: *mut dsr_controller_f64,
    sensors: *const dsr_sensors_f64,
    out: *mut dsr_output_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { step::<f64>(c, None, sensors, out) }
}

/// One control step at step count `k` (since 1.3): as `dsr_step_f64`, but the step's time
/// is `k * dt` and `sensors->t` is not read. The time checks compare counts exactly (no
/// precision limit at any `k`, in either precision): `k` not above the last counted step's
/// is refused (`DSR_FAULT_TIME_NOT_MONOTONIC`); while Active more than
/// `input_limits.time_jump` counts after it too (`DSR_FAULT_TIME_JUMP`); any advance but
/// one count is flagged `DSR_FAULT_OFF_PERIOD` and taken with its true interval. In
/// double precision the outputs equal, bit for bit, `dsr_step_f64`'s at `t = k * dt`.
///
/// # Safety
/// As `dsr_step_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_step_at_f64(
    c: *mut dsr_controller_f64,
    k: u64,
    sensors: *const dsr_sensors_f64,
    out: *mut dsr_output_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { step::<f64>(c, Some(k), sensors, out) }
}

/// The telemetry of the last step (zeros before the first). `out->struct_size` must be
/// set, at least `DSR_TELEMETRY_F64_V1_SIZE`.
///
/// # Safety
/// As `dsr_step_f64` for `c`; `out` null or a writable struct of `out->struct_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn dsr_get_telemetry_f64(
    c: *mut dsr_controller_f64,
    out: *mut dsr_telemetry_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { get_telemetry::<f64>(c, out) }
}

/// Applies a `DSR_COMMAND_*` (takes effect at the next step).
///
/// # Safety
/// As `dsr_step_f64` for `c`.
#[no_mangle]
pub unsafe extern "C" fn dsr_command_f64(c: *mut dsr_controller_f64, command: u32) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { apply_command::<f64>(c, command) }
}

/// Replaces the configuration (not while Active: `DSR_E_BUSY`); memory (weights, filters)
/// is reset, fault counters and latched faults are kept. Not real-time.
///
/// # Safety
/// As `dsr_step_f64` for `c`; `cfg` null or readable; `err` null or writable.
#[no_mangle]
pub unsafe extern "C" fn dsr_reconfigure_f64(
    c: *mut dsr_controller_f64,
    cfg: *const dsr_config,
    err: *mut dsr_config_error,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { reconfigure::<f64>(c, cfg, err) }
}

/// Steps that raised each fault since init: `counts[i]` for bit `1 << i`; writes
/// `min(n, DSR_FAULT_COUNT)` counters.
///
/// # Safety
/// As `dsr_step_f64` for `c`; `counts` null or `n` writable `uint32_t`.
#[no_mangle]
pub unsafe extern "C" fn dsr_fault_counts_f64(
    c: *mut dsr_controller_f64,
    counts: *mut u32,
    n: usize,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { fault_counts::<f64>(c, counts, n) }
}

// ----------------------------------------------------------------------------------------
// f32 API (same contracts as the f64 functions)

/// Bytes of storage a single-precision controller needs.
#[no_mangle]
pub extern "C" fn dsr_storage_size_f32() -> usize {
    size_of::<Handle<f32>>()
}

/// Alignment (bytes) that storage must have.
#[no_mangle]
pub extern "C" fn dsr_storage_align_f32() -> usize {
    align_of::<Handle<f32>>()
}

/// As `dsr_init_f64`, single precision (configuration values rounded to `float`).
///
/// # Safety
/// As `dsr_init_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_init_f32(
    storage: *mut c_void,
    storage_size: usize,
    cfg: *const dsr_config,
    err: *mut dsr_config_error,
    out: *mut *mut dsr_controller_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { init::<f32>(storage, storage_size, cfg, err, out) }
}

/// As `dsr_step_f64`, single precision.
///
/// # Safety
/// As `dsr_step_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_step_f32(
    c: *mut dsr_controller_f32,
    sensors: *const dsr_sensors_f32,
    out: *mut dsr_output_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { step::<f32>(c, None, sensors, out) }
}

/// As `dsr_step_at_f64`, single precision (since 1.3): the time checks stay exact where a
/// `float` time cannot (from 16,384 s one period is below its resolution).
///
/// # Safety
/// As `dsr_step_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_step_at_f32(
    c: *mut dsr_controller_f32,
    k: u64,
    sensors: *const dsr_sensors_f32,
    out: *mut dsr_output_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { step::<f32>(c, Some(k), sensors, out) }
}

/// As `dsr_get_telemetry_f64`, single precision (`DSR_TELEMETRY_F32_V1_SIZE`).
///
/// # Safety
/// As `dsr_get_telemetry_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_get_telemetry_f32(
    c: *mut dsr_controller_f32,
    out: *mut dsr_telemetry_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { get_telemetry::<f32>(c, out) }
}

/// As `dsr_command_f64`.
///
/// # Safety
/// As `dsr_command_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_command_f32(c: *mut dsr_controller_f32, command: u32) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { apply_command::<f32>(c, command) }
}

/// As `dsr_reconfigure_f64`.
///
/// # Safety
/// As `dsr_reconfigure_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_reconfigure_f32(
    c: *mut dsr_controller_f32,
    cfg: *const dsr_config,
    err: *mut dsr_config_error,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { reconfigure::<f32>(c, cfg, err) }
}

/// As `dsr_fault_counts_f64`.
///
/// # Safety
/// As `dsr_fault_counts_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_fault_counts_f32(
    c: *mut dsr_controller_f32,
    counts: *mut u32,
    n: usize,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { fault_counts::<f32>(c, counts, n) }
}
