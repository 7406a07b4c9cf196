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

/// Evaluates `M(q)` and the bias `C(q, q') q'`.
///
/// The controller's step does not form `M` at all (it projects body by body,
/// `reduced::reduced_model`); this is the plant's and the tests' free-floating model.
pub fn free_floating<T: Real>(
    p: &Params<T>,
    q: &RobotVector<T>,
    qd: &RobotVector<T>,
) -> FreeFloating<T> {
    free_floating_of(p, &Kinematics::new(p, q), qd)
}

/// [`free_floating`] from kinematics already evaluated at `q`: [`mass_matrix_of`] and
/// [`bias_of`], for the callers that need only one of them.
pub fn free_floating_of<T: Real>(
    p: &Params<T>,
    kin: &Kinematics<T>,
    qd: &RobotVector<T>,
) -> FreeFloating<T> {
    FreeFloating {
        mass: mass_matrix_of(p, kin),
        bias: bias_of(p, kin, qd),
    }
}

/// The robot coordinates an arm's bodies move with: `x0, y0, th0`, then the arm's joints
/// (ascending, so a lower triangle on them maps onto the lower triangle of `M`).
fn arm_coordinates(side: Side) -> [usize; 6] {
    let j = side.first_joint();
    [0, 1, TH0, j, j + 1, j + 2]
}

/// Link `k` (1..=3) of an arm: its centroid and its Jacobian rows `(vx, vy, w)` on the
/// arm's coordinates ([`arm_coordinates`]). `x0` and `y0` move it as a whole, `th0` and
/// joints `1..k` turn it about their pivots (`point_jacobian`).
#[inline]
fn link_rows<T: Real>(
    p: &Params<T>,
    frame: &ArmFrame<T>,
    k: usize,
) -> (Vector2<T>, [SVector<T, 6>; 3]) {
    let r = frame.point(k, &p.com_offset(frame.side.first_link() + k - 1));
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
    (r, [vx, vy, jw])
}

/// `M(q)` from kinematics already evaluated at `q`.
///
/// Accumulated in place, one update `m Jv^T Jv + I Jw^T Jw` per body on the lower
/// triangle (then mirrored): no 9x9 temporaries. An arm's links move with the carrier's
/// three coordinates and the arm's own three joints only, so each arm's bodies are
/// accumulated on those six coordinates (a 6x6 lower triangle, 21 entries instead of 45)
/// and added to `M` once: the two arms do not couple (`M`'s left-right block is zero).
pub fn mass_matrix_of<T: Real>(p: &Params<T>, kin: &Kinematics<T>) -> RobotMatrix<T> {
    let mut mass = RobotMatrix::zeros();
    // Carrier: its centroid is (x0, y0), its angle th0.
    mass[(0, 0)] = p.carrier_mass;
    mass[(1, 1)] = p.carrier_mass;
    mass[(TH0, TH0)] = p.carrier_inertia;
    for side in [Side::Left, Side::Right] {
        let frame = kin.arm(side);
        let mut block = SMatrix::<T, 6, 6>::zeros();
        // Link k moves with x0, y0, th0 and joints 1..k: its rows are zero past 3 + k.
        // Three calls with constant `k` rather than a loop, so that each `add_body` is
        // unrolled over its own block size.
        let mut add_link = |k: usize| {
            let link = &p.links[side.first_link() + k - 1];
            let (_, [vx, vy, jw]) = link_rows(p, frame, k);
            add_body(&mut block, 3 + k, link.mass, &vx, &vy, link.inertia, &jw);
        };
        add_link(1);
        add_link(2);
        add_link(3);
        let coords = arm_coordinates(side);
        for (a, &ca) in coords.iter().enumerate() {
            for (b, &cb) in coords.iter().enumerate().take(a + 1) {
                mass[(ca, cb)] += block[(a, b)];
            }
        }
    }
    mass.fill_upper_triangle_with_lower_triangle();
    mass
}

/// The bias `C(q, q') q' = sum_b m_b Jv_b^T (Jv_b' q')` from kinematics already evaluated
/// at `q` (the carrier adds none: its Jacobian is constant).
pub fn bias_of<T: Real>(p: &Params<T>, kin: &Kinematics<T>, qd: &RobotVector<T>) -> RobotVector<T> {
    let mut bias = RobotVector::zeros();
    for side in [Side::Left, Side::Right] {
        let frame = kin.arm(side);
        let rates = arm_rates(qd, side);
        let mut arm_bias = SVector::<T, 6>::zeros();
        for k in 1..=3 {
            let link = &p.links[side.first_link() + k - 1];
            let (r, [vx, vy, _]) = link_rows(p, frame, k);
            let a = frame.point_bias(&rates, k, &r);
            arm_bias += (vx * a.x + vy * a.y) * link.mass;
        }
        for (a, &ca) in arm_coordinates(side).iter().enumerate() {
            bias[ca] += arm_bias[a];
        }
    }
    bias
}

/// `m += a (x x^T + y y^T) + b w w^T` on the lower triangle (mirrored once when the sum
/// is complete): one planar body's contribution, `m Jv^T Jv + I Jw^T Jw`, from its two
/// linear rows `x`, `y` and its angular row `w`, in one pass over the entries. The rows are
/// zero past their first `active` entries, so only the leading `active x active` block
/// changes (the skipped terms are exact zeros: the sum is the same to the bit).
#[inline(always)]
pub(crate) fn add_body<T: Real, const N: usize>(
    m: &mut SMatrix<T, N, N>,
    active: usize,
    a: T,
    x: &SVector<T, N>,
    y: &SVector<T, N>,
    b: T,
    w: &SVector<T, N>,
) {
    // Trip counts bounded by `N` (`active` is a constant of the unrolled caller), `i, j < N`
    // from the ranges: no bounds checks left.
    let n = active.min(N);
    for j in 0..n {
        let (xj, yj, wj) = (a * x[j], a * y[j], b * w[j]);
        for i in j..n {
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
