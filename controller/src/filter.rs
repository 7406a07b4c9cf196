//! Measurement filtering ahead of the laws (docs/CONTROLLER.md "Measurement noise").
//!
//! **Angles and positions**: a complementary filter per coordinate. The estimate is
//! propagated with the measured rate and pulled towards the measured coordinate,
//! `x^_k = x^_{k-1} + dt u'_k`, then `x^_k += L (x_k - x^_k)`, `L = 1 - exp(-2 pi fc dt)`:
//! the coordinate is low-passed at `fc` and the rate's integral fills in above it, so
//! the estimate has no lag for consistent signals (transfer 1), while white coordinate
//! noise is cut by `sqrt(L / (2 - L))` and a rate bias leaves an offset `b / (2 pi fc)`.
//!
//! **Rates**: a first-order low-pass on each measured rate, `y' = wc (u - y)` with `wc = 2 pi f`,
//! discretized exactly for an input held over the period:
//! `y_k = y_{k-1} + a (u_k - y_{k-1})`, `a = 1 - exp(-wc dt)`. Its phase lag at the loop's
//! crossover `w` is `atan(w / wc)`; its white-noise variance ratio is `a / (2 - a)`.
//! Fixed size, no allocation, no data-dependent loops.

use crate::real::{c, Real};

/// Number of filtered channels (`q'`).
pub const CHANNELS: usize = 9;

/// The filter's memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateFilter<T> {
    /// Filtered rates.
    pub y: [T; CHANNELS],
    /// `y` holds a value (the first sample initializes it).
    pub primed: bool,
}

impl<T: Real> RateFilter<T> {
    /// Empty: the next sample passes through and starts the filter.
    pub fn new() -> Self {
        Self {
            y: [T::zero(); CHANNELS],
            primed: false,
        }
    }

    /// Filters one sample with coefficient `a` (`a = 1`: pass-through).
    pub fn update(&mut self, a: T, u: &[T; CHANNELS]) -> [T; CHANNELS] {
        if self.primed {
            for i in 0..CHANNELS {
                self.y[i] += a * (u[i] - self.y[i]);
            }
        } else {
            self.y = *u;
            self.primed = true;
        }
        self.y
    }
}

impl<T: Real> Default for RateFilter<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// The complementary filter's memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoordinateFilter<T> {
    /// Estimated coordinates.
    pub x: [T; CHANNELS],
    /// `x` holds a value.
    pub primed: bool,
}

impl<T: Real> CoordinateFilter<T> {
    /// Empty: the next sample passes through and starts the filter.
    pub fn new() -> Self {
        Self {
            x: [T::zero(); CHANNELS],
            primed: false,
        }
    }

    /// One sample: coordinates `m`, rates `u` (over the period `dt` since the last
    /// sample), gain `l`.
    pub fn update(&mut self, l: T, dt: T, m: &[T; CHANNELS], u: &[T; CHANNELS]) -> [T; CHANNELS] {
        if self.primed {
            for i in 0..CHANNELS {
                let predicted = self.x[i] + dt * u[i];
                self.x[i] = predicted + l * (m[i] - predicted);
            }
        } else {
            self.x = *m;
            self.primed = true;
        }
        self.x
    }
}

impl<T: Real> Default for CoordinateFilter<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// One rate tracked with the model (**ours**): the estimate `x` (variance `var`) is
/// propagated with the model's acceleration `accel` (its error `accel_noise`, rad/s^2, 1
/// sigma) and corrected by the `reading` of white-noise variance `r` ((rad/s)^2): a
/// one-state Kalman filter. Where the model is good the reading's noise is averaged over
/// many steps; a large `accel_noise` passes the reading through. `None`: no reading this
/// step, the estimate coasts. Returns `(x, var)`. No loop.
pub fn track<T: Real>(
    x: T,
    var: T,
    reading: Option<T>,
    accel: T,
    accel_noise: T,
    dt: T,
    r: T,
) -> (T, T) {
    let predicted = x + accel * dt;
    let q = accel_noise * dt;
    let p = var + q * q;
    let Some(reading) = reading else {
        return (predicted, p.min(c(1.0)));
    };
    // `p` infinite (no model): the reading itself.
    let k = if p < c(1e30) { p / (p + r) } else { T::one() };
    (predicted + k * (reading - predicted), (T::one() - k) * p)
}

/// Number of tracked rates: `qc' = [th0', th1', th2', th3']`, what the laws act on.
pub const TRACKED: usize = 4;

/// The full state's measured rates `qc'` tracked with the model (**ours**;
/// `filter.rate_noise`, docs/CONTROLLER.md "Measurement noise"). Per rate a two-state
/// Kalman filter `[w, b]`: the rate `w` propagated with the model's acceleration `a`
/// (`nav::propagation`: its white error `sa`, 1 sigma per step) plus `b`, the model's
/// acceleration error, a random walk of `filter.accel_walk` (rad/s^2/sqrt(s)); corrected by
/// the reading (white, `filter.rate_noise`). `F = [[1, dt], [0, 1]]`, `H = [1, 0]`. The
/// error state makes a persistent model error (a mass property, a torque the actuator does
/// not deliver) cost no steady-state rate error. Fixed loops, no division by zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateTracker<T> {
    /// Tracked `qc'` (rad/s).
    pub rate: [T; TRACKED],
    /// Estimated model acceleration error per rate (rad/s^2).
    pub accel_error: [T; TRACKED],
    /// Covariance `[P00, P01, P11]` per rate.
    pub p: [[T; 3]; TRACKED],
    /// `rate` holds a value (the first sample initializes it).
    pub primed: bool,
}

impl<T: Real> RateTracker<T> {
    /// Empty: the next sample passes through and starts the tracker.
    pub fn new() -> Self {
        let z = T::zero();
        Self {
            rate: [z; TRACKED],
            accel_error: [z; TRACKED],
            p: [[z; 3]; TRACKED],
            primed: false,
        }
    }

    /// Variances of the tracked rates ((rad/s)^2).
    pub fn variances(&self) -> [T; TRACKED] {
        core::array::from_fn(|i| self.p[i][0].max(T::zero()))
    }

    /// One sample `u` (`qc'` as measured, white noise `sigma` rad/s per sample) with the
    /// model's accelerations and their white errors `accel[i] = (a, sa)` and the error's
    /// random walk `walk`.
    pub fn update(
        &mut self,
        u: &[T; TRACKED],
        accel: &[(T, T); TRACKED],
        sigma: T,
        walk: T,
        dt: T,
    ) -> [T; TRACKED] {
        let r = (sigma * sigma).max(c(1e-30));
        if !self.primed {
            self.rate = *u;
            // The error unknown to a tenth of g-like scale: 1 rad/s^2.
            self.p = [[r, T::zero(), T::one()]; TRACKED];
            self.primed = true;
            return self.rate;
        }
        for i in 0..TRACKED {
            let (a, sa) = accel[i];
            let [p00, p01, p11] = self.p[i];
            let b = self.accel_error[i];
            let w = self.rate[i] + (a + b) * dt;
            let qw = sa * dt;
            let p00 = p00 + c::<T>(2.0) * dt * p01 + dt * dt * p11 + qw * qw;
            let p01 = p01 + dt * p11;
            let p11 = (p11 + walk * walk * dt).min(c(1e6));
            let s = p00 + r;
            let (k0, k1) = (p00 / s, p01 / s);
            let nu = u[i] - w;
            self.rate[i] = w + k0 * nu;
            self.accel_error[i] = b + k1 * nu;
            self.p[i] = [(T::one() - k0) * p00, (T::one() - k0) * p01, p11 - k1 * p01];
        }
        self.rate
    }
}

impl<T: Real> Default for RateTracker<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// `a = 1 - exp(-2 pi f dt)`; `None` for `f <= 0` (filter off).
pub fn coefficient<T: Real>(bandwidth_hz: T, dt: T) -> Option<T> {
    if bandwidth_hz > T::zero() {
        Some(T::one() - (-c::<T>(2.0) * T::pi() * bandwidth_hz * dt).exp())
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn step_response_has_the_time_constant_of_its_bandwidth() {
        let (f, dt) = (20.0f64, 1e-3);
        let a = coefficient(f, dt).unwrap();
        let mut flt = RateFilter::new();
        flt.update(a, &[0.0; CHANNELS]);
        let tau = 1.0 / (2.0 * core::f64::consts::PI * f);
        let n = libm::round(tau / dt) as usize;
        let mut y = [0.0; CHANNELS];
        for _ in 0..n {
            y = flt.update(a, &[1.0; CHANNELS]);
        }
        // After one time constant (8 steps = 8 ms vs tau = 7.96 ms): 1 - 1/e.
        let expected = 1.0 - libm::exp(-(n as f64) * dt / tau);
        assert!((y[0] - expected).abs() < 1e-12);
        assert!((y[0] - (1.0 - libm::exp(-1.0))).abs() < 0.01);
        assert_eq!(coefficient(0.0f64, dt), None);
    }

    /// A deterministic uniform stream in [-1, 1) (no dependency in the core's tests).
    fn noise(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn the_tracker_cuts_white_rate_noise_and_a_constant_model_error_costs_no_rate_error() {
        let dt = 1e-3;
        // White reading noise of 2e-3 rad/s (uniform, sigma = 2e-3): the truth
        // accelerates at 0.03 rad/s^2 while the model predicts 0.02 (a 0.01 rad/s^2
        // persistent error, e.g. a mass property), channel by channel.
        let sigma = 2e-3;
        let amp = sigma * 3f64.sqrt();
        let (mut tr, mut seed) = (RateTracker::new(), 7u64);
        let (mut sum_raw, mut sum_trk, mut n) = (0.0, 0.0, 0);
        let mut err_late = 0.0f64;
        for k in 0..20_000 {
            let t = k as f64 * dt;
            let truth = 0.03 * t;
            let u: [f64; TRACKED] = core::array::from_fn(|_| truth + amp * noise(&mut seed));
            let r = tr.update(&u, &[(0.02, 0.05); TRACKED], sigma, 0.01, dt);
            if k > 10_000 {
                sum_raw += (u[0] - truth).powi(2);
                sum_trk += (r[0] - truth).powi(2);
                n += 1;
                err_late = err_late.max((r[1] - truth).abs());
            }
        }
        let (raw, trk) = ((sum_raw / n as f64).sqrt(), (sum_trk / n as f64).sqrt());
        assert!(trk < raw / 4.0, "rms {trk:e} against the reading's {raw:e}");
        // The model's error is learned: no bias left (within the noise's 4 sigma).
        let std = tr.variances()[1].sqrt();
        assert!(
            err_late < 5.0 * std.max(trk),
            "late error {err_late:e}, sigma {std:e}"
        );
        assert!(
            (tr.accel_error[2] - 0.01).abs() < 3e-3,
            "error state {}",
            tr.accel_error[2]
        );
        // Its own variance is consistent with what it achieves (within a factor 2).
        let sd = tr.variances()[0].sqrt();
        assert!(
            trk < 2.0 * sd && sd < 2.0 * trk,
            "rms {trk:e}, predicted {sd:e}"
        );
    }

    #[test]
    fn a_large_model_error_figure_passes_the_reading_through() {
        let mut tr = RateTracker::<f64>::new();
        tr.update(&[0.0; TRACKED], &[(0.0, 0.0); TRACKED], 1e-3, 0.0, 1e-3);
        let r = tr.update(&[0.5; TRACKED], &[(0.0, 1e6); TRACKED], 1e-3, 0.0, 1e-3);
        assert!((r[3] - 0.5).abs() < 1e-9, "{}", r[3]);
    }

    #[test]
    fn complementary_filter_follows_a_ramp_without_lag_and_cuts_coordinate_noise() {
        let dt = 1e-3;
        let l = coefficient(5.0f64, dt).unwrap();
        let mut flt = CoordinateFilter::new();
        // A ramp at 0.1 rad/s measured exactly: the estimate equals it at every step.
        for k in 0..2000 {
            let t = k as f64 * dt;
            let x = flt.update(l, dt, &[0.1 * t; CHANNELS], &[0.1; CHANNELS]);
            assert!((x[3] - 0.1 * t).abs() < 1e-12, "k = {k}");
        }
        // Alternating +-1 coordinate noise at rest: attenuated to about L / 2.
        let mut flt = CoordinateFilter::new();
        let mut peak: f64 = 0.0;
        for k in 0..2000 {
            let m = if k % 2 == 0 { 1.0 } else { -1.0 };
            let x = flt.update(l, dt, &[m; CHANNELS], &[0.0; CHANNELS]);
            if k > 1000 {
                peak = peak.max(x[0].abs());
            }
        }
        assert!(peak < l, "peak {peak}, L {l}");
    }
}
