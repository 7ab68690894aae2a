//! The error type of the analysis.

use std::path::PathBuf;

/// Everything that can go wrong while reading records or writing a report.
/// Each variant names the file (and line, where there is one).
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A filesystem operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A record file does not parse.
    #[error("{}{}: {message}", path.display(), line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line, where the format has lines.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The folder holds neither a sweep (`sweep.yaml`) nor a run
    /// (`generations.csv`).
    #[error(
        "{} holds no sweep (no sweep.yaml) and no run (no generations.csv or summary.json)",
        dir.display()
    )]
    NotASweepOrRun {
        /// The folder.
        dir: PathBuf,
    },
    /// `--axis` names no axis of the sweep.
    #[error("--axis {axis}: the sweep has no such axis (its axes: {})", if axes.is_empty() { "none".to_owned() } else { axes.join(", ") })]
    UnknownAxis {
        /// The axis asked for.
        axis: String,
        /// The sweep's axes.
        axes: Vec<String>,
    },
    /// `--pool` names no axis of the sweep.
    #[error("--pool {axis}: the sweep has no such axis (its axes: {})", if axes.is_empty() { "none".to_owned() } else { axes.join(", ") })]
    UnknownPoolAxis {
        /// The axis asked for.
        axis: String,
        /// The sweep's axes.
        axes: Vec<String>,
    },
    /// `--pool` names every axis of the sweep.
    #[error("--pool {} pools every axis of the sweep: nothing is left to compare; keep at least one axis", keys.join(", "))]
    PoolsEveryAxis {
        /// The pooled axes (each once).
        keys: Vec<String>,
    },
    /// `--axis K` with `--pool K`: phi's own axis pooled away.
    #[error(
        "--axis {axis} is also pooled (--pool {axis}): phi needs its axis kept; pool the other axes, or choose another --axis"
    )]
    PhiAxisPooled {
        /// The axis.
        axis: String,
    },
    /// A figure could not be drawn (a plotters error).
    #[error("figure {name}: {message}")]
    Figure {
        /// The figure's file name.
        name: String,
        /// The plotting library's message.
        message: String,
    },
}

impl AnalysisError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }

    pub(crate) fn parse(
        path: impl Into<PathBuf>,
        line: Option<usize>,
        message: impl Into<String>,
    ) -> Self {
        Self::Parse {
            path: path.into(),
            line,
            message: message.into(),
        }
    }
}
