//! [`reindex`]: rebuilds a bag whose recorder did not finish, as
//! `ros2 bag reindex` does. Every storage file is read from its start; a
//! complete file is kept as it is, a cut one (no summary, a chunk cut off)
//! is rewritten with every message of its complete chunks, the cut original
//! kept beside it as `<name>.cut`; then `metadata.yaml` is written anew from
//! what the storage holds (its `custom_data` kept from the old one).

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::BagError;
use crate::metadata::{
    FileInformation, Metadata, Nanoseconds, QosProfiles, ROS_DISTRO, SinceEpoch, TopicMetadata,
    TopicWithCount, VERSION,
};
use crate::qos;
use crate::writer::{
    DEFAULT_CHUNK_SIZE, MESSAGE_ENCODING, PROFILE, TYPE_HASH_KEY, write_rosbag2_record,
};

/// What [`reindex`] found and did, per storage file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReindexedFile {
    /// The file, relative to the bag folder.
    pub path: String,
    /// The messages it holds now.
    pub messages: u64,
    /// Whether it was cut and has been rewritten.
    pub rewritten: bool,
    /// Why the old file ended early (the reader's error), when it did.
    pub cut: Option<String>,
}

/// The outcome of [`reindex`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReindexReport {
    /// The storage files, in name order.
    pub files: Vec<ReindexedFile>,
    /// The metadata written.
    pub metadata: Metadata,
}

struct Recovered {
    messages: Vec<mcap::Message<'static>>,
    compression: Option<mcap::Compression>,
    cut: Option<String>,
}

fn recover(bytes: &[u8]) -> Recovered {
    let mut compression = None;
    let records = mcap::read::LinearReader::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    );
    for record in records.into_iter().flatten().map_while(Result::ok) {
        if let mcap::records::Record::Chunk { header, .. } = record {
            compression = match header.compression.as_str() {
                "zstd" => Some(mcap::Compression::Zstd),
                "lz4" => Some(mcap::Compression::Lz4),
                _ => None,
            };
            break;
        }
    }
    let intact = matches!(mcap::Summary::read(bytes), Ok(Some(_)));
    let mut messages = Vec::new();
    let mut cut = if intact {
        None
    } else {
        Some("no summary or footer".to_owned())
    };
    let stream = crate::bounded::check(bytes, true).and_then(|()| {
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
    });
    match stream {
        Ok(stream) => {
            for m in stream {
                match m {
                    Ok(m) => messages.push(m),
                    Err(e) => {
                        cut = Some(e.to_string());
                        break;
                    }
                }
            }
        }
        Err(e) => cut = Some(e.to_string()),
    }
    Recovered {
        messages,
        compression,
        cut,
    }
}

fn rewrite(path: &Path, recovered: &Recovered, file_meta: &Metadata) -> Result<(), BagError> {
    let tmp = path.with_extension("mcap.reindex");
    let file = File::create(&tmp).map_err(BagError::io(&tmp))?;
    let mut w = mcap::WriteOptions::new()
        .profile(PROFILE)
        .library(concat!(
            "spatial-ee bag reindex ",
            env!("CARGO_PKG_VERSION")
        ))
        .compression(recovered.compression)
        .chunk_size(Some(DEFAULT_CHUNK_SIZE))
        .create(BufWriter::new(file))
        .map_err(BagError::mcap(&tmp))?;
    let mut channels: HashMap<u16, u16> = HashMap::new();
    for m in &recovered.messages {
        let id = match channels.get(&m.channel.id) {
            Some(&id) => id,
            None => {
                let schema = match &m.channel.schema {
                    Some(s) => w
                        .add_schema(&s.name, &s.encoding, &s.data)
                        .map_err(BagError::mcap(&tmp))?,
                    None => 0,
                };
                let id = w
                    .add_channel(
                        schema,
                        &m.channel.topic,
                        &m.channel.message_encoding,
                        &m.channel.metadata,
                    )
                    .map_err(BagError::mcap(&tmp))?;
                channels.insert(m.channel.id, id);
                id
            }
        };
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: id,
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
            },
            &m.data,
        )
        .map_err(BagError::mcap(&tmp))?;
    }
    write_rosbag2_record(&mut w, file_meta).map_err(BagError::mcap(&tmp))?;
    w.finish().map_err(BagError::mcap(&tmp))?;
    let mut inner = w.into_inner();
    std::io::Write::flush(&mut inner).map_err(BagError::io(&tmp))?;
    drop(inner);
    let cut = PathBuf::from(format!("{}.cut", path.display()));
    std::fs::rename(path, &cut).map_err(BagError::io(&cut))?;
    std::fs::rename(&tmp, path).map_err(BagError::io(path))
}

#[derive(Default)]
struct TopicTally {
    type_name: String,
    qos_text: String,
    type_hash: String,
    count: u64,
}

/// Rebuilds the bag in `dir` (see the module documentation). The storage
/// files are `dir/*.mcap`, in name order.
pub fn reindex(dir: &Path) -> Result<ReindexReport, BagError> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map_err(BagError::io(dir))?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".mcap"))
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(BagError::Metadata {
            path: dir.into(),
            message: "holds no .mcap storage file".into(),
        });
    }
    let mut topics: BTreeMap<String, TopicTally> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    let mut files = Vec::new();
    let mut infos = Vec::new();
    for name in &names {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).map_err(BagError::io(&path))?;
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(BagError::Metadata {
                path,
                message: "is not an MCAP file (bad magic)".into(),
            });
        }
        let recovered = recover(&bytes);
        drop(bytes);
        let (mut f_first, mut f_last) = (u64::MAX, 0u64);
        for m in &recovered.messages {
            let tally = topics.entry(m.channel.topic.clone()).or_insert_with(|| {
                order.push(m.channel.topic.clone());
                TopicTally {
                    type_name: m
                        .channel
                        .schema
                        .as_ref()
                        .map(|s| s.name.clone())
                        .unwrap_or_default(),
                    qos_text: m
                        .channel
                        .metadata
                        .get("offered_qos_profiles")
                        .cloned()
                        .unwrap_or_default(),
                    type_hash: m
                        .channel
                        .metadata
                        .get(TYPE_HASH_KEY)
                        .cloned()
                        .unwrap_or_default(),
                    count: 0,
                }
            });
            tally.count += 1;
            f_first = f_first.min(m.log_time);
            f_last = f_last.max(m.log_time);
        }
        let n = recovered.messages.len() as u64;
        let info = FileInformation {
            path: name.clone(),
            starting_time: SinceEpoch {
                nanoseconds_since_epoch: if n > 0 { f_first } else { 0 },
            },
            duration: Nanoseconds {
                nanoseconds: if n > 0 { f_last - f_first } else { 0 },
            },
            message_count: n,
        };
        let rewritten = recovered.cut.is_some();
        if rewritten {
            let file_meta = metadata_from(&topics, &order, std::slice::from_ref(&info));
            rewrite(&path, &recovered, &file_meta)?;
            tracing::info!(file = %path.display(), messages = n, cut = ?recovered.cut, "rewrote a cut storage file");
        }
        files.push(ReindexedFile {
            path: name.clone(),
            messages: n,
            rewritten,
            cut: recovered.cut,
        });
        infos.push(info);
    }
    let mut metadata = metadata_from(&topics, &order, &infos);
    // What the writer put in custom_data (its provenance) is not in the
    // storage: kept from the metadata.yaml the writer left, when it reads.
    metadata.custom_data = Metadata::read(dir).ok().and_then(|m| m.custom_data);
    metadata.write(dir)?;
    Ok(ReindexReport { files, metadata })
}

fn metadata_from(
    topics: &BTreeMap<String, TopicTally>,
    order: &[String],
    files: &[FileInformation],
) -> Metadata {
    let total = files.iter().map(|f| f.message_count).sum();
    let start = files
        .iter()
        .filter(|f| f.message_count > 0)
        .map(|f| f.starting_time.nanoseconds_since_epoch)
        .min()
        .unwrap_or(0);
    let end = files
        .iter()
        .filter(|f| f.message_count > 0)
        .map(|f| f.starting_time.nanoseconds_since_epoch + f.duration.nanoseconds)
        .max()
        .unwrap_or(0);
    Metadata {
        version: VERSION,
        storage_identifier: "mcap".into(),
        duration: Nanoseconds {
            nanoseconds: end.saturating_sub(start),
        },
        starting_time: SinceEpoch {
            nanoseconds_since_epoch: start,
        },
        message_count: total,
        topics_with_message_count: order
            .iter()
            .filter_map(|name| topics.get(name).map(|t| (name, t)))
            .map(|(name, t)| TopicWithCount {
                topic_metadata: TopicMetadata {
                    name: name.clone(),
                    type_name: t.type_name.clone(),
                    serialization_format: MESSAGE_ENCODING.into(),
                    offered_qos_profiles: QosProfiles::List(
                        qos::profiles_from_yaml(&t.qos_text).unwrap_or_default(),
                    ),
                    type_description_hash: t.type_hash.clone(),
                },
                message_count: t.count,
            })
            .collect(),
        compression_format: String::new(),
        compression_mode: String::new(),
        relative_file_paths: files.iter().map(|f| f.path.clone()).collect(),
        files: files.to_vec(),
        custom_data: None,
        ros_distro: ROS_DISTRO.into(),
    }
}
