//! An actuator that does not follow (**ours**; docs/CONTROLLER.md "Within the
//! actuators"): saturation the controller was not told of, detected from the dynamics'
//! residual.
//!
//! A velocity observer on the task coordinates (the form of De Luca's momentum observer,
//! De Luca & Mattone, ICRA 2005): after a step whose command the distribution met
//! exactly, the nominal model expects the task acceleration `a = Xc'' + e''*` (PPC) or
//! `MX^-1 (tauX - CX X')` (PD); the observer integrates it,
//! `v^_k = v^_{k-1} + dt (a_{k-1} + r_{k-1})`, and its residual `r_k = K (X'_k - v^_k)`,
//! `K = 2 pi mismatch_bandwidth`, follows the acceleration the model did not expect with
//! that bandwidth (the measured rate enters undifferentiated: its noise reaches `r` as
//! `K sigma`, not `sigma / dt`). In force units, `MX r` against the commanded `MX a`
//! (low-passed at the same bandwidth): the actuators are flagged as not following when in
//! some task coordinate `|MX r| > ratio |MX a| + floor`: less than `1 - ratio` of the
//! commanded generalized force arrived. Model error (10 % of the target's mass) leaves a
//! residual of that order; a clipped torque leaves nearly all of it. A step whose command
//! was scaled (the controller knew it could not be met) re-synchronizes the observer.
//!
//! **The floor and the rate's noise** (**ours**). The measured rate's white noise reaches
//! `r` as `K sigma` (`v^` follows it only at `K`), so in force units as `K |MX J sigma_c|`,
//! `sigma_c` the noise of the rates `qc'` (rad/s). On the full state the configured floor
//! covers it; on the sensor suite the navigation's estimate is noisier (14-bit encoders,
//! a MEMS gyro: of the floor's order on the carrier's coordinate at 1 Hz) and the floor is
//! widened by [`NOISE_SIGMAS`] of it ([`noise_variance`]): a false alarm re-times the
//! mission.

use nalgebra::Matrix4;

use crate::real::{c, Real};

/// Standard deviations of the residual's noise added to the floor.
pub const NOISE_SIGMAS: f64 = 3.0;

/// The square of the floor's widening per task coordinate,
/// `(NOISE_SIGMAS k)^2 sum_j MX_ij^2 sum_l J_jl^2 var_l`: the residual's noise from the
/// rates `qc'` of variances `var` (the coordinates' errors taken as independent), `k` the
/// observer's gain (1/s). In squares, so that the test needs no square root (a software
/// routine on the Cortex-M: `Residual::update`).
pub fn noise_variance<T: Real>(
    mass: &Matrix4<T>,
    jacobian: &Matrix4<T>,
    var: &[T; 4],
    k: T,
) -> [T; 4] {
    let task: [T; 4] = core::array::from_fn(|j| {
        (0..4).fold(T::zero(), |a, l| {
            let g = jacobian[(j, l)];
            a + g * g * var[l]
        })
    });
    let gain = c::<T>(NOISE_SIGMAS) * k;
    core::array::from_fn(|i| {
        let f = (0..4).fold(T::zero(), |a, j| {
            let m = mass[(i, j)];
            a + m * m * task[j]
        });
        gain * gain * f
    })
}

/// The observer's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual<T> {
    /// The expected acceleration of the last step (`None`: no expectation).
    pub last: Option<[T; 4]>,
    /// Observed rate `v^`.
    pub v: [T; 4],
    /// Residual `r` (task acceleration).
    pub r: [T; 4],
    /// Low-passed expected acceleration.
    pub a: [T; 4],
}

impl<T: Real> Residual<T> {
    /// Nothing expected.
    pub fn new() -> Self {
        let z = [T::zero(); 4];
        Self {
            last: None,
            v: z,
            r: z,
            a: z,
        }
    }

    /// Folds in the step's measured rate `x_d` (against the last expectation, if any) and
    /// returns whether the residual, weighed by `mass` (`MX`), is beyond its bound
    /// (`floor` widened by the square root of `noise`, per coordinate);
    /// `expect` is this step's expected acceleration (`None`: its command was not met
    /// exactly). `gain` is `K dt` (the observer's gain per step, `< 1`).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        x_d: &[T; 4],
        expect: Option<[T; 4]>,
        mass: &nalgebra::Matrix4<T>,
        gain: T,
        dt: T,
        ratio: T,
        floor: T,
        noise: &[T; 4],
    ) -> bool {
        let mut beyond = false;
        match self.last {
            Some(a) => {
                for i in 0..4 {
                    self.v[i] += dt * (a[i] + self.r[i]);
                    self.r[i] = gain / dt * (x_d[i] - self.v[i]);
                    self.a[i] += gain * (a[i] - self.a[i]);
                }
                let fr = mass * nalgebra::Vector4::from(self.r);
                let fa = mass * nalgebra::Vector4::from(self.a);
                for i in 0..4 {
                    // `|MX r| > ratio |MX a| + floor + sqrt(noise)`, in squares.
                    let over = fr[i].abs() - ratio * fa[i].abs() - floor;
                    beyond |= over > T::zero() && over * over > noise[i];
                }
            }
            None => self.v = *x_d,
        }
        self.last = expect;
        beyond
    }
}

impl<T: Real> Default for Residual<T> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_followed_command_is_quiet_and_a_clipped_one_is_flagged() {
        let dt = 1e-3;
        let gain = core::f64::consts::TAU * 1.0 * dt;
        let mass =
            nalgebra::Matrix4::from_diagonal(&nalgebra::Vector4::new(1170.0, 60.0, 70.0, 100.0));
        for (delivered, flagged) in [(1.0, false), (0.9, false), (0.2, true)] {
            let mut r = Residual::<f64>::new();
            let mut v = [0.0; 4];
            let a = [0.1, -1.0, 0.5, 0.0];
            let mut any = false;
            for _ in 0..2000 {
                any |= r.update(&v, Some(a), &mass, gain, dt, 0.5, 5.0, &[0.0; 4]);
                for i in 0..4 {
                    v[i] += delivered * a[i] * dt;
                }
            }
            assert_eq!(any, flagged, "delivered {delivered}");
        }
    }

    #[test]
    fn the_noise_widening_is_zero_without_noise_and_grows_with_the_rates_noise() {
        let mass =
            nalgebra::Matrix4::from_diagonal(&nalgebra::Vector4::new(1170.0, 60.0, 70.0, 100.0));
        let j = nalgebra::Matrix4::<f64>::identity();
        assert_eq!(noise_variance(&mass, &j, &[0.0; 4], 5.0), [0.0; 4]);
        let v = noise_variance(&mass, &j, &[1e-6, 0.0, 0.0, 0.0], 5.0);
        let want = NOISE_SIGMAS * 5.0 * 1170.0 * 1e-3;
        assert!((v[0].sqrt() - want).abs() < 1e-9 * want);
        assert_eq!(v[1..], [0.0; 3]);
        // A rate noise at the floor's scale: flagged with the plain floor, quiet with the
        // widened one, and a clipped command still flagged through it.
        let (dt, k) = (1e-3, core::f64::consts::TAU);
        let sigma = 2e-3;
        let widened = noise_variance(&mass, &j, &[sigma * sigma; 4], k);
        let mut noise: u64 = 12345;
        let mut rng = move || {
            noise = noise
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
        };
        for (delivered, widening, flagged) in [
            (1.0, [0.0; 4], true),
            (1.0, widened, false),
            (0.0, widened, true),
        ] {
            let mut r = Residual::<f64>::new();
            let mut v = [0.0; 4];
            let a = [0.05, -1.0, 0.5, 0.0];
            let mut any = false;
            for _ in 0..3000 {
                let measured: [f64; 4] = core::array::from_fn(|i| v[i] + sigma * rng());
                any |= r.update(&measured, Some(a), &mass, k * dt, dt, 0.5, 10.0, &widening);
                for i in 0..4 {
                    v[i] += delivered * a[i] * dt;
                }
            }
            assert_eq!(any, flagged, "delivered {delivered}, widening {widening:?}");
        }
    }
}
