//! Task space of the plug tip (paper Eqs. 14-18).
//!
//! `X = [th0, xBt, yBt, thBt]`: carrier attitude, plug tip `Bt` in the carrier frame, and
//! the target attitude relative to the carrier `thBt = th1 + th2 + th3`. Then
//! `X' = JBt qc'`, `MX = JBt^-T Mc JBt^-1`, and the bias
//! `CX X' = JBt^-T (bc - Mc JBt^-1 JBt' qc')`, so that `MX X'' + CX X' = JBt^-T tauc`.

use nalgebra::{Matrix3, Matrix4, SMatrix, Vector2, Vector4};

use super::closure::ModelError;
use super::kinematics::{arm_rates, block, segment, ArmFrame, RobotVector, Side};
use super::params::Params;
use super::reduced::{ReducedModel, ReducedVector};
use crate::real::{c, Real};

/// Task vector `X = [th0, xBt, yBt, thBt]`.
pub type TaskVector<T> = Vector4<T>;

/// Relative threshold on the arm's elbow singularity for `JBt` (`|sin th2|`).
pub const TASK_SINGULAR_SIN: f64 = 1e-9;

/// The left arm in the carrier frame: `q` with the carrier pose zeroed.
fn carrier_frame_arm<T: Real>(p: &Params<T>, q: &RobotVector<T>) -> ArmFrame<T> {
    let mut rel = *q;
    rel[0] = T::zero();
    rel[1] = T::zero();
    rel[2] = T::zero();
    ArmFrame::new(p, &rel, Side::Left)
}

/// Plug tip offset in the frame of link 3 (link 3 is parallel to the target x axis).
fn tip_offset<T: Real>(p: &Params<T>) -> Vector2<T> {
    Vector2::new(p.links[2].length + p.grip_left, -p.plug_length)
}

/// `X` at a configuration.
pub fn task_vector<T: Real>(p: &Params<T>, q: &RobotVector<T>) -> TaskVector<T> {
    let arm = carrier_frame_arm(p, q);
    let tip = arm.point(3, &tip_offset(p));
    Vector4::new(q[2], tip.x, tip.y, q[3] + q[4] + q[5])
}

/// `JBt` (4x4) at a configuration and `JBt' qc'` at a velocity.
pub fn task_jacobian<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
) -> (Matrix4<T>, TaskVector<T>) {
    let (j, bias, _) = jacobian_of(p, &carrier_frame_arm(p, q), qd);
    (j, bias)
}

/// `JBt`, `JBt' qc'` and the plug tip, from the left arm in the carrier frame.
fn jacobian_of<T: Real>(
    p: &Params<T>,
    arm: &ArmFrame<T>,
    qd: &RobotVector<T>,
) -> (Matrix4<T>, TaskVector<T>, Vector2<T>) {
    let tip = arm.point(3, &tip_offset(p));
    let jp = arm.point_jacobian(3, &tip);
    let mut rel_qd = *qd;
    rel_qd[2] = T::zero();
    let a = arm.point_bias(&arm_rates(&rel_qd, Side::Left), 3, &tip);
    let (o, z) = (T::one(), T::zero());
    let j = Matrix4::new(
        o,
        z,
        z,
        z,
        z,
        jp[(0, 3)],
        jp[(0, 4)],
        jp[(0, 5)],
        z,
        jp[(1, 3)],
        jp[(1, 4)],
        jp[(1, 5)],
        z,
        o,
        o,
        o,
    );
    (j, Vector4::new(z, a.x, a.y, z), tip)
}

/// Task-space model at one state.
#[derive(Clone, Copy, Debug, Default)]
pub struct TaskModel<T: Real> {
    /// `X`.
    pub x: TaskVector<T>,
    /// `X' = JBt qc'`.
    pub xd: TaskVector<T>,
    /// `JBt`.
    pub jacobian: Matrix4<T>,
    /// `JBt^-1`.
    pub jacobian_inv: Matrix4<T>,
    /// `JBt' qc'`.
    pub jacobian_bias: TaskVector<T>,
    /// `MX` (Eq. 18).
    pub mass: Matrix4<T>,
    /// `CX X'` (Eq. 18).
    pub bias: TaskVector<T>,
}

/// Maps the reduced model to task space. `q`, `qd`: the state `reduced` was built at (its
/// kinematics are reused: the carrier-frame arm is the world-frame one rotated by `-th0`).
///
/// `JBt = diag(1, J3)` (`X1 = th0`, and the tip and `thBt` in the carrier frame do not
/// depend on `th0`), so `JBt^-1 = diag(1, J3^-1)`, a 3x3 inverse; `Mc JBt^-1` is formed
/// once for both `MX` and `CX X'`.
pub fn task_model<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
    reduced: &ReducedModel<T>,
) -> Result<TaskModel<T>, ModelError> {
    let z = Matrix4::zeros();
    let mut out = TaskModel {
        x: Vector4::zeros(),
        xd: Vector4::zeros(),
        jacobian: z,
        jacobian_inv: z,
        jacobian_bias: Vector4::zeros(),
        mass: z,
        bias: Vector4::zeros(),
    };
    task_model_in(p, q, qd, reduced, &mut out)?;
    Ok(out)
}

/// [`task_model`] written in place (the controller's step: no 256-byte model built on the
/// stack and copied, a `memcpy` of about 230 instructions on the Cortex-M4F). On an error
/// `out` is left as it was.
pub fn task_model_in<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
    reduced: &ReducedModel<T>,
    out: &mut TaskModel<T>,
) -> Result<(), ModelError> {
    let arm = reduced.kinematics.left.in_carrier_frame();
    let (jacobian, jacobian_bias, tip) = jacobian_of(p, &arm, qd);
    let j3: Matrix3<T> = block(&jacobian, 1, 1);
    let sin2 = j3.determinant() / (p.links[0].length * p.links[1].length);
    if !(sin2.abs() > c::<T>(TASK_SINGULAR_SIN)) {
        return Err(ModelError::Singular);
    }
    let j3_inv = j3.try_inverse().ok_or(ModelError::Singular)?;
    let mut jacobian_inv = Matrix4::identity();
    jacobian_inv.fixed_view_mut::<3, 3>(1, 1).copy_from(&j3_inv);
    // `Mc JBt^-1`: column 0 of `Mc` as it is, columns 1..4 `Mc[:, 1..4] J3^-1`.
    let mc_j3 = reduced.mc.fixed_columns::<3>(1) * j3_inv;
    let mc_jinv = Matrix4::from_fn(|i, j| match j.checked_sub(1) {
        None => at(&reduced.mc, i, 0),
        Some(j) => at(&mc_j3, i, j),
    });
    // `Mc JBt^-1 JBt' qc'`: `JBt' qc'` is zero in its first and last entries.
    let mc_jinv_bias = mc_jinv.column(1) * jacobian_bias[1] + mc_jinv.column(2) * jacobian_bias[2];
    let qcd: ReducedVector<T> = segment(qd, 2);
    out.x = Vector4::new(q[2], tip.x, tip.y, q[3] + q[4] + q[5]);
    out.xd = jacobian * qcd;
    out.jacobian = jacobian;
    out.jacobian_inv = jacobian_inv;
    out.jacobian_bias = jacobian_bias;
    out.mass = inv_transpose_mul(&j3_inv, &mc_jinv);
    out.bias = inv_transpose_mul(&j3_inv, &(reduced.bc - mc_jinv_bias));
    Ok(())
}

/// Entry `(r, c)` of `m` (panic-free: the indices are computed).
#[inline(always)]
fn at<T: Real, const R: usize, const C: usize>(m: &SMatrix<T, R, C>, r: usize, c: usize) -> T {
    m.get((r, c)).copied().unwrap_or_else(T::zero)
}

/// `JBt^-T A` for `JBt^-1 = diag(1, J3^-1)` without the products by its zeros and its one:
/// row 0 of `A` as it is; entry `(i, j)` below as the four-term dot product
/// `(a + c) + (b + d)` nalgebra's `tr_mul` evaluates, whose `a = 0 A[0, j]` adds nothing.
/// Bit for bit `JBt^-1.tr_mul(A)`, with 9 of the 16 products per column.
fn inv_transpose_mul<T: Real, const C: usize>(
    j3_inv: &Matrix3<T>,
    a: &SMatrix<T, 4, C>,
) -> SMatrix<T, 4, C> {
    SMatrix::from_fn(|i, j| match i.checked_sub(1) {
        None => at(a, 0, j),
        Some(r) => {
            let b = at(j3_inv, 0, r) * at(a, 1, j);
            let c = at(j3_inv, 1, r) * at(a, 2, j);
            let d = at(j3_inv, 2, r) * at(a, 3, j);
            c + (b + d)
        }
    })
}

impl<T: Real> TaskModel<T> {
    /// The generalized force `tauc = JBt^T tauX` of a task-space command (Eq. 18), as the
    /// product `JBt^T tauX` evaluates it less the terms with `JBt`'s exact zeros.
    pub fn generalized_force(&self, tau_x: &TaskVector<T>) -> ReducedVector<T> {
        let j = &self.jacobian;
        let col = |i: usize| at(j, 1, i) * tau_x[1] + at(j, 2, i) * tau_x[2] + tau_x[3];
        Vector4::new(tau_x[0], col(1), col(2), col(3))
    }

    /// `JBt^T MX e0`: the generalized force that changes the carrier's attitude
    /// acceleration alone (by 1 rad/s^2), the plug's task acceleration not at all: the
    /// direction along which the distribution relieves a carrier beyond its bound.
    pub fn carrier_relief(&self) -> ReducedVector<T> {
        self.generalized_force(&self.mass.column(0).into_owned())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::closure::{close_from_left, Elbow};
    use crate::model::reduced::reduced_model;

    /// `|a - b| / |b|` (Frobenius), `a` from the f32 model.
    fn rel<const R: usize, const C: usize>(
        a: &nalgebra::SMatrix<f32, R, C>,
        b: &nalgebra::SMatrix<f64, R, C>,
    ) -> f64 {
        (a.map(f64::from) - b).norm() / b.norm()
    }

    /// The single-precision model (the M4F build) against the same model in f64, over
    /// closed states around the capture configuration and velocities up to 0.3 m/s, rad/s:
    /// the f32 rounding of the whole chain (kinematics, `sincosf`, projection, Schur
    /// complement, task space) stays at the stated relative level (docs/PERFORMANCE.md).
    #[test]
    fn single_precision_model_agrees_with_double_precision() {
        let p64 = Params::<f64>::paper();
        let p32 = Params::<f32>::paper();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let (mut worst_mass, mut worst_bias, mut worst_b, mut worst_x) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let mut n = 0;
        while n < 500 {
            let mut q = crate::mission::paper_capture_configuration();
            q[0] += next(-1.0, 1.0);
            q[1] += next(-1.0, 1.0);
            for i in 2..6 {
                q[i] += next(-0.3, 0.3);
            }
            let Ok((q, _)) = close_from_left(&p64, &q, Elbow::Positive) else {
                continue;
            };
            let mut qd = RobotVector::<f64>::zeros();
            for i in 0..6 {
                qd[i] = next(-0.3, 0.3);
            }
            let (Ok(r64), Ok(r32)) = (
                reduced_model(&p64, &q, &qd),
                reduced_model(&p32, &q.map(|v| v as f32), &qd.map(|v| v as f32)),
            ) else {
                continue;
            };
            let qd64: RobotVector<f64> = segment(&r64.map.zd, 0);
            let qd32 = qd64.map(|v| v as f32);
            let (Ok(t64), Ok(t32)) = (
                task_model(&p64, &q, &qd64, &r64),
                task_model(&p32, &q.map(|v| v as f32), &qd32, &r32),
            ) else {
                continue;
            };
            worst_mass = worst_mass.max(rel(&t32.mass, &t64.mass));
            worst_bias = worst_bias.max(rel(&t32.bias, &t64.bias));
            worst_b = worst_b.max(rel(&r32.actuation, &r64.actuation));
            worst_x = worst_x.max((t32.x.map(f64::from) - t64.x).amax());
            n += 1;
        }
        assert!(
            // Measured: 1.6e-6, 1.0e-5, 6.7e-7 relative and 1.1e-6 m (inputs rounded to f32
            // included); the bounds leave a factor of about three.
            worst_mass < 5e-6 && worst_bias < 3e-5 && worst_b < 2e-6 && worst_x < 3e-6,
            "MX {worst_mass:e}, CX X' {worst_bias:e}, B {worst_b:e}, X {worst_x:e}"
        );
    }
}
