//! One experiment in one process: the MuJoCo implementations of the
//! evolution engine's ports ([`LocalEvaluator`] for isolated fitness,
//! [`LocalWindow`] for the shared mating window) and the [`Run`] that drives
//! the engine generation by generation and writes the run records
//! (including checkpoints, so a killed run resumes exactly).
//!
//! No DDS here: the ROS 2 nodes implement the same ports over topics and
//! reuse [`Run`]'s record keeping.

mod ports;
mod provenance;
mod run;

pub use ports::{
    ControlPort, FAULT_DIVERGE_ENV, LocalControl, LocalEvaluator, LocalWindow, WindowRunner,
    step_time,
};
pub use provenance::{provenance_of_resume, provenance_of_start, threads_of};
pub use run::{Progress, Run, RunCheckpoint, RunError, RunOptions, default_out_dir, genome_record};
