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

mod tracker;
pub use tracker::{RateTracker, Reading, TRACKED};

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
