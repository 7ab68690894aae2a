//! The end of the run, for a node on a host without the manager
//! (`--until-run-end`): the run's manager publishes its outcome in the
//! last `/evolution/generation` sample; a node that sees it stops. A
//! manager that vanishes without one (killed, its host lost) ends the node
//! too, with an error, once discovery has forgotten it.

use std::time::{Duration, Instant};

use msgs::{GenerationStatsMsg, topics};
use ros2_client::{Context, Gid, Node, Subscription};

use crate::peers::{Admit, Participant, RunPeer, participant_of};

/// How long a node stays after it saw the outcome, so that its
/// acknowledgement reaches the manager.
const ACK_LINGER: Duration = Duration::from_millis(400);

/// How often discovery is asked whether the manager is still there.
const GONE_CHECK: Duration = Duration::from_secs(1);

/// How the run ended, as seen from here.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Ended {
    /// The manager published the outcome (`completed`, `extinct`,
    /// `exploded`).
    Outcome(String),
    /// The manager this node heard from is no longer discovered and
    /// published no outcome.
    ManagerGone,
}

/// Reads `/evolution/generation` from the run's manager.
pub struct RunEnd {
    generation: Subscription<GenerationStatsMsg>,
    manager: RunPeer,
    /// The DDS name of `/evolution/roster`, which only a manager publishes.
    roster: String,
    /// The manager seen in discovery (the one participant publishing
    /// rosters), before or without a sample of its.
    seen: Option<Participant>,
    checked: Instant,
}

impl RunEnd {
    /// Subscribe on `node`.
    pub fn new(node: &mut Node) -> anyhow::Result<Self> {
        Ok(Self {
            generation: crate::node::subscription(
                node,
                &topics::generation(),
                &topics::evolution_qos(),
            )?,
            manager: RunPeer::new("evolution manager", &topics::roster()),
            roster: crate::dds_topic_name(&topics::roster()),
            seen: None,
            checked: Instant::now(),
        })
    }

    /// Whether the run ended: its manager published the outcome, or the
    /// manager it heard from is gone. Samples of any other participant,
    /// and samples that do not deserialize, are skipped.
    pub fn ended(&mut self, context: &Context) -> Option<Ended> {
        // Bounded: a flood cannot hold the caller's loop here.
        for _ in 0..256 {
            match self.generation.take() {
                Ok(Some((g, info))) => {
                    let ours = matches!(
                        self.manager.admit(context, info.publisher_gid()),
                        Admit::Known | Admit::New
                    );
                    if ours && !g.outcome.is_empty() {
                        // The manager waits for every reader's
                        // acknowledgement of its last sample, which goes
                        // out with the writer's next heartbeat (every
                        // 100 ms): stay that long before stopping.
                        std::thread::sleep(ACK_LINGER);
                        return Some(Ended::Outcome(g.outcome));
                    }
                }
                Ok(None) => break,
                Err(e) => tracing::debug!(error = %e, "a bad /evolution/generation sample"),
            }
        }
        if self.checked.elapsed() < GONE_CHECK {
            return None;
        }
        self.checked = Instant::now();
        let writers = context.domain_participant().discovered_writers();
        let managers: Vec<Participant> = writers
            .iter()
            .filter(|w| w.publication_topic_data.topic_name == self.roster)
            .map(|w| participant_of(Gid::from(w.writer_proxy.remote_writer_guid)))
            .collect();
        // The manager: the one whose samples came, else the one publisher
        // of rosters discovery knows.
        let manager = match (self.manager.pinned(), self.seen, managers.as_slice()) {
            (Some(m), _, _) => m,
            (None, Some(m), _) => m,
            (None, None, [only]) => {
                self.seen = Some(*only);
                return None;
            }
            (None, None, _) => return None,
        };
        let there = managers.contains(&manager);
        (!there).then_some(Ended::ManagerGone)
    }
}
