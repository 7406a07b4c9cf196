//! The full state's coordinates and rates tracked with the model (**ours**;
//! `filter.rate_noise`, `filter.angle_noise`, docs/CONTROLLER.md "Measurement noise").
//!
//! Per tracked coordinate a three-state Kalman filter `[x, w, b]`: the coordinate, its rate,
//! and `b`, the model's acceleration error. The rate is propagated with the model's
//! acceleration `a` of the delivered torques (`nav::propagation`; its white error `sa`, 1
//! sigma per step) plus `b`, a random walk of `filter.accel_walk` (rad/s^2/sqrt(s)):
//!
//! ```text
//! F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]],   G = [dt^2/2, dt, 0] sa
//! ```
//!
//! The state is predicted with `F` exactly; the covariance with `F`'s first-order part and
//! the acceleration error on the rate only (`Q = diag(0, dt^2 sa^2, walk^2 dt)`): the
//! `dt^2 / 2` terms are second order there (5e-7 against `dt`'s 1e-3 at 1 kHz) and cost a
//! third of the prediction on the Cortex-M4F.
//!
//! Readings: the rate (white, `rate_noise`, `H = [0, 1, 0]`) and, where `angle_noise > 0`,
//! the coordinate (`H = [1, 0, 0]`), each a scalar update (no matrix inverse). The error
//! state makes a persistent model error (a mass property, a torque the actuator does not
//! deliver) cost no steady-state rate error. Reading the coordinate too gives the rate
//! below the crossover where the coordinate's noise, differentiated, is under the rate
//! sensor's: a fine encoder beside a poor rate sensor. Without it the `[w, b]` part is the
//! two-state filter of the rate alone (`x` is then only integrated, never read back).
//! Fixed loops, one division per reading, no division by zero.

use crate::real::{c, Real};

/// Number of tracked coordinates: `qc = [th0, th1, th2, th3]`, what the laws act on.
pub const TRACKED: usize = 4;

/// Packed symmetric covariance of `[x, w, b]`: `[Pxx, Pxw, Pxb, Pww, Pwb, Pbb]`.
type Cov<T> = [T; 6];

/// The tracker's state and covariance per coordinate (see the module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateTracker<T> {
    /// Tracked `qc` (rad); read from the coordinates only with `angle_noise > 0`.
    pub angle: [T; TRACKED],
    /// Tracked `qc'` (rad/s).
    pub rate: [T; TRACKED],
    /// Estimated model acceleration error per coordinate (rad/s^2).
    pub accel_error: [T; TRACKED],
    /// Covariance per coordinate.
    pub p: [Cov<T>; TRACKED],
    /// Holds a value (the first sample initializes it).
    pub primed: bool,
}

/// What one step reads: rates `u` (white noise `rate_sigma` rad/s per sample) and, with
/// `angle_sigma > 0`, coordinates `x` (rad per sample).
#[derive(Clone, Copy, Debug)]
pub struct Reading<'a, T> {
    pub x: &'a [T; TRACKED],
    pub u: &'a [T; TRACKED],
    pub angle_sigma: T,
    pub rate_sigma: T,
}

impl<T: Real> Reading<'_, T> {
    /// The coordinates are read this step (`angle_sigma^2 > 0`): the one test the tracker
    /// and its caller share, so that a caller never takes an angle the tracker only
    /// integrated.
    pub fn reads_angle(&self) -> bool {
        self.angle_sigma * self.angle_sigma > T::zero()
    }
}

impl<T: Real> RateTracker<T> {
    /// Empty: the next sample passes through and starts the tracker.
    pub fn new() -> Self {
        let z = T::zero();
        Self {
            angle: [z; TRACKED],
            rate: [z; TRACKED],
            accel_error: [z; TRACKED],
            p: [[z; 6]; TRACKED],
            primed: false,
        }
    }

    /// Variances of the tracked rates ((rad/s)^2).
    pub fn variances(&self) -> [T; TRACKED] {
        core::array::from_fn(|i| self.p[i][3].max(T::zero()))
    }

    /// One sample with the model's accelerations and their white errors
    /// `accel[i] = (a, sa)` and the error's random walk `walk`; returns the tracked rates.
    pub fn update(
        &mut self,
        m: &Reading<'_, T>,
        accel: &[(T, T); TRACKED],
        walk: T,
        dt: T,
    ) -> [T; TRACKED] {
        let rw = (m.rate_sigma * m.rate_sigma).max(c(1e-30));
        let rx = m.angle_sigma * m.angle_sigma;
        let reads_angle = m.reads_angle();
        if !self.primed {
            self.angle = *m.x;
            self.rate = *m.u;
            // The error unknown to a tenth of g-like scale: 1 rad/s^2.
            let px = if reads_angle { rx } else { T::zero() };
            let z = T::zero();
            self.p = [[px, z, z, rw, z, T::one()]; TRACKED];
            self.primed = true;
            return self.rate;
        }
        let h = c::<T>(0.5) * dt * dt;
        for i in 0..TRACKED {
            let (a, sa) = accel[i];
            let b = self.accel_error[i];
            let mut s = [
                self.angle[i] + dt * self.rate[i] + h * (a + b),
                self.rate[i] + dt * (a + b),
                b,
            ];
            let mut p = predict(&self.p[i], sa * sa, walk * walk * dt, dt);
            if reads_angle {
                read(&mut s, &mut p, 0, m.x[i], rx);
            } else {
                // Never read: its variance would only grow (and, in f32, overflow).
                p[0] = T::zero();
                p[1] = T::zero();
                p[2] = T::zero();
            }
            read(&mut s, &mut p, 1, m.u[i], rw);
            [self.angle[i], self.rate[i], self.accel_error[i]] = s;
            self.p[i] = p;
        }
        self.rate
    }
}

impl<T: Real> Default for RateTracker<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// `F P F^T + Q` over one step with `F = [[1, dt, 0], [0, 1, dt], [0, 0, 1]]` and
/// `Q = diag(0, dt^2 q, qb)` (`q = sa^2`, `qb = walk^2 dt`): the `dt^2 / 2` terms of the
/// exact transition are second order in the covariance (at 1 kHz, 5e-7 against `dt`'s
/// 1e-3) and left out there; the state's prediction keeps them. The error's variance
/// capped so that a long walk without readings stays finite.
#[inline(always)]
fn predict<T: Real>(p: &Cov<T>, q: T, qb: T, dt: T) -> Cov<T> {
    let [pxx, pxw, pxb, pww, pwb, pbb] = *p;
    // Rows of F P.
    let fxw = pxw + dt * pww;
    let fxb = pxb + dt * pwb;
    let fwb = pwb + dt * pbb;
    [
        pxx + dt * pxw + dt * fxw,
        fxw + dt * fxb,
        fxb,
        pww + dt * pwb + dt * fwb + dt * dt * q,
        fwb,
        (pbb + qb).min(c(1e6)),
    ]
}

/// One scalar reading `z` (variance `r`) of state `j` (0: `x`, 1: `w`).
#[inline(always)]
fn read<T: Real>(s: &mut [T; 3], p: &mut Cov<T>, j: usize, z: T, r: T) {
    // Column j of P.
    let col = if j == 0 {
        [p[0], p[1], p[2]]
    } else {
        [p[1], p[3], p[4]]
    };
    // `col[j] >= 0` and `r > 0`: no division by zero.
    let inv = T::one() / (col[j] + r);
    let k = [col[0] * inv, col[1] * inv, col[2] * inv];
    let nu = z - s[j];
    for (si, ki) in s.iter_mut().zip(k) {
        *si += ki * nu;
    }
    // P - k col^T, symmetric.
    p[0] -= k[0] * col[0];
    p[1] -= k[0] * col[1];
    p[2] -= k[0] * col[2];
    p[3] -= k[1] * col[1];
    p[4] -= k[1] * col[2];
    p[5] -= k[2] * col[2];
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A deterministic uniform stream in [-1, 1) (no dependency in the core's tests).
    fn noise(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// RMS of the tracked rate's error over the last half of `n` steps against a truth
    /// accelerating at 0.03 rad/s^2 while the model says 0.02 (a persistent 0.01 rad/s^2
    /// model error), read with uniform white noise of `sw` (rate) and `sx` (angle, 0: not
    /// read); the tracker after it, and the largest late error of coordinate 1's rate.
    fn fly(sw: f64, sx: f64, n: usize) -> (f64, f64, RateTracker<f64>, f64) {
        let dt = 1e-3;
        let (aw, ax) = (sw * 3f64.sqrt(), sx * 3f64.sqrt());
        let (mut tr, mut seed) = (RateTracker::new(), 7u64);
        let (mut sum_raw, mut sum_trk, mut m) = (0.0, 0.0, 0);
        let mut err_late = 0.0f64;
        for k in 0..n {
            let t = k as f64 * dt;
            let (w, x) = (0.03 * t, 0.015 * t * t);
            let u: [f64; TRACKED] = core::array::from_fn(|_| w + aw * noise(&mut seed));
            let y: [f64; TRACKED] = core::array::from_fn(|_| x + ax * noise(&mut seed));
            let reading = Reading {
                x: &y,
                u: &u,
                angle_sigma: sx,
                rate_sigma: sw,
            };
            let r = tr.update(&reading, &[(0.02, 0.05); TRACKED], 0.01, dt);
            if k > n / 2 {
                sum_raw += (u[0] - w).powi(2);
                sum_trk += (r[0] - w).powi(2);
                m += 1;
                err_late = err_late.max((r[1] - w).abs());
            }
        }
        let m = m as f64;
        ((sum_raw / m).sqrt(), (sum_trk / m).sqrt(), tr, err_late)
    }

    #[test]
    fn the_tracker_cuts_white_rate_noise_and_a_constant_model_error_costs_no_rate_error() {
        let (raw, trk, tr, err_late) = fly(2e-3, 0.0, 20_000);
        assert!(trk < raw / 4.0, "rms {trk:e} against the reading's {raw:e}");
        // The model's error is learned: no bias left (within the noise's 5 sigma).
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
    fn reading_a_fine_coordinate_too_cuts_the_rate_error_further_and_stays_consistent() {
        // A poor rate sensor (5e-3 rad/s) beside a fine encoder (2e-5 rad).
        let (_, rate_only, _, _) = fly(5e-3, 0.0, 20_000);
        let (raw, both, tr, err_late) = fly(5e-3, 2e-5, 20_000);
        assert!(
            both < rate_only / 2.0,
            "with the angle {both:e}, rate alone {rate_only:e} (reading {raw:e})"
        );
        let sd = tr.variances()[0].sqrt();
        assert!(
            both < 2.0 * sd && sd < 2.0 * both,
            "rms {both:e}, sigma {sd:e}"
        );
        assert!((tr.accel_error[1] - 0.01).abs() < 3e-3);
        assert!(err_late < 5.0 * sd.max(both), "late error {err_late:e}");
        // The tracked coordinate follows the truth within a few of the reading's sigma.
        let x = 0.015 * (19_999e-3f64).powi(2);
        assert!(
            (tr.angle[0] - x).abs() < 4e-5,
            "{} against {x}",
            tr.angle[0]
        );
    }

    #[test]
    fn an_angle_noise_too_small_to_square_is_not_read() {
        let z = [0.0; TRACKED];
        let r = |s| Reading {
            x: &z,
            u: &z,
            angle_sigma: s,
            rate_sigma: 1e-3,
        };
        assert!(r(1e-4).reads_angle());
        assert!(!r(0.0).reads_angle());
        assert!(!r(1e-200).reads_angle());
    }

    #[test]
    fn a_large_model_error_figure_passes_the_reading_through() {
        let mut tr = RateTracker::<f64>::new();
        let z = [0.0; TRACKED];
        let at = |u| Reading {
            x: &z,
            u,
            angle_sigma: 0.0,
            rate_sigma: 1e-3,
        };
        tr.update(&at(&[0.0; TRACKED]), &[(0.0, 0.0); TRACKED], 0.0, 1e-3);
        let r = tr.update(&at(&[0.5; TRACKED]), &[(0.0, 1e6); TRACKED], 0.0, 1e-3);
        assert!((r[3] - 0.5).abs() < 1e-9, "{}", r[3]);
    }
}
