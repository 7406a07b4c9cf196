//! Host simulator for the dual-arm docking mission: the true plant ([`plant`]), scenarios,
//! the closed loop and its records, and the command-line tools built on them.
pub mod campaign;
pub mod closed_loop;
pub mod commands;
pub mod link;
pub mod plant;
pub mod plots;
pub mod scenario;
pub mod summary;
pub mod trace;
pub mod world;
