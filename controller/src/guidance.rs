//! Guidance within the actuators (**ours**; docs/CONTROLLER.md "Within the actuators"):
//! the start from where the robot is, shaped to the torque limits, and the momentum the
//! carrier's wheel must absorb.
//!
//! **Shaped start.** At enable the robot is wherever the drift since the capture left it:
//! `e0 = X - Xd`, `e0' = X' - Xd'`. The reference is the plan plus an offset that starts at
//! that error and vanishes after `T`:
//! `delta(tau) = e0 h0(s) + e0' T h1(s)`, `s = tau / T`, with the quintic Hermite bases
//! `h0 = 1 - 10 s^3 + 15 s^4 - 6 s^5` and `h1 = s - 6 s^3 + 8 s^4 - 3 s^5`: `delta` matches
//! the error and its rate at enable with zero acceleration (no step in position, rate or
//! torque), and is zero with its first two derivatives at `s = 1`.
//!
//! **Its duration.** The offset's acceleration peaks at `5.774 |e0| / T^2` (`h0''`) and
//! `3.94 |e0'| / T` (`h1''`). Through the nominal model at enable, the minimum-norm torques
//! of those two accelerations, `a_i` and `b_i` per actuator, bound the transition's torque
//! by `a_i / T^2 + b_i / T`; `T` is the shortest at which that is within `authority l_i` for
//! every actuator, and at least `start_time`. A carrier that must absorb the momentum `H`
//! through its torque needs `T >= 1.875 |H| / (authority l0)` too (a quintic transfer of
//! `H` peaks at `15/8` its mean torque).

use nalgebra::{SMatrix, Vector4};

use crate::model::{ReducedModel, RobotVector, TaskModel};
use crate::real::{c, Real};

/// Peak of `|h0''|` on `[0, 1]`: `10 / sqrt(3)`.
pub const H0_PEAK: f64 = 5.773_502_691_896_258;
/// Peak of `|h1''|` on `[0, 1]` (at `s = 0.2428`).
pub const H1_PEAK: f64 = 3.94;
/// Peak over mean of the quintic transfer's rate: `15 / 8`.
pub const TRANSFER_PEAK: f64 = 1.875;

/// The start transition: the offset at its start and its duration (0: none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape<T> {
    /// `e0` (task coordinates).
    pub e0: [T; 4],
    /// `e0'`.
    pub e0_d: [T; 4],
    /// When it started (s).
    pub start: T,
    /// `T` (s); 0: no offset.
    pub duration: T,
    /// Begun again, slower, after an actuator mismatch (a transition is slowed once).
    pub slowed: bool,
}

impl<T: Real> Shape<T> {
    /// No transition.
    pub fn none() -> Self {
        let z = [T::zero(); 4];
        Self {
            e0: z,
            e0_d: z,
            start: T::zero(),
            duration: T::zero(),
            slowed: false,
        }
    }

    /// Whether the offset is non-zero at `t`.
    pub fn active(&self, t: T) -> bool {
        self.duration > T::zero() && t - self.start < self.duration
    }

    /// `(delta, delta', delta'')` at `t`; zeros outside the transition.
    pub fn offset(&self, t: T) -> [[T; 4]; 3] {
        let z = [T::zero(); 4];
        if !self.active(t) {
            return [z; 3];
        }
        let big_t = self.duration;
        let s = ((t - self.start) / big_t).max(T::zero());
        let (s2, s3) = (s * s, s * s * s);
        let (s4, s5) = (s3 * s, s3 * s2);
        let h0 = T::one() - c::<T>(10.0) * s3 + c::<T>(15.0) * s4 - c::<T>(6.0) * s5;
        let h0_d = (-c::<T>(30.0) * s2 + c::<T>(60.0) * s3 - c::<T>(30.0) * s4) / big_t;
        let h0_dd = (-c::<T>(60.0) * s + c::<T>(180.0) * s2 - c::<T>(120.0) * s3) / (big_t * big_t);
        let h1 = (s - c::<T>(6.0) * s3 + c::<T>(8.0) * s4 - c::<T>(3.0) * s5) * big_t;
        let h1_d = T::one() - c::<T>(18.0) * s2 + c::<T>(32.0) * s3 - c::<T>(15.0) * s4;
        let h1_dd = (-c::<T>(36.0) * s + c::<T>(96.0) * s2 - c::<T>(60.0) * s3) / big_t;
        [
            core::array::from_fn(|i| self.e0[i] * h0 + self.e0_d[i] * h1),
            core::array::from_fn(|i| self.e0[i] * h0_d + self.e0_d[i] * h1_d),
            core::array::from_fn(|i| self.e0[i] * h0_dd + self.e0_d[i] * h1_dd),
        ]
    }
}

/// The angular momentum of the whole closed chain about its centre of mass (N m s), from
/// the reduced model's `Mh` (independent coordinates `qL = [x0, y0, th0, th1..th3]`):
/// `p = Mh qL'` is `[P, H0, ..]` (linear momentum, angular momentum about the carrier's
/// origin: translating or turning `x0, y0, th0` moves the whole chain rigidly), the centre
/// of mass is at `rho = [Mh[1,2], -Mh[0,2]] / Mh[0,0]` from that origin, and
/// `H = H0 - rho x P`. Torque on the carrier is the only external torque when the wheel
/// produces it: the wheel must take `-H` to bring the chain to rest.
pub fn momentum_about_com<T: Real>(reduced: &ReducedModel<T>, qd: &RobotVector<T>) -> T {
    let mh = &reduced.mh;
    let qld = crate::model::kinematics::segment::<T, 6, 9>(qd, 0);
    let p = mh * qld;
    let m = mh[(0, 0)];
    let (rx, ry) = (mh[(1, 2)] / m, -mh[(0, 2)] / m);
    p[2] - (rx * p[1] - ry * p[0])
}

/// The shortest start transition within the limits (module doc); `None` when the model
/// gives no finite answer.
#[allow(clippy::too_many_arguments)]
pub fn transition_time<T: Real>(
    reduced: &ReducedModel<T>,
    task: &TaskModel<T>,
    e0: &[T; 4],
    e0_d: &[T; 4],
    momentum: T,
    limits: &[T; 7],
    authority: T,
    shortest: T,
) -> Option<T> {
    let b: &SMatrix<T, 4, 7> = &reduced.actuation;
    let chol = (b * b.transpose()).cholesky()?;
    let jt_m = task.jacobian.transpose() * task.mass;
    let torques = |v: &[T; 4], k: f64| {
        let tau_c = jt_m * Vector4::from(*v) * c::<T>(k);
        b.tr_mul(&chol.solve(&tau_c))
    };
    let a = torques(e0, H0_PEAK);
    let bv = torques(e0_d, H1_PEAK);
    let mut t = shortest;
    for i in 0..7 {
        let cap = authority * limits[i];
        if !cap.is_finite() {
            continue;
        }
        let (ai, bi) = (a[i].abs(), bv[i].abs());
        // a / T^2 + b / T = cap: u = 1 / T = (-b + sqrt(b^2 + 4 a cap)) / (2 a); the form
        // without the cancellation: T = (b + sqrt(b^2 + 4 a cap)) / (2 cap).
        let ti = (bi + (bi * bi + c::<T>(4.0) * ai * cap).sqrt()) / (c::<T>(2.0) * cap);
        t = t.max(ti);
    }
    let cap0 = authority * limits[0];
    if cap0.is_finite() {
        t = t.max(c::<T>(TRANSFER_PEAK) * momentum.abs() / cap0);
    }
    t.is_finite().then_some(t)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::config::Config;
    use crate::model::{reduced_model, task_model};

    #[test]
    fn the_offset_starts_at_the_error_with_zero_acceleration_and_ends_at_rest() {
        let sh: Shape<f64> = Shape {
            e0: [0.1, -0.2, 0.05, 0.3],
            e0_d: [0.01, 0.02, -0.03, 0.0],
            start: 1.5,
            duration: 2.0,
            slowed: false,
        };
        let [d, dd, ddd] = sh.offset(1.5);
        for i in 0..4 {
            assert!((d[i] - sh.e0[i]).abs() < 1e-15);
            assert!((dd[i] - sh.e0_d[i]).abs() < 1e-15);
            assert!(ddd[i].abs() < 1e-15);
        }
        let end = sh.offset(3.5 - 1e-9);
        for v in end.iter().flatten() {
            assert!(f64::abs(*v) < 1e-6, "{v}");
        }
        assert_eq!(sh.offset(3.5), [[0.0; 4]; 3]);
        assert!(!Shape::<f64>::none().active(0.0));
        // Derivatives by central differences, and the peak acceleration bound.
        let h = 1e-6;
        let mut peak = 0.0f64;
        for k in 1..200 {
            let t = 1.5 + 2.0 * k as f64 / 200.0;
            let (m, p) = (sh.offset(t - h), sh.offset(t + h));
            let now = sh.offset(t);
            for i in 0..4 {
                assert!(((p[0][i] - m[0][i]) / (2.0 * h) - now[1][i]).abs() < 1e-6);
                assert!(((p[1][i] - m[1][i]) / (2.0 * h) - now[2][i]).abs() < 1e-5);
                let bound = H0_PEAK * sh.e0[i].abs() / 4.0 + H1_PEAK * sh.e0_d[i].abs() / 2.0;
                assert!(now[2][i].abs() <= bound * (1.0 + 1e-3));
                peak = peak.max(now[2][i].abs() / bound);
            }
        }
        assert!(peak > 0.7, "the bound is not loose: {peak}");
    }

    /// The paper's initial configuration, the right arm closed on the target.
    fn capture_configuration(p: &crate::model::Params<f64>) -> RobotVector<f64> {
        let d = core::f64::consts::PI / 180.0;
        let q = RobotVector::from([
            0.3,
            0.3,
            10.0 * d,
            120.0 * d,
            -60.0 * d,
            -60.0 * d,
            60.0 * d,
            60.0 * d,
            60.0 * d,
        ]);
        crate::model::close_from_left(p, &q, crate::model::Elbow::Positive)
            .unwrap()
            .0
    }

    #[test]
    fn a_rigid_translation_has_no_angular_momentum_about_the_centre_of_mass() {
        let p = Config::<f64>::paper().model;
        let q = capture_configuration(&p);
        let mut qd = RobotVector::zeros();
        qd[0] = 0.02;
        qd[1] = -0.05;
        let r = reduced_model(&p, &q, &qd).unwrap();
        assert!(momentum_about_com(&r, &qd).abs() < 1e-10);
        // A pure rotation has it: positive for a positive rate.
        let mut w = RobotVector::zeros();
        w[2] = 0.01;
        let r = reduced_model(&p, &q, &w).unwrap();
        assert!(momentum_about_com(&r, &w) > 0.0);
    }

    #[test]
    fn the_transition_is_longer_for_lower_limits_and_at_least_the_shortest() {
        let p = Config::<f64>::paper().model;
        let q = capture_configuration(&p);
        let qd = RobotVector::zeros();
        let r = reduced_model(&p, &q, &qd).unwrap();
        let t = task_model(&p, &q, &qd, &r).unwrap();
        let e0 = [0.01, 0.02, -0.01, 0.005];
        let e0_d = [0.001, 0.0, 0.002, 0.0];
        let tt = |l: f64| transition_time(&r, &t, &e0, &e0_d, 0.0, &[l; 7], 0.5, 0.2).unwrap();
        assert_eq!(
            transition_time(&r, &t, &e0, &e0_d, 0.0, &[f64::INFINITY; 7], 0.5, 0.2),
            Some(0.2)
        );
        assert!(tt(1.0) > tt(10.0) && tt(10.0) >= 0.2);
        // The momentum bound: 1.875 H / (authority l0).
        let h = transition_time(&r, &t, &[0.0; 4], &[0.0; 4], 3.0, &[2.0; 7], 0.5, 0.0);
        assert!((h.unwrap() - 1.875 * 3.0 / 1.0).abs() < 1e-12);
    }
}
