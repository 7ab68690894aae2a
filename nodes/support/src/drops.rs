//! What a node dropped of what it received, per topic: samples that do not
//! deserialize or fail their checks (a warning at most once a second,
//! saying how many lines were held back), and apart from them well-formed
//! samples of an old window or request (stale: transient local redelivers
//! them, so only at debug level) and well-formed samples from a
//! participant that is not the run's (foreign, a warning at most once a
//! second). The totals go out with the node's
//! progress lines.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::RateLimit;

/// The drop counters of one node.
#[derive(Debug)]
pub struct Drops {
    bad: BTreeMap<&'static str, u64>,
    stale: BTreeMap<&'static str, u64>,
    foreign: BTreeMap<&'static str, u64>,
    log: RateLimit,
    foreign_log: RateLimit,
}

impl Default for Drops {
    fn default() -> Self {
        Self {
            bad: BTreeMap::new(),
            stale: BTreeMap::new(),
            foreign: BTreeMap::new(),
            log: RateLimit::new(Duration::from_secs(1)),
            foreign_log: RateLimit::new(Duration::from_secs(1)),
        }
    }
}

impl Drops {
    /// A sample of `topic` dropped as bad (`why`); warned about at most
    /// once a second.
    pub fn bad(&mut self, topic: &'static str, why: &dyn std::fmt::Display) {
        let n = self.bad.entry(topic).or_default();
        *n += 1;
        let n = *n;
        if let Some(held_back) = self.log.allow(Instant::now()) {
            tracing::warn!(topic, dropped = n, held_back, "bad sample dropped: {why}");
        }
    }

    /// A well-formed sample of `topic` for an old window or request `id`,
    /// ignored.
    pub fn stale(&mut self, topic: &'static str, id: u64) {
        *self.stale.entry(topic).or_default() += 1;
        tracing::debug!(topic, id, "sample of an old window or request ignored");
    }

    /// A well-formed sample of `topic` from a participant that is not the
    /// run's (`from`, what it would have had to be); warned about at most
    /// once a second.
    pub fn foreign(&mut self, topic: &'static str, from: &str, expected: &str) {
        let n = self.foreign.entry(topic).or_default();
        *n += 1;
        let n = *n;
        if let Some(held_back) = self.foreign_log.allow(Instant::now()) {
            tracing::warn!(
                topic,
                foreign = n,
                held_back,
                participant = from,
                "sample from a participant that is not the run's {expected} dropped"
            );
        }
    }

    /// Bad and foreign samples over every topic.
    pub fn total(&self) -> u64 {
        self.bad.values().sum::<u64>() + self.foreign_total()
    }

    /// Foreign samples over every topic.
    pub fn foreign_total(&self) -> u64 {
        self.foreign.values().sum()
    }

    /// Foreign samples per topic.
    pub fn foreign_per_topic(&self) -> &BTreeMap<&'static str, u64> {
        &self.foreign
    }

    /// Bad samples per topic.
    pub fn bad_per_topic(&self) -> &BTreeMap<&'static str, u64> {
        &self.bad
    }

    /// Stale samples per topic.
    pub fn stale_per_topic(&self) -> &BTreeMap<&'static str, u64> {
        &self.stale
    }

    /// The bad and foreign counts as they are now, to compare with later
    /// ([`Drops::since`]).
    pub fn snapshot(&self) -> DropCounts {
        DropCounts {
            bad: self.bad.clone(),
            foreign: self.foreign.clone(),
        }
    }

    /// Per topic that gained any since `earlier`, in name order: the bad
    /// and the foreign samples dropped since then.
    pub fn since(&self, earlier: &DropCounts) -> Vec<TopicDrops> {
        let gained = |now: &BTreeMap<&'static str, u64>, then: &BTreeMap<&'static str, u64>, t| {
            now.get(t)
                .copied()
                .unwrap_or(0)
                .saturating_sub(then.get(t).copied().unwrap_or(0))
        };
        let topics: std::collections::BTreeSet<&'static str> = self
            .bad
            .keys()
            .chain(self.foreign.keys())
            .copied()
            .collect();
        topics
            .into_iter()
            .map(|topic| TopicDrops {
                topic,
                bad: gained(&self.bad, &earlier.bad, topic),
                foreign: gained(&self.foreign, &earlier.foreign, topic),
            })
            .filter(|d| d.bad > 0 || d.foreign > 0)
            .collect()
    }
}

/// The bad and foreign counts of a [`Drops`] at one moment.
#[derive(Debug, Clone, Default)]
pub struct DropCounts {
    bad: BTreeMap<&'static str, u64>,
    foreign: BTreeMap<&'static str, u64>,
}

/// What one topic lost over a stretch of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicDrops {
    /// The topic.
    pub topic: &'static str,
    /// Samples that did not deserialize or failed their checks.
    pub bad: u64,
    /// Samples of a participant that is not the run's.
    pub foreign: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_and_stale_samples_are_counted_apart_per_topic() {
        let mut d = Drops::default();
        d.bad("/a", &"x");
        d.bad("/a", &"y");
        d.bad("/b", &"z");
        d.stale("/a", 3);
        assert_eq!(d.total(), 3);
        d.foreign("/a", "0102", "evolution manager");
        assert_eq!(d.total(), 4);
        assert_eq!(d.foreign_total(), 1);
        assert_eq!(d.foreign_per_topic().get("/a"), Some(&1));
        assert_eq!(d.bad_per_topic().get("/a"), Some(&2));
        assert_eq!(d.bad_per_topic().get("/b"), Some(&1));
        assert_eq!(d.stale_per_topic().get("/a"), Some(&1));
        assert_eq!(d.stale_per_topic().get("/b"), None);
    }

    #[test]
    fn drops_since_a_snapshot_are_those_gained_after_it() {
        let mut d = Drops::default();
        d.bad("/a", &"x");
        d.foreign("/b", "0102", "evolution manager");
        let then = d.snapshot();
        assert_eq!(d.since(&then), vec![]);
        d.bad("/a", &"y");
        d.foreign("/a", "0102", "evolution manager");
        d.foreign("/c", "0102", "evolution manager");
        d.stale("/d", 1);
        let t = |topic, bad, foreign| TopicDrops {
            topic,
            bad,
            foreign,
        };
        assert_eq!(d.since(&then), vec![t("/a", 1, 1), t("/c", 0, 1)]);
        assert_eq!(
            d.since(&DropCounts::default()),
            vec![t("/a", 2, 1), t("/b", 0, 1), t("/c", 0, 1)]
        );
    }
}
