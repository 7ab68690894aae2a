//! The one file of this node that touches ros2-client: the process node
//! (roster in, ControllersReady out, parameters, and the batched lockstep:
//! `/lockstep/states` in, `/lockstep/commands` out), one node per owned
//! slot (`controller_<k>`, which copies its slot's commands to
//! `/robot_<k>/joint_commands` whenever someone besides the physics node
//! subscribes there), and the control loop that blocks on the states and
//! hands every step to [`ControllerHost`].

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use msgs::node::{publisher, spin, subscription};
use msgs::topics::{self, TopicSpec};
use msgs::{
    ControllersReady, DdsSettings, Float64MultiArray, LockstepCommands, LockstepStates, Roster,
};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::dds::{Node, Publisher, Subscription};
use ros2_client::{NodeName, NodeOptions, ParameterValue};

use crate::host::{ControllerHost, RosterPlan};
use crate::pacing::{GateDecision, MatchStatus, NEW_ENDPOINT_SETTLE, RateLimit, ReadyGate};

/// How often rosters and the ready gate are checked (also the longest the
/// loop blocks waiting for states): they are rare, the states are taken
/// as soon as they come.
const ROSTER_POLL: Duration = Duration::from_millis(5);
/// How often the loop looks again who subscribes to the slots'
/// `joint_commands`.
const OBSERVERS_EVERY: Duration = Duration::from_millis(200);
/// Depth of the `/lockstep/states` reader (see where it is created).
const STATES_DEPTH: usize = 64;
/// One log line per problem kind per this period.
const LOG_PERIOD: Duration = Duration::from_secs(1);

/// The node's settings as ROS parameters of `controller_process_<P>`.
#[derive(Debug, Clone)]
pub struct NodeParams {
    /// The experiment config file.
    pub config: String,
    /// This process's index P.
    pub process: u32,
    /// Number of controller processes M.
    pub processes: u32,
    /// Slots whose command observers a roster's ready waits for.
    pub await_observers: msgs::Robots,
}

/// The longest a ready waits for `--await-observers`.
const OBSERVERS_WAIT: Duration = Duration::from_secs(10);

/// The node `controller_<k>` of one slot and its `joint_commands`
/// publisher.
struct SlotEndpoints {
    // Kept for the ROS graph (the node is listed while it exists).
    _node: Node,
    commands: Publisher<Float64MultiArray>,
    /// The DDS topic name of `commands`.
    command_dds: String,
}

impl SlotEndpoints {
    fn new(context: &ros2_client::Context, k: usize) -> Result<Self> {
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
        // Not spun: the context announces the node in `ros_discovery_info`
        // (so it is in the ROS graph) without a spinner, and a spinner
        // would add a thread and two readers per slot (`/clock`, which
        // physics publishes every step, and `ros_discovery_info`).
        Ok(Self {
            _node: node,
            commands,
            command_dds: dds_name(&topics::joint_commands(k)),
        })
    }
}

/// `rt/<ros name>`, the DDS topic name of a ROS topic.
fn dds_name(t: &TopicSpec) -> String {
    format!("rt{}", t.ros_name())
}

/// How the physics node stands, from the participant's discovery data:
/// its `/lockstep/states` publisher and `/lockstep/commands` subscription.
/// (`Publisher::get_subscription_count` cannot be used here: the match maps
/// of ros2-client 0.12.1 are per node and filled by whichever of the
/// context's spinners receives the participant's single match event.)
fn physics_status(node: &Node) -> MatchStatus {
    let seen = [
        node.publisher_count(&topics::lockstep_states().ros_name()) > 0,
        node.subscription_count(&topics::lockstep_commands().ros_name()) > 0,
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
struct Observers {
    slots: Vec<usize>,
    at: Option<Instant>,
}

impl Observers {
    fn refresh(&mut self, context: &ros2_client::Context, slots: &BTreeMap<usize, SlotEndpoints>) {
        let now = Instant::now();
        if self
            .at
            .is_some_and(|t| now.saturating_duration_since(t) < OBSERVERS_EVERY)
        {
            return;
        }
        self.at = Some(now);
        let readers = context.domain_participant().discovered_readers();
        let batch = dds_name(&topics::lockstep_commands());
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
fn observed_or_late(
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

/// Problems seen by the loop that are logged at most once a second each.
struct Limits {
    malformed_state: RateLimit,
    non_finite_state: RateLimit,
    read_error: RateLimit,
    write_error: RateLimit,
}

/// Counts of transport-level failures.
#[derive(Debug, Default)]
struct TransportCounters {
    read_errors: u64,
    write_errors: u64,
}

/// The batched lockstep endpoints of the process.
struct Lockstep {
    states: Subscription<LockstepStates>,
    commands: Publisher<LockstepCommands>,
    process: u32,
}

/// Join DDS, host the controllers of the slots `host` owns, and serve
/// until `stop` is set.
pub fn run(
    settings: DdsSettings,
    params: &NodeParams,
    mut host: ControllerHost,
    stop: &AtomicBool,
) -> Result<()> {
    let context = msgs::make_context(settings)?;
    let name = format!("controller_process_{}", params.process);
    let options = NodeOptions::new()
        .declare_parameter("config", ParameterValue::String(params.config.clone()))
        .declare_parameter("process", ParameterValue::Integer(params.process.into()))
        .declare_parameter(
            "processes",
            ParameterValue::Integer(params.processes.into()),
        );
    let mut process_node = context
        .new_node(
            NodeName::new("/", &name).with_context(|| format!("node name {name}"))?,
            options,
        )
        .with_context(|| format!("creating node {name}"))?;
    let rosters: Subscription<Roster> = subscription(
        &mut process_node,
        &topics::roster(),
        &topics::evolution_qos(),
    )?;
    let ready: Publisher<ControllersReady> = publisher(
        &mut process_node,
        &topics::controllers_ready(),
        &topics::evolution_qos(),
    )?;
    // The reader keeps more than the writer's last sample: on a topic any
    // peer can publish to, a burst of junk (dropped on take) must not
    // push the physics node's states of the step out of a depth-1 cache,
    // which would stall the lockstep until the command timeout.
    let mut states: Subscription<LockstepStates> = subscription(
        &mut process_node,
        &topics::lockstep_states(),
        &topics::control_qos().history(ros2_client::qos::History::KeepLast {
            depth: STATES_DEPTH,
        }),
    )?;
    let commands: Publisher<LockstepCommands> = publisher(
        &mut process_node,
        &topics::lockstep_commands(),
        &topics::lockstep_commands_qos(),
    )?;
    let mut poll = Poll::new().context("creating the states poll")?;
    poll.registry()
        .register(&mut states, Token(0), Interest::READABLE)
        .context("registering /lockstep/states")?;
    let mut events = Events::with_capacity(8);
    let lockstep = Lockstep {
        states,
        commands,
        process: params.process,
    };
    spin(&mut process_node)?;
    tracing::info!(
        node = %name,
        domain = settings.domain_id,
        localhost_only = settings.localhost_only,
        "controller process up, waiting for a roster"
    );

    let mut slots: BTreeMap<usize, SlotEndpoints> = BTreeMap::new();
    let mut gate: Option<ReadyGate> = None;
    let mut last_roster_poll: Option<Instant> = None;
    let mut endpoints_made: Option<Instant> = Some(Instant::now());
    let mut observers = Observers::default();
    let mut counters = TransportCounters::default();
    let mut limits = Limits {
        malformed_state: RateLimit::new(LOG_PERIOD),
        non_finite_state: RateLimit::new(LOG_PERIOD),
        read_error: RateLimit::new(LOG_PERIOD),
        write_error: RateLimit::new(LOG_PERIOD),
    };

    while !stop.load(Ordering::Relaxed) {
        answer_states(
            &lockstep,
            &slots,
            &mut host,
            &mut observers,
            &context,
            &mut limits,
            &mut counters,
        );
        let now = Instant::now();

        if last_roster_poll.is_none_or(|t| now.saturating_duration_since(t) >= ROSTER_POLL) {
            last_roster_poll = Some(now);
            let mut batch = Vec::new();
            loop {
                match rosters.take() {
                    Ok(Some((roster, _))) => batch.push(roster),
                    Ok(None) => break,
                    Err(error) => {
                        tracing::warn!(error = ?error, "a roster did not deserialize: dropped");
                        counters.read_errors += 1;
                        break;
                    }
                }
            }
            if !batch.is_empty()
                && let Some(roster) = host.select_roster(batch)
            {
                let plan = host.apply_roster(&roster);
                make_slots(&context, &plan, &mut slots)?;
                if !plan.new_slots.is_empty() {
                    endpoints_made = Some(Instant::now());
                }
                log_roster(&plan, &host, &counters);
                if let Some(old) = gate.take() {
                    tracing::warn!(
                        window_seq = old.window_seq,
                        "a newer roster came before this window was ready: its ControllersReady is not sent"
                    );
                }
                let settle = endpoints_made.map_or(Duration::ZERO, |t| {
                    NEW_ENDPOINT_SETTLE.saturating_sub(t.elapsed())
                });
                gate = Some(ReadyGate::new(
                    plan.window_seq,
                    plan.owned.clone(),
                    plan.ready.clone(),
                    Instant::now(),
                    settle,
                ));
            }
            if let Some(g) = &gate {
                // Every slot is served over the process's lockstep topics.
                let physics = physics_status(&process_node);
                let decision = g.poll(Instant::now(), |k| {
                    if slots.contains_key(&k) {
                        physics
                    } else {
                        MatchStatus::Unmatched {
                            physics_seen: false,
                        }
                    }
                });
                let send = match &decision {
                    GateDecision::Wait => false,
                    GateDecision::Ready => true,
                    GateDecision::ReadyWithoutPhysics(unmatched) => {
                        tracing::info!(
                            window_seq = g.window_seq,
                            ?unmatched,
                            "no physics endpoints on these slots: ready without them"
                        );
                        true
                    }
                    GateDecision::TimedOut(unmatched) => {
                        tracing::warn!(
                            window_seq = g.window_seq,
                            ?unmatched,
                            "endpoints still unmatched after the timeout: ready anyway"
                        );
                        true
                    }
                };
                let send = send
                    && observed_or_late(
                        g,
                        &params.await_observers,
                        &mut observers,
                        &context,
                        &slots,
                    );
                if send {
                    let msg = ControllersReady {
                        window_seq: g.window_seq,
                        process: params.process,
                        slots: g.ready.clone(),
                    };
                    match ready.publish(msg) {
                        Ok(()) => tracing::info!(
                            window_seq = g.window_seq,
                            slots = ?g.ready,
                            "controllers ready"
                        ),
                        Err(error) => {
                            counters.write_errors += 1;
                            tracing::error!(window_seq = g.window_seq, error = ?error, "publishing ControllersReady failed");
                        }
                    }
                    gate = None;
                }
            }
        }

        // Block until states come (or the next look at the rosters).
        let until_rosters =
            last_roster_poll.map_or(Duration::ZERO, |t| ROSTER_POLL.saturating_sub(t.elapsed()));
        if let Err(error) = poll.poll(&mut events, Some(until_rosters)) {
            tracing::debug!(%error, "states poll");
        }
    }

    let (totals, nan_inputs) = host.slot_totals();
    let h = host.counters();
    tracing::info!(
        commands = totals.commands,
        malformed_states = totals.malformed_states + h.malformed_states,
        non_finite_states = totals.non_finite_states,
        nan_inputs,
        malformed_rosters = h.malformed_rosters,
        invalid_genomes = h.invalid_genomes,
        read_errors = counters.read_errors,
        write_errors = counters.write_errors,
        "stopping"
    );
    Ok(())
}

/// Take every queued `/lockstep/states` and answer each with one
/// `/lockstep/commands` of this process's slots (copied per slot to the
/// observed `joint_commands`).
fn answer_states(
    lockstep: &Lockstep,
    slots: &BTreeMap<usize, SlotEndpoints>,
    host: &mut ControllerHost,
    observers: &mut Observers,
    context: &ros2_client::Context,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) {
    loop {
        let msg = match lockstep.states.take() {
            Ok(Some((msg, _))) => msg,
            Ok(None) => break,
            Err(error) => {
                read_error("lockstep states", &error, limits, counters);
                break;
            }
        };
        observers.refresh(context, slots);
        let mut out = LockstepCommands {
            stamp: msg.stamp,
            process: lockstep.process,
            slots: Vec::with_capacity(slots.len()),
            data: Vec::with_capacity(slots.len() * 8),
        };
        let answered = host.on_states(&msg, |k, targets| {
            out.slots.push(k as u32);
            out.data.extend_from_slice(targets);
            if observers.slots.contains(&k)
                && let Some(ep) = slots.get(&k)
                && let Err(error) = ep
                    .commands
                    .publish(Float64MultiArray::joints(targets.to_vec()))
            {
                counters.write_errors += 1;
                if let Some(suppressed) = limits.write_error.allow(Instant::now()) {
                    tracing::error!(slot = k, error = ?error, suppressed, "publishing a joint command failed");
                }
            }
        });
        match answered {
            Ok(a) => {
                if a.non_finite > 0
                    && let Some(suppressed) = limits.non_finite_state.allow(Instant::now())
                {
                    tracing::warn!(
                        stamp_ns = msg.stamp.nanos(),
                        slots = a.non_finite,
                        suppressed,
                        "joint states hold non-finite positions: they enter the controller as 0"
                    );
                }
            }
            Err(problem) => {
                if let Some(suppressed) = limits.malformed_state.allow(Instant::now()) {
                    tracing::warn!(
                        stamp_ns = msg.stamp.nanos(),
                        %problem,
                        suppressed,
                        "malformed lockstep states dropped"
                    );
                }
            }
        }
        if !out.slots.is_empty()
            && let Err(error) = lockstep.commands.publish(out)
        {
            counters.write_errors += 1;
            if let Some(suppressed) = limits.write_error.allow(Instant::now()) {
                tracing::error!(error = ?error, suppressed, "publishing the lockstep commands failed");
            }
        }
    }
}

/// Make the endpoints of the plan's new slots.
fn make_slots(
    context: &ros2_client::Context,
    plan: &RosterPlan,
    slots: &mut BTreeMap<usize, SlotEndpoints>,
) -> Result<()> {
    for &k in &plan.new_slots {
        if let std::collections::btree_map::Entry::Vacant(entry) = slots.entry(k) {
            let ep =
                SlotEndpoints::new(context, k).with_context(|| format!("endpoints of slot {k}"))?;
            entry.insert(ep);
            tracing::debug!(slot = k, "slot node created");
        }
    }
    Ok(())
}

fn log_roster(plan: &RosterPlan, host: &ControllerHost, counters: &TransportCounters) {
    let (totals, nan_inputs) = host.slot_totals();
    let h = host.counters();
    tracing::info!(
        window_seq = plan.window_seq,
        generation = plan.generation,
        owned = ?plan.owned,
        new_nodes = plan.new_slots.len(),
        controllers = plan.ready.len(),
        commands = totals.commands,
        malformed_states = totals.malformed_states,
        non_finite_states = totals.non_finite_states,
        nan_inputs,
        malformed_states_dropped = h.malformed_states,
        malformed_rosters = h.malformed_rosters,
        stale_rosters = h.stale_rosters,
        invalid_genomes = h.invalid_genomes,
        read_errors = counters.read_errors,
        write_errors = counters.write_errors,
        "roster applied"
    );
}

fn read_error(
    what: &str,
    error: &dyn std::fmt::Debug,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) {
    counters.read_errors += 1;
    if let Some(suppressed) = limits.read_error.allow(Instant::now()) {
        tracing::warn!(what, error = ?error, suppressed, "a message did not deserialize: dropped");
    }
}
