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
