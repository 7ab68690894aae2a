//! The evolution manager as a library: the engine's ports over DDS
//! ([`ros`]), used by the `evolution_manager` binary and by
//! `spatial-ee-bench dds`.

pub mod ros;

mod cli;
pub use cli::main;
