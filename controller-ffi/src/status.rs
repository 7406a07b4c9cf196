//! The status code every call returns, and the pointer checks that produce most of them.

use core::mem::align_of;

/// Result of every call. Negative: refused, nothing was changed (outputs untouched).
/// Zero: done. Positive: a step ran but refused its sensors; the output is the safe output
/// (zero torques) and its `faults` say why; or, from `dsr_pop_event_*` only,
/// `DSR_NO_EVENT`.
pub type dsr_status = i32;

/// Done.
pub const DSR_OK: dsr_status = 0;
/// Step: a sensor value is NaN or infinite. Safe output (zero torques), fault
/// `DSR_FAULT_INPUT_NON_FINITE`; the controller's state did not advance.
pub const DSR_STEP_INPUT_NON_FINITE: dsr_status = 1;
/// Step: refused for another reason (sensor out of range, time not advancing, model or
/// distribution singular, non-finite result: see `faults`). Safe output; state not advanced.
pub const DSR_STEP_REFUSED: dsr_status = 2;
/// `dsr_pop_event_*`: the event queue is empty; nothing was written (since 1.3).
pub const DSR_NO_EVENT: dsr_status = 3;

/// A required pointer is null.
pub const DSR_E_NULL: dsr_status = -1;
/// A pointer is not aligned for its type (storage: `dsr_storage_align_*`).
pub const DSR_E_MISALIGNED: dsr_status = -2;
/// The storage is smaller than `dsr_storage_size_*`.
pub const DSR_E_STORAGE_TOO_SMALL: dsr_status = -3;
/// The handle does not point to a controller initialised by `dsr_init_*` of this variant.
pub const DSR_E_NOT_INITIALIZED: dsr_status = -4;
/// The configuration is invalid as a whole (a field out of its domain or inconsistent
/// with another); `dsr_config_error` names the field.
pub const DSR_E_INVALID_CONFIG: dsr_status = -5;
/// A configuration key is not in the key table (docs/PROTOCOL.md, "Configuration key table").
pub const DSR_E_UNKNOWN_KEY: dsr_status = -6;
/// A configuration value is NaN or infinite where a finite value is required.
pub const DSR_E_NON_FINITE_VALUE: dsr_status = -7;
/// A configuration value is not a valid enum index, bool or integer for its key.
pub const DSR_E_OUT_OF_RANGE: dsr_status = -8;
/// `dsr_config_set`: the configuration already holds `DSR_CONFIG_MAX_ENTRIES` entries.
pub const DSR_E_CONFIG_FULL: dsr_status = -9;
/// Reconfiguration while Active (disable first).
pub const DSR_E_BUSY: dsr_status = -10;
/// An argument out of its domain (a command code, an entry count, an index).
pub const DSR_E_INVALID_ARGUMENT: dsr_status = -11;
/// A versioned struct's `struct_size` is smaller than its first version, or a
/// `dsr_config`'s differs from this library's.
pub const DSR_E_STRUCT_SIZE: dsr_status = -12;

/// `p` is non-null and aligned for `U`.
pub(crate) fn check_ptr<U>(p: *const U) -> Result<(), dsr_status> {
    if p.is_null() {
        Err(DSR_E_NULL)
    } else if !(p as usize).is_multiple_of(align_of::<U>()) {
        Err(DSR_E_MISALIGNED)
    } else {
        Ok(())
    }
}

pub(crate) fn status_of(code: Result<dsr_status, dsr_status>) -> dsr_status {
    match code {
        Ok(c) | Err(c) => c,
    }
}
