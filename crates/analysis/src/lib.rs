//! Analysis of sweeps and runs: the tables, the order parameter, the
//! figures and the HTML report of docs/method.md section 10.
//!
//! What it does: reads a sweep folder (`sweep.yaml` and its run folders,
//! [`Sweep`]) or one run folder ([`RunData`]); computes the outcome table
//! per cell ([`cell_stats`]), the order parameter phi with bootstrap
//! intervals and its critical value ([`order_parameter`]), also on the
//! sweep pooled over some axes ([`Sweep::pooled`]), genotype
//! diversity and clustering from `genomes.jsonl` ([`diversity`]), the
//! builds the runs came from ([`provenance`]); draws the
//! figures as SVG with `plotters`; writes CSV and Markdown tables and one
//! self-contained HTML page ([`analyze_sweep`], [`report_run`]).
//!
//! What it does not do: run anything, touch DDS or MuJoCo, or change a
//! record. A run that is not finished (no `summary.json`) is listed and
//! never counted; a finished run whose records do not parse is listed as
//! unreadable and left out of every number.

// Tests may unwrap: a failing unwrap is a failing test.
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod arena;
pub mod charts;
pub mod diversity;
mod error;
pub mod figures;
pub mod html;
pub mod phi;
pub mod pool;
pub mod provenance;
pub mod records;
pub mod regulation;
mod run_report;
pub mod stats;
pub mod sweep;
mod sweep_figures;
mod sweep_report;
pub mod synthetic;
pub mod tables;
#[cfg(test)]
mod test_support;

pub use diversity::{DiversityConfig, DiversityPoint};
pub use error::AnalysisError;
pub use phi::{Critical, PhiPoint, PhiSlice, order_parameter};
pub use records::{Generations, RunData, RunSummary};
pub use run_report::{RunReport, report_run};
pub use sweep::{Sweep, SweepSpec};
pub use sweep_report::{AnalyzeOptions, PooledReport, RegulationTest, SweepReport, analyze_sweep};
pub use tables::{CellStats, cell_stats};
