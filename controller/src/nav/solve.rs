//! `Mc a = f` for the symmetric positive definite 4x4 `Mc`: `L D L^T` factorization
//! (unit lower `L`, diagonal `D`; Golub & Van Loan, "Matrix Computations", 4th ed.,
//! Algorithm 4.1.2), fixed loops, no panic (a non-positive pivot gives `None`). No square
//! root, four divisions: on a Cortex-M4F `libm`'s square root is a software routine, the
//! division one instruction.

use nalgebra::{Matrix4, Vector4};

use crate::real::Real;

/// `Mc^-1 f`, or `None` if `Mc` is not positive definite (or not finite).
pub fn spd4<T: Real>(m: &Matrix4<T>, f: &Vector4<T>) -> Option<Vector4<T>> {
    // `l[i][k] d[k]` kept as `ld[i][k]`: the products the next columns reuse.
    let mut l = [[T::zero(); 4]; 4];
    let mut ld = [[T::zero(); 4]; 4];
    let mut inv_d = [T::zero(); 4];
    for j in 0..4 {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= ld[j][k] * l[j][k];
        }
        if !(d > T::zero()) {
            return None;
        }
        let r = T::one() / d;
        inv_d[j] = r;
        for i in (j + 1)..4 {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= ld[i][k] * l[j][k];
            }
            ld[i][j] = s;
            l[i][j] = s * r;
        }
    }
    // L y = f, then L^T a = D^-1 y.
    let mut y = [T::zero(); 4];
    for i in 0..4 {
        let mut s = f[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s;
    }
    let mut a = [T::zero(); 4];
    for i in (0..4).rev() {
        let mut s = y[i] * inv_d[i];
        for k in (i + 1)..4 {
            s -= l[k][i] * a[k];
        }
        a[i] = s;
    }
    Some(Vector4::from(a))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn solves_an_spd_system_and_refuses_an_indefinite_one() {
        let b = Matrix4::new(
            4.0, 1.0, 0.5, 0.0, 1.0, 3.0, 0.2, 0.1, 0.5, 0.2, 2.0, 0.3, 0.0, 0.1, 0.3, 1.5,
        );
        let f = Vector4::new(1.0, -2.0, 0.5, 3.0);
        let a = spd4(&b, &f).unwrap();
        assert!((b * a - f).norm() < 1e-12);
        // Against nalgebra's Cholesky solve.
        let c = b.cholesky().unwrap().solve(&f);
        assert!((a - c).norm() < 1e-13 * c.norm());
        let mut bad = b;
        bad[(2, 2)] = -1.0;
        assert!(spd4(&bad, &f).is_none());
    }
}
