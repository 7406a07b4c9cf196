//! Host world models around the plant's rigid-body dynamics: each its own module.
//!
//! - [`contact`]: the docking jack (spring, damper, hard bottom, Coulomb friction).
//! - [`force_sensor`]: the contact force sensor (bias, seeded noise).
pub mod contact;
pub mod force_sensor;
