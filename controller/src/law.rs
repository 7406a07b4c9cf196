//! Inner-loop control laws: small pure functions from errors to task-space commands.

use crate::config::{PdConfig, PpcConfig};
use crate::funnel::{Performance, Transformed};
use crate::real::Real;

/// PPC sliding-mode law (paper Eq. 33): the commanded error acceleration
///
/// `e''* = e' mu'/mu + e mu''/mu - e mu'^2/mu^2 - (1/xi) ((slope xi + xi') (e' - e mu'/mu) + K S + rho)`
///
/// which makes `S' = -K S - rho + (model error)`; `rho = W^T phi` is the RBF estimate of
/// that model error as it enters `S'` (the sign that makes Eqs. 35-37 hold with the update
/// law of Eq. 34; derivation in docs/CONTROLLER.md). The task command is then
/// `tauX = MX^ (Xc'' + e''*) + CX^ X'`.
pub fn ppc_error_acceleration<T: Real>(
    cfg: &PpcConfig<T>,
    perf: &Performance<T>,
    tr: &[Transformed<T>; 4],
    e: &[T; 4],
    e_d: &[T; 4],
    rho: &[T; 4],
) -> [T; 4] {
    // mu'/mu and mu''/mu once (a divide costs 14 multiplies on the M4F).
    let inv_mu = T::one() / perf.mu;
    let (g1, g2) = (perf.mu_d * inv_mu, perf.mu_dd * inv_mu);
    core::array::from_fn(|i| {
        let t = &tr[i];
        let feed = e_d[i] * g1 + e[i] * g2 - e[i] * g1 * g1;
        feed - ((cfg.slope[i] * t.xi + t.xi_d) * t.r + cfg.k[i] * t.s + rho[i]) / t.xi
    })
}

/// Task-space PD baseline: `tauX = -Kp e - Kd e'` (no model, no feedforward).
pub fn pd_force<T: Real>(cfg: &PdConfig<T>, e: &[T; 4], e_d: &[T; 4]) -> [T; 4] {
    core::array::from_fn(|i| -cfg.kp[i] * e[i] - cfg.kd[i] * e_d[i])
}
