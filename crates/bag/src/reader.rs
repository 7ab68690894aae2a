//! [`Bag`]: reads a finished bag (what [`crate::BagWriter`] or
//! `ros2 bag record -s mcap` writes) in storage order, which is the order
//! the recorder received the messages in.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::BagError;
use crate::metadata::Metadata;
use crate::qos::{self, Qos};

/// A topic of a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct BagTopic {
    /// ROS name.
    pub name: String,
    /// ROS type, e.g. `sensor_msgs/msg/JointState`.
    pub type_name: String,
    /// The `ros2msg` definition stored in the bag.
    pub definition: String,
    /// The offered QoS stored with the channel.
    pub offered_qos: Vec<Qos>,
    /// Its messages in the bag.
    pub message_count: u64,
}

/// One message of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    /// Index into [`Bag::topics`].
    pub topic: usize,
    /// When the recorder received it, ns since the Unix epoch.
    pub log_time: u64,
    /// When it was sent, ns since the Unix epoch.
    pub publish_time: u64,
    /// CDR bytes with the 4-byte encapsulation header.
    pub data: Vec<u8>,
}

/// An open bag: its metadata, topics and storage bytes.
pub struct Bag {
    dir: PathBuf,
    metadata: Metadata,
    files: Vec<(PathBuf, Vec<u8>)>,
    topics: Vec<BagTopic>,
}

fn reindex_hint(dir: &Path) -> String {
    format!(
        "run `spatial-ee bag reindex {}` to recover it",
        dir.display()
    )
}

impl Bag {
    /// Opens the bag in `dir`: `metadata.yaml` and every storage file it
    /// names, each of which must be a complete MCAP file (a bag whose
    /// recorder was killed needs [`crate::reindex`] first).
    pub fn open(dir: &Path) -> Result<Self, BagError> {
        let metadata = Metadata::read(dir).map_err(|e| match e {
            BagError::Io { path, source } if source.kind() == std::io::ErrorKind::NotFound => {
                BagError::Metadata {
                    path,
                    message: format!("missing: not a bag folder, or {}", reindex_hint(dir)),
                }
            }
            other => other,
        })?;
        let mut files = Vec::new();
        let mut topics: Vec<BagTopic> = Vec::new();
        let mut by_name: HashMap<String, usize> = HashMap::new();
        for rel in &metadata.relative_file_paths {
            let path = dir.join(rel);
            let bytes = std::fs::read(&path).map_err(BagError::io(&path))?;
            crate::bounded::check(&bytes, false).map_err(BagError::mcap(&path))?;
            let summary = match mcap::Summary::read(&bytes) {
                Ok(Some(s)) => s,
                Ok(None) | Err(_) => {
                    return Err(BagError::Metadata {
                        path,
                        message: format!(
                            "has no MCAP summary (its recorder did not finish); {}",
                            reindex_hint(dir)
                        ),
                    });
                }
            };
            let counts = summary
                .stats
                .as_ref()
                .map(|s| s.channel_message_counts.clone())
                .unwrap_or_default();
            let mut channels: Vec<_> = summary.channels.values().cloned().collect();
            channels.sort_by_key(|c| c.id);
            for c in channels {
                let count = counts.get(&c.id).copied().unwrap_or(0);
                if let Some(&i) = by_name.get(&c.topic) {
                    topics[i].message_count += count;
                    continue;
                }
                let (type_name, definition) = c.schema.as_ref().map_or_else(
                    || (String::new(), String::new()),
                    |s| {
                        (
                            s.name.clone(),
                            String::from_utf8_lossy(&s.data).into_owned(),
                        )
                    },
                );
                let offered_qos = c
                    .metadata
                    .get("offered_qos_profiles")
                    .map(|t| qos::profiles_from_yaml(t))
                    .transpose()
                    .map_err(|message| BagError::Metadata {
                        path: path.clone(),
                        message: format!("channel {}: {message}", c.topic),
                    })?
                    .unwrap_or_default();
                by_name.insert(c.topic.clone(), topics.len());
                topics.push(BagTopic {
                    name: c.topic.clone(),
                    type_name,
                    definition,
                    offered_qos,
                    message_count: count,
                });
            }
            files.push((path, bytes));
        }
        Ok(Self {
            dir: dir.into(),
            metadata,
            files,
            topics,
        })
    }

    /// The bag folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `metadata.yaml`.
    pub fn metadata(&self) -> &Metadata {
        &self.metadata
    }

    /// The topics, in channel order.
    pub fn topics(&self) -> &[BagTopic] {
        &self.topics
    }

    /// The index of the topic named `name`.
    pub fn topic(&self, name: &str) -> Option<usize> {
        self.topics.iter().position(|t| t.name == name)
    }

    /// Every message, file by file in storage order.
    pub fn messages(&self) -> impl Iterator<Item = Result<BagMessage, BagError>> + '_ {
        let index: HashMap<&str, usize> = self
            .topics
            .iter()
            .enumerate()
            .map(|(i, t)| (t.name.as_str(), i))
            .collect();
        self.files.iter().flat_map(move |(path, bytes)| {
            let index = index.clone();
            let stream = mcap::MessageStream::new(bytes);
            let (stream, failed) = match stream {
                Ok(s) => (Some(s), None),
                Err(e) => (None, Some(BagError::mcap(path)(e))),
            };
            failed
                .map(Err)
                .into_iter()
                .chain(stream.into_iter().flatten().map(move |m| match m {
                    Ok(m) => match index.get(m.channel.topic.as_str()) {
                        Some(&topic) => Ok(BagMessage {
                            topic,
                            log_time: m.log_time,
                            publish_time: m.publish_time,
                            data: m.data.into_owned(),
                        }),
                        None => Err(BagError::Metadata {
                            path: path.clone(),
                            message: format!(
                                "message on channel {} ({}) that the summary does not list",
                                m.channel.id, m.channel.topic
                            ),
                        }),
                    },
                    Err(e) => Err(BagError::mcap(path)(e)),
                }))
        })
    }
}
