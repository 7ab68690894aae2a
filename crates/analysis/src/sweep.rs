//! A sweep folder: `sweep.yaml` (the grid and its runs) and one run folder
//! per (cell, seed).
//!
//! `sweep.yaml` is read leniently (unknown fields ignored), with these
//! fields: `name`, `axes` (`key`, `values`), `seeds`, `runs` (`index`,
//! `dir` relative to the sweep folder, `seed`, `values` in axes order,
//! `sets`), and `base_config` (kept for the report). A run is
//! **finished** iff its `summary.json` exists; `sweep-failed.json` marks a
//! failed run and `sweep-running.json` a running one; a finished run whose
//! records do not parse is **unreadable**. Only finished, readable runs
//! enter any number.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::DiversityConfig;
use crate::error::AnalysisError;
use crate::records::{RunData, SUMMARY_FILE};

/// The file describing a sweep.
pub const SWEEP_FILE: &str = "sweep.yaml";
/// Marks a run that failed.
pub const FAILED_MARKER: &str = "sweep-failed.json";
/// Marks a run that is running.
pub const RUNNING_MARKER: &str = "sweep-running.json";

/// One axis of the grid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Axis {
    /// The config key, e.g. `zones.count`.
    pub key: String,
    /// Its values, in grid order.
    pub values: Vec<serde_yaml::Value>,
}

/// One run of the grid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SweepRunSpec {
    /// Its index in the sweep.
    pub index: usize,
    /// Its folder, relative to the sweep folder.
    pub dir: String,
    /// Its seed.
    pub seed: u64,
    /// Its cell's values, in axes order.
    #[serde(default)]
    pub values: Vec<serde_yaml::Value>,
    /// The `--set` overrides of its cell.
    #[serde(default)]
    pub sets: Vec<String>,
}

/// `sweep.yaml`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SweepSpec {
    /// The grid's name.
    #[serde(default)]
    pub name: String,
    /// The base config path.
    #[serde(default)]
    pub base: Option<String>,
    /// The fully resolved base config.
    #[serde(default)]
    pub base_config: serde_yaml::Value,
    /// The axes (none: one cell).
    #[serde(default)]
    pub axes: Vec<Axis>,
    /// The seeds of every cell.
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Every run.
    #[serde(default)]
    pub runs: Vec<SweepRunSpec>,
}

/// A YAML scalar as a label: numbers and strings as they read.
pub fn value_label(v: &serde_yaml::Value) -> String {
    match v {
        serde_yaml::Value::String(s) => s.clone(),
        serde_yaml::Value::Number(n) => n.to_string(),
        serde_yaml::Value::Bool(b) => b.to_string(),
        serde_yaml::Value::Null => "null".to_owned(),
        other => serde_yaml::to_string(other)
            .map(|s| s.trim().to_owned())
            .unwrap_or_default(),
    }
}

/// A YAML scalar as a number, when it is one.
pub fn value_number(v: &serde_yaml::Value) -> Option<f64> {
    match v {
        serde_yaml::Value::Number(n) => n.as_f64(),
        serde_yaml::Value::String(s) => s.parse().ok(),
        _ => None,
    }
}

/// Where a run of the sweep stands.
#[derive(Debug, Clone)]
pub enum RunStatus {
    /// Finished (`summary.json`) and readable: counted.
    Finished(Box<RunData>),
    /// Not finished: listed, never counted.
    Unfinished(Unfinished),
    /// Finished but its records do not parse: listed, left out of every
    /// number.
    Unreadable(String),
}

/// Why a run is not finished.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unfinished {
    /// `sweep-failed.json` is there.
    Failed(String),
    /// `sweep-running.json` is there.
    Running,
    /// The folder holds some generations but no summary.
    Partial,
    /// The folder does not exist or holds no record yet.
    NotStarted,
}

impl RunStatus {
    /// A one-word status for tables.
    pub fn label(&self) -> &'static str {
        match self {
            RunStatus::Finished(_) => "finished",
            RunStatus::Unfinished(Unfinished::Failed(_)) => "failed",
            RunStatus::Unfinished(Unfinished::Running) => "running",
            RunStatus::Unfinished(Unfinished::Partial) => "unfinished",
            RunStatus::Unfinished(Unfinished::NotStarted) => "not started",
            RunStatus::Unreadable(_) => "unreadable",
        }
    }

    /// The run's data when it counts.
    pub fn data(&self) -> Option<&RunData> {
        match self {
            RunStatus::Finished(d) => Some(d),
            _ => None,
        }
    }
}

/// One run of a loaded sweep.
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// Its entry in `sweep.yaml`.
    pub spec: SweepRunSpec,
    /// The index of its cell in [`Sweep::cells`].
    pub cell: usize,
    /// Its folder.
    pub dir: PathBuf,
    /// Where it stands.
    pub status: RunStatus,
}

/// A cell of the grid: one combination of axis values.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The value labels, in axes order.
    pub values: Vec<String>,
    /// The numeric values (None where a value is not a number).
    pub numbers: Vec<Option<f64>>,
    /// The position of each value in its axis (for ordering and heatmaps).
    pub positions: Vec<usize>,
}

impl Cell {
    /// `key=value, key=value` (or `all runs` for a grid without axes).
    pub fn label(&self, axes: &[Axis]) -> String {
        if axes.is_empty() {
            return "all runs".to_owned();
        }
        axes.iter()
            .zip(&self.values)
            .map(|(a, v)| format!("{}={v}", a.key))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// A sweep folder, read.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The folder.
    pub dir: PathBuf,
    /// `sweep.yaml`.
    pub spec: SweepSpec,
    /// The cells, in grid order (first axis slowest).
    pub cells: Vec<Cell>,
    /// Every run, in `sweep.yaml` order.
    pub runs: Vec<SweepRun>,
}

impl Sweep {
    /// Reads `DIR/sweep.yaml` and every run it lists (runs in parallel on
    /// the available cores). One run's bad records make that run
    /// unreadable; they never fail the sweep.
    pub fn read(dir: &Path, diversity: Option<&DiversityConfig>) -> Result<Self, AnalysisError> {
        let path = dir.join(SWEEP_FILE);
        let text = std::fs::read_to_string(&path).map_err(AnalysisError::io(&path))?;
        let spec: SweepSpec = serde_yaml::from_str(&text).map_err(|e| {
            AnalysisError::parse(&path, e.location().map(|l| l.line()), e.to_string())
        })?;
        for (i, r) in spec.runs.iter().enumerate() {
            if r.values.len() != spec.axes.len() {
                return Err(AnalysisError::parse(
                    &path,
                    None,
                    format!(
                        "runs[{i}] (dir {}) has {} values for {} axes",
                        r.dir,
                        r.values.len(),
                        spec.axes.len()
                    ),
                ));
            }
        }
        let statuses = read_runs(dir, &spec.runs, diversity);
        Ok(Self::assemble(dir, spec, statuses))
    }

    /// The sweep of `spec` (its runs' values already checked against its
    /// axes) with the runs' statuses in `spec.runs` order: cells in grid
    /// order, each run mapped to its cell.
    pub(crate) fn assemble(dir: &Path, spec: SweepSpec, statuses: Vec<RunStatus>) -> Self {
        let cells = cells_of(&spec);
        let runs = spec
            .runs
            .iter()
            .zip(statuses)
            .map(|(r, status)| {
                let labels: Vec<String> = r.values.iter().map(value_label).collect();
                let cell = cells
                    .iter()
                    .position(|c| c.values == labels)
                    .expect("invariant: cells_of made a cell for every run's values");
                SweepRun {
                    spec: r.clone(),
                    cell,
                    dir: dir.join(&r.dir),
                    status,
                }
            })
            .collect();
        Self {
            dir: dir.to_path_buf(),
            spec,
            cells,
            runs,
        }
    }

    /// The runs of cell `c`.
    pub fn runs_of(&self, c: usize) -> impl Iterator<Item = &SweepRun> {
        self.runs.iter().filter(move |r| r.cell == c)
    }

    /// The finished runs of cell `c`.
    pub fn finished_of(&self, c: usize) -> impl Iterator<Item = &RunData> {
        self.runs_of(c).filter_map(|r| r.status.data())
    }
}

fn cells_of(spec: &SweepSpec) -> Vec<Cell> {
    let mut cells: Vec<Cell> = Vec::new();
    for r in &spec.runs {
        let values: Vec<String> = r.values.iter().map(value_label).collect();
        if cells.iter().any(|c| c.values == values) {
            continue;
        }
        let positions = values
            .iter()
            .zip(&spec.axes)
            .map(|(v, a)| {
                a.values
                    .iter()
                    .position(|x| value_label(x) == *v)
                    .unwrap_or(usize::MAX)
            })
            .collect();
        cells.push(Cell {
            numbers: r.values.iter().map(value_number).collect(),
            values,
            positions,
        });
    }
    cells.sort_by(|a, b| a.positions.cmp(&b.positions));
    cells
}

fn read_run(dir: &Path, diversity: Option<&DiversityConfig>) -> RunStatus {
    if !dir.join(SUMMARY_FILE).exists() {
        let failed = dir.join(FAILED_MARKER);
        if failed.exists() {
            let why = std::fs::read_to_string(&failed).unwrap_or_default();
            return RunStatus::Unfinished(Unfinished::Failed(why.trim().to_owned()));
        }
        if dir.join(RUNNING_MARKER).exists() {
            return RunStatus::Unfinished(Unfinished::Running);
        }
        if dir.join(crate::records::GENERATIONS_FILE).exists() {
            return RunStatus::Unfinished(Unfinished::Partial);
        }
        return RunStatus::Unfinished(Unfinished::NotStarted);
    }
    match RunData::read(dir, diversity) {
        Ok(data) => RunStatus::Finished(Box::new(data)),
        Err(e) => RunStatus::Unreadable(e.to_string()),
    }
}

/// Reads the runs on up to `available_parallelism` threads, in order.
fn read_runs(
    root: &Path,
    runs: &[SweepRunSpec],
    diversity: Option<&DiversityConfig>,
) -> Vec<RunStatus> {
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(runs.len().max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut out: Vec<Option<RunStatus>> = vec![None; runs.len()];
    let results = std::sync::Mutex::new(&mut out);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(r) = runs.get(i) else { break };
                    let status = read_run(&root.join(&r.dir), diversity);
                    if let Ok(mut out) = results.lock() {
                        out[i] = Some(status);
                    }
                }
            });
        }
    });
    out.into_iter()
        .map(|s| {
            s.unwrap_or_else(|| {
                RunStatus::Unreadable("not read (a reader thread failed)".to_owned())
            })
        })
        .collect()
}
