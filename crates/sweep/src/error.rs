//! What can go wrong with a sweep, naming the file, key or folder.

use std::path::PathBuf;

/// Errors of grid files, sweep folders and their runs.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A file or folder could not be read or written.
    #[error("{}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The grid file is not valid YAML or has an unknown or mistyped key.
    #[error("grid {}: {message}", path.display())]
    Grid {
        /// The grid file.
        path: PathBuf,
        /// What is wrong, with the key path.
        message: String,
    },
    /// A cell's settings are refused by the experiment config.
    #[error("grid {}: cell `{cell}`", path.display())]
    Cell {
        /// The grid file.
        path: PathBuf,
        /// The cell, as its folder name (`zones.count=9,energy.mating_cost=10`).
        cell: String,
        /// The config's own message (unknown key with a suggestion, value
        /// not allowed, ...).
        source: Box<config::ConfigError>,
    },
    /// The base config itself does not load.
    #[error("grid {}: base config", path.display())]
    Base {
        /// The grid file.
        path: PathBuf,
        /// Why the base config was refused.
        source: Box<config::ConfigError>,
    },
    /// The output folder holds another sweep or other files.
    #[error("{}: {message}", dir.display())]
    Folder {
        /// The sweep folder.
        dir: PathBuf,
        /// What is there.
        message: String,
    },
    /// `DIR/sweep.yaml` is not a sweep this version reads.
    #[error("{}: not a readable sweep.yaml: {message}", path.display())]
    SweepFile {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// Another live process owns the sweep.
    #[error(
        "{} is in use by {} (it holds the lock {}); wait for it or stop it first",
        dir.display(),
        holder(*pid),
        lock.display()
    )]
    Locked {
        /// The sweep folder.
        dir: PathBuf,
        /// The lock file.
        lock: PathBuf,
        /// The owner's pid.
        pid: u32,
    },
    /// A run index outside the run table.
    #[error("run index {index} is out of range: the sweep has {runs} runs (0..{runs})")]
    NoSuchRun {
        /// The index asked for.
        index: usize,
        /// Runs in the table.
        runs: usize,
    },
    /// A child process could not be started.
    #[error("starting `{program}`")]
    Spawn {
        /// The program.
        program: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A SLURM command failed.
    #[error("{command}: {failure}")]
    Slurm {
        /// The command line.
        command: String,
        /// How it failed.
        failure: SlurmFailure,
    },
}

/// How a SLURM command failed, by what the caller tells the user: install
/// or move to a login node, look whether the job was queued after all,
/// read SLURM's own refusal, or report a version whose answer is not
/// understood.
#[derive(Debug, thiserror::Error)]
pub enum SlurmFailure {
    /// The program is not on PATH.
    #[error("not found on PATH (is this a SLURM login node?)")]
    NotInstalled,
    /// It gave no answer within the time allowed (it was stopped).
    #[error("no answer within {0} s")]
    NoAnswer(u64),
    /// It exited with an error; its stderr.
    #[error("{0}")]
    Refused(String),
    /// It succeeded with an answer this version does not read.
    #[error("unexpected answer {0:?}")]
    Unexpected(String),
    /// Waiting for it failed.
    #[error("waiting for it: {0}")]
    Wait(std::io::Error),
}

impl SweepError {
    /// The message with every cause, `a: b: c` (as `{:#}` of anyhow).
    pub fn chain(&self) -> String {
        let mut text = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            text.push_str(": ");
            text.push_str(&c.to_string());
            cause = c.source();
        }
        text
    }

    /// A closure mapping an I/O error on `path`.
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }
}

/// Who holds a lock, from the pid it wrote (0: not readable yet).
fn holder(pid: u32) -> String {
    if pid == 0 {
        "another sweep".to_string()
    } else {
        format!("the sweep of process {pid}")
    }
}
