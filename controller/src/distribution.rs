//! Torque distribution: from the closed chain's generalized force `tauc` (4) to the seven
//! actuators `[tau0, tau1..tau6]` through the actuation map `tauc = B tau` (4x7), within
//! each actuator's limit `|tau_i| <= l_i`.
//!
//! **Unbounded** (every limit infinite, or the solution within them): the minimum-norm
//! solution plus the projection of a preferred torque onto the null space of `B`,
//! `tau = tau_pref + B^T (B B^T)^-1 (tauc - B tau_pref)`. Null-space torques move nothing;
//! they set only the internal loads on the target, which is what a squeeze regulator
//! commands through `tau_pref` (`None`: a zero preference, the minimum-norm solution).
//!
//! **Bounded**: the redistributed pseudo-inverse (Virnig & Bodden, AIAA 94-3646, 1994;
//! Durham, Bordignon & Beck, *Aircraft Control Allocation*, Wiley 2017, ch. 4: "cascaded
//! generalized inverse"). While some free actuator exceeds its limit, the one furthest
//! beyond (largest `|tau_i| / l_i`) is fixed at its limit and the rest solve the remaining
//! demand closest to their preference:
//! `tau = p + W B^T (B W B^T)^-1 (tauc - B p)`, `W` the diagonal 0/1 mask of the free
//! actuators, `p` the preference with the fixed ones at their limits. Seven actuators for
//! four task coordinates leave three to fix: the iteration count is at most [`MAX_FIXED`],
//! a constant (one 4x4 Cholesky factorization each), and the loop runs that many times
//! whatever the data (a pass with nothing left to fix does nothing). This is how the
//! other actuators relieve a weak joint: its torque is fixed at the limit and the rest,
//! through the closed chain, make up `tauc` where the geometry allows (`B W B^T` regular).
//!
//! **Relief of the carrier** (**ours**): the carrier's generalized force comes from its
//! own actuator alone (`B`'s first row is `[1, 0 .. 0]`: joint torques are internal and
//! cannot change the system's angular momentum), so no redistribution relieves it. When
//! the solution asks the carrier for more than its bound, the demand yields along a given
//! direction `d` first: `tauc + s d`, `s` such that the carrier's torque lands on its
//! bound. The laws pass `d = JBt^T MX e0`, the generalized force that changes the carrier's
//! attitude acceleration alone (by `s`, rad/s^2): the plug's task acceleration is still met
//! and only the attitude, whose claim (0.5 deg) has the margin, gives way. One more 4x4
//! solve with the factorization already made.
//!
//! **Last resort**: if the demand cannot be met within the limits (still beyond after
//! three fixed, or the free columns no longer span the four coordinates), the last
//! solution that meets `tauc` exactly is scaled by one factor so that every actuator is
//! within its limit: its direction is kept, so the step still pushes the chain the
//! commanded way, only less (`scale < 1`).

use nalgebra::{SMatrix, SVector, Vector4};

use crate::real::{c, Real};

/// The most actuators fixed at their limits: seven actuators less four task coordinates.
pub const MAX_FIXED: usize = 3;

/// Result of the distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distributed<T: Real> {
    /// `[tau0, tau1..tau6]` (N m), within the limits.
    pub torques: SVector<T, 7>,
    /// The factor on the demand `tauc` that was met: 1 when `B tau = tauc` (whether or
    /// not some actuator is at its limit), `< 1` when the last resort scaled it.
    pub scale: T,
    /// Actuators fixed at their limits by the redistribution (bit `i`: actuator `i`).
    pub at_limit: u8,
    /// The multiple `s` of the relief direction the demand gave up (0: none): the demand
    /// met is `scale (tauc + s d)`.
    pub relief: T,
    /// The share of the torque the demand asked of the carrier that it gives: its bound
    /// over that torque when relieved, else 1.
    pub carrier_share: T,
}

/// Whether every torque is within its bounds; false for NaN too.
fn within<T: Real>(tau: &SVector<T, 7>, lo: &[T; 7], hi: &[T; 7]) -> bool {
    (0..7).fold(true, |ok, i| ok & (tau[i] >= lo[i]) & (tau[i] <= hi[i]))
}

/// The factor that brings `tau` within its bounds (1 when it is).
fn fit<T: Real>(tau: &SVector<T, 7>, lo: &[T; 7], hi: &[T; 7]) -> T {
    let mut scale = T::one();
    for i in 0..7 {
        let r = ratio(tau[i], lo[i], hi[i]);
        if r > T::one() {
            scale = scale.min(T::one() / r);
        }
    }
    scale
}

/// How far beyond its bounds `t` is: `t / hi` or `t / lo` (1 at the bound).
fn ratio<T: Real>(t: T, lo: T, hi: T) -> T {
    // On magnitudes: a one-sided bound of zero (`lo = 0`) must give +inf, not -inf.
    if t >= T::zero() {
        t / hi.abs()
    } else {
        -t / lo.abs()
    }
}

/// Distributes `tauc` within `lo <= tau <= hi` (`lo <= 0 <= hi`, infinite: no bound; a
/// wheel near its momentum capacity has a one-sided bound); `None` when `B B^T` is
/// singular. `tau_pref: None` is the minimum-norm solution (a zero preference, without
/// the arithmetic on zeros). `relief`: the direction along which the demand yields when
/// the carrier (actuator 0) is asked beyond its bounds (`None`: it does not).
// Out of line: its passes' temporaries take stack on its own frame, not on the step's
// (docs/PERFORMANCE.md, "Stack").
#[inline(never)]
pub fn distribute<T: Real>(
    b: &SMatrix<T, 4, 7>,
    tau_c: &Vector4<T>,
    tau_pref: Option<&SVector<T, 7>>,
    lo: &[T; 7],
    hi: &[T; 7],
    relief: Option<&Vector4<T>>,
) -> Option<Distributed<T>> {
    // tau_pref + B^T (B B^T)^-1 (tauc - B tau_pref): the same sum, with one solve.
    let bbt = b * b.transpose();
    let chol = bbt.cholesky()?;
    let mut torques = match tau_pref {
        Some(pref) => pref + b.tr_mul(&chol.solve(&(tau_c - b * pref))),
        None => b.tr_mul(&chol.solve(tau_c)),
    };
    let mut tau_c = *tau_c;
    let mut relieved = T::zero();
    let mut carrier_share = T::one();
    if let Some(d) = relief {
        let t0 = torques[0];
        let bound = if t0 > hi[0] {
            Some(hi[0])
        } else if t0 < lo[0] {
            Some(lo[0])
        } else {
            None
        };
        // The solution of `tauc + s d` is the present one plus `s` times that of `d`.
        let td = bound.map(|_| b.tr_mul(&chol.solve(d)));
        if let (Some(bound), Some(td)) = (bound, td.filter(|td| td[0].abs() > c::<T>(1e-9))) {
            let s = (bound - t0) / td[0];
            let next = torques + td * s;
            if next.iter().all(|t| t.is_finite()) {
                torques = next;
                torques[0] = bound;
                tau_c += d * s;
                relieved = s;
                carrier_share = bound / t0;
            }
        }
    }
    let tau_c = &tau_c;
    let mut at_limit = 0u8;
    let mut scale = T::one();
    if !within(&torques, lo, hi) {
        // Every pass meets `tauc` exactly; the one that needs the least scaling is kept
        // (a pass with few free columns can ask far more of them than the one before).
        let mut best = (fit(&torques, lo, hi), torques, 0u8);
        let mut p = tau_pref.copied().unwrap_or_else(SVector::zeros);
        let mut free = [T::one(); 7];
        // Set when the free columns no longer span the task: stop and scale.
        let mut stuck = false;
        for _ in 0..MAX_FIXED {
            // The free actuator furthest beyond its bounds (ratio > 1), if any.
            let mut worst = (T::one(), 7usize);
            for i in 0..7 {
                let r = ratio(torques[i], lo[i], hi[i]);
                if free[i] > T::zero() && r > worst.0 {
                    worst = (r, i);
                }
            }
            let j = worst.1;
            if stuck || j == 7 {
                continue;
            }
            free[j] = T::zero();
            p[j] = if torques[j] < T::zero() { lo[j] } else { hi[j] };
            let mut bw = *b;
            for (i, w) in free.iter().enumerate() {
                bw.column_mut(i).scale_mut(*w);
            }
            let Some(chol) = (bw * bw.transpose()).cholesky() else {
                stuck = true;
                continue;
            };
            let next = p + bw.tr_mul(&chol.solve(&(tau_c - b * p)));
            if next.iter().all(|t| t.is_finite()) {
                torques = next;
                at_limit |= 1 << j;
                let f = fit(&torques, lo, hi);
                if f > best.0 {
                    best = (f, torques, at_limit);
                }
            } else {
                stuck = true;
            }
        }
        (scale, torques, at_limit) = best;
    }
    torques *= scale;
    // Rounding may leave a scaled torque an ulp beyond: never beyond a configured bound.
    for i in 0..7 {
        torques[i] = torques[i].clamp(lo[i], hi[i]);
    }
    Some(Distributed {
        torques,
        scale,
        at_limit,
        relief: relieved,
        carrier_share,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Within `+-limits`.
    fn dist<T: Real>(
        b: &SMatrix<T, 4, 7>,
        tau_c: &Vector4<T>,
        pref: Option<&SVector<T, 7>>,
        limits: &[T; 7],
    ) -> Option<Distributed<T>> {
        distribute(b, tau_c, pref, &limits.map(|l| -l), limits, None)
    }

    fn map() -> SMatrix<f64, 4, 7> {
        SMatrix::from_fn(|i, j| ((i * 7 + j) as f64 * 0.37).sin() + if i == j { 2.0 } else { 0.0 })
    }

    #[test]
    fn no_preference_is_the_minimum_norm_solution_and_a_preference_moves_only_the_null_space() {
        let b = map();
        let tau_c = Vector4::new(0.3, -0.2, 0.5, 0.1);
        let limits = [1e3; 7];
        let none = dist(&b, &tau_c, None, &limits).unwrap();
        let zero = dist(&b, &tau_c, Some(&SVector::zeros()), &limits).unwrap();
        assert!((none.torques - zero.torques).norm() < 1e-15);
        // Minimum norm: in the row space of B, i.e. orthogonal to every null-space vector.
        let pref = SVector::<f64, 7>::from_fn(|i, _| (i as f64 * 1.3).cos());
        let with = dist(&b, &tau_c, Some(&pref), &limits).unwrap();
        assert!((b * none.torques - tau_c).norm() < 1e-12);
        assert!((b * with.torques - tau_c).norm() < 1e-12);
        let null_part = with.torques - none.torques;
        assert!((b * null_part).norm() < 1e-12);
        assert!(
            null_part.norm() > 1e-3,
            "the preference must change the torques"
        );
        assert!(none.torques.dot(&null_part).abs() < 1e-12);
        assert_eq!((none.scale, with.scale), (1.0, 1.0));
        assert_eq!((none.at_limit, with.at_limit), (0, 0));
    }

    #[test]
    fn a_weak_actuator_is_relieved_by_the_others_and_the_demand_is_still_met() {
        let b = map();
        let tau_c = Vector4::new(3.0, -2.0, 5.0, 1.0);
        let free = dist(&b, &tau_c, None, &[f64::INFINITY; 7]).unwrap();
        // Limit actuator 0 to a third of what the minimum-norm solution asks of it.
        let mut limits = [1e3; 7];
        limits[0] = free.torques[0].abs() / 3.0;
        let d = dist(&b, &tau_c, None, &limits).unwrap();
        assert_eq!(d.scale, 1.0);
        assert_eq!(d.at_limit, 1);
        assert!((d.torques[0].abs() - limits[0]).abs() < 1e-12);
        assert!((b * d.torques - tau_c).norm() < 1e-10);
        // Uniform scaling would have met only a third of the demand.
        for (t, l) in d.torques.iter().zip(&limits) {
            assert!(t.abs() <= *l);
        }
    }

    #[test]
    fn the_preference_is_honoured_among_the_free_actuators() {
        let b = map();
        let tau_c = Vector4::new(3.0, -2.0, 5.0, 1.0);
        let free = dist(&b, &tau_c, None, &[f64::INFINITY; 7]).unwrap();
        let mut limits = [1e3; 7];
        limits[0] = free.torques[0].abs() / 3.0;
        let pref = SVector::<f64, 7>::from_fn(|i, _| (i as f64 * 0.9).sin());
        let d = dist(&b, &tau_c, Some(&pref), &limits).unwrap();
        assert!((b * d.torques - tau_c).norm() < 1e-10);
        // Among the solutions with tau0 at its limit, the one closest to the preference:
        // its deviation from the preference is in the row space of the free columns.
        let mut bw = b;
        bw.column_mut(0).fill(0.0);
        let dev = d.torques - pref;
        let mut dev_free = dev;
        dev_free[0] = 0.0;
        let proj = bw.transpose()
            * (bw * bw.transpose())
                .cholesky()
                .unwrap()
                .solve(&(bw * dev_free));
        assert!(
            (proj - dev_free).norm() < 1e-9,
            "{}",
            (proj - dev_free).norm()
        );
    }

    #[test]
    fn an_impossible_demand_is_scaled_within_every_limit_and_keeps_its_direction() {
        let b = map();
        let tau_c = Vector4::new(30.0, -20.0, 50.0, 10.0);
        let limits = [1.0; 7];
        let d = dist(&b, &tau_c, None, &limits).unwrap();
        assert!(d.scale < 1.0);
        for t in d.torques.iter() {
            assert!(t.abs() <= 1.0 + 1e-12, "{t}");
        }
        let got = b * d.torques;
        let cos = got.dot(&tau_c) / (got.norm() * tau_c.norm());
        assert!((cos - 1.0).abs() < 1e-9, "direction kept: cos = {cos}");
        assert!((got - tau_c * d.scale).norm() < 1e-9);
    }

    #[test]
    fn a_one_sided_bound_holds_the_other_way_free() {
        let b = map();
        let tau_c = Vector4::new(3.0, -2.0, 5.0, 1.0);
        let free = dist(&b, &tau_c, None, &[f64::INFINITY; 7]).unwrap();
        let s = free.torques[0].signum();
        // The wheel full in the direction tau0 pushes: that side bound to 0.
        let (mut lo, mut hi) = ([-1e3; 7], [1e3; 7]);
        if s > 0.0 {
            hi[0] = 0.0;
        } else {
            lo[0] = 0.0;
        }
        let d = distribute(&b, &tau_c, None, &lo, &hi, None).unwrap();
        assert_eq!(d.torques[0], 0.0);
        assert!((b * d.torques - tau_c).norm() < 1e-10);
        // The demand reversed: tau0 is free to unload the wheel.
        let r = distribute(&b, &(-tau_c), None, &lo, &hi, None).unwrap();
        assert_eq!(r.at_limit, 0);
        assert!((r.torques + free.torques).norm() < 1e-12);
    }

    #[test]
    fn bounded_for_any_demand_in_f32_too() {
        let b: SMatrix<f32, 4, 7> = map().cast();
        let limits = [10.0f32, 50.0, 50.0, 50.0, 50.0, 50.0, 50.0];
        for k in 0..200 {
            let s = (k as f32) * 0.731;
            let tau_c = Vector4::new(s.sin(), s.cos(), (2.0 * s).sin(), (3.0 * s).cos())
                * (10f32).powi(k % 5);
            let d = dist(&b, &tau_c, None, &limits).unwrap();
            for (t, l) in d.torques.iter().zip(&limits) {
                assert!(t.abs() <= *l * (1.0 + 1e-6), "{k}: {t} > {l}");
            }
            if d.scale == 1.0 {
                assert!((b * d.torques - tau_c).norm() <= 1e-4 * tau_c.norm().max(1.0));
            }
        }
    }
}
