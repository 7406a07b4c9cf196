//! Host simulator for the dual-arm docking mission.
pub mod plant;
