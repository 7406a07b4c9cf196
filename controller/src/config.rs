//! Typed configuration of every gain and parameter of the controller (paper Sections 3-4,
//! notes Sections 6-7), with the paper's values as defaults and a validator that names the
//! offending field.
//!
//! Values marked **ours** are not given by the paper; they are our choices, documented in
//! `docs/CONTROLLER.md`.

use crate::config_keys::{self, key_name, key_names};
use crate::contact::EstimatorConfig;
use crate::model::params::ParamError;
use crate::model::Params;
use crate::nav::NavConfig;
use crate::real::{c, Real};
use crate::squeeze::SqueezeConfig;

mod actuators;
mod inputs;
pub use actuators::ActuatorModel;
pub use inputs::{FilterConfig, InputLimits};

/// Which control law drives the inner loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum LawKind {
    /// Prescribed-performance sliding mode with RBF compensation (paper Eq. 33).
    Ppc,
    /// Task-space PD baseline (paper's "literature [25]").
    Pd,
}

/// Which mission reference to fly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Profile {
    /// The paper's piecewise-linear profile as printed (velocity kinks at 5 s and 15 s).
    Literal,
    /// **Ours**: corners rounded with quintic velocity blends (C2 position), the small
    /// position jumps removed.
    Smoothed,
}

/// How stage 3 uses the contact estimate (docs/CONTROLLER.md, "Mission modes").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum MissionMode {
    /// The paper as printed: `Fd = stiffness (ye - Xd3)` with the assumed stiffness, no
    /// use of the estimate (it still runs and is reported).
    Planned,
    /// Depth-governed docking (**default**): the plug goes to full depth along the plan;
    /// `Fd = Ke^ (ye - Xd3) - Be^ Xd3'` is the estimated jack's force on the plan.
    Docking,
    /// Force-governed pressing: the plan's force ramp is tracked at whatever depth the
    /// estimated jack needs, `Xd3 = ye - Fd / Ke^`, stopping short of the bottom
    /// (`Faults::FORCE_UNREACHABLE` if the force needs more depth).
    Pressing,
}

/// What to do when the tracking error is already outside the funnel at enable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum InitialFunnelPolicy {
    /// Widen `mu0` so the initial error sits at `1 / widen_factor` of the funnel (flagged).
    Widen,
    /// Keep `mu0`; the transformation is clamped at the edge until the error re-enters
    /// (flagged every step it is clamped).
    Clamp,
}

/// Mission reference (paper Section 4, notes Section 7).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct MissionConfig<T> {
    /// Literal or smoothed.
    pub profile: Profile,
    /// **Ours**: width of each corner blend of the smoothed profile (s).
    pub blend: T,
    /// Jack mouth on the carrier y axis `ye` (m); the force profile is
    /// `Fyd = stiffness (ye - Xd3)` in stage 3.
    pub mouth: T,
    /// Force-profile slope `Ke` (N/m): the paper's 80. Also the estimator's prior.
    pub stiffness: T,
    /// How the stage-3 references use the contact estimate (absent from a file: docking).
    #[cfg_attr(feature = "serde", serde(default = "default_mode"))]
    pub mode: MissionMode,
    /// **Ours**: depth of the jack's hard bottom past the mouth (m), as the controller
    /// believes it (the plan's full depth is 0.4 m).
    #[cfg_attr(feature = "serde", serde(default = "default_bottom"))]
    pub bottom: T,
    /// **Ours**: pressing stops this far short of the bottom (m).
    #[cfg_attr(feature = "serde", serde(default = "default_press_margin"))]
    pub press_margin: T,
    /// **Ours**: width of the pressing depth limit's C1 rounding (m).
    #[cfg_attr(feature = "serde", serde(default = "default_press_blend"))]
    pub press_blend: T,
}

#[cfg(feature = "serde")]
fn default_gain_edge<T: Real>() -> T {
    c(0.9)
}
#[cfg(feature = "serde")]
fn default_mode() -> MissionMode {
    MissionMode::Docking
}
#[cfg(feature = "serde")]
fn default_bottom<T: Real>() -> T {
    c(0.401)
}
#[cfg(feature = "serde")]
fn default_press_margin<T: Real>() -> T {
    c(2.5e-4)
}
#[cfg(feature = "serde")]
fn default_press_blend<T: Real>() -> T {
    c(5e-4)
}

/// Impedance outer loop `MBt (Xc'' - Xd'') + BBt (Xc' - Xd') + KBt (Xc - Xd) = Fe - Fd`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ImpedanceConfig<T> {
    /// `MBt` diagonal.
    pub mass: [T; 4],
    /// `BBt` diagonal.
    pub damping: [T; 4],
    /// `KBt` diagonal.
    pub stiffness: [T; 4],
}

/// Prescribed performance `mu(t) = (mu0 - muinf) exp(-alpha t) + muinf`, bounds
/// `-kappa_lo mu < e_i < kappa_hi mu` (Eqs. 20-22).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct FunnelConfig<T> {
    /// `mu0`.
    pub mu0: T,
    /// `mu_inf`.
    pub mu_inf: T,
    /// `alpha` (1/s).
    pub alpha: T,
    /// Lower bound factors `kappa_lo` (the paper's `kappa` underbar).
    pub kappa_lo: [T; 4],
    /// Upper bound factors `kappa_hi` (the paper's `kappa` overbar).
    pub kappa_hi: [T; 4],
    /// **Ours**: fraction of the funnel at which the transformation is clamped
    /// (`|nu| <= edge`), so it stays finite.
    pub edge: T,
    /// **Ours**: fraction of the funnel beyond which the transformation is continued by
    /// its tangent (bounded gain, docs/CONTROLLER.md "Measurement noise"); `1` = off (the
    /// paper's unbounded gain up to `edge`). Absent from a file: 0.9.
    #[cfg_attr(feature = "serde", serde(default = "default_gain_edge"))]
    pub gain_edge: T,
    /// **Ours**: policy for an initial error outside the funnel.
    pub initial_policy: InitialFunnelPolicy,
    /// **Ours**: with `Widen`, the initial error is placed at `1 / widen_factor` of the
    /// widened funnel.
    pub widen_factor: T,
}

/// Sliding-mode gains (Eqs. 28, 33).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct PpcConfig<T> {
    /// `K` diagonal: the paper's 15.
    pub k: [T; 4],
    /// **Ours**: slope of the sliding surface `S = slope e_delta + e_delta'` (the paper's
    /// `Lambda` of Eq. 28, value not given).
    pub slope: [T; 4],
}

/// RBF network `fX^ = W^T phi(y)` and its update (Eq. 34).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct RbfConfig<T> {
    /// Off: the network output is zero and the weights are not updated.
    pub enabled: bool,
    /// Centre values `c_j` (each centre is `c_j * [1..1]` in the 20-dimensional input).
    pub centres: [T; 9],
    /// Width `b`.
    pub width: T,
    /// Learning rate `Lambda_i` of Eq. 34 (not the surface slope).
    pub rate: [T; 4],
    /// Leakage `beta_i`.
    pub leak: [T; 4],
}

/// Task-space PD baseline `tauX = Kp (Xc - X) + Kd (Xc' - X') - Fe`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct PdConfig<T> {
    /// Proportional gains (N/m, N m/rad).
    pub kp: [T; 4],
    /// Derivative gains.
    pub kd: [T; 4],
}

/// The whole controller configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        deny_unknown_fields,
        bound(deserialize = "T: Real + serde::Deserialize<'de>")
    )
)]
pub struct Config<T> {
    /// The controller's nominal model (may differ from the plant).
    pub model: Params<T>,
    /// Control period (s): the paper's 1 ms.
    pub dt: T,
    /// Motors start this long after the capture (s): the paper's 1.5 s.
    pub motor_start: T,
    /// Enable by itself at `motor_start` (the mission) or wait for an Enable command.
    pub auto_enable: bool,
    /// Inner-loop law.
    pub law: LawKind,
    /// Online contact estimator (**ours**; absent from a file: our defaults).
    #[cfg_attr(feature = "serde", serde(default = "EstimatorConfig::default_values"))]
    pub contact: EstimatorConfig<T>,
    /// Mission reference.
    pub mission: MissionConfig<T>,
    /// Impedance outer loop.
    pub impedance: ImpedanceConfig<T>,
    /// Compensate the measured contact force in the inner loop.
    pub force_feedforward: bool,
    /// Prescribed performance.
    pub funnel: FunnelConfig<T>,
    /// PPC gains.
    pub ppc: PpcConfig<T>,
    /// RBF network.
    pub rbf: RbfConfig<T>,
    /// PD gains.
    pub pd: PdConfig<T>,
    /// Per-actuator torque limits `[tau0, tau1..tau6]` (N m); infinite = off (the paper).
    pub torque_limit: [T; 7],
    /// Sensor plausibility limits.
    pub input_limits: InputLimits<T>,
    /// What the controller knows of its actuators (absent from a file: the paper's).
    #[cfg_attr(feature = "serde", serde(default = "ActuatorModel::paper"))]
    pub actuators: ActuatorModel<T>,
    /// Measurement filtering (absent from a file: off).
    #[cfg_attr(feature = "serde", serde(default = "FilterConfig::off"))]
    pub filter: FilterConfig<T>,
    /// Consecutive refused steps after which the controller latches safe mode.
    pub fault_limit: u32,
    /// Internal-force (squeeze) regulation (absent from a file: off, the paper's).
    #[cfg_attr(feature = "serde", serde(default = "SqueezeConfig::off"))]
    pub squeeze: SqueezeConfig<T>,
    /// Navigation tuning for the flight sensor suite (`step_flight`; absent from a file:
    /// the nominal suite's, docs/MODEL.md "Flight sensor suite").
    #[cfg_attr(feature = "serde", serde(default = "NavConfig::nominal"))]
    pub nav: NavConfig<T>,
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ConfigError {
    /// The offending field, e.g. `"funnel.mu0"`.
    pub field: &'static str,
    /// What is wrong.
    pub reason: ConfigErrorReason,
}

/// Kinds of configuration errors. Not `#[non_exhaustive]` on purpose: the C ABI gives
/// each its own `DSR_CONFIG_REASON_*` code, and a new kind must not build until it has one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ConfigErrorReason {
    /// NaN or infinite where a finite value is required.
    NonFinite,
    /// Must be > 0.
    NonPositive,
    /// Must be >= 0.
    Negative,
    /// Outside its allowed interval.
    OutOfRange,
    /// Inconsistent with another field (e.g. `mu0 <= mu_inf`).
    Inconsistent,
}

impl core::fmt::Display for ConfigErrorReason {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "is not finite",
            Self::NonPositive => "must be > 0",
            Self::Negative => "must be >= 0",
            Self::OutOfRange => "is out of range",
            Self::Inconsistent => "is inconsistent with the other settings",
        })
    }
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "config `{}` {}", self.field, self.reason)
    }
}

impl core::error::Error for ConfigError {}

impl From<ParamError> for ConfigError {
    fn from(e: ParamError) -> Self {
        Self {
            // The key table's name (`model.` prefixed).
            field: config_keys::model_name(e.field).unwrap_or(e.field),
            reason: match e.kind {
                crate::model::ParamErrorKind::NonFinite => ConfigErrorReason::NonFinite,
                crate::model::ParamErrorKind::NonPositive => ConfigErrorReason::NonPositive,
            },
        }
    }
}

fn err(field: &'static str, reason: ConfigErrorReason) -> ConfigError {
    ConfigError { field, reason }
}

fn positive<T: Real>(field: &'static str, v: T) -> Result<(), ConfigError> {
    if !v.is_finite() {
        Err(err(field, ConfigErrorReason::NonFinite))
    } else if v > T::zero() {
        Ok(())
    } else {
        Err(err(field, ConfigErrorReason::NonPositive))
    }
}

fn non_negative<T: Real>(field: &'static str, v: T) -> Result<(), ConfigError> {
    if !v.is_finite() {
        Err(err(field, ConfigErrorReason::NonFinite))
    } else if v >= T::zero() {
        Ok(())
    } else {
        Err(err(field, ConfigErrorReason::Negative))
    }
}

fn all_positive<T: Real, const N: usize>(
    fields: &[&'static str; N],
    v: &[T; N],
) -> Result<(), ConfigError> {
    fields.iter().zip(v).try_for_each(|(f, x)| positive(f, *x))
}

fn all_non_negative<T: Real, const N: usize>(
    fields: &[&'static str; N],
    v: &[T; N],
) -> Result<(), ConfigError> {
    fields
        .iter()
        .zip(v)
        .try_for_each(|(f, x)| non_negative(f, *x))
}

impl<T: Real> Default for Config<T> {
    fn default() -> Self {
        Self::paper()
    }
}

impl<T: Real> Config<T> {
    /// The paper's gains and parameters; where the paper is silent, ours (marked). The
    /// reference profile is the smoothed one (ours): the literal profile's velocity kinks
    /// cost millimetres of transient error (docs/RESULTS.md); select `Profile::Literal` to
    /// fly exactly what the paper printed.
    pub fn paper() -> Self {
        let four = |x: f64| [c::<T>(x); 4];
        let centres = [-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8].map(c::<T>);
        let inf = c::<T>(f64::INFINITY);
        Self {
            model: Params::paper(),
            dt: c(1e-3),
            motor_start: c(1.5),
            auto_enable: true,
            law: LawKind::Ppc,
            contact: EstimatorConfig::default_values(),
            mission: MissionConfig {
                profile: Profile::Smoothed,
                blend: c(1.0),
                mouth: c(0.7646),
                stiffness: c(80.0),
                mode: MissionMode::Docking,
                bottom: c(0.401),
                press_margin: c(2.5e-4),
                press_blend: c(5e-4),
            },
            impedance: ImpedanceConfig {
                mass: four(10.0),
                damping: four(1500.0),
                stiffness: four(5800.0),
            },
            force_feedforward: true,
            funnel: FunnelConfig {
                mu0: c(0.5),
                mu_inf: c(0.01),
                alpha: c(5.0),
                kappa_lo: four(1.0),
                kappa_hi: four(1.0),
                edge: c(0.999),
                gain_edge: c(0.9),
                initial_policy: InitialFunnelPolicy::Widen,
                widen_factor: c(2.0),
            },
            ppc: PpcConfig {
                k: four(15.0),
                slope: four(5.0),
            },
            rbf: RbfConfig {
                enabled: true,
                centres,
                width: c(3.0),
                rate: four(5.0),
                leak: four(1.0),
            },
            pd: PdConfig {
                // Matched to PPC's small-error dynamics (slope K = 75 1/s^2,
                // slope + K = 20 1/s) times the diagonal of the nominal MX at the capture
                // configuration, [1170, 60.1, 70.1, 100.1]; see docs/CONTROLLER.md.
                kp: [c(87_800.0), c(4_510.0), c(5_260.0), c(7_510.0)],
                kd: [c(23_400.0), c(1_200.0), c(1_400.0), c(2_000.0)],
            },
            torque_limit: [inf; 7],
            input_limits: InputLimits {
                position: c(1e4),
                angle: c(100.0),
                speed: c(100.0),
                rate: c(100.0),
                force: c(1e4),
                time_jump: c(InputLimits::<T>::DEFAULT_TIME_JUMP),
                period_tolerance: c(InputLimits::<T>::DEFAULT_PERIOD_TOLERANCE),
            },
            fault_limit: 50,
            filter: FilterConfig::off(),
            squeeze: SqueezeConfig::off(),
            actuators: ActuatorModel::paper(),
            nav: NavConfig::nominal(),
        }
    }

    /// A flight configuration: the paper's mission and gains within a flight carrier's
    /// actuators: carrier 10 N m, joints 50 N m, a 20 N m s wheel, the start shaped to them
    /// and mismatch detection on (docs/MODEL.md "flight profile").
    pub fn flight() -> Self {
        let mut cfg = Self::paper();
        cfg.torque_limit = [
            c(10.0),
            c(50.0),
            c(50.0),
            c(50.0),
            c(50.0),
            c(50.0),
            c(50.0),
        ];
        cfg.actuators = ActuatorModel::flight();
        cfg
    }

    /// Validates every field; the error names the first bad one.
    pub fn validated(self) -> Result<Self, ConfigError> {
        self.model.validated()?;
        positive(key_name!("dt"), self.dt)?;
        // The discrete laws (backward-Euler impedance filter, funnel derivative, RBF
        // update) are designed for a 1 kHz loop; beyond 10 ms they are not what was verified.
        if self.dt > c(0.01) {
            return Err(err(key_name!("dt"), ConfigErrorReason::OutOfRange));
        }
        non_negative(key_name!("motor_start"), self.motor_start)?;
        positive(key_name!("mission.blend"), self.mission.blend)?;
        positive(key_name!("mission.mouth"), self.mission.mouth)?;
        positive(key_name!("mission.stiffness"), self.mission.stiffness)?;
        positive(key_name!("mission.bottom"), self.mission.bottom)?;
        non_negative(key_name!("mission.press_margin"), self.mission.press_margin)?;
        positive(key_name!("mission.press_blend"), self.mission.press_blend)?;
        if self.mission.press_margin + self.mission.press_blend >= self.mission.bottom {
            return Err(err(
                key_name!("mission.press_margin"),
                ConfigErrorReason::Inconsistent,
            ));
        }
        let e = &self.contact;
        positive(key_name!("contact.forgetting"), e.forgetting)?;
        if e.forgetting > T::one() {
            return Err(err(
                key_name!("contact.forgetting"),
                ConfigErrorReason::OutOfRange,
            ));
        }
        non_negative(key_name!("contact.prior_damping"), e.prior_damping)?;
        all_positive(&key_names!("contact.prior_std", 2), &e.prior_std)?;
        positive(key_name!("contact.noise_std"), e.noise_std)?;
        positive(
            key_name!("contact.stiffness_range[0]"),
            e.stiffness_range[0],
        )?;
        positive(
            key_name!("contact.stiffness_range[1]"),
            e.stiffness_range[1],
        )?;
        if e.stiffness_range[0] >= e.stiffness_range[1]
            || self.mission.stiffness < e.stiffness_range[0]
            || self.mission.stiffness > e.stiffness_range[1]
        {
            return Err(err(
                key_name!("contact.stiffness_range[0]"),
                ConfigErrorReason::Inconsistent,
            ));
        }
        non_negative(key_name!("contact.damping_range[0]"), e.damping_range[0])?;
        positive(key_name!("contact.damping_range[1]"), e.damping_range[1])?;
        if e.damping_range[0] >= e.damping_range[1]
            || e.prior_damping < e.damping_range[0]
            || e.prior_damping > e.damping_range[1]
        {
            return Err(err(
                key_name!("contact.damping_range[0]"),
                ConfigErrorReason::Inconsistent,
            ));
        }
        positive(key_name!("contact.bias_limit"), e.bias_limit)?;
        positive(key_name!("contact.bias_time"), e.bias_time)?;
        non_negative(key_name!("contact.engage"), e.engage)?;
        non_negative(key_name!("contact.guard"), e.guard)?;
        positive(key_name!("contact.excited_std"), e.excited_std)?;
        positive(key_name!("contact.plan_time"), e.plan_time)?;
        all_positive(&key_names!("impedance.mass", 4), &self.impedance.mass)?;
        all_non_negative(&key_names!("impedance.damping", 4), &self.impedance.damping)?;
        all_non_negative(
            &key_names!("impedance.stiffness", 4),
            &self.impedance.stiffness,
        )?;
        let f = &self.funnel;
        positive(key_name!("funnel.mu_inf"), f.mu_inf)?;
        positive(key_name!("funnel.mu0"), f.mu0)?;
        if f.mu0 <= f.mu_inf {
            return Err(err(
                key_name!("funnel.mu0"),
                ConfigErrorReason::Inconsistent,
            ));
        }
        positive(key_name!("funnel.alpha"), f.alpha)?;
        all_positive(&key_names!("funnel.kappa_lo", 4), &f.kappa_lo)?;
        all_positive(&key_names!("funnel.kappa_hi", 4), &f.kappa_hi)?;
        positive(key_name!("funnel.edge"), f.edge)?;
        if f.edge >= T::one() {
            return Err(err(key_name!("funnel.edge"), ConfigErrorReason::OutOfRange));
        }
        positive(key_name!("funnel.gain_edge"), f.gain_edge)?;
        if f.gain_edge > T::one() {
            return Err(err(
                key_name!("funnel.gain_edge"),
                ConfigErrorReason::OutOfRange,
            ));
        }
        positive(key_name!("funnel.widen_factor"), f.widen_factor)?;
        if f.widen_factor <= T::one() {
            return Err(err(
                key_name!("funnel.widen_factor"),
                ConfigErrorReason::OutOfRange,
            ));
        }
        all_positive(&key_names!("ppc.k", 4), &self.ppc.k)?;
        all_positive(&key_names!("ppc.slope", 4), &self.ppc.slope)?;
        key_names!("rbf.centres", 9)
            .iter()
            .zip(&self.rbf.centres)
            .try_for_each(|(f, x)| {
                if x.is_finite() {
                    Ok(())
                } else {
                    Err(err(f, ConfigErrorReason::NonFinite))
                }
            })?;
        positive(key_name!("rbf.width"), self.rbf.width)?;
        all_positive(&key_names!("rbf.rate", 4), &self.rbf.rate)?;
        all_non_negative(&key_names!("rbf.leak", 4), &self.rbf.leak)?;
        all_positive(&key_names!("pd.kp", 4), &self.pd.kp)?;
        all_non_negative(&key_names!("pd.kd", 4), &self.pd.kd)?;
        // Infinite torque limits mean "off"; NaN or <= 0 is an error.
        for (f, t) in key_names!("torque_limit", 7).iter().zip(&self.torque_limit) {
            // NaN and -inf are errors; +inf means "no limit".
            if !t.is_finite() && !(*t > T::zero()) {
                return Err(err(f, ConfigErrorReason::NonFinite));
            }
            if !(*t > T::zero()) {
                return Err(err(f, ConfigErrorReason::NonPositive));
            }
        }
        let a = &self.actuators;
        if !(a.wheel_momentum > T::zero()) {
            return Err(err(
                key_name!("actuators.wheel_momentum"),
                ConfigErrorReason::NonPositive,
            ));
        }
        positive(key_name!("actuators.start_authority"), a.start_authority)?;
        if a.start_authority > T::one() {
            return Err(err(
                key_name!("actuators.start_authority"),
                ConfigErrorReason::OutOfRange,
            ));
        }
        non_negative(key_name!("actuators.start_time"), a.start_time)?;
        if !(a.mismatch_ratio > T::zero()) {
            return Err(err(
                key_name!("actuators.mismatch_ratio"),
                ConfigErrorReason::NonPositive,
            ));
        }
        non_negative(key_name!("actuators.mismatch_floor"), a.mismatch_floor)?;
        positive(
            key_name!("actuators.mismatch_bandwidth"),
            a.mismatch_bandwidth,
        )?;
        let l = &self.input_limits;
        positive(key_name!("input_limits.position"), l.position)?;
        positive(key_name!("input_limits.angle"), l.angle)?;
        positive(key_name!("input_limits.speed"), l.speed)?;
        positive(key_name!("input_limits.rate"), l.rate)?;
        positive(key_name!("input_limits.force"), l.force)?;
        positive(key_name!("input_limits.time_jump"), l.time_jump)?;
        if !(l.time_jump >= T::one()) {
            return Err(err(
                key_name!("input_limits.time_jump"),
                ConfigErrorReason::OutOfRange,
            ));
        }
        positive(
            key_name!("input_limits.period_tolerance"),
            l.period_tolerance,
        )?;
        if !(l.period_tolerance < T::one()) {
            return Err(err(
                key_name!("input_limits.period_tolerance"),
                ConfigErrorReason::OutOfRange,
            ));
        }
        non_negative(
            key_name!("filter.angle_bandwidth"),
            self.filter.angle_bandwidth,
        )?;
        non_negative(
            key_name!("filter.rate_bandwidth"),
            self.filter.rate_bandwidth,
        )?;
        non_negative(key_name!("filter.rate_noise"), self.filter.rate_noise)?;
        non_negative(key_name!("filter.accel_walk"), self.filter.accel_walk)?;
        non_negative(key_name!("filter.angle_noise"), self.filter.angle_noise)?;
        for (name, v) in key_names!("squeeze.setpoint", 3)
            .iter()
            .zip(self.squeeze.setpoint)
        {
            if !v.is_finite() {
                return Err(err(name, ConfigErrorReason::NonFinite));
            }
        }
        all_non_negative(&key_names!("squeeze.band", 2), &self.squeeze.band)?;
        self.nav.check()?;
        if self.fault_limit == 0 {
            return Err(err(
                key_name!("fault_limit"),
                ConfigErrorReason::NonPositive,
            ));
        }
        Ok(self)
    }
}
