//! The C types: enumerations as integers, the plain-C structs (layout frozen per major
//! version) and the compile-time checks that tie them to the controller's types.

use core::ffi::c_char;
use core::mem::size_of;

use controller::config_keys;
use controller::{Faults, Mode, Stage};

use crate::controller::Handle;

// Enumerations (as integers: C may pass any value, each is checked)

/// Mode: motors off, waiting for `motor_start` (auto-enable) or an Enable command.
pub const DSR_MODE_STANDBY: u32 = 0u32;
/// Mode: controlling.
pub const DSR_MODE_ACTIVE: u32 = 1u32;
/// Mode: latched safe state, zero torques until Reset.
pub const DSR_MODE_SAFE: u32 = 2u32;

/// Command: enable at the first step at or after `motor_start`.
pub const DSR_COMMAND_ENABLE: u32 = 0u32;
/// Command: motors off (Standby) until the next Enable.
pub const DSR_COMMAND_DISABLE: u32 = 1u32;
/// Command: back to the initial state (Standby, memory cleared, latched faults cleared).
pub const DSR_COMMAND_RESET: u32 = 2u32;
/// Command: latch the safe state.
pub const DSR_COMMAND_SAFE: u32 = 3u32;

/// Stage 1: stabilise the closed chain (0-5 s).
pub const DSR_STAGE_STABILIZE: u32 = 1u32;
/// Stage 2: carry the plug to the jack (5-15 s).
pub const DSR_STAGE_CLOSE: u32 = 2u32;
/// Stage 3: insert with a controlled force (15-25 s).
pub const DSR_STAGE_DOCK: u32 = 3u32;

/// Fault bit: a sensor value is NaN or infinite (step refused).
pub const DSR_FAULT_INPUT_NON_FINITE: u32 = 1u32 << 0;
/// Fault bit: a sensor value beyond the plausibility limits (step refused).
pub const DSR_FAULT_INPUT_OUT_OF_RANGE: u32 = 1u32 << 1;
/// Fault bit: time did not advance (step refused).
pub const DSR_FAULT_TIME_NOT_MONOTONIC: u32 = 1u32 << 2;
/// Fault bit: the model is singular at this configuration (step refused).
pub const DSR_FAULT_MODEL_SINGULAR: u32 = 1u32 << 3;
/// Fault bit: the tracking error reached the funnel edge (transformation clamped).
pub const DSR_FAULT_FUNNEL_EDGE: u32 = 1u32 << 4;
/// Fault bit: the funnel was widened at enable (initial error outside it).
pub const DSR_FAULT_FUNNEL_WIDENED: u32 = 1u32 << 5;
/// Fault bit: the torque distribution is singular (step refused).
pub const DSR_FAULT_DISTRIBUTION_SINGULAR: u32 = 1u32 << 6;
/// Fault bit: the computed torques are not finite (step refused).
pub const DSR_FAULT_OUTPUT_NON_FINITE: u32 = 1u32 << 7;
/// Fault bit: the safe mode is latched.
pub const DSR_FAULT_SAFE_MODE: u32 = 1u32 << 8;
/// Fault bit: sensor watchdog (set by the protocol node, never by this API).
pub const DSR_FAULT_WATCHDOG: u32 = 1u32 << 9;
/// Fault bit: pressing mode, the estimated jack cannot give the planned force before its
/// bottom; the reference stops short of it (the step is not refused).
pub const DSR_FAULT_FORCE_UNREACHABLE: u32 = 1u32 << 10;
/// Fault bit: while driving, time advanced by more than `input_limits.time_jump` control
/// periods since the last accepted step (step refused; since 1.1).
pub const DSR_FAULT_TIME_JUMP: u32 = 1u32 << 11;
/// Fault bit: an actuator did not follow its command (saturation the controller was not
/// told of); the start is shaped again, slower (the step is not refused; since 1.1).
pub const DSR_FAULT_ACTUATOR_MISMATCH: u32 = 1u32 << 12;
/// Fault bit: the start was refused (momentum beyond the wheel's capacity, or no
/// transition within the torque limits before stage 3); the motors stay off (since 1.1).
pub const DSR_FAULT_START_REFUSED: u32 = 1u32 << 13;
/// Fault bit: the interval since the last taken step was not one control period within
/// `input_limits.period_tolerance` (a missed cycle, or a frame early); the step is taken
/// with the true interval (not refused; since 1.3).
pub const DSR_FAULT_OFF_PERIOD: u32 = 1u32 << 14;
/// Number of fault bits (and of `dsr_fault_counts_*` counters), bit `i` = counter `i`.
pub const DSR_FAULT_COUNT: u32 = 15u32;

const _: () = {
    assert!(DSR_FAULT_INPUT_NON_FINITE == Faults::INPUT_NON_FINITE.0);
    assert!(DSR_FAULT_INPUT_OUT_OF_RANGE == Faults::INPUT_OUT_OF_RANGE.0);
    assert!(DSR_FAULT_TIME_NOT_MONOTONIC == Faults::TIME_NOT_MONOTONIC.0);
    assert!(DSR_FAULT_MODEL_SINGULAR == Faults::MODEL_SINGULAR.0);
    assert!(DSR_FAULT_FUNNEL_EDGE == Faults::FUNNEL_EDGE.0);
    assert!(DSR_FAULT_FUNNEL_WIDENED == Faults::FUNNEL_WIDENED.0);
    assert!(DSR_FAULT_DISTRIBUTION_SINGULAR == Faults::DISTRIBUTION_SINGULAR.0);
    assert!(DSR_FAULT_OUTPUT_NON_FINITE == Faults::OUTPUT_NON_FINITE.0);
    assert!(DSR_FAULT_SAFE_MODE == Faults::SAFE_MODE.0);
    assert!(DSR_FAULT_WATCHDOG == Faults::WATCHDOG.0);
    assert!(DSR_FAULT_FORCE_UNREACHABLE == Faults::FORCE_UNREACHABLE.0);
    assert!(DSR_FAULT_TIME_JUMP == Faults::TIME_JUMP.0);
    assert!(DSR_FAULT_ACTUATOR_MISMATCH == Faults::ACTUATOR_MISMATCH.0);
    assert!(DSR_FAULT_START_REFUSED == Faults::START_REFUSED.0);
    assert!(DSR_FAULT_OFF_PERIOD == Faults::OFF_PERIOD.0);
    assert!(DSR_FAULT_COUNT as usize == Faults::COUNT);
    assert!(DSR_STAGE_STABILIZE == Stage::Stabilize as u32);
    assert!(DSR_STAGE_CLOSE == Stage::Close as u32);
    assert!(DSR_STAGE_DOCK == Stage::Dock as u32);
    assert!(DSR_MODE_STANDBY == Mode::Standby as u32);
    assert!(DSR_MODE_ACTIVE == Mode::Active as u32);
    assert!(DSR_MODE_SAFE == Mode::Safe as u32);
};

// ----------------------------------------------------------------------------------------
// Plain-C structs (layout frozen per major version)

/// One sensor frame, double precision.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_sensors_f64 {
    /// Time since capture (s). Must increase from step to step. Not read by
    /// `dsr_step_at_f64` (its time is `k * dt`).
    pub t: f64,
    /// Generalised coordinates `q`, index: 0 `x0` (m), 1 `y0` (m), 2 `th0` carrier attitude
    /// (rad), 3-5 `th1..th3` left arm joints (rad), 6-8 `th4..th6` right arm joints (rad).
    /// Inertial frame, planar (docs/MODEL.md).
    pub q: [f64; 9],
    /// Their rates `q'`, same indices (m/s, rad/s).
    pub qd: [f64; 9],
    /// Measured contact force of the jack on the plug along the insertion axis (N).
    pub fe: f64,
}

/// One sensor frame, single precision (same fields and units as [`dsr_sensors_f64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_sensors_f32 {
    /// Time since capture (s). Not read by `dsr_step_at_f32` (its time is `k * dt`): in
    /// `float` one period is below the resolution of `t` from 16,384 s.
    pub t: f32,
    /// `q`: 0 `x0`, 1 `y0` (m), 2 `th0`, 3-5 `th1..th3` (left), 6-8 `th4..th6` (right) (rad).
    pub q: [f32; 9],
    /// `q'`, same indices (m/s, rad/s).
    pub qd: [f32; 9],
    /// Contact force along the insertion axis (N).
    pub fe: f32,
}

/// Output of one step, double precision: what to command and the step's status.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_output_f64 {
    /// Actuator torques, index: 0 `tau0` carrier attitude torque, 1-3 `tau1..tau3` left
    /// arm joints, 4-6 `tau4..tau6` right arm joints (N m). Zero on a refused step, in
    /// Standby and in Safe mode.
    pub torques: [f64; 7],
    /// Smallest fraction of the funnel half-width left over the four task components
    /// (1 at the centre, 0 at the edge, negative outside).
    pub funnel_margin: f64,
    /// Factor applied to the torques to respect the limits (1: not saturated).
    pub saturation: f64,
    /// Mission stage, `DSR_STAGE_*`.
    pub stage: u32,
    /// Mode after this step, `DSR_MODE_*`.
    pub mode: u32,
    /// Faults raised in this step, `DSR_FAULT_*` bits.
    pub faults: u32,
    /// Every fault raised since the last Reset, `DSR_FAULT_*` bits.
    pub latched: u32,
}

/// Output of one step, single precision (same fields, units and indices as
/// [`dsr_output_f64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_output_f32 {
    /// Torques `[tau0, tau1..tau6]` (N m).
    pub torques: [f32; 7],
    /// Funnel margin (1 centre, 0 edge).
    pub funnel_margin: f32,
    /// Saturation factor (1: not saturated).
    pub saturation: f32,
    /// `DSR_STAGE_*`.
    pub stage: u32,
    /// `DSR_MODE_*`.
    pub mode: u32,
    /// `DSR_FAULT_*` bits of this step.
    pub faults: u32,
    /// `DSR_FAULT_*` bits since the last Reset.
    pub latched: u32,
}

/// Telemetry of the last step, double precision. **Versioned**: set `struct_size` to
/// `sizeof(dsr_telemetry_f64)` before the call; the library fills the fields it knows
/// that fit and writes back how many bytes it filled. Later minor versions append fields
/// at the end only. Task-space vectors are `X = [th0 (rad), x_plug (m), y_plug (m),
/// th_plug (rad)]`: carrier attitude, plug position and attitude (docs/CONTROLLER.md).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_telemetry_f64 {
    /// In: `sizeof` this struct as the caller compiled it. Out: bytes filled.
    pub struct_size: u32,
    /// Zero.
    pub reserved: u32,
    /// Task vector `X` (measured).
    pub x: [f64; 4],
    /// `X'`.
    pub x_d: [f64; 4],
    /// Planned `Xd`.
    pub x_plan: [f64; 4],
    /// Compliant reference `Xc` (impedance outer loop).
    pub xc: [f64; 4],
    /// Tracking error `e = X - Xc`.
    pub e: [f64; 4],
    /// `e'`.
    pub e_d: [f64; 4],
    /// Funnel `mu(t)`.
    pub mu: f64,
    /// Sliding surface `S`.
    pub s: [f64; 4],
    /// RBF weight norm `|W|`.
    pub w_norm: f64,
    /// RBF output `rho = W^T phi`.
    pub rho: [f64; 4],
    /// Measured contact force `Fe` (N).
    pub fe: f64,
    /// Desired contact force `Fd` (N).
    pub fd: f64,
    /// Task-space command `tauX` (N m, N, N, N m).
    pub tau_x: [f64; 4],
}

/// Telemetry of the last step, single precision (same fields as [`dsr_telemetry_f64`],
/// versioned the same way).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_telemetry_f32 {
    /// In: `sizeof` this struct as the caller compiled it. Out: bytes filled.
    pub struct_size: u32,
    /// Zero.
    pub reserved: u32,
    /// `X`.
    pub x: [f32; 4],
    /// `X'`.
    pub x_d: [f32; 4],
    /// `Xd`.
    pub x_plan: [f32; 4],
    /// `Xc`.
    pub xc: [f32; 4],
    /// `e`.
    pub e: [f32; 4],
    /// `e'`.
    pub e_d: [f32; 4],
    /// `mu(t)`.
    pub mu: f32,
    /// `S`.
    pub s: [f32; 4],
    /// `|W|`.
    pub w_norm: f32,
    /// `rho`.
    pub rho: [f32; 4],
    /// `Fe` (N).
    pub fe: f32,
    /// `Fd` (N).
    pub fd: f32,
    /// `tauX`.
    pub tau_x: [f32; 4],
}

/// Size of version 1.0 of [`dsr_telemetry_f64`]: the smallest `struct_size` accepted.
pub const DSR_TELEMETRY_F64_V1_SIZE: u32 = 328u32;
/// Size of version 1.0 of [`dsr_telemetry_f32`]: the smallest `struct_size` accepted.
pub const DSR_TELEMETRY_F32_V1_SIZE: u32 = 168u32;

const _: () = {
    assert!(size_of::<dsr_telemetry_f64>() == DSR_TELEMETRY_F64_V1_SIZE as usize);
    assert!(size_of::<dsr_telemetry_f32>() == DSR_TELEMETRY_F32_V1_SIZE as usize);
    assert!(size_of::<dsr_sensors_f64>() == 160);
    assert!(size_of::<dsr_output_f64>() == 88);
    assert!(size_of::<dsr_config_entry>() == 16);
};

/// One configuration value: a key of the protocol's configuration key table
/// (docs/PROTOCOL.md, "Configuration key table"; `dsr_config_key_*`) and its value in the
/// field's SI unit (bools 0/1, enums as their index, `fault_limit` an integer).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_config_entry {
    /// Key, e.g. `0x0400` funnel `mu0`.
    pub key: u16,
    /// Zero.
    pub reserved: [u16; 3],
    /// Value.
    pub value: f64,
}

/// Most entries a [`dsr_config`] holds (every key of the table fits: a key appears once).
pub const DSR_CONFIG_MAX_ENTRIES: u32 = 256u32;

/// A controller configuration: the paper's defaults (docs/CONTROLLER.md) overlaid with up
/// to `DSR_CONFIG_MAX_ENTRIES` key/value entries, applied in order. Plain data: it can
/// be a cFS table image or an F Prime parameter block. Fill it with `dsr_config_init`
/// and `dsr_config_set` (which check each key and value), or by hand.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct dsr_config {
    /// `sizeof(dsr_config)`; set by `dsr_config_init`.
    pub struct_size: u32,
    /// Entries in use.
    pub count: u32,
    /// The overrides; `entries[0..count]` are used.
    pub entries: [dsr_config_entry; 256],
}

const _: () = assert!(DSR_CONFIG_MAX_ENTRIES as usize == 256);
const _: () = assert!(config_keys::KEY_COUNT <= DSR_CONFIG_MAX_ENTRIES as usize);

/// Why a configuration was refused.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct dsr_config_error {
    /// `DSR_CONFIG_REASON_*`.
    pub reason: u32,
    /// The entry's key for a refused entry (`DSR_E_UNKNOWN_KEY`, `..._NON_FINITE_VALUE`,
    /// `..._OUT_OF_RANGE`); 0xFFFF for a whole-configuration error.
    pub key: u16,
    /// Zero.
    pub reserved: u16,
    /// The offending field, e.g. `"funnel.mu0"`, NUL-terminated (truncated if longer).
    pub field: [c_char; 48],
}

/// No error.
pub const DSR_CONFIG_REASON_NONE: u32 = 0u32;
/// NaN or infinite where a finite value is required.
pub const DSR_CONFIG_REASON_NON_FINITE: u32 = 1u32;
/// Must be > 0.
pub const DSR_CONFIG_REASON_NON_POSITIVE: u32 = 2u32;
/// Must be >= 0.
pub const DSR_CONFIG_REASON_NEGATIVE: u32 = 3u32;
/// Outside its allowed interval, or not a valid enum index, bool or integer.
pub const DSR_CONFIG_REASON_OUT_OF_RANGE: u32 = 4u32;
/// Inconsistent with another field (e.g. `mu0 <= mu_inf`).
pub const DSR_CONFIG_REASON_INCONSISTENT: u32 = 5u32;
/// Not a key of the table.
pub const DSR_CONFIG_REASON_UNKNOWN_KEY: u32 = 6u32;

/// Opaque double-precision controller, in caller storage (`dsr_init_f64`).
#[derive(Debug)]
#[allow(dead_code)] // only ever reached through the handle pointer (a cast to `Handle`)
pub struct dsr_controller_f64(Handle<f64>);

/// Opaque single-precision controller, in caller storage (`dsr_init_f32`).
#[derive(Debug)]
#[allow(dead_code)] // only ever reached through the handle pointer (a cast to `Handle`)
pub struct dsr_controller_f32(Handle<f32>);
