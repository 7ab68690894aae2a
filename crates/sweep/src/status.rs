//! `sweep status`: where every cell stands, from the folder alone.

use std::fmt::Write;

use crate::folder::{RunState, Sweep};

/// Counts of one cell (or of the whole sweep).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CellStatus {
    /// The cell's folder name.
    pub cell: String,
    /// Runs of the cell.
    pub runs: usize,
    /// Finished (summary.json).
    pub done: usize,
    /// Running now.
    pub running: usize,
    /// Last attempt failed.
    pub failed: usize,
    /// Stopped with a checkpoint, resumable.
    pub interrupted: usize,
    /// Not started (or stopped before a checkpoint).
    pub pending: usize,
    /// Finished runs with outcome `completed`.
    pub completed: usize,
    /// Finished runs with outcome `extinct`.
    pub extinct: usize,
    /// Finished runs with outcome `exploded`.
    pub exploded: usize,
}

impl CellStatus {
    fn add(&mut self, state: &RunState) {
        self.runs += 1;
        match state {
            RunState::Done { outcome, .. } => {
                self.done += 1;
                match outcome.as_str() {
                    "completed" => self.completed += 1,
                    "extinct" => self.extinct += 1,
                    "exploded" => self.exploded += 1,
                    _ => {}
                }
            }
            RunState::Running(_) => self.running += 1,
            RunState::Failed(_) => self.failed += 1,
            RunState::Interrupted => self.interrupted += 1,
            RunState::Pending => self.pending += 1,
        }
    }

    fn merge(&mut self, o: &Self) {
        self.runs += o.runs;
        self.done += o.done;
        self.running += o.running;
        self.failed += o.failed;
        self.interrupted += o.interrupted;
        self.pending += o.pending;
        self.completed += o.completed;
        self.extinct += o.extinct;
        self.exploded += o.exploded;
    }
}

/// The status of a whole sweep: one row per cell and the total.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepStatus {
    /// The sweep's name.
    pub name: String,
    /// A row per cell, in cell order.
    pub cells: Vec<CellStatus>,
    /// Every cell together.
    pub total: CellStatus,
    /// Failed runs: folder and the last line of their stderr.
    pub failures: Vec<(String, String)>,
    /// Mean wall seconds of the finished runs (NaN: none).
    pub mean_wall_s: f64,
}

impl SweepStatus {
    /// Read every run's state.
    pub fn of(sweep: &Sweep) -> Self {
        let mut cells: Vec<CellStatus> = Vec::new();
        let mut failures = Vec::new();
        let (mut wall_sum, mut wall_n) = (0.0, 0usize);
        for run in sweep.runs() {
            let state = sweep.state(run);
            let cell = run.cell_dir();
            if cells.last().is_none_or(|c| c.cell != cell) {
                cells.push(CellStatus {
                    cell: cell.to_string(),
                    ..CellStatus::default()
                });
            }
            if let RunState::Failed(f) = &state {
                let last = f.stderr_tail.lines().last().unwrap_or("").to_string();
                failures.push((run.dir.clone(), last));
            }
            if let RunState::Done { wall_s, .. } = &state
                && wall_s.is_finite()
            {
                wall_sum += wall_s;
                wall_n += 1;
            }
            if let Some(c) = cells.last_mut() {
                c.add(&state);
            }
        }
        let mut total = CellStatus {
            cell: "total".into(),
            ..CellStatus::default()
        };
        for c in &cells {
            total.merge(c);
        }
        Self {
            name: sweep.file().name.clone(),
            cells,
            total,
            failures,
            mean_wall_s: if wall_n == 0 {
                f64::NAN
            } else {
                wall_sum / wall_n as f64
            },
        }
    }

    /// Whether every run finished.
    pub fn finished(&self) -> bool {
        self.total.done == self.total.runs
    }

    /// A plain-text table.
    pub fn table(&self) -> String {
        let width = self
            .cells
            .iter()
            .map(|c| c.cell.len())
            .chain([4])
            .max()
            .unwrap_or(4);
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{:<width$}  {:>5} {:>5} {:>7} {:>6} {:>11} {:>7}  {:>9} {:>7} {:>8}",
            "cell",
            "runs",
            "done",
            "running",
            "failed",
            "interrupted",
            "pending",
            "completed",
            "extinct",
            "exploded"
        );
        for c in self.cells.iter().chain([&self.total]) {
            let _ = writeln!(
                out,
                "{:<width$}  {:>5} {:>5} {:>7} {:>6} {:>11} {:>7}  {:>9} {:>7} {:>8}",
                c.cell,
                c.runs,
                c.done,
                c.running,
                c.failed,
                c.interrupted,
                c.pending,
                c.completed,
                c.extinct,
                c.exploded
            );
        }
        if self.mean_wall_s.is_finite() {
            let _ = writeln!(
                out,
                "mean wall time of a finished run: {:.1} s",
                self.mean_wall_s
            );
        }
        for (dir, last) in &self.failures {
            let _ = writeln!(out, "failed: {dir}: {last}");
        }
        out
    }
}
