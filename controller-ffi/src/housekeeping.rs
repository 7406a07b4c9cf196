//! `dsr_get_housekeeping_*` and `dsr_pop_event_*` (since 1.3): the housekeeping record
//! and the event queue, with the dictionary's event IDs (`DSR_EVENT_*`) and severities.

use core::mem::size_of;

use controller::{Event, Housekeeping, Real, Severity};

use crate::controller::{handle, mode_code, write_versioned, Abi};
use crate::status::*;
use crate::types::{dsr_controller_f32, dsr_controller_f64};

/// Event: the mode changed; `arg = from | to << 8` (`DSR_MODE_*`).
pub const DSR_EVENT_MODE_CHANGED: u32 = 0x0001u32;
/// Event: the mission stage changed; `arg` = the new `DSR_STAGE_*`.
pub const DSR_EVENT_STAGE_CHANGED: u32 = 0x0002u32;
/// Event: a mode command was applied; `arg` = its `DSR_COMMAND_*`.
pub const DSR_EVENT_COMMAND_ACCEPTED: u32 = 0x0003u32;
/// Event: a mode command had no effect in this mode (Enable while Active or in Safe).
pub const DSR_EVENT_COMMAND_IGNORED: u32 = 0x0004u32;
/// Event: a configuration was loaded (`dsr_reconfigure_*`).
pub const DSR_EVENT_CONFIG_LOADED: u32 = 0x0005u32;
/// Event: a configuration was refused; `arg` 1 while Active, 2 invalid.
pub const DSR_EVENT_CONFIG_REFUSED: u32 = 0x0006u32;
/// Event IDs `DSR_EVENT_FAULT_BASE + i`: fault bit `i` latched for the first time since
/// init or Reset; `arg` = the step's fault bits.
pub const DSR_EVENT_FAULT_BASE: u32 = 0x0100u32;
/// Events the controller's queue holds; more are counted as dropped.
pub const DSR_EVENT_QUEUE_CAPACITY: u32 = 16u32;

/// Severity: nominal change.
pub const DSR_SEVERITY_INFO: u32 = 0u32;
/// Severity: controlled, degraded.
pub const DSR_SEVERITY_WARNING: u32 = 1u32;
/// Severity: a step or the start was refused.
pub const DSR_SEVERITY_ERROR: u32 = 2u32;
/// Severity: safe mode.
pub const DSR_SEVERITY_CRITICAL: u32 = 3u32;

const _: () = {
    use controller::events::{EventId, EVENT_CAPACITY};
    assert!(DSR_EVENT_MODE_CHANGED == EventId::MODE_CHANGED.0 as u32);
    assert!(DSR_EVENT_STAGE_CHANGED == EventId::STAGE_CHANGED.0 as u32);
    assert!(DSR_EVENT_COMMAND_ACCEPTED == EventId::COMMAND_ACCEPTED.0 as u32);
    assert!(DSR_EVENT_COMMAND_IGNORED == EventId::COMMAND_IGNORED.0 as u32);
    assert!(DSR_EVENT_CONFIG_LOADED == EventId::CONFIG_LOADED.0 as u32);
    assert!(DSR_EVENT_CONFIG_REFUSED == EventId::CONFIG_REFUSED.0 as u32);
    assert!(DSR_EVENT_FAULT_BASE == EventId::FAULT_BASE as u32);
    assert!(DSR_EVENT_QUEUE_CAPACITY as usize == EVENT_CAPACITY);
    assert!(DSR_SEVERITY_INFO == Severity::Info as u32);
    assert!(DSR_SEVERITY_WARNING == Severity::Warning as u32);
    assert!(DSR_SEVERITY_ERROR == Severity::Error as u32);
    assert!(DSR_SEVERITY_CRITICAL == Severity::Critical as u32);
};

/// One event, double precision.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_event_f64 {
    /// `DSR_EVENT_*` (or `DSR_EVENT_FAULT_BASE + bit`).
    pub id: u32,
    /// `DSR_SEVERITY_*`.
    pub severity: u32,
    /// The ID's argument.
    pub arg: u32,
    /// Zero.
    pub reserved: u32,
    /// Steps called since init when it was raised (refused ones included).
    pub step: u64,
    /// Time of the last taken step then (s since capture; NaN before the first).
    pub t: f64,
}

/// One event, single precision (same fields as [`dsr_event_f64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_event_f32 {
    /// `DSR_EVENT_*`.
    pub id: u32,
    /// `DSR_SEVERITY_*`.
    pub severity: u32,
    /// The ID's argument.
    pub arg: u32,
    /// Time of the last taken step (s).
    pub t: f32,
    /// Steps called since init.
    pub step: u64,
}

/// The housekeeping record, double precision (versioned: `struct_size` first, as
/// `dsr_telemetry_*`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_housekeeping_f64 {
    /// In: `sizeof` this struct as the caller compiled it. Out: bytes filled.
    pub struct_size: u32,
    /// `DSR_MODE_*` now.
    pub mode: u32,
    /// `DSR_STAGE_*` of the last taken step.
    pub stage: u32,
    /// `DSR_FAULT_*` bits of the last step.
    pub faults: u32,
    /// `DSR_FAULT_*` bits raised since init or the last Reset.
    pub latched: u32,
    /// Refused steps in a row now (Safe latches at `fault_limit`).
    pub refused_in_row: u32,
    /// Standby -> Active transitions since init.
    pub activations: u32,
    /// The contact estimator's flags of its last update.
    pub contact_flags: u32,
    /// The navigation's flags of the last flight step (0 on the full-state step).
    pub nav_flags: u32,
    /// Events waiting (`dsr_pop_event_*`).
    pub events_pending: u32,
    /// Events raised since init.
    pub events_raised: u32,
    /// Events the full queue could not take.
    pub events_dropped: u32,
    /// Steps called since init, refused ones included.
    pub steps: u64,
    /// Of those, refused.
    pub refused: u64,
    /// Time of the last taken step (s since capture; NaN before the first).
    pub t: f64,
    /// Momentum the carrier's wheel has taken from the commanded `tau0` (N m s).
    pub wheel_momentum: f64,
    /// Contact estimator `[Ke, Be]` (N/m, N s/m).
    pub contact_theta: [f64; 2],
    /// Contact estimator: the force sensor's bias (N).
    pub contact_bias: f64,
    /// The planner's stiffness `Kp` (N/m).
    pub plan_stiffness: f64,
    /// Navigation: gyro bias estimate (rad/s).
    pub gyro_bias: f64,
    /// Navigation: attitude standard deviation (rad).
    pub attitude_std: f64,
}

/// The housekeeping record, single precision (same fields as [`dsr_housekeeping_f64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_housekeeping_f32 {
    /// In: `sizeof` as compiled. Out: bytes filled.
    pub struct_size: u32,
    /// `DSR_MODE_*`.
    pub mode: u32,
    /// `DSR_STAGE_*`.
    pub stage: u32,
    /// Faults of the last step.
    pub faults: u32,
    /// Latched faults.
    pub latched: u32,
    /// Refused in a row.
    pub refused_in_row: u32,
    /// Activations.
    pub activations: u32,
    /// Contact estimator flags.
    pub contact_flags: u32,
    /// Navigation flags.
    pub nav_flags: u32,
    /// Events waiting.
    pub events_pending: u32,
    /// Events raised.
    pub events_raised: u32,
    /// Events dropped.
    pub events_dropped: u32,
    /// Steps called.
    pub steps: u64,
    /// Steps refused.
    pub refused: u64,
    /// Time of the last taken step (s).
    pub t: f32,
    /// Wheel momentum (N m s).
    pub wheel_momentum: f32,
    /// `[Ke, Be]`.
    pub contact_theta: [f32; 2],
    /// Force sensor bias (N).
    pub contact_bias: f32,
    /// `Kp` (N/m).
    pub plan_stiffness: f32,
    /// Gyro bias (rad/s).
    pub gyro_bias: f32,
    /// Attitude standard deviation (rad).
    pub attitude_std: f32,
}

/// Size of version 1.3 of [`dsr_housekeeping_f64`]: the smallest `struct_size` accepted.
pub const DSR_HOUSEKEEPING_F64_V1_SIZE: u32 = 128u32;
/// Size of version 1.3 of [`dsr_housekeeping_f32`]: the smallest `struct_size` accepted.
pub const DSR_HOUSEKEEPING_F32_V1_SIZE: u32 = 96u32;

const _: () = {
    assert!(size_of::<dsr_housekeeping_f64>() == DSR_HOUSEKEEPING_F64_V1_SIZE as usize);
    assert!(size_of::<dsr_housekeeping_f32>() == DSR_HOUSEKEEPING_F32_V1_SIZE as usize);
    assert!(size_of::<dsr_event_f64>() == 32);
    assert!(size_of::<dsr_event_f32>() == 24);
};

/// The C records of one scalar.
pub(crate) trait Records: Abi {
    type CHousekeeping: Copy;
    type CEvent: Copy;
    const HOUSEKEEPING_V1_SIZE: u32;
    fn housekeeping(h: &Housekeeping<Self>) -> Self::CHousekeeping;
    fn event(e: &Event<Self>) -> Self::CEvent;
}

macro_rules! records {
    ($t:ty, $hk:ident, $ev:ident, $v1:expr) => {
        impl Records for $t {
            type CHousekeeping = $hk;
            type CEvent = $ev;
            const HOUSEKEEPING_V1_SIZE: u32 = $v1;
            fn housekeeping(h: &Housekeeping<$t>) -> $hk {
                $hk {
                    struct_size: $v1,
                    mode: mode_code(h.mode),
                    stage: h.stage as u32,
                    faults: h.faults.0,
                    latched: h.latched.0,
                    refused_in_row: h.refused_in_row,
                    activations: h.activations,
                    contact_flags: u32::from(h.contact_flags.0),
                    nav_flags: h.nav_flags.0,
                    events_pending: h.events_pending,
                    events_raised: h.events_raised,
                    events_dropped: h.events_dropped,
                    steps: h.steps,
                    refused: h.refused,
                    t: h.t,
                    wheel_momentum: h.wheel_momentum,
                    contact_theta: h.contact_theta,
                    contact_bias: h.contact_bias,
                    plan_stiffness: h.plan_stiffness,
                    gyro_bias: h.gyro_bias,
                    attitude_std: h.attitude_std,
                }
            }
            // The f64 struct has a `reserved` word the f32 one does not.
            #[allow(clippy::needless_update)]
            fn event(e: &Event<$t>) -> $ev {
                $ev {
                    id: u32::from(e.id.0),
                    severity: e.severity as u32,
                    arg: e.arg,
                    t: e.t,
                    step: e.step,
                    ..Default::default()
                }
            }
        }
    };
}
records!(
    f64,
    dsr_housekeeping_f64,
    dsr_event_f64,
    DSR_HOUSEKEEPING_F64_V1_SIZE
);
records!(
    f32,
    dsr_housekeeping_f32,
    dsr_event_f32,
    DSR_HOUSEKEEPING_F32_V1_SIZE
);

/// # Safety
/// See [`dsr_get_housekeeping_f64`].
unsafe fn get_housekeeping<T: Records + Real>(
    c: *mut T::CController,
    out: *mut T::CHousekeeping,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        // SAFETY: contract of dsr_get_housekeeping_*.
        let h = unsafe { handle::<T>(c) }?;
        let record = T::housekeeping(&h.controller.housekeeping());
        // SAFETY: `out` checked non-null and aligned, writable per the contract.
        unsafe { write_versioned(out, T::HOUSEKEEPING_V1_SIZE, record) }
    };
    status_of(run())
}

/// # Safety
/// See [`dsr_pop_event_f64`].
unsafe fn pop_event<T: Records + Real>(c: *mut T::CController, out: *mut T::CEvent) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        // SAFETY: contract of dsr_pop_event_*.
        let h = unsafe { handle::<T>(c) }?;
        match h.controller.pop_event() {
            Some(e) => {
                // SAFETY: non-null, aligned (checked), writable per the contract.
                unsafe { core::ptr::write(out, T::event(&e)) };
                Ok(DSR_OK)
            }
            None => Ok(DSR_NO_EVENT),
        }
    };
    status_of(run())
}

/// The housekeeping record now: counts, time, mode, stage, faults, estimator states,
/// the event queue's fill. `out->struct_size` must be set, at least
/// `DSR_HOUSEKEEPING_F64_V1_SIZE`. Real-time (a copy); meant for a low rate (1 Hz).
///
/// # Safety
/// As `dsr_step_f64` for `c`; `out` null or a writable struct of `out->struct_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn dsr_get_housekeeping_f64(
    c: *mut dsr_controller_f64,
    out: *mut dsr_housekeeping_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { get_housekeeping::<f64>(c, out) }
}

/// The oldest event not yet taken, removed from the queue: `DSR_OK` and `*out` written,
/// or `DSR_NO_EVENT` (queue empty, `*out` untouched). Real-time; call it until
/// `DSR_NO_EVENT` after each step (at most `DSR_EVENT_QUEUE_CAPACITY` events wait).
///
/// # Safety
/// As `dsr_step_f64` for `c`; `out` null or writable.
#[no_mangle]
pub unsafe extern "C" fn dsr_pop_event_f64(
    c: *mut dsr_controller_f64,
    out: *mut dsr_event_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { pop_event::<f64>(c, out) }
}

/// As `dsr_get_housekeeping_f64`, single precision (`DSR_HOUSEKEEPING_F32_V1_SIZE`).
///
/// # Safety
/// As `dsr_get_housekeeping_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_get_housekeeping_f32(
    c: *mut dsr_controller_f32,
    out: *mut dsr_housekeeping_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { get_housekeeping::<f32>(c, out) }
}

/// As `dsr_pop_event_f64`, single precision.
///
/// # Safety
/// As `dsr_pop_event_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_pop_event_f32(
    c: *mut dsr_controller_f32,
    out: *mut dsr_event_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { pop_event::<f32>(c, out) }
}
