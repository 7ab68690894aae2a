//! Who may command a slot in a lockstep run (not in the demo, where any
//! writer drives): a slot hosted by a controller process takes its
//! commands, on `/lockstep/commands` and on its own `joint_commands`, only
//! from the participant hosting the node `/controller_<k>` (what
//! `ros_discovery_info` says, `ros2 node list` shows), or from a
//! controller process (or a participant that has said nothing of its
//! nodes yet) that reads the slot's states (DDS discovery); an external slot
//! from the first participant whose command for it was taken, until that
//! one leaves the domain. Anyone else's commands are refused, counted and
//! logged at most once a second.

use std::time::{Duration, Instant};

use node_support::peers::{Participant, hex, participant_of};
use node_support::{NodeGraph, RateLimit};
use ros2_client::{Context, Gid, Node};
use tracing::{info, warn};

/// The command writers of the slots.
pub(super) struct SlotOwners {
    context: Context,
    graph: NodeGraph,
    /// Each slot's writer taken last (hosted slots: checked against the
    /// graph whenever another one writes; external slots: bound).
    owner: Vec<Option<Participant>>,
    log: RateLimit,
}

impl SlotOwners {
    pub(super) fn new(context: &Context, node: &mut Node) -> anyhow::Result<Self> {
        Ok(Self {
            context: context.clone(),
            graph: NodeGraph::new(context, node)?,
            owner: Vec::new(),
            log: RateLimit::new(Duration::from_secs(1)),
        })
    }

    /// Whether `writer` may command slot `k` (`external`: one of the
    /// config's external slots).
    pub(super) fn may_command(&mut self, k: usize, external: bool, writer: Gid) -> bool {
        let who = participant_of(writer);
        if self.owner.get(k).copied().flatten() == Some(who) {
            return true;
        }
        if self.owner.len() <= k {
            self.owner.resize(k + 1, None);
        }
        let allowed = if external {
            self.owner[k].is_none_or(|old| !self.discovered(old))
        } else {
            self.graph.refresh();
            match self.graph.nodes_of(&who) {
                Some(nodes) if nodes.contains(&controller_node(k)) => true,
                // Hosting nodes, none of them a controller process's.
                Some(nodes) if !nodes.iter().any(|n| n.starts_with(CONTROLLER_PROCESS)) => false,
                // A controller process whose list does not name the slot's
                // node yet, or a participant that said nothing of its
                // nodes (`ros_discovery_info` is one sample per
                // participant, and a late or lost update is no proof): it
                // must at least read the slot's states.
                _ => input_topics(k)
                    .iter()
                    .any(|t| node_support::peers::reads(&self.context, &who, t)),
            }
        };
        if allowed {
            if let Some(old) = self.owner[k] {
                info!(slot = k, old = %hex(&old), new = %hex(&who), "the slot's commands come from a new participant");
            }
            self.owner[k] = Some(who);
        } else if let Some(held_back) = self.log.allow(Instant::now()) {
            let owner = if external {
                "the participant driving this external slot"
            } else {
                "the participant hosting its controller node"
            };
            warn!(
                slot = k,
                participant = %hex(&who),
                hosts = ?self.graph.nodes_of(&who),
                held_back,
                "command from a participant that is not {owner} dropped"
            );
        }
        allowed
    }

    fn discovered(&self, p: Participant) -> bool {
        self.context
            .domain_participant()
            .discovered_writers()
            .iter()
            .any(|w| participant_of(Gid::from(w.writer_proxy.remote_writer_guid)) == p)
    }
}

/// The DDS topics slot `k`'s states go out on: the batched states, and
/// the slot's own `joint_states` (either may serve it: msgs/README.md).
fn input_topics(k: usize) -> [String; 2] {
    [
        node_support::dds_topic_name(&msgs::topics::lockstep_states()),
        node_support::dds_topic_name(&msgs::topics::joint_states(k)),
    ]
}

/// The name a controller process's own node starts with.
const CONTROLLER_PROCESS: &str = "/controller_process_";

/// The node of slot `k`'s controller.
fn controller_node(k: usize) -> String {
    format!("/controller_{k}")
}
