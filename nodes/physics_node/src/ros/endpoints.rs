//! The node and its endpoints: the viewer and clock publishers, the
//! batched lockstep topics, per arena slot `joint_states`, `direction` and
//! `joint_commands` (created when a roster first needs the slot, kept for
//! the process), and whether an endpoint has a matched peer now.

use std::cell::Cell;

use anyhow::Context as _;
use futures::FutureExt as _;
use msgs::topics::{self, control_qos, lockstep_commands_qos, stream_qos};
use msgs::{
    Clock, Float64MultiArray, JointState, LockstepCommands, LockstepStates, MarkerArray, PoseArray,
    Vector3Stamped,
};
use ros2_client::dds::rustdds::mio1::{Interest, Poll, Token};
use ros2_client::{Node, Publisher, Subscription};
use tracing::debug;

/// The poll token of `/lockstep/commands`; slot k's `joint_commands` is
/// token k + 1.
pub(super) const BATCH_TOKEN: Token = Token(0);

/// Whether `probe` (a ros2-client match future run once) or, once that
/// has matched, `count` says that the endpoint has a matched peer.
pub(super) fn matched_now(
    known: &Cell<bool>,
    count: &dyn Fn() -> usize,
    probe: &dyn Fn() -> bool,
) -> bool {
    if known.get() {
        count() > 0
    } else if probe() {
        known.set(true);
        true
    } else {
        false
    }
}

/// Whether `publisher` has a matched subscriber now ([`matched_now`]).
pub(super) fn subscribed<M: serde::Serialize>(
    known: &Cell<bool>,
    publisher: &Publisher<M>,
    node: &Node,
) -> bool {
    matched_now(known, &|| publisher.get_subscription_count(node), &|| {
        publisher
            .wait_for_subscription(node)
            .now_or_never()
            .is_some()
    })
}

/// Whether `subscription` has a matched publisher now ([`matched_now`]).
pub(super) fn published<M: 'static>(
    known: &Cell<bool>,
    subscription: &Subscription<M>,
    node: &Node,
) -> bool {
    matched_now(known, &|| subscription.get_publisher_count(node), &|| {
        subscription
            .wait_for_publisher(node)
            .now_or_never()
            .is_some()
    })
}

/// The endpoints of one arena slot.
pub(super) struct Slot {
    pub(super) states: Publisher<JointState>,
    pub(super) direction: Publisher<Vector3Stamped>,
    pub(super) commands: Subscription<Float64MultiArray>,
    /// Each endpoint (states, direction, commands) has matched once, so
    /// ros2-client knows it and its match count can be read (before the
    /// first match that lookup logs an error).
    pub(super) known: [Cell<bool>; 3],
}

impl Slot {
    /// Whether each of the slot's endpoints has a matched peer now.
    pub(super) fn matched(&self, node: &Node) -> [bool; 3] {
        [
            subscribed(&self.known[0], &self.states, node),
            subscribed(&self.known[1], &self.direction, node),
            published(&self.known[2], &self.commands, node),
        ]
    }
}

/// The batched lockstep endpoints: every slot's states in one message,
/// each controller process's commands in one message.
pub(super) struct Batch {
    pub(super) states: Publisher<LockstepStates>,
    pub(super) commands: Subscription<LockstepCommands>,
    /// As [`Slot::known`], for `states` and `commands`.
    pub(super) known: [Cell<bool>; 2],
}

impl Batch {
    /// Whether a controller process is matched on both topics.
    pub(super) fn matched(&self, node: &Node) -> bool {
        subscribed(&self.known[0], &self.states, node)
            && published(&self.known[1], &self.commands, node)
    }
}

/// The node and its endpoints.
pub(super) struct Physics {
    pub(super) node: Node,
    pub(super) clock: Publisher<Clock>,
    pub(super) poses: Publisher<PoseArray>,
    pub(super) markers: Publisher<MarkerArray>,
    pub(super) batch: Batch,
    pub(super) slots: Vec<Slot>,
    /// Wakes a waiting control step when a command reader has data.
    pub(super) poll: Poll,
    /// Who may command each slot: set when serving a manager's run; the
    /// demo takes any writer.
    pub(super) owners: Option<super::owners::SlotOwners>,
}

impl Physics {
    pub(super) fn new(mut node: Node) -> anyhow::Result<Self> {
        let mut commands = node_support::node::subscription(
            &mut node,
            &topics::lockstep_commands(),
            &lockstep_commands_qos(),
        )?;
        let poll = Poll::new().context("creating the command poll")?;
        poll.registry()
            .register(&mut commands, BATCH_TOKEN, Interest::READABLE)
            .context("registering /lockstep/commands")?;
        Ok(Self {
            clock: node_support::node::publisher(&mut node, &topics::clock(), &stream_qos())?,
            poses: node_support::node::publisher(&mut node, &topics::arena_poses(), &stream_qos())?,
            markers: node_support::node::publisher(
                &mut node,
                &topics::arena_markers(),
                &stream_qos(),
            )?,
            batch: Batch {
                states: node_support::node::publisher(
                    &mut node,
                    &topics::lockstep_states(),
                    &control_qos(),
                )?,
                commands,
                known: Default::default(),
            },
            node,
            slots: Vec::new(),
            poll,
            owners: None,
        })
    }

    /// Create the endpoints of slots up to `n` (kept for the process, so
    /// the controllers' endpoints stay matched across generations).
    pub(super) fn ensure_slots(&mut self, n: usize) -> anyhow::Result<()> {
        let qos = control_qos();
        while self.slots.len() < n {
            let k = self.slots.len();
            let mut commands =
                node_support::node::subscription(&mut self.node, &topics::joint_commands(k), &qos)?;
            self.poll
                .registry()
                .register(&mut commands, Token(k + 1), Interest::READABLE)
                .with_context(|| format!("registering /robot_{k}/joint_commands"))?;
            let slot = Slot {
                states: node_support::node::publisher(
                    &mut self.node,
                    &topics::joint_states(k),
                    &qos,
                )?,
                direction: node_support::node::publisher(
                    &mut self.node,
                    &topics::direction(k),
                    &qos,
                )?,
                commands,
                known: Default::default(),
            };
            self.slots.push(slot);
            debug!(slot = k, "slot endpoints created");
        }
        Ok(())
    }
}
