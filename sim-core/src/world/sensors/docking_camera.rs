//! The relative docking sensor near the jack (scenario `[flight.camera]`): the plug's pose
//! `[xBt, yBt, thBt]` in the carrier frame, camera-like: its own rate, latency, white
//! noise, a field of view (range and half-angle about the insertion axis, seen from the
//! jack mouth), outages.
//!
//! Defaults (docs/MODEL.md): 20 Hz, 50 ms, 0.3 mm and 1 mrad (1 sigma), 0.05-3.5 m,
//! 30 degrees: our figures for a close-range videometer with cooperative targets, of the
//! class of ATV's videometer and Orbital Express's AVGS (mm-level at a few metres).

use super::delay::{within, Sampler, Window};
use crate::error::WorldError;
use crate::world::non_negative;

use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Camera parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraConfig {
    /// Fly the camera (and fuse it).
    pub enabled: bool,
    /// Sample rate (Hz).
    pub rate: f64,
    /// From sample to delivery (s; a multiple of the control period, >= one period).
    pub latency: f64,
    /// Position noise (m, 1 sigma).
    pub noise_position: f64,
    /// Angle noise (rad, 1 sigma).
    pub noise_angle: f64,
    /// Visible range from the jack mouth (m).
    pub range: [f64; 2],
    /// Half-angle of the field of view about the insertion axis (rad).
    pub half_angle: f64,
    /// No samples inside these windows.
    pub outages: Vec<Window>,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            rate: 20.0,
            latency: 0.05,
            noise_position: 3e-4,
            noise_angle: 1e-3,
            range: [0.05, 3.5],
            half_angle: 30f64.to_radians(),
            outages: Vec::new(),
        }
    }
}

impl CameraConfig {
    /// Checks every key.
    pub fn validate(&self) -> Result<(), WorldError> {
        non_negative("flight.camera.noise_position", self.noise_position)?;
        non_negative("flight.camera.noise_angle", self.noise_angle)?;
        non_negative("flight.camera.half_angle", self.half_angle)?;
        if !(self.rate > 0.0 && self.rate.is_finite()) {
            return Err(WorldError::setting("flight.camera.rate", "must be > 0 Hz"));
        }
        if !(self.latency > 0.0 && self.latency <= 0.063) {
            return Err(WorldError::setting(
                "flight.camera.latency",
                format!(
                    "must be in (0, 0.063] s, the filter's ring (is {})",
                    self.latency
                ),
            ));
        }
        Ok(())
    }
}

/// The camera over a run.
#[derive(Debug)]
pub struct Camera {
    cfg: CameraConfig,
    sampler: Sampler<[f64; 3]>,
}

impl Camera {
    /// A camera at the start of the run.
    pub fn new(cfg: CameraConfig) -> Self {
        Self {
            sampler: Sampler::new(cfg.rate, cfg.latency),
            cfg,
        }
    }

    /// The sample delivered at `t` (if any), given the true plug pose now and the jack
    /// mouth's position on the carrier's y axis.
    pub fn read(
        &mut self,
        t: f64,
        pose: [f64; 3],
        mouth: f64,
        rng: &mut StdRng,
    ) -> Option<[f64; 3]> {
        if !self.cfg.enabled {
            return None;
        }
        if self.sampler.due(t) && !within(&self.cfg.outages, t) {
            let (dx, dy) = (pose[0], pose[1] - mouth);
            let range = dx.hypot(dy);
            let off_axis = dx.atan2(dy).abs();
            let visible = range >= self.cfg.range[0]
                && range <= self.cfg.range[1]
                && off_axis <= self.cfg.half_angle;
            if visible {
                let mut n = || -> f64 { StandardNormal.sample(&mut *rng) };
                let z = [
                    pose[0] + self.cfg.noise_position * n(),
                    pose[1] + self.cfg.noise_position * n(),
                    pose[2] + self.cfg.noise_angle * n(),
                ];
                self.sampler.push(t, z);
            }
        }
        self.sampler.deliver(t)
    }
}
