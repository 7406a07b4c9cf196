//! One source for the configuration field names: the key table above is the only list of
//! the configuration's scalars; the rest of the crate is tied to it at compile time.

// Two compile-time links keep the crate to the table (`mod.rs`):
// - `key_name!` / `key_names!` (used by `Config::validated`) evaluate to the table's own
//   `&'static str` for a field or for every element of an array, and fail to build when
//   the table has no such row (or, for an array, not exactly one row per element: the
//   element count is tied to the array's type where the names are used);
// - `covers!` below destructures every configuration struct without `..`, so a new field
//   fails to build until it is listed there, and a listed field fails to build until the
//   table has a row for it.

use super::{KEY_COUNT, NAMES};
use crate::config::{
    ActuatorModel, Config, FilterConfig, FunnelConfig, ImpedanceConfig, InputLimits, MissionConfig,
    PdConfig, PpcConfig, RbfConfig,
};
use crate::contact::EstimatorConfig;
use crate::model::{Link, Params};
use crate::nav::NavConfig;
use crate::squeeze::SqueezeConfig;

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Whether `name` is `array[index]` (index < 100).
const fn is_element(name: &str, array: &str, index: usize) -> bool {
    let (n, a) = (name.as_bytes(), array.as_bytes());
    let digits = if index < 10 { 1 } else { 2 };
    if index >= 100 || n.len() != a.len() + digits + 2 {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if n[i] != a[i] {
            return false;
        }
        i += 1;
    }
    let d = a.len() + 1;
    let last_ok = if digits == 1 {
        n[d] == b'0' + index as u8
    } else {
        n[d] == b'0' + (index / 10) as u8 && n[d + 1] == b'0' + (index % 10) as u8
    };
    n[a.len()] == b'[' && last_ok && n[d + digits] == b']'
}

/// Whether `name` starts with `field` followed by `[` (an element of an array field, or a
/// field of an element of an array of structs).
const fn is_within(name: &str, field: &str) -> bool {
    let (n, f) = (name.as_bytes(), field.as_bytes());
    if n.len() <= f.len() {
        return false;
    }
    let mut i = 0;
    while i < f.len() {
        if n[i] != f[i] {
            return false;
        }
        i += 1;
    }
    n[f.len()] == b'['
}

/// The table's name `name`. For `key_name!` only (evaluated at compile time): a name
/// that is not in the table fails the build.
#[allow(clippy::panic)] // const-evaluated only: the panic is a build error
pub(crate) const fn checked_name(name: &str) -> &'static str {
    let mut i = 0;
    while i < KEY_COUNT {
        if str_eq(NAMES[i], name) {
            return NAMES[i];
        }
        i += 1;
    }
    panic!("not a field of the configuration key table")
}

/// The table's names of `array[0]` .. `array[N - 1]`, consecutive rows, and no other
/// element of `array` after them. For `key_names!` only (compile time).
#[allow(clippy::panic)] // const-evaluated only: the panic is a build error
pub(crate) const fn checked_names<const N: usize>(array: &str) -> [&'static str; N] {
    let mut first = 0;
    while first < KEY_COUNT && !is_element(NAMES[first], array, 0) {
        first += 1;
    }
    let mut out = [""; N];
    let mut j = 0;
    while j < N {
        if first + j >= KEY_COUNT || !is_element(NAMES[first + j], array, j) {
            panic!("an element of this array has no row in the configuration key table");
        }
        out[j] = NAMES[first + j];
        j += 1;
    }
    if first + N < KEY_COUNT && is_within(NAMES[first + N], array) {
        panic!("the configuration key table has more rows than this array has elements");
    }
    out
}

/// Whether the table has a row for `field` (itself, or its elements).
const fn has_rows(field: &str) -> bool {
    let mut i = 0;
    while i < KEY_COUNT {
        if str_eq(NAMES[i], field) || is_within(NAMES[i], field) {
            return true;
        }
        i += 1;
    }
    false
}

/// The table's name of a configuration field, checked at compile time
/// (`key_name!("funnel.mu0")`).
macro_rules! key_name {
    ($name:literal) => {{
        const NAME: &str = $crate::config_keys::names::checked_name($name);
        NAME
    }};
}
pub(crate) use key_name;

/// The table's names of an array's elements, checked at compile time
/// (`key_names!("ppc.k", 4)`: `["ppc.k[0]", .., "ppc.k[3]"]`).
macro_rules! key_names {
    ($name:literal, $n:literal) => {{
        const NAMES: [&str; $n] = $crate::config_keys::names::checked_names::<$n>($name);
        NAMES
    }};
}
pub(crate) use key_names;

/// Every field of `$ty` is listed (the pattern has no `..`) and has rows in the table
/// (`sections` are structs covered by their own `covers!`).
macro_rules! covers {
    ($ty:ident, $prefix:literal, [$($field:ident),* $(,)?] $(, sections [$($sec:ident),* $(,)?])?) => {
        const _: () = {
            #[allow(dead_code)]
            fn every_field_is_listed<T>(c: $ty<T>) {
                let $ty { $($field: _,)* $($($sec: _,)*)? } = c;
            }
            $(assert!(
                has_rows(concat!($prefix, stringify!($field))),
                concat!("no configuration key for `", $prefix, stringify!($field), "`")
            );)*
        };
    };
}

covers!(
    Config,
    "",
    [dt, motor_start, auto_enable, law, force_feedforward, torque_limit, fault_limit],
    sections [model, contact, mission, impedance, funnel, ppc, rbf, pd, input_limits, filter, actuators, squeeze, nav]
);
covers!(
    Params,
    "model.",
    [
        carrier_mass,
        carrier_inertia,
        mount_radius,
        mount_angle_left,
        mount_angle_right,
        links,
        target_mass,
        target_inertia,
        grip_left,
        grip_right,
        plug_length,
    ]
);
covers!(Link, "model.links[0].", [mass, inertia, length, com]);
covers!(Link, "model.links[5].", [mass, inertia, length, com]);
covers!(
    EstimatorConfig,
    "contact.",
    [
        forgetting,
        prior_damping,
        prior_std,
        noise_std,
        stiffness_range,
        damping_range,
        bias_limit,
        bias_time,
        engage,
        guard,
        excited_std,
        plan_time,
    ]
);
covers!(
    MissionConfig,
    "mission.",
    [
        profile,
        blend,
        mouth,
        stiffness,
        mode,
        bottom,
        press_margin,
        press_blend
    ]
);
covers!(ImpedanceConfig, "impedance.", [mass, damping, stiffness]);
covers!(
    FunnelConfig,
    "funnel.",
    [
        mu0,
        mu_inf,
        alpha,
        kappa_lo,
        kappa_hi,
        edge,
        gain_edge,
        initial_policy,
        widen_factor
    ]
);
covers!(PpcConfig, "ppc.", [k, slope]);
covers!(RbfConfig, "rbf.", [enabled, centres, width, rate, leak]);
covers!(PdConfig, "pd.", [kp, kd]);
covers!(
    NavConfig,
    "nav.",
    [
        gyro_arw,
        gyro_rrw,
        gyro_bias_sigma,
        gyro_range,
        gyro_frozen_steps,
        star_noise,
        star_latency,
        star_gate,
        star_stale_steps,
        star_reacquire,
        encoder_noise,
        model_accel_noise,
        carrier_accel_noise,
        model_accel_fraction,
        actuator_bandwidth,
        model_accel_memory,
        free_accel_noise,
        encoder_gate,
        encoder_stale_steps,
        encoder_frozen_angle,
        encoder_reacquire,
        offsets,
        offset_sigma,
        offset_walk,
        closure_noise,
        offset_gate,
        camera_noise,
        camera_latency,
    ]
);
covers!(
    InputLimits,
    "input_limits.",
    [
        position,
        angle,
        speed,
        rate,
        force,
        time_jump,
        period_tolerance
    ]
);
covers!(
    FilterConfig,
    "filter.",
    [
        angle_bandwidth,
        rate_bandwidth,
        rate_noise,
        accel_walk,
        angle_noise
    ]
);
covers!(SqueezeConfig, "squeeze.", [enabled, setpoint, band]);
covers!(
    ActuatorModel,
    "actuators.",
    [
        wheel_momentum,
        dumping,
        shaped_start,
        start_authority,
        start_time,
        mismatch_ratio,
        mismatch_floor,
        mismatch_bandwidth
    ]
);

/// The table's name of the model parameter `field` as [`crate::model::Params::validated`]
/// names it (`"links[2].inertia"` is `"model.links[2].inertia"`).
pub fn model_name(field: &str) -> Option<&'static str> {
    NAMES
        .iter()
        .find(|n| n.strip_prefix("model.") == Some(field))
        .copied()
}
