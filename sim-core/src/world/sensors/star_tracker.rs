//! The carrier's star tracker: attitude only, at its own rate, with white noise, a constant
//! alignment bias, a latency, outage windows and outlier bursts (scenario `[flight.star_tracker]`).
//!
//! Defaults (docs/MODEL.md, "Flight sensor suite"): 2e-5 rad (4 arcsec) cross-boresight
//! noise, 10 Hz, 100 ms latency: the middle of the 1-10 arcsec, 1-10 Hz, 50-200 ms class
//! of current small-spacecraft trackers (e.g. Sodern Hydra, Jena-Optronik ASTRO APS).
//! For a planar carrier the tracker's cross-boresight axis is the one flown.

use super::delay::{within, Sampler, Window};
use crate::error::WorldError;
use crate::world::non_negative;

use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// An outlier burst: samples taken inside the window are off by `size` (alternating sign).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Burst {
    /// Start (s).
    pub from: f64,
    /// End (s).
    pub to: f64,
    /// Error added to each sample (sensor unit).
    pub size: f64,
}

/// Star tracker parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StarTrackerConfig {
    /// White noise per sample (rad, 1 sigma).
    pub noise: f64,
    /// Constant alignment bias (rad): the tracker's mounting error, not observable.
    pub alignment: f64,
    /// Sample rate (Hz).
    pub rate: f64,
    /// From sample to delivery (s; a multiple of the control period).
    pub latency: f64,
    /// No samples inside these windows.
    pub outages: Vec<Window>,
    /// Outlier bursts.
    pub outliers: Vec<Burst>,
}

impl Default for StarTrackerConfig {
    fn default() -> Self {
        Self {
            noise: 2e-5,
            alignment: 0.0,
            rate: 10.0,
            latency: 0.1,
            outages: Vec::new(),
            outliers: Vec::new(),
        }
    }
}

impl StarTrackerConfig {
    /// Checks every key.
    pub fn validate(&self) -> Result<(), WorldError> {
        non_negative("flight.star_tracker.noise", self.noise)?;
        non_negative("flight.star_tracker.latency", self.latency)?;
        if !(self.rate > 0.0 && self.rate.is_finite()) {
            return Err(WorldError::setting(
                "flight.star_tracker.rate",
                format!("must be > 0 Hz (is {})", self.rate),
            ));
        }
        if self.latency > 0.25 {
            return Err(WorldError::setting(
                "flight.star_tracker.latency",
                format!("must be <= 0.25 s, the filter's ring (is {})", self.latency),
            ));
        }
        if !self.alignment.is_finite() {
            return Err(WorldError::setting(
                "flight.star_tracker.alignment",
                "must be finite",
            ));
        }
        Ok(())
    }
}

/// The tracker over a run.
#[derive(Debug)]
pub struct StarTracker {
    cfg: StarTrackerConfig,
    sampler: Sampler<f64>,
    samples: u64,
}

impl StarTracker {
    /// A tracker at the start of the run.
    pub fn new(cfg: StarTrackerConfig) -> Self {
        Self {
            sampler: Sampler::new(cfg.rate, cfg.latency),
            cfg,
            samples: 0,
        }
    }

    /// The sample delivered at `t` (if any), given the true attitude `th0` now.
    pub fn read(&mut self, t: f64, th0: f64, rng: &mut StdRng) -> Option<f64> {
        if self.sampler.due(t) && !within(&self.cfg.outages, t) {
            let w: f64 = StandardNormal.sample(rng);
            let mut z = th0 + self.cfg.alignment + self.cfg.noise * w;
            if let Some(b) = self.cfg.outliers.iter().find(|b| t >= b.from && t <= b.to) {
                let sign = if self.samples.is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                };
                z += sign * b.size;
            }
            self.samples += 1;
            self.sampler.push(t, z);
        }
        self.sampler.deliver(t)
    }
}
