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
