//! Free-floating dynamics of the robot before closure (paper Eq. 1):
//! `M(q) q'' + C(q, q') q' = tau + J^T F`.
//!
//! `M = sum_b (m_b Jv_b^T Jv_b + I_b Jw_b^T Jw_b)` over the carrier and the six links, and
//! the bias `C q' = sum_b m_b Jv_b^T (Jv_b' q')` (angular Jacobians are constant in the
//! plane, so they add no bias). The bias is checked against the Christoffel symbols of
//! `M(q)` by finite differences in the tests.

use nalgebra::{SMatrix, SVector, Vector2};

use super::kinematics::{arm_rates, perp, ArmFrame, Kinematics, RobotVector, Side, TH0};
use super::params::Params;
use crate::real::Real;

/// 9x9 matrix over the robot coordinates.
pub type RobotMatrix<T> = SMatrix<T, 9, 9>;

/// `M(q)` and `C(q, q') q'` at one state.
#[derive(Clone, Copy, Debug)]
pub struct FreeFloating<T: Real> {
    /// Generalized mass matrix `M(q)` (9x9, symmetric positive definite).
    pub mass: RobotMatrix<T>,
    /// Coriolis and centrifugal vector `C(q, q') q'`.
    pub bias: RobotVector<T>,
}

/// Mass, inertia, centre-of-mass position and velocity and angular rate of one body.
#[derive(Clone, Copy, Debug)]
pub struct BodyState<T: Real> {
    /// Mass (kg).
    pub mass: T,
    /// Inertia about the centre of mass (kg m^2).
    pub inertia: T,
    /// Centre of mass (m).
    pub position: Vector2<T>,
    /// Centre-of-mass velocity (m/s).
    pub velocity: Vector2<T>,
    /// Angle (rad).
    pub angle: T,
    /// Angular rate (rad/s).
    pub rate: T,
}

/// Evaluates `M(q)` and the bias `C(q, q') q'` in one pass over the bodies.
///
/// Accumulated in place, one update `m Jv^T Jv + I Jw^T Jw` per body on the lower
/// triangle (then mirrored): no 9x9 temporaries. The controller's step does not form
/// `M` at all (it projects body by body, `reduced::reduced_model`); this is the plant's
/// and the tests' free-floating model.
pub fn free_floating<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
) -> FreeFloating<T> {
    free_floating_of(p, &Kinematics::new(p, q), qd)
}

/// [`free_floating`] from kinematics already evaluated at `q`.
///
/// An arm's links move with the carrier's three coordinates and the arm's own three
/// joints only, so each arm's bodies are accumulated on those six coordinates (a 6x6
/// lower triangle, 21 entries instead of 45) and added to `M` once: the two arms do not
/// couple (`M`'s left-right block is zero).
pub fn free_floating_of<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    qd: &RobotVector<T>,
) -> FreeFloating<T> {
    let mut mass = RobotMatrix::zeros();
    let mut bias = RobotVector::zeros();
    // Carrier: its centroid is (x0, y0), its angle th0.
    mass[(0, 0)] = p.carrier_mass;
    mass[(1, 1)] = p.carrier_mass;
    mass[(TH0, TH0)] = p.carrier_inertia;
    for side in [Side::Left, Side::Right] {
        let frame = kin.arm(side);
        let rates = arm_rates(qd, side);
        let j = side.first_joint();
        // The arm's coordinates: x0, y0, th0, then its joints (ascending, so a lower
        // triangle maps onto the lower triangle).
        let coords = [0, 1, TH0, j, j + 1, j + 2];
        let mut block = SMatrix::<T, 6, 6>::zeros();
        let mut arm_bias = SVector::<T, 6>::zeros();
        for k in 1..=3 {
            let link = &p.links[side.first_link() + k - 1];
            let r = frame.point(k, &p.com_offset(side.first_link() + k - 1));
            // The body's Jacobian rows on the arm's coordinates: x0 and y0 move it as a
            // whole, th0 and joints 1..k turn it about their pivots (`point_jacobian`).
            let (mut vx, mut vy, mut jw) = (
                SVector::<T, 6>::zeros(),
                SVector::<T, 6>::zeros(),
                SVector::<T, 6>::zeros(),
            );
            vx[0] = T::one();
            vy[1] = T::one();
            for (i, pivot) in frame.pivot.iter().take(k + 1).enumerate() {
                let lever = perp(&(r - pivot));
                vx[2 + i] = lever.x;
                vy[2 + i] = lever.y;
                jw[2 + i] = T::one();
            }
            add_body(&mut block, link.mass, &vx, &vy, link.inertia, &jw);
            let a = frame.point_bias(&rates, k, &r);
            arm_bias += (vx * a.x + vy * a.y) * link.mass;
        }
        for (a, &ca) in coords.iter().enumerate() {
            bias[ca] += arm_bias[a];
            for (b, &cb) in coords.iter().enumerate().take(a + 1) {
                mass[(ca, cb)] += block[(a, b)];
            }
        }
    }
    mass.fill_upper_triangle_with_lower_triangle();
    FreeFloating { mass, bias }
}

/// `m += a (x x^T + y y^T) + b w w^T` on the lower triangle (mirrored once when the sum
/// is complete): one planar body's contribution, `m Jv^T Jv + I Jw^T Jw`, from its two
/// linear rows `x`, `y` and its angular row `w`, in one pass over the entries.
#[inline]
pub(crate) fn add_body<T: Real, const N: usize>(
    m: &mut SMatrix<T, N, N>,
    a: T,
    x: &SVector<T, N>,
    y: &SVector<T, N>,
    b: T,
    w: &SVector<T, N>,
) {
    // Constant trip counts with `i, j < N` from the ranges: unrolled, no bounds checks left.
    for j in 0..N {
        let (xj, yj, wj) = (a * x[j], a * y[j], b * w[j]);
        for i in j..N {
            m[(i, j)] += x[i] * xj + y[i] * yj + w[i] * wj;
        }
    }
}

/// The seven robot bodies (carrier, links 1..6) with their velocities, from the
/// kinematics alone (used for momentum and energy bookkeeping).
pub fn robot_bodies<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
) -> [BodyState<T>; 7] {
    let carrier = BodyState {
        mass: p.carrier_mass,
        inertia: p.carrier_inertia,
        position: Vector2::new(q[0], q[1]),
        velocity: Vector2::new(qd[0], qd[1]),
        angle: q[TH0],
        rate: qd[TH0],
    };
    let mut out = [carrier; 7];
    for side in [Side::Left, Side::Right] {
        let frame = ArmFrame::new(p, q, side);
        let rates = arm_rates(qd, side);
        for k in 1..=3 {
            let li = side.first_link() + k - 1;
            let r = frame.point(k, &p.com_offset(li));
            out[1 + li] = BodyState {
                mass: p.links[li].mass,
                inertia: p.links[li].inertia,
                position: r,
                velocity: frame.point_jacobian(k, &r) * qd,
                angle: frame.angle[k],
                rate: rates[k],
            };
        }
    }
    out
}
