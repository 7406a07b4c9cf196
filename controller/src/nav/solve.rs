//! `Mc a = f` for the symmetric positive definite 4x4 `Mc`: Cholesky, fixed loops, no
//! panic (a non-positive pivot gives `None`).

use nalgebra::{Matrix4, Vector4};

use crate::real::Real;

/// `Mc^-1 f`, or `None` if `Mc` is not positive definite (or not finite).
pub fn spd4<T: Real>(m: &Matrix4<T>, f: &Vector4<T>) -> Option<Vector4<T>> {
    let mut l = [[T::zero(); 4]; 4];
    for j in 0..4 {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > T::zero()) {
            return None;
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in (j + 1)..4 {
            let mut s = m[(i, j)];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / djj;
        }
    }
    // L y = f, then L^T a = y.
    let mut y = [T::zero(); 4];
    for i in 0..4 {
        let mut s = f[i];
        for k in 0..i {
            s -= l[i][k] * y[k];
        }
        y[i] = s / l[i][i];
    }
    let mut a = [T::zero(); 4];
    for i in (0..4).rev() {
        let mut s = y[i];
        for k in (i + 1)..4 {
            s -= l[k][i] * a[k];
        }
        a[i] = s / l[i][i];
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
        let mut bad = b;
        bad[(2, 2)] = -1.0;
        assert!(spd4(&bad, &f).is_none());
    }
}
