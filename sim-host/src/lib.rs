//! Host simulator for the dual-arm docking mission: the true plant ([`plant`]) and its world
//! models ([`world`]: the jack contact, the force sensor), scenarios,
//! the closed loop and its records, and the command-line tools built on them.
pub mod campaign;
pub mod closed_loop;
pub mod commands;
pub mod console;
pub mod link;
pub mod node_process;
pub mod plant;
pub mod plots;
pub mod results;
pub mod scenario;
pub mod summary;
pub mod trace;
pub mod world;
