//! The navigation's tuning ([`NavConfig`]): the suite's datasheet figures and the
//! monitor's limits, `nav.*` of the configuration (keys `0x0Exx`, docs/PROTOCOL.md).

use crate::config::{ConfigError, ConfigErrorReason};
use crate::config_keys::key_name;
use crate::real::{c, Real};

use super::{attitude, CAMERA_RING};

/// The filter's tuning: the suite's datasheet figures (not the realised errors) and the
/// monitor's limits. Defaults: [`NavConfig::nominal`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct NavConfig<T> {
    /// Gyro angle random walk (rad/sqrt(s)).
    pub gyro_arw: T,
    /// Gyro bias random walk (rad/s/sqrt(s)).
    pub gyro_rrw: T,
    /// Prior 1 sigma of the gyro's initial bias (rad/s).
    pub gyro_bias_sigma: T,
    /// Largest plausible |gyro| (rad/s).
    pub gyro_range: T,
    /// Identical gyro readings in a row that declare it frozen.
    pub gyro_frozen_steps: u32,
    /// Star tracker noise (rad, 1 sigma).
    pub star_noise: T,
    /// Star tracker latency (control steps, < 256).
    pub star_latency: u32,
    /// Star tracker innovation gate (sigmas).
    pub star_gate: T,
    /// Steps without a star sample before it is stale.
    pub star_stale_steps: u32,
    /// Gated star samples in a row after which one is accepted with inflated covariance.
    pub star_reacquire: u32,
    /// Encoder noise (rad, 1 sigma; quantization `q / sqrt(12)` included).
    pub encoder_noise: T,
    /// The model's acceleration error on the left arm's joints (rad/s^2, 1 sigma).
    pub model_accel_noise: T,
    /// The model's acceleration error on the carrier's attitude (rad/s^2, 1 sigma; plus
    /// `model_accel_fraction` of its peak): the rate for the laws is the gyro's, less its
    /// bias, tracked with the model's acceleration. Large (1e6): the gyro's rate as read.
    pub carrier_accel_noise: T,
    /// The model's acceleration error in proportion to the largest acceleration it
    /// predicted over the last `model_accel_memory` seconds (actuator lag, command delay,
    /// mass-property error: a transient's torques are not delivered as commanded, nor when).
    pub model_accel_fraction: T,
    /// The actuators' torque bandwidth the propagation assumes (Hz; a first-order lag of
    /// the commanded torques; 0: delivered as commanded).
    pub actuator_bandwidth: T,
    /// Memory of that peak (s; it decays as `exp(-t / memory)`).
    pub model_accel_memory: T,
    /// Acceleration noise of the right arm's joints, tracked without the model (rad/s^2).
    pub free_accel_noise: T,
    /// Encoder innovation gate (sigmas).
    pub encoder_gate: T,
    /// Steps without an encoder sample before it is stale.
    pub encoder_stale_steps: u32,
    /// Path of the estimate under an unchanged reading that declares an encoder frozen (rad).
    pub encoder_frozen_angle: T,
    /// Gated encoder samples in a row after which the tracker re-acquires.
    pub encoder_reacquire: u32,
    /// Estimate the encoder offsets (closure, camera).
    pub offsets: bool,
    /// Prior 1 sigma of each encoder offset (rad).
    pub offset_sigma: T,
    /// Offset random walk kept in the filter (rad/sqrt(s)).
    pub offset_walk: T,
    /// Closure residual noise: position (m) and angle (rad), 1 sigma.
    pub closure_noise: [T; 2],
    /// Offset-filter gate (sigmas).
    pub offset_gate: T,
    /// Camera noise: position (m) and angle (rad), 1 sigma.
    pub camera_noise: [T; 2],
    /// Camera latency (control steps, 1..=63: a camera sample is at least a step old).
    pub camera_latency: u32,
}

/// Why a navigation configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum NavConfigError {
    /// A real parameter is negative or not finite (its name).
    Invalid(&'static str),
    /// A latency beyond its ring (its name).
    Latency(&'static str),
    /// Not while the controller is Active.
    Busy,
}

impl core::fmt::Display for NavConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Invalid(n) => write!(f, "navigation `{n}` must be finite and >= 0"),
            Self::Latency(n) => write!(f, "navigation `{n}` is outside 1..ring length"),
            Self::Busy => f.write_str("navigation tuning refused: not while Active"),
        }
    }
}

impl core::error::Error for NavConfigError {}

impl<T: Real> NavConfig<T> {
    /// The nominal suite of docs/MODEL.md ("Flight sensor suite"): a tactical gyro, a
    /// 10 Hz star tracker with 100 ms latency, 20-bit encoders with 1e-4 rad offsets, the
    /// 20 Hz docking camera.
    pub fn nominal() -> Self {
        Self {
            gyro_arw: c(2.9e-6),
            gyro_rrw: c(1e-8),
            gyro_bias_sigma: c(5e-5),
            gyro_range: c(1.0),
            gyro_frozen_steps: 50,
            star_noise: c(2e-5),
            star_latency: 100,
            star_gate: c(6.0),
            star_stale_steps: 1000,
            star_reacquire: 5,
            encoder_noise: c(3e-6),
            // The joint trackers lean on the encoders, not on the model: with up to 5 ms
            // of command delay, a 10 Hz carrier actuator and 14-bit encoders (the
            // flight-sensors campaign) a model-led tracker lags the joint rates by about
            // 90 deg at the loop's 12 Hz and the loop settles into a limit cycle
            // (docs/CONTROLLER.md, "Navigation": 0.05 and 0.25 before).
            model_accel_noise: c(4.0),
            carrier_accel_noise: c(0.05),
            model_accel_fraction: c(2.0),
            model_accel_memory: c(0.03),
            actuator_bandwidth: c(60.0),
            free_accel_noise: c(0.5),
            encoder_gate: c(8.0),
            encoder_stale_steps: 20,
            encoder_frozen_angle: c(2e-3),
            encoder_reacquire: 10,
            offsets: true,
            offset_sigma: c(1e-4),
            offset_walk: c(1e-8),
            // The closure model's own error: its rows come at 1 kHz with errors correlated
            // over many steps (quantization, the trackers' lag), so each is worth far
            // less than its encoders' noise says (docs/CONTROLLER.md "Encoder offsets":
            // without it, a closure row was refused at 8,574 of the nominal flight's
            // 25,000 steps).
            closure_noise: [c(1e-4), c(1e-4)],
            offset_gate: c(8.0),
            camera_noise: [c(2e-4), c(1e-3)],
            camera_latency: 50,
        }
    }

    /// Every real parameter with its configuration key's name (all must be finite and
    /// `>= 0`).
    pub(crate) fn reals(&self) -> [(T, &'static str); 22] {
        [
            (self.gyro_arw, key_name!("nav.gyro_arw")),
            (self.gyro_rrw, key_name!("nav.gyro_rrw")),
            (self.gyro_bias_sigma, key_name!("nav.gyro_bias_sigma")),
            (self.gyro_range, key_name!("nav.gyro_range")),
            (self.star_noise, key_name!("nav.star_noise")),
            (self.star_gate, key_name!("nav.star_gate")),
            (self.encoder_noise, key_name!("nav.encoder_noise")),
            (self.model_accel_noise, key_name!("nav.model_accel_noise")),
            (
                self.carrier_accel_noise,
                key_name!("nav.carrier_accel_noise"),
            ),
            (
                self.model_accel_fraction,
                key_name!("nav.model_accel_fraction"),
            ),
            (self.model_accel_memory, key_name!("nav.model_accel_memory")),
            (self.actuator_bandwidth, key_name!("nav.actuator_bandwidth")),
            (self.free_accel_noise, key_name!("nav.free_accel_noise")),
            (self.encoder_gate, key_name!("nav.encoder_gate")),
            (
                self.encoder_frozen_angle,
                key_name!("nav.encoder_frozen_angle"),
            ),
            (self.offset_sigma, key_name!("nav.offset_sigma")),
            (self.offset_walk, key_name!("nav.offset_walk")),
            (self.closure_noise[0], key_name!("nav.closure_noise[0]")),
            (self.closure_noise[1], key_name!("nav.closure_noise[1]")),
            (self.offset_gate, key_name!("nav.offset_gate")),
            (self.camera_noise[0], key_name!("nav.camera_noise[0]")),
            (self.camera_noise[1], key_name!("nav.camera_noise[1]")),
        ]
    }

    /// [`NavConfig::validated`] as a configuration error naming the key.
    pub(crate) fn check(&self) -> Result<(), ConfigError> {
        let reason = match self.validated() {
            Ok(_) => return Ok(()),
            Err(NavConfigError::Invalid(name)) => {
                let finite = self
                    .reals()
                    .iter()
                    .all(|(v, n)| *n != name || v.is_finite());
                let r = if finite {
                    ConfigErrorReason::Negative
                } else {
                    ConfigErrorReason::NonFinite
                };
                (name, r)
            }
            Err(NavConfigError::Latency(name)) => (name, ConfigErrorReason::OutOfRange),
            // Not raised by `validated`.
            Err(NavConfigError::Busy) => {
                (key_name!("nav.offsets"), ConfigErrorReason::Inconsistent)
            }
        };
        Err(ConfigError {
            field: reason.0,
            reason: reason.1,
        })
    }

    /// Checks every value.
    pub fn validated(self) -> Result<Self, NavConfigError> {
        let reals = self.reals();
        for (v, name) in reals {
            if !(v.is_finite() && v >= T::zero()) {
                return Err(NavConfigError::Invalid(name));
            }
        }
        if self.star_latency as usize >= attitude::RING {
            return Err(NavConfigError::Latency(key_name!("nav.star_latency")));
        }
        if self.camera_latency == 0 || self.camera_latency as usize >= CAMERA_RING {
            return Err(NavConfigError::Latency(key_name!("nav.camera_latency")));
        }
        Ok(self)
    }
}
