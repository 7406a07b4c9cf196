//! What the controller knows of its actuators beyond their torque limits (issue 19):
//! the wheel's capacity, the shaped start, the mismatch monitor.

use crate::real::{c, Real};

/// What the controller knows of its actuators beyond their torque limits, and how it uses
/// that authority (**ours**; docs/CONTROLLER.md "Within the actuators").
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ActuatorModel<T> {
    /// Momentum the carrier's reaction wheel can store (N m s); `+inf`: unlimited.
    pub wheel_momentum: T,
    /// Thrusters unload the wheel (its momentum is then not a bound on the start).
    pub dumping: bool,
    /// Start from where the robot is at enable and join the plan over a transition shaped
    /// to the torque limits (false: the paper's reference, a step at enable).
    pub shaped_start: bool,
    /// Fraction of each torque limit the start transition may ask for, `(0, 1]`.
    pub start_authority: T,
    /// Shortest start transition (s).
    pub start_time: T,
    /// Mismatch detection: an actuator that does not follow is flagged when the observer's
    /// residual force exceeds this fraction of the commanded task force (plus
    /// `mismatch_floor`); `+inf`: off.
    pub mismatch_ratio: T,
    /// Floor of the mismatch test (task force: N, N m).
    pub mismatch_floor: T,
    /// Bandwidth of the residual observer (Hz); `2 pi bandwidth dt < 1`.
    pub mismatch_bandwidth: T,
}

impl<T: Real> ActuatorModel<T> {
    /// The paper's: unlimited wheel, no shaping, no mismatch detection.
    pub fn paper() -> Self {
        Self {
            wheel_momentum: c(f64::INFINITY),
            dumping: false,
            shaped_start: false,
            start_authority: c(0.5),
            start_time: c(1.0),
            mismatch_ratio: c(f64::INFINITY),
            mismatch_floor: c(10.0),
            mismatch_bandwidth: c(1.0),
        }
    }

    /// A flight carrier's (docs/MODEL.md "flight profile"): a 20 N m s wheel, shaped start,
    /// mismatch detection on.
    pub fn flight() -> Self {
        Self {
            wheel_momentum: c(20.0),
            shaped_start: true,
            mismatch_ratio: c(0.5),
            ..Self::paper()
        }
    }
}
