//! The carrier's reaction wheel: the motor's lag and limits, momentum storage, a torque
//! that falls with speed, and bearing friction.
//!
//! - **Momentum**: the wheel takes what the body is given, `h' = -tau0`; at
//!   `momentum_limit` (its top speed times its inertia) it cannot push further.
//! - **Torque-speed envelope** (back-EMF at the bus voltage): above `torque_knee` of the
//!   capacity, the torque that spins the wheel up falls linearly to zero at capacity
//!   (`torque_limit (1 - |h|/h_max) / (1 - knee)`); the torque that slows it is not limited
//!   by speed. `torque_knee = 1`: a flat envelope. Bialke, "High fidelity mathematical
//!   modeling of reaction wheel performance", AAS 98-063 (1998).
//! - **Bearing friction** on the wheel speed `w = h / inertia`: viscous plus a Coulomb term
//!   regularized over `coulomb_speed`; it drags the wheel towards rest and so gives its
//!   momentum to the body (`tau0 = u + viscous w + coulomb tanh(w / coulomb_speed)`). The
//!   wheel electronics run open loop in torque: the friction reaches the body.

use super::{motor_step_clipped, Motor, WHEEL_FULL};
use crate::error::WorldError;

use serde::{Deserialize, Serialize};

/// The carrier's reaction wheel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Wheel {
    /// Lag and limits of the wheel torque.
    pub motor: Motor,
    /// Momentum the wheel can store (N m s); `inf`: none.
    pub momentum_limit: f64,
    /// Fraction of `momentum_limit` above which the spin-up torque falls with speed,
    /// `(0, 1]`; 1: a flat envelope.
    pub torque_knee: f64,
    /// Spin inertia (kg m^2), for the wheel speed the friction sees.
    pub inertia: f64,
    /// Bearing viscous friction (N m s/rad).
    pub viscous: f64,
    /// Bearing Coulomb friction (N m).
    pub coulomb: f64,
    /// Regularization speed of the Coulomb term (rad/s).
    pub coulomb_speed: f64,
}

impl Default for Wheel {
    fn default() -> Self {
        Self {
            motor: Motor::default(),
            momentum_limit: f64::INFINITY,
            torque_knee: 1.0,
            inertia: 0.1,
            viscous: 0.0,
            coulomb: 0.0,
            coulomb_speed: 0.5,
        }
    }
}

impl Wheel {
    /// Checks the wheel's own values (the motor's are checked with the others).
    pub fn validate(&self) -> Result<(), WorldError> {
        use crate::world::{limit, non_negative};
        limit("actuators.carrier.momentum_limit", self.momentum_limit)?;
        let k = self.torque_knee;
        if !(k > 0.0 && k <= 1.0) {
            return Err(WorldError::setting(
                "actuators.carrier.torque_knee",
                format!("must be in (0, 1] (is {k})"),
            ));
        }
        for (key, v) in [
            ("actuators.carrier.inertia", self.inertia),
            ("actuators.carrier.coulomb_speed", self.coulomb_speed),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(WorldError::setting(
                    key,
                    format!("must be finite and > 0 (is {v})"),
                ));
            }
        }
        non_negative("actuators.carrier.viscous", self.viscous)?;
        non_negative("actuators.carrier.coulomb", self.coulomb)
    }
}

/// The wheel's state.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct WheelState {
    /// The motor's torque (its lag state), N m.
    pub tau: f64,
    /// Stored momentum (N m s).
    pub momentum: f64,
}

impl WheelState {
    /// The body torque over `h` with `u` commanded, and the clip bits (bit 0: torque
    /// limit; [`WHEEL_FULL`]: capacity or speed envelope).
    pub fn deliver(&mut self, w: &Wheel, u: f64, h: f64) -> (f64, u8) {
        let (mut t, c) = motor_step_clipped(&w.motor, self.tau, u, h);
        let mut clipped = u8::from(c);
        let full = w.momentum_limit;
        if w.torque_knee < 1.0 && full.is_finite() && w.motor.torque_limit.is_finite() {
            // Spinning up: |h| grows, i.e. -t has the sign of h.
            let frac = self.momentum.abs() / full;
            if t * self.momentum <= 0.0 && frac > w.torque_knee {
                let avail =
                    w.motor.torque_limit * ((1.0 - frac) / (1.0 - w.torque_knee)).clamp(0.0, 1.0);
                if t.abs() > avail {
                    t = t.signum() * avail;
                    clipped |= WHEEL_FULL;
                }
            }
        }
        if full.is_finite() {
            // The wheel stores -tau0; refuse what would take it past its limit.
            let after = self.momentum - t * h;
            if after.abs() > full {
                let room = (full - self.momentum.abs()).max(0.0);
                let limited = if after.abs() > self.momentum.abs() {
                    t.signum() * (room / h).min(t.abs())
                } else {
                    t
                };
                if limited != t {
                    clipped |= WHEEL_FULL;
                }
                t = limited;
            }
        }
        self.tau = t;
        let body = if w.viscous != 0.0 || w.coulomb != 0.0 {
            let speed = self.momentum / w.inertia;
            t + w.viscous * speed + w.coulomb * (speed / w.coulomb_speed).tanh()
        } else {
            t
        };
        self.momentum -= body * h;
        (body, clipped)
    }
}
