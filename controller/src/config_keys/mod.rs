//! The configuration key table: a stable `u16` key for every scalar of [`Config`], the
//! addressing used by `ConfigSet` / `ConfigSetBatch` on the HIL link (docs/PROTOCOL.md,
//! "Configuration key table").
//!
//! Arrays are addressed element by element; enums and bools travel as small integers,
//! `fault_limit` as an integer, everything else as the value in its SI unit. Keys are
//! grouped by section (`0x00xx` top level, `0x01xx` model, `0x02xx` mission, `0x03xx`
//! impedance, `0x04xx` funnel, `0x05xx` PPC, `0x06xx` RBF, `0x07xx` PD, `0x08xx` torque
//! limits, `0x09xx` input limits, `0x0Axx` contact estimator, `0x0Bxx` measurement filter, `0x0Cxx` actuator model, `0x0Dxx` squeeze regulation, `0x0Exx` navigation). **A key, once published, keeps its meaning**: new
//! parameters get new keys.
//!
//! `no_std`, no allocation, no panics: [`get`] and [`set`] are one `match` each.
//!
//! This table is the one list of the configuration's fields: `names.rs` ties `Config`
//! (every field must have a row, or the crate does not build) and `Config::validated`
//! (it names fields only by the table's strings) to it at compile time.

use crate::config::{Config, InitialFunnelPolicy, LawKind, MissionMode, Profile};
use crate::real::Real;

/// Why [`set`] refused a value: the key and what is wrong with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct KeyError {
    /// The refused key.
    pub key: u16,
    /// What is wrong.
    pub kind: KeyErrorKind,
}

/// Kinds of [`KeyError`]. Not `#[non_exhaustive]` on purpose: the adapters map each
/// kind to a Nack reason and a C status code, and a new kind must not build until they do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum KeyErrorKind {
    /// The key is not in the table.
    UnknownKey,
    /// NaN or infinite (`+inf` is allowed for the torque limits: "no limit").
    NonFinite,
    /// Not a valid enum index, bool (0 or 1) or integer for the key.
    OutOfRange,
}

impl KeyErrorKind {
    /// The error of `key`.
    pub const fn at(self, key: u16) -> KeyError {
        KeyError { key, kind: self }
    }
}

impl core::fmt::Display for KeyErrorKind {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::UnknownKey => "is not in the key table",
            Self::NonFinite => "needs a finite value",
            Self::OutOfRange => "value is out of range (enum index, bool or integer)",
        })
    }
}

impl core::fmt::Display for KeyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match name(self.key) {
            Some(n) => write!(f, "config key 0x{:04X} `{}` {}", self.key, n, self.kind),
            None => write!(f, "config key 0x{:04X} {}", self.key, self.kind),
        }
    }
}

impl core::error::Error for KeyError {}

/// How a key's value is carried (for documentation and tools).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KeyKind {
    /// A finite real in the field's SI unit.
    Real,
    /// A real > 0 or `+inf` (= off): the torque limits.
    Limit,
    /// 0 = false, 1 = true.
    Bool,
    /// `LawKind`: 0 = Ppc, 1 = Pd.
    Law,
    /// `Profile`: 0 = Literal, 1 = Smoothed.
    Profile,
    /// `InitialFunnelPolicy`: 0 = Widen, 1 = Clamp.
    Policy,
    /// An integer 0 ..= 2^32 - 1.
    Count,
    /// `MissionMode`: 0 = Planned, 1 = Docking, 2 = Pressing.
    Mode,
}

impl KeyKind {
    /// Short name used in the documented table.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Real => "real",
            Self::Limit => "real > 0 or +inf",
            Self::Bool => "bool: 0 false, 1 true",
            Self::Law => "enum: 0 ppc, 1 pd",
            Self::Profile => "enum: 0 literal, 1 smoothed",
            Self::Policy => "enum: 0 widen, 1 clamp",
            Self::Count => "integer (u32)",
            Self::Mode => "enum: 0 planned, 1 docking, 2 pressing",
        }
    }
}

fn to_f64<T: Real>(v: T) -> f64 {
    nalgebra::try_convert::<T, f64>(v).unwrap_or(f64::NAN)
}

/// Whether `v` is an integer in `0..=max`.
fn integer(v: f64, max: f64) -> Result<f64, KeyErrorKind> {
    if !v.is_finite() {
        Err(KeyErrorKind::NonFinite)
    } else if v >= 0.0 && v <= max && libm::trunc(v) == v {
        Ok(v)
    } else {
        Err(KeyErrorKind::OutOfRange)
    }
}

struct Num;
impl Num {
    const KIND: KeyKind = KeyKind::Real;
    fn get<T: Real>(v: &T) -> f64 {
        to_f64(*v)
    }
    fn set<T: Real>(slot: &mut T, v: f64) -> Result<(), KeyErrorKind> {
        if !v.is_finite() {
            return Err(KeyErrorKind::NonFinite);
        }
        *slot = nalgebra::convert(v);
        Ok(())
    }
}

struct Lim;
impl Lim {
    const KIND: KeyKind = KeyKind::Limit;
    fn get<T: Real>(v: &T) -> f64 {
        to_f64(*v)
    }
    fn set<T: Real>(slot: &mut T, v: f64) -> Result<(), KeyErrorKind> {
        if v.is_nan() || v == f64::NEG_INFINITY {
            return Err(KeyErrorKind::NonFinite);
        }
        *slot = nalgebra::convert(v);
        Ok(())
    }
}

struct Flag;
impl Flag {
    const KIND: KeyKind = KeyKind::Bool;
    fn get(v: &bool) -> f64 {
        if *v {
            1.0
        } else {
            0.0
        }
    }
    fn set(slot: &mut bool, v: f64) -> Result<(), KeyErrorKind> {
        *slot = integer(v, 1.0)? == 1.0;
        Ok(())
    }
}

struct LawK;
impl LawK {
    const KIND: KeyKind = KeyKind::Law;
    fn get(v: &LawKind) -> f64 {
        match v {
            LawKind::Ppc => 0.0,
            LawKind::Pd => 1.0,
        }
    }
    fn set(slot: &mut LawKind, v: f64) -> Result<(), KeyErrorKind> {
        *slot = if integer(v, 1.0)? == 0.0 {
            LawKind::Ppc
        } else {
            LawKind::Pd
        };
        Ok(())
    }
}

struct ProfileK;
impl ProfileK {
    const KIND: KeyKind = KeyKind::Profile;
    fn get(v: &Profile) -> f64 {
        match v {
            Profile::Literal => 0.0,
            Profile::Smoothed => 1.0,
        }
    }
    fn set(slot: &mut Profile, v: f64) -> Result<(), KeyErrorKind> {
        *slot = if integer(v, 1.0)? == 0.0 {
            Profile::Literal
        } else {
            Profile::Smoothed
        };
        Ok(())
    }
}

struct PolicyK;
impl PolicyK {
    const KIND: KeyKind = KeyKind::Policy;
    fn get(v: &InitialFunnelPolicy) -> f64 {
        match v {
            InitialFunnelPolicy::Widen => 0.0,
            InitialFunnelPolicy::Clamp => 1.0,
        }
    }
    fn set(slot: &mut InitialFunnelPolicy, v: f64) -> Result<(), KeyErrorKind> {
        *slot = if integer(v, 1.0)? == 0.0 {
            InitialFunnelPolicy::Widen
        } else {
            InitialFunnelPolicy::Clamp
        };
        Ok(())
    }
}

struct ModeK;
impl ModeK {
    const KIND: KeyKind = KeyKind::Mode;
    fn get(v: &MissionMode) -> f64 {
        match v {
            MissionMode::Planned => 0.0,
            MissionMode::Docking => 1.0,
            MissionMode::Pressing => 2.0,
        }
    }
    fn set(slot: &mut MissionMode, v: f64) -> Result<(), KeyErrorKind> {
        let i = integer(v, 2.0)?;
        *slot = if i == 0.0 {
            MissionMode::Planned
        } else if i == 1.0 {
            MissionMode::Docking
        } else {
            MissionMode::Pressing
        };
        Ok(())
    }
}

struct Count;
impl Count {
    const KIND: KeyKind = KeyKind::Count;
    fn get(v: &u32) -> f64 {
        f64::from(*v)
    }
    fn set(slot: &mut u32, v: f64) -> Result<(), KeyErrorKind> {
        // Exact: an integer in 0..=u32::MAX converts without loss.
        *slot = integer(v, f64::from(u32::MAX))? as u32;
        Ok(())
    }
}

macro_rules! key_table {
    ($($key:literal, $name:literal, $kind:ident, ($($path:tt)+);)*) => {
        /// Every key, in table order.
        pub const KEYS: [u16; KEY_COUNT] = [$($key),*];
        /// The field each key addresses (same order as [`KEYS`]).
        pub const NAMES: [&str; KEY_COUNT] = [$($name),*];
        /// How each key's value is carried (same order as [`KEYS`]).
        pub const KINDS: [KeyKind; KEY_COUNT] = [$($kind::KIND),*];

        /// The value of `key` in `cfg`, as carried on the wire; `None` for an unknown key.
        pub fn get<T: Real>(cfg: &Config<T>, key: u16) -> Option<f64> {
            match key {
                $($key => Some($kind::get(&cfg.$($path)+)),)*
                _ => None,
            }
        }

        /// Sets `key` of `cfg` to `value`. Checks only what one value can show (finite,
        /// enum/bool/integer range); the whole configuration is validated by
        /// [`Config::validated`]. `cfg` is unchanged on error.
        pub fn set<T: Real>(cfg: &mut Config<T>, key: u16, value: f64) -> Result<(), KeyError> {
            match key {
                $($key => $kind::set(&mut cfg.$($path)+, value),)*
                _ => Err(KeyErrorKind::UnknownKey),
            }
            .map_err(|e| e.at(key))
        }
    };
}

/// Number of keys.
pub const KEY_COUNT: usize = 188;

key_table! {
    0x0001, "dt", Num, (dt);
    0x0002, "motor_start", Num, (motor_start);
    0x0003, "auto_enable", Flag, (auto_enable);
    0x0004, "law", LawK, (law);
    0x0005, "force_feedforward", Flag, (force_feedforward);
    0x0006, "fault_limit", Count, (fault_limit);
    0x0100, "model.carrier_mass", Num, (model.carrier_mass);
    0x0101, "model.carrier_inertia", Num, (model.carrier_inertia);
    0x0102, "model.mount_radius", Num, (model.mount_radius);
    0x0103, "model.mount_angle_left", Num, (model.mount_angle_left);
    0x0104, "model.mount_angle_right", Num, (model.mount_angle_right);
    0x0110, "model.links[0].mass", Num, (model.links[0].mass);
    0x0111, "model.links[0].inertia", Num, (model.links[0].inertia);
    0x0112, "model.links[0].length", Num, (model.links[0].length);
    0x0113, "model.links[0].com", Num, (model.links[0].com);
    0x0120, "model.links[1].mass", Num, (model.links[1].mass);
    0x0121, "model.links[1].inertia", Num, (model.links[1].inertia);
    0x0122, "model.links[1].length", Num, (model.links[1].length);
    0x0123, "model.links[1].com", Num, (model.links[1].com);
    0x0130, "model.links[2].mass", Num, (model.links[2].mass);
    0x0131, "model.links[2].inertia", Num, (model.links[2].inertia);
    0x0132, "model.links[2].length", Num, (model.links[2].length);
    0x0133, "model.links[2].com", Num, (model.links[2].com);
    0x0140, "model.links[3].mass", Num, (model.links[3].mass);
    0x0141, "model.links[3].inertia", Num, (model.links[3].inertia);
    0x0142, "model.links[3].length", Num, (model.links[3].length);
    0x0143, "model.links[3].com", Num, (model.links[3].com);
    0x0150, "model.links[4].mass", Num, (model.links[4].mass);
    0x0151, "model.links[4].inertia", Num, (model.links[4].inertia);
    0x0152, "model.links[4].length", Num, (model.links[4].length);
    0x0153, "model.links[4].com", Num, (model.links[4].com);
    0x0160, "model.links[5].mass", Num, (model.links[5].mass);
    0x0161, "model.links[5].inertia", Num, (model.links[5].inertia);
    0x0162, "model.links[5].length", Num, (model.links[5].length);
    0x0163, "model.links[5].com", Num, (model.links[5].com);
    0x0170, "model.target_mass", Num, (model.target_mass);
    0x0171, "model.target_inertia", Num, (model.target_inertia);
    0x0172, "model.grip_left", Num, (model.grip_left);
    0x0173, "model.grip_right", Num, (model.grip_right);
    0x0174, "model.plug_length", Num, (model.plug_length);
    0x0200, "mission.profile", ProfileK, (mission.profile);
    0x0201, "mission.blend", Num, (mission.blend);
    0x0202, "mission.mouth", Num, (mission.mouth);
    0x0203, "mission.stiffness", Num, (mission.stiffness);
    0x0204, "mission.mode", ModeK, (mission.mode);
    0x0205, "mission.bottom", Num, (mission.bottom);
    0x0206, "mission.press_margin", Num, (mission.press_margin);
    0x0207, "mission.press_blend", Num, (mission.press_blend);
    0x0300, "impedance.mass[0]", Num, (impedance.mass[0]);
    0x0301, "impedance.mass[1]", Num, (impedance.mass[1]);
    0x0302, "impedance.mass[2]", Num, (impedance.mass[2]);
    0x0303, "impedance.mass[3]", Num, (impedance.mass[3]);
    0x0310, "impedance.damping[0]", Num, (impedance.damping[0]);
    0x0311, "impedance.damping[1]", Num, (impedance.damping[1]);
    0x0312, "impedance.damping[2]", Num, (impedance.damping[2]);
    0x0313, "impedance.damping[3]", Num, (impedance.damping[3]);
    0x0320, "impedance.stiffness[0]", Num, (impedance.stiffness[0]);
    0x0321, "impedance.stiffness[1]", Num, (impedance.stiffness[1]);
    0x0322, "impedance.stiffness[2]", Num, (impedance.stiffness[2]);
    0x0323, "impedance.stiffness[3]", Num, (impedance.stiffness[3]);
    0x0400, "funnel.mu0", Num, (funnel.mu0);
    0x0401, "funnel.mu_inf", Num, (funnel.mu_inf);
    0x0402, "funnel.alpha", Num, (funnel.alpha);
    0x0403, "funnel.edge", Num, (funnel.edge);
    0x0404, "funnel.initial_policy", PolicyK, (funnel.initial_policy);
    0x0405, "funnel.widen_factor", Num, (funnel.widen_factor);
    0x0406, "funnel.gain_edge", Num, (funnel.gain_edge);
    0x0410, "funnel.kappa_lo[0]", Num, (funnel.kappa_lo[0]);
    0x0411, "funnel.kappa_lo[1]", Num, (funnel.kappa_lo[1]);
    0x0412, "funnel.kappa_lo[2]", Num, (funnel.kappa_lo[2]);
    0x0413, "funnel.kappa_lo[3]", Num, (funnel.kappa_lo[3]);
    0x0420, "funnel.kappa_hi[0]", Num, (funnel.kappa_hi[0]);
    0x0421, "funnel.kappa_hi[1]", Num, (funnel.kappa_hi[1]);
    0x0422, "funnel.kappa_hi[2]", Num, (funnel.kappa_hi[2]);
    0x0423, "funnel.kappa_hi[3]", Num, (funnel.kappa_hi[3]);
    0x0500, "ppc.k[0]", Num, (ppc.k[0]);
    0x0501, "ppc.k[1]", Num, (ppc.k[1]);
    0x0502, "ppc.k[2]", Num, (ppc.k[2]);
    0x0503, "ppc.k[3]", Num, (ppc.k[3]);
    0x0510, "ppc.slope[0]", Num, (ppc.slope[0]);
    0x0511, "ppc.slope[1]", Num, (ppc.slope[1]);
    0x0512, "ppc.slope[2]", Num, (ppc.slope[2]);
    0x0513, "ppc.slope[3]", Num, (ppc.slope[3]);
    0x0600, "rbf.enabled", Flag, (rbf.enabled);
    0x0601, "rbf.width", Num, (rbf.width);
    0x0610, "rbf.centres[0]", Num, (rbf.centres[0]);
    0x0611, "rbf.centres[1]", Num, (rbf.centres[1]);
    0x0612, "rbf.centres[2]", Num, (rbf.centres[2]);
    0x0613, "rbf.centres[3]", Num, (rbf.centres[3]);
    0x0614, "rbf.centres[4]", Num, (rbf.centres[4]);
    0x0615, "rbf.centres[5]", Num, (rbf.centres[5]);
    0x0616, "rbf.centres[6]", Num, (rbf.centres[6]);
    0x0617, "rbf.centres[7]", Num, (rbf.centres[7]);
    0x0618, "rbf.centres[8]", Num, (rbf.centres[8]);
    0x0620, "rbf.rate[0]", Num, (rbf.rate[0]);
    0x0621, "rbf.rate[1]", Num, (rbf.rate[1]);
    0x0622, "rbf.rate[2]", Num, (rbf.rate[2]);
    0x0623, "rbf.rate[3]", Num, (rbf.rate[3]);
    0x0630, "rbf.leak[0]", Num, (rbf.leak[0]);
    0x0631, "rbf.leak[1]", Num, (rbf.leak[1]);
    0x0632, "rbf.leak[2]", Num, (rbf.leak[2]);
    0x0633, "rbf.leak[3]", Num, (rbf.leak[3]);
    0x0700, "pd.kp[0]", Num, (pd.kp[0]);
    0x0701, "pd.kp[1]", Num, (pd.kp[1]);
    0x0702, "pd.kp[2]", Num, (pd.kp[2]);
    0x0703, "pd.kp[3]", Num, (pd.kp[3]);
    0x0710, "pd.kd[0]", Num, (pd.kd[0]);
    0x0711, "pd.kd[1]", Num, (pd.kd[1]);
    0x0712, "pd.kd[2]", Num, (pd.kd[2]);
    0x0713, "pd.kd[3]", Num, (pd.kd[3]);
    0x0800, "torque_limit[0]", Lim, (torque_limit[0]);
    0x0801, "torque_limit[1]", Lim, (torque_limit[1]);
    0x0802, "torque_limit[2]", Lim, (torque_limit[2]);
    0x0803, "torque_limit[3]", Lim, (torque_limit[3]);
    0x0804, "torque_limit[4]", Lim, (torque_limit[4]);
    0x0805, "torque_limit[5]", Lim, (torque_limit[5]);
    0x0806, "torque_limit[6]", Lim, (torque_limit[6]);
    0x0900, "input_limits.position", Num, (input_limits.position);
    0x0901, "input_limits.angle", Num, (input_limits.angle);
    0x0902, "input_limits.speed", Num, (input_limits.speed);
    0x0903, "input_limits.rate", Num, (input_limits.rate);
    0x0904, "input_limits.force", Num, (input_limits.force);
    0x0905, "input_limits.time_jump", Num, (input_limits.time_jump);
    0x0906, "input_limits.period_tolerance", Num, (input_limits.period_tolerance);
    0x0A00, "contact.forgetting", Num, (contact.forgetting);
    0x0A01, "contact.prior_damping", Num, (contact.prior_damping);
    0x0A02, "contact.prior_std[0]", Num, (contact.prior_std[0]);
    0x0A03, "contact.prior_std[1]", Num, (contact.prior_std[1]);
    0x0A04, "contact.noise_std", Num, (contact.noise_std);
    0x0A05, "contact.stiffness_range[0]", Num, (contact.stiffness_range[0]);
    0x0A06, "contact.stiffness_range[1]", Num, (contact.stiffness_range[1]);
    0x0A07, "contact.damping_range[0]", Num, (contact.damping_range[0]);
    0x0A08, "contact.damping_range[1]", Num, (contact.damping_range[1]);
    0x0A09, "contact.bias_limit", Num, (contact.bias_limit);
    0x0A0A, "contact.bias_time", Num, (contact.bias_time);
    0x0A0B, "contact.engage", Num, (contact.engage);
    0x0A0C, "contact.guard", Num, (contact.guard);
    0x0A0D, "contact.excited_std", Num, (contact.excited_std);
    0x0A0E, "contact.plan_time", Num, (contact.plan_time);
    0x0B00, "filter.rate_bandwidth", Num, (filter.rate_bandwidth);
    0x0B01, "filter.angle_bandwidth", Num, (filter.angle_bandwidth);
    0x0B02, "filter.rate_noise", Num, (filter.rate_noise);
    0x0B03, "filter.accel_walk", Num, (filter.accel_walk);
    0x0B04, "filter.angle_noise", Num, (filter.angle_noise);
    0x0C00, "actuators.wheel_momentum", Lim, (actuators.wheel_momentum);
    0x0C01, "actuators.dumping", Flag, (actuators.dumping);
    0x0C02, "actuators.shaped_start", Flag, (actuators.shaped_start);
    0x0C03, "actuators.start_authority", Num, (actuators.start_authority);
    0x0C04, "actuators.start_time", Num, (actuators.start_time);
    0x0C05, "actuators.mismatch_ratio", Lim, (actuators.mismatch_ratio);
    0x0C06, "actuators.mismatch_floor", Num, (actuators.mismatch_floor);
    0x0C07, "actuators.mismatch_bandwidth", Num, (actuators.mismatch_bandwidth);
    0x0D00, "squeeze.enabled", Flag, (squeeze.enabled);
    0x0D01, "squeeze.setpoint[0]", Num, (squeeze.setpoint[0]);
    0x0D02, "squeeze.setpoint[1]", Num, (squeeze.setpoint[1]);
    0x0D03, "squeeze.setpoint[2]", Num, (squeeze.setpoint[2]);
    0x0D04, "squeeze.band[0]", Num, (squeeze.band[0]);
    0x0D05, "squeeze.band[1]", Num, (squeeze.band[1]);
    0x0E00, "nav.gyro_arw", Num, (nav.gyro_arw);
    0x0E01, "nav.gyro_rrw", Num, (nav.gyro_rrw);
    0x0E02, "nav.gyro_bias_sigma", Num, (nav.gyro_bias_sigma);
    0x0E03, "nav.gyro_range", Num, (nav.gyro_range);
    0x0E04, "nav.gyro_frozen_steps", Count, (nav.gyro_frozen_steps);
    0x0E05, "nav.star_noise", Num, (nav.star_noise);
    0x0E06, "nav.star_latency", Count, (nav.star_latency);
    0x0E07, "nav.star_gate", Num, (nav.star_gate);
    0x0E08, "nav.star_stale_steps", Count, (nav.star_stale_steps);
    0x0E09, "nav.star_reacquire", Count, (nav.star_reacquire);
    0x0E0A, "nav.encoder_noise", Num, (nav.encoder_noise);
    0x0E0B, "nav.model_accel_noise", Num, (nav.model_accel_noise);
    0x0E0C, "nav.model_accel_fraction", Num, (nav.model_accel_fraction);
    0x0E0D, "nav.actuator_bandwidth", Num, (nav.actuator_bandwidth);
    0x0E0E, "nav.model_accel_memory", Num, (nav.model_accel_memory);
    0x0E0F, "nav.free_accel_noise", Num, (nav.free_accel_noise);
    0x0E10, "nav.encoder_gate", Num, (nav.encoder_gate);
    0x0E11, "nav.encoder_stale_steps", Count, (nav.encoder_stale_steps);
    0x0E12, "nav.encoder_frozen_angle", Num, (nav.encoder_frozen_angle);
    0x0E13, "nav.encoder_reacquire", Count, (nav.encoder_reacquire);
    0x0E14, "nav.offsets", Flag, (nav.offsets);
    0x0E15, "nav.offset_sigma", Num, (nav.offset_sigma);
    0x0E16, "nav.offset_walk", Num, (nav.offset_walk);
    0x0E17, "nav.closure_noise[0]", Num, (nav.closure_noise[0]);
    0x0E18, "nav.closure_noise[1]", Num, (nav.closure_noise[1]);
    0x0E19, "nav.offset_gate", Num, (nav.offset_gate);
    0x0E1A, "nav.camera_noise[0]", Num, (nav.camera_noise[0]);
    0x0E1B, "nav.camera_noise[1]", Num, (nav.camera_noise[1]);
    0x0E1C, "nav.camera_latency", Count, (nav.camera_latency);
    0x0E1D, "nav.carrier_accel_noise", Num, (nav.carrier_accel_noise);
}

/// The `i`-th key of the table.
pub fn key_at(i: usize) -> Option<u16> {
    KEYS.get(i).copied()
}

/// Position of `key` in [`KEYS`].
pub fn index_of(key: u16) -> Option<usize> {
    KEYS.iter().position(|k| *k == key)
}

/// The field name of `key` (e.g. `"funnel.mu0"`).
pub fn name(key: u16) -> Option<&'static str> {
    index_of(key).and_then(|i| NAMES.get(i).copied())
}

/// How `key` is carried.
pub fn kind(key: u16) -> Option<KeyKind> {
    index_of(key).and_then(|i| KINDS.get(i).copied())
}

pub(crate) mod names;
pub use names::model_name;
pub(crate) use names::{key_name, key_names};

#[cfg(test)]
mod tests;
