//! Sensor models (plant side, seeded): what the controller is told about the true state.
//!
//! Two paths. The paper's **full-state** path (this module: [`SensorModel`], scenario
//! sections `[noise]` and `[sensors]`) reports every coordinate and rate with optional
//! errors. The **flight suite** ([`suite`], scenario `[flight]`) reports what a spacecraft
//! can sense: [`star_tracker`], [`gyro`], [`encoders`], [`docking_camera`], for the
//! controller's navigation. Sample clocks and delay lines: [`delay`].
//!
//! The full-state path:
//!
//! Per channel of `q = [x0, y0, th0, th1..th6]` and `q'`, in this order:
//!
//! 1. group white noise of the `[noise]` section (the original shorthand; its random
//!    stream is unchanged, so older scenario files give the same traces);
//! 2. constant bias `b`, random-walk drift `d_k = d_{k-1} + sigma_d sqrt(dt) w_k`
//!    (`sigma_d` a density, unit/sqrt(s); `d_0 = 0`), per-channel white noise `sigma w_k`
//!    (`w_k` standard normal, independent streams derived from the seed);
//! 3. the carrier attitude `th0` from a star-tracker-like sensor: its own white noise,
//!    sampled at `star_tracker.rate` (Hz) and held between samples (0: every step);
//! 4. joint encoders (`th1..th6`): quantized to `2 pi / 2^bits` (round to nearest;
//!    `bits = 0`: ideal), after 1-2 (the noise acts as dither);
//! 5. rates: `measured` (gyro/tachometer: steps 1-2 on `q'`) or, for the six joints,
//!    `differentiated`: `(y_k - y_{k-1}) / dt` of the quantized encoder readings (the
//!    carrier's `x0', y0', th0'` stay measured: navigation filter and gyro).
//!
//! The force sensor is left as it was (the `[noise] force` white noise): its model
//! belongs to the contact work (`world::contact`, force-sensor model), which plugs in at
//! [`SensorModel::measure`]. All zero: the measurement is the true state, bit for bit.

pub mod delay;
pub mod docking_camera;
pub mod encoders;
pub mod gyro;
pub mod star_tracker;
pub mod suite;

use crate::error::WorldError;

use controller::Sensors;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal, StandardNormal};
use serde::{Deserialize, Serialize};

/// Seeded white Gaussian noise added to every sensor frame (standard deviations).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// Seed of the noise generator.
    #[serde(with = "crate::world::seed")]
    pub seed: u64,
    /// On `x0, y0` (m).
    pub position: f64,
    /// On the angles (rad).
    pub angle: f64,
    /// On `x0', y0'` (m/s).
    pub speed: f64,
    /// On the angular rates (rad/s).
    pub rate: f64,
    /// On the contact force (N).
    pub force: f64,
}

/// How the rates reach the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RateSource {
    /// Rate sensors (gyro, tachometers) with their own noise, bias and drift.
    #[default]
    Measured,
    /// Joint rates by backward difference of the (quantized) encoder readings.
    Differentiated,
}

/// The carrier's attitude sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StarTracker {
    /// White noise on each attitude sample (rad, 1 sigma). Typical: 1e-5..5e-5 rad
    /// (a few arcseconds, cross-boresight).
    pub noise: f64,
    /// Update rate (Hz); the attitude is held between samples. 0: every control step.
    /// Typical: 1-10 Hz.
    pub rate: f64,
}

/// Sensor models beyond the group white noise (`[sensors]`; every field optional, all
/// zero by default: ideal sensors).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Per-channel white noise on `q` (m, rad; 1 sigma).
    pub noise: [f64; 9],
    /// Per-channel constant bias on `q` (m, rad).
    pub bias: [f64; 9],
    /// Per-channel random-walk drift density on `q` (m/sqrt(s), rad/sqrt(s)).
    pub drift: [f64; 9],
    /// Per-channel white noise on `q'` (m/s, rad/s).
    pub rate_noise: [f64; 9],
    /// Per-channel constant bias on `q'` (m/s, rad/s).
    pub rate_bias: [f64; 9],
    /// Per-channel random-walk drift density on `q'` (bias instability; m/s/sqrt(s),
    /// rad/s/sqrt(s)).
    pub rate_drift: [f64; 9],
    /// Encoder resolution of `th1..th6` in bits per turn (0: ideal). Typical 16-22.
    pub encoder_bits: [u32; 6],
    /// The carrier's attitude sensor.
    pub star_tracker: StarTracker,
    /// Where the joint rates come from.
    pub rates: RateSource,
}

impl SensorConfig {
    /// Checks every value; the error names the key.
    pub fn validate(&self) -> Result<(), WorldError> {
        use super::non_negative;
        for (name, arr) in [
            ("noise", &self.noise),
            ("bias", &self.bias),
            ("drift", &self.drift),
            ("rate_noise", &self.rate_noise),
            ("rate_bias", &self.rate_bias),
            ("rate_drift", &self.rate_drift),
        ] {
            for (i, v) in arr.iter().enumerate() {
                let key = format!("sensors.{name}[{i}]");
                if name.ends_with("bias") {
                    if !v.is_finite() {
                        return Err(WorldError::setting(key, format!("must be finite (is {v})")));
                    }
                } else {
                    non_negative(&key, *v)?;
                }
            }
        }
        for (i, b) in self.encoder_bits.iter().enumerate() {
            if *b > 52 {
                return Err(WorldError::setting(
                    format!("sensors.encoder_bits[{i}]"),
                    format!("must be 0 (ideal) or 1..=52 (is {b})"),
                ));
            }
        }
        non_negative("sensors.star_tracker.noise", self.star_tracker.noise)?;
        non_negative("sensors.star_tracker.rate", self.star_tracker.rate)?;
        Ok(())
    }
}

/// Encoder quantum `2 pi / 2^bits` (rad); `None` for an ideal encoder.
pub fn quantum(bits: u32) -> Option<f64> {
    (bits > 0).then(|| std::f64::consts::TAU / 2f64.powi(bits as i32))
}

/// Rounds to the nearest multiple of `q`.
pub fn quantize(x: f64, q: f64) -> f64 {
    (x / q).round() * q
}

/// Seed of the streams of step 2 (apart from the `[noise]` stream, which keeps `seed`).
pub(crate) fn derived_seed(seed: u64, stream: u64) -> u64 {
    // SplitMix64 of (seed, stream): independent, reproducible streams.
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The sensors' state over a run.
#[derive(Debug)]
pub struct SensorModel {
    group: StdRng,
    noise: Noise,
    channels: StdRng,
    cfg: SensorConfig,
    dt: f64,
    drift: [f64; 9],
    rate_drift: [f64; 9],
    held_attitude: Option<(f64, f64)>,
    last_angles: Option<[f64; 9]>,
}

fn add(x: &mut f64, v: f64) {
    // Skipped at zero so that ideal sensors return the true value bit for bit.
    if v != 0.0 {
        *x += v;
    }
}

impl SensorModel {
    /// Sensors of a run with control period `dt`; `noise.seed` seeds every stream.
    pub fn new(noise: Noise, cfg: SensorConfig, dt: f64) -> Self {
        Self {
            group: StdRng::seed_from_u64(noise.seed),
            noise,
            channels: StdRng::seed_from_u64(derived_seed(noise.seed, 1)),
            cfg,
            dt,
            drift: [0.0; 9],
            rate_drift: [0.0; 9],
            held_attitude: None,
            last_angles: None,
        }
    }

    fn group_sample(&mut self, sigma: f64) -> f64 {
        if sigma > 0.0 {
            Normal::new(0.0, sigma)
                .map(|n| n.sample(&mut self.group))
                .unwrap_or(0.0)
        } else {
            0.0
        }
    }

    fn channel_sample(&mut self, sigma: f64) -> f64 {
        if sigma > 0.0 {
            let w: f64 = StandardNormal.sample(&mut self.channels);
            sigma * w
        } else {
            0.0
        }
    }

    /// The frame the controller receives at time `t` for the true `q`, `q'` and contact
    /// force `fe`. Call once per control step, in order.
    pub fn measure(&mut self, t: f64, q: [f64; 9], qd: [f64; 9], fe: f64) -> Sensors<f64> {
        let mut s = Sensors { t, q, qd, fe };
        // 1. Group white noise (the original stream and order).
        let n = self.noise;
        for i in 0..9 {
            let (p, v) = if i < 2 {
                (n.position, n.speed)
            } else {
                (n.angle, n.rate)
            };
            s.q[i] += self.group_sample(p);
            s.qd[i] += self.group_sample(v);
        }
        s.fe += self.group_sample(n.force);
        // 2. Bias, drift, channel noise.
        let c = self.cfg;
        let root_dt = self.dt.sqrt();
        for i in 0..9 {
            if t > 0.0 {
                let w = self.channel_sample(c.drift[i] * root_dt);
                self.drift[i] += w;
                let w = self.channel_sample(c.rate_drift[i] * root_dt);
                self.rate_drift[i] += w;
            }
            let w = self.channel_sample(c.noise[i]);
            add(&mut s.q[i], c.bias[i] + self.drift[i] + w);
            let w = self.channel_sample(c.rate_noise[i]);
            add(&mut s.qd[i], c.rate_bias[i] + self.rate_drift[i] + w);
        }
        // 3. Star tracker: own noise, sample and hold.
        let st = c.star_tracker;
        if st.noise > 0.0 || st.rate > 0.0 {
            let due = match self.held_attitude {
                None => true,
                Some((t_sample, _)) => st.rate <= 0.0 || t - t_sample >= 1.0 / st.rate - 1e-12,
            };
            if due {
                let w = self.channel_sample(st.noise);
                let mut th0 = s.q[2];
                add(&mut th0, w);
                self.held_attitude = Some((t, th0));
            }
            if let Some((_, th0)) = self.held_attitude {
                s.q[2] = th0;
            }
        }
        // 4. Encoders.
        for (j, bits) in c.encoder_bits.iter().enumerate() {
            if let Some(dq) = quantum(*bits) {
                s.q[3 + j] = quantize(s.q[3 + j], dq);
            }
        }
        // 5. Differentiated joint rates.
        if c.rates == RateSource::Differentiated {
            let last = self.last_angles.unwrap_or(s.q);
            for j in 3..9 {
                s.qd[j] = (s.q[j] - last[j]) / self.dt;
            }
            self.last_angles = Some(s.q);
        }
        s
    }
}
