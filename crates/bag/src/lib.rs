//! rosbag2 bags in MCAP storage, as ROS 2 Jazzy's `ros2 bag record -s mcap`
//! writes them, without a ROS installation: a folder holding
//! `metadata.yaml` (version 9) and one MCAP file (profile `ros2`, one
//! `ros2msg` schema per type with its dependencies' definitions, CDR
//! messages, each channel's offered QoS in its metadata), optionally with
//! zstd chunks.
//!
//! - [`BagWriter`] writes one; a writer killed at any moment leaves every
//!   message of its closed chunks recoverable;
//! - [`reindex`] recovers such a bag (rewrites a cut MCAP file, rebuilds
//!   `metadata.yaml`), as `ros2 bag reindex` does;
//! - [`Bag`] reads a finished one.
//!
//! Transport-free: the bytes are CDR already; DDS lives in the nodes.

mod bounded;
mod error;
mod metadata;
pub mod qos;
mod reader;
mod reindex;
mod writer;

pub use error::BagError;
pub use metadata::{
    FileInformation, METADATA_FILE, Metadata, Nanoseconds, QosProfiles, ROS_DISTRO, SinceEpoch,
    TopicMetadata, TopicWithCount, VERSION,
};
pub use qos::Qos;
pub use reader::{Bag, BagMessage, BagTopic};
pub use reindex::{ReindexReport, ReindexedFile, reindex};
pub use writer::{
    BagWriter, Compression, DEFAULT_CHUNK_SIZE, MESSAGE_ENCODING, PROFILE, SCHEMA_ENCODING,
    TYPE_HASH_KEY, TopicHandle, TopicSpec, WriterOptions, ensure_new_folder,
};

#[cfg(test)]
mod tests;
