//! Planar attitude and gyro bias: a two-state Kalman filter `[th0, b]` propagated with the
//! rate gyro every control period and corrected by the star tracker's delayed attitude
//! (Lefferts, Markley & Shuster 1982, reduced to one axis as in Farrenkopf 1978).
//!
//! Propagation over `dt` with the gyro reading `g`: `th0 += (g - b) dt`, `b` constant,
//! `P = F P F^T + Q`, `F = [[1, -dt], [0, 1]]`, `Q = diag(sv^2 dt, su^2 dt)` (`sv` angle
//! random walk, rad/sqrt(s); `su` bias random walk, rad/s/sqrt(s)).
//!
//! **The delayed star tracker.** A sample taken `L` steps ago is
//! `z = th0_{k-L} + n = th0_k - (G_k - G_{k-L}) + L dt b + n` with `G` the integral of
//! the gyro readings: in the current state, `H = [1, L dt]`. A ring of `G` (fixed
//! [`RING`] entries) gives `G_{k-L}` in one read, so a late sample costs what a fresh one
//! does (no re-propagation). The correlation of the gyro noise over the `L` steps with the
//! state is neglected (a delay of 0.1 s against a 10 s bias time constant).
//!
//! Innovations beyond `gate` standard deviations are refused and counted.

use crate::filter::track;
use crate::real::{c, Real};

/// Entries of the gyro-integral ring: the longest star-tracker latency in control steps
/// plus one.
pub const RING: usize = 256;

/// The filter's memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attitude<T> {
    /// `th0` estimate (rad).
    pub angle: T,
    /// Gyro bias estimate (rad/s).
    pub bias: T,
    /// Rate estimate `g - b` of the last step (rad/s).
    pub rate: T,
    /// That rate tracked with the model's acceleration (rad/s): what the laws use.
    pub tracked: T,
    /// Variance of `tracked` ((rad/s)^2).
    pub tracked_var: T,
    /// Covariance `[P00, P01, P11]`.
    pub p: [T; 3],
    /// `G`: the gyro readings integrated (rad), per step, the last `RING` of them.
    ring: [T; RING],
    /// Integral of the readings so far (rad).
    integral: T,
    /// Steps since the start (ring index is `steps % RING`).
    steps: u32,
    /// The first star sample has initialized the angle.
    pub aligned: bool,
}

/// What one star-tracker sample did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StarUpdate {
    /// Used.
    Accepted,
    /// Refused by the innovation gate.
    Gated,
}

impl<T: Real> Attitude<T> {
    /// Before any measurement: angle unknown (`p00` large), bias prior `bias_sigma`.
    pub fn new(bias_sigma: T) -> Self {
        let z = T::zero();
        Self {
            angle: z,
            bias: z,
            rate: z,
            tracked: z,
            tracked_var: c(1.0),
            p: [c(1.0), z, bias_sigma * bias_sigma],
            ring: [z; RING],
            integral: z,
            steps: 0,
            aligned: false,
        }
    }

    /// One control period with the gyro reading `gyro` (already checked by the caller;
    /// `None`: no usable reading, the rate is held and the angle coasts on it).
    pub fn propagate(&mut self, gyro: Option<T>, dt: T, arw: T, rrw: T) {
        let g = gyro.unwrap_or(self.rate + self.bias);
        self.rate = g - self.bias;
        self.angle += self.rate * dt;
        self.integral += g * dt;
        self.steps = self.steps.wrapping_add(1);
        if let Some(slot) = self.ring.get_mut(self.steps as usize % RING) {
            *slot = self.integral;
        }
        let [p00, p01, p11] = self.p;
        // A missing reading is the rate held: its uncertainty grows like the bias's.
        let hold = if gyro.is_some() { T::zero() } else { p11 * dt };
        self.p = [
            p00 - c::<T>(2.0) * dt * p01 + dt * dt * p11 + arw * arw * dt + hold * dt,
            p01 - dt * p11,
            p11 + rrw * rrw * dt,
        ];
    }

    /// The rate for the laws: `g - b` (of [`Attitude::propagate`], `read`: a new reading
    /// this step) as the measurement of a rate propagated with the model's acceleration
    /// `accel`, whose error is `accel_noise` (rad/s^2, 1 sigma); the reading's white noise
    /// is `arw / sqrt(dt)`. A one-state Kalman filter: where the model is good the gyro's
    /// white noise is averaged over many steps, and a large `accel_noise` passes the reading
    /// through. Bounded time: no loop.
    pub fn track(&mut self, read: bool, accel: T, accel_noise: T, dt: T, arw: T) {
        let r = (arw * arw / dt).max(c(1e-30));
        let reading = read.then_some(self.rate);
        (self.tracked, self.tracked_var) = track(
            self.tracked,
            self.tracked_var,
            reading,
            accel,
            accel_noise,
            dt,
            r,
        );
    }

    /// The star tracker's attitude `z`, sampled `lag` steps ago (`lag < RING`), noise
    /// `sigma`; refused beyond `gate` standard deviations (after alignment).
    pub fn correct(&mut self, z: T, lag: u32, dt: T, sigma: T, gate: T) -> StarUpdate {
        let lag = lag.min(RING as u32 - 1);
        let back = self.steps.wrapping_sub(lag) as usize % RING;
        let now = self.steps as usize % RING;
        let (g_now, g_then) = match (self.ring.get(now), self.ring.get(back)) {
            (Some(a), Some(b)) => (*a, *b),
            _ => (self.integral, self.integral),
        };
        let ld = c::<T>(lag as f64) * dt;
        if !self.aligned {
            // First sample: the angle from it, the bias from the prior.
            self.angle = z + (g_now - g_then) - ld * self.bias;
            self.p[0] = sigma * sigma + ld * ld * self.p[2];
            self.p[1] = -ld * self.p[2];
            self.aligned = true;
            return StarUpdate::Accepted;
        }
        let predicted = self.angle - (g_now - g_then) + ld * self.bias;
        let nu = z - predicted;
        let [p00, p01, p11] = self.p;
        // P H^T and S = H P H^T + R with H = [1, ld].
        let ph0 = p00 + ld * p01;
        let ph1 = p01 + ld * p11;
        let s = ph0 + ld * ph1 + sigma * sigma;
        if !(nu * nu <= gate * gate * s) {
            return StarUpdate::Gated;
        }
        let (k0, k1) = (ph0 / s, ph1 / s);
        self.angle += k0 * nu;
        self.bias += k1 * nu;
        // P - K (P H^T)^T, kept symmetric and its diagonal positive.
        let tiny = c::<T>(1e-30);
        self.p = [
            (p00 - k0 * ph0).max(tiny),
            p01 - k0 * ph1,
            (p11 - k1 * ph1).max(tiny),
        ];
        StarUpdate::Accepted
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic white sequence of unit variance (uniform, scaled).
    fn white(n: usize) -> impl Iterator<Item = f64> {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        (0..n).map(move |_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
        })
    }

    /// RMS error of the tracked rate against a carrier accelerating as the model says,
    /// read through a gyro of white noise `arw / sqrt(dt)`.
    fn tracked_rms(accel_noise: f64) -> (f64, f64) {
        let (dt, arw): (f64, f64) = (1e-3, 1e-4);
        let sigma = arw / dt.sqrt();
        let mut a = Attitude::<f64>::new(1e-4);
        let (mut rate, mut se, mut sr, mut n) = (0.0, 0.0, 0.0, 0.0);
        for (k, w) in white(20_000).enumerate() {
            let accel = 0.02 * (k as f64 * dt * 3.0).sin();
            rate += accel * dt;
            a.propagate(Some(rate + sigma * w), dt, arw, 1e-9);
            a.track(true, accel, accel_noise, dt, arw);
            if k > 2_000 {
                se += (a.tracked - rate).powi(2);
                sr += (a.rate - rate).powi(2);
                n += 1.0;
            }
        }
        ((se / n).sqrt(), (sr / n).sqrt())
    }

    #[test]
    fn the_tracked_rate_averages_the_gyro_noise_where_the_model_holds() {
        let (tracked, read) = tracked_rms(0.05);
        // The reading's own noise, 3.2e-3 rad/s; the steady-state Kalman gain
        // sqrt(q / r) ~ 0.016 leaves about sqrt(K / 2) of it.
        assert!((read - 3.16e-3).abs() < 2e-4, "{read}");
        assert!(tracked < read / 5.0, "tracked {tracked} read {read}");
        // The filter's own variance says so (within a factor of 2).
        let mut a = Attitude::<f64>::new(1e-4);
        for _ in 0..5000 {
            a.propagate(Some(0.0), 1e-3, 1e-4, 1e-9);
            a.track(true, 0.0, 0.05, 1e-3, 1e-4);
        }
        let sd = a.tracked_var.sqrt();
        assert!(sd > tracked / 2.0 && sd < tracked * 2.0, "{sd} {tracked}");
    }

    #[test]
    fn a_large_acceleration_noise_passes_the_reading_and_no_reading_coasts_on_the_model() {
        let (tracked, read) = tracked_rms(1e6);
        assert!((tracked - read).abs() < 1e-6 * read, "{tracked} {read}");
        let mut a = Attitude::<f64>::new(1e-4);
        a.propagate(Some(0.01), 1e-3, 1e-4, 1e-9);
        a.track(true, 0.0, 0.05, 1e-3, 1e-4);
        let before = a.tracked;
        a.propagate(None, 1e-3, 1e-4, 1e-9);
        a.track(false, 2.0, 0.05, 1e-3, 1e-4);
        assert!((a.tracked - (before + 2.0e-3)).abs() < 1e-15);
    }
}
