//! The flight sensor suite on the wire (protocol version 4): the frame the controller's
//! navigation estimates the state from (`controller::Measurements`), and the navigation's
//! telemetry back (`controller::NavTelemetry`).

use super::float::{get_array, put_all};
use super::WireFloat;
use crate::wire::{Overflow, Reader, Underflow, Writer};

/// Payload length of [`Navigation`].
pub const NAVIGATION_LEN: usize = 130;

/// The defined bits of [`FlightFrame::fresh`] (`controller::Fresh`: gyro, star tracker,
/// camera, force sensor, encoders 1-6).
pub const FRESH_MASK: u16 = 0x03FF;
/// The defined bits of [`Navigation::flags`] (`controller::NavFlags`, 16 flags: all).
pub const NAV_FLAGS_MASK: u16 = 0xFFFF;

/// Host -> controller, once per step: what the flight sensors measured (instead of the
/// full state of a [`SensorFrame`](super::SensorFrame)). Nothing measures the carrier's
/// position or linear velocity, nor the joint rates.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FlightFrame<T: WireFloat> {
    /// Step index; time = k * 1 ms.
    pub k: u32,
    /// Rate gyro about the carrier's axis (rad/s).
    pub gyro: T,
    /// Star tracker: the carrier attitude `th0` when sampled (rad).
    pub star: T,
    /// Absolute joint encoders `th1..th6` (rad).
    pub encoders: [T; 6],
    /// Docking camera: the plug pose `[xBt, yBt, thBt]` in the carrier frame when
    /// sampled (m, m, rad).
    pub camera: [T; 3],
    /// Contact force along the insertion axis (N).
    pub fe: T,
    /// Which fields are new samples this step ([`FRESH_MASK`] bits; a field without its
    /// bit is ignored by the controller).
    pub fresh: u16,
}

impl<T: WireFloat> FlightFrame<T> {
    /// Payload length.
    pub const LEN: usize = 4 + 12 * T::SIZE + 2;

    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u32(self.k)?;
        self.gyro.put(w)?;
        self.star.put(w)?;
        put_all(w, &self.encoders)?;
        put_all(w, &self.camera)?;
        self.fe.put(w)?;
        w.u16(self.fresh)
    }

    /// `None`: an undefined `fresh` bit.
    pub(super) fn get(r: &mut Reader<'_>) -> Result<Option<Self>, Underflow> {
        let f = Self {
            k: r.u32()?,
            gyro: T::get(r)?,
            star: T::get(r)?,
            encoders: get_array(r)?,
            camera: get_array(r)?,
            fe: T::get(r)?,
            fresh: r.u16()?,
        };
        Ok((f.fresh & !FRESH_MASK == 0).then_some(f))
    }
}

/// Controller -> host: the navigation's estimate and its standard deviations
/// (`controller::NavTelemetry`), decimated as the [`Telemetry`](super::Telemetry) and sent
/// in the first step with line room after it (docs/PROTOCOL.md section 9).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Navigation {
    /// Step index of the estimate.
    pub k: u32,
    /// The navigation's flags of that step (`controller::NavFlags`).
    pub flags: u16,
    /// Estimated `th0` (rad) and its rate (rad/s).
    pub attitude: [f32; 2],
    /// Estimated gyro bias (rad/s).
    pub gyro_bias: f32,
    /// Standard deviations of `th0` (rad) and of the bias (rad/s).
    pub attitude_std: [f32; 2],
    /// Estimated joint angles `th1..th6`, offsets removed (rad).
    pub joints: [f32; 6],
    /// Estimated joint rates (rad/s).
    pub joint_rates: [f32; 6],
    /// Carrier linear velocity in the zero-momentum frame (m/s).
    pub velocity: [f32; 2],
    /// Estimated encoder offsets (rad).
    pub offsets: [f32; 6],
    /// Their standard deviations (rad).
    pub offset_std: [f32; 6],
}

impl Navigation {
    pub(super) fn put(&self, w: &mut Writer<'_>) -> Result<(), Overflow> {
        w.u32(self.k)?;
        w.u16(self.flags)?;
        put_all(w, &self.attitude)?;
        w.f32(self.gyro_bias)?;
        put_all(w, &self.attitude_std)?;
        put_all(w, &self.joints)?;
        put_all(w, &self.joint_rates)?;
        put_all(w, &self.velocity)?;
        put_all(w, &self.offsets)?;
        put_all(w, &self.offset_std)
    }

    pub(super) fn get(r: &mut Reader<'_>) -> Result<Self, Underflow> {
        Ok(Self {
            k: r.u32()?,
            flags: r.u16()?,
            attitude: get_array(r)?,
            gyro_bias: r.f32()?,
            attitude_std: get_array(r)?,
            joints: get_array(r)?,
            joint_rates: get_array(r)?,
            velocity: get_array(r)?,
            offsets: get_array(r)?,
            offset_std: get_array(r)?,
        })
    }
}

const _: () = assert!(4 + 2 + 31 * 4 == NAVIGATION_LEN);
const _: () = assert!(FlightFrame::<f32>::LEN == 54 && FlightFrame::<f64>::LEN == 102);
