//! The three-stage docking mission (paper Section 4, notes Section 7): the planned task
//! trajectory `Xd, Xd', Xd''` and the desired insertion force `Fyd`, as pure functions of
//! the time since capture.
//!
//! | stage | time | `Xd3 = yBt` | `Fyd` |
//! |---|---|---|---|
//! | 1 stabilization | `0 <= t < 5` | 2.9289 | 0 |
//! | 2 closing | `5 <= t < 15` | `2.929 - 2.164 (t - 5) / 10` | 0, then `0.008 (t - 10)^4` from 10 s |
//! | 3 docking | `15 <= t <= 25` | `0.7646 - 0.4 (t - 15) / 10` | `80 (0.7646 - Xd3)` |
//!
//! `Xd1 = 10 deg`, `Xd2 = Xd4 = 0` throughout. After 25 s the reference holds.
//!
//! The smoothed profile (**ours**) joins the stage end points 2.9289 (5 s) -> 0.7646 (15 s)
//! -> 0.3646 (reached at `25 - blend/2` s) with straight lines and rounds each velocity
//! corner with a quintic smootherstep of the velocity over `blend` seconds centred on the
//! corner, so the plug is at full depth and at rest at 25 s. The blend is
//! antisymmetric, so outside the windows the smoothed line coincides with the straight one;
//! inside, it deviates by at most `0.078 |dv| blend`. Its force profile is
//! `Ke max(0, ye - Xd3)`, continuous.

use crate::config::{MissionConfig, Profile};
use crate::real::{c, Real};

/// Mission stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Stage {
    /// Stage 1: calm the closed chain (impedance loop off).
    Stabilize = 1,
    /// Stage 2: carry the plug to the jack.
    Close = 2,
    /// Stage 3: insert it with a controlled force.
    Dock = 3,
}

/// The reference at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<T> {
    /// Stage.
    pub stage: Stage,
    /// `Xd`.
    pub x: [T; 4],
    /// `Xd'`.
    pub xd: [T; 4],
    /// `Xd''`.
    pub xdd: [T; 4],
    /// Desired insertion force `Fyd` (N).
    pub force: T,
}

/// Stage boundaries (s).
pub const STAGE_2_START: f64 = 5.0;
/// Start of stage 3 (s).
pub const STAGE_3_START: f64 = 15.0;
/// End of the mission (s).
pub const MISSION_END: f64 = 25.0;
/// Carrier attitude held throughout (deg).
pub const CARRIER_ATTITUDE_DEG: f64 = 10.0;
/// Plug height during stage 1 (m).
pub const Y_STAGE_1: f64 = 2.9289;
/// Plug height at the end of the mission: fully inserted (m).
pub const Y_END: f64 = 0.3646;

/// The paper's configuration at capture, `q = [0.3 m, 0.3 m, 10, 120, -60, -60, 60, 60, 60 deg]`
/// (notes Section 4). Its right arm is 1.8 mm off the lock; close it with
/// [`crate::model::close_from_left`].
pub fn paper_capture_configuration<T: Real>() -> crate::model::RobotVector<T> {
    let d = core::f64::consts::PI / 180.0;
    crate::model::RobotVector::from(
        [
            0.3,
            0.3,
            10.0 * d,
            120.0 * d,
            -60.0 * d,
            -60.0 * d,
            60.0 * d,
            60.0 * d,
            60.0 * d,
        ]
        .map(c::<T>),
    )
}

/// Stage at time `t`.
pub fn stage<T: Real>(t: T) -> Stage {
    if t < c(STAGE_2_START) {
        Stage::Stabilize
    } else if t < c(STAGE_3_START) {
        Stage::Close
    } else {
        Stage::Dock
    }
}

/// The paper's literal `(Xd3, Xd3', Fyd)`.
fn literal<T: Real>(t: T) -> (T, T, T) {
    let five = c::<T>(STAGE_2_START);
    let fifteen = c::<T>(STAGE_3_START);
    let end = c::<T>(MISSION_END);
    let mouth = c::<T>(0.7646);
    match stage(t) {
        Stage::Stabilize => (c(Y_STAGE_1), T::zero(), T::zero()),
        Stage::Close => {
            let y = c::<T>(2.929) - c::<T>(2.164) * (t - five) / c(10.0);
            let f = if t < c(10.0) {
                T::zero()
            } else {
                let s = t - c(10.0);
                c::<T>(0.008) * s * s * s * s
            };
            (y, c(-0.2164), f)
        }
        Stage::Dock => {
            let (tt, v) = if t <= end {
                (t, c(-0.04))
            } else {
                (end, T::zero())
            };
            let y = mouth - c::<T>(0.4) * (tt - fifteen) / c(10.0);
            (y, v, c::<T>(80.0) * (mouth - y))
        }
    }
}

/// Quintic smootherstep `s`, its integral `S1` and derivative `s'` at `u` in `[0, 1]`.
fn smootherstep<T: Real>(u: T) -> (T, T, T) {
    let u2 = u * u;
    let u3 = u2 * u;
    let s = u3 * (u * (u * c(6.0) - c(15.0)) + c(10.0));
    let integral = u2 * u2 * (u * (u - c(3.0)) + c(2.5));
    let ds = u2 * (u * (u * c(30.0) - c(60.0)) + c(30.0));
    (s, integral, ds)
}

/// The smoothed `(Xd3, Xd3', Xd3'')`.
fn smoothed<T: Real>(t: T, blend: T) -> (T, T, T) {
    let y_mouth = c::<T>(0.7646);
    let v2 = (y_mouth - c(Y_STAGE_1)) / c(STAGE_3_START - STAGE_2_START);
    // The stop corner is centred half a blend before the end, so that the plug is at
    // full depth (and at rest) at 25 s.
    let stop = c::<T>(MISSION_END) - blend * c(0.5);
    let v3 = (c::<T>(Y_END) - y_mouth) / (stop - c(STAGE_3_START));
    // Velocity steps at the three corners.
    let corners = [
        (c::<T>(STAGE_2_START), v2),
        (c(STAGE_3_START), v3 - v2),
        (stop, -v3),
    ];
    let mut y = c::<T>(Y_STAGE_1);
    let mut v = T::zero();
    let mut a = T::zero();
    for (tc, dv) in corners {
        let u = (t - tc) / blend + c(0.5);
        if u <= T::zero() {
            continue;
        }
        if u >= T::one() {
            y += dv * (t - tc);
            v += dv;
        } else {
            let (s, integral, ds) = smootherstep(u);
            y += dv * blend * integral;
            v += dv * s;
            a += dv * ds / blend;
        }
    }
    (y, v, a)
}

/// The reference at time `t` since capture.
pub fn reference<T: Real>(cfg: &MissionConfig<T>, t: T) -> Reference<T> {
    let (y, yd, ydd, force) = match cfg.profile {
        Profile::Literal => {
            let (y, yd, f) = literal(t);
            (y, yd, T::zero(), f)
        }
        Profile::Smoothed => {
            let (y, yd, ydd) = smoothed(t, cfg.blend);
            let depth = cfg.mouth - y;
            let f = if depth > T::zero() {
                cfg.stiffness * depth
            } else {
                T::zero()
            };
            (y, yd, ydd, f)
        }
    };
    let z = T::zero();
    Reference {
        stage: stage(t),
        x: [c::<T>(CARRIER_ATTITUDE_DEG.to_radians()), z, y, z],
        xd: [z, z, yd, z],
        xdd: [z, z, ydd, z],
        force,
    }
}

/// Full insertion depth past the mouth (m): the plug rod length.
pub const FULL_DEPTH: f64 = 0.7646 - Y_END;

/// A reference re-planned for the estimated jack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Replanned<T> {
    /// The consistent pair `Xd`, `Fd` the loops use.
    pub reference: Reference<T>,
    /// The force the mission asks for at this instant (N): `Fd` in docking; the plan's
    /// ramp in pressing, whatever the jack can give.
    pub force_target: T,
    /// Pressing: the estimated jack needs more than the depth limit for the plan's final
    /// force.
    pub unreachable: bool,
}

/// C1 rounding of `min(x, hi)` over `[hi - w, hi + w]`: value, slope, curvature.
fn soft_min<T: Real>(x: T, hi: T, w: T) -> (T, T, T) {
    let u = x - (hi - w);
    if u <= T::zero() {
        (x, T::one(), T::zero())
    } else if u >= w * c(2.0) {
        (hi, T::zero(), T::zero())
    } else {
        let q = w * c(4.0);
        (
            hi - w + u - u * u / q,
            T::one() - u * c(2.0) / q,
            -c::<T>(2.0) / q,
        )
    }
}

/// Re-plans the nominal reference for the estimated jack (docs/CONTROLLER.md, "Mission
/// modes"). `k` is the planner's stiffness `[Kp, Kp', Kp'']` (the filtered estimate),
/// `damping` the estimated `Be`.
///
/// - Planned: unchanged.
/// - Docking: `Xd` unchanged; `Fd = max(0, Kp (ye - Xd3) - Be Xd3')`, the force the
///   estimated jack gives on the plan, so that position and force references agree.
/// - Pressing: the force ramp `F = stiffness max(0, ye - Xd3_nominal)` is the target; the
///   depth reference is `D = F / Kp` (with exact first and second derivatives through
///   `Kp'`, `Kp''`) when `Kp (bottom - press_margin)` covers the final force; otherwise
///   (`unreachable`) the nominal depth profile scaled to end at that limit, so the plug
///   decelerates as the plan does and stops short of the bottom. Both are equal to
///   `min(F / Kp, depth limit / full depth)`, continuous in `Kp`. A C1 rounding into the
///   limit guards any profile. `Fd = Kp D`.
pub fn replan<T: Real>(
    cfg: &MissionConfig<T>,
    nominal: &Reference<T>,
    k: [T; 3],
    damping: T,
) -> Replanned<T> {
    let z = T::zero();
    let mut r = *nominal;
    let (kp, kp_d, kp_dd) = (k[0], k[1], k[2]);
    let depth = cfg.mouth - nominal.x[2];
    match cfg.mode {
        crate::config::MissionMode::Planned => Replanned {
            reference: r,
            force_target: nominal.force,
            unreachable: false,
        },
        crate::config::MissionMode::Docking => {
            r.force = if depth > z {
                (kp * depth - damping * nominal.xd[2]).max(z)
            } else {
                z
            };
            Replanned {
                reference: r,
                force_target: r.force,
                unreachable: false,
            }
        }
        crate::config::MissionMode::Pressing => {
            let limit = cfg.bottom - cfg.press_margin;
            let final_force = cfg.stiffness * c(FULL_DEPTH);
            let unreachable = final_force > kp * limit;
            if depth <= z {
                r.force = z;
                return Replanned {
                    reference: r,
                    force_target: z,
                    unreachable,
                };
            }
            // The plan's force ramp and its derivatives.
            let f = cfg.stiffness * depth;
            let f_d = -cfg.stiffness * nominal.xd[2];
            let f_dd = -cfg.stiffness * nominal.xdd[2];
            // D = F / Kp when the jack can give the final force before the limit; else
            // the plan's depth profile scaled to end at the limit (smooth, the plan's own
            // stop): D = min(F / Kp, depth limit / full depth).
            let ratio = limit / c(FULL_DEPTH);
            let (d, d_d, d_dd) = if unreachable {
                (
                    depth * ratio,
                    -nominal.xd[2] * ratio,
                    -nominal.xdd[2] * ratio,
                )
            } else {
                (
                    f / kp,
                    f_d / kp - f * kp_d / (kp * kp),
                    f_dd / kp - f_d * kp_d * c(2.0) / (kp * kp) - f * kp_dd / (kp * kp)
                        + f * kp_d * kp_d * c(2.0) / (kp * kp * kp),
                )
            };
            let (ds, g1, g2) = soft_min(d, limit, cfg.press_blend);
            let ds_d = g1 * d_d;
            let ds_dd = g2 * d_d * d_d + g1 * d_dd;
            r.x[2] = cfg.mouth - ds;
            r.xd[2] = -ds_d;
            r.xdd[2] = -ds_dd;
            r.force = kp * ds;
            Replanned {
                reference: r,
                force_target: f,
                unreachable,
            }
        }
    }
}
