//! Internal-force (squeeze) regulation: the preferred torque `tau_pref` that the
//! distribution projects on the null space of the actuation map `B` (4x7), so that the
//! grasp's internal load ([`crate::model::grasp`]) tracks a setpoint within a band.
//!
//! Seven actuators for four task coordinates leave three internal coordinates, and two
//! rigid grasps in the plane leave three internal load components: the null space sets
//! the internal load, and nothing else (the accelerations, hence the net wrench on the
//! target, do not change).
//!
//! **Estimate** (the controller's model): the accelerations the minimum-norm torques give
//! (the reduced model); the right arm's joint equations give the right gripper's wrench
//! on the target, `W_R = J_R^-T (tau_R - Q_R)` (`J_R`: the right end-effector's 3x3
//! Jacobian in `th4..th6`, position and angle; `Q_R` the arm's own inertial forces); the
//! target's Newton-Euler equations with the measured contact force give the net wrench,
//! `F = mt a_t - f_c`, `M = It alpha_t - r_tip x f_c`; the left gripper's is the rest.
//!
//! **Command**, exact on the null space: with the accelerations unchanged, a null-space
//! change `dtau` changes only the right arm's balance, `dW_R = J_R^-T dtau_R`, and with it
//! the internal load by `d w_int = D dW_R`, `D` from the decomposition with the net wrench
//! held. With `K = [0 | D J_R^-T]` (3x7) and the projector `P = I - B^T (B B^T)^-1 B`,
//! the smallest `tau_pref` (in the null space) with `K P tau_pref = e` is
//! `tau_pref = (K P)^T ((K P)(K P)^T)^-1 e`, `e` the step from the estimate to the band.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3, Vector4};

use crate::model::grasp::{decompose, GraspLoads};
use crate::model::kinematics::{
    arm_rates, cross, perp, rotate_by, segment, unit, Kinematics, RobotVector, Side,
};
use crate::model::{Params, ReducedModel};
use crate::real::{c, Real};

/// Squeeze regulation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct SqueezeConfig<T> {
    /// Regulate (`false`: the minimum-norm distribution, the paper's).
    pub enabled: bool,
    /// Internal load setpoint `[axial (+ = squeeze), shear, twist]` (N, N, N m).
    pub setpoint: [T; 3],
    /// Half-widths of the band around the setpoint: `[|f_int - f_set| (N), |m_int - m_set|
    /// (N m)]`; inside it the distribution is left at minimum norm.
    pub band: [T; 2],
}

impl<T: Real> SqueezeConfig<T> {
    /// Off, setpoint 0, band 1 N and 1 N m (the paper's distribution).
    pub fn off() -> Self {
        Self {
            enabled: false,
            setpoint: [T::zero(); 3],
            band: [T::one(); 2],
        }
    }
}

/// What the regulator computed in one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Squeeze<T: Real> {
    /// The preference for the distribution (in the null space of `B`).
    pub tau_pref: SVector<T, 7>,
    /// The estimated internal load of the minimum-norm torques.
    pub estimate: [T; 3],
    /// The internal load commanded (the estimate brought into the band).
    pub commanded: [T; 3],
}

/// The point of the band (a disc in force, an interval in moment) nearest `w`.
fn into_band<T: Real>(cfg: &SqueezeConfig<T>, w: &[T; 3]) -> [T; 3] {
    let s = &cfg.setpoint;
    let d = Vector2::new(w[0] - s[0], w[1] - s[1]);
    let n = d.norm();
    let d = if n > cfg.band[0] {
        d * (cfg.band[0] / n)
    } else {
        d
    };
    let m = (w[2] - s[2]).max(-cfg.band[1]).min(cfg.band[1]);
    [s[0] + d.x, s[1] + d.y, s[2] + m]
}

/// The internal load of the torques `tau` by the controller's model (module docs), with
/// the contact force `fe` along the carrier's insertion axis: the accelerations `tau`
/// gives (`Mh qL'' = Ah tau - bh`, `z'' = G qL'' + G' qL'`), the target's Newton-Euler
/// equations for the net wrench, the right arm's joint equations for its gripper.
pub fn estimate<T: Real>(
    p: &Params<T>,
    red: &ReducedModel<T>,
    tau: &SVector<T, 7>,
    fe: T,
) -> Option<GraspLoads<T>> {
    let kin = &red.kinematics;
    let map = &red.map;
    let tht = map.qt.z;
    let f_c = rotate_by(&kin.left.axis[0], &Vector2::new(T::zero(), fe));
    let axis = unit(tht);
    let r_tip = rotate_by(&axis, &p.plug_offset());
    // The contact pair's generalized force on qL: `f_c` on the plug tip (through the
    // target's rows of G), `-f_c` on the carrier at the same point.
    let tip = Vector2::new(map.qt.x, map.qt.y) + r_tip;
    let on_target = Vector3::new(f_c.x, f_c.y, cross(&r_tip, &f_c));
    let g_t: SMatrix<T, 3, 6> = map.g.fixed_view::<3, 6>(9, 0).into_owned();
    let mut contact = g_t.tr_mul(&on_target);
    contact[0] -= f_c.x;
    contact[1] -= f_c.y;
    contact[2] -= cross(&(tip - kin.left.pivot[0]), &f_c);
    let qldd = red.mh.cholesky()?.solve(&(red.ah * tau - red.bh + contact));
    let zdd = map.g * qldd + map.bias;
    // The right arm's inertial generalized forces on th4..th6 (bodies 4-6).
    let right = &kin.right;
    let qd: RobotVector<T> = segment(&map.zd, 0);
    let rates = arm_rates(&qd, Side::Right);
    let mut inertial = Vector3::zeros();
    for k in 1..=3 {
        let li = Side::Right.first_link() + k - 1;
        let link = p.links.get(li)?;
        let r = right.point(k, &p.com_offset(li));
        let mut a = Vector2::new(zdd[0], zdd[1]) + right.point_bias(&rates, k, &r);
        let mut alpha = zdd[2];
        a += perp(&(r - right.pivot[0])) * zdd[2];
        for j in 1..=k {
            let qj = *zdd.get(Side::Right.first_joint() + j - 1)?;
            a += perp(&(r - *right.pivot.get(j)?)) * qj;
            alpha += qj;
        }
        for j in 1..=k {
            let lever = perp(&(r - *right.pivot.get(j)?));
            inertial[j - 1] += (a.x * lever.x + a.y * lever.y) * link.mass + alpha * link.inertia;
        }
    }
    // Q = tau_R + J_R^T lambda_R, W_R = -lambda_R = J_R^-T (tau_R - Q).
    let jt_inv = right_jacobian(kin)?.try_inverse()?.transpose();
    let w_r = jt_inv * (Vector3::new(tau[4], tau[5], tau[6]) - inertial);
    // The target: F_L + F_R + f_c = mt a_t, moments about its centre likewise.
    let f_net = Vector2::new(zdd[9], zdd[10]) * p.target_mass - f_c;
    let m_net = zdd[11] * p.target_inertia - cross(&r_tip, &f_c);
    let (f_r, m_r) = (Vector2::new(w_r.x, w_r.y), w_r.z);
    let f_l = f_net - f_r;
    let (r_l, r_r) = (
        rotate_by(&axis, &p.grip_left_offset()),
        rotate_by(&axis, &p.grip_right_offset()),
    );
    let m_l = m_net - m_r - cross(&r_l, &f_l) - cross(&r_r, &f_r);
    Some(decompose(
        p,
        tht,
        &[f_l.x, f_l.y, m_l],
        &[f_r.x, f_r.y, m_r],
    ))
}

/// `J_R`: the right end-effector's position and angle in `th4..th6` (3x3).
fn right_jacobian<T: Real>(kin: &Kinematics<T>) -> Option<Matrix3<T>> {
    let right = &kin.right;
    let ee = right.end_effector();
    let l = |i: usize| right.pivot.get(i).map(|pv| perp(&(ee - pv)));
    let (l1, l2, l3) = (l(1)?, l(2)?, l(3)?);
    let o = T::one();
    Some(Matrix3::new(l1.x, l2.x, l3.x, l1.y, l2.y, l3.y, o, o, o))
}

/// The regulator: `tau_pref` for the task's generalized force `tau_c` under the actuation
/// map `b`, the contact force `fe` and the target at angle `tht`; `None` when a matrix on
/// the way is singular (the distribution then stays at minimum norm).
// Out of line: its temporaries take stack only on the steps that call it (the
// step's frame would otherwise hold them on every step; docs/PERFORMANCE.md).
#[inline(never)]
pub fn regulate<T: Real>(
    cfg: &SqueezeConfig<T>,
    p: &Params<T>,
    red: &ReducedModel<T>,
    tau_c: &Vector4<T>,
    fe: T,
) -> Option<Squeeze<T>> {
    let (kin, tht, b) = (&red.kinematics, red.map.qt.z, &red.actuation);
    // X = (B B^T)^-1 B (4x7): the minimum-norm torques are X^T tau_c, the projector
    // P = I - B^T X.
    let chol = (b * b.transpose()).cholesky()?;
    let x = chol.solve(b);
    let tau0 = x.tr_mul(tau_c);
    let est = estimate(p, red, &tau0, fe)?.internal;
    let commanded = into_band(cfg, &est);
    let e = Vector3::new(
        commanded[0] - est[0],
        commanded[1] - est[1],
        commanded[2] - est[2],
    );
    let zero = T::zero();
    if e.x == zero && e.y == zero && e.z == zero {
        return Some(Squeeze {
            tau_pref: SVector::zeros(),
            estimate: est,
            commanded,
        });
    }
    // K_R = D J_R^-T: d f_int = -R^T dF_R, d m_int = (r_L - r_R) x dF_R / 2 - dM_R.
    let axis = unit(tht);
    let a = rotate_by(&axis, &(p.grip_left_offset() - p.grip_right_offset()));
    let half = c::<T>(0.5);
    let d = Matrix3::new(
        -axis.x,
        -axis.y,
        zero,
        axis.y,
        -axis.x,
        zero,
        -a.y * half,
        a.x * half,
        -T::one(),
    );
    let k_r = d * right_jacobian(kin)?.try_inverse()?.transpose();
    // K P = K - (K B^T) X, K = [0 | K_R].
    let b_r: SMatrix<T, 4, 3> = b.fixed_view::<4, 3>(0, 4).into_owned();
    let kb = k_r * b_r.transpose();
    let mut kp: SMatrix<T, 3, 7> = -(kb * x);
    for i in 0..3 {
        for j in 0..3 {
            kp[(i, 4 + j)] += k_r[(i, j)];
        }
    }
    let y = (kp * kp.transpose()).cholesky()?.solve(&e);
    Some(Squeeze {
        tau_pref: kp.tr_mul(&y),
        estimate: est,
        commanded,
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::mission::paper_capture_configuration;
    use crate::model::{close_from_left, reduced_model, Elbow, RobotVector};

    #[test]
    fn the_preference_moves_the_estimate_to_the_band_and_stays_in_the_null_space() {
        let p = Params::<f64>::paper();
        let (q, _) = close_from_left(&p, &paper_capture_configuration(), Elbow::Positive).unwrap();
        let red = reduced_model(&p, &q, &RobotVector::zeros()).unwrap();
        let b = red.actuation;
        let tau_c = Vector4::new(3.0, -20.0, 8.0, 2.0);
        let cfg = SqueezeConfig {
            enabled: true,
            setpoint: [0.0, 0.0, 0.0],
            band: [0.5, 0.25],
        };
        let fe = 30.0;
        let s = regulate(&cfg, &p, &red, &tau_c, fe).unwrap();
        assert!((b * s.tau_pref).norm() < 1e-9, "null space");
        let tau0 = crate::distribution::distribute(
            &b,
            &tau_c,
            None,
            &[f64::NEG_INFINITY; 7],
            &[f64::INFINITY; 7],
            None,
        )
        .unwrap()
        .torques;
        let before = estimate(&p, &red, &tau0, fe).unwrap();
        let after = estimate(&p, &red, &(tau0 + s.tau_pref), fe).unwrap();
        for i in 0..3 {
            assert!((before.internal[i] - s.estimate[i]).abs() < 1e-9);
        }
        for i in 0..3 {
            assert!(
                (after.internal[i] - s.commanded[i]).abs() < 1e-9,
                "{after:?}"
            );
            // The net wrench is the contact's, before and after.
            assert!((after.net[i] - before.net[i]).abs() < 1e-9);
        }
        let f = after.internal_force();
        assert!(f <= 0.5 + 1e-9 && after.internal_moment() <= 0.25 + 1e-9);
        assert!(
            before.internal_force() > 0.5 || before.internal_moment() > 0.25,
            "the case must need regulation: {before:?}"
        );
        // Inside the band: no preference.
        let wide = SqueezeConfig {
            band: [1e9, 1e9],
            ..cfg
        };
        let none = regulate(&wide, &p, &red, &tau_c, fe).unwrap();
        assert_eq!(none.tau_pref, SVector::<f64, 7>::zeros());
    }
}
