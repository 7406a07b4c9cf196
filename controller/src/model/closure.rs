//! Closure of the chain after capture (paper Eqs. 6-10).
//!
//! Both end-effectors are locked to the target: the end of link 3 holds the target body
//! point `(-dL, 0)` with link 3 parallel to the target x axis, the end of link 6 holds
//! `(+dR, 0)` with link 6 anti-parallel. Six lock equations `g(q, qt) = 0`. The
//! independent coordinates are `qL = [x0, y0, th0, th1, th2, th3]`: the target follows from
//! the left chain, the right arm from the target by inverse kinematics.

use core::f64::consts::PI;

use nalgebra::{ArrayStorage, Matrix3, SMatrix, SVector, Vector2, Vector3};

use super::kinematics::{
    angular_jacobian, arm_rates, block, perp, rotate_by, segment, target_point, unit, ArmFrame,
    Kinematics, RobotVector, Side, TargetFrame, TargetVector,
};
use super::params::Params;
use crate::real::{c, wrap_angle, Real};

/// Full closed-chain coordinates `z = [q (9), qt (3)]`.
pub type ChainVector<T> = SVector<T, 12>;
/// Independent coordinates `qL = [x0, y0, th0, th1, th2, th3]`.
pub type IndependentVector<T> = SVector<T, 6>;
/// The six lock residuals: left position (2), left angle, right position (2), right angle.
pub type LockVector<T> = SVector<T, 6>;

/// Why the closed-chain model could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum ModelError {
    /// The right arm cannot reach the target's grip point.
    Unreachable,
    /// An arm is at (or numerically at) its elbow singularity.
    Singular,
    /// A coordinate or velocity is NaN or infinite.
    NonFinite,
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::Unreachable => "the right arm cannot reach the target's grip point",
            Self::Singular => "an arm is at its elbow singularity",
            Self::NonFinite => "a coordinate or velocity is not finite",
        })
    }
}

impl core::error::Error for ModelError {}

/// `Ok` when every entry is finite.
#[allow(clippy::eq_op)] // `x - x` on purpose: 0 exactly for a finite `x`
pub fn check_finite<T: Real, const N: usize>(v: &SVector<T, N>) -> Result<(), ModelError> {
    // `x - x` is 0 for a finite entry and NaN otherwise, so the sum is 0 exactly when
    // every entry is finite: one test, no branch per entry.
    if v.iter().fold(T::zero(), |acc, x| acc + (*x - *x)) == T::zero() {
        Ok(())
    } else {
        Err(ModelError::NonFinite)
    }
}

/// Elbow branch of the right arm's inverse kinematics: the sign of `th5`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elbow {
    /// `th5 > 0` (the paper's initial configuration, `th5 = 60 deg`).
    Positive,
    /// `th5 < 0`.
    Negative,
}

impl Elbow {
    /// The branch a configuration is on.
    pub fn of<T: Real>(q: &RobotVector<T>) -> Self {
        if q[7] >= T::zero() {
            Elbow::Positive
        } else {
            Elbow::Negative
        }
    }
}

/// Target pose `qt` implied by the left chain: `tht = th0 + th1 + th2 + th3`, centre at
/// `dL` beyond the end of link 3 along link 3.
pub fn target_from_left<T: Real>(p: &Params<T>, q: &RobotVector<T>) -> TargetVector<T> {
    let left = ArmFrame::new(p, q, Side::Left);
    let centre = left.point(3, &Vector2::new(p.links[2].length + p.grip_left, T::zero()));
    Vector3::new(centre.x, centre.y, left.angle[3])
}

/// Lock residuals `g(q, qt)` (m, rad; angles wrapped to `(-pi, pi]`).
pub fn lock_residual<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qt: &TargetVector<T>,
) -> LockVector<T> {
    lock_residual_of(p, &Kinematics::new(p, q), &TargetFrame::new(qt))
}

/// [`lock_residual`] from the robot's and the target's frames already evaluated.
pub fn lock_residual_of<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    target: &TargetFrame<T>,
) -> LockVector<T> {
    let (left, right) = (&kin.left, &kin.right);
    let dl = left.end_effector() - target.point(&p.grip_left_offset());
    let dr = right.end_effector() - target.point(&p.grip_right_offset());
    LockVector::from([
        dl.x,
        dl.y,
        wrap_angle(left.angle[3] - target.angle),
        dr.x,
        dr.y,
        wrap_angle(right.angle[3] - target.angle - c::<T>(PI)),
    ])
}

/// Lock Jacobian `A = dg/dz` (6x12) and the acceleration bias `A' z'`, so that the lock
/// holds at acceleration level when `A z'' = -A' z'`.
#[derive(Clone, Copy, Debug)]
pub struct LockJacobian<T: Real> {
    /// `A = dg/dz`.
    pub jacobian: SMatrix<T, 6, 12>,
    /// `A' z'`.
    pub bias: LockVector<T>,
}

/// Evaluates the lock Jacobian and its bias at `(z, z')`.
pub fn lock_jacobian<T: Real>(
    p: &Params<T>,
    z: &ChainVector<T>,
    zd: &ChainVector<T>,
) -> LockJacobian<T> {
    let kin = Kinematics::new(p, &segment(z, 0));
    lock_jacobian_of(p, &kin, &TargetFrame::new(&segment(z, 9)), zd)
}

/// [`lock_jacobian`] from the robot's and the target's frames already evaluated at `z`.
pub fn lock_jacobian_of<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    target: &TargetFrame<T>,
    zd: &ChainVector<T>,
) -> LockJacobian<T> {
    let qd: RobotVector<T> = segment(zd, 0);
    let qtd: TargetVector<T> = segment(zd, 9);
    let mut jacobian = SMatrix::<T, 6, 12>::zeros();
    let mut bias = LockVector::zeros();
    let sides = [
        (Side::Left, p.grip_left_offset()),
        (Side::Right, p.grip_right_offset()),
    ];
    for (row, (side, grip)) in [0usize, 3].into_iter().zip(sides) {
        let arm = kin.arm(side);
        let ee = arm.end_effector();
        jacobian
            .fixed_view_mut::<2, 9>(row, 0)
            .copy_from(&arm.point_jacobian(3, &ee));
        jacobian
            .fixed_view_mut::<2, 3>(row, 9)
            .copy_from(&(-target.point_jacobian(&grip)));
        jacobian
            .fixed_view_mut::<1, 9>(row + 2, 0)
            .copy_from(&angular_jacobian(side, 3));
        jacobian[(row + 2, 11)] = -T::one();
        let a = arm.point_bias(&arm_rates(&qd, side), 3, &ee) - target.point_bias(qtd.z, &grip);
        bias[row] = a.x;
        bias[row + 1] = a.y;
    }
    LockJacobian { jacobian, bias }
}

/// Right-arm joint angles `[th4, th5, th6]` that lock the right end-effector onto the
/// target at `qt`, for the carrier pose in `q`, on the given elbow branch.
pub fn right_arm_ik<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qt: &TargetVector<T>,
    elbow: Elbow,
) -> Result<Vector3<T>, ModelError> {
    check_finite(q)?;
    check_finite(qt)?;
    let [l4, l5, l6] = [p.links[3].length, p.links[4].length, p.links[5].length];
    let phi6 = qt.z + c::<T>(PI);
    let wrist = target_point(qt, &p.grip_right_offset()) - unit(phi6) * l6;
    let shoulder = ArmFrame::new(p, q, Side::Right).pivot[1];
    let d = wrist - shoulder;
    let cos5 = (d.norm_squared() - l4 * l4 - l5 * l5) / (c::<T>(2.0) * l4 * l5);
    if !(cos5.abs() <= T::one()) {
        return Err(ModelError::Unreachable);
    }
    let th5 = match elbow {
        Elbow::Positive => cos5.acos(),
        Elbow::Negative => -cos5.acos(),
    };
    let phi4 = d.y.atan2(d.x) - (l5 * th5.sin()).atan2(l4 + l5 * th5.cos());
    Ok(Vector3::new(
        wrap_angle(phi4 - q[2]),
        th5,
        wrap_angle(phi6 - phi4 - th5),
    ))
}

/// Closes the chain from the left side: the target from the left chain, the right arm
/// re-solved onto it. Returns the corrected robot coordinates and the target pose.
pub fn close_from_left<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    elbow: Elbow,
) -> Result<(RobotVector<T>, TargetVector<T>), ModelError> {
    let qt = target_from_left(p, q);
    let right = right_arm_ik(p, q, &qt, elbow)?;
    let mut closed = *q;
    closed.fixed_rows_mut::<3>(6).copy_from(&right);
    Ok((closed, qt))
}

/// Velocity map of the closed chain: `z' = G qL'` and `z'' = G qL'' + bias`.
#[derive(Clone, Copy, Debug, Default)]
pub struct VelocityMap<T: Real> {
    /// `G = dz/dqL` (12x6); the paper's `Z^T` extended by the target rows.
    pub g: SMatrix<T, 12, 6>,
    /// `G' qL'`, the acceleration of `z` when `qL'' = 0`.
    pub bias: ChainVector<T>,
    /// `z' = G qL'`.
    pub zd: ChainVector<T>,
    /// Target pose implied by the left chain.
    pub qt: TargetVector<T>,
}

/// Relative threshold on `det(J_R) / (L4 L5) = sin(th5)` below which the right arm counts
/// as singular for the velocity map.
pub const SINGULAR_SIN: f64 = 1e-9;

/// Evaluates `G`, `G' qL'` and `z'` at a state. `q` supplies the right-arm angles as they
/// are (not re-solved), so that `G` is the Jacobian at the measured configuration.
pub fn velocity_map<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qld: &IndependentVector<T>,
) -> Result<VelocityMap<T>, ModelError> {
    check_finite(q)?;
    check_finite(qld)?;
    velocity_map_of(p, &Kinematics::new(p, q), qld)
}

/// [`velocity_map`] from the kinematics of the configuration (evaluated once per step).
///
/// `G = [I6; G_R; Jt]`: the target centre is a point of link 3 and its angle that of link 3
/// (`Jt`, 3x6, Eq. 8); the right arm's rates follow from `J_Rth thR' = J_tR qt' - J_Rb qB'`
/// (Eqs. 9-10), `G_R = J_Rth^-1 (J_tR Jt - J_Rb)`. The identity block is not multiplied:
/// `z' = [qL'; G_R qL'; Jt qL']`. `G_R`'s columns on `x0, y0` are zero (translating the
/// carrier translates the closed chain rigidly: `J_tR Jt - J_Rb` is zero there), so only
/// its four angle columns are evaluated. `qld` must be finite ([`velocity_map`] checks it;
/// the reduced model checks all of `q'`).
pub fn velocity_map_of<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    qld: &IndependentVector<T>,
) -> Result<VelocityMap<T>, ModelError> {
    let (left, right) = (&kin.left, &kin.right);
    let (o, z) = (T::one(), T::zero());

    // Target rows `Jt`: the centre is dL beyond the end of link 3, the angle that of link 3.
    let centre = left.point(3, &Vector2::new(p.links[2].length + p.grip_left, z));
    let qt = Vector3::new(centre.x, centre.y, left.angle[3]);
    // Built column by column (no zero fill first): x0, y0, then th0..th3 as levers.
    let lever_t = |i: usize| perp(&(centre - left.pivot[i.min(4)]));
    let (c0, c1, c2, c3) = (lever_t(0), lever_t(1), lever_t(2), lever_t(3));
    let jt = SMatrix::<T, 3, 6>::from_array_storage(ArrayStorage([
        [o, z, z],
        [z, o, z],
        [c0.x, c0.y, o],
        [c1.x, c1.y, o],
        [c2.x, c2.y, o],
        [c3.x, c3.y, o],
    ]));

    // Right rows: `J_Rth` (3x3, columns th4..th6 of the end-effector and link 6's angle).
    let ee = right.end_effector();
    let lever = |i: usize| perp(&(ee - right.pivot[i.min(4)]));
    let (l0, l1, l2, l3) = (lever(0), lever(1), lever(2), lever(3));
    let j_theta = Matrix3::new(l1.x, l2.x, l3.x, l1.y, l2.y, l3.y, o, o, o);
    let sin5 = j_theta.determinant() / (p.links[3].length * p.links[4].length);
    if !(sin5.abs() > c::<T>(SINGULAR_SIN)) {
        return Err(ModelError::Singular);
    }
    let j_theta_inv = j_theta.try_inverse().ok_or(ModelError::Singular)?;
    // `J_tR Jt - J_Rb`: the grip point moves with the target (`J_tR`: identity plus the
    // lever of the grip on the angle), less the motion of the end-effector through the
    // carrier coordinates (`J_Rb`: x0, y0 and the lever from O0 on th0).
    let grip = rotate_by(&left.axis[3], &p.grip_right_offset());
    let gl = perp(&grip);
    // On the angle columns th0..th3 (`Jt`'s columns 2..6, whose angle row is one).
    let mut rhs: SMatrix<T, 3, 4> = block(&jt, 0, 2);
    for mut col in rhs.column_iter_mut() {
        col[0] += gl.x;
        col[1] += gl.y;
    }
    rhs[(0, 0)] -= l0.x;
    rhs[(1, 0)] -= l0.y;
    rhs[(2, 0)] -= o;
    let g_angles = j_theta_inv * rhs;

    // G = [I6; G_R; Jt], column by column.
    let col = |c: usize| -> [T; 12] {
        let gr = |r: usize| {
            c.checked_sub(2)
                .and_then(|c| g_angles.get((r, c)).copied())
                .unwrap_or(z)
        };
        let t = |r: usize| jt.get((r, c)).copied().unwrap_or(z);
        let e = |r: usize| if r == c { o } else { z };
        [
            e(0),
            e(1),
            e(2),
            e(3),
            e(4),
            e(5),
            gr(0),
            gr(1),
            gr(2),
            t(0),
            t(1),
            t(2),
        ]
    };
    let g = SMatrix::<T, 12, 6>::from_array_storage(ArrayStorage([
        col(0),
        col(1),
        col(2),
        col(3),
        col(4),
        col(5),
    ]));
    let mut zd = ChainVector::zeros();
    zd.fixed_rows_mut::<6>(0).copy_from(qld);
    zd.fixed_rows_mut::<3>(6)
        .copy_from(&(g_angles * segment::<T, 4, 6>(qld, 2)));
    zd.fixed_rows_mut::<3>(9).copy_from(&(jt * qld));

    // Biases, from the full velocity implied by qL': the target centre's centripetal
    // acceleration (a point of link 3), and the right arm's rates that keep its grip.
    let qd: RobotVector<T> = segment(&zd, 0);
    let ac = left.point_bias(&arm_rates(&qd, Side::Left), 3, &centre);
    let wt = zd[11];
    let a_grip = -grip * (wt * wt);
    let a_ee = right.point_bias(&arm_rates(&qd, Side::Right), 3, &ee);
    let d = ac + a_grip - a_ee;
    let mut bias = ChainVector::zeros();
    bias.fixed_rows_mut::<3>(6)
        .copy_from(&(j_theta_inv.column(0) * d.x + j_theta_inv.column(1) * d.y));
    bias[9] = ac.x;
    bias[10] = ac.y;
    Ok(VelocityMap { g, bias, zd, qt })
}
