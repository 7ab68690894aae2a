//! [`BagWriter`]: a rosbag2 bag (folder with `metadata.yaml` and one MCAP
//! file, profile `ros2`) as `ros2 bag record -s mcap` writes it for Jazzy:
//! one `ros2msg` schema per type (its definition followed by those of its
//! dependencies), CDR messages, the offered QoS in each channel's metadata.
//!
//! Crash safety: messages go into MCAP chunks; [`BagWriter::flush`] closes
//! the open chunk and rewrites `metadata.yaml`. A writer killed at any
//! moment leaves every message of the closed chunks readable after
//! [`crate::reindex`] (the unfinished chunk is all that is lost).

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::BagError;
use crate::metadata::{
    FileInformation, Metadata, Nanoseconds, QosProfiles, ROS_DISTRO, SinceEpoch, TopicMetadata,
    TopicWithCount, VERSION,
};
use crate::qos::{self, Qos};

/// The MCAP schema encoding of ROS 2 `.msg` definitions.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// The message encoding (and rosbag2 serialization format).
pub const MESSAGE_ENCODING: &str = "cdr";
/// The MCAP profile of rosbag2.
pub const PROFILE: &str = "ros2";
/// The MCAP channel metadata key of the type hash (rosbag2 Jazzy's).
pub const TYPE_HASH_KEY: &str = "topic_type_hash";
/// rosbag2's default MCAP chunk size, bytes.
pub const DEFAULT_CHUNK_SIZE: u64 = 768 * 1024;

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Plain chunks.
    #[default]
    None,
    /// zstd chunks (what `ros2 bag record --storage-preset-profile
    /// zstd_fast` writes).
    Zstd,
}

impl Compression {
    fn mcap(self) -> Option<mcap::Compression> {
        match self {
            Self::None => None,
            Self::Zstd => Some(mcap::Compression::Zstd),
        }
    }
}

/// Options of a new bag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// A chunk is closed once it holds this many (uncompressed) bytes.
    pub chunk_size: u64,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: Compression::None,
            chunk_size: DEFAULT_CHUNK_SIZE,
        }
    }
}

/// A topic to record.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSpec {
    /// ROS name, e.g. `/clock`.
    pub name: String,
    /// ROS type, e.g. `rosgraph_msgs/msg/Clock`.
    pub type_name: String,
    /// The `ros2msg` definition: the type's `.msg` text, then each
    /// dependency's after a line of 80 `=` and `MSG: pkg/Type`.
    pub definition: String,
    /// The QoS its publishers offer.
    pub offered_qos: Vec<Qos>,
    /// The type's ROS 2 type hash (`RIHS01_<sha256>`), or empty when not
    /// known.
    pub type_hash: String,
}

/// A topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicHandle(usize);

struct TopicState {
    meta: TopicMetadata,
    channel: u16,
    count: u64,
}

/// Writes one bag. See the module documentation.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    file_path: PathBuf,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    topics: Vec<TopicState>,
    by_name: HashMap<String, usize>,
    first: Option<u64>,
    last: u64,
    count: u64,
    compression: Compression,
    custom_data: BTreeMap<String, String>,
}

impl BagWriter {
    /// Starts a bag in `dir`, which must not exist or be empty. Writes the
    /// MCAP header and a `metadata.yaml` with no messages yet.
    pub fn create(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        ensure_new_folder(dir)?;
        if options.chunk_size == 0 {
            return Err(BagError::Usage("chunk size must be at least 1 byte".into()));
        }
        std::fs::create_dir_all(dir).map_err(BagError::io(dir))?;
        let base = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "." && n != "..")
            .unwrap_or_else(|| "bag".into());
        let file_name = format!("{base}_0.mcap");
        let file_path = dir.join(&file_name);
        let file = File::create_new(&file_path).map_err(BagError::io(&file_path))?;
        let mcap = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(concat!("spatial-ee bag ", env!("CARGO_PKG_VERSION")))
            .compression(options.compression.mcap())
            .chunk_size(Some(options.chunk_size))
            .create(BufWriter::new(file))
            .map_err(BagError::mcap(&file_path))?;
        let writer = Self {
            dir: dir.into(),
            file_name,
            file_path,
            mcap: Some(mcap),
            topics: Vec::new(),
            by_name: HashMap::new(),
            first: None,
            last: 0,
            count: 0,
            compression: options.compression,
            custom_data: BTreeMap::new(),
        };
        writer.metadata().write(&writer.dir)?;
        Ok(writer)
    }

    /// The bag folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The MCAP file.
    pub fn storage_path(&self) -> &Path {
        &self.file_path
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.count
    }

    /// The open MCAP writer and the storage path (for errors).
    fn writer(&mut self) -> Result<(&mut mcap::Writer<BufWriter<File>>, &Path), BagError> {
        match self.mcap.as_mut() {
            Some(w) => Ok((w, &self.file_path)),
            None => Err(BagError::Usage("the bag is already finished".into())),
        }
    }

    /// Adds a topic (its schema and channel). Adding a topic again with the
    /// same type gives the same handle; with another type it is an error.
    pub fn add_topic(&mut self, spec: &TopicSpec) -> Result<TopicHandle, BagError> {
        if let Some(&i) = self.by_name.get(&spec.name) {
            let known = &self.topics[i].meta.type_name;
            if *known != spec.type_name {
                return Err(BagError::Usage(format!(
                    "topic {} is recorded as {known}, not {}",
                    spec.name, spec.type_name
                )));
            }
            return Ok(TopicHandle(i));
        }
        let qos_text = qos::profiles_to_yaml(&spec.offered_qos);
        let (w, path) = self.writer()?;
        let schema = w
            .add_schema(&spec.type_name, SCHEMA_ENCODING, spec.definition.as_bytes())
            .map_err(BagError::mcap(path))?;
        let mut metadata = BTreeMap::from([("offered_qos_profiles".to_owned(), qos_text)]);
        if !spec.type_hash.is_empty() {
            metadata.insert(TYPE_HASH_KEY.to_owned(), spec.type_hash.clone());
        }
        let channel = w
            .add_channel(schema, &spec.name, MESSAGE_ENCODING, &metadata)
            .map_err(BagError::mcap(path))?;
        self.topics.push(TopicState {
            meta: TopicMetadata {
                name: spec.name.clone(),
                type_name: spec.type_name.clone(),
                serialization_format: MESSAGE_ENCODING.into(),
                offered_qos_profiles: QosProfiles::List(spec.offered_qos.clone()),
                type_description_hash: spec.type_hash.clone(),
            },
            channel,
            count: 0,
        });
        self.by_name
            .insert(spec.name.clone(), self.topics.len() - 1);
        Ok(TopicHandle(self.topics.len() - 1))
    }

    /// Appends one serialized message (CDR with its 4-byte encapsulation
    /// header). `log_time` is when it was received, `publish_time` when it
    /// was sent, both nanoseconds since the Unix epoch.
    pub fn write(
        &mut self,
        topic: TopicHandle,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let state = self
            .topics
            .get(topic.0)
            .ok_or_else(|| BagError::Usage(format!("unknown topic handle {}", topic.0)))?;
        let header = mcap::records::MessageHeader {
            channel_id: state.channel,
            // The MCAP sequence is 32 bits; it wraps as rosbag2's does.
            sequence: state.count as u32,
            log_time,
            publish_time,
        };
        // The hot path: the error's path is built only on an error.
        let (w, path) = self.writer()?;
        w.write_to_known_channel(&header, data)
            .map_err(|e| BagError::mcap(path)(e))?;
        self.topics[topic.0].count += 1;
        self.count += 1;
        self.first = Some(self.first.map_or(log_time, |f| f.min(log_time)));
        self.last = self.last.max(log_time);
        Ok(())
    }

    /// Closes the open chunk (its messages are now on disk for good) and
    /// rewrites `metadata.yaml` with the counts so far.
    pub fn flush(&mut self) -> Result<(), BagError> {
        let (w, path) = self.writer()?;
        w.flush().map_err(BagError::mcap(path))?;
        self.metadata().write(&self.dir)
    }

    /// The metadata of what has been written so far.
    pub fn metadata(&self) -> Metadata {
        let start = self.first.unwrap_or(0);
        let duration = Nanoseconds {
            nanoseconds: self.last.saturating_sub(start),
        };
        Metadata {
            version: VERSION,
            storage_identifier: "mcap".into(),
            duration,
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: start,
            },
            message_count: self.count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|t| TopicWithCount {
                    topic_metadata: t.meta.clone(),
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileInformation {
                path: self.file_name.clone(),
                starting_time: SinceEpoch {
                    nanoseconds_since_epoch: start,
                },
                duration,
                message_count: self.count,
            }],
            custom_data: (!self.custom_data.is_empty()).then(|| self.custom_data.clone()),
            ros_distro: ROS_DISTRO.into(),
        }
    }

    /// Sets `key` of the metadata's `custom_data` (rosbag2's free-form
    /// key/values) to `value`; `metadata.yaml` has it from the next
    /// [`BagWriter::flush`] on, and the `rosbag2` record at the end.
    pub fn set_custom_data(&mut self, key: &str, value: String) {
        self.custom_data.insert(key.to_owned(), value);
    }

    /// The chunk compression.
    pub fn compression(&self) -> Compression {
        self.compression
    }

    /// Ends the bag: the last chunk, the `rosbag2` metadata record, the
    /// MCAP summary and footer, and the final `metadata.yaml`.
    pub fn finish(mut self) -> Result<Metadata, BagError> {
        self.finish_in_place()
    }

    fn finish_in_place(&mut self) -> Result<Metadata, BagError> {
        let metadata = self.metadata();
        let path = self.file_path.clone();
        let Some(mut w) = self.mcap.take() else {
            return Ok(metadata);
        };
        write_rosbag2_record(&mut w, &metadata).map_err(BagError::mcap(&path))?;
        w.finish().map_err(BagError::mcap(&path))?;
        let mut file = w.into_inner();
        std::io::Write::flush(&mut file).map_err(BagError::io(&path))?;
        metadata.write(&self.dir)?;
        Ok(metadata)
    }
}

/// Checks that `dir` can take a new bag: it does not exist, or is an empty
/// folder. A bag is never written over anything.
pub fn ensure_new_folder(dir: &Path) -> Result<(), BagError> {
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir).map_err(BagError::io(dir))?;
        if entries.next().is_some() {
            return Err(BagError::NotEmpty { path: dir.into() });
        }
    }
    Ok(())
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.mcap.is_some()
            && let Err(e) = self.finish_in_place()
        {
            tracing::error!(bag = %self.dir.display(), error = %e, "finishing the bag");
        }
    }
}

/// The MCAP metadata record `rosbag2` holds the serialized metadata and the
/// distribution, as rosbag2's MCAP plugin writes it.
pub(crate) fn write_rosbag2_record<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    metadata: &Metadata,
) -> mcap::McapResult<()> {
    let serialized = serde_yaml::to_string(metadata).unwrap_or_default();
    w.write_metadata(&mcap::records::Metadata {
        name: "rosbag2".into(),
        metadata: BTreeMap::from([
            ("serialized_metadata".to_owned(), serialized),
            ("ROS_DISTRO".to_owned(), ROS_DISTRO.to_owned()),
        ]),
    })
}
