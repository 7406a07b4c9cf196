//! Reduced dynamics of the closed chain (paper Eqs. 12-13).
//!
//! Projecting the robot + target dynamics on the independent coordinates with the velocity
//! map `z' = G qL'` gives `Mh qL'' + bh = Ah tau` with `Mh = G^T Mz G`,
//! `bh = G^T (Mz G' qL' + hz)`, `Ah = G^T S` (Eq. 12: the internal squeeze force lies in the
//! null space of `G^T` and drops out). `x0, y0` are cyclic and unactuated, so a Schur
//! complement eliminates them (Eq. 13): `Mc qc'' + bc = B tau` on `qc = [th0, th1, th2, th3]`.

use nalgebra::{Matrix4, Matrix6, SMatrix, Vector4, Vector6};

use super::closure::{check_finite, velocity_map_of, IndependentVector, ModelError, VelocityMap};
use super::kinematics::{arm_rates, block, perp, segment, ArmFrame, Kinematics, RobotVector, Side};
use super::params::Params;
use crate::real::Real;

/// The seven actuator torques `[tau0, tau1..tau6]` (N m).
pub type Torques<T> = SMatrix<T, 7, 1>;
/// Closed-chain coordinates `qc = [th0, th1, th2, th3]`.
pub type ReducedVector<T> = Vector4<T>;

/// The closed chain's reduced model at one state.
#[derive(Clone, Copy, Debug, Default)]
pub struct ReducedModel<T: Real> {
    /// `Mh` (6x6, Eq. 12).
    pub mh: SMatrix<T, 6, 6>,
    /// `bh = Ch qL'`.
    pub bh: Vector6<T>,
    /// `Ah`: maps the 7 torques to generalized forces on `qL`.
    pub ah: SMatrix<T, 6, 7>,
    /// `Mc` (4x4, Eq. 13).
    pub mc: Matrix4<T>,
    /// `bc = Cc qc'`.
    pub bc: Vector4<T>,
    /// `B` (4x7): `tauc = B [tau0, tau1..tau6]`.
    pub actuation: SMatrix<T, 4, 7>,
    /// The Schur factor `K = Mh21 Mh11^-1` (4x2) that eliminated `x0, y0`; `K^T qc'` is
    /// `Mh11^-1 Mh12 qc'`, the carrier velocity the momentum sets (navigation).
    pub schur: SMatrix<T, 4, 2>,
    /// The velocity map the model was built from.
    pub map: VelocityMap<T>,
    /// The kinematics of the configuration (reused by the task space).
    pub kinematics: Kinematics<T>,
}

/// Builds the reduced model at the measured state (`qd` supplies `qL'`; the right-arm and
/// target velocities are taken from the velocity map, which makes them consistent).
pub fn reduced_model<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
) -> Result<ReducedModel<T>, ModelError> {
    let mut r = ReducedModel::default();
    reduced_model_in(p, q, qd, &mut r).map(|()| r)
}

/// [`reduced_model`] built in place, in `out` (the controller's workspace: the 1.1 KB
/// model is never a temporary on the step's stack). After an error `out` is partly
/// written and must not be read.
pub fn reduced_model_in<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
    out: &mut ReducedModel<T>,
) -> Result<(), ModelError> {
    check_finite(q)?;
    check_finite(qd)?;
    let qld: IndependentVector<T> = segment(qd, 0);
    out.kinematics.set(p, q);
    out.map = velocity_map_of(p, &out.kinematics, &qld)?;
    let (m, bh) = projected_dynamics(p, &out.kinematics, &out.map);
    // tau = [tau0, tau1..tau6] acts on q[2..9].
    out.ah = out.map.g.fixed_rows::<7>(2).transpose();
    let (mc, bc, actuation, k) = schur(&m, &bh, &out.ah)?;
    out.mh = m.matrix();
    out.bh = bh;
    out.mc = mc;
    out.bc = bc;
    out.actuation = actuation;
    out.schur = k;
    Ok(())
}

/// The Schur complement on `x0, y0` (Eq. 13): `Mc = Mh22 - K Mh12`, `bc = bh2 - K bh1`,
/// `B = Ah2 - K Ah1` with `K = Mh21 Mh11^-1`.
///
/// `Mh11 = m I2` (the total mass), so `Mh11^-1 = (m / m^2) I2`, evaluated as nalgebra's
/// 2x2 inverse evaluates it (`m22 / det`, `det = m11 m22 - m21 m12`) so that `K` is bit
/// for bit the general product's (its other terms are products by exact zeros). `Ah1`,
/// the torques' generalized forces on `x0, y0`, is zero (no actuator pushes the carrier's
/// centroid: `G`'s translation columns are zero on the joints), so `B = Ah2`.
#[allow(clippy::type_complexity)]
fn schur<T: Real>(
    m: &BlockMass<T>,
    bh: &Vector6<T>,
    ah: &SMatrix<T, 6, 7>,
) -> Result<(Matrix4<T>, Vector4<T>, SMatrix<T, 4, 7>, SMatrix<T, 4, 2>), ModelError> {
    let det = m.mass * m.mass - T::zero() * T::zero();
    if det == T::zero() {
        return Err(ModelError::Singular);
    }
    let inv = m.mass / det;
    let k = [m.moment[0] * inv, m.moment[1] * inv];
    let mc = m.angle - (k[0] * m.moment[0].transpose() + k[1] * m.moment[1].transpose());
    let bc = bh.fixed_rows::<4>(2) - (k[0] * bh[0] + k[1] * bh[1]);
    let k_matrix = SMatrix::<T, 4, 2>::from_columns(&k);
    Ok((mc, bc, block(ah, 2, 0), k_matrix))
}

/// A body's velocity rows on the angle coordinates `[th0, th1, th2, th3]` of `qL` (columns
/// 2..6 of `Jv_b G`, `Jw_b G`). Its rows on the carrier translation are always
/// `vx = [1, 0]`, `vy = [0, 1]`, `w = [0, 0]`: translating the carrier with the angles
/// fixed translates the whole closed chain rigidly (`G`'s first two columns are zero
/// outside the identity block), so they are not stored.
#[derive(Clone, Copy, Debug)]
struct AngleRows<T: Real> {
    /// `Jv_b G`, x row.
    x: Vector4<T>,
    /// `Jv_b G`, y row.
    y: Vector4<T>,
}

/// `Mh` in the block structure of `qL = [x0, y0 | th0..th3]`: the translation block
/// `mass I2` (the total mass), the first moments `Mh21` (4x2: column 0 from the bodies' x
/// rows, column 1 from their y rows) and the angle block `Mh22` (4x4; accumulated on its
/// lower triangle, mirrored by [`BlockMass::symmetric`]). The entries a body's rows leave
/// at zero are never touched: the sums are the dense 6x6 sums less terms that are
/// exactly zero.
#[derive(Clone, Copy, Debug)]
struct BlockMass<T: Real> {
    mass: T,
    moment: [Vector4<T>; 2],
    angle: Matrix4<T>,
}

impl<T: Real> BlockMass<T> {
    /// `m Jv^T Jv + I Jw^T Jw` of a body whose rows are zero beyond the first `N` angle
    /// coordinates and whose angular row is one on them (left link `N - 1` on `th0` and
    /// its joints, or the target, `N = 4`): `w_i w_j I = I`.
    #[inline(always)]
    fn add_prefix<const N: usize>(&mut self, a: T, rows: &AngleRows<T>, b: T) {
        self.mass += a;
        for j in 0..N.min(4) {
            self.moment[0][j] += rows.x[j] * a;
            self.moment[1][j] += rows.y[j] * a;
            let (xj, yj) = (a * rows.x[j], a * rows.y[j]);
            for i in j..N.min(4) {
                self.angle[(i, j)] += rows.x[i] * xj + rows.y[i] * yj + b;
            }
        }
    }

    /// `m Jv^T Jv + I Jw^T Jw` of a body with dense rows (a right link through `G_R`).
    #[inline(always)]
    fn add_dense(&mut self, a: T, rows: &AngleRows<T>, b: T, w: &Vector4<T>) {
        self.mass += a;
        for j in 0..4 {
            self.moment[0][j] += rows.x[j] * a;
            self.moment[1][j] += rows.y[j] * a;
            let (xj, yj, wj) = (a * rows.x[j], a * rows.y[j], b * w[j]);
            for i in j..4 {
                self.angle[(i, j)] += rows.x[i] * xj + rows.y[i] * yj + w[i] * wj;
            }
        }
    }

    /// The angle block mirrored from its lower triangle, once the sum is complete.
    fn symmetric(mut self) -> Self {
        self.angle.fill_upper_triangle_with_lower_triangle();
        self
    }

    /// The full symmetric 6x6 `Mh` (of a [`BlockMass::symmetric`] sum).
    fn matrix(&self) -> Matrix6<T> {
        let mut mh = Matrix6::zeros();
        mh[(0, 0)] = self.mass;
        mh[(1, 1)] = self.mass;
        for (c, moment) in self.moment.iter().enumerate() {
            mh.fixed_view_mut::<4, 1>(2, c).copy_from(moment);
            mh.fixed_view_mut::<1, 4>(c, 2)
                .copy_from(&moment.transpose());
        }
        mh.fixed_view_mut::<4, 4>(2, 2).copy_from(&self.angle);
        mh
    }
}

/// Left link `N - 1` (1..=3): it turns about `th0` and the joints up to its own, the
/// angle columns `0..N`; `G` is the identity on them.
#[inline(always)]
fn left_link<T: Real, const N: usize>(
    p: &Params<T>,
    left: &ArmFrame<T>,
    rates: &[T; 4],
    m: &mut BlockMass<T>,
    bh: &mut Vector6<T>,
) {
    let k = N - 1;
    let li = Side::Left.first_link() + k - 1;
    let Some(link) = p.links.get(li) else { return };
    let r = left.point(k, &p.com_offset(li));
    let mut rows = AngleRows {
        x: Vector4::zeros(),
        y: Vector4::zeros(),
    };
    for (i, pivot) in left.pivot.iter().take(N.min(4)).enumerate() {
        let lever = perp(&(r - pivot));
        rows.x[i] = lever.x;
        rows.y[i] = lever.y;
    }
    m.add_prefix::<N>(link.mass, &rows, link.inertia);
    let a = left.point_bias(rates, k, &r);
    bh[0] += a.x * link.mass;
    bh[1] += a.y * link.mass;
    for i in 0..N.min(4) {
        bh[2 + i] += (rows.x[i] * a.x + rows.y[i] * a.y) * link.mass;
    }
}

/// Right link `K + 3` (`K` = 1..=3): `th0` turns it about O0 directly, each right joint up
/// to its own moves as its row of `G_R` (`g_right`) plus its bias (`bias_right`).
#[inline(always)]
fn right_link<T: Real, const K: usize>(
    p: &Params<T>,
    right: &ArmFrame<T>,
    rates: &[T; 4],
    (g_right, bias_right): (&[Vector4<T>; 3], &[T; 3]),
    m: &mut BlockMass<T>,
    bh: &mut Vector6<T>,
) {
    let z = T::zero();
    let li = Side::Right.first_link() + K - 1;
    let Some(link) = p.links.get(li) else { return };
    let r = right.point(K, &p.com_offset(li));
    let lever0 = perp(&(r - right.pivot[0]));
    let mut rows = AngleRows {
        x: Vector4::new(lever0.x, z, z, z),
        y: Vector4::new(lever0.y, z, z, z),
    };
    let mut w = Vector4::new(T::one(), z, z, z);
    let mut a = right.point_bias(rates, K, &r);
    let mut alpha = z;
    let joints = right.pivot[1..].iter().zip(g_right.iter().zip(bias_right));
    for (pivot, (gi, b)) in joints.take(K) {
        let lever = perp(&(r - pivot));
        rows.x += gi * lever.x;
        rows.y += gi * lever.y;
        w += gi;
        a += lever * *b;
        alpha += *b;
    }
    m.add_dense(link.mass, &rows, link.inertia, &w);
    bh[0] += a.x * link.mass;
    bh[1] += a.y * link.mass;
    let ang = (rows.x * a.x + rows.y * a.y) * link.mass + w * (alpha * link.inertia);
    for i in 0..4 {
        bh[2 + i] += ang[i];
    }
}

/// `Mh = G^T Mz G` and `bh = G^T (Mz G' qL' + hz)` (Eq. 12), body by body: for each body
/// the rows `Jv_b G` (2x6) and `Jw_b G` (1x6) of its velocity in terms of `qL'`, then
///
/// ```text
/// Mh = sum_b m_b (Jv_b G)^T (Jv_b G) + I_b (Jw_b G)^T (Jw_b G)
/// bh = sum_b m_b (Jv_b G)^T a_b + I_b (Jw_b G)^T alpha_b
/// ```
///
/// with `a_b = Jv_b (G' qL') + Jv_b' q'` and `alpha_b = Jw_b (G' qL')` the body's
/// accelerations at `qL'' = 0`. The same sums as projecting the free-floating `M` and
/// `C q'` of [`super::dynamics::free_floating`] (Eq. 1), without forming the 9x9 matrix:
/// the carrier and the left arm move with `qL` alone (`G` is the identity on them), a
/// right-arm body through `G_R` on the joints up to its own, the target through `Jt`.
///
/// Structure used ([`BlockMass`], [`AngleRows`]): every body's rows on the carrier
/// translation are constant, a left link's rows are zero beyond its own joint and its
/// angular row is ones up to it, the target's angular row is ones. Only the products that
/// are not exactly zero (or a product by one) are evaluated, in the order of the dense
/// sums, so the result is bit for bit that of the dense 6x6 update (an exact zero added
/// changes nothing, a sum never being `-0`).
fn projected_dynamics<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    map: &VelocityMap<T>,
) -> (BlockMass<T>, Vector6<T>) {
    let z = T::zero();
    // Carrier: its centroid is (x0, y0), its angle th0, all three in qL.
    let mut m = BlockMass {
        mass: p.carrier_mass,
        moment: [Vector4::zeros(); 2],
        angle: Matrix4::zeros(),
    };
    m.angle[(0, 0)] = p.carrier_inertia;
    let mut bh = Vector6::zeros();
    let qd: RobotVector<T> = segment(&map.zd, 0);
    let at = |i: usize| map.bias.get(i).copied().unwrap_or(z);

    let (left, rates) = (kin.arm(Side::Left), arm_rates(&qd, Side::Left));
    left_link::<T, 2>(p, left, &rates, &mut m, &mut bh);
    left_link::<T, 3>(p, left, &rates, &mut m, &mut bh);
    left_link::<T, 4>(p, left, &rates, &mut m, &mut bh);

    // Rows of G_R (right joints) on th0..th3 and G' qL' on them.
    let g_right: [Vector4<T>; 3] = core::array::from_fn(|r| angle_row(&map.g, 6 + r));
    let bias_right: [T; 3] = core::array::from_fn(|r| at(6 + r));
    let g = (&g_right, &bias_right);
    let (right, rates) = (kin.arm(Side::Right), arm_rates(&qd, Side::Right));
    right_link::<T, 1>(p, right, &rates, g, &mut m, &mut bh);
    right_link::<T, 2>(p, right, &rates, g, &mut m, &mut bh);
    right_link::<T, 3>(p, right, &rates, g, &mut m, &mut bh);

    // Target: Mt = diag(mt, mt, It) on the rows Jt of G (its angle is link 3's: ones).
    let rows = AngleRows {
        x: angle_row(&map.g, 9),
        y: angle_row(&map.g, 10),
    };
    m.add_prefix::<4>(p.target_mass, &rows, p.target_inertia);
    bh[0] += at(9) * p.target_mass;
    bh[1] += at(10) * p.target_mass;
    let ang = (rows.x * at(9) + rows.y * at(10)) * p.target_mass
        + Vector4::repeat(at(11) * p.target_inertia);
    for i in 0..4 {
        bh[2 + i] += ang[i];
    }
    (m.symmetric(), bh)
}

/// Row `r` of the 12x6 `G` on the angle columns `th0..th3` (panic-free, see [`block`]).
#[inline]
fn angle_row<T: Real>(g: &SMatrix<T, 12, 6>, r: usize) -> Vector4<T> {
    block::<T, 1, 4, 12, 6>(g, r, 2).transpose()
}

impl<T: Real> ReducedModel<T> {
    /// Forward dynamics on `qc`: `qc'' = Mc^-1 (B tau - bc)`.
    pub fn reduced_acceleration(&self, tau: &Torques<T>) -> Option<ReducedVector<T>> {
        self.mc
            .cholesky()
            .map(|ch| ch.solve(&(self.actuation * tau - self.bc)))
    }

    /// Forward dynamics on all of `qL`: `qL'' = Mh^-1 (Ah tau - bh)`.
    pub fn independent_acceleration(&self, tau: &Torques<T>) -> Option<Vector6<T>> {
        self.mh
            .cholesky()
            .map(|ch| ch.solve(&(self.ah * tau - self.bh)))
    }
}
