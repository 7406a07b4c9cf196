//! Planar forward kinematics of the carrier, both arms and the target.
//!
//! Every point of interest lies on a serial chain of rigid bodies with relative revolute
//! coordinates: carrier (angle `th0`), then links 1-3 (left) or 4-6 (right). For such a
//! chain the Jacobian column of an angle coordinate is the perpendicular of the lever arm
//! from that coordinate's pivot, and the acceleration bias `J' q'` is the sum of the
//! centripetal terms `-w_i^2 (next_i - pivot_i)` of the bodies on the path. Both are
//! checked against finite differences in the tests.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};

use super::params::Params;
use crate::real::Real;

/// Robot generalized coordinates `q = [x0, y0, th0, th1..th6]` (paper Eq. 1).
pub type RobotVector<T> = SVector<T, 9>;
/// Target coordinates `qt = [xt, yt, tht]`.
pub type TargetVector<T> = Vector3<T>;
/// A 2x9 point Jacobian with respect to `q`.
pub type PointJacobian<T> = SMatrix<T, 2, 9>;

/// Index of `th0` in `q`.
pub const TH0: usize = 2;

/// Which arm.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Side {
    /// Links 1-3, joints `th1..th3`, shoulder O1.
    #[default]
    Left,
    /// Links 4-6, joints `th4..th6`, shoulder O4.
    Right,
}

impl Side {
    /// Index in `q` of this arm's first joint angle.
    pub const fn first_joint(self) -> usize {
        match self {
            Side::Left => 3,
            Side::Right => 6,
        }
    }
    /// Index in `Params::links` of this arm's first link.
    pub const fn first_link(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 3,
        }
    }
}

/// Entries `start..start + N` of `v` as an owned vector. Panic-free (out-of-range entries
/// read as zero), unlike `fixed_rows().into_owned()`, whose iterator path keeps a panic in
/// the flight binary.
#[inline]
pub fn segment<T: Real, const N: usize, const M: usize>(
    v: &SVector<T, M>,
    start: usize,
) -> SVector<T, N> {
    SVector::from_fn(|i, _| v.get(start + i).copied().unwrap_or_else(T::zero))
}

/// The `R x C` block of `m` at `(r0, c0)` as an owned matrix (panic-free, see [`segment`]).
#[inline]
pub fn block<T: Real, const R: usize, const C: usize, const R2: usize, const C2: usize>(
    m: &SMatrix<T, R2, C2>,
    r0: usize,
    c0: usize,
) -> SMatrix<T, R, C> {
    SMatrix::from_fn(|i, j| m.get((r0 + i, c0 + j)).copied().unwrap_or_else(T::zero))
}

/// Unit vector at angle `a`.
#[inline]
pub fn unit<T: Real>(a: T) -> Vector2<T> {
    let (s, co) = a.sincos();
    Vector2::new(co, s)
}

/// `r` rotated by the angle whose unit vector is `u = (cos a, sin a)`: the rotation of
/// [`rotate`] without evaluating the angle's sine and cosine again.
#[inline]
pub fn rotate_by<T: Real>(u: &Vector2<T>, r: &Vector2<T>) -> Vector2<T> {
    Vector2::new(u.x * r.x - u.y * r.y, u.y * r.x + u.x * r.y)
}

/// `r` rotated by minus the angle of the unit vector `u` (`R(a)^T r`).
#[inline]
pub fn unrotate_by<T: Real>(u: &Vector2<T>, r: &Vector2<T>) -> Vector2<T> {
    Vector2::new(u.x * r.x + u.y * r.y, u.x * r.y - u.y * r.x)
}

/// `v` rotated by +90 degrees (`k x v` in the plane).
#[inline]
pub fn perp<T: Real>(v: &Vector2<T>) -> Vector2<T> {
    Vector2::new(-v.y, v.x)
}

/// `a x b` (z component).
#[inline]
pub fn cross<T: Real>(a: &Vector2<T>, b: &Vector2<T>) -> T {
    a.x * b.y - a.y * b.x
}

/// Vector `r` given in a frame at angle `a`, expressed in the parent frame.
#[inline]
pub fn rotate<T: Real>(a: T, r: &Vector2<T>) -> Vector2<T> {
    rotate_by(&unit(a), r)
}

/// Absolute angles and joint positions of one arm at one configuration.
///
/// Body 0 is the carrier, bodies 1-3 the arm's links. `pivot[0]` is the carrier centroid
/// O0, `pivot[k]` the proximal joint of link k, `pivot[4]` the end of link 3 (the
/// end-effector). `axis[k] = (cos, sin)` of `angle[k]`: each body's rotation is evaluated
/// once, here, and every point, Jacobian and bias of the step reuses it.
#[derive(Clone, Copy, Debug, Default)]
pub struct ArmFrame<T: Real> {
    /// Which arm.
    pub side: Side,
    /// Absolute angle of body k (k = 0 carrier, 1..3 links).
    pub angle: [T; 4],
    /// Unit vector of body k's x axis, `(cos angle[k], sin angle[k])`.
    pub axis: [Vector2<T>; 4],
    /// Pivots: O0, shoulder, elbow, wrist, end-effector.
    pub pivot: [Vector2<T>; 5],
}

impl<T: Real> ArmFrame<T> {
    /// Forward kinematics of one arm.
    pub fn new(p: &Params<T>, q: &RobotVector<T>, side: Side) -> Self {
        Self::with_carrier_axis(p, q, side, &unit(q[TH0]))
    }

    /// Forward kinematics of one arm, given the carrier's axis `unit(th0)` (shared by both
    /// arms: four sine-cosine pairs per arm, the mount direction and links 1-3).
    pub fn with_carrier_axis(
        p: &Params<T>,
        q: &RobotVector<T>,
        side: Side,
        carrier: &Vector2<T>,
    ) -> Self {
        let z = Vector2::zeros();
        let mut f = Self {
            side,
            angle: [T::zero(); 4],
            axis: [z; 4],
            pivot: [z; 5],
        };
        f.set_with_carrier_axis(p, q, side, carrier);
        f
    }

    /// [`ArmFrame::with_carrier_axis`] written in place, entry by entry (a frame returned
    /// and moved is a 92-byte `memcpy` on the Cortex-M4F).
    pub fn set_with_carrier_axis(
        &mut self,
        p: &Params<T>,
        q: &RobotVector<T>,
        side: Side,
        carrier: &Vector2<T>,
    ) {
        let j = side.first_joint();
        let l = side.first_link();
        let mount = match side {
            Side::Left => p.mount_angle_left,
            Side::Right => p.mount_angle_right,
        };
        let a0 = q[TH0];
        let a1 = a0 + q[j];
        let a2 = a1 + q[j + 1];
        let a3 = a2 + q[j + 2];
        self.side = side;
        self.angle = [a0, a1, a2, a3];
        self.axis[0] = *carrier;
        self.axis[1] = unit(a1);
        self.axis[2] = unit(a2);
        self.axis[3] = unit(a3);
        let o0 = Vector2::new(q[0], q[1]);
        self.pivot[0] = o0;
        self.pivot[1] = o0 + unit(a0 + mount) * p.mount_radius;
        self.pivot[2] = self.pivot[1] + self.axis[1] * p.links[l].length;
        self.pivot[3] = self.pivot[2] + self.axis[2] * p.links[l + 1].length;
        self.pivot[4] = self.pivot[3] + self.axis[3] * p.links[l + 2].length;
    }

    /// The same arm seen from the carrier frame (origin O0, x along the carrier's x0 axis):
    /// the forward kinematics of `q` with `x0 = y0 = th0 = 0`, by rotating this frame
    /// instead of re-evaluating it.
    pub fn in_carrier_frame(&self) -> Self {
        let u0 = self.axis[0];
        let o0 = self.pivot[0];
        let a0 = self.angle[0];
        Self {
            side: self.side,
            angle: self.angle.map(|a| a - a0),
            axis: self.axis.map(|u| unrotate_by(&u0, &u)),
            pivot: self.pivot.map(|p| unrotate_by(&u0, &(p - o0))),
        }
    }

    /// The end-effector (end of the arm's last link).
    pub fn end_effector(&self) -> Vector2<T> {
        self.pivot[4]
    }

    /// Position of a point fixed in body `k` (0..=3), given by its offset from the body's
    /// pivot in the body's own frame.
    pub fn point(&self, k: usize, offset: &Vector2<T>) -> Vector2<T> {
        let k = k.min(3);
        self.pivot[k] + rotate_by(&self.axis[k], offset)
    }

    /// Jacobian of the world point `r` fixed in body `k` with respect to `q` (2x9).
    pub fn point_jacobian(&self, k: usize, r: &Vector2<T>) -> PointJacobian<T> {
        let k = k.min(3);
        let mut jac = PointJacobian::zeros();
        jac[(0, 0)] = T::one();
        jac[(1, 1)] = T::one();
        let col = |i: usize| {
            if i == 0 {
                TH0
            } else {
                self.side.first_joint() + i - 1
            }
        };
        // `get_mut`: the column is computed, and a checked index would keep a panic path.
        for (i, pivot) in self.pivot.iter().take(k + 1).enumerate() {
            let lever = perp(&(r - pivot));
            if let Some(x) = jac.get_mut((0, col(i))) {
                *x = lever.x;
            }
            if let Some(y) = jac.get_mut((1, col(i))) {
                *y = lever.y;
            }
        }
        jac
    }

    /// Acceleration bias `J' q'` of the world point `r` fixed in body `k`, from the bodies'
    /// absolute angular rates (see [`arm_rates`]).
    pub fn point_bias(&self, rates: &[T; 4], k: usize, r: &Vector2<T>) -> Vector2<T> {
        let k = k.min(3);
        let mut a = Vector2::zeros();
        // Body i spans pivot[i] -> pivot[i + 1]; the last one on the path ends at r.
        for i in 0..4 {
            if i > k {
                break;
            }
            let next = if i == k { *r } else { self.pivot[i + 1] };
            a -= (next - self.pivot[i]) * (rates[i] * rates[i]);
        }
        a
    }
}

/// Both arms at one configuration with every rotation evaluated once: nine sine-cosine
/// pairs (the carrier, each arm's mount direction and its three links). The target's
/// rotation is that of link 3 (the lock), so it needs none of its own.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kinematics<T: Real> {
    /// Links 1-3.
    pub left: ArmFrame<T>,
    /// Links 4-6.
    pub right: ArmFrame<T>,
}

impl<T: Real> Kinematics<T> {
    /// Forward kinematics of both arms.
    pub fn new(p: &Params<T>, q: &RobotVector<T>) -> Self {
        let carrier = unit(q[TH0]);
        Self {
            left: ArmFrame::with_carrier_axis(p, q, Side::Left, &carrier),
            right: ArmFrame::with_carrier_axis(p, q, Side::Right, &carrier),
        }
    }

    /// [`Kinematics::new`] in place: each arm's frame returned straight into its field (the
    /// whole built on the stack and moved is a 184-byte `memcpy`, about 230 instructions a
    /// step on the Cortex-M4F).
    pub fn set(&mut self, p: &Params<T>, q: &RobotVector<T>) {
        let carrier = unit(q[TH0]);
        self.left.set_with_carrier_axis(p, q, Side::Left, &carrier);
        self.right
            .set_with_carrier_axis(p, q, Side::Right, &carrier);
    }

    /// The frame of one arm.
    pub fn arm(&self, side: Side) -> &ArmFrame<T> {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
        }
    }
}

/// Absolute angular rates of the carrier and the arm's three links.
pub fn arm_rates<T: Real>(qd: &RobotVector<T>, side: Side) -> [T; 4] {
    let j = side.first_joint();
    let w0 = qd[TH0];
    let w1 = w0 + qd[j];
    let w2 = w1 + qd[j + 1];
    [w0, w1, w2, w2 + qd[j + 2]]
}

/// Row `k` of the angular Jacobian: `w_k = sum` of the rates of `th0` and the arm's joints
/// up to link `k` (k = 0 carrier, 1..=3 links).
pub fn angular_jacobian<T: Real>(side: Side, k: usize) -> SMatrix<T, 1, 9> {
    let mut row = SMatrix::<T, 1, 9>::zeros();
    row[TH0] = T::one();
    for i in 1..=k.min(3) {
        row[side.first_joint() + i - 1] = T::one();
    }
    row
}

/// The target as a body of its own at pose `qt`, its rotation evaluated once (the
/// plant's view; the controller's reduced model takes the target's rotation from link 3).
#[derive(Clone, Copy, Debug)]
pub struct TargetFrame<T: Real> {
    /// Centre of mass `(xt, yt)`.
    pub origin: Vector2<T>,
    /// Angle `tht`.
    pub angle: T,
    /// `(cos tht, sin tht)`.
    pub axis: Vector2<T>,
}

impl<T: Real> TargetFrame<T> {
    /// The frame at `qt = [xt, yt, tht]`.
    pub fn new(qt: &TargetVector<T>) -> Self {
        Self {
            origin: Vector2::new(qt.x, qt.y),
            angle: qt.z,
            axis: unit(qt.z),
        }
    }

    /// World position of the point at body offset `b`.
    pub fn point(&self, b: &Vector2<T>) -> Vector2<T> {
        self.origin + rotate_by(&self.axis, b)
    }

    /// Jacobian (2x3) of the point at body offset `b` with respect to `qt`.
    pub fn point_jacobian(&self, b: &Vector2<T>) -> SMatrix<T, 2, 3> {
        let lever = perp(&rotate_by(&self.axis, b));
        SMatrix::<T, 2, 3>::new(T::one(), T::zero(), lever.x, T::zero(), T::one(), lever.y)
    }

    /// Acceleration bias of the point at body offset `b` at angular rate `w` (centripetal).
    pub fn point_bias(&self, w: T, b: &Vector2<T>) -> Vector2<T> {
        -rotate_by(&self.axis, b) * (w * w)
    }
}

/// A point fixed in the target at body offset `b`: world position.
pub fn target_point<T: Real>(qt: &TargetVector<T>, b: &Vector2<T>) -> Vector2<T> {
    TargetFrame::new(qt).point(b)
}

/// Jacobian (2x3) of the target point at body offset `b` with respect to `qt`.
pub fn target_point_jacobian<T: Real>(qt: &TargetVector<T>, b: &Vector2<T>) -> SMatrix<T, 2, 3> {
    TargetFrame::new(qt).point_jacobian(b)
}

/// Acceleration bias of the target point at body offset `b` (centripetal).
pub fn target_point_bias<T: Real>(
    qt: &TargetVector<T>,
    qtd: &TargetVector<T>,
    b: &Vector2<T>,
) -> Vector2<T> {
    TargetFrame::new(qt).point_bias(qtd.z, b)
}

/// Body offsets of the target's special points.
impl<T: Real> Params<T> {
    /// Left grip point in the target frame, `(-dL, 0)`.
    pub fn grip_left_offset(&self) -> Vector2<T> {
        Vector2::new(-self.grip_left, T::zero())
    }
    /// Right grip point in the target frame, `(+dR, 0)`.
    pub fn grip_right_offset(&self) -> Vector2<T> {
        Vector2::new(self.grip_right, T::zero())
    }
    /// Plug tip `Bt` in the target frame, `(0, -lp)`.
    pub fn plug_offset(&self) -> Vector2<T> {
        Vector2::new(T::zero(), -self.plug_length)
    }
    /// Offset of link `k` centre of mass in its own frame.
    pub fn com_offset(&self, link: usize) -> Vector2<T> {
        Vector2::new(self.links[link.min(5)].com, T::zero())
    }
}
