//! Reduced dynamics of the closed chain (paper Eqs. 12-13).
//!
//! Projecting the robot + target dynamics on the independent coordinates with the velocity
//! map `z' = G qL'` gives `Mh qL'' + bh = Ah tau` with `Mh = G^T Mz G`,
//! `bh = G^T (Mz G' qL' + hz)`, `Ah = G^T S` (Eq. 12: the internal squeeze force lies in the
//! null space of `G^T` and drops out). `x0, y0` are cyclic and unactuated, so a Schur
//! complement eliminates them (Eq. 13): `Mc qc'' + bc = B tau` on `qc = [th0, th1, th2, th3]`.

use nalgebra::{Matrix2, Matrix4, SMatrix, Vector4, Vector6};

use super::closure::{velocity_map, IndependentVector, ModelError, VelocityMap};
use super::dynamics::free_floating;
use super::kinematics::{block, segment, RobotVector};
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
    /// The velocity map the model was built from.
    pub map: VelocityMap<T>,
}

/// Builds the reduced model at the measured state (`qd` supplies `qL'`; the right-arm and
/// target velocities are taken from the velocity map, which makes them consistent).
pub fn reduced_model<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
) -> Result<ReducedModel<T>, ModelError> {
    super::closure::check_finite(qd)?;
    let qld: IndependentVector<T> = segment(qd, 0);
    let map = velocity_map(p, q, &qld)?;
    let qd_full: RobotVector<T> = segment(&map.zd, 0);
    let ff = free_floating(p, q, &qd_full);
    let gr = map.g.fixed_rows::<9>(0);
    let gt = map.g.fixed_rows::<3>(9);
    let mt = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        p.target_mass,
        p.target_mass,
        p.target_inertia,
    ));
    let mh = gr.transpose() * ff.mass * gr + gt.transpose() * mt * gt;
    let bh = gr.transpose() * (ff.mass * map.bias.fixed_rows::<9>(0) + ff.bias)
        + gt.transpose() * (mt * map.bias.fixed_rows::<3>(9));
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
        map,
    })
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
