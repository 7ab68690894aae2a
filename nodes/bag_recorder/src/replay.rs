//! Replay: republishes a bag's messages on their original topics, with
//! each topic's recorded QoS, at the recorded pace (scaled by `rate`), so
//! any subscriber sees the run again. `/clock` comes from the bag when it
//! was recorded; otherwise replay publishes the bag time on `/clock`, as
//! `ros2 bag play --clock` does.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use msgs::{Clock, Time};
use node_support::RateLimit;
use ros2_client::{MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher};
use tracing::{info, warn};

use crate::types::{self, Message, Visit};

/// How to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The bag folder.
    pub bag: PathBuf,
    /// Speed factor: 2 plays twice as fast.
    pub rate: f64,
    /// Wait this long after creating the publishers (discovery) before the
    /// first message.
    pub delay: Duration,
    /// Then wait at most this long until every replayed topic has a matched
    /// subscriber (zero: do not wait), so that a subscriber started before
    /// the replay misses nothing of its start.
    pub wait_subscribers: Duration,
    /// Only these topics (empty: all).
    pub topics: Vec<String>,
}

/// What a replay did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ReplayReport {
    /// Messages published.
    pub published: u64,
    /// Messages that could not be decoded or sent (logged).
    pub failed: u64,
    /// Topics left out: their type is not one replay knows.
    pub skipped_topics: Vec<String>,
    /// Whether replay published its own `/clock` (the bag had none).
    pub own_clock: bool,
    /// Replayed topics that had no matched subscriber when the replay
    /// began (filled when `wait_subscribers` is set).
    pub unmatched_topics: Vec<String>,
    /// Replayed topics whose reliable subscribers had not acknowledged
    /// every message [`DRAIN_WAIT`] after the last one was sent.
    pub unacknowledged_topics: Vec<String>,
}

/// How long replay waits at its end for reliable subscribers to
/// acknowledge the last messages (a process that exits drops its writers,
/// and with them whatever a subscriber has not acknowledged yet).
pub const DRAIN_WAIT: Duration = Duration::from_secs(10);

trait Republish {
    fn publish(&self, data: &[u8]) -> Result<(), String>;
    /// Matched subscribers (`node`: the publisher's own).
    fn subscribers(&self, node: &Node) -> usize;
    /// Waits at most `max_wait` until every matched reliable subscriber
    /// has acknowledged all that was published; false on timeout.
    fn drain(&self, max_wait: Duration) -> bool;
}

struct Typed<M: Message>(Publisher<M>);

impl<M: Message> Republish for Typed<M> {
    fn publish(&self, data: &[u8]) -> Result<(), String> {
        let msg = types::decode::<M>(data)?;
        self.0.publish(msg).map_err(|e| format!("{e:?}"))
    }

    fn subscribers(&self, node: &Node) -> usize {
        self.0.get_subscription_count(node)
    }

    fn drain(&self, max_wait: Duration) -> bool {
        self.0.wait_for_acknowledgments(max_wait).unwrap_or(false)
    }
}

struct MakePublisher<'a> {
    node: &'a mut Node,
    topic: &'a bag::BagTopic,
}

impl Visit for MakePublisher<'_> {
    type Out = anyhow::Result<Box<dyn Republish>>;
    fn visit<M: Message>(self) -> Self::Out {
        let name = Name::parse(&self.topic.name)
            .map_err(|e| anyhow::anyhow!("topic name {}: {e:?}", self.topic.name))?;
        let (pkg, ty) = self
            .topic
            .type_name
            .split_once("/msg/")
            .with_context(|| format!("type {}", self.topic.type_name))?;
        let qos = types::ros_qos(self.topic.offered_qos.first());
        let topic = self
            .node
            .create_topic(&name, MessageTypeName::new(pkg, ty), &qos)
            .map_err(|e| anyhow::anyhow!("topic {}: {e:?}", self.topic.name))?;
        let publisher = self
            .node
            .create_publisher::<M>(&topic, Some(qos))
            .map_err(|e| anyhow::anyhow!("publisher {}: {e:?}", self.topic.name))?;
        Ok(Box::new(Typed(publisher)))
    }
}

/// Replays the bag until its end or until `stop` is set.
pub fn replay(
    options: &ReplayOptions,
    context: &ros2_client::Context,
    stop: &AtomicBool,
) -> anyhow::Result<ReplayReport> {
    anyhow::ensure!(
        options.rate.is_finite() && options.rate > 0.0,
        "--rate must be a positive number, not {}",
        options.rate
    );
    let bag = bag::Bag::open(&options.bag)?;
    for t in &options.topics {
        anyhow::ensure!(
            bag.topic(t).is_some(),
            "topic {t} is not in the bag; it has: {}",
            bag.topics()
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let mut node = context
        .new_node(
            NodeName::new("/", "bag_replay").context("node name")?,
            NodeOptions::new().enable_rosout(true),
        )
        .map_err(|e| anyhow::anyhow!("creating node /bag_replay: {e:?}"))?;
    let _spinner = node_support::node::spin(&mut node)?;
    let mut report = ReplayReport::default();
    let mut publishers: Vec<Option<Box<dyn Republish>>> = Vec::new();
    for topic in bag.topics() {
        let wanted = options.topics.is_empty() || options.topics.contains(&topic.name);
        let publisher = if wanted {
            match types::dispatch(
                &topic.type_name,
                MakePublisher {
                    node: &mut node,
                    topic,
                },
            ) {
                Some(p) => Some(p?),
                None => {
                    warn!(topic = %topic.name, r#type = %topic.type_name, "type not known to replay: topic left out");
                    report.skipped_topics.push(topic.name.clone());
                    None
                }
            }
        } else {
            None
        };
        publishers.push(publisher);
    }
    let clock_name = msgs::topics::clock().ros_name();
    let own_clock: Option<Publisher<Clock>> = if bag.topic(&clock_name).is_none() {
        report.own_clock = true;
        Some(node_support::node::publisher(
            &mut node,
            &msgs::topics::clock(),
            &msgs::topics::stream_qos(),
        )?)
    } else {
        None
    };
    info!(
        bag = %options.bag.display(),
        messages = bag.metadata().message_count,
        rate = options.rate,
        "replaying"
    );
    std::thread::sleep(options.delay);
    if !options.wait_subscribers.is_zero() {
        let deadline = Instant::now() + options.wait_subscribers;
        loop {
            let unmatched: Vec<String> = publishers
                .iter()
                .zip(bag.topics())
                .filter_map(|(p, t)| p.as_ref().map(|p| (p, t)))
                .filter(|(p, _)| p.subscribers(&node) == 0)
                .map(|(_, t)| t.name.clone())
                .collect();
            if unmatched.is_empty() || Instant::now() >= deadline || stop.load(Ordering::SeqCst) {
                if !unmatched.is_empty() {
                    warn!(topics = ?unmatched, "replaying without subscribers on these topics");
                }
                report.unmatched_topics = unmatched;
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    let started = Instant::now();
    let mut first: Option<u64> = None;
    let mut last_clock = 0u64;
    let mut errors = RateLimit::new(Duration::from_secs(1));
    for m in bag.messages() {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let m = m?;
        let Some(publisher) = &publishers[m.topic] else {
            continue;
        };
        let t0 = *first.get_or_insert(m.log_time);
        let due =
            Duration::from_nanos((m.log_time.saturating_sub(t0) as f64 / options.rate) as u64);
        // Sleep in short slices so a signal stops a long gap promptly.
        loop {
            let elapsed = started.elapsed();
            if due <= elapsed || stop.load(Ordering::SeqCst) {
                break;
            }
            std::thread::sleep((due - elapsed).min(Duration::from_millis(50)));
        }
        if stop.load(Ordering::SeqCst) {
            break;
        }
        if let Some(clock) = &own_clock
            && (last_clock == 0 || m.log_time >= last_clock + 10_000_000)
        {
            last_clock = m.log_time;
            let _ = clock.publish(Clock {
                clock: Time::from_nanos(m.log_time),
            });
        }
        match publisher.publish(&m.data) {
            Ok(()) => report.published += 1,
            Err(e) => {
                report.failed += 1;
                if let Some(held) = errors.allow(Instant::now()) {
                    warn!(topic = %bag.topics()[m.topic].name, error = %e, held_back = held, "message not replayed");
                }
            }
        }
    }
    let deadline = Instant::now() + DRAIN_WAIT;
    let stopped = stop.load(Ordering::SeqCst);
    for (p, t) in publishers.iter().zip(bag.topics()).filter(|_| !stopped) {
        if let Some(p) = p
            && !p.drain(deadline.saturating_duration_since(Instant::now()))
        {
            report.unacknowledged_topics.push(t.name.clone());
        }
    }
    if !report.unacknowledged_topics.is_empty() {
        warn!(topics = ?report.unacknowledged_topics, "subscribers did not acknowledge the last messages of these topics");
    }
    info!(
        published = report.published,
        failed = report.failed,
        "replay done"
    );
    Ok(report)
}
