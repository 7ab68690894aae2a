//! The recorder: subscribes to the chosen topics and writes every message
//! it receives, in arrival order, into a rosbag2 bag ([`bag::BagWriter`]).
//!
//! One DDS subscription per topic, each drained by a task of a
//! single-threaded runtime into one channel; the writer takes from that
//! channel. The open chunk is closed (and `metadata.yaml` rewritten) every
//! `flush_every`, so a kill loses at most that much. With robots `all`,
//! each roster that names more slots than are recorded adds their topics.

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context;
use bag::{BagWriter, TopicHandle, TopicSpec};
use futures::StreamExt;
use msgs::catalog::{self, Entry};
use msgs::{GenerationStatsMsg, Roster};
use node_support::RateLimit;
use ros2_client::{Node, NodeName, NodeOptions, ParameterValue};
use tokio::sync::mpsc;
use tracing::{info, warn};

use crate::types::{self, Message, Visit};

pub use msgs::Robots;

/// What to record and how.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// The bag folder (must not exist or be empty).
    pub out: PathBuf,
    /// Global and explicit per-robot topics, by ROS name; empty: every
    /// global topic of [`catalog::global_topics`].
    pub topics: Vec<String>,
    /// Whose per-robot topics.
    pub robots: Robots,
    /// Which per-robot topics (of [`catalog::ROBOT_TOPICS`]).
    pub robot_topics: Vec<String>,
    /// Bag options (compression, chunk size).
    pub bag: bag::WriterOptions,
    /// How often the open chunk is closed.
    pub flush_every: Duration,
    /// Stop after this long (None: until `stop`).
    pub duration: Option<Duration>,
    /// Stop once the run ended: right after storing the
    /// `/evolution/generation` sample that carries the run's outcome (the
    /// manager's last publication), with what arrived before it.
    pub until_outcome: bool,
    /// The recorder binary's build: with it, the bag's `custom_data` holds
    /// [`RECORDER_KEY`] (this recorder's provenance) and, once the run's
    /// config is stored, [`RUN_KEY`] (the run's).
    pub build: Option<record::BuildInfo>,
}

/// The `custom_data` key of the recorder's own provenance: JSON of its
/// [`record::Process`] (program, version, commit, dirty, host, command
/// line, start and end).
pub const RECORDER_KEY: &str = "spatial_ee.recorder";
/// The `custom_data` key of the recorded run's provenance: JSON of the
/// sessions of the run's `config.yaml` header, from `/evolution/config`.
pub const RUN_KEY: &str = "spatial_ee.run";

/// The run's provenance in a `/evolution/config` sample (CDR of a
/// `std_msgs/String` holding the run's `config.yaml`), as JSON; `None`
/// without a header that parses.
fn run_provenance(data: &[u8]) -> Option<String> {
    let config = types::decode::<msgs::StringMsg>(data).ok()?;
    let provenance = record::split_header(&config.data).provenance?.ok()?;
    serde_json::to_string(&provenance).ok()
}

impl RecordOptions {
    /// Checks names against the catalog: every error names the bad value
    /// and what is allowed.
    pub fn check(&self) -> anyhow::Result<()> {
        for t in &self.topics {
            anyhow::ensure!(
                catalog::lookup(t).is_some(),
                "topic {t:?} is not a topic of the ecosystem; allowed: {}",
                catalog::known_names()
            );
        }
        let generation = msgs::topics::generation().ros_name();
        anyhow::ensure!(
            !self.until_outcome || self.topics.is_empty() || self.topics.contains(&generation),
            "--until-outcome reads the run's outcome on {generation}: record it too (add it to --topics)"
        );
        for k in &self.robot_topics {
            anyhow::ensure!(
                catalog::ROBOT_TOPICS.contains(&k.as_str()),
                "robot topic {k:?} is not known; allowed: {}",
                catalog::ROBOT_TOPICS.join(", ")
            );
        }
        anyhow::ensure!(
            !self.flush_every.is_zero(),
            "flush interval must be positive"
        );
        Ok(())
    }
}

/// What a recording stored.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// The bag's metadata at the end.
    pub metadata: bag::Metadata,
    /// Messages that arrived but could not be decoded (dropped, logged).
    pub malformed: u64,
    /// Size of the storage file, bytes.
    pub bytes: u64,
}

/// A received message on its way to the writer.
struct Sample {
    topic: TopicHandle,
    publish_ns: u64,
    data: Vec<u8>,
}

enum Event {
    Sample(Sample),
    /// The run's outcome, from the `/evolution/generation` sample just
    /// sent (non-empty: the run ended).
    Outcome(String),
    /// A roster (for robots `all`), already decoded.
    Roster(usize),
    Malformed(String, String),
    /// A sample of a topic only the run's manager publishes, from another
    /// participant (the hex of its prefix): not recorded.
    Foreign(&'static str, String),
}

/// The run's manager, the participant publishing `/evolution/roster`
/// (msgs/README.md, "Who may publish what"): what only a manager
/// publishes is recorded from it alone, so another participant's forged
/// roster or outcome neither lands in the bag nor ends the recording.
/// While nobody on the domain publishes rosters (a replay of some topics
/// of a bag, say) there is no manager to tell apart, and every writer is
/// recorded.
struct FromManager {
    context: ros2_client::Context,
    peer: std::cell::RefCell<node_support::RunPeer>,
}

impl FromManager {
    /// Whether a sample by `writer` is the run's manager's.
    fn admits(&self, writer: ros2_client::Gid) -> bool {
        let mut peer = self.peer.borrow_mut();
        peer.admit(&self.context, writer).admitted()
    }
}

/// The topics only the run's manager publishes.
const MANAGER_TOPICS: [&str; 7] = [
    "/evolution/roster",
    "/evolution/window_start",
    "/evolution/eval_request",
    "/evolution/genomes",
    "/evolution/matings",
    "/evolution/generation",
    "/evolution/config",
];

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The QoS the recorder subscribes with: reliable, the publisher's
/// durability (transient local brings a late recorder the history), and a
/// deep reader history so a burst is not overwritten before it is taken.
fn reader_qos(offered: &ros2_client::QosProfile) -> ros2_client::QosProfile {
    let mut q = offered.clone();
    q.history = ros2_client::qos::History::KeepLast { depth: 4096 };
    q
}

/// Creates the subscription of one topic and a task draining it.
struct Tap<'a> {
    node: &'a mut Node,
    entry: &'a Entry,
    topic: Option<TopicHandle>,
    watch_roster: bool,
    tx: mpsc::UnboundedSender<Event>,
    manager: std::rc::Rc<FromManager>,
}

impl Visit for Tap<'_> {
    type Out = anyhow::Result<()>;
    fn visit<M: Message>(self) -> Self::Out {
        let name = self.entry.spec.ros_name();
        let sub = node_support::node::subscription::<M>(
            self.node,
            &self.entry.spec,
            &reader_qos(&self.entry.qos),
        )?;
        let (topic, watch, tx, manager) = (self.topic, self.watch_roster, self.tx, self.manager);
        let manager_topic = MANAGER_TOPICS.iter().copied().find(|t| *t == name);
        let generation_topic = msgs::topics::generation().ros_name();
        tokio::task::spawn_local(async move {
            let stream = sub.async_stream();
            futures::pin_mut!(stream);
            while let Some(r) = stream.next().await {
                let event = match r.map(|(msg, info)| (types::encode(&msg), info)) {
                    Ok((_, info))
                        if manager_topic.is_some() && !manager.admits(info.publisher_gid()) =>
                    {
                        let who = node_support::peers::participant_of(info.publisher_gid());
                        Event::Foreign(
                            manager_topic.unwrap_or_default(),
                            node_support::peers::hex(&who),
                        )
                    }
                    Ok((Ok(data), info)) => {
                        if watch
                            && let Ok(roster) = types::decode::<Roster>(&data)
                            && tx.send(Event::Roster(roster.ids.len())).is_err()
                        {
                            return;
                        }
                        let Some(topic) = topic else { continue };
                        let outcome = (name == generation_topic)
                            .then(|| types::decode::<GenerationStatsMsg>(&data).ok())
                            .flatten()
                            .map(|g| g.outcome)
                            .filter(|o| !o.is_empty());
                        let sample = Event::Sample(Sample {
                            topic,
                            publish_ns: info
                                .source_timestamp()
                                .map_or(0, |t| t.to_nanos().max(0) as u64),
                            data,
                        });
                        match outcome {
                            Some(o) => {
                                if tx.send(sample).is_err() {
                                    return;
                                }
                                Event::Outcome(o)
                            }
                            None => sample,
                        }
                    }
                    Ok((Err(e), _)) => Event::Malformed(name.clone(), e),
                    Err(e) => Event::Malformed(name.clone(), format!("{e:?}")),
                };
                if tx.send(event).is_err() {
                    return;
                }
            }
        });
        Ok(())
    }
}

fn node_options(o: &RecordOptions) -> NodeOptions {
    node_support::read_only_options(
        vec![
            (
                "out",
                ParameterValue::String(o.out.display().to_string()),
                "the bag folder being written",
            ),
            (
                "robots",
                ParameterValue::String(o.robots.to_string()),
                "the slots whose robot topics are recorded: all, none or a list",
            ),
            (
                "robot_topics",
                ParameterValue::StringArray(o.robot_topics.clone()),
                "the per-robot topics recorded for each of those slots",
            ),
            (
                "topics",
                ParameterValue::StringArray(o.topics.clone()),
                "the other topics recorded",
            ),
            (
                "compression",
                ParameterValue::String(
                    match o.bag.compression {
                        bag::Compression::None => "none",
                        bag::Compression::Zstd => "zstd",
                    }
                    .into(),
                ),
                "MCAP chunk compression: none or zstd",
            ),
            (
                "flush_every_s",
                ParameterValue::Double(o.flush_every.as_secs_f64()),
                "how often the bag is flushed to disk, s",
            ),
        ],
        "the recorder reads it once at start; restart it to change it",
        &crate::cli::ROS_ARGS,
    )
}

struct Recorder<'a> {
    node: &'a mut Node,
    manager: std::rc::Rc<FromManager>,
    writer: BagWriter,
    tx: mpsc::UnboundedSender<Event>,
    recorded: BTreeSet<String>,
    robot_slots: usize,
    options: &'a RecordOptions,
    /// The handle of `/evolution/config`, when it is recorded.
    config_topic: Option<TopicHandle>,
}

impl Recorder<'_> {
    fn add(&mut self, entry: &Entry, watch_roster: bool) -> anyhow::Result<()> {
        let name = entry.spec.ros_name();
        if !self.recorded.insert(name.clone()) {
            return Ok(());
        }
        let ros_type = entry.spec.ros_type();
        let definition = msgs::definitions::schema(&ros_type)
            .with_context(|| format!("no message definition for {ros_type}"))?;
        let topic = self.writer.add_topic(&TopicSpec {
            // The name the samples travel under: after the node's remaps.
            name: node_support::ros_args::topic(&name),
            type_name: ros_type.clone(),
            definition,
            offered_qos: vec![types::bag_qos(&entry.qos)],
            type_hash: msgs::type_hash(&ros_type).unwrap_or_default(),
        })?;
        if name == msgs::topics::run_config().ros_name() {
            self.config_topic = Some(topic);
        }
        let tap = Tap {
            node: self.node,
            entry,
            topic: Some(topic),
            watch_roster,
            tx: self.tx.clone(),
            manager: self.manager.clone(),
        };
        types::dispatch(&ros_type, tap).with_context(|| format!("{ros_type} is not handled"))??;
        Ok(())
    }

    fn add_robots(&mut self, slots: impl IntoIterator<Item = usize>) -> anyhow::Result<()> {
        for k in slots {
            for kind in &self.options.robot_topics {
                if let Some(e) = catalog::robot_topic(k, kind) {
                    self.add(&e, false)?;
                }
            }
        }
        Ok(())
    }
}

/// Records until `stop` is set (or the duration passes); returns what was
/// stored. Every DDS endpoint is created in `context`.
pub fn record(
    options: &RecordOptions,
    context: &ros2_client::Context,
    stop: &AtomicBool,
) -> anyhow::Result<RecordReport> {
    options.check()?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the recorder runtime")?;
    let local = tokio::task::LocalSet::new();
    local.block_on(&runtime, record_async(options, context, stop))
}

async fn record_async(
    options: &RecordOptions,
    context: &ros2_client::Context,
    stop: &AtomicBool,
) -> anyhow::Result<RecordReport> {
    let mut node = context
        .new_node(
            {
                let (ns, name) = node_support::ros_args::node_name("bag_recorder");
                NodeName::new(&ns, &name).context("node name")?
            },
            node_options(options),
        )
        .map_err(|e| anyhow::anyhow!("creating node /bag_recorder: {e:?}"))?;
    let _spinner = node_support::node::spin(&mut node)?;
    let mut writer = BagWriter::create(&options.out, options.bag)
        .with_context(|| format!("creating the bag {}", options.out.display()))?;
    let mut provenance = options.build.as_ref().map(record::Process::begin);
    if let Some(p) = &provenance {
        writer.set_custom_data(RECORDER_KEY, serde_json::to_string(p)?);
    }
    let (tx, mut rx) = mpsc::unbounded_channel::<Event>();
    let globals: Vec<Entry> = if options.topics.is_empty() {
        catalog::global_topics()
    } else {
        options
            .topics
            .iter()
            .filter_map(|t| catalog::lookup(t))
            .collect()
    };
    let mut rec = Recorder {
        node: &mut node,
        manager: std::rc::Rc::new(FromManager {
            context: context.clone(),
            peer: std::cell::RefCell::new(node_support::RunPeer::new(
                "evolution manager",
                &msgs::topics::roster(),
            )),
        }),
        writer,
        tx: tx.clone(),
        recorded: BTreeSet::new(),
        robot_slots: 0,
        options,
        config_topic: None,
    };
    let roster_name = msgs::topics::roster().ros_name();
    let watch = options.robots == Robots::All;
    for e in &globals {
        rec.add(e, watch && e.spec.ros_name() == roster_name)?;
    }
    if watch && !rec.recorded.contains(&roster_name) {
        // Rosters only tell which slots exist; they are not recorded.
        let entry = catalog::lookup(&roster_name).context("roster topic")?;
        types::dispatch(
            &entry.spec.ros_type(),
            Tap {
                node: rec.node,
                entry: &entry,
                topic: None,
                watch_roster: true,
                tx: tx.clone(),
                manager: rec.manager.clone(),
            },
        )
        .context("roster type")??;
    }
    if let Robots::Slots(slots) = &options.robots {
        rec.add_robots(slots.iter().copied())?;
    }
    drop(tx);
    info!(
        bag = %options.out.display(),
        topics = rec.recorded.len(),
        robots = %options.robots,
        "recording"
    );
    let started = Instant::now();
    let mut malformed = 0u64;
    let mut malformed_log = RateLimit::new(Duration::from_secs(1));
    let mut foreign = node_support::Drops::default();
    let mut last_log_time = 0u64;
    let mut flush = tokio::time::interval(options.flush_every);
    flush.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut poll_stop = tokio::time::interval(Duration::from_millis(50));
    let mut ended: Option<String> = None;
    let mut handle = |rec: &mut Recorder<'_>,
                      event: Event,
                      malformed: &mut u64,
                      ended: &mut Option<String>|
     -> anyhow::Result<()> {
        match event {
            Event::Outcome(o) => *ended = Some(o),
            Event::Sample(s) => {
                // Log times never go back, so storage order is time order.
                last_log_time = last_log_time.max(now_ns());
                rec.writer
                    .write(s.topic, last_log_time, s.publish_ns, &s.data)?;
                if options.build.is_some()
                    && rec.config_topic == Some(s.topic)
                    && let Some(run) = run_provenance(&s.data)
                {
                    rec.writer.set_custom_data(RUN_KEY, run);
                }
            }
            Event::Roster(n) => {
                if n > rec.robot_slots {
                    let from = rec.robot_slots;
                    rec.robot_slots = n;
                    rec.add_robots(from..n)?;
                    info!(slots = n, "recording the topics of new robot slots");
                }
            }
            Event::Foreign(topic, who) => foreign.foreign(topic, &who, "evolution manager"),
            Event::Malformed(topic, error) => {
                *malformed += 1;
                if let Some(held) = malformed_log.allow(Instant::now()) {
                    warn!(%topic, %error, held_back = held, "dropped a message that does not decode");
                }
            }
        }
        Ok(())
    };
    loop {
        tokio::select! {
            event = rx.recv() => match event {
                Some(event) => {
                    handle(&mut rec, event, &mut malformed, &mut ended)?;
                    if options.until_outcome && ended.is_some() {
                        break;
                    }
                }
                None => break,
            },
            _ = flush.tick() => rec.writer.flush()?,
            _ = poll_stop.tick() => {
                let over = options.duration.is_some_and(|d| started.elapsed() >= d);
                if stop.load(Ordering::SeqCst) || over {
                    break;
                }
            }
        }
    }
    // What has arrived already is stored too.
    while let Ok(event) = rx.try_recv() {
        handle(&mut rec, event, &mut malformed, &mut ended)?;
    }
    if let Some(outcome) = &ended
        && options.until_outcome
    {
        info!(%outcome, "the run ended: finishing the bag");
    }
    if let Some(p) = &mut provenance {
        p.end();
        rec.writer
            .set_custom_data(RECORDER_KEY, serde_json::to_string(p)?);
    }
    let path = rec.writer.storage_path().to_path_buf();
    let metadata = rec.writer.finish()?;
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    info!(
        messages = metadata.message_count,
        bytes,
        malformed,
        foreign = foreign.foreign_total(),
        "bag finished"
    );
    Ok(RecordReport {
        metadata,
        malformed,
        bytes,
    })
}
