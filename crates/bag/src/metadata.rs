//! `metadata.yaml`: the rosbag2 bag description (Jazzy writes version 9),
//! written atomically (temporary file, then rename) so a reader never sees
//! half of one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::BagError;
use crate::qos::{self, Qos};

/// The metadata file name inside a bag folder.
pub const METADATA_FILE: &str = "metadata.yaml";
/// The rosbag2 metadata version Jazzy writes.
pub const VERSION: u32 = 9;
/// The ROS distribution named in the metadata.
pub const ROS_DISTRO: &str = "jazzy";

/// The whole file: one top-level key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetadataFile {
    /// The bag description.
    pub rosbag2_bagfile_information: Metadata,
}

/// Nanoseconds, as rosbag2 nests them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// Nanoseconds.
    pub nanoseconds: u64,
}

/// A point in time, nanoseconds since the Unix epoch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SinceEpoch {
    /// Nanoseconds since 1970-01-01.
    pub nanoseconds_since_epoch: u64,
}

/// The QoS profiles of a topic: a list since version 9, a YAML string before.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum QosProfiles {
    /// Version 9 and later.
    List(Vec<Qos>),
    /// Version 8 and earlier: the list dumped to a string.
    Text(String),
}

impl QosProfiles {
    /// The profiles, whatever the form.
    pub fn profiles(&self) -> Result<Vec<Qos>, String> {
        match self {
            Self::List(l) => Ok(l.clone()),
            Self::Text(t) => qos::profiles_from_yaml(t),
        }
    }
}

/// A topic's description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// The ROS topic name, e.g. `/robot_0/joint_states`.
    pub name: String,
    /// The ROS type, e.g. `sensor_msgs/msg/JointState`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    /// What the publishers offered.
    pub offered_qos_profiles: QosProfiles,
    /// `RIHS01_<sha256>` when known, else empty.
    #[serde(default)]
    pub type_description_hash: String,
}

/// A topic and how many of its messages the bag holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicWithCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Its messages in the bag.
    pub message_count: u64,
}

/// One storage file's description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInformation {
    /// Path relative to the bag folder.
    pub path: String,
    /// Its first message's time.
    pub starting_time: SinceEpoch,
    /// Last minus first message time.
    pub duration: Nanoseconds,
    /// Its messages.
    pub message_count: u64,
}

/// The bag description of `metadata.yaml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metadata {
    /// Format version (9 for Jazzy).
    pub version: u32,
    /// `mcap`.
    pub storage_identifier: String,
    /// Last minus first message time.
    pub duration: Nanoseconds,
    /// The first message's time.
    pub starting_time: SinceEpoch,
    /// Messages in the bag.
    pub message_count: u64,
    /// Every topic with its count.
    pub topics_with_message_count: Vec<TopicWithCount>,
    /// File-level compression (`zstd`) or empty; MCAP chunk compression is
    /// inside the storage and leaves this empty, as rosbag2 does.
    #[serde(default)]
    pub compression_format: String,
    /// `FILE`, `MESSAGE` or empty.
    #[serde(default)]
    pub compression_mode: String,
    /// The storage files, relative to the bag folder.
    pub relative_file_paths: Vec<String>,
    /// Per storage file.
    #[serde(default)]
    pub files: Vec<FileInformation>,
    /// Free-form key/values.
    #[serde(default)]
    pub custom_data: Option<BTreeMap<String, String>>,
    /// The ROS distribution of the writer.
    #[serde(default)]
    pub ros_distro: String,
}

impl Metadata {
    /// The path of `metadata.yaml` in `dir`.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join(METADATA_FILE)
    }

    /// Reads `dir/metadata.yaml`.
    pub fn read(dir: &Path) -> Result<Self, BagError> {
        let path = Self::path(dir);
        let text = std::fs::read_to_string(&path).map_err(BagError::io(&path))?;
        let file: MetadataFile = serde_yaml::from_str(&text).map_err(|e| BagError::Metadata {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let m = file.rosbag2_bagfile_information;
        if m.storage_identifier != "mcap" {
            return Err(BagError::Metadata {
                path,
                message: format!(
                    "storage_identifier is {:?}; only mcap bags are supported",
                    m.storage_identifier
                ),
            });
        }
        Ok(m)
    }

    /// Writes `dir/metadata.yaml` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), BagError> {
        let path = Self::path(dir);
        let tmp = dir.join(format!("{METADATA_FILE}.tmp"));
        let file = MetadataFile {
            rosbag2_bagfile_information: self.clone(),
        };
        let text = serde_yaml::to_string(&file).map_err(|e| BagError::Metadata {
            path: path.clone(),
            message: e.to_string(),
        })?;
        std::fs::write(&tmp, text).map_err(BagError::io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(BagError::io(&path))
    }
}
