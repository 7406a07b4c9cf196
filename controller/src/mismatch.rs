//! An actuator that does not follow (**ours**; docs/CONTROLLER.md "Within the
//! actuators"): saturation the controller was not told of, detected from the dynamics'
//! residual.
//!
//! After a step whose command the distribution met exactly, the nominal model expects the
//! task acceleration `a = Xc'' + e''*` (PPC) or `MX^-1 (tauX - CX X')` (PD). The residual
//! `r = (X'_k - X'_{k-1}) / dt - a_{k-1}` is low-passed together with `a` (first order,
//! `mismatch_bandwidth`); the actuators are flagged as not following when, in some task
//! coordinate, `|r_f| > ratio |a_f| + floor`: less than `1 - ratio` of the commanded
//! acceleration arrived. Model error (10 % of the target's mass) leaves a residual of that
//! order of `a`; a clipped torque leaves nearly all of it.

use crate::real::Real;

/// The residual's filter state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual<T> {
    /// The expected acceleration of the last step and its rate (`None`: no expectation).
    pub last: Option<([T; 4], [T; 4])>,
    /// Filtered residual.
    pub r: [T; 4],
    /// Filtered commanded acceleration.
    pub a: [T; 4],
}

impl<T: Real> Residual<T> {
    /// Nothing expected.
    pub fn new() -> Self {
        Self {
            last: None,
            r: [T::zero(); 4],
            a: [T::zero(); 4],
        }
    }

    /// Folds in the step's measured rate `x_d` (against the last expectation, if any) and
    /// returns whether the residual is beyond its bound; `expect` is this step's expected
    /// acceleration (`None` when its command was not met exactly).
    pub fn update(
        &mut self,
        x_d: &[T; 4],
        expect: Option<[T; 4]>,
        lambda: T,
        dt: T,
        ratio: T,
        floor: T,
    ) -> bool {
        let mut beyond = false;
        if let Some((a, v)) = self.last {
            for i in 0..4 {
                let raw = (x_d[i] - v[i]) / dt - a[i];
                self.r[i] += lambda * (raw - self.r[i]);
                self.a[i] += lambda * (a[i] - self.a[i]);
                beyond |= self.r[i].abs() > ratio * self.a[i].abs() + floor;
            }
        }
        self.last = expect.map(|a| (a, *x_d));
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
        let lambda = 1.0 - (-core::f64::consts::TAU * 5.0 * dt).exp();
        for (delivered, flagged) in [(1.0, false), (0.9, false), (0.2, true)] {
            let mut r = Residual::<f64>::new();
            let mut v = [0.0; 4];
            let a = [2.0, -1.0, 0.5, 0.0];
            let mut any = false;
            for _ in 0..500 {
                any |= r.update(&v, Some(a), lambda, dt, 0.5, 0.05);
                for i in 0..4 {
                    v[i] += delivered * a[i] * dt;
                }
            }
            assert_eq!(any, flagged, "delivered {delivered}");
        }
    }
}
