//! Prescribed performance (paper Eqs. 20-30, notes Section 6).
//!
//! The performance function `mu(t) = (mu0 - muinf) exp(-alpha t) + muinf` bounds each task
//! error `-kappa_lo mu < e_i < kappa_hi mu`. With `nu = e / mu`, the transformed error
//! `e_delta = 1/2 ln((kappa_lo + nu) / (kappa_hi - nu))` (Eq. 25; `atanh(nu)` for symmetric
//! bounds) is unbounded as `nu` reaches a bound, so keeping `e_delta` finite keeps the
//! error inside the funnel. `e_delta' = xi (e' - e mu'/mu)` with
//! `xi = (1 / 2 mu) (1 / (kappa_lo + nu) + 1 / (kappa_hi - nu))`, and the sliding surface is
//! `S = slope e_delta + e_delta'` (Eq. 28).
//!
//! At or beyond the edge the transformation is evaluated at `nu` clamped to `edge` times the
//! bound: finite, and flagged by the caller.
//!
//! **Gain hold (ours, docs/CONTROLLER.md "Measurement noise").** Beyond `gain_edge` of the
//! bound, `e_delta(nu)` is continued by its tangent at `gain_edge` (C1), so the
//! transformation's gain `d e_delta / d nu` never exceeds its value there and its curvature
//! (the `xi'` term that squares the rate noise) is zero: a noisy measurement near the edge
//! cannot command unbounded torques.

use crate::config::FunnelConfig;
use crate::real::{c, Real};

/// `mu` and its first two time derivatives at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Performance<T> {
    /// `mu(t)`.
    pub mu: T,
    /// `mu'(t)`.
    pub mu_d: T,
    /// `mu''(t)`.
    pub mu_dd: T,
}

/// `mu`, `mu'`, `mu''` at time `t` since enable, with initial value `mu0`.
pub fn performance<T: Real>(cfg: &FunnelConfig<T>, mu0: T, t: T) -> Performance<T> {
    let span = mu0 - cfg.mu_inf;
    let decay = (-cfg.alpha * t.max(T::zero())).exp();
    Performance {
        mu: span * decay + cfg.mu_inf,
        mu_d: -cfg.alpha * span * decay,
        mu_dd: cfg.alpha * cfg.alpha * span * decay,
    }
}

/// The transformed error of one task component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transformed<T> {
    /// `nu = e / mu` before clamping.
    pub nu: T,
    /// `e_delta`.
    pub e_delta: T,
    /// `e_delta'`.
    pub e_delta_d: T,
    /// `xi`.
    pub xi: T,
    /// `xi'`.
    pub xi_d: T,
    /// `S = slope e_delta + e_delta'`.
    pub s: T,
    /// `e' - e mu'/mu` (appears throughout Eq. 33).
    pub r: T,
    /// Fraction of the funnel half-width left towards the nearer bound (1 at the centre,
    /// 0 at the bound, negative outside).
    pub margin: T,
    /// The transformation was evaluated at the clamp.
    pub clamped: bool,
}

/// Transforms one error component `(e, e')` with bounds `(kappa_lo, kappa_hi)`.
#[allow(clippy::too_many_arguments)]
pub fn transform<T: Real>(
    perf: &Performance<T>,
    kappa_lo: T,
    kappa_hi: T,
    edge: T,
    gain_edge: T,
    slope: T,
    e: T,
    e_d: T,
) -> Transformed<T> {
    // Reciprocals once: a divide is 14 cycles on the M4F's FPU, a multiply 1.
    let half = c::<T>(0.5);
    let mu = perf.mu;
    let inv_mu = T::one() / mu;
    let nu = e * inv_mu;
    // The nearer bound is the one on the error's side (`kappa > 0`: for `nu >= 0`,
    // `(kappa_hi - nu) / kappa_hi <= 1 <= (kappa_lo + nu) / kappa_lo` also in rounded
    // arithmetic), so one divide gives the minimum of the two; NaN takes the second.
    let (room, kappa) = if nu >= T::zero() {
        (kappa_hi - nu, kappa_hi)
    } else {
        (kappa_lo + nu, kappa_lo)
    };
    let margin = room / kappa;
    let (lo, hi) = (-kappa_lo * edge, kappa_hi * edge);
    // `!(nu >= lo)` also catches NaN, which is then clamped too.
    let clamped = !(nu >= lo && nu <= hi);
    let nu_c = if nu > hi {
        hi
    } else if nu >= lo {
        nu
    } else {
        lo
    };
    let mu_d_mu = perf.mu_d * inv_mu;
    let r = e_d - e * mu_d_mu;
    let half_mu = half * inv_mu;
    let (glo, ghi) = (-kappa_lo * gain_edge, kappa_hi * gain_edge);
    // NaN compares false: it takes the clamped branch below.
    let held = gain_edge < edge && (nu > ghi || nu < glo);
    let (e_delta, xi, xi_d) = if held {
        // Tangent continuation from nu_g: e_delta = psi(nu_g) + psi'(nu_g) (nu - nu_g),
        // xi = psi'(nu_g) / mu, and xi' = -(mu'/mu) xi (psi'' = 0 here).
        let nu_g = if nu > ghi { ghi } else { glo };
        let a = kappa_lo + nu_g;
        let b = kappa_hi - nu_g;
        let gain = half * (T::one() / a + T::one() / b);
        let xi = gain * inv_mu;
        (half * (a / b).ln() + gain * (nu - nu_g), xi, -mu_d_mu * xi)
    } else {
        let a = kappa_lo + nu_c;
        let b = kappa_hi - nu_c;
        let (inv_a, inv_b) = (T::one() / a, T::one() / b);
        let xi = half_mu * (inv_a + inv_b);
        let nu_d = r * inv_mu;
        (
            half * (a * inv_b).ln(),
            xi,
            -mu_d_mu * xi + half_mu * (inv_b * inv_b - inv_a * inv_a) * nu_d,
        )
    };
    let e_delta_d = xi * r;
    Transformed {
        nu,
        e_delta,
        e_delta_d,
        xi,
        xi_d,
        s: slope * e_delta + e_delta_d,
        r,
        margin,
        clamped,
    }
}

/// The `mu0` to use at enable: the configured one, or, with the `Widen` policy and an
/// initial error outside `edge` of the funnel, one that places the largest initial error
/// at `1 / widen_factor` of it. Returns `(mu0, widened)`.
pub fn initial_mu0<T: Real>(cfg: &FunnelConfig<T>, e: &[T; 4]) -> (T, bool) {
    let mut need = T::zero();
    for i in 0..4 {
        let bound = if e[i] >= T::zero() {
            cfg.kappa_hi[i]
        } else {
            cfg.kappa_lo[i]
        };
        need = need.max(e[i].abs() / bound);
    }
    match cfg.initial_policy {
        crate::config::InitialFunnelPolicy::Widen
            if need.is_finite() && need >= cfg.mu0 * cfg.edge =>
        {
            (need * cfg.widen_factor, true)
        }
        _ => (cfg.mu0, false),
    }
}
