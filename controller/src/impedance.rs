//! Impedance outer loop (paper Eq. 16, notes Section 6): an admittance filter turns the
//! planned `Xd` into the compliant reference `Xc` from the force error,
//! `MBt (Xc'' - Xd'') + BBt (Xc' - Xd') + KBt (Xc - Xd) = Fe - Fd`.
//!
//! The filter state is the deviation `eps = Xc - Xd`, integrated by backward Euler, which
//! is stable for any gains and step (its fast pole is near -146 1/s with the paper's
//! values).

use crate::config::ImpedanceConfig;
use crate::real::Real;

/// Deviation of the compliant reference from the plan, `eps = Xc - Xd` and `eps'`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Admittance<T> {
    /// `Xc - Xd`.
    pub eps: [T; 4],
    /// `Xc' - Xd'`.
    pub eps_d: [T; 4],
    /// `Xc'' - Xd''` at the last update.
    pub eps_dd: [T; 4],
}

impl<T: Real> Admittance<T> {
    /// At rest: `Xc = Xd`.
    pub fn rest() -> Self {
        Self {
            eps: [T::zero(); 4],
            eps_d: [T::zero(); 4],
            eps_dd: [T::zero(); 4],
        }
    }

    /// Advances the filter by `dt` under the force error `u = Fe - Fd`.
    pub fn update(&mut self, cfg: &ImpedanceConfig<T>, u: &[T; 4], dt: T) {
        for i in 0..4 {
            let (m, b, k) = (cfg.mass[i], cfg.damping[i], cfg.stiffness[i]);
            let v = (self.eps_d[i] + dt * (u[i] - k * self.eps[i]) / m)
                / (T::one() + dt * b / m + dt * dt * k / m);
            self.eps[i] += dt * v;
            self.eps_d[i] = v;
            self.eps_dd[i] = (u[i] - b * v - k * self.eps[i]) / m;
        }
    }
}
