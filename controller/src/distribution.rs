//! Torque distribution: from the closed chain's generalized force `tauc` (4) to the seven
//! actuators `[tau0, tau1..tau6]` through the actuation map `tauc = B tau` (4x7).
//!
//! `tau = B^T (B B^T)^-1 tauc + (I - B^T (B B^T)^-1 B) tau_pref`: the minimum-norm solution
//! plus the projection of a preferred torque onto the null space of `B`. Null-space torques
//! move nothing; they change only the internal squeeze on the target, which is what a
//! squeeze regulator would command through `tau_pref` (zero here: minimum norm).
//!
//! Saturation scales the whole vector by one factor so that every actuator is within its
//! limit: the direction of `tauc` is kept, so a saturated step still pushes the chain the
//! commanded way, only less.

use nalgebra::{SMatrix, SVector, Vector4};

use crate::real::Real;

/// Result of the distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distributed<T: Real> {
    /// `[tau0, tau1..tau6]` (N m).
    pub torques: SVector<T, 7>,
    /// The saturation factor (1 when no actuator is at its limit).
    pub scale: T,
}

/// Distributes `tauc`; `None` when `B B^T` is singular. `tau_pref: None` is the
/// minimum-norm solution (a zero preference, without the arithmetic on zeros).
pub fn distribute<T: Real>(
    b: &SMatrix<T, 4, 7>,
    tau_c: &Vector4<T>,
    tau_pref: Option<&SVector<T, 7>>,
    limits: &[T; 7],
) -> Option<Distributed<T>> {
    // tau_pref + B^T (B B^T)^-1 (tauc - B tau_pref): the same sum, with one solve.
    let bbt = b * b.transpose();
    let chol = bbt.cholesky()?;
    let mut torques = match tau_pref {
        Some(pref) => pref + b.tr_mul(&chol.solve(&(tau_c - b * pref))),
        None => b.tr_mul(&chol.solve(tau_c)),
    };
    let mut scale = T::one();
    for (t, l) in torques.iter().zip(limits) {
        let a = t.abs();
        if a > *l {
            scale = scale.min(*l / a);
        }
    }
    torques *= scale;
    Some(Distributed { torques, scale })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn map() -> SMatrix<f64, 4, 7> {
        SMatrix::from_fn(|i, j| ((i * 7 + j) as f64 * 0.37).sin() + if i == j { 2.0 } else { 0.0 })
    }

    #[test]
    fn no_preference_is_the_minimum_norm_solution_and_a_preference_moves_only_the_null_space() {
        let b = map();
        let tau_c = Vector4::new(0.3, -0.2, 0.5, 0.1);
        let limits = [1e3; 7];
        let none = distribute(&b, &tau_c, None, &limits).unwrap();
        let zero = distribute(&b, &tau_c, Some(&SVector::zeros()), &limits).unwrap();
        assert!((none.torques - zero.torques).norm() < 1e-15);
        // Minimum norm: in the row space of B, i.e. orthogonal to every null-space vector.
        let pref = SVector::<f64, 7>::from_fn(|i, _| (i as f64 * 1.3).cos());
        let with = distribute(&b, &tau_c, Some(&pref), &limits).unwrap();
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
    }
}
