//! Reduced dynamics of the closed chain (paper Eqs. 12-13).
//!
//! Projecting the robot + target dynamics on the independent coordinates with the velocity
//! map `z' = G qL'` gives `Mh qL'' + bh = Ah tau` with `Mh = G^T Mz G`,
//! `bh = G^T (Mz G' qL' + hz)`, `Ah = G^T S` (Eq. 12: the internal squeeze force lies in the
//! null space of `G^T` and drops out). `x0, y0` are cyclic and unactuated, so a Schur
//! complement eliminates them (Eq. 13): `Mc qc'' + bc = B tau` on `qc = [th0, th1, th2, th3]`.

use nalgebra::{Matrix2, Matrix4, Matrix6, SMatrix, Vector4, Vector6};

use super::closure::{check_finite, velocity_map_of, IndependentVector, ModelError, VelocityMap};
use super::dynamics::add_body;
use super::kinematics::{arm_rates, block, perp, segment, Kinematics, RobotVector, Side, TH0};
use super::params::Params;
use crate::real::Real;

/// The seven actuator torques `[tau0, tau1..tau6]` (N m).
pub type Torques<T> = SMatrix<T, 7, 1>;
/// Closed-chain coordinates `qc = [th0, th1, th2, th3]`.
pub type ReducedVector<T> = Vector4<T>;

/// The closed chain's reduced model at one state.
#[derive(Clone, Copy, Debug)]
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
    check_finite(q)?;
    check_finite(qd)?;
    let qld: IndependentVector<T> = segment(qd, 0);
    let kinematics = Kinematics::new(p, q);
    let map = velocity_map_of(p, &kinematics, &qld)?;
    let (mh, bh) = projected_dynamics(p, &kinematics, &map);
    // tau = [tau0, tau1..tau6] acts on q[2..9].
    let ah: SMatrix<T, 6, 7> = map.g.fixed_rows::<7>(2).transpose();

    let mh11: Matrix2<T> = block(&mh, 0, 0);
    let k = mh.fixed_view::<4, 2>(2, 0) * mh11.try_inverse().ok_or(ModelError::Singular)?;
    let mc = mh.fixed_view::<4, 4>(2, 2) - k * mh.fixed_view::<2, 4>(0, 2);
    let bc = bh.fixed_rows::<4>(2) - k * bh.fixed_rows::<2>(0);
    let actuation = ah.fixed_rows::<4>(2) - k * ah.fixed_rows::<2>(0);
    Ok(ReducedModel {
        mh,
        bh,
        ah,
        mc,
        bc,
        actuation,
        schur: k,
        map,
        kinematics,
    })
}

/// Row `r` of the 12x6 `G` as a column vector (panic-free, see [`block`]).
#[inline]
fn row<T: Real>(g: &SMatrix<T, 12, 6>, r: usize) -> Vector6<T> {
    block::<T, 1, 6, 12, 6>(g, r, 0).transpose()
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
fn projected_dynamics<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    map: &VelocityMap<T>,
) -> (Matrix6<T>, Vector6<T>) {
    let mut mh = Matrix6::zeros();
    let mut bh = Vector6::zeros();
    // Carrier: its centroid is (x0, y0), its angle th0, all three in qL.
    mh[(0, 0)] = p.carrier_mass;
    mh[(1, 1)] = p.carrier_mass;
    mh[(TH0, TH0)] = p.carrier_inertia;
    let qd: RobotVector<T> = segment(&map.zd, 0);
    // Rows of G_R (right joints) and G' qL' on them.
    let g_right: [Vector6<T>; 3] = core::array::from_fn(|r| row(&map.g, 6 + r));
    let bias_right: [T; 3] =
        core::array::from_fn(|r| map.bias.get(6 + r).copied().unwrap_or_else(T::zero));
    for side in [Side::Left, Side::Right] {
        let frame = kin.arm(side);
        let rates = arm_rates(&qd, side);
        for k in 1..=3 {
            let li = side.first_link() + k - 1;
            let link = &p.links[li];
            let r = frame.point(k, &p.com_offset(li));
            let (mut vx, mut vy, mut w) = (Vector6::zeros(), Vector6::zeros(), Vector6::zeros());
            vx[0] = T::one();
            vy[1] = T::one();
            let mut a = frame.point_bias(&rates, k, &r);
            let mut alpha = T::zero();
            // `get`/`get_mut`: the indices are computed; checked indexing would keep a panic.
            for (i, pivot) in frame.pivot.iter().take(k + 1).enumerate() {
                let lever = perp(&(r - pivot));
                match (
                    side,
                    i.checked_sub(1)
                        .and_then(|j| g_right.get(j).zip(bias_right.get(j))),
                ) {
                    // Right joint i - 1 moves as row i - 1 of G_R, plus its bias.
                    (Side::Right, Some((gi, b))) => {
                        vx += gi * lever.x;
                        vy += gi * lever.y;
                        w += gi;
                        a += lever * *b;
                        alpha += *b;
                    }
                    // th0 (the carrier) and the left joints are independent coordinates.
                    _ => {
                        let col = TH0 + i;
                        for (v, x) in [(&mut vx, lever.x), (&mut vy, lever.y), (&mut w, T::one())] {
                            if let Some(e) = v.get_mut(col) {
                                *e = x;
                            }
                        }
                    }
                }
            }
            add_body(&mut mh, link.mass, &vx, &vy, link.inertia, &w);
            bh += (vx * a.x + vy * a.y) * link.mass + w * (alpha * link.inertia);
        }
    }
    // Target: Mt = diag(mt, mt, It) on the rows Jt of G.
    let (tx, ty, tw) = (row(&map.g, 9), row(&map.g, 10), row(&map.g, 11));
    add_body(&mut mh, p.target_mass, &tx, &ty, p.target_inertia, &tw);
    let at = |i: usize| map.bias.get(i).copied().unwrap_or_else(T::zero);
    bh += (tx * at(9) + ty * at(10)) * p.target_mass + tw * (at(11) * p.target_inertia);
    mh.fill_upper_triangle_with_lower_triangle();
    (mh, bh)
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
