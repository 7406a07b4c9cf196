//! Keys of the node's own settings (PROTOCOL.md §14.1), uploaded with the controller's
//! configuration and applied by the same ConfigCommit, so host and node agree on them
//! whatever the node's built-in defaults (a Hello restores those). Values in SI units.

use controller::config_keys::{KeyError, KeyErrorKind};

use crate::NodeConfig;

/// [`NodeConfig::watchdog_us`], in s: 0 (off) or 0.001 ..= 10.
pub const WATCHDOG: u16 = 0xF000;
/// [`NodeConfig::telemetry_every`], integer steps: 0 (off) ..= 2³² − 1.
pub const TELEMETRY_EVERY: u16 = 0xF001;
/// [`NodeConfig::heartbeat_every_us`], in s: 0 (on events only) or 0.01 ..= 3600.
pub const HEARTBEAT_PERIOD: u16 = 0xF002;
/// [`NodeConfig::max_step_jump`], integer steps: 1 ..= 2³² − 1.
pub const MAX_STEP_JUMP: u16 = 0xF003;
/// [`NodeConfig::housekeeping_every`], integer steps: 0 (off) ..= 2³² − 1.
pub const HOUSEKEEPING_EVERY: u16 = 0xF004;

/// Every node key, in order.
pub const KEYS: [u16; 5] = [
    WATCHDOG,
    TELEMETRY_EVERY,
    HEARTBEAT_PERIOD,
    MAX_STEP_JUMP,
    HOUSEKEEPING_EVERY,
];
/// Their names, as in PROTOCOL.md.
pub const NAMES: [&str; 5] = [
    "node.watchdog",
    "node.telemetry_every",
    "node.heartbeat_period",
    "node.max_step_jump",
    "node.housekeeping_every",
];

/// Position of `key` in [`KEYS`].
pub fn index_of(key: u16) -> Option<usize> {
    KEYS.iter().position(|k| *k == key)
}

/// The name of a node key.
pub fn name(key: u16) -> Option<&'static str> {
    index_of(key).and_then(|i| NAMES.get(i).copied())
}

fn seconds_us(v: f64, min: f64, max: f64) -> Result<u64, KeyErrorKind> {
    if !v.is_finite() {
        return Err(KeyErrorKind::NonFinite);
    }
    if v == 0.0 {
        return Ok(0);
    }
    if !(min..=max).contains(&v) {
        return Err(KeyErrorKind::OutOfRange);
    }
    // In range, so the product fits a u64.
    Ok(libm::round(v * 1e6) as u64)
}

fn count(v: f64, min: f64) -> Result<u32, KeyErrorKind> {
    if !v.is_finite() {
        return Err(KeyErrorKind::NonFinite);
    }
    if v < min || v > f64::from(u32::MAX) || libm::trunc(v) != v {
        return Err(KeyErrorKind::OutOfRange);
    }
    Ok(v as u32)
}

/// Sets a node key in `cfg`.
pub fn set(cfg: &mut NodeConfig, key: u16, value: f64) -> Result<(), KeyError> {
    let at = |kind: KeyErrorKind| kind.at(key);
    match key {
        WATCHDOG => cfg.watchdog_us = seconds_us(value, 0.001, 10.0).map_err(at)?,
        TELEMETRY_EVERY => cfg.telemetry_every = count(value, 0.0).map_err(at)?,
        HEARTBEAT_PERIOD => cfg.heartbeat_every_us = seconds_us(value, 0.01, 3600.0).map_err(at)?,
        MAX_STEP_JUMP => cfg.max_step_jump = count(value, 1.0).map_err(at)?,
        HOUSEKEEPING_EVERY => cfg.housekeeping_every = count(value, 0.0).map_err(at)?,
        _ => return Err(KeyErrorKind::UnknownKey.at(key)),
    }
    Ok(())
}

/// The value of a node key in `cfg` (SI units).
pub fn get(cfg: &NodeConfig, key: u16) -> Option<f64> {
    Some(match key {
        WATCHDOG => cfg.watchdog_us as f64 / 1e6,
        TELEMETRY_EVERY => f64::from(cfg.telemetry_every),
        HEARTBEAT_PERIOD => cfg.heartbeat_every_us as f64 / 1e6,
        MAX_STEP_JUMP => f64::from(cfg.max_step_jump),
        HOUSEKEEPING_EVERY => f64::from(cfg.housekeeping_every),
        _ => return None,
    })
}
