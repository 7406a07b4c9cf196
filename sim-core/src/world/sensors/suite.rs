//! The flight sensor suite (scenario `[flight]`): what a spacecraft can sense, one frame
//! per control step for `Controller::step_flight` ([`controller::Measurements`]), each
//! measurement with its validity (a new sample this step or not). Nothing measures the
//! carrier's inertial position or linear velocity, nothing the joint rates; the force
//! sensor is `[force_sensor]` as on the full-state path.
//!
//! `enabled = false` (the default) keeps the paper's full-state path (`[noise]`,
//! `[sensors]`); `true` flies the suite and the navigation filter, tuned from the suite's
//! datasheet figures ([`FlightConfig::nav_config`]), never from its realised errors.

use super::docking_camera::{Camera, CameraConfig};
use super::encoders::{EncoderConfig, Encoders};
use super::gyro::{Gyro, GyroConfig};
use super::star_tracker::{StarTracker, StarTrackerConfig};
use crate::error::WorldError;

use controller::{Fresh, Measurements, NavConfig};
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// The suite's parameters.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlightConfig {
    /// Fly the suite and the navigation (else the full-state path).
    pub enabled: bool,
    /// The star tracker.
    pub star_tracker: StarTrackerConfig,
    /// The rate gyro.
    pub gyro: GyroConfig,
    /// The joint encoders.
    pub encoders: EncoderConfig,
    /// The docking camera.
    pub camera: CameraConfig,
}

impl FlightConfig {
    /// Checks every key; the error names it.
    pub fn validate(&self, dt: f64) -> Result<(), WorldError> {
        self.star_tracker.validate()?;
        self.gyro.validate()?;
        self.encoders.validate()?;
        self.camera.validate()?;
        for (key, latency) in [
            ("flight.star_tracker.latency", self.star_tracker.latency),
            ("flight.camera.latency", self.camera.latency),
        ] {
            let steps = latency / dt;
            if (steps - steps.round()).abs() > 1e-6 {
                return Err(WorldError::setting(
                    key,
                    format!("must be a multiple of the control period {dt} s (is {latency})"),
                ));
            }
        }
        Ok(())
    }

    /// The navigation's tuning: the scenario's `controller.nav` (`base`: the model and
    /// monitor settings) with the suite's datasheet figures in place of its sensor figures.
    pub fn nav_config(&self, base: &NavConfig<f64>, dt: f64) -> NavConfig<f64> {
        let mut n = *base;
        let g = &self.gyro;
        // Quantization of the angle increment adds white rate noise lsb / sqrt(12) / dt,
        // an equivalent angle random walk lsb / sqrt(12 dt).
        let q_arw = g.lsb / (12.0 * dt).sqrt();
        n.gyro_arw = (g.arw * g.arw + q_arw * q_arw).sqrt();
        n.gyro_rrw = g.rrw.max(1e-9);
        n.gyro_bias_sigma = g.bias_sigma.max(1e-7);
        let s = &self.star_tracker;
        n.star_noise = s.noise.max(1e-7);
        n.star_latency = (s.latency / dt).round() as u32;
        n.star_stale_steps = ((3.0 / s.rate) / dt).round() as u32;
        let e = &self.encoders;
        n.encoder_noise = e.noise_sigma().max(1e-7);
        // The prior on the offsets: the datasheet's calibration residual, at least the
        // tuning's own (`base`): an explicit or dispersed offset is a realised error, which
        // the filter is not told (a scenario with `offset_sigma = 0` and explicit offsets
        // would otherwise tell it they are zero to a micro-radian).
        n.offset_sigma = e.offset_sigma.max(base.offset_sigma).max(1e-6);
        // The closure residual: about 3 m of lever on the tracked angles' noise, and the
        // angle sum of six encoders, added in variance to the base's figure (the closure
        // model's own error: correlated rows, geometry); at least a micrometre.
        let tracked = n.encoder_noise;
        let own = [3.0 * tracked, 6f64.sqrt() * tracked];
        n.closure_noise = core::array::from_fn(|i| base.closure_noise[i].hypot(own[i]).max(1e-6));
        let c = &self.camera;
        n.camera_noise = [c.noise_position.max(1e-6), c.noise_angle.max(1e-6)];
        n.camera_latency = ((c.latency / dt).round() as u32).max(1);
        n
    }
}

/// The suite over a run: each sensor with its own random stream.
#[derive(Debug)]
pub struct FlightSuite {
    star: StarTracker,
    gyro: Gyro,
    encoders: Encoders,
    camera: Camera,
    rng_star: StdRng,
    rng_gyro: StdRng,
    rng_encoders: StdRng,
    rng_camera: StdRng,
    mouth: f64,
}

impl FlightSuite {
    /// The suite of a run: `seed` (the scenario's `noise.seed`) seeds every stream;
    /// `mouth` is the jack mouth's position on the carrier's y axis (the camera's mount).
    pub fn new(cfg: &FlightConfig, seed: u64, dt: f64, mouth: f64) -> Self {
        let rng = |stream| StdRng::seed_from_u64(super::derived_seed(seed, stream));
        let mut rng_encoders = rng(0x10);
        Self {
            star: StarTracker::new(cfg.star_tracker.clone()),
            gyro: Gyro::new(cfg.gyro.clone(), dt),
            encoders: Encoders::new(cfg.encoders.clone(), &mut rng_encoders),
            camera: Camera::new(cfg.camera.clone()),
            rng_star: rng(0x11),
            rng_gyro: rng(0x12),
            rng_encoders,
            rng_camera: rng(0x13),
            mouth,
        }
    }

    /// The realised encoder offsets (rad).
    pub fn offsets(&self) -> [f64; 6] {
        self.encoders.offsets
    }

    /// The gyro's true bias at `t` (rad/s).
    pub fn gyro_bias(&self, t: f64) -> f64 {
        self.gyro.bias(t)
    }

    /// The frame at `t` for the true `q`, `q'`, plug pose `x` (task vector) and force
    /// reading `fe`. Call once per control step, in order.
    pub fn measure(
        &mut self,
        t: f64,
        q: &[f64; 9],
        qd: &[f64; 9],
        x: &[f64; 4],
        fe: f64,
    ) -> Measurements<f64> {
        let mut fresh = Fresh(Fresh::GYRO.0 | Fresh::FORCE.0);
        let gyro = self.gyro.read(t, qd[2], &mut self.rng_gyro);
        let star = self.star.read(t, q[2], &mut self.rng_star);
        if star.is_some() {
            fresh.0 |= Fresh::STAR.0;
        }
        let th: [f64; 6] = std::array::from_fn(|j| q[3 + j]);
        let encoders = self.encoders.read(t, &th, &mut self.rng_encoders);
        for j in 0..6 {
            fresh.0 |= Fresh::encoder(j).0;
        }
        let camera = self
            .camera
            .read(t, [x[1], x[2], x[3]], self.mouth, &mut self.rng_camera);
        if camera.is_some() {
            fresh.0 |= Fresh::CAMERA.0;
        }
        Measurements {
            t,
            gyro,
            star: star.unwrap_or(f64::NAN),
            encoders,
            camera: camera.unwrap_or([f64::NAN; 3]),
            fe,
            fresh,
        }
    }
}
