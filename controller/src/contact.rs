//! Online estimation of the jack's contact (docs/CONTROLLER.md, "The contact estimator").
//!
//! Model along the insertion axis: `Fm = Ke d + Be d' + b + n`, with `d = ye - X3` the
//! penetration (from the measured task vector and the jack mouth the mission knows),
//! `Fm` the force sensor's reading, `b` its bias and `n` its noise.
//!
//! - **Bias `b`**: in free flight (`d < -guard`) the true force is zero, so the reading is
//!   the bias: a first-order mean of the reading, frozen once the plug is near the mouth.
//! - **`theta = [Ke, Be]`**: recursive least squares with exponential forgetting `lambda`
//!   on `y = Fm - b^` with the regressor `phi = [d, d']`, only in contact (`d > engage`).
//!   `P0 = diag(prior_std^2) / noise_std^2`, so the estimate is the Bayesian blend of the
//!   prior (the mission's assumed stiffness) and the data: with poor excitation at the
//!   start of contact it stays at the prior and moves as information accumulates.
//! - **Bounded**: `P` is kept symmetric and never above `P0` (no covariance wind-up while
//!   the regressor is not exciting); the estimate handed to the law is projected onto the
//!   configured plausible box; a non-finite update resets to the prior. Every such event is
//!   flagged ([`EstimatorFlags`]) and counted.
//!
//! Fixed-size (2x2), no loops over data, no panics.

use crate::real::{c, Real};

/// Estimator settings (**ours**; `Config::contact`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct EstimatorConfig<T> {
    /// Forgetting factor `lambda` per step (1 = none). `1 / (1 - lambda)` steps of memory.
    pub forgetting: T,
    /// Prior damping `Be0` (N s/m); the prior stiffness is `mission.stiffness`.
    pub prior_damping: T,
    /// Prior standard deviations `[Ke, Be]` (N/m, N s/m).
    pub prior_std: [T; 2],
    /// Force sensor noise standard deviation assumed by the estimator (N).
    pub noise_std: T,
    /// Plausible stiffness range `[min, max]` (N/m).
    pub stiffness_range: [T; 2],
    /// Plausible damping range `[min, max]` (N s/m).
    pub damping_range: [T; 2],
    /// Largest plausible sensor bias (N); the bias estimate is clamped to `+-` it.
    pub bias_limit: T,
    /// Time constant of the free-flight bias mean (s).
    pub bias_time: T,
    /// Penetration beyond which the plug is in contact and the RLS runs (m).
    pub engage: T,
    /// The bias is learnt only this far before the mouth (m).
    pub guard: T,
    /// Stiffness standard deviation below which the contact counts as excited (N/m).
    pub excited_std: T,
    /// Time constant of the planner's second-order filter of the stiffness estimate (s).
    pub plan_time: T,
}

impl<T: Real> EstimatorConfig<T> {
    /// Our defaults (docs/CONTROLLER.md).
    pub fn default_values() -> Self {
        Self {
            forgetting: c(0.9998),
            prior_damping: c(2.0),
            prior_std: [c(60.0), c(5.0)],
            noise_std: c(0.05),
            stiffness_range: [c(10.0), c(1000.0)],
            damping_range: [c(0.0), c(50.0)],
            bias_limit: c(5.0),
            bias_time: c(1.0),
            engage: c(1e-4),
            guard: c(2e-3),
            excited_std: c(2.0),
            plan_time: c(0.05),
        }
    }
}

/// Conditions of the estimator, one bit each (telemetry `contact.flags`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct EstimatorFlags(pub u8);

impl EstimatorFlags {
    /// The plug is in contact (the RLS ran this step).
    pub const CONTACT: Self = Self(1 << 0);
    /// In contact but not yet excited: the stiffness is still mostly the prior.
    pub const NO_EXCITATION: Self = Self(1 << 1);
    /// The raw estimate left the plausible box: the law gets the projection.
    pub const OUT_OF_RANGE: Self = Self(1 << 2);
    /// A non-finite input or update: the step was skipped or the estimator reset.
    pub const NON_FINITE: Self = Self(1 << 3);
    /// The bias estimate reached `bias_limit`.
    pub const BIAS_LIMIT: Self = Self(1 << 4);
    /// Number of flags.
    pub const COUNT: usize = 5;

    /// Whether any flag of `o` is set.
    pub const fn contains(self, o: Self) -> bool {
        self.0 & o.0 != 0
    }
}

impl core::ops::BitOrAssign for EstimatorFlags {
    fn bitor_assign(&mut self, rhs: Self) {
        self.0 |= rhs.0;
    }
}

/// What the estimator hands to the law, always finite and inside the plausible box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactEstimate<T> {
    /// `Ke^` (N/m).
    pub stiffness: T,
    /// `Be^` (N s/m).
    pub damping: T,
    /// `b^` (N).
    pub bias: T,
}

/// One measurement of the contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSample<T> {
    /// Penetration `d = ye - X3` (m).
    pub depth: T,
    /// `d'` (m/s).
    pub rate: T,
    /// The force sensor's reading (N).
    pub force: T,
}

/// Estimator memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimator<T> {
    /// Raw RLS estimate `theta = [Ke, Be]`.
    pub theta: [T; 2],
    /// RLS matrix `P` (in units of `noise_std^2`: the covariance is `noise_std^2 P`).
    pub p: [[T; 2]; 2],
    /// Bias estimate (N).
    pub bias: T,
    /// Steps in contact since the last exit.
    pub contact_steps: u32,
    /// Flags of the last update.
    pub flags: EstimatorFlags,
    /// How many updates raised each flag (index = bit), saturating.
    pub counters: [u32; EstimatorFlags::COUNT],
    /// Standard deviations of `[Ke^, Be^]` and their covariance (`noise_std^2 P`; N/m,
    /// N s/m) after the last update: the excitation test and the telemetry read them,
    /// one evaluation (two square roots) a step.
    pub std: [T; 3],
}

fn clamp<T: Real>(v: T, lo: T, hi: T) -> T {
    v.max(lo).min(hi)
}

/// Standard deviations of `[Ke^, Be^]` and their covariance from `P` (N/m, N s/m).
fn std_of<T: Real>(p: &[[T; 2]; 2], cfg: &EstimatorConfig<T>) -> [T; 3] {
    let n2 = cfg.noise_std * cfg.noise_std;
    [
        (p[0][0] * n2).max(T::zero()).sqrt(),
        (p[1][1] * n2).max(T::zero()).sqrt(),
        p[0][1] * n2,
    ]
}

impl<T: Real> Estimator<T> {
    /// At the prior: `Ke = prior_stiffness`, `Be = prior_damping`, no bias.
    pub fn new(cfg: &EstimatorConfig<T>, prior_stiffness: T) -> Self {
        let p = Self::p0(cfg);
        Self {
            theta: [prior_stiffness, cfg.prior_damping],
            p,
            bias: T::zero(),
            contact_steps: 0,
            flags: EstimatorFlags::default(),
            counters: [0; EstimatorFlags::COUNT],
            std: std_of(&p, cfg),
        }
    }

    fn p0(cfg: &EstimatorConfig<T>) -> [[T; 2]; 2] {
        let n2 = cfg.noise_std * cfg.noise_std;
        let z = T::zero();
        [
            [cfg.prior_std[0] * cfg.prior_std[0] / n2, z],
            [z, cfg.prior_std[1] * cfg.prior_std[1] / n2],
        ]
    }

    /// The estimate for the law: finite, projected onto the plausible box.
    pub fn estimate(&self, cfg: &EstimatorConfig<T>) -> ContactEstimate<T> {
        let k = cfg.stiffness_range;
        let b = cfg.damping_range;
        ContactEstimate {
            stiffness: clamp(self.theta[0], k[0], k[1]),
            damping: clamp(self.theta[1], b[0], b[1]),
            bias: clamp(self.bias, -cfg.bias_limit, cfg.bias_limit),
        }
    }

    /// One update with a measured sample over `dt`. `prior` is the mission's assumed
    /// stiffness; `bottom` the depth of the jack's hard bottom, beyond which the
    /// spring-damper model does not hold and the RLS pauses.
    pub fn update(
        &mut self,
        cfg: &EstimatorConfig<T>,
        [prior, bottom]: [T; 2],
        sample: &ContactSample<T>,
        dt: T,
    ) {
        let (d, d_rate, fm) = (sample.depth, sample.rate, sample.force);
        let mut flags = EstimatorFlags::default();
        // `&`, not `&&`: the tests are cheap, and each short cut is a branch.
        if !(d.is_finite() & d_rate.is_finite() & fm.is_finite()) {
            flags |= EstimatorFlags::NON_FINITE;
            self.finish(flags);
            return;
        }
        if d < -cfg.guard {
            // Free flight: the reading is the bias.
            let a = clamp(dt / cfg.bias_time, T::zero(), T::one());
            self.bias += a * (fm - self.bias);
            self.contact_steps = 0;
        } else if d > cfg.engage {
            flags |= EstimatorFlags::CONTACT;
            self.contact_steps = self.contact_steps.saturating_add(1);
            if d < bottom {
                self.rls(cfg, [d, d_rate], fm - self.bias);
            }
        }
        if self.bias.abs() >= cfg.bias_limit {
            flags |= EstimatorFlags::BIAS_LIMIT;
            self.bias = clamp(self.bias, -cfg.bias_limit, cfg.bias_limit);
        }
        let ok = self
            .theta
            .iter()
            .chain(self.p.iter().flatten())
            .fold(self.bias.is_finite(), |ok, v| ok & v.is_finite());
        if !ok {
            flags |= EstimatorFlags::NON_FINITE;
            let bias = if self.bias.is_finite() {
                self.bias
            } else {
                T::zero()
            };
            let (steps, counters) = (self.contact_steps, self.counters);
            *self = Self::new(cfg, prior);
            self.bias = bias;
            self.contact_steps = steps;
            self.counters = counters;
        }
        let (k, b) = (cfg.stiffness_range, cfg.damping_range);
        let inside = (self.theta[0] >= k[0])
            & (self.theta[0] <= k[1])
            & (self.theta[1] >= b[0])
            & (self.theta[1] <= b[1]);
        if !inside {
            flags |= EstimatorFlags::OUT_OF_RANGE;
        }
        self.std = std_of(&self.p, cfg);
        if flags.contains(EstimatorFlags::CONTACT) & (self.std[0] > cfg.excited_std) {
            flags |= EstimatorFlags::NO_EXCITATION;
        }
        self.finish(flags);
    }

    fn finish(&mut self, flags: EstimatorFlags) {
        self.flags = flags;
        // Adds the bit itself (0 or 1): no branch per counter.
        for (bit, n) in self.counters.iter_mut().enumerate() {
            *n = n.saturating_add(u32::from((flags.0 >> bit) & 1));
        }
    }

    /// `k = P phi / (lambda + phi^T P phi)`, `theta += k (y - phi^T theta)`,
    /// `P = (P - k phi^T P) / lambda`, symmetrized and capped at `P0`.
    fn rls(&mut self, cfg: &EstimatorConfig<T>, phi: [T; 2], y: T) {
        let p = self.p;
        let pphi = [
            p[0][0] * phi[0] + p[0][1] * phi[1],
            p[1][0] * phi[0] + p[1][1] * phi[1],
        ];
        let lambda = cfg.forgetting;
        let den = lambda + phi[0] * pphi[0] + phi[1] * pphi[1];
        if !(den > T::zero()) {
            return;
        }
        let k = [pphi[0] / den, pphi[1] / den];
        let err = y - (phi[0] * self.theta[0] + phi[1] * self.theta[1]);
        self.theta[0] += k[0] * err;
        self.theta[1] += k[1] * err;
        let mut n = [[T::zero(); 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                n[i][j] = (p[i][j] - k[i] * pphi[j]) / lambda;
            }
        }
        let off = (n[0][1] + n[1][0]) * c(0.5);
        n[0][1] = off;
        n[1][0] = off;
        // Cap at P0: forgetting without excitation must not wind the covariance up.
        let p0 = Self::p0(cfg);
        let r = (p0[0][0] / n[0][0]).min(p0[1][1] / n[1][1]);
        if r < T::one() {
            for row in n.iter_mut() {
                for v in row.iter_mut() {
                    *v *= r;
                }
            }
        }
        // A positive definite P: otherwise restart the information from the prior.
        if !(n[0][0] > T::zero() && n[1][1] > T::zero() && n[0][0] * n[1][1] > off * off) {
            n = p0;
        }
        self.p = n;
    }
}

/// The planner's view of the stiffness: a critically damped second-order filter of the
/// estimate, so the re-planned references are C2 with exact derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanStiffness<T> {
    /// `Kp` (N/m).
    pub k: T,
    /// `Kp'`.
    pub k_d: T,
    /// `Kp''`.
    pub k_dd: T,
}

impl<T: Real> PlanStiffness<T> {
    /// At rest at `k`.
    pub fn at(k: T) -> Self {
        Self {
            k,
            k_d: T::zero(),
            k_dd: T::zero(),
        }
    }

    /// `Kp'' = w^2 (K^ - Kp) - 2 w Kp'`, `w = 1 / plan_time`, semi-implicit Euler (stable
    /// for any step); the result is clamped to the plausible range.
    pub fn update(&mut self, cfg: &EstimatorConfig<T>, target: T, dt: T) {
        let w = T::one() / cfg.plan_time;
        // Backward Euler on the velocity: v+ = (v + dt w^2 (K - k)) / (1 + 2 dt w + dt^2 w^2).
        let v = (self.k_d + dt * w * w * (target - self.k))
            / (T::one() + dt * w * c(2.0) + dt * dt * w * w);
        self.k += dt * v;
        self.k_dd = w * w * (target - self.k) - w * c(2.0) * v;
        self.k_d = v;
        let r = cfg.stiffness_range;
        if !(self.k.is_finite() && self.k_d.is_finite() && self.k_dd.is_finite()) {
            *self = Self::at(clamp(target, r[0], r[1]));
        }
        if self.k < r[0] || self.k > r[1] {
            *self = Self::at(clamp(self.k, r[0], r[1]));
        }
    }
}
