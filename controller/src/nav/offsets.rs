//! Encoder offsets from the closed chain (and the docking camera where it is flown): a
//! six-state Kalman filter on the constant offsets `d` of `th1..th6`, one scalar
//! measurement row per control step (bounded cost: one 6x6 rank-one update).
//!
//! **The closure.** Both grippers hold one rigid target, so the right gripper's pose
//! computed from the right encoders must equal the target's grip pose computed from the
//! left ones: three residuals `r(th^) = C (d - d^)` to first order, `th^ = z - d^`,
//! `C = dr/dth` (3x6, in the carrier frame). At one configuration `C` has rank 3: three
//! combinations of the six offsets are seen (the sum of the left minus the sum of the
//! right angles, and two position combinations). As the arms move through the docking
//! motion `C` turns with the levers and the rest become observable
//! (docs/CONTROLLER.md, "Observability"; `tests/navigation.rs`).
//!
//! **The camera.** The plug's pose in the carrier frame, `y = X(th) + n`:
//! `X(th^) - y = J (d - d^)`, `J = dX/dth_left` (3x3): the left offsets directly.
//!
//! Every row `h`, innovation `nu = h (d - d^) + noise (r)`: `s = h P h^T + r`; refused
//! beyond `gate^2 s`; else `K = P h^T / s`, `d^ += K nu`, `P -= K (P h^T)^T`.

use crate::real::{c, Real};

/// Number of estimated offsets (`th1..th6`).
pub const N: usize = 6;

/// The offsets' estimate and covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Offsets<T> {
    /// `d^` (rad).
    pub d: [T; N],
    /// `P` (rad^2), full symmetric storage.
    pub p: [[T; N]; N],
}

/// What one row did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowUpdate {
    /// Used.
    Accepted,
    /// Refused by the gate.
    Gated,
}

impl<T: Real> Offsets<T> {
    /// Zero estimate, prior standard deviation `sigma` on each offset.
    pub fn new(sigma: T) -> Self {
        let z = T::zero();
        let mut p = [[z; N]; N];
        for (i, row) in p.iter_mut().enumerate() {
            if let Some(x) = row.get_mut(i) {
                *x = sigma * sigma;
            }
        }
        Self { d: [z; N], p }
    }

    /// Random-walk process noise `q` (rad^2 per step) on each offset: keeps the filter
    /// from becoming overconfident on correlated residuals.
    pub fn propagate(&mut self, q: T) {
        for (i, row) in self.p.iter_mut().enumerate() {
            if let Some(x) = row.get_mut(i) {
                *x += q;
            }
        }
    }

    /// One scalar measurement row: `nu = h (d - d^) + noise`, noise variance `r`.
    pub fn update(&mut self, h: &[T; N], nu: T, r: T, gate: T) -> RowUpdate {
        let ph: [T; N] = core::array::from_fn(|i| {
            self.p[i]
                .iter()
                .zip(h)
                .fold(T::zero(), |acc, (p, h)| acc + *p * *h)
        });
        let s = ph.iter().zip(h).fold(r, |acc, (p, h)| acc + *p * *h);
        if !(nu * nu <= gate * gate * s) {
            return RowUpdate::Gated;
        }
        let k: [T; N] = core::array::from_fn(|i| ph[i] / s);
        for i in 0..N {
            self.d[i] += k[i] * nu;
            for j in 0..N {
                self.p[i][j] -= k[i] * ph[j];
            }
        }
        let tiny = c::<T>(1e-30);
        for i in 0..N {
            self.p[i][i] = self.p[i][i].max(tiny);
        }
        RowUpdate::Accepted
    }

    /// Standard deviation of each offset (rad).
    pub fn std(&self) -> [T; N] {
        core::array::from_fn(|i| self.p[i][i].max(T::zero()).sqrt())
    }
}
