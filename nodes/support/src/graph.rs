//! Which participant hosts which ROS 2 node: every ROS 2 participant
//! publishes the names of its nodes on the DDS topic `ros_discovery_info`
//! (what `ros2 node list` reads), each sample its whole current list. The
//! physics node reads it to know which participant hosts `/controller_<k>`,
//! the one process that may command slot k.

use std::collections::HashMap;

use msgs::topics::evolution_qos;
use ros2_client::entities_info::ParticipantEntitiesInfo;
use ros2_client::{Context, MessageTypeName, Node, Subscription};

use crate::peers::{Participant, participant_of};

/// The DDS topic (no `rt/` prefix: it is no ROS topic) and its type.
const TOPIC: &str = "ros_discovery_info";

/// At most this many samples are taken in one [`NodeGraph::refresh`].
const TAKE_MAX: usize = 1024;
/// At most this many participants are remembered (a domain flooded with
/// fake ones cannot grow the map for ever).
const PARTICIPANTS_MAX: usize = 4096;
/// At most this many node names per participant are kept.
const NODES_MAX: usize = 1024;

/// The nodes each participant on the domain says it hosts.
pub struct NodeGraph {
    reader: Subscription<ParticipantEntitiesInfo>,
    nodes: HashMap<Participant, Vec<String>>,
}

impl NodeGraph {
    /// A reader of `ros_discovery_info` on `node` (reliable, transient
    /// local: it gets what every participant last said).
    pub fn new(context: &Context, node: &mut Node) -> anyhow::Result<Self> {
        let qos = evolution_qos();
        let topic = context
            .create_topic(
                TOPIC.to_string(),
                MessageTypeName::new("rmw_dds_common", "ParticipantEntitiesInfo"),
                &qos,
            )
            .map_err(|e| anyhow::anyhow!("creating the topic {TOPIC}: {e:?}"))?;
        let reader = node
            .create_subscription::<ParticipantEntitiesInfo>(&topic, Some(qos))
            .map_err(|e| anyhow::anyhow!("subscribing to {TOPIC}: {e:?}"))?;
        Ok(Self {
            reader,
            nodes: HashMap::new(),
        })
    }

    /// Take what came; whether anything did.
    pub fn refresh(&mut self) -> bool {
        let mut any = false;
        for _ in 0..TAKE_MAX {
            match self.reader.take() {
                Ok(Some((info, _))) => {
                    any = true;
                    self.note(&info);
                }
                Ok(None) => break,
                Err(e) => tracing::debug!(error = ?e, "a {TOPIC} sample did not deserialize"),
            }
        }
        any
    }

    fn note(&mut self, info: &ParticipantEntitiesInfo) {
        let who = participant_of(info.gid());
        if self.nodes.len() >= PARTICIPANTS_MAX && !self.nodes.contains_key(&who) {
            self.nodes.clear();
        }
        let names = info
            .nodes()
            .iter()
            .take(NODES_MAX)
            .map(|n| n.fully_qualified_name())
            .collect();
        self.nodes.insert(who, names);
    }

    /// Whether `participant` says it hosts the node `name` (fully
    /// qualified, e.g. `/controller_3`).
    pub fn hosts(&self, participant: &Participant, name: &str) -> bool {
        self.nodes
            .get(participant)
            .is_some_and(|names| names.iter().any(|n| n == name))
    }

    /// The nodes `participant` says it hosts (None: it said nothing).
    pub fn nodes_of(&self, participant: &Participant) -> Option<&[String]> {
        self.nodes.get(participant).map(Vec::as_slice)
    }

    /// Whether any participant says it hosts `name`.
    pub fn hosted(&self, name: &str) -> bool {
        self.nodes
            .values()
            .any(|names| names.iter().any(|n| n == name))
    }
}
