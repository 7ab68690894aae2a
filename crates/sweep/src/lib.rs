//! Sweeps: an experiment family as a grid of settings times seeds, run as
//! a folder of ordinary run folders.
//!
//! Vocabulary: a **grid file** ([`Plan::load`]) names a base config, axes
//! (config keys and their values), seeds and optional exclude/include
//! cells; a **cell** is one combination of axis values; a **run** is a cell
//! and a seed; the **run table** (`DIR/sweep.yaml`, [`SweepFile`]) lists
//! every run with its folder, seed and `--set`s, so the sweep folder alone
//! is enough to analyse, resume or move it ([`Sweep`], layout in
//! [`folder`]). Backends execute the table: [`run_local`] (a pool of worker
//! threads, a fresh child process per run, [`Launcher`]) and [`slurm`] (a
//! job array whose tasks run the same per-run code).
//!
//! What this crate does not do: it runs no experiment itself (each run is
//! a `spatial-ee run` or `ecosystem.sh` child process), computes no
//! statistics over runs (that is the analysis), draws no progress bars
//! ([`Observer`] is the binary's) and never touches DDS.

pub mod error;
pub mod folder;
pub mod grid;
pub mod launch;
pub mod local;
pub mod lock;
pub mod slurm;
pub mod status;
#[cfg(test)]
mod testdir;

pub use error::{SlurmFailure, SweepError};
pub use folder::{FailedMarker, RunEntry, RunState, RunningMarker, Sweep, SweepFile, pid_alive};
pub use grid::{Axis, Cell, Plan};
pub use launch::{Driver, Launcher, RunResult, stop_group};
pub use local::{LocalReport, Observer, Quiet, Running, run_local};
pub use lock::{DomainLease, MAX_DOMAIN, SweepLock};
pub use status::{CellStatus, SweepStatus};
