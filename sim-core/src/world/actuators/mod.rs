//! What the actuators deliver: per actuator a first-order lag, a torque-rate limit and a
//! torque limit (applied in the plant's world, whatever the controller clips itself),
//! joint friction, and the carrier's attitude actuator as its own entry.
//!
//! **Motor (joints 1-6)**: `tau' = wc (u - tau)`, `wc = 2 pi bandwidth`, integrated exactly
//! over each interval `h` the command `u` is held (`tau += (1 - exp(-wc h)) (u - tau)`),
//! then the change limited to `rate_limit h` and the value to `+-torque_limit`; the
//! updated value acts over the interval. Bandwidth 0: no lag.
//!
//! **Carrier attitude actuator** (`wheel.rs`, `thrusters.rs`): a reaction wheel, thrusters,
//! or both. The wheel has the motor's lag and limits, finite momentum storage, bearing
//! friction and a torque that falls with speed; the thrusters are external, pulse-width
//! modulated at the control rate with a minimum impulse bit, and serve the attitude alone
//! or unload the wheel. Their torque acts on the carrier body (the plant's `tau0`); the
//! wheel's own spin momentum is not part of the plant's invariants.
//!
//! **Saturation** is reported: each delivery records which actuators the world clipped
//! (torque limit, the wheel full or its speed-limited torque), bit `i` for actuator `i`
//! and [`WHEEL_FULL`] for the wheel's momentum.
//!
//! **Joint friction** (in the plant's dynamics, at every evaluation):
//! `tau_f = -viscous q' - coulomb tanh(q' / coulomb_velocity)` on the joint's relative
//! coordinate: viscous plus a Coulomb term regularized over `coulomb_velocity` (so the
//! integrator sees a smooth force; stiction is not modelled).

use crate::error::WorldError;

use serde::{Deserialize, Serialize};

mod thrusters;
mod wheel;

pub use thrusters::{ThrusterRole, Thrusters};
pub use wheel::Wheel;

/// Clip bit of the wheel's momentum (full, or its speed-limited torque).
pub const WHEEL_FULL: u8 = 1 << 7;

/// One motor's lag and limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Motor {
    /// Torque bandwidth (Hz); 0: ideal (no lag).
    pub bandwidth: f64,
    /// Torque limit (N m); `inf`: none.
    pub torque_limit: f64,
    /// Torque-rate limit (N m/s); `inf`: none.
    pub rate_limit: f64,
}

impl Default for Motor {
    fn default() -> Self {
        Self {
            bandwidth: 0.0,
            torque_limit: f64::INFINITY,
            rate_limit: f64::INFINITY,
        }
    }
}

/// Friction of one joint.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Friction {
    /// Viscous coefficient (N m s/rad).
    pub viscous: f64,
    /// Coulomb torque (N m).
    pub coulomb: f64,
}

/// Joint friction of the six joints (part of the plant's dynamics).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointFriction {
    /// Per joint `th1..th6`.
    pub joints: [Friction; 6],
    /// Regularization speed of the Coulomb term (rad/s).
    pub coulomb_velocity: f64,
}

impl Default for JointFriction {
    fn default() -> Self {
        Self {
            joints: [Friction::default(); 6],
            coulomb_velocity: 1e-3,
        }
    }
}

impl JointFriction {
    /// Whether any joint has friction.
    pub fn any(&self) -> bool {
        self.joints
            .iter()
            .any(|f| f.viscous != 0.0 || f.coulomb != 0.0)
    }

    /// Friction torque on joint `j` at relative rate `w` (rad/s).
    pub fn torque(&self, j: usize, w: f64) -> f64 {
        let f = &self.joints[j];
        -f.viscous * w - f.coulomb * (w / self.coulomb_velocity).tanh()
    }
}

/// The `[actuators]` section.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorConfig {
    /// The carrier's reaction wheel (`tau0`, unless the thrusters serve the attitude).
    pub carrier: Wheel,
    /// The carrier's thrusters (none by default).
    pub thrusters: Thrusters,
    /// Joint motors `tau1..tau6`.
    pub joints: [Motor; 6],
    /// Joint friction.
    pub friction: JointFriction,
}

impl ActuatorConfig {
    /// Checks every value; the error names the key.
    pub fn validate(&self) -> Result<(), WorldError> {
        use super::{limit, non_negative};
        let motor = |name: String, m: &Motor| -> Result<(), WorldError> {
            non_negative(&format!("{name}.bandwidth"), m.bandwidth)?;
            limit(&format!("{name}.torque_limit"), m.torque_limit)?;
            limit(&format!("{name}.rate_limit"), m.rate_limit)
        };
        motor("actuators.carrier.motor".into(), &self.carrier.motor)?;
        self.carrier.validate()?;
        self.thrusters.validate()?;
        for (j, m) in self.joints.iter().enumerate() {
            motor(format!("actuators.joints[{j}]"), m)?;
        }
        for (j, f) in self.friction.joints.iter().enumerate() {
            non_negative(
                &format!("actuators.friction.joints[{j}].viscous"),
                f.viscous,
            )?;
            non_negative(
                &format!("actuators.friction.joints[{j}].coulomb"),
                f.coulomb,
            )?;
        }
        let v = self.friction.coulomb_velocity;
        if !(v.is_finite() && v > 0.0) {
            return Err(WorldError::setting(
                "actuators.friction.coulomb_velocity",
                format!("must be finite and > 0 (is {v})"),
            ));
        }
        Ok(())
    }
}

/// One motor's state, and whether its torque limit clipped it.
fn motor_step_clipped(m: &Motor, tau: f64, u: f64, h: f64) -> (f64, bool) {
    let mut next = if m.bandwidth > 0.0 {
        tau + (1.0 - (-std::f64::consts::TAU * m.bandwidth * h).exp()) * (u - tau)
    } else {
        u
    };
    if m.rate_limit.is_finite() {
        let d = m.rate_limit * h;
        next = next.clamp(tau - d, tau + d);
    }
    let mut clipped = false;
    if m.torque_limit.is_finite() {
        let limited = next.clamp(-m.torque_limit, m.torque_limit);
        clipped = limited != next;
        next = limited;
    }
    (next, clipped)
}

/// The actuators' state over a run.
#[derive(Clone, Copy, Debug)]
pub struct Actuators {
    cfg: ActuatorConfig,
    tau: [f64; 7],
    wheel: wheel::WheelState,
    thrusters: thrusters::ThrusterState,
    clipped: u8,
}

impl Actuators {
    /// At rest.
    pub fn new(cfg: ActuatorConfig) -> Self {
        Self {
            cfg,
            tau: [0.0; 7],
            wheel: wheel::WheelState::default(),
            thrusters: thrusters::ThrusterState::default(),
            clipped: 0,
        }
    }

    /// The torques delivered over an interval `h` during which `command` is held.
    pub fn deliver(&mut self, command: &[f64; 7], h: f64) -> [f64; 7] {
        let th = &self.cfg.thrusters;
        let (t0, mut clipped) = if th.torque > 0.0 && th.role == ThrusterRole::Attitude {
            // The thrusters alone: the wheel idles.
            let (t, c) = self.thrusters.fire(th, command[0], h);
            (t, u8::from(c))
        } else if th.torque > 0.0 {
            // The wheel serves tau0, the thrusters take its momentum away: the wheel is
            // asked for what they do not give, and the body sees the sum.
            let unload = self
                .thrusters
                .unload(th, &self.cfg.carrier, self.wheel.momentum, h);
            let (t, c) = self
                .wheel
                .deliver(&self.cfg.carrier, command[0] - unload, h);
            (t + unload, c)
        } else {
            self.wheel.deliver(&self.cfg.carrier, command[0], h)
        };
        self.tau[0] = t0;
        for j in 0..6 {
            let (t, c) =
                motor_step_clipped(&self.cfg.joints[j], self.tau[1 + j], command[1 + j], h);
            self.tau[1 + j] = t;
            clipped |= u8::from(c) << (1 + j);
        }
        self.clipped = clipped;
        self.tau
    }

    /// Momentum stored in the carrier's wheel (N m s).
    pub fn wheel_momentum(&self) -> f64 {
        self.wheel.momentum
    }

    /// Angular impulse the thrusters have fired (N m s).
    pub fn thruster_impulse(&self) -> f64 {
        self.thrusters.impulse
    }

    /// What the last delivery clipped: bit `i` actuator `i`, [`WHEEL_FULL`] the wheel.
    pub fn clipped(&self) -> u8 {
        self.clipped
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn ideal_actuators_deliver_the_command_bit_for_bit() {
        let mut a = Actuators::new(ActuatorConfig::default());
        let cmd = [1.5, -2.25, 3.0e3, -1e-9, 0.0, 7.0, -0.1];
        assert_eq!(a.deliver(&cmd, 1e-3), cmd);
    }

    #[test]
    fn the_lag_has_its_time_constant_and_the_limits_hold() {
        let mut cfg = ActuatorConfig::default();
        cfg.joints[0].bandwidth = 20.0;
        cfg.joints[1].rate_limit = 100.0;
        cfg.joints[2].torque_limit = 5.0;
        let mut a = Actuators::new(cfg);
        let tau_c = 1.0 / (std::f64::consts::TAU * 20.0);
        let h = 1e-4;
        let n = (tau_c / h).round() as usize;
        let mut out = [0.0; 7];
        for _ in 0..n {
            out = a.deliver(&[0.0, 1.0, 10.0, 10.0, 0.0, 0.0, 0.0], h);
        }
        let t = n as f64 * h;
        assert!((out[1] - (1.0 - (-t / tau_c).exp())).abs() < 1e-12);
        assert!((out[1] - (1.0 - (-1.0f64).exp())).abs() < 0.01);
        // Rate limit 100 N m/s: after t the torque is 100 t.
        assert!((out[2] - 100.0 * t).abs() < 1e-9, "{}", out[2]);
        assert_eq!(out[3], 5.0);
    }

    #[test]
    fn a_full_wheel_cannot_push_further() {
        let mut cfg = ActuatorConfig::default();
        cfg.carrier.momentum_limit = 1.0;
        let mut a = Actuators::new(cfg);
        let mut total = 0.0;
        for _ in 0..3000 {
            total += a.deliver(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-3)[0] * 1e-3;
        }
        assert!((total - 1.0).abs() < 1e-9, "delivered {total} N m s");
        assert!((a.wheel_momentum() + 1.0).abs() < 1e-9);
        // The other way it still works.
        assert_eq!(
            a.deliver(&[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-3)[0],
            -1.0
        );
    }

    #[test]
    fn the_spin_up_torque_falls_with_speed_and_the_wheel_stops_at_capacity() {
        let mut cfg = ActuatorConfig::default();
        cfg.carrier.momentum_limit = 1.0;
        cfg.carrier.torque_knee = 0.5;
        cfg.carrier.motor.torque_limit = 2.0;
        let mut a = Actuators::new(cfg);
        let h = 1e-3;
        let mut seen_half = false;
        for _ in 0..5000 {
            // The envelope is that of the state before the interval.
            let frac = -a.wheel_momentum() / 1.0;
            let t = a.deliver(&[2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], h)[0];
            assert!(t <= 2.0 + 1e-12);
            if frac > 0.5 {
                assert!(t <= 2.0 * (1.0 - frac) / 0.5 + 1e-12, "{t} at {frac}");
                assert_ne!(a.clipped() & WHEEL_FULL, 0);
            }
            if frac > 0.75 {
                seen_half = true;
                assert!(t <= 1.0, "{t} at {frac}");
            }
        }
        assert!(seen_half);
        assert!(a.wheel_momentum() >= -1.0 - 1e-12);
        // Slowing it is not limited by speed.
        assert_eq!(a.deliver(&[-2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], h)[0], -2.0);
    }

    #[test]
    fn bearing_friction_hands_the_wheel_momentum_to_the_body() {
        let mut cfg = ActuatorConfig::default();
        cfg.carrier.viscous = 0.01;
        cfg.carrier.inertia = 0.1;
        let mut a = Actuators::new(cfg);
        a.deliver(&[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1.0);
        let h0 = a.wheel_momentum();
        assert!((h0 - 1.0).abs() < 1e-12);
        // Coasting (no command): tau0 = viscous w, the momentum decays at viscous / inertia.
        let mut body = 0.0;
        for _ in 0..10_000 {
            body += a.deliver(&[0.0; 7], 1e-3)[0] * 1e-3;
        }
        let expect = h0 * (-0.1f64 * 10.0).exp();
        assert!(
            (a.wheel_momentum() - expect).abs() < 1e-3,
            "{}",
            a.wheel_momentum()
        );
        assert!(
            (body + a.wheel_momentum() - h0).abs() < 1e-12,
            "momentum conserved"
        );
    }

    #[test]
    fn thrusters_pulse_with_a_minimum_impulse_bit_and_unload_the_wheel() {
        let cfg = ActuatorConfig {
            thrusters: Thrusters {
                torque: 10.0,
                min_impulse: 2e-3,
                role: ThrusterRole::Attitude,
                ..Thrusters::default()
            },
            ..ActuatorConfig::default()
        };
        let mut a = Actuators::new(cfg);
        let h = 1e-3;
        let t = |a: &mut Actuators, u: f64| a.deliver(&[u, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], h)[0];
        assert_eq!(t(&mut a, 0.5), 0.0); // 0.5 mN m s: below half a bit
        assert!((t(&mut a, 1.5) - 2.0).abs() < 1e-12); // rounded up to the bit
        assert!((t(&mut a, -5.0) + 5.0).abs() < 1e-12);
        assert!((t(&mut a, 50.0) - 10.0).abs() < 1e-12);
        assert_ne!(a.clipped() & 1, 0);
        assert_eq!(a.wheel_momentum(), 0.0, "the wheel idles");
        // Unloading: the body sees the command, the wheel's momentum decays.
        let cfg = ActuatorConfig {
            thrusters: Thrusters {
                torque: 10.0,
                dump_time: 1.0,
                ..Thrusters::default()
            },
            ..ActuatorConfig::default()
        };
        let mut a = Actuators::new(cfg);
        t(&mut a, -2.0);
        let h0 = a.wheel_momentum();
        for _ in 0..3000 {
            assert!((t(&mut a, 0.0)).abs() < 1e-9, "the body sees the command");
        }
        assert!(
            a.wheel_momentum().abs() < 0.06 * h0.abs(),
            "{} from {h0}",
            a.wheel_momentum()
        );
        assert!(a.thruster_impulse() > 0.9 * h0.abs());
    }

    #[test]
    fn friction_is_viscous_plus_regularized_coulomb() {
        let mut f = JointFriction::default();
        f.joints[2] = Friction {
            viscous: 3.0,
            coulomb: 2.0,
        };
        assert_eq!(f.torque(2, 0.0), 0.0);
        assert!((f.torque(2, 0.5) - (-1.5 - 2.0)).abs() < 1e-12);
        assert!((f.torque(2, -0.5) - (1.5 + 2.0)).abs() < 1e-12);
        assert!(f.torque(2, 1e-4).abs() < 2.0 * 0.1 + 3e-4);
        assert!(f.any());
        assert!(!JointFriction::default().any());
    }
}
