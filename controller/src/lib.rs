//! Guidance and control for a planar dual-arm free-floating space robot that has captured
//! a target spacecraft and docks it (Liu & Chen, Aerospace 2024, 11, 867).
//!
//! `#![no_std]`, no allocator, fixed-size types only: every function here runs in a
//! bounded number of operations whatever its input.
//!
//! - [`model`]: the dynamics the controller needs (Eqs. 1-18).
//! - [`mission`]: the three-stage reference `Xd`, `Fyd`.
//! - [`impedance`], [`funnel`], [`rbf`], [`law`]: the outer loop, prescribed performance,
//!   the network and the inner-loop laws (Section 3).
//! - [`contact`]: online estimate of the jack's stiffness, damping and the sensor bias.
//! - [`distribution`]: from task command to the seven actuators, within their limits;
//!   [`squeeze`]: the internal-force regulation through its null space.
//! - [`guidance`], [`mismatch`]: the start shaped to the actuators, the wheel's momentum,
//!   an actuator that does not follow.
//! - [`nav`]: the state estimated from the flight sensor suite (gyro, star tracker,
//!   encoders, docking camera).
//! - [`events`]: what changed, in a bounded queue with the dictionary's IDs.
//! - [`cadence`]: the step's interval against the control period.
//! - [`controller`]: all of it behind one [`Controller::step`], and its housekeeping record.
#![no_std]

pub mod cadence;
pub mod config;
pub mod config_keys;
pub mod contact;
pub mod controller;
pub mod distribution;
pub mod events;
pub mod faults;
pub mod filter;
pub mod funnel;
pub mod guidance;
pub mod impedance;
pub mod law;
pub mod mismatch;
pub mod mission;
pub mod model;
pub mod nav;
pub mod rbf;
pub mod real;
pub mod squeeze;

pub use config::{ActuatorModel, Config, ConfigError, LawKind, MissionMode, Profile};
pub use controller::{
    Command, ContactTelemetry, Controller, Housekeeping, Mode, Output, Sensors, Status, Telemetry,
};
pub use events::{Event, EventId, Severity};
pub use faults::{FaultCounters, Faults};
pub use mission::Stage;
pub use nav::{Fresh, Measurements, NavConfig, NavFlags, NavTelemetry};
pub use real::Real;
