//! Guidance and control for a planar dual-arm free-floating space robot that has captured
//! a target spacecraft and docks it (Liu & Chen, Aerospace 2024, 11, 867).
//!
//! `#![no_std]`, no allocator, fixed-size types only: every function here runs in a
//! bounded number of operations whatever its input.
//!
//! - [`model`]: the dynamics the controller needs (free-floating multibody model, closure of
//!   the closed chain, the reduced and task-space models of the paper's Eqs. 1-18).
#![no_std]

pub mod model;
pub mod real;

pub use real::Real;
