//! The error type of the run records.

use std::path::PathBuf;

/// Everything that can go wrong while writing or reading run records. Each
/// variant names the file or directory involved.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A filesystem operation failed.
    #[error("{}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A value could not be serialized to, or parsed from, JSON.
    #[error("{}{}", path.display(), line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Json {
        /// The file.
        path: PathBuf,
        /// The 1-based line, for JSON Lines files.
        line: Option<usize>,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// A line of `generations.csv` does not parse.
    #[error("{} line {line}: {message}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// [`crate::RunRecorder::create`] was pointed at a directory that
    /// already holds a run.
    #[error(
        "{} already holds a run ({} exists); pass --resume to continue it, or choose another --out",
        dir.display(),
        crate::GENERATIONS_FILE
    )]
    RunExists {
        /// The output directory.
        dir: PathBuf,
    },
    /// [`crate::RunRecorder::resume`] was pointed at a directory without a
    /// run to resume.
    #[error("{} holds no run to resume ({} is missing); start a new run without --resume", dir.display(), missing)]
    NothingToResume {
        /// The output directory.
        dir: PathBuf,
        /// The file that is missing.
        missing: &'static str,
    },
    /// A record file is shorter than the checkpoint says it was: the files
    /// do not belong to that checkpoint.
    #[error(
        "{} is {actual} bytes, shorter than the {expected} bytes recorded in the checkpoint; the run directory is inconsistent",
        path.display()
    )]
    ShorterThanCheckpoint {
        /// The file.
        path: PathBuf,
        /// Its length in the checkpoint, bytes.
        expected: u64,
        /// Its length now, bytes.
        actual: u64,
    },
    /// A checkpoint's sha256 checksum does not match its content (a bit
    /// flipped on disk, a partial copy, an edit).
    #[error(
        "{}: corrupted (its sha256 checksum does not match its content): refused",
        path.display()
    )]
    Corrupt {
        /// The checkpoint file.
        path: PathBuf,
    },
    /// Resume found neither the checkpoint nor the previous one usable.
    #[error("{latest}; the previous generation's checkpoint {} is not usable either: {prev}", prev_path.display())]
    NoUsableCheckpoint {
        /// Why `checkpoint.json` was refused.
        latest: Box<RecordError>,
        /// `checkpoint.prev.json`.
        prev_path: PathBuf,
        /// Why it was refused (or that it is missing).
        prev: Box<RecordError>,
    },
}

impl RecordError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }

    pub(crate) fn json(path: impl Into<PathBuf>) -> impl FnOnce(serde_json::Error) -> Self {
        let path = path.into();
        move |source| Self::Json {
            path,
            line: None,
            source,
        }
    }
}
