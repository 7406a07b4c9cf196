//! Models of the world around the controller and the plant's rigid-body dynamics, one per
//! module: the docking jack ([`contact`]: spring, damper, hard bottom, Coulomb friction),
//! the contact force sensor ([`force_sensor`]: bias, seeded noise), what the other sensors
//! report ([`sensors`]), when commands reach the actuators ([`timing`]), and what the
//! actuators deliver to the plant ([`actuators`]), what the grippers may carry
//! ([`gripper`]). The true dynamics are `crate::plant`.
use crate::error::WorldError;
pub mod actuators;
pub mod contact;
pub mod force_sensor;
pub mod gripper;
pub mod seed;
pub mod sensors;
pub mod timing;

/// `Err("`key` must be ...")` unless `v` is finite and >= 0.
pub(crate) fn non_negative(key: &str, v: f64) -> Result<(), WorldError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(WorldError::setting(
            key,
            format!("must be finite and >= 0 (is {v})"),
        ))
    }
}

/// `Err` unless `v` is > 0 (`+inf` allowed: "no limit").
pub(crate) fn limit(key: &str, v: f64) -> Result<(), WorldError> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(WorldError::setting(
            key,
            format!("must be > 0 or inf (is {v})"),
        ))
    }
}
