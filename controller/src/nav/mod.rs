//! Navigation: the state the laws need, estimated from what a spacecraft can sense
//! (docs/CONTROLLER.md, "Navigation").
//!
//! Inputs ([`Measurements`]): a rate gyro every control period, a star tracker's delayed
//! attitude at its own rate, six absolute joint encoders, optionally a docking camera's
//! delayed plug pose in the carrier frame, the force sensor; each with its own validity
//! (a new sample this step or not). Nothing measures the carrier's inertial position or
//! linear velocity, and nothing measures the joint rates.
//!
//! Per step ([`Navigator::estimate`], before the laws): the attitude and gyro-bias filter
//! ([`attitude`]), the joint trackers propagated with the model's acceleration of the
//! torques commanded last step ([`joints`]), the encoder offsets applied ([`offsets`]);
//! the carrier's linear velocity from the linear momentum. After the laws
//! ([`Navigator::feedback`], reusing the step's reduced model): the acceleration for the
//! next propagation, the momentum map, and one scalar row of the offset filter (the
//! closed chain's closure or, after a camera sample, the camera).
//!
//! **Momentum.** After capture no external force acts on the system: its linear momentum
//! `p = Mh11 v + Mh12 qc'` is constant. The dynamics are Galilean-invariant (a constant
//! velocity of the whole system changes no internal force), so the controller works in the
//! frame where `p = 0`: `v = -Mh11^-1 Mh12 qc'` (the Schur factor of the reduced model),
//! and the carrier's position is the origin of that frame at capture. The difference to
//! the inertial truth is the system's constant centre-of-mass drift, which no sensor on
//! board can see and no law needs.
//!
//! Fixed size, no allocation, no data-dependent loops; a step costs at most one
//! star-tracker update, six tracker updates, one 4x4 solve and one 6x6 rank-one update.

pub mod attitude;
pub mod config;
pub mod joints;
pub mod offsets;
pub mod propagation;
pub mod solve;

use nalgebra::{SMatrix, Vector2, Vector4};

use crate::model::kinematics::{perp, rotate_by, Kinematics};
use crate::model::Params;
use crate::real::{c, wrap_angle, Real};

pub use config::{NavConfig, NavConfigError};

use attitude::{Attitude, StarUpdate};
use joints::{Joint, Monitor, TrackerGains};
use offsets::{Offsets, RowUpdate};
use propagation::Propagation;

/// Entries of the camera's ring of predicted plug poses: its longest latency in control
/// steps plus one.
pub const CAMERA_RING: usize = 64;

/// Steps without a usable gyro sample before it is stale.
pub const GYRO_STALE_STEPS: u32 = 10;

/// Which measurements of a frame are new samples (bits).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Fresh(pub u16);

impl Fresh {
    /// The gyro's rate.
    pub const GYRO: Fresh = Fresh(1 << 0);
    /// The star tracker's attitude.
    pub const STAR: Fresh = Fresh(1 << 1);
    /// The docking camera's plug pose.
    pub const CAMERA: Fresh = Fresh(1 << 2);
    /// The force sensor.
    pub const FORCE: Fresh = Fresh(1 << 3);
    /// Encoder `j` (0..6: `th1..th6`).
    pub const fn encoder(j: usize) -> Fresh {
        Fresh(1 << (4 + j))
    }
    /// Every measurement.
    pub const ALL: Fresh = Fresh(0x03FF);
    /// Whether every bit of `other` is set.
    pub const fn contains(self, other: Fresh) -> bool {
        self.0 & other.0 == other.0
    }
}

/// One frame of the flight sensor suite (the controller's flight input, beside the
/// full-state [`crate::Sensors`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Measurements<T> {
    /// Time since capture (s).
    pub t: T,
    /// Rate gyro about the carrier's axis (rad/s).
    pub gyro: T,
    /// Star tracker: the carrier attitude `th0` when sampled, `star_latency` steps ago (rad).
    pub star: T,
    /// Absolute joint encoders `th1..th6` (rad).
    pub encoders: [T; 6],
    /// Docking camera: plug pose `[xBt, yBt, thBt]` in the carrier frame when sampled,
    /// `camera_latency` steps ago (m, m, rad).
    pub camera: [T; 3],
    /// Contact force along the insertion axis (N).
    pub fe: T,
    /// Which entries are new samples this step.
    pub fresh: Fresh,
}

/// Navigation flags (bits; a step's set, and latched in the telemetry's counters).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NavFlags(pub u32);

impl NavFlags {
    /// No star-tracker sample for longer than its stale limit (the attitude coasts on the gyro).
    pub const STAR_STALE: NavFlags = NavFlags(1 << 0);
    /// A star-tracker sample was refused by the gate.
    pub const STAR_GATED: NavFlags = NavFlags(1 << 1);
    /// Star-tracker samples refused in a row up to the limit: accepted with the covariance
    /// inflated (a real change, e.g. a bias step).
    pub const STAR_REACQUIRED: NavFlags = NavFlags(1 << 2);
    /// No gyro sample for longer than its stale limit (the rate is held).
    pub const GYRO_STALE: NavFlags = NavFlags(1 << 3);
    /// Gyro reading out of range or not finite (not used).
    pub const GYRO_RANGE: NavFlags = NavFlags(1 << 4);
    /// Gyro reading unchanged for its frozen limit (not used).
    pub const GYRO_FROZEN: NavFlags = NavFlags(1 << 5);
    /// Some encoder stale.
    pub const ENCODER_STALE: NavFlags = NavFlags(1 << 6);
    /// Some encoder frozen (its joint coasts on the model).
    pub const ENCODER_FROZEN: NavFlags = NavFlags(1 << 7);
    /// Some encoder reading out of range or not finite.
    pub const ENCODER_RANGE: NavFlags = NavFlags(1 << 8);
    /// Some encoder innovation refused by the gate.
    pub const ENCODER_GATED: NavFlags = NavFlags(1 << 9);
    /// A closure row of the offset filter refused by the gate.
    pub const CLOSURE_GATED: NavFlags = NavFlags(1 << 10);
    /// A camera row refused by the gate.
    pub const CAMERA_GATED: NavFlags = NavFlags(1 << 11);
    /// Camera reading out of range or not finite.
    pub const CAMERA_RANGE: NavFlags = NavFlags(1 << 12);
    /// No star-tracker sample yet: the attitude is not aligned.
    pub const NOT_ALIGNED: NavFlags = NavFlags(1 << 13);
    /// The model acceleration could not be evaluated (zero used).
    pub const NO_MODEL: NavFlags = NavFlags(1 << 14);
    /// One joint's encoder not usable: its angle and rate from the grasp's angle closure
    /// of the other five ([`joints::angle_closure`]).
    pub const ENCODER_CLOSED: NavFlags = NavFlags(1 << 15);
    /// Number of flags.
    pub const COUNT: usize = 16;
    /// Whether any bit of `other` is set.
    pub const fn contains(self, other: NavFlags) -> bool {
        self.0 & other.0 != 0
    }
}

impl core::ops::BitOrAssign for NavFlags {
    fn bitor_assign(&mut self, rhs: NavFlags) {
        self.0 |= rhs.0;
    }
}

/// What the navigation tells the ground each step.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct NavTelemetry<T> {
    /// Estimated `th0` (rad) and its rate (rad/s).
    pub attitude: [T; 2],
    /// Estimated gyro bias (rad/s).
    pub gyro_bias: T,
    /// Standard deviations of `th0` (rad) and the bias (rad/s).
    pub attitude_std: [T; 2],
    /// Estimated joint angles `th1..th6` (rad, offsets removed).
    pub joints: [T; 6],
    /// Estimated joint rates `th1'..th6'` (rad/s).
    pub joint_rates: [T; 6],
    /// Standard deviations of joint 1's angle (rad) and rate (rad/s).
    pub joint_std: [T; 2],
    /// Carrier linear velocity in the zero-momentum frame (m/s).
    pub velocity: [T; 2],
    /// Estimated encoder offsets (rad).
    pub offsets: [T; 6],
    /// Their standard deviations (rad).
    pub offset_std: [T; 6],
    /// This step's flags.
    pub flags: NavFlags,
    /// Samples refused by a gate since construction: star, encoder, closure, camera.
    pub refused: [u32; 4],
}

/// The navigation's memory (fixed size).
#[derive(Clone, Copy, Debug)]
pub struct Navigator<T: Real> {
    cfg: NavConfig<T>,
    /// Steady-state statistics of a left-arm tracker (telemetry).
    left: TrackerGains<T>,
    monitor: Monitor<T>,
    attitude: Attitude<T>,
    joints: [Joint<T>; 6],
    offsets: Offsets<T>,
    /// The model's acceleration `qc''` of the last step's torques, and its error.
    propagation: Propagation<T>,
    /// `Mh11^-1 Mh12` (2x4) of the last step.
    momentum_map: SMatrix<T, 2, 4>,
    /// The grasp's angle closure ([`joints::angle_closure`]).
    closure: joints::Closure<T>,
    /// Predicted camera pose per step (ring) and the pending camera rows.
    camera_ring: [[T; 3]; CAMERA_RING],
    camera_pending: [T; 3],
    camera_rows: u8,
    steps: u32,
    gyro_last: T,
    gyro_same: u32,
    gyro_since: u32,
    star_since: u32,
    star_refused_in_row: u32,
    flags: NavFlags,
    refused: [u32; 4],
    /// Steps each flag was raised.
    counters: [u32; NavFlags::COUNT],
    dt: T,
}

impl<T: Real> Navigator<T> {
    /// A navigator for control period `dt`.
    pub fn new(cfg: NavConfig<T>, dt: T) -> Result<Self, NavConfigError> {
        Ok(Self::build(cfg.validated()?, dt))
    }

    /// The navigator of the nominal tuning (valid by construction: a unit test checks it).
    pub fn nominal(dt: T) -> Self {
        Self::build(NavConfig::nominal(), dt)
    }

    /// The navigator of a tuning already checked (`Config::validated` checks `nav`).
    pub(crate) fn of_valid(cfg: NavConfig<T>, dt: T) -> Self {
        Self::build(cfg, dt)
    }

    fn build(cfg: NavConfig<T>, dt: T) -> Self {
        let left = TrackerGains::new(
            dt,
            cfg.model_accel_noise,
            cfg.encoder_noise,
            cfg.encoder_gate,
        );
        let z = T::zero();
        Self {
            monitor: Monitor {
                stale_steps: cfg.encoder_stale_steps,
                frozen_angle: cfg.encoder_frozen_angle,
                range: c(core::f64::consts::PI * 2.0),
                reacquire: cfg.encoder_reacquire,
            },
            attitude: Attitude::new(cfg.gyro_bias_sigma),
            joints: [Joint::new(); 6],
            offsets: Offsets::new(cfg.offset_sigma),
            propagation: Propagation::new(&cfg, dt),
            momentum_map: SMatrix::zeros(),
            closure: joints::Closure::default(),
            camera_ring: [[z; 3]; CAMERA_RING],
            camera_pending: [z; 3],
            camera_rows: 0,
            steps: 0,
            gyro_last: z,
            gyro_same: 0,
            gyro_since: 0,
            star_since: 0,
            star_refused_in_row: 0,
            flags: NavFlags::default(),
            refused: [0; 4],
            counters: [0; NavFlags::COUNT],
            left,
            cfg,
            dt,
        }
    }

    /// The tuning in force.
    pub fn config(&self) -> &NavConfig<T> {
        &self.cfg
    }

    /// Variances of the estimated rates `qc' = [th0', th1', th2', th3']` ((rad/s)^2): the
    /// carrier's tracked rate and the left arm's steady-state trackers.
    pub fn rate_noise(&self) -> [T; 4] {
        let j = self.left.std[1] * self.left.std[1];
        [self.attitude.tracked_var.max(T::zero()), j, j, j]
    }

    /// The closed-form steady state a left-arm joint's filter converges to.
    pub fn joint_steady_state(&self) -> &TrackerGains<T> {
        &self.left
    }

    /// Steps each flag was raised (index: bit number of [`NavFlags`]).
    pub fn counters(&self) -> &[u32; NavFlags::COUNT] {
        &self.counters
    }

    /// The estimated state for the laws from one frame, `interval` (s) after the last:
    /// `(q, q')` with `x0 = y0 = 0` and the carrier velocity in the zero-momentum frame.
    /// The gyro, attitude and joints propagate over `interval` (the controller passes its
    /// period, or the true interval of an off-period step); the star tracker's and camera's
    /// delay rings, the staleness counters and the offset filter count steps.
    pub fn estimate(&mut self, m: &Measurements<T>, interval: T) -> ([T; 9], [T; 9]) {
        let mut flags = NavFlags::default();
        let dt = interval;
        let cfg = self.cfg;
        self.steps = self.steps.wrapping_add(1);

        // Gyro: range, frozen, stale.
        let mut gyro = None;
        self.gyro_since = self.gyro_since.saturating_add(1);
        if m.fresh.contains(Fresh::GYRO) {
            if !(m.gyro.abs() <= cfg.gyro_range) {
                flags |= NavFlags::GYRO_RANGE;
            } else {
                self.gyro_same = if m.gyro == self.gyro_last {
                    self.gyro_same.saturating_add(1)
                } else {
                    0
                };
                self.gyro_last = m.gyro;
                if self.gyro_same >= cfg.gyro_frozen_steps {
                    flags |= NavFlags::GYRO_FROZEN;
                } else {
                    gyro = Some(m.gyro);
                    self.gyro_since = 0;
                }
            }
        }
        if self.gyro_since > GYRO_STALE_STEPS {
            flags |= NavFlags::GYRO_STALE;
        }
        self.attitude
            .propagate(gyro, dt, cfg.gyro_arw, cfg.gyro_rrw);
        let (a0, sa0) = self.propagation.take(0, &cfg);
        self.attitude
            .track(gyro.is_some(), a0, sa0, dt, cfg.gyro_arw);

        // Star tracker (delayed).
        self.star_since = self.star_since.saturating_add(1);
        if m.fresh.contains(Fresh::STAR) && m.star.abs() <= c::<T>(core::f64::consts::PI * 4.0) {
            let reacquire = self.star_refused_in_row >= cfg.star_reacquire;
            if reacquire {
                // A persistent disagreement is a change, not an outlier: widen and accept.
                let nu = m.star - self.attitude.angle;
                self.attitude.p[0] += nu * nu;
                let b = cfg.gyro_bias_sigma.max(c(1e-3));
                self.attitude.p[2] += b * b;
                flags |= NavFlags::STAR_REACQUIRED;
            }
            // The latency is counted in steps of the ring: nominal periods.
            match self.attitude.correct(
                m.star,
                cfg.star_latency,
                self.dt,
                cfg.star_noise.max(c(1e-9)),
                if reacquire { c(1e30) } else { cfg.star_gate },
            ) {
                StarUpdate::Accepted => {
                    self.star_refused_in_row = 0;
                    self.star_since = 0;
                }
                StarUpdate::Gated => {
                    self.star_refused_in_row = self.star_refused_in_row.saturating_add(1);
                    self.refused[0] = self.refused[0].saturating_add(1);
                    flags |= NavFlags::STAR_GATED;
                }
            }
        }
        if self.star_since > cfg.star_stale_steps {
            flags |= NavFlags::STAR_STALE;
        }
        if !self.attitude.aligned {
            flags |= NavFlags::NOT_ALIGNED;
        }

        // Joints: the left arm with the model's acceleration, the right arm without.
        for j in 0..6 {
            let fresh = m.fresh.contains(Fresh::encoder(j));
            let reading = fresh.then_some(m.encoders[j]);
            let (a, sa) = if j < 3 {
                self.propagation.take(j + 1, &cfg)
            } else {
                (T::zero(), cfg.free_accel_noise)
            };
            let offset = if cfg.offsets {
                self.offsets.d[j]
            } else {
                T::zero()
            };
            let joint = &mut self.joints[j];
            let used = joint.update(
                &self.monitor,
                dt,
                a,
                sa,
                cfg.encoder_noise,
                cfg.encoder_gate,
                reading,
                offset,
            );
            let st = joint.status;
            if st.stale {
                flags |= NavFlags::ENCODER_STALE;
            }
            if st.frozen {
                flags |= NavFlags::ENCODER_FROZEN;
            }
            if st.out_of_range {
                flags |= NavFlags::ENCODER_RANGE;
            }
            if st.gated {
                flags |= NavFlags::ENCODER_GATED;
                self.refused[1] = self.refused[1].saturating_add(1);
            }
            let _ = used;
        }

        // One joint without a usable encoder: the grasp's angle closure gives it (its
        // learning gain: a 0.1 s time constant).
        // Its residual's gate: the six estimates' noise (at most the encoders'), 8 sigma.
        let k = (dt / c::<T>(0.1)).min(T::one());
        let gate = c::<T>(8.0) * c::<T>(6.0).sqrt() * cfg.encoder_noise.max(c(1e-7));
        // Quiet: the model predicts no transient (the start's runs to rad/s^2; a stage's
        // ramps stay near 1e-2 rad/s^2).
        let quiet = self.propagation.peak[1..].iter().all(|p| *p < c(0.1));
        if joints::angle_closure(&mut self.joints, &mut self.closure, k, gate, quiet).is_some() {
            flags |= NavFlags::ENCODER_CLOSED;
        }

        // Camera: hold the sample for the rows of the next steps.
        if m.fresh.contains(Fresh::CAMERA) {
            let ok = m
                .camera
                .iter()
                .fold(true, |ok, v| ok & (v.abs() <= c(100.0)));
            if ok {
                let back = self.steps.wrapping_sub(cfg.camera_latency) as usize % CAMERA_RING;
                if let Some(pred) = self.camera_ring.get(back) {
                    self.camera_pending = core::array::from_fn(|i| pred[i] - m.camera[i]);
                    self.camera_rows = 3;
                }
            } else {
                flags |= NavFlags::CAMERA_RANGE;
            }
        }

        let mut q = [T::zero(); 9];
        let mut qd = [T::zero(); 9];
        q[2] = self.attitude.angle;
        qd[2] = self.attitude.tracked;
        for j in 0..6 {
            q[3 + j] = self.joints[j].angle;
            qd[3 + j] = self.joints[j].rate;
        }
        // Carrier velocity from the momentum (last step's map: it changes slowly).
        let qc = Vector4::new(qd[2], qd[3], qd[4], qd[5]);
        let v = -(self.momentum_map * qc);
        qd[0] = v[0];
        qd[1] = v[1];
        self.flags = flags;
        (q, qd)
    }

    /// After the laws: the model acceleration of the commanded `torques` and the measured
    /// contact force `fe` (along the insertion axis, acting through the plug's Jacobian
    /// row `jy`) for the next propagation, the momentum map, the predicted camera pose,
    /// one offset-filter row. `kin` is the step's kinematics at the estimate, `x` its
    /// task vector.
    #[allow(clippy::too_many_arguments)]
    // Out of line: its temporaries take stack only on the steps that call it (the
    // step's frame would otherwise hold them on every step; docs/PERFORMANCE.md).
    #[inline(never)]
    pub fn feedback(
        &mut self,
        p: &Params<T>,
        mc: &nalgebra::Matrix4<T>,
        bc: &Vector4<T>,
        actuation: &SMatrix<T, 4, 7>,
        schur: &SMatrix<T, 4, 2>,
        kin: &Kinematics<T>,
        x: &Vector4<T>,
        jy: &Vector4<T>,
        fe: T,
        torques: &[T; 7],
    ) {
        if !self.propagation.feed(mc, bc, actuation, jy, fe, torques) {
            self.flags |= NavFlags::NO_MODEL;
        }
        self.momentum_map = schur.transpose();
        if let Some(slot) = self.camera_ring.get_mut(self.steps as usize % CAMERA_RING) {
            *slot = [x[1], x[2], x[3]];
        }
        if self.cfg.offsets {
            self.offset_row(p, kin);
        }
        self.count();
    }

    /// A step without feedback (refused by the laws): no acceleration is known.
    pub fn no_feedback(&mut self) {
        self.propagation.clear();
        self.count();
    }

    fn count(&mut self) {
        for (i, n) in self.counters.iter_mut().enumerate() {
            if self.flags.0 & (1 << i) != 0 {
                *n = n.saturating_add(1);
            }
        }
    }

    /// One scalar row of the offset filter: a pending camera row, else the closure row
    /// `steps % 3`.
    fn offset_row(&mut self, p: &Params<T>, kin: &Kinematics<T>) {
        let cfg = &self.cfg;
        let walk = cfg.offset_walk * cfg.offset_walk * self.dt;
        self.offsets.propagate(walk);
        let (left, right) = (&kin.left, &kin.right);
        let z = T::zero();
        let mut h = [z; 6];
        let (nu, r, camera) = if self.camera_rows > 0 {
            // Camera row i of [xBt, yBt, thBt] in the carrier frame: J = R(-th0) J_world.
            let i = 3u8.saturating_sub(self.camera_rows) as usize;
            self.camera_rows -= 1;
            let tip_offset = Vector2::new(p.links[2].length + p.grip_left, -p.plug_length);
            let tip = left.point(3, &tip_offset);
            let (c0, s0) = (left.axis[0].x, left.axis[0].y);
            for j in 0..3 {
                let l = perp(&(tip - left.pivot[j + 1]));
                // Carrier-frame lever: rotate by -th0.
                let lx = c0 * l.x + s0 * l.y;
                let ly = -s0 * l.x + c0 * l.y;
                h[j] = match i {
                    0 => lx,
                    1 => ly,
                    _ => T::one(),
                };
            }
            let sigma = if i < 2 {
                cfg.camera_noise[0]
            } else {
                cfg.camera_noise[1]
            };
            let nu = self.camera_pending.get(i).copied().unwrap_or(z);
            (nu, sigma * sigma, true)
        } else {
            let row = self.steps % 3;
            let centre = left.point(3, &Vector2::new(p.links[2].length + p.grip_left, z));
            let grip = centre + rotate_by(&left.axis[3], &p.grip_right_offset());
            let ee = right.end_effector();
            if row < 2 {
                let pick = |v: Vector2<T>| if row == 0 { v.x } else { v.y };
                for j in 0..3 {
                    h[j] = -pick(perp(&(grip - left.pivot[j + 1])));
                    h[3 + j] = pick(perp(&(ee - right.pivot[j + 1])));
                }
                let res = ee - grip;
                let s = cfg.closure_noise[0];
                (pick(res), s * s, false)
            } else {
                for j in 0..3 {
                    h[j] = -T::one();
                    h[3 + j] = T::one();
                }
                let res =
                    wrap_angle(right.angle[3] - left.angle[3] - c::<T>(core::f64::consts::PI));
                let s = cfg.closure_noise[1];
                (res, s * s, false)
            }
        };
        // The residual at the readings (simultaneous samples), not at the filtered angles
        // (whose lags differ between the arms): to first order `h . (z - d^ - th^)` more.
        let nu = if camera {
            nu
        } else {
            (0..6).fold(nu, |acc, j| acc + h[j] * self.joints[j].residual)
        };
        if self
            .offsets
            .update(&h, nu, r.max(c(1e-24)), cfg.offset_gate)
            == RowUpdate::Gated
        {
            let (slot, flag) = if camera {
                (3, NavFlags::CAMERA_GATED)
            } else {
                (2, NavFlags::CLOSURE_GATED)
            };
            self.refused[slot] = self.refused[slot].saturating_add(1);
            self.flags |= flag;
        }
    }

    /// This step's telemetry.
    pub fn telemetry(&self) -> NavTelemetry<T> {
        let a = &self.attitude;
        NavTelemetry {
            attitude: [a.angle, a.rate],
            gyro_bias: a.bias,
            attitude_std: [a.p[0].max(T::zero()).sqrt(), a.p[2].max(T::zero()).sqrt()],
            joints: core::array::from_fn(|j| self.joints[j].angle),
            joint_rates: core::array::from_fn(|j| self.joints[j].rate),
            joint_std: {
                let p = self.joints[0].p;
                [p[0].max(T::zero()).sqrt(), p[2].max(T::zero()).sqrt()]
            },
            velocity: {
                let qc = Vector4::new(
                    a.rate,
                    self.joints[0].rate,
                    self.joints[1].rate,
                    self.joints[2].rate,
                );
                let v = -(self.momentum_map * qc);
                [v[0], v[1]]
            },
            offsets: self.offsets.d,
            offset_std: self.offsets.std(),
            flags: self.flags,
            refused: self.refused,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nominal_tuning_is_valid() {
        assert!(NavConfig::<f64>::nominal().validated().is_ok());
        assert!(NavConfig::<f32>::nominal().validated().is_ok());
    }
}
