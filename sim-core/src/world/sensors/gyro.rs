//! The carrier's rate gyro, sampled every control period (scenario `[flight.gyro]`):
//! `g = (1 + k) w + b + n`, angle random walk `n ~ N(0, arw^2 / dt)`, bias `b = b0 + walk`
//! (rate random walk density `rrw`, rad/s/sqrt(s)) plus any scripted steps, scale-factor
//! error `k`, and the output quantized as an angle increment (`lsb` rad per count, the
//! remainder carried to the next sample as in a pulse-integrating gyro).
//!
//! Defaults (docs/MODEL.md): a tactical fibre-optic gyro, ARW 0.01 deg/sqrt(h)
//! (2.9e-6 rad/sqrt(s)), bias instability 0.05 deg/h (a random-walk density 2.4e-8
//! rad/s/sqrt(s) over 100 s), turn-on bias 1 deg/h (4.8e-6 rad/s), scale factor 100 ppm,
//! 1e-7 rad per count (KVH DSP-1760 / Northrop Grumman LN-200 class datasheets).

use crate::error::WorldError;
use crate::world::non_negative;

use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A scripted bias step (a fault): from `at` (s) the bias is `size` (rad/s) larger.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BiasStep {
    /// When (s).
    pub at: f64,
    /// By how much (rad/s).
    pub size: f64,
}

/// Gyro parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GyroConfig {
    /// Angle random walk (rad/sqrt(s)).
    pub arw: f64,
    /// Rate random walk of the bias (rad/s/sqrt(s)).
    pub rrw: f64,
    /// Initial bias (rad/s): the realised turn-on bias.
    pub bias: f64,
    /// 1 sigma of the turn-on bias (rad/s): the datasheet figure the filter is tuned with.
    pub bias_sigma: f64,
    /// Scale-factor error (fraction).
    pub scale_factor: f64,
    /// Angle per output count (rad; 0: not quantized).
    pub lsb: f64,
    /// Scripted bias steps.
    pub bias_steps: Vec<BiasStep>,
}

impl Default for GyroConfig {
    fn default() -> Self {
        Self {
            arw: 2.9e-6,
            rrw: 2.4e-8,
            bias: 4.8e-6,
            bias_sigma: 4.8e-6,
            scale_factor: 1e-4,
            lsb: 1e-7,
            bias_steps: Vec::new(),
        }
    }
}

impl GyroConfig {
    /// Checks every key.
    pub fn validate(&self) -> Result<(), WorldError> {
        non_negative("flight.gyro.arw", self.arw)?;
        non_negative("flight.gyro.rrw", self.rrw)?;
        non_negative("flight.gyro.bias_sigma", self.bias_sigma)?;
        non_negative("flight.gyro.lsb", self.lsb)?;
        for (k, v) in [("bias", self.bias), ("scale_factor", self.scale_factor)] {
            if !v.is_finite() {
                return Err(WorldError::setting(
                    format!("flight.gyro.{k}"),
                    "must be finite",
                ));
            }
        }
        Ok(())
    }
}

/// The gyro over a run.
#[derive(Debug)]
pub struct Gyro {
    cfg: GyroConfig,
    walk: f64,
    remainder: f64,
    dt: f64,
}

impl Gyro {
    /// A gyro sampled every `dt`.
    pub fn new(cfg: GyroConfig, dt: f64) -> Self {
        Self {
            cfg,
            walk: 0.0,
            remainder: 0.0,
            dt,
        }
    }

    /// The true bias at `t` (rad/s).
    pub fn bias(&self, t: f64) -> f64 {
        let steps: f64 = self
            .cfg
            .bias_steps
            .iter()
            .filter(|s| t >= s.at)
            .map(|s| s.size)
            .sum();
        self.cfg.bias + self.walk + steps
    }

    /// The reading at `t` for the true rate `w`.
    pub fn read(&mut self, t: f64, w: f64, rng: &mut StdRng) -> f64 {
        let c = &self.cfg;
        if t > 0.0 && c.rrw > 0.0 {
            let n: f64 = StandardNormal.sample(rng);
            self.walk += c.rrw * self.dt.sqrt() * n;
        }
        let n: f64 = StandardNormal.sample(rng);
        let rate = (1.0 + c.scale_factor) * w + self.bias(t) + c.arw / self.dt.sqrt() * n;
        if self.cfg.lsb > 0.0 {
            let angle = rate * self.dt + self.remainder;
            let counts = (angle / self.cfg.lsb).round();
            self.remainder = angle - counts * self.cfg.lsb;
            counts * self.cfg.lsb / self.dt
        } else {
            rate
        }
    }
}
