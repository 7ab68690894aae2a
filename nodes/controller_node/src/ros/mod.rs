//! Everything of this node that touches ros2-client, one concern a file:
//! the process node `controller_process_<P>` and the loop (this file:
//! parameters, the batched lockstep endpoints `/lockstep/states` in and
//! `/lockstep/commands` out, the loop that blocks on the states and hands
//! every step to [`ControllerHost`]); rosters in and `ControllersReady` out
//! (`ready.rs`); one node per owned slot (`controller_<k>`, which copies
//! its slot's commands to `/robot_<k>/joint_commands` whenever someone
//! besides the physics node subscribes there) and what the physics node's
//! discovery data says (`endpoints.rs`); answering the states (`answer.rs`).
//! With `--lockstep per-robot` each `controller_<k>` instead subscribes to
//! its own `/robot_<k>/joint_states` and `/robot_<k>/direction` and answers
//! each stamp on `/robot_<k>/joint_commands`, the stamp in the command's
//! layout.

mod answer;
mod endpoints;
mod ready;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use msgs::topics;
use msgs::{ControllersReady, LockstepCommands, LockstepMode, LockstepStates, Roster};
use node_support::DdsSettings;
use node_support::node::{publisher, spin, subscription};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::dds::{Publisher, Subscription};
use ros2_client::{NodeName, ParameterValue};

use crate::host::ControllerHost;
use crate::pacing::RateLimit;

use answer::{answer_slots, answer_states};
use endpoints::{Observers, SlotEndpoints, slot_of_token};
use ready::{PollArgs, Readiness};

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
    /// The form of the lockstep.
    pub lockstep: LockstepMode,
    /// Slots whose command observers a roster's ready waits for.
    pub await_observers: msgs::Robots,
    /// Stop once the run's manager published the run's outcome.
    pub until_run_end: bool,
}

/// Problems seen by the loop that are logged at most once a second each.
struct Limits {
    pub(super) malformed_state: RateLimit,
    pub(super) non_finite_state: RateLimit,
    pub(super) read_error: RateLimit,
    pub(super) write_error: RateLimit,
}

/// Counts of transport-level failures.
#[derive(Debug, Default)]
struct TransportCounters {
    pub(super) read_errors: u64,
    pub(super) write_errors: u64,
    /// Rosters from a participant that is not the run's manager.
    pub(super) foreign_rosters: u64,
    /// States and directions from one that is not the run's physics node.
    pub(super) foreign_states: u64,
}

/// The batched lockstep endpoints of the process.
struct Lockstep {
    pub(super) states: Subscription<LockstepStates>,
    pub(super) commands: Publisher<LockstepCommands>,
    pub(super) process: u32,
}

/// Join DDS, host the controllers of the slots `host` owns, and serve
/// until `stop` is set.
pub fn run(
    settings: DdsSettings,
    params: &NodeParams,
    mut host: ControllerHost,
    stop: &AtomicBool,
) -> Result<()> {
    let context = node_support::make_context(settings)?;
    let name = format!("controller_process_{}", params.process);
    let options = node_support::read_only_options(
        vec![
            (
                "config",
                ParameterValue::String(params.config.clone()),
                "the experiment config file the process read",
            ),
            (
                "process",
                ParameterValue::Integer(params.process.into()),
                "this controller process's index: it hosts the slots k with k mod processes = process",
            ),
            (
                "processes",
                ParameterValue::Integer(params.processes.into()),
                "controller processes the slots are spread over",
            ),
            (
                "lockstep",
                ParameterValue::String(params.lockstep.name().into()),
                "how states and commands travel: batched (/lockstep/*) or per-robot (/robot_<k>/*)",
            ),
        ],
        "the controller process reads it once at start; restart it to change it",
        &crate::ROS_ARGS,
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
    let mut events = Events::with_capacity(64);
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

    let mut run_end = if params.until_run_end {
        Some(node_support::RunEnd::new(&mut process_node)?)
    } else {
        None
    };
    let mut readiness = Readiness::new(rosters, ready);
    let mut slots: BTreeMap<usize, SlotEndpoints> = BTreeMap::new();
    let mut observers = Observers::default();
    let mut counters = TransportCounters::default();
    let mut physics = answer::FromPhysics::new(&context);
    let mut limits = Limits {
        malformed_state: RateLimit::new(LOG_PERIOD),
        non_finite_state: RateLimit::new(LOG_PERIOD),
        read_error: RateLimit::new(LOG_PERIOD),
        write_error: RateLimit::new(LOG_PERIOD),
    };

    while !stop.load(Ordering::Relaxed) {
        match run_end.as_mut().and_then(|r| r.ended(&context)) {
            Some(node_support::Ended::Outcome(outcome)) => {
                tracing::info!(%outcome, "the run ended: stopping (--until-run-end)");
                break;
            }
            Some(node_support::Ended::ManagerGone) => anyhow::bail!(
                "the run's evolution manager is gone without the run's outcome (--until-run-end): \
                 stopping; resume the run on the manager's host and start this host again"
            ),
            None => {}
        }
        match params.lockstep {
            LockstepMode::Batched => answer_states(
                &lockstep,
                &slots,
                &mut host,
                &mut observers,
                &mut physics,
                &mut limits,
                &mut counters,
            ),
            LockstepMode::PerRobot => answer_slots(
                &mut slots,
                &mut host,
                &mut physics,
                &mut limits,
                &mut counters,
            ),
        }
        readiness.poll(
            Instant::now(),
            PollArgs {
                context: &context,
                process_node: &process_node,
                params,
                host: &mut host,
                slots: &mut slots,
                poll: &poll,
                observers: &mut observers,
                counters: &mut counters,
            },
        )?;

        // Block until states come (or the next look at the rosters).
        let until_rosters = readiness.until_next_poll();
        match poll.poll(&mut events, Some(until_rosters)) {
            Ok(()) => {
                // A quiet wait: look at every reader anyway (bounds the
                // cost of an event that was missed).
                let quiet = events.is_empty();
                for ep in slots.values_mut() {
                    if let Some(inputs) = ep.inputs.as_mut() {
                        inputs.ready |= quiet;
                    }
                }
                for event in &events {
                    if let Some(ep) = slot_of_token(event.token()).and_then(|k| slots.get_mut(&k))
                        && let Some(inputs) = ep.inputs.as_mut()
                    {
                        inputs.ready = true;
                    }
                }
            }
            Err(error) => {
                tracing::debug!(%error, "states poll");
                // Interrupted: look at every reader.
                for ep in slots.values_mut() {
                    if let Some(inputs) = ep.inputs.as_mut() {
                        inputs.ready = true;
                    }
                }
            }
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
        foreign_rosters = counters.foreign_rosters,
        foreign_states = counters.foreign_states,
        "stopping"
    );
    Ok(())
}
