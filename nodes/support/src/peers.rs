//! Who a node takes a run's messages from. Every topic is open to any
//! participant on the domain, so a node takes the protocol's messages only
//! from the participant that is the run's manager (or physics node): the
//! one that publishes the topic only that kind of node publishes (the
//! topic [`crate::refuse_a_second`] watches), learned from DDS discovery
//! when its first message comes and kept while that participant is
//! discovered. A node of the kind creates that topic's writer before any
//! other, and discovery announces a participant's writers in order, so its
//! first message never comes before its kind is known. Samples of anyone
//! else are dropped and counted as foreign.
//!
//! This keeps a run's records to its config and seed against every other
//! user of the domain that does not imitate the run's nodes: another
//! run's node, a stray tool, a bag played back. A participant that copies
//! a node's whole set of topics is what ROS 2 security is for.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use msgs::topics::TopicSpec;
use ros2_client::dds::rustdds::RTPSEntity as _;
use ros2_client::{Context, Gid};

use crate::dds_topic_name;

/// How long a participant refused stays refused without looking at
/// discovery again (a flood of foreign samples costs a map lookup each).
const REFUSED_FOR: Duration = Duration::from_secs(1);
/// At most this many refused participants are remembered.
const REFUSED_MAX: usize = 256;

/// What [`RunPeer::admit`] made of a sample's writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Admit {
    /// The run's peer, as before.
    Known,
    /// The run's peer, first heard of now (the first, or the one after a
    /// peer that left): what is kept of the old one's ids starts over.
    New,
    /// Nobody on the domain publishes the kind's topic (yet: discovery can
    /// bring a participant's samples before its writer of that topic, and
    /// a bag played back has no such writer at all): there is no run's
    /// peer to tell apart, so the sample is taken, and nobody is pinned or
    /// refused.
    Unclaimed,
    /// Anyone else: drop the sample.
    Foreign,
}

impl Admit {
    /// The sample is the run's.
    pub fn admitted(self) -> bool {
        self != Admit::Foreign
    }
}

/// A DDS participant: the GUID prefix its entities share.
pub type Participant = [u8; 12];

/// The participant of a sample's writer (a GID is the writer's GUID: its
/// participant's prefix, then the entity id).
pub fn participant_of(writer: Gid) -> Participant {
    let mut p = [0u8; 12];
    p.copy_from_slice(&writer.as_bytes()[..12]);
    p
}

/// The participant of this process's own endpoints.
pub fn own_participant(context: &Context) -> Participant {
    participant_of(Gid::from(context.domain_participant().guid()))
}

/// Whether participant `p` has a reader of the DDS topic `topic` (what
/// discovery says).
pub fn reads(context: &Context, p: &Participant, topic: &str) -> bool {
    context
        .domain_participant()
        .discovered_readers()
        .iter()
        .any(|r| {
            participant_of(Gid::from(r.reader_proxy.remote_reader_guid)) == *p
                && r.subscription_topic_data.topic_name == topic
        })
}

/// A participant as the hex digits of its prefix (as DDS tools show it).
pub fn hex(p: &Participant) -> String {
    p.iter().map(|b| format!("{b:02x}")).collect()
}

/// The one participant a node takes a kind's messages from.
#[derive(Debug)]
pub struct RunPeer {
    kind: &'static str,
    kind_topic: String,
    pinned: Option<Participant>,
    refused: HashMap<Participant, Instant>,
}

impl RunPeer {
    /// The run's `kind` (for the log: "evolution manager"), the one
    /// participant publishing `kind_topic`.
    pub fn new(kind: &'static str, kind_topic: &TopicSpec) -> Self {
        Self {
            kind,
            kind_topic: dds_topic_name(kind_topic),
            pinned: None,
            refused: HashMap::new(),
        }
    }

    /// The participant taken as the run's peer, if one was.
    pub fn pinned(&self) -> Option<Participant> {
        self.pinned
    }

    /// Whether a sample written by `writer` is the run's, looking at what
    /// `context` discovered when the writer is not the known peer.
    pub fn admit(&mut self, context: &Context, writer: Gid) -> Admit {
        let who = participant_of(writer);
        if self.pinned == Some(who) {
            return Admit::Known;
        }
        let now = Instant::now();
        if self
            .refused
            .get(&who)
            .is_some_and(|&t| now.duration_since(t) < REFUSED_FOR)
        {
            return Admit::Foreign;
        }
        let writers = context.domain_participant().discovered_writers();
        let kind_topic = self.kind_topic.clone();
        let claimed = writers
            .iter()
            .any(|w| w.publication_topic_data.topic_name == kind_topic);
        let publishes = |p: Participant| {
            writers.iter().any(|w| {
                participant_of(Gid::from(w.writer_proxy.remote_writer_guid)) == p
                    && w.publication_topic_data.topic_name == kind_topic
            })
        };
        let verdict = self.decide(who, claimed, publishes);
        if verdict == Admit::Foreign {
            if self.refused.len() >= REFUSED_MAX {
                self.refused.clear();
            }
            self.refused.insert(who, now);
        }
        verdict
    }

    /// The rule, given who publishes the kind's topic: the writer's
    /// participant is the run's peer when it publishes it and no other
    /// participant that still does was taken before.
    /// `claimed`: some participant publishes it at all.
    fn decide(
        &mut self,
        who: Participant,
        claimed: bool,
        publishes: impl Fn(Participant) -> bool,
    ) -> Admit {
        if self.pinned == Some(who) {
            return Admit::Known;
        }
        if !claimed {
            return Admit::Unclaimed;
        }
        if !publishes(who) || self.pinned.is_some_and(&publishes) {
            return Admit::Foreign;
        }
        if let Some(old) = self.pinned {
            tracing::info!(
                old = %hex(&old),
                new = %hex(&who),
                "the run's {} left; taking the new one",
                self.kind
            );
        } else {
            tracing::info!(participant = %hex(&who), "the run's {} found", self.kind);
        }
        self.pinned = Some(who);
        self.refused.remove(&who);
        Admit::New
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prefix(b: u8) -> Participant {
        participant_of(Gid::from([b; 16]))
    }

    #[test]
    fn the_first_publisher_of_the_kind_is_taken_and_kept_while_it_is_discovered() {
        let mut peer = RunPeer::new("evolution manager", &msgs::topics::roster());
        let (manager, forger, stranger) = (prefix(1), prefix(2), prefix(3));
        let both = |p: Participant| p == manager || p == forger;
        assert_eq!(peer.decide(stranger, true, both), Admit::Foreign);
        assert_eq!(peer.pinned(), None);
        assert_eq!(peer.decide(manager, true, both), Admit::New);
        assert_eq!(peer.decide(manager, true, both), Admit::Known);
        // A second publisher of the kind's topic, while the first is there.
        assert_eq!(peer.decide(forger, true, both), Admit::Foreign);
        assert_eq!(peer.decide(stranger, true, both), Admit::Foreign);
        assert_eq!(peer.pinned(), Some(manager));
        // The first one left: the next publisher is the run's new peer.
        let forger_only = |p: Participant| p == forger;
        assert_eq!(peer.decide(stranger, true, forger_only), Admit::Foreign);
        assert_eq!(peer.decide(forger, true, forger_only), Admit::New);
        assert_eq!(peer.decide(manager, true, both), Admit::Foreign);
    }

    #[test]
    fn while_nobody_publishes_the_kind_every_sample_is_taken_and_nobody_pinned() {
        // The manager's first samples can come before discovery brings its
        // roster writer (or a bag played back has none): taken, and the
        // manager is pinned once its writer is known.
        let mut peer = RunPeer::new("evolution manager", &msgs::topics::roster());
        let (manager, stranger) = (prefix(1), prefix(3));
        let nobody = |_: Participant| false;
        assert_eq!(peer.decide(manager, false, nobody), Admit::Unclaimed);
        assert_eq!(peer.decide(stranger, false, nobody), Admit::Unclaimed);
        assert!(Admit::Unclaimed.admitted());
        assert_eq!(peer.pinned(), None);
        let manager_only = |p: Participant| p == manager;
        assert_eq!(peer.decide(manager, true, manager_only), Admit::New);
        assert_eq!(peer.decide(stranger, true, manager_only), Admit::Foreign);
    }

    #[test]
    fn a_writer_is_known_by_its_participant() {
        let a = Gid::from([7u8; 16]);
        let mut b = [7u8; 16];
        b[15] = 9; // another entity of the same participant
        assert_eq!(participant_of(a), participant_of(Gid::from(b)));
        let mut c = [7u8; 16];
        c[0] = 8;
        assert_ne!(participant_of(a), participant_of(Gid::from(c)));
    }
}
