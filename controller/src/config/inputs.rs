//! What the controller is fed, before the laws see it: the measurement filters and the
//! limits beyond which a sensor frame is refused (**ours**; docs/CONTROLLER.md
//! "Measurement noise", "Modes, faults and the safe output").

use crate::real::{c, Real};

/// Measurement filtering ahead of the laws (**ours**, docs/CONTROLLER.md "Measurement noise").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FilterConfig<T> {
    /// Crossover of the complementary filter on the nine measured coordinates `q` (Hz):
    /// below it the coordinate measurement, above it the integrated rate; `0` = off.
    pub angle_bandwidth: T,
    /// Bandwidth of the first-order low-pass on the nine measured rates `q'` (Hz); `0` =
    /// off (the rates are used as measured).
    pub rate_bandwidth: T,
    /// White noise of the measured rates `qc'` (rad/s, 1 sigma per sample, the sensors'
    /// datasheet figure; **ours**): above 0 those four rates are tracked with the model's
    /// acceleration (`filter::RateTracker`, the navigation's model-error figures) in place
    /// of the low-pass; `0` = off. The full-state input only (the sensor suite's
    /// navigation tracks its own).
    pub rate_noise: T,
    /// Random walk of the model's acceleration error the rate tracker estimates
    /// (rad/s^2/sqrt(s); **ours**): how fast a persistent model error may change.
    pub accel_walk: T,
    /// White noise of the measured coordinates `qc` (rad, 1 sigma per sample, the
    /// sensors' datasheet figure; **ours**): above 0, with `rate_noise`, the tracker also
    /// reads the four coordinates (a three-state filter per coordinate: angle, rate, model
    /// acceleration error), and its angles replace the complementary filter's; `0` = off.
    pub angle_noise: T,
}

impl<T: Real> FilterConfig<T> {
    /// Every filter off (the measurements used as they come).
    pub fn off() -> Self {
        Self {
            angle_bandwidth: T::zero(),
            rate_bandwidth: T::zero(),
            rate_noise: T::zero(),
            accel_walk: c(0.1),
            angle_noise: T::zero(),
        }
    }
}

/// Limits beyond which a sensor frame is refused as out of range (**ours**).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct InputLimits<T> {
    /// `|x0|, |y0|` (m).
    pub position: T,
    /// `|th_i|` (rad).
    pub angle: T,
    /// `|x0'|, |y0'|` (m/s).
    pub speed: T,
    /// `|th_i'|` (rad/s).
    pub rate: T,
    /// `|Fe|` (N).
    pub force: T,
    /// Largest advance of the sensor time since the last accepted step, in control periods
    /// `dt`, while the motors are driven; more is refused (`Faults::TIME_JUMP`). Absent from
    /// a file: [`InputLimits::DEFAULT_TIME_JUMP`].
    #[cfg_attr(feature = "serde", serde(default = "InputLimits::default_time_jump"))]
    pub time_jump: T,
    /// Relative tolerance on one control period, in (0, 1): a step whose interval since the
    /// last taken step differs from `dt` by more than `period_tolerance dt` is flagged
    /// (`Faults::OFF_PERIOD`) and integrated with its true interval (docs/CONTROLLER.md
    /// "Time"). Absent from a file: [`InputLimits::DEFAULT_PERIOD_TOLERANCE`].
    #[cfg_attr(
        feature = "serde",
        serde(default = "InputLimits::default_period_tolerance")
    )]
    pub period_tolerance: T,
}

impl<T: Real> InputLimits<T> {
    /// 20 periods (20 ms at 1 kHz): a few lost frames pass, a clock that jumps does not.
    pub const DEFAULT_TIME_JUMP: f64 = 20.0;
    /// [`Self::DEFAULT_TIME_JUMP`] as `T`.
    pub fn default_time_jump() -> T {
        c(Self::DEFAULT_TIME_JUMP)
    }
    /// A quarter of a period: a scheduler's jitter passes, a missed cycle (2 periods) or a
    /// frame half a period early does not.
    pub const DEFAULT_PERIOD_TOLERANCE: f64 = 0.25;
    /// [`Self::DEFAULT_PERIOD_TOLERANCE`] as `T`.
    pub fn default_period_tolerance() -> T {
        c(Self::DEFAULT_PERIOD_TOLERANCE)
    }
}
