//! Joint angle and rate from absolute encoders: per joint a two-state Kalman filter
//! propagated with the model's acceleration of the commanded torques (its error a
//! piecewise-constant white acceleration `sa`), and an encoder monitor (stale, frozen,
//! out of range, gated).
//!
//! Predict `th += w dt + a dt^2 / 2`, `w += a dt`, `P = F P F^T + sa^2 G G^T`,
//! `G = [dt^2 / 2, dt]`; correct with `nu = z - d^ - th`, `H = [1, 0]`. From a wide
//! prior it converges in a few steps to the steady state of the alpha-beta tracker
//! (Kalata 1984), which [`TrackerGains`] gives in closed form for the telemetry: with the
//! tracking index
//! `lambda = sa dt^2 / sn` (`sa`: the model's acceleration error, rad/s^2, 1 sigma; `sn`:
//! encoder noise, rad), `r = (4 + lambda - sqrt(8 lambda + lambda^2)) / 4`,
//! `alpha = 1 - r^2`, `beta = 2 (2 - alpha) - 4 sqrt(1 - alpha)`; the steady post-update
//! covariance is `P11 = alpha sn^2`, `P12 = beta sn^2 / dt`,
//! `P22 = beta (2 alpha - beta) / (2 (1 - alpha)) sn^2 / dt^2`. No joint-rate sensor: the
//! rate comes from the model and the angles.

use crate::real::{c, Real};

/// Steady-state gains and statistics of one tracker (from the configuration, once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerGains<T> {
    /// Angle gain `alpha`.
    pub alpha: T,
    /// Rate gain `beta / dt` (1/s).
    pub beta_dt: T,
    /// Standard deviations of the post-update angle (rad) and rate (rad/s).
    pub std: [T; 2],
    /// Innovation gate: the largest `|nu|` accepted (rad).
    pub gate: T,
}

impl<T: Real> TrackerGains<T> {
    /// Gains for period `dt`, acceleration error `sa`, encoder noise `sn`, gate in sigmas.
    pub fn new(dt: T, sa: T, sn: T, gate_sigma: T) -> Self {
        let (one, two, four) = (T::one(), c::<T>(2.0), c::<T>(4.0));
        let sn = sn.max(c(1e-12));
        let lambda = sa * dt * dt / sn;
        let r = (four + lambda - (c::<T>(8.0) * lambda + lambda * lambda).sqrt()) / four;
        let alpha = one - r * r;
        let beta = two * (two - alpha) - four * (one - alpha).sqrt();
        let p11 = alpha * sn * sn;
        let p22 = beta * (two * alpha - beta) / (two * (one - alpha)) * sn * sn / (dt * dt);
        // Innovation variance: predicted angle variance plus the noise, sn^2 / (1 - alpha).
        let s = sn * sn / (one - alpha);
        Self {
            alpha,
            beta_dt: beta / dt,
            std: [p11.sqrt(), p22.max(T::zero()).sqrt()],
            gate: gate_sigma * s.sqrt(),
        }
    }
}

/// Encoder monitor verdicts (bits of [`super::NavFlags`] per joint are built from these).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EncoderStatus {
    /// No new sample for longer than the stale limit.
    pub stale: bool,
    /// The reading has not changed while the estimate moved by more than the limit.
    pub frozen: bool,
    /// The reading was out of range or not finite this step.
    pub out_of_range: bool,
    /// The innovation was refused this step.
    pub gated: bool,
}

/// One joint's tracker and monitor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Joint<T> {
    /// Angle estimate (rad, offset removed).
    pub angle: T,
    /// Rate estimate (rad/s).
    pub rate: T,
    /// The last raw reading and the path the estimate travelled since it last changed.
    last_reading: T,
    moved: T,
    /// This step's reading less the offset and the post-update estimate (rad): what the
    /// closure rows add to the residual computed at the estimate.
    pub residual: T,
    /// Steps since the last valid sample, and refusals in a row.
    since_sample: u32,
    refused_in_row: u32,
    /// Initialized by a first reading.
    pub primed: bool,
    /// Identical readings in a row, and whether the angle closure found the encoder stuck
    /// (cleared by a new reading): [`angle_closure`].
    same: u32,
    stuck: bool,
    /// Covariance `[P_thth, P_thw, P_ww]`.
    pub p: [T; 3],
    /// This step's verdicts.
    pub status: EncoderStatus,
}

/// Limits of the monitor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Monitor<T> {
    /// Steps without a sample before the encoder is stale.
    pub stale_steps: u32,
    /// Net estimated motion (rad) under an unchanged reading that declares it frozen.
    pub frozen_angle: T,
    /// Largest plausible |reading| (rad).
    pub range: T,
    /// Refusals in a row after which the tracker re-initializes on the reading (a real
    /// jump, not an outlier burst).
    pub reacquire: u32,
}

impl<T: Real> Joint<T> {
    /// Not yet initialized.
    pub fn new() -> Self {
        let z = T::zero();
        Self {
            angle: z,
            rate: z,
            last_reading: z,
            moved: z,
            residual: z,
            since_sample: 0,
            refused_in_row: 0,
            primed: false,
            same: 0,
            stuck: false,
            p: [z; 3],
            status: EncoderStatus::default(),
        }
    }

    /// One step: propagate with acceleration `a` (error `sa`, 1 sigma), correct with
    /// `reading` (`None`: no new sample) minus `offset`, encoder noise `sn`, gate in
    /// sigmas. Returns whether the sample was used.
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        m: &Monitor<T>,
        dt: T,
        a: T,
        sa: T,
        sn: T,
        gate: T,
        reading: Option<T>,
        offset: T,
    ) -> bool {
        let half = c::<T>(0.5);
        let step = self.rate * dt + half * a * dt * dt;
        self.angle += step;
        self.rate += a * dt;
        self.moved += step.abs();
        let [p00, p01, p11] = self.p;
        let (g0, g1) = (half * dt * dt, dt);
        let q = sa * sa;
        self.p = [
            p00 + dt * (p01 + p01 + dt * p11) + q * g0 * g0,
            p01 + dt * p11 + q * g0 * g1,
            p11 + q * g1 * g1,
        ];
        self.since_sample = self.since_sample.saturating_add(1);
        let mut status = EncoderStatus::default();
        let mut used = false;
        if let Some(z) = reading {
            if !(z.abs() <= m.range) {
                status.out_of_range = true;
            } else if !self.primed {
                self.angle = z - offset;
                self.moved = T::zero();
                self.last_reading = z;
                self.primed = true;
                // The rate is unknown: a wide prior (1 rad/s) the next samples narrow.
                self.p = [sn * sn, T::zero(), T::one()];
                self.since_sample = 0;
                used = true;
            } else {
                if z != self.last_reading {
                    self.last_reading = z;
                    self.moved = T::zero();
                    self.same = 0;
                    self.stuck = false;
                } else {
                    self.same = self.same.saturating_add(1);
                }
                self.since_sample = 0;
                status.frozen = self.moved > m.frozen_angle || self.stuck;
                let nu = z - offset - self.angle;
                if self.refused_in_row >= m.reacquire {
                    // Refused in a row: the filter, not the encoder, is off. Widen by the
                    // disagreement (angle, and the rate that would explain it) and accept.
                    let w = nu / (c::<T>(m.reacquire as f64) * dt);
                    self.p[0] += nu * nu;
                    self.p[2] += w * w;
                }
                let [p00, p01, p11] = self.p;
                let s = p00 + sn * sn;
                if status.frozen {
                    // A frozen encoder says nothing: coast on the model.
                } else if nu * nu <= gate * gate * s || self.refused_in_row >= m.reacquire {
                    let (k0, k1) = (p00 / s, p01 / s);
                    self.angle += k0 * nu;
                    self.rate += k1 * nu;
                    let tiny = c::<T>(1e-30);
                    self.p = [
                        (p00 - k0 * p00).max(tiny),
                        p01 - k0 * p01,
                        (p11 - k1 * p01).max(tiny),
                    ];
                    self.refused_in_row = 0;
                    used = true;
                } else {
                    status.gated = true;
                    self.refused_in_row = self.refused_in_row.saturating_add(1);
                }
            }
        }
        status.stale = self.since_sample > m.stale_steps;
        self.residual = match reading {
            Some(z) if used => z - offset - self.angle,
            _ => T::zero(),
        };
        self.status = status;
        used
    }
}

impl<T: Real> Default for Joint<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Identical readings in a row that, with the closure's residual out of its gate, make
/// an encoder stuck.
pub const STUCK_READINGS: u32 = 3;

/// Steps the closure's residual must have stayed within half its gate before a residual
/// out of it is taken as a stuck encoder (0.5 s at 1 kHz).
pub const CLOSURE_SETTLED: u32 = 500;

/// What [`angle_closure`] keeps between steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Closure<T> {
    /// The closure's constant `C` (rad), once learnt.
    pub c: Option<T>,
    /// Steps in a row with every encoder usable and the residual within half its gate.
    pub settled: u32,
}

/// The grasp's angle closure: both grippers hold one rigid target, so link 3's and link
/// 6's absolute angles differ by a constant, `th1 + th2 + th3 - (th4 + th5 + th6) = C`
/// (the carrier angle cancels; docs/MODEL.md). While every encoder is usable its value is
/// learnt from the estimates (low-pass, gain `k` per step: offsets are still being
/// learnt). When exactly one joint's encoder is not (frozen, stale, out of range) and `C`
/// is known, that joint's angle and rate are the closure's of the other five instead of
/// the model's prediction, which a coasting tracker integrates into metres at the plug
/// within a second.
///
/// It also finds a frozen encoder sooner than its own monitor can (whose estimate the
/// stuck reading holds back): when the closure's residual leaves `gate` (rad) after
/// [`CLOSURE_SETTLED`] steps within half of it and `quiet` (not in a transient, when the
/// trackers lag: there a coarse encoder's unchanged reading is no evidence), while exactly one
/// encoder's reading has not changed for [`STUCK_READINGS`] samples, that encoder is stuck
/// until its reading changes. Returns the joint substituted.
pub fn angle_closure<T: Real>(
    joints: &mut [Joint<T>; 6],
    closure: &mut Closure<T>,
    k: T,
    gate: T,
    quiet: bool,
) -> Option<usize> {
    let sign = |j: usize| if j < 3 { T::one() } else { -T::one() };
    let mut bad = 0usize;
    let mut which = 0usize;
    let (mut stuck, mut stuck_at) = (0usize, 0usize);
    let (mut angle_sum, mut rate_sum) = (T::zero(), T::zero());
    for (j, joint) in joints.iter().enumerate() {
        let st = joint.status;
        if !joint.primed || st.frozen || st.stale || st.out_of_range {
            bad += 1;
            which = j;
        }
        if joint.same >= STUCK_READINGS {
            stuck += 1;
            stuck_at = j;
        }
        angle_sum += sign(j) * joint.angle;
        rate_sum += sign(j) * joint.rate;
    }
    let residual = closure.c.map(|c| (angle_sum - c).abs());
    let settled = closure.settled >= CLOSURE_SETTLED;
    if let (0, 1, Some(r), true) = (bad, stuck, residual, settled) {
        if r > gate {
            let joint = &mut joints[stuck_at];
            joint.stuck = true;
            joint.status.frozen = true;
            bad = 1;
            which = stuck_at;
        }
    }
    closure.settled = match residual {
        Some(r) if quiet && bad == 0 && r <= gate / c::<T>(2.0) => {
            closure.settled.saturating_add(1)
        }
        _ => 0,
    };
    match (bad, closure.c) {
        (0, None) => closure.c = Some(angle_sum),
        (0, Some(c)) => closure.c = Some(c + k * (angle_sum - c)),
        (1, Some(c)) => {
            let s = sign(which);
            let joint = &mut joints[which];
            // The others' sums: remove this joint's own term.
            let others_angle = angle_sum - s * joint.angle;
            let others_rate = rate_sum - s * joint.rate;
            joint.angle = s * (c - others_angle);
            joint.rate = -s * others_rate;
            return Some(which);
        }
        _ => {}
    }
    None
}
