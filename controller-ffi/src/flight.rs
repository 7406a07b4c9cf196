//! `dsr_step_flight_at_*` and `dsr_get_navigation_*` (since 1.4): the controller on the
//! flight sensor suite (gyro, star tracker, joint encoders, docking camera, force sensor;
//! nothing measures the carrier's position or linear velocity, nor the joint rates), its
//! navigation estimating the state (docs/CONTROLLER.md "Navigation"), and the estimate
//! with its standard deviations. The navigation's tuning is the `nav.*` configuration
//! keys (`DSR_KEY_NAV_*`).

use core::mem::size_of;

use controller::nav::{Fresh, Measurements, NavTelemetry};
use controller::Real;

use crate::controller::{handle, step_status, write_versioned, Abi};
use crate::status::*;
use crate::types::{dsr_controller_f32, dsr_controller_f64, dsr_output_f32, dsr_output_f64};

/// `fresh` bit: the gyro's rate is a new sample.
pub const DSR_FRESH_GYRO: u32 = 1u32 << 0;
/// `fresh` bit: the star tracker's attitude is a new sample.
pub const DSR_FRESH_STAR: u32 = 1u32 << 1;
/// `fresh` bit: the docking camera's pose is a new sample.
pub const DSR_FRESH_CAMERA: u32 = 1u32 << 2;
/// `fresh` bit: the force sensor's reading is a new sample.
pub const DSR_FRESH_FORCE: u32 = 1u32 << 3;
/// `fresh` bit of encoder `j` (0..5, `th1..th6`): `DSR_FRESH_ENCODER_0 << j`.
pub const DSR_FRESH_ENCODER_0: u32 = 1u32 << 4;
/// Every `fresh` bit; others are refused (`DSR_E_OUT_OF_RANGE`).
pub const DSR_FRESH_ALL: u32 = 0x03FFu32;

const _: () = {
    assert!(DSR_FRESH_GYRO == Fresh::GYRO.0 as u32);
    assert!(DSR_FRESH_STAR == Fresh::STAR.0 as u32);
    assert!(DSR_FRESH_CAMERA == Fresh::CAMERA.0 as u32);
    assert!(DSR_FRESH_FORCE == Fresh::FORCE.0 as u32);
    assert!(DSR_FRESH_ENCODER_0 == Fresh::encoder(0).0 as u32);
    assert!(DSR_FRESH_ALL == Fresh::ALL.0 as u32);
};

/// One frame of the flight sensor suite, double precision.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_measurements_f64 {
    /// Rate gyro about the carrier's axis (rad/s).
    pub gyro: f64,
    /// Star tracker: the carrier attitude `th0` when sampled, `nav.star_latency` steps
    /// ago (rad).
    pub star: f64,
    /// Absolute joint encoders `th1..th6` (rad).
    pub encoders: [f64; 6],
    /// Docking camera: the plug pose `[xBt, yBt, thBt]` in the carrier frame when
    /// sampled, `nav.camera_latency` steps ago (m, m, rad).
    pub camera: [f64; 3],
    /// Contact force along the insertion axis (N).
    pub fe: f64,
    /// `DSR_FRESH_*` bits: which fields are new samples this step (a field without its
    /// bit is not used).
    pub fresh: u32,
    /// Zero.
    pub reserved: u32,
}

/// One frame of the flight sensor suite, single precision (same fields as
/// [`dsr_measurements_f64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_measurements_f32 {
    /// Rate gyro (rad/s).
    pub gyro: f32,
    /// Star tracker attitude (rad).
    pub star: f32,
    /// Joint encoders (rad).
    pub encoders: [f32; 6],
    /// Docking camera pose (m, m, rad).
    pub camera: [f32; 3],
    /// Contact force (N).
    pub fe: f32,
    /// `DSR_FRESH_*` bits.
    pub fresh: u32,
}

/// The navigation's estimate, double precision (versioned: `struct_size` first, as
/// `dsr_telemetry_*`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_navigation_f64 {
    /// In: `sizeof` this struct as the caller compiled it. Out: bytes filled.
    pub struct_size: u32,
    /// The navigation's flags of the last flight step (docs/CONTROLLER.md, `NavFlags`).
    pub flags: u32,
    /// Samples refused by a gate since init: star tracker, encoder, closure, camera.
    pub refused: [u32; 4],
    /// Estimated `th0` (rad) and its rate (rad/s).
    pub attitude: [f64; 2],
    /// Estimated gyro bias (rad/s).
    pub gyro_bias: f64,
    /// Standard deviations of `th0` (rad) and the bias (rad/s).
    pub attitude_std: [f64; 2],
    /// Estimated joint angles `th1..th6`, offsets removed (rad).
    pub joints: [f64; 6],
    /// Estimated joint rates (rad/s).
    pub joint_rates: [f64; 6],
    /// Standard deviations of joint 1's angle (rad) and rate (rad/s).
    pub joint_std: [f64; 2],
    /// Carrier linear velocity in the zero-momentum frame (m/s).
    pub velocity: [f64; 2],
    /// Estimated encoder offsets (rad).
    pub offsets: [f64; 6],
    /// Their standard deviations (rad).
    pub offset_std: [f64; 6],
}

/// The navigation's estimate, single precision (same fields as [`dsr_navigation_f64`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct dsr_navigation_f32 {
    /// In: `sizeof` as compiled. Out: bytes filled.
    pub struct_size: u32,
    /// Flags.
    pub flags: u32,
    /// Refused samples.
    pub refused: [u32; 4],
    /// `th0`, rate.
    pub attitude: [f32; 2],
    /// Gyro bias.
    pub gyro_bias: f32,
    /// Their deviations.
    pub attitude_std: [f32; 2],
    /// Joint angles.
    pub joints: [f32; 6],
    /// Joint rates.
    pub joint_rates: [f32; 6],
    /// Joint 1's deviations.
    pub joint_std: [f32; 2],
    /// Carrier velocity.
    pub velocity: [f32; 2],
    /// Encoder offsets.
    pub offsets: [f32; 6],
    /// Their deviations.
    pub offset_std: [f32; 6],
}

/// Size of version 1.4 of [`dsr_navigation_f64`]: the smallest `struct_size` accepted.
pub const DSR_NAVIGATION_F64_V1_SIZE: u32 = 288u32;
/// Size of version 1.4 of [`dsr_navigation_f32`]: the smallest `struct_size` accepted.
pub const DSR_NAVIGATION_F32_V1_SIZE: u32 = 156u32;

const _: () = {
    assert!(size_of::<dsr_navigation_f64>() == DSR_NAVIGATION_F64_V1_SIZE as usize);
    assert!(size_of::<dsr_navigation_f32>() == DSR_NAVIGATION_F32_V1_SIZE as usize);
    assert!(size_of::<dsr_measurements_f64>() == 104);
    assert!(size_of::<dsr_measurements_f32>() == 52);
};

/// The C flight types of one scalar.
pub(crate) trait Flight: Abi {
    type CMeasurements: Copy;
    type CNavigation: Copy;
    const NAVIGATION_V1_SIZE: u32;
    fn measurements(m: &Self::CMeasurements) -> Result<Measurements<Self>, dsr_status>;
    fn navigation(n: &NavTelemetry<Self>) -> Self::CNavigation;
}

macro_rules! flight {
    ($t:ty, $m:ident, $nav:ident, $v1:expr) => {
        impl Flight for $t {
            type CMeasurements = $m;
            type CNavigation = $nav;
            const NAVIGATION_V1_SIZE: u32 = $v1;
            fn measurements(m: &$m) -> Result<Measurements<$t>, dsr_status> {
                let fresh = u16::try_from(m.fresh)
                    .ok()
                    .filter(|f| u32::from(*f) & !DSR_FRESH_ALL == 0)
                    .ok_or(DSR_E_OUT_OF_RANGE)?;
                Ok(Measurements {
                    // Not read by the counted step: its time is `k dt`.
                    t: 0.0,
                    gyro: m.gyro,
                    star: m.star,
                    encoders: m.encoders,
                    camera: m.camera,
                    fe: m.fe,
                    fresh: Fresh(fresh),
                })
            }
            fn navigation(n: &NavTelemetry<$t>) -> $nav {
                $nav {
                    struct_size: $v1,
                    flags: n.flags.0,
                    refused: n.refused,
                    attitude: n.attitude,
                    gyro_bias: n.gyro_bias,
                    attitude_std: n.attitude_std,
                    joints: n.joints,
                    joint_rates: n.joint_rates,
                    joint_std: n.joint_std,
                    velocity: n.velocity,
                    offsets: n.offsets,
                    offset_std: n.offset_std,
                }
            }
        }
    };
}
flight!(
    f64,
    dsr_measurements_f64,
    dsr_navigation_f64,
    DSR_NAVIGATION_F64_V1_SIZE
);
flight!(
    f32,
    dsr_measurements_f32,
    dsr_navigation_f32,
    DSR_NAVIGATION_F32_V1_SIZE
);

/// # Safety
/// See [`dsr_step_flight_at_f64`].
unsafe fn step_flight<T: Flight + Real>(
    c: *mut T::CController,
    k: u64,
    m: *const T::CMeasurements,
    out: *mut T::COutput,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(m)?;
        check_ptr(out)?;
        // SAFETY: contract of dsr_step_flight_at_*.
        let h = unsafe { handle::<T>(c) }?;
        // SAFETY: non-null and aligned (checked), readable per the contract.
        let frame = T::measurements(unsafe { &*m })?;
        let o = h.controller.step_flight_at(k, &frame);
        // SAFETY: non-null and aligned (checked), writable per the contract.
        unsafe { core::ptr::write(out, T::output(&o)) };
        Ok(step_status(o.status.faults))
    };
    status_of(run())
}

/// # Safety
/// See [`dsr_get_navigation_f64`].
unsafe fn get_navigation<T: Flight + Real>(
    c: *mut T::CController,
    out: *mut T::CNavigation,
) -> dsr_status {
    let run = || -> Result<dsr_status, dsr_status> {
        check_ptr(out)?;
        // SAFETY: contract of dsr_get_navigation_*.
        let h = unsafe { handle::<T>(c) }?;
        let record = T::navigation(&h.controller.navigation());
        // SAFETY: `out` checked non-null and aligned, writable per the contract.
        unsafe { write_versioned(out, T::NAVIGATION_V1_SIZE, record) }
    };
    status_of(run())
}

/// One control step at step count `k` on the flight sensor suite (since 1.4): the
/// navigation propagates its model over the step with the torques it commanded, corrects
/// it with the fresh samples of `m` and estimates the state the laws act on. Time and its
/// checks as `dsr_step_at_f64`; status and `out` as `dsr_step_f64` (a `fresh` bit outside
/// `DSR_FRESH_ALL`: `DSR_E_OUT_OF_RANGE`, `out` untouched). A non-finite sample with its
/// `fresh` bit set is flagged by the navigation and not used.
///
/// # Safety
/// As `dsr_step_f64`; `m` null or readable.
#[no_mangle]
pub unsafe extern "C" fn dsr_step_flight_at_f64(
    c: *mut dsr_controller_f64,
    k: u64,
    m: *const dsr_measurements_f64,
    out: *mut dsr_output_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { step_flight::<f64>(c, k, m, out) }
}

/// The navigation's estimate of the last flight step and its standard deviations.
/// `out->struct_size` must be set, at least `DSR_NAVIGATION_F64_V1_SIZE`.
///
/// # Safety
/// As `dsr_step_f64` for `c`; `out` null or a writable struct of `out->struct_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn dsr_get_navigation_f64(
    c: *mut dsr_controller_f64,
    out: *mut dsr_navigation_f64,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { get_navigation::<f64>(c, out) }
}

/// As `dsr_step_flight_at_f64`, single precision.
///
/// # Safety
/// As `dsr_step_flight_at_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_step_flight_at_f32(
    c: *mut dsr_controller_f32,
    k: u64,
    m: *const dsr_measurements_f32,
    out: *mut dsr_output_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { step_flight::<f32>(c, k, m, out) }
}

/// As `dsr_get_navigation_f64`, single precision (`DSR_NAVIGATION_F32_V1_SIZE`).
///
/// # Safety
/// As `dsr_get_navigation_f64`.
#[no_mangle]
pub unsafe extern "C" fn dsr_get_navigation_f32(
    c: *mut dsr_controller_f32,
    out: *mut dsr_navigation_f32,
) -> dsr_status {
    // SAFETY: forwarded contract.
    unsafe { get_navigation::<f32>(c, out) }
}
