//! The carrier's attitude thrusters: external torque (they change the chain's momentum,
//! so they can unload the wheel), pulse-width modulated at the control rate.
//!
//! Each interval `h` a command `u` fires one pulse of impulse `|u| h`, at most `torque h`
//! (the thrusters on for the whole interval); below the minimum impulse bit `min_impulse`
//! a pulse is either the bit (from half of it) or nothing, so small commands are
//! quantized. Wertz (ed.), *Spacecraft Attitude Determination and Control*, Reidel 1978,
//! sec. 19.3 (pulse-width modulation, minimum impulse bit).
//!
//! **Roles**: `attitude`, the thrusters serve `tau0` alone (the wheel idles); `dump`, the
//! wheel serves `tau0` and the thrusters unload it whenever its momentum exceeds
//! `dump_start`, at the rate `-(h - dump_start sign h) / dump_time`, the wheel asked for
//! the rest so that the body sees the command.

use super::Wheel;
use crate::error::WorldError;

use serde::{Deserialize, Serialize};

/// What the thrusters do.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ThrusterRole {
    /// Serve the carrier's attitude torque alone.
    Attitude,
    /// Unload the wheel.
    #[default]
    Dump,
}

/// The carrier's thrusters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Thrusters {
    /// Torque with the thrusters on (N m); 0: no thrusters.
    pub torque: f64,
    /// Minimum impulse bit as an angular impulse (N m s); 0: none.
    pub min_impulse: f64,
    /// What they do.
    pub role: ThrusterRole,
    /// Wheel momentum above which they unload it (N m s).
    pub dump_start: f64,
    /// Time constant of the unloading (s).
    pub dump_time: f64,
}

impl Default for Thrusters {
    fn default() -> Self {
        Self {
            torque: 0.0,
            min_impulse: 0.0,
            role: ThrusterRole::Dump,
            dump_start: 0.0,
            dump_time: 10.0,
        }
    }
}

impl Thrusters {
    /// Checks every value; the error names the key.
    pub fn validate(&self) -> Result<(), WorldError> {
        use crate::world::non_negative;
        non_negative("actuators.thrusters.torque", self.torque)?;
        non_negative("actuators.thrusters.min_impulse", self.min_impulse)?;
        non_negative("actuators.thrusters.dump_start", self.dump_start)?;
        let t = self.dump_time;
        if !(t.is_finite() && t > 0.0) {
            return Err(WorldError::setting(
                "actuators.thrusters.dump_time",
                format!("must be finite and > 0 (is {t})"),
            ));
        }
        Ok(())
    }
}

/// What the thrusters have spent.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct ThrusterState {
    /// Total angular impulse fired (N m s): the propellant's measure.
    pub impulse: f64,
}

impl ThrusterState {
    /// One pulse over `h` for the command `u`: the mean torque, and whether the thrust
    /// limit clipped it.
    pub fn fire(&mut self, th: &Thrusters, u: f64, h: f64) -> (f64, bool) {
        let want = u.abs() * h;
        let most = th.torque * h;
        let mut pulse = want.min(most);
        if pulse < th.min_impulse {
            pulse = if pulse >= 0.5 * th.min_impulse {
                th.min_impulse.min(most)
            } else {
                0.0
            };
        }
        self.impulse += pulse;
        (u.signum() * pulse / h, want > most)
    }

    /// The unloading torque over `h` for the wheel's momentum `momentum`.
    pub fn unload(&mut self, th: &Thrusters, _wheel: &Wheel, momentum: f64, h: f64) -> f64 {
        let excess = momentum.abs() - th.dump_start;
        if excess <= 0.0 {
            return 0.0;
        }
        self.fire(th, -momentum.signum() * excess / th.dump_time, h)
            .0
    }
}
