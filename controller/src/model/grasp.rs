//! The grasp's loads: the two grippers' wrenches on the target, split into the net wrench
//! (what moves the target) and the internal load (what only squeezes, shears or twists it).
//!
//! Each gripper is a rigid lock: it transmits a force `F_i` at its grip point `r_i` (the
//! target body points `(-dL, 0)` and `(+dR, 0)`) and a moment `M_i`. The net wrench about
//! the target's centre is `F = F_L + F_R`, `M = M_L + M_R + r_L x F_L + r_R x F_R`: three
//! equations in six loads, so in the plane two rigid grasps leave **three internal
//! components**. They are taken as the loads' departure from an even split (the symmetric
//! formulation of Uchiyama & Dauchez, "Symmetric kinematic formulation and non-master/slave
//! coordinated control of two-arm robots", Advanced Robotics 2(4), 1988):
//!
//! ```text
//! f_int = R(tht)^T (F_L - F_R) / 2     [axial (along the grip line, + = compression), shear]
//! m_int = (M_L - M_R) / 2              (twist: equal and opposite moments)
//! ```
//!
//! The map `(F_L, M_L, F_R, M_R) -> (F, M, f_int, m_int)` is invertible ([`recompose`]);
//! a load with zero net wrench is all internal, and an even split of a net wrench has none.

use nalgebra::Vector2;

use super::kinematics::{cross, rotate_by, unit, unrotate_by};
use super::params::Params;
use crate::real::{c, Real};

/// A planar wrench: force `[fx, fy]` (N, world frame) and moment (N m).
pub type Wrench<T> = [T; 3];

/// The grasp's loads at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct GraspLoads<T> {
    /// Left gripper's wrench on the target (force at its grip point, world frame).
    pub left: Wrench<T>,
    /// Right gripper's wrench on the target.
    pub right: Wrench<T>,
    /// Net wrench of both grippers on the target, about its centre (world frame).
    pub net: Wrench<T>,
    /// Internal load `[axial, shear, twist]` (N, N, N m; target frame; axial + = squeeze).
    pub internal: [T; 3],
}

impl<T: Real> GraspLoads<T> {
    /// Magnitude of the internal force `|f_int|` (N).
    pub fn internal_force(&self) -> T {
        (self.internal[0] * self.internal[0] + self.internal[1] * self.internal[1]).sqrt()
    }
    /// Magnitude of the internal moment `|m_int|` (N m).
    pub fn internal_moment(&self) -> T {
        self.internal[2].abs()
    }
}

/// World-frame grip points relative to the target centre at angle `tht`: `[r_L, r_R]`.
fn levers<T: Real>(p: &Params<T>, tht: T) -> [Vector2<T>; 2] {
    let axis = unit(tht);
    [
        rotate_by(&axis, &p.grip_left_offset()),
        rotate_by(&axis, &p.grip_right_offset()),
    ]
}

/// Decomposes the grippers' wrenches on the target (`left`, `right`: force at the grip
/// point, world frame, and moment) at target angle `tht`.
pub fn decompose<T: Real>(
    p: &Params<T>,
    tht: T,
    left: &Wrench<T>,
    right: &Wrench<T>,
) -> GraspLoads<T> {
    let [rl, rr] = levers(p, tht);
    let (fl, fr) = (
        Vector2::new(left[0], left[1]),
        Vector2::new(right[0], right[1]),
    );
    let f = fl + fr;
    let m = left[2] + right[2] + cross(&rl, &fl) + cross(&rr, &fr);
    let half = c::<T>(0.5);
    let fi = unrotate_by(&unit(tht), &((fl - fr) * half));
    GraspLoads {
        left: *left,
        right: *right,
        net: [f.x, f.y, m],
        internal: [fi.x, fi.y, (left[2] - right[2]) * half],
    }
}

/// The grippers' wrenches `(left, right)` that give the net wrench `net` and the internal
/// load `internal` at target angle `tht`: the inverse of [`decompose`].
pub fn recompose<T: Real>(
    p: &Params<T>,
    tht: T,
    net: &Wrench<T>,
    internal: &[T; 3],
) -> (Wrench<T>, Wrench<T>) {
    let [rl, rr] = levers(p, tht);
    let half = c::<T>(0.5);
    let f = Vector2::new(net[0], net[1]);
    let fi = rotate_by(&unit(tht), &Vector2::new(internal[0], internal[1]));
    let (fl, fr) = (f * half + fi, f * half - fi);
    // M_L + M_R = M - r_L x F_L - r_R x F_R, M_L - M_R = 2 m_int.
    let sum = net[2] - cross(&rl, &fl) - cross(&rr, &fr);
    (
        [fl.x, fl.y, sum * half + internal[2]],
        [fr.x, fr.y, sum * half - internal[2]],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64; 3], b: &[f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn recompose_inverts_decompose_and_the_internal_part_has_no_net_wrench() {
        let mut p = Params::<f64>::paper();
        p.grip_right = 0.7; // asymmetric on purpose
        for (k, tht) in [0.0, 0.4, -2.1].into_iter().enumerate() {
            let s = k as f64;
            let (left, right) = ([3.0 + s, -1.5, 0.7], [-2.0, 4.0 - s, -1.1]);
            let g = decompose(&p, tht, &left, &right);
            let (l, r) = recompose(&p, tht, &g.net, &g.internal);
            assert!(close(&l, &left) && close(&r, &right), "{l:?} {r:?}");
            // All internal, no net wrench.
            let (l, r) = recompose(&p, tht, &[0.0; 3], &g.internal);
            let pure = decompose(&p, tht, &l, &r);
            assert!(close(&pure.net, &[0.0; 3]) && close(&pure.internal, &g.internal));
            // All net, no internal: the even split.
            let (l, r) = recompose(&p, tht, &g.net, &[0.0; 3]);
            let even = decompose(&p, tht, &l, &r);
            assert!(close(&even.internal, &[0.0; 3]) && close(&even.net, &g.net));
        }
    }

    #[test]
    fn squeeze_and_twist_read_as_their_names() {
        let p = Params::<f64>::paper();
        // Target turned 90 deg: its x axis is world +y; left grip below, right above.
        let tht = core::f64::consts::FRAC_PI_2;
        // Both grippers push towards the centre with 10 N: compression, no net wrench.
        let g = decompose(&p, tht, &[0.0, 10.0, 0.0], &[0.0, -10.0, 0.0]);
        assert!(close(&g.internal, &[10.0, 0.0, 0.0]) && close(&g.net, &[0.0; 3]));
        // Equal and opposite moments: a twist of 3 N m.
        let g = decompose(&p, tht, &[0.0, 0.0, 3.0], &[0.0, 0.0, -3.0]);
        assert!(close(&g.internal, &[0.0, 0.0, 3.0]) && close(&g.net, &[0.0; 3]));
        assert_eq!((g.internal_force(), g.internal_moment()), (0.0, 3.0));
    }
}
