//! The one file of this node that touches ros2-client: the process node
//! (roster in, ControllersReady out, parameters), one node per owned slot
//! (states and directions in, commands out), and the control loop that
//! polls them and hands every message to [`ControllerHost`].

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use msgs::node::{publisher, spin, subscription};
use msgs::topics::{self, TopicSpec};
use msgs::{ControllersReady, DdsSettings, Float64MultiArray, JointState, Roster, Vector3Stamped};
use ros2_client::dds::{Node, Publisher, Subscription};
use ros2_client::{NodeName, NodeOptions, ParameterValue};

use crate::host::{ControllerHost, RosterPlan};
use crate::pacing::{
    Backoff, GateDecision, MatchStatus, NEW_ENDPOINT_SETTLE, Pause, RateLimit, ReadyGate,
};
use crate::slots::Answer;

/// How often rosters and the ready gate are checked: they are rare, the
/// control topics are polled on every turn.
const ROSTER_POLL: Duration = Duration::from_millis(5);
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
}

/// The DDS endpoints of one slot, on node `controller_<k>`.
struct SlotEndpoints {
    node: Node,
    states: Subscription<JointState>,
    directions: Subscription<Vector3Stamped>,
    commands: Publisher<Float64MultiArray>,
    state_topic: String,
    direction_topic: String,
    command_topic: String,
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
        let qos = topics::control_qos();
        let states = subscription(&mut node, &topics::joint_states(k), &qos)?;
        let directions = subscription(&mut node, &topics::direction(k), &qos)?;
        let commands = publisher(&mut node, &topics::joint_commands(k), &qos)?;
        // Not spun: the context announces the node in `ros_discovery_info`
        // (so it is in the ROS graph) without a spinner, and a spinner
        // would add a thread and two readers per slot (`/clock`, which
        // physics publishes every step, and `ros_discovery_info`).
        let ros = |t: TopicSpec| t.ros_name();
        Ok(Self {
            node,
            states,
            directions,
            commands,
            state_topic: ros(topics::joint_states(k)),
            direction_topic: ros(topics::direction(k)),
            command_topic: ros(topics::joint_commands(k)),
        })
    }

    /// Matching by topic name, from the participant's discovery data:
    /// `Publisher::get_subscription_count` cannot be used here, because
    /// the per-node match maps of ros2-client 0.12.1 are filled by whichever
    /// of the context's spinners happens to receive the participant's
    /// (single) match event, so with one node per slot they miss most
    /// matches. All ends use `control_qos`, so discovered means matched.
    fn status(&self) -> MatchStatus {
        let seen = [
            self.node.publisher_count(&self.state_topic) > 0,
            self.node.publisher_count(&self.direction_topic) > 0,
            self.node.subscription_count(&self.command_topic) > 0,
        ];
        if seen.iter().all(|&s| s) {
            MatchStatus::Matched
        } else {
            MatchStatus::Unmatched {
                physics_seen: seen.iter().any(|&s| s),
            }
        }
    }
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
    spin(&mut process_node)?;
    tracing::info!(
        node = %name,
        domain = settings.domain_id,
        localhost_only = settings.localhost_only,
        "controller process up, waiting for a roster"
    );

    let mut slots: BTreeMap<usize, SlotEndpoints> = BTreeMap::new();
    let mut gate: Option<ReadyGate> = None;
    let mut backoff = Backoff::new(Instant::now());
    let mut last_roster_poll: Option<Instant> = None;
    let mut endpoints_made: Option<Instant> = None;
    let mut counters = TransportCounters::default();
    let mut limits = Limits {
        malformed_state: RateLimit::new(LOG_PERIOD),
        non_finite_state: RateLimit::new(LOG_PERIOD),
        read_error: RateLimit::new(LOG_PERIOD),
        write_error: RateLimit::new(LOG_PERIOD),
    };

    while !stop.load(Ordering::Relaxed) {
        let active = poll_slots(&slots, &mut host, &mut limits, &mut counters);
        let now = Instant::now();
        if active {
            backoff.activity(now);
        }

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
                let decision = g.poll(Instant::now(), |k| {
                    slots.get(&k).map_or(
                        MatchStatus::Unmatched {
                            physics_seen: false,
                        },
                        SlotEndpoints::status,
                    )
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

        match backoff.pause(Instant::now()) {
            Pause::Yield => std::thread::yield_now(),
            Pause::Sleep(d) => std::thread::sleep(d),
        }
    }

    let (totals, nan_inputs) = host.slot_totals();
    let h = host.counters();
    tracing::info!(
        commands = totals.commands,
        malformed_states = totals.malformed_states,
        non_finite_states = totals.non_finite_states,
        nan_inputs,
        superseded_states = totals.superseded_states,
        without_controller = totals.without_controller,
        malformed_rosters = h.malformed_rosters,
        invalid_genomes = h.invalid_genomes,
        read_errors = counters.read_errors,
        write_errors = counters.write_errors,
        "stopping"
    );
    Ok(())
}

/// Take every waiting direction and state of every slot and answer them;
/// whether any message came.
fn poll_slots(
    slots: &BTreeMap<usize, SlotEndpoints>,
    host: &mut ControllerHost,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) -> bool {
    let mut active = false;
    for (&k, ep) in slots {
        loop {
            match ep.directions.take() {
                Ok(Some((msg, _))) => {
                    active = true;
                    let answer = host.on_direction(k, &msg);
                    answer_to(k, answer, ep, limits, counters);
                }
                Ok(None) => break,
                Err(error) => {
                    read_error(k, "direction", &error, limits, counters);
                    break;
                }
            }
        }
        loop {
            match ep.states.take() {
                Ok(Some((msg, _))) => {
                    active = true;
                    let non_finite = msg.position.iter().any(|p| !p.is_finite());
                    if non_finite
                        && let Some(suppressed) = limits.non_finite_state.allow(Instant::now())
                    {
                        tracing::warn!(
                            slot = k,
                            stamp_ns = msg.header.stamp.nanos(),
                            suppressed,
                            "joint state holds non-finite positions: they enter the controller as 0"
                        );
                    }
                    let answer = host.on_state(k, &msg);
                    answer_to(k, answer, ep, limits, counters);
                }
                Ok(None) => break,
                Err(error) => {
                    read_error(k, "joint state", &error, limits, counters);
                    break;
                }
            }
        }
    }
    active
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
        superseded_states = totals.superseded_states,
        without_controller = totals.without_controller,
        malformed_rosters = h.malformed_rosters,
        stale_rosters = h.stale_rosters,
        invalid_genomes = h.invalid_genomes,
        read_errors = counters.read_errors,
        write_errors = counters.write_errors,
        "roster applied"
    );
}

/// Act on the host's answer to one message of slot `k`.
fn answer_to(
    k: usize,
    answer: Answer<'_>,
    ep: &SlotEndpoints,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) {
    match answer {
        Answer::Command(targets) => {
            if let Err(error) = ep
                .commands
                .publish(Float64MultiArray::joints(targets.to_vec()))
            {
                counters.write_errors += 1;
                if let Some(suppressed) = limits.write_error.allow(Instant::now()) {
                    tracing::error!(slot = k, error = ?error, suppressed, "publishing a joint command failed");
                }
            }
        }
        Answer::Malformed { expected, found } => {
            if let Some(suppressed) = limits.malformed_state.allow(Instant::now()) {
                tracing::warn!(
                    slot = k,
                    expected,
                    found,
                    suppressed,
                    "malformed joint state dropped"
                );
            }
        }
        Answer::Waiting | Answer::NoController => {}
    }
}

fn read_error(
    k: usize,
    what: &str,
    error: &dyn std::fmt::Debug,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) {
    counters.read_errors += 1;
    if let Some(suppressed) = limits.read_error.allow(Instant::now()) {
        tracing::warn!(slot = k, what, error = ?error, suppressed, "a message did not deserialize: dropped");
    }
}
