//! Host simulator for the dual-arm docking mission: the true plant ([`plant`]) and the
//! command-line tools built on it ([`commands`]).
pub mod commands;
pub mod plant;
