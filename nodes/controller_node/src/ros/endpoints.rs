//! The node of each owned slot (`controller_<k>`) and its endpoints, and
//! what the participant's discovery data says of the physics node and of
//! the observers of the slots' `joint_commands`.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use msgs::topics::{self};
use msgs::{Float64MultiArray, JointState, LockstepMode, Time, Vector3Stamped};
use node_support::node::{publisher, subscription};
use ros2_client::dds::rustdds::mio1::{Interest, Poll, Token};
use ros2_client::dds::{Node, Publisher, Subscription};
use ros2_client::{NodeName, NodeOptions};

use crate::host::RosterPlan;
use crate::pacing::{MatchStatus, ReadyGate};

use super::STATES_DEPTH;

/// `joint_commands`.
const OBSERVERS_EVERY: Duration = Duration::from_millis(200);
/// The longest a ready waits for `--await-observers`.
const OBSERVERS_WAIT: Duration = Duration::from_secs(10);

/// The node `controller_<k>` of one slot and its `joint_commands`
/// publisher (per-robot lockstep: also its state and direction readers).
pub(super) struct SlotEndpoints {
    // Kept for the ROS graph (the node is listed while it exists).
    pub(super) _node: Node,
    pub(super) commands: Publisher<Float64MultiArray>,
    /// The DDS topic name of `commands`.
    pub(super) command_dds: String,
    pub(super) inputs: Option<SlotInputs>,
}

/// Per-robot lockstep: a slot's own inputs and the halves of the current
/// step received so far (a step is answered once both halves of one stamp
/// are in; which topic delivers first is not fixed).
pub(super) struct SlotInputs {
    pub(super) states: Subscription<JointState>,
    pub(super) direction: Subscription<Vector3Stamped>,
    pub(super) state: Option<(Time, Vec<f64>)>,
    pub(super) dir: Option<(Time, [f64; 2])>,
    /// A reader may hold data: set by its poll event, cleared once both
    /// were found empty (so a step looks only at the slots that got
    /// something, not at all of them).
    pub(super) ready: bool,
}

/// Poll token of slot k's `joint_states` (its `direction` is the next one);
/// token 0 is `/lockstep/states`.
pub(super) fn input_token(k: usize) -> Token {
    Token(1 + 2 * k)
}

/// The slot whose input `token` is.
pub(super) fn slot_of_token(token: Token) -> Option<usize> {
    token.0.checked_sub(1).map(|t| t / 2)
}

impl SlotEndpoints {
    pub(super) fn new(
        context: &ros2_client::Context,
        k: usize,
        lockstep: LockstepMode,
        poll: &Poll,
    ) -> Result<Self> {
        let name = NodeName::new("/", &format!("controller_{k}"))
            .with_context(|| format!("node name controller_{k}"))?;
        // Parameter services and rosout would add 13 endpoints per slot;
        // the slot nodes have nothing to configure.
        let options = NodeOptions::new()
            .start_parameter_services(false)
            .enable_rosout(false);
        let mut node = context
            .new_node(name, options)
            .with_context(|| format!("creating node controller_{k}"))?;
        let commands = publisher(
            &mut node,
            &topics::joint_commands(k),
            &topics::control_qos(),
        )?;
        let inputs = match lockstep {
            LockstepMode::Batched => None,
            LockstepMode::PerRobot => {
                // Deeper than the writer's 1, as /lockstep/states (junk
                // must not push a step's input out before it is read).
                let qos = topics::control_qos().history(ros2_client::qos::History::KeepLast {
                    depth: STATES_DEPTH,
                });
                let mut states: Subscription<JointState> =
                    subscription(&mut node, &topics::joint_states(k), &qos)?;
                let mut direction: Subscription<Vector3Stamped> =
                    subscription(&mut node, &topics::direction(k), &qos)?;
                let token = input_token(k);
                poll.registry()
                    .register(&mut states, token, Interest::READABLE)
                    .with_context(|| format!("registering /robot_{k}/joint_states"))?;
                poll.registry()
                    .register(&mut direction, Token(token.0 + 1), Interest::READABLE)
                    .with_context(|| format!("registering /robot_{k}/direction"))?;
                Some(SlotInputs {
                    states,
                    direction,
                    state: None,
                    dir: None,
                    ready: true,
                })
            }
        };
        // Not spun: the context announces the node in `ros_discovery_info`
        // (so it is in the ROS graph) without a spinner, and a spinner
        // would add a thread and two readers per slot (`/clock`, which
        // physics publishes every step, and `ros_discovery_info`); the
        // readers are taken from directly.
        Ok(Self {
            _node: node,
            commands,
            command_dds: node_support::dds_topic_name(&topics::joint_commands(k)),
            inputs,
        })
    }
}

/// How the physics node stands, from the participant's discovery data:
/// its `/lockstep/states` publisher and `/lockstep/commands` subscription
/// (by the names this process's endpoints use, after its remaps).
/// (`Publisher::get_subscription_count` cannot be used here: the match maps
/// of ros2-client 0.12.1 are per node and filled by whichever of the
/// context's spinners receives the participant's single match event.)
pub(super) fn physics_status(node: &Node) -> MatchStatus {
    let seen = [
        node.publisher_count(&remapped(topics::lockstep_states())) > 0,
        node.subscription_count(&remapped(topics::lockstep_commands())) > 0,
    ];
    if seen.iter().all(|&s| s) {
        MatchStatus::Matched
    } else {
        MatchStatus::Unmatched {
            physics_seen: seen.iter().any(|&s| s),
        }
    }
}

/// Per-robot lockstep: how the physics node stands on slot `k`'s own
/// topics (its `joint_states` and `direction` publishers and its
/// `joint_commands` subscription), from the participant's discovery data.
pub(super) fn physics_status_of_slot(node: &Node, k: usize) -> MatchStatus {
    let seen = [
        node.publisher_count(&remapped(topics::joint_states(k))) > 0,
        node.publisher_count(&remapped(topics::direction(k))) > 0,
        node.subscription_count(&remapped(topics::joint_commands(k))) > 0,
    ];
    if seen.iter().all(|&s| s) {
        MatchStatus::Matched
    } else {
        MatchStatus::Unmatched {
            physics_seen: seen.iter().any(|&s| s),
        }
    }
}

/// Slots whose `joint_commands` someone besides a physics node (a
/// participant that reads `/lockstep/commands`) subscribes to: only theirs
/// are copied there.
#[derive(Default)]
pub(super) struct Observers {
    pub(super) slots: Vec<usize>,
    pub(super) at: Option<Instant>,
}

impl Observers {
    pub(super) fn refresh(
        &mut self,
        context: &ros2_client::Context,
        slots: &BTreeMap<usize, SlotEndpoints>,
    ) {
        let now = Instant::now();
        if self
            .at
            .is_some_and(|t| now.saturating_duration_since(t) < OBSERVERS_EVERY)
        {
            return;
        }
        self.at = Some(now);
        let readers = context.domain_participant().discovered_readers();
        let batch = node_support::dds_topic_name(&topics::lockstep_commands());
        let physics: Vec<_> = readers
            .iter()
            .filter(|r| r.subscription_topic_data.topic_name == batch)
            .map(|r| r.reader_proxy.remote_reader_guid.prefix)
            .collect();
        self.slots = slots
            .iter()
            .filter(|(_, ep)| {
                readers.iter().any(|r| {
                    r.subscription_topic_data.topic_name == ep.command_dds
                        && !physics.contains(&r.reader_proxy.remote_reader_guid.prefix)
                })
            })
            .map(|(&k, _)| k)
            .collect();
    }
}

/// Whether every slot of the gate in `wanted` has a `joint_commands`
/// subscriber besides the physics node (looked at afresh), or the gate has
/// waited [`OBSERVERS_WAIT`] for them (then logged).
pub(super) fn observed_or_late(
    gate: &ReadyGate,
    wanted: &msgs::Robots,
    observers: &mut Observers,
    context: &ros2_client::Context,
    slots: &BTreeMap<usize, SlotEndpoints>,
) -> bool {
    if wanted.is_none() {
        return true;
    }
    observers.at = None;
    observers.refresh(context, slots);
    let missing: Vec<usize> = gate
        .slots
        .iter()
        .copied()
        .filter(|&k| wanted.covers(k) && slots.contains_key(&k) && !observers.slots.contains(&k))
        .collect();
    if missing.is_empty() {
        return true;
    }
    if gate.age(Instant::now()) < OBSERVERS_WAIT {
        return false;
    }
    tracing::warn!(
        window_seq = gate.window_seq,
        slots = ?missing,
        "no subscriber on these slots' joint_commands (--await-observers): ready without them"
    );
    true
}

/// Make the endpoints of the plan's new slots.
pub(super) fn make_slots(
    context: &ros2_client::Context,
    plan: &RosterPlan,
    slots: &mut BTreeMap<usize, SlotEndpoints>,
    lockstep: LockstepMode,
    poll: &Poll,
) -> Result<()> {
    for &k in &plan.new_slots {
        if let std::collections::btree_map::Entry::Vacant(entry) = slots.entry(k) {
            let ep = SlotEndpoints::new(context, k, lockstep, poll)
                .with_context(|| format!("endpoints of slot {k}"))?;
            entry.insert(ep);
            tracing::debug!(slot = k, "slot node created");
        }
    }
    Ok(())
}

/// `topic`'s name after this process's remaps (`--ros-args -r`), as its
/// own endpoints of the topic use it.
fn remapped(topic: msgs::topics::TopicSpec) -> String {
    node_support::ros_args::topic(&topic.ros_name())
}
