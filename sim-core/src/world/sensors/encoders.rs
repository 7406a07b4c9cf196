//! The six absolute joint encoders (scenario `[flight.encoders]`): reading
//! `quantize(th + d + n)` to `2 pi / 2^bits`, a constant offset `d` per joint (the
//! calibration residual: `offset` plus a seeded draw of `offset_sigma`), white noise `n`.
//! No joint-rate sensor. Faults: an encoder frozen over a window (it keeps reporting
//! its last reading, valid), outlier bursts.
//!
//! Defaults (docs/MODEL.md): 20 bits (6e-6 rad), offsets 1e-4 rad (1 sigma; 20 arcsec,
//! the calibrated accuracy of the 10-60 arcsec class, e.g. Renishaw RESOLUTE / Netzer DS
//! absolute encoders), no extra noise.

use super::delay::Window;
use super::quantize;
use super::star_tracker::Burst;
use crate::error::WorldError;
use crate::world::non_negative;

use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// An encoder frozen over a window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frozen {
    /// Joint (0..6: `th1..th6`).
    pub joint: usize,
    /// Start (s).
    pub from: f64,
    /// End (s).
    pub to: f64,
}

/// An outlier burst on one encoder.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderBurst {
    /// Joint (0..6).
    pub joint: usize,
    /// The burst.
    #[serde(flatten)]
    pub burst: Burst,
}

/// Encoder parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EncoderConfig {
    /// Resolution (bits per turn; 0: ideal).
    pub bits: u32,
    /// Offsets added to the seeded draw (rad).
    pub offset: [f64; 6],
    /// 1 sigma of the seeded offset draw (rad); also the filter's prior.
    pub offset_sigma: f64,
    /// White noise (rad, 1 sigma).
    pub noise: f64,
    /// Frozen windows.
    pub frozen: Vec<Frozen>,
    /// Outlier bursts.
    pub outliers: Vec<EncoderBurst>,
}

impl Default for EncoderConfig {
    fn default() -> Self {
        Self {
            bits: 20,
            offset: [0.0; 6],
            offset_sigma: 1e-4,
            noise: 0.0,
            frozen: Vec::new(),
            outliers: Vec::new(),
        }
    }
}

impl EncoderConfig {
    /// Checks every key.
    pub fn validate(&self) -> Result<(), WorldError> {
        non_negative("flight.encoders.offset_sigma", self.offset_sigma)?;
        non_negative("flight.encoders.noise", self.noise)?;
        if self.bits > 52 {
            return Err(WorldError::setting(
                "flight.encoders.bits",
                format!("must be 0 (ideal) or 1..=52 (is {})", self.bits),
            ));
        }
        for (i, v) in self.offset.iter().enumerate() {
            if !v.is_finite() {
                return Err(WorldError::setting(
                    format!("flight.encoders.offset[{i}]"),
                    "must be finite",
                ));
            }
        }
        for f in &self.frozen {
            if f.joint >= 6 {
                return Err(WorldError::setting(
                    "flight.encoders.frozen.joint",
                    "must be 0..6",
                ));
            }
        }
        for b in &self.outliers {
            if b.joint >= 6 {
                return Err(WorldError::setting(
                    "flight.encoders.outliers.joint",
                    "must be 0..6",
                ));
            }
        }
        Ok(())
    }

    /// Encoder noise the filter is tuned with (rad): quantization `q / sqrt(12)` and the
    /// white noise.
    pub fn noise_sigma(&self) -> f64 {
        let q = super::quantum(self.bits).unwrap_or(0.0);
        (q * q / 12.0 + self.noise * self.noise).sqrt()
    }
}

/// The encoders over a run.
#[derive(Debug)]
pub struct Encoders {
    cfg: EncoderConfig,
    /// Realised offsets (rad).
    pub offsets: [f64; 6],
    last: [f64; 6],
    samples: u64,
}

impl Encoders {
    /// Encoders with their offsets drawn from `rng`.
    pub fn new(cfg: EncoderConfig, rng: &mut StdRng) -> Self {
        let offsets = std::array::from_fn(|j| {
            let w: f64 = StandardNormal.sample(rng);
            cfg.offset[j] + cfg.offset_sigma * w
        });
        Self {
            cfg,
            offsets,
            last: [0.0; 6],
            samples: 0,
        }
    }

    /// The readings at `t` for the true joint angles.
    pub fn read(&mut self, t: f64, th: &[f64; 6], rng: &mut StdRng) -> [f64; 6] {
        let q = super::quantum(self.cfg.bits);
        let mut out = [0.0; 6];
        for j in 0..6 {
            let mut z = th[j] + self.offsets[j];
            if self.cfg.noise > 0.0 {
                let w: f64 = StandardNormal.sample(rng);
                z += self.cfg.noise * w;
            }
            if let Some(q) = q {
                z = quantize(z, q);
            }
            let burst = self
                .cfg
                .outliers
                .iter()
                .find(|b| b.joint == j && t >= b.burst.from && t <= b.burst.to);
            if let Some(b) = burst {
                let sign = if self.samples.is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                };
                z += sign * b.burst.size;
            }
            let frozen = self.cfg.frozen.iter().any(|f| {
                f.joint == j
                    && Window {
                        from: f.from,
                        to: f.to,
                    }
                    .contains(t)
            });
            out[j] = if frozen && self.samples > 0 {
                self.last[j]
            } else {
                z
            };
        }
        self.last = out;
        self.samples += 1;
        out
    }
}
