//! RBF network compensating the model error (paper Eqs. 33-34).
//!
//! Input `y = [e, e', Xd, Xd', Xd'']` (20 entries); `p = 9` Gaussian neurons
//! `phi_j = exp(-|y - c_j 1|^2 / (2 b^2))` with scalar centre values `c_j` (each centre is
//! `c_j` in every input); one weight vector `W_i` (9) per task component. Output
//! `rho_i = W_i . phi`; update `W_i' = Gamma_i (S_i phi - beta_i W_i)` (Eq. 34, with the
//! paper's `Lambda_i` called `Gamma_i` here to keep it apart from the surface slope),
//! discretized semi-implicitly so the leak is stable for any step.

use crate::config::RbfConfig;
use crate::real::{c, Real};

/// Number of neurons.
pub const NEURONS: usize = 9;
/// Input dimension.
pub const INPUTS: usize = 20;

/// Network weights `W` (one row of 9 per task component).
pub type Weights<T> = [[T; NEURONS]; 4];

/// Activations `phi(y)`.
pub fn activations<T: Real>(cfg: &RbfConfig<T>, y: &[T; INPUTS]) -> [T; NEURONS] {
    // |y - c 1|^2 = |y|^2 - 2 c sum(y) + n c^2: one pass over y for all neurons.
    let (mut sum, mut sq) = (T::zero(), T::zero());
    for v in y {
        sum += *v;
        sq += *v * *v;
    }
    let n = c::<T>(INPUTS as f64);
    let scale = -T::one() / (c::<T>(2.0) * cfg.width * cfg.width);
    cfg.centres.map(|cj| {
        let d2 = (sq - c::<T>(2.0) * cj * sum + n * cj * cj).max(T::zero());
        (d2 * scale).exp()
    })
}

/// Network output `rho_i = W_i . phi`.
pub fn output<T: Real>(w: &Weights<T>, phi: &[T; NEURONS]) -> [T; 4] {
    w.map(|wi| {
        wi.iter()
            .zip(phi)
            .fold(T::zero(), |acc, (a, b)| acc + *a * *b)
    })
}

/// One update step of the weights over `dt`.
pub fn update<T: Real>(
    cfg: &RbfConfig<T>,
    w: &mut Weights<T>,
    phi: &[T; NEURONS],
    s: &[T; 4],
    dt: T,
) {
    for i in 0..4 {
        let g = cfg.rate[i] * dt;
        let shrink = T::one() / (T::one() + g * cfg.leak[i]);
        for j in 0..NEURONS {
            w[i][j] = (w[i][j] + g * s[i] * phi[j]) * shrink;
        }
    }
}

/// Frobenius norm `|W|`.
pub fn norm<T: Real>(w: &Weights<T>) -> T {
    w.iter()
        .flatten()
        .fold(T::zero(), |acc, v| acc + *v * *v)
        .sqrt()
}
