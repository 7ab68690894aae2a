//! The error type of bag reading and writing.

use std::path::PathBuf;

/// Everything that can go wrong with a bag. Each variant names the file or
/// directory involved.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// A filesystem operation failed.
    #[error("{}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP library refused to read or write.
    #[error("{}: MCAP: {source}", path.display())]
    Mcap {
        /// The storage file.
        path: PathBuf,
        /// What the MCAP library said.
        #[source]
        source: mcap::McapError,
    },
    /// `metadata.yaml` does not parse, or does not describe the storage.
    #[error("{}: {message}", path.display())]
    Metadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// [`crate::BagWriter::create`] was pointed at a folder that is not
    /// empty: a bag is never written over another.
    #[error(
        "{} exists and is not empty; choose a new folder for the bag",
        path.display()
    )]
    NotEmpty {
        /// The folder.
        path: PathBuf,
    },
    /// A call that does not fit the bag's contents (a topic added twice with
    /// another type, an unknown topic handle, a bad option).
    #[error("{0}")]
    Usage(String),
}

impl BagError {
    pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |source| Self::Io { path, source }
    }

    pub(crate) fn mcap(path: impl Into<PathBuf>) -> impl FnOnce(mcap::McapError) -> Self {
        let path = path.into();
        move |source| Self::Mcap { path, source }
    }
}
