//! The lock metric: the linear algebra of the constrained dynamics at one configuration.
//!
//! `Mz = diag(M(q), mt, mt, It)` over `z = [q, qt]` and the lock Jacobian `A = [A_q, A_t]`
//! (6x12). The KKT system `[Mz -A^T; A 0] [z''; lambda] = [Q - hz; -A' z']` is solved by
//! the range-space method: `z'' = Mz^-1 (Q - hz + A^T lambda)` with
//! `S lambda = -A' z' - A Mz^-1 (Q - hz)`, `S = A Mz^-1 A^T` (SPD while the six locks are
//! independent). The same factors give the mass-weighted projections onto the lock
//! manifold. Everything here depends on the configuration only, so one factorization
//! serves every solve at that configuration.
//!
//! `M(q)` is factored in its arms' block structure. Ordered (left joints, right joints,
//! carrier `x0, y0, th0`), `M = [[M_LL, 0, M_Lc], [0, M_RR, M_Rc], [M_cL, M_cR, M_cc]]`:
//! the two arms do not couple, so the Cholesky factor has no fill-in,
//!
//! ```text
//! L = [[L_L, 0, 0], [0, L_R, 0], [X_L, X_R, L_c]],   M_LL = L_L L_L^T,  X_L = M_cL L_L^-T,
//! M_cc - X_L X_L^T - X_R X_R^T = L_c L_c^T          (and the same for R),
//! ```
//!
//! three 3x3 factorizations instead of one 9x9 (the tests check it against nalgebra's
//! dense Cholesky and the KKT system against an 18x18 LU solve).

use controller::model::dynamics::RobotMatrix;
use controller::model::{Params, RobotVector};
use nalgebra::{Cholesky, Const, Matrix3, SMatrix, Vector3};

use super::PlantError;
use controller::model::closure::{ChainVector, LockVector};

/// Coordinates of the blocks in `q`: left joints, right joints, carrier.
const BLOCKS: [usize; 3] = [3, 6, 0];

/// 3x3 block `(i, j)` of a 9x9 matrix in the block order.
fn block(m: &RobotMatrix<f64>, i: usize, j: usize) -> Matrix3<f64> {
    m.fixed_view::<3, 3>(BLOCKS[i], BLOCKS[j]).into_owned()
}

/// Lower Cholesky factor of a 3x3 SPD matrix.
fn chol3(m: Matrix3<f64>) -> Result<Matrix3<f64>, PlantError> {
    Ok(m.cholesky().ok_or(PlantError::Singular)?.unpack())
}

/// `L^-1 b` for a lower-triangular 3x3 `L` with a positive diagonal.
fn lower_solve<const C: usize>(l: &Matrix3<f64>, mut b: SMatrix<f64, 3, C>) -> SMatrix<f64, 3, C> {
    l.solve_lower_triangular_unchecked_mut(&mut b);
    b
}

/// `L^-T b`.
fn upper_solve<const C: usize>(l: &Matrix3<f64>, mut b: SMatrix<f64, 3, C>) -> SMatrix<f64, 3, C> {
    l.tr_solve_lower_triangular_unchecked_mut(&mut b);
    b
}

/// The Cholesky factor of `M(q)` in the arms' block structure (module docs).
#[derive(Clone, Copy, Debug)]
pub(super) struct ArmCholesky {
    /// `L_L`, `L_R`.
    arm: [Matrix3<f64>; 2],
    /// `X_L`, `X_R`.
    coupling: [Matrix3<f64>; 2],
    /// `L_c`.
    carrier: Matrix3<f64>,
}

impl ArmCholesky {
    /// Factors `M`; its left-right block must be zero (the free-floating model's is, by
    /// construction: an arm's bodies depend on the carrier and that arm only).
    pub(super) fn new(m: &RobotMatrix<f64>) -> Result<Self, PlantError> {
        let arm = [chol3(block(m, 0, 0))?, chol3(block(m, 1, 1))?];
        // X^T = L_arm^-1 M_arm,c.
        let coupling_of = |i: usize| lower_solve(&arm[i], block(m, i, 2)).transpose();
        let coupling = [coupling_of(0), coupling_of(1)];
        let schur = block(m, 2, 2)
            - coupling[0] * coupling[0].transpose()
            - coupling[1] * coupling[1].transpose();
        Ok(Self {
            arm,
            coupling,
            carrier: chol3(schur)?,
        })
    }

    /// `y = L^-1 b`, `b` in block order (rows 0-2 left, 3-5 right, 6-8 carrier).
    pub(super) fn forward(&self, b: &RobotVector<f64>) -> RobotVector<f64> {
        let part = |i: usize| b.fixed_rows::<3>(3 * i).into_owned();
        let yl = lower_solve(&self.arm[0], part(0));
        let yr = lower_solve(&self.arm[1], part(1));
        let yc = lower_solve(
            &self.carrier,
            part(2) - self.coupling[0] * yl - self.coupling[1] * yr,
        );
        stack(&yl, &yr, &yc)
    }

    /// `x = L^-T y` (block order in and out).
    pub(super) fn backward(&self, y: &RobotVector<f64>) -> RobotVector<f64> {
        let part = |i: usize| y.fixed_rows::<3>(3 * i).into_owned();
        let xc = upper_solve(&self.carrier, part(2));
        let xl = upper_solve(&self.arm[0], part(0) - self.coupling[0].transpose() * xc);
        let xr = upper_solve(&self.arm[1], part(1) - self.coupling[1].transpose() * xc);
        stack(&xl, &xr, &xc)
    }
}

/// Three 3-vectors stacked.
fn stack(a: &Vector3<f64>, b: &Vector3<f64>, c: &Vector3<f64>) -> RobotVector<f64> {
    RobotVector::from_fn(|i, _| [a, b, c][i / 3][i % 3])
}

/// `q`-indexed `b` in block order.
fn to_blocks(b: &RobotVector<f64>) -> RobotVector<f64> {
    RobotVector::from_fn(|i, _| b[BLOCKS[i / 3] + i % 3])
}

/// Rows in block order back to `q` order.
fn from_blocks(b: &RobotVector<f64>) -> RobotVector<f64> {
    let mut out = RobotVector::zeros();
    for i in 0..9 {
        out[BLOCKS[i / 3] + i % 3] = b[i];
    }
    out
}

/// The factors of the constrained system at one configuration (module docs).
///
/// `A_q` has the arms' block structure too: the left lock's rows do not involve the right
/// joints and vice versa. So `W = L^-1 A_q^T` has, per lock `s` (left, right), one arm
/// block `W_s = L_s^-1 A_s,arm^T` and one carrier block `V_s = L_c^-1 (A_s,c^T - X_s W_s)`,
/// and `S = W^T W + A_t Dt^-1 A_t^T` with `(W^T W)_st = V_s^T V_t` (+ `W_s^T W_s` when
/// `s = t`).
#[derive(Clone, Debug)]
pub(super) struct LockMetric {
    robot: ArmCholesky,
    /// `1/mt, 1/mt, 1/It`.
    target_inv: Vector3<f64>,
    /// `A_t`, the target's columns of `A = [A_q, A_t]`.
    a_t: SMatrix<f64, 6, 3>,
    /// `W_L`, `W_R`.
    w_arm: [Matrix3<f64>; 2],
    /// `V_L`, `V_R`.
    w_carrier: [Matrix3<f64>; 2],
    /// `S`, factored.
    s: Cholesky<f64, Const<6>>,
}

impl LockMetric {
    pub(super) fn new(
        p: &Params<f64>,
        mass: &RobotMatrix<f64>,
        a: &SMatrix<f64, 6, 12>,
    ) -> Result<Self, PlantError> {
        let robot = ArmCholesky::new(mass)?;
        let target_inv = Vector3::new(
            1.0 / p.target_mass,
            1.0 / p.target_mass,
            1.0 / p.target_inertia,
        );
        // Lock s's rows 3s..3s+3; its arm's joints are columns BLOCKS[s].
        // (Closures called twice rather than `[0, 1].map`, which moves the matrices through
        // a drain buffer.)
        let w_arm_of = |s: usize| {
            let arm_t = a.fixed_view::<3, 3>(3 * s, BLOCKS[s]).transpose();
            lower_solve(&robot.arm[s], arm_t)
        };
        let w_arm = [w_arm_of(0), w_arm_of(1)];
        let w_carrier_of = |s: usize| {
            let carrier_t = a.fixed_view::<3, 3>(3 * s, BLOCKS[2]).transpose();
            lower_solve(&robot.carrier, carrier_t - robot.coupling[s] * w_arm[s])
        };
        let w_carrier = [w_carrier_of(0), w_carrier_of(1)];
        let a_t = a.fixed_view::<6, 3>(0, 9).into_owned();
        let mut s = a_t * Matrix3::from_diagonal(&target_inv) * a_t.transpose();
        for i in 0..2 {
            for j in 0..2 {
                let mut block = w_carrier[i].tr_mul(&w_carrier[j]);
                if i == j {
                    block += w_arm[i].tr_mul(&w_arm[i]);
                }
                let mut view = s.fixed_view_mut::<3, 3>(3 * i, 3 * j);
                view += block;
            }
        }
        Ok(Self {
            robot,
            target_inv,
            a_t,
            w_arm,
            w_carrier,
            s: s.cholesky().ok_or(PlantError::Singular)?,
        })
    }

    /// `S^-1 r`.
    pub(super) fn s_solve(&self, r: &LockVector<f64>) -> LockVector<f64> {
        self.s.solve(r)
    }

    /// `Mz^-1 r`.
    pub(super) fn mass_solve(&self, r: &ChainVector<f64>) -> ChainVector<f64> {
        let q: RobotVector<f64> = r.fixed_rows::<9>(0).into_owned();
        let robot = self.robot.backward(&self.robot.forward(&to_blocks(&q)));
        self.chain(&from_blocks(&robot), &r.fixed_rows::<3>(9).into_owned())
    }

    /// `Mz^-1 A^T mu` (the robot part is `L^-T W mu`).
    pub(super) fn minv_at(&self, mu: &LockVector<f64>) -> ChainVector<f64> {
        let (ml, mr) = (mu.fixed_rows::<3>(0), mu.fixed_rows::<3>(3));
        let w_mu = stack(
            &(self.w_arm[0] * ml),
            &(self.w_arm[1] * mr),
            &(self.w_carrier[0] * ml + self.w_carrier[1] * mr),
        );
        let robot = self.robot.backward(&w_mu);
        let target = self.a_t.tr_mul(mu);
        self.chain(&from_blocks(&robot), &target)
    }

    /// `[robot, diag(mt, mt, It)^-1 target]`.
    fn chain(&self, robot: &RobotVector<f64>, target: &Vector3<f64>) -> ChainVector<f64> {
        let mut x = ChainVector::zeros();
        x.fixed_rows_mut::<9>(0).copy_from(robot);
        x.fixed_rows_mut::<3>(9)
            .copy_from(&target.component_mul(&self.target_inv));
        x
    }

    /// `(Mz^-1 A^T S^-1 r, S^-1 r)`: the mass-weighted minimal correction that removes
    /// the constraint-space quantity `r` (a position residual or a velocity `A z'`).
    pub(super) fn correction(&self, r: &LockVector<f64>) -> (ChainVector<f64>, LockVector<f64>) {
        let mu = self.s_solve(r);
        (self.minv_at(&mu), mu)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::plant::{default_target_velocity, paper_capture_configuration, Plant, PlantConfig};
    use controller::model::closure::lock_jacobian;
    use controller::model::dynamics::free_floating;

    /// A closed state away from the capture pose, with velocities.
    fn state() -> (Params<f64>, ChainVector<f64>, ChainVector<f64>) {
        let mut q = paper_capture_configuration();
        for (i, dq) in [0.1, -0.2, 0.3, 0.2, -0.3, 0.25, -0.15, 0.2, -0.1]
            .iter()
            .enumerate()
        {
            q[i] += dq;
        }
        let qd = RobotVector::from_fn(|i, _| 0.05 * (i as f64 + 1.0) - 0.2);
        let (plant, _) =
            Plant::capture(PlantConfig::default(), &q, &qd, &default_target_velocity()).unwrap();
        (Params::paper(), *plant.z(), *plant.zd())
    }

    fn robot(z: &ChainVector<f64>) -> RobotVector<f64> {
        z.fixed_rows::<9>(0).into_owned()
    }

    #[test]
    fn block_cholesky_solves_the_dense_mass_matrix() {
        let (p, z, zd) = state();
        let m = free_floating(&p, &robot(&z), &robot(&zd)).mass;
        // The structure the factorization relies on: no left-right coupling, exactly.
        assert_eq!(m.fixed_view::<3, 3>(3, 6).amax(), 0.0);
        let chol = ArmCholesky::new(&m).unwrap();
        let b = RobotVector::from_fn(|i, _| (i as f64 * 0.7).sin());
        let x = from_blocks(&chol.backward(&chol.forward(&to_blocks(&b))));
        let dense = m.cholesky().unwrap().solve(&b);
        let err = (x - dense).amax() / dense.amax();
        assert!(err < 1e-13, "M^-1 b relative error {err:e}");
        assert!((m * x - b).amax() < 1e-12 * b.amax() * m.amax());
    }

    #[test]
    fn range_space_solution_equals_the_dense_kkt_solution() {
        let (p, z, zd) = state();
        let m9 = free_floating(&p, &robot(&z), &robot(&zd));
        let lock = lock_jacobian(&p, &z, &zd);
        assert_eq!(lock.jacobian.fixed_view::<3, 3>(0, 6).amax(), 0.0);
        assert_eq!(lock.jacobian.fixed_view::<3, 3>(3, 3).amax(), 0.0);
        let metric = LockMetric::new(&p, &m9.mass, &lock.jacobian).unwrap();
        let rhs = ChainVector::from_fn(|i, _| 10.0 * ((i as f64) * 1.3).cos());
        let free = metric.mass_solve(&rhs);
        let lambda = -metric.s_solve(&(lock.bias + lock.jacobian * free));
        let zdd = free + metric.minv_at(&lambda);

        // The same system as one dense 18x18 LU solve.
        let mut kkt = SMatrix::<f64, 18, 18>::zeros();
        kkt.fixed_view_mut::<9, 9>(0, 0).copy_from(&m9.mass);
        kkt[(9, 9)] = p.target_mass;
        kkt[(10, 10)] = p.target_mass;
        kkt[(11, 11)] = p.target_inertia;
        kkt.fixed_view_mut::<12, 6>(0, 12)
            .copy_from(&(-lock.jacobian.transpose()));
        kkt.fixed_view_mut::<6, 12>(12, 0).copy_from(&lock.jacobian);
        let mut b = SMatrix::<f64, 18, 1>::zeros();
        b.fixed_rows_mut::<12>(0).copy_from(&rhs);
        b.fixed_rows_mut::<6>(12).copy_from(&(-lock.bias));
        let dense = kkt.lu().solve(&b).unwrap();
        let e_zdd = (zdd - dense.fixed_rows::<12>(0)).amax() / zdd.amax();
        let e_lambda = (lambda - dense.fixed_rows::<6>(12)).amax() / lambda.amax();
        assert!(e_zdd < 1e-10 && e_lambda < 1e-10, "{e_zdd:e} {e_lambda:e}");
        // The acceleration satisfies the locks.
        assert!((lock.jacobian * zdd + lock.bias).amax() < 1e-9 * lock.bias.amax().max(1.0));
    }

    #[test]
    fn correction_removes_the_constraint_quantity_with_the_least_kinetic_metric() {
        let (p, z, zd) = state();
        let m9 = free_floating(&p, &robot(&z), &robot(&zd));
        let a = lock_jacobian(&p, &z, &zd).jacobian;
        let metric = LockMetric::new(&p, &m9.mass, &a).unwrap();
        let r = LockVector::from_fn(|i, _| 1e-3 * (i as f64 - 2.5));
        let (dz, mu) = metric.correction(&r);
        // A dz = r, and dz = Mz^-1 A^T mu (the Mz-orthogonal complement of the lock
        // tangent space: the minimal correction in the mass metric).
        assert!((a * dz - r).amax() < 1e-14);
        let mut mz_dz = ChainVector::zeros();
        mz_dz
            .fixed_rows_mut::<9>(0)
            .copy_from(&(m9.mass * dz.fixed_rows::<9>(0)));
        mz_dz[9] = p.target_mass * dz[9];
        mz_dz[10] = p.target_mass * dz[10];
        mz_dz[11] = p.target_inertia * dz[11];
        assert!((mz_dz - a.transpose() * mu).amax() < 1e-12 * mz_dz.amax());
    }
}
