//! Rosters and readiness: every [`ROSTER_POLL`] the process takes the
//! rosters that came, applies the newest (decoding its slots' genomes and
//! making the nodes of new slots), and answers it with one
//! `ControllersReady` once the physics node's endpoints matched (or the
//! gate's timeout passed) and the awaited observers subscribe.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use anyhow::Result;
use msgs::{ControllersReady, LockstepMode, Roster};
use ros2_client::dds::rustdds::mio1::Poll;
use ros2_client::dds::{Node, Publisher, Subscription};

use crate::host::{ControllerHost, RosterPlan};
use crate::pacing::{GateDecision, MatchStatus, NEW_ENDPOINT_SETTLE, ReadyGate};

use super::endpoints::{
    Observers, SlotEndpoints, make_slots, observed_or_late, physics_status, physics_status_of_slot,
};
use super::{NodeParams, TransportCounters};

/// How often rosters and the ready gate are checked (also the longest the
/// loop blocks waiting for states): they are rare, the states are taken
/// as soon as they come.
const ROSTER_POLL: Duration = Duration::from_millis(5);

/// The process's roster reader, its `ControllersReady` writer and the gate
/// of the roster being readied.
pub(super) struct Readiness {
    pub(super) rosters: Subscription<Roster>,
    pub(super) ready: Publisher<ControllersReady>,
    gate: Option<ReadyGate>,
    last_poll: Option<Instant>,
    /// When slot nodes were last made (new endpoints need time to match).
    endpoints_made: Option<Instant>,
    /// The run's manager, the participant publishing the rosters: the
    /// rosters of anyone else are foreign.
    manager: node_support::RunPeer,
    foreign: node_support::Drops,
}

/// What a roster poll works on, borrowed from the loop.
pub(super) struct PollArgs<'a> {
    pub(super) context: &'a ros2_client::Context,
    pub(super) process_node: &'a Node,
    pub(super) params: &'a NodeParams,
    pub(super) host: &'a mut ControllerHost,
    pub(super) slots: &'a mut BTreeMap<usize, SlotEndpoints>,
    pub(super) poll: &'a Poll,
    pub(super) observers: &'a mut Observers,
    pub(super) counters: &'a mut TransportCounters,
}

impl Readiness {
    pub(super) fn new(rosters: Subscription<Roster>, ready: Publisher<ControllersReady>) -> Self {
        Self {
            rosters,
            ready,
            gate: None,
            last_poll: None,
            endpoints_made: Some(Instant::now()),
            manager: node_support::RunPeer::new("evolution manager", &msgs::topics::roster()),
            foreign: node_support::Drops::default(),
        }
    }

    /// How long until the next roster poll is due.
    pub(super) fn until_next_poll(&self) -> Duration {
        self.last_poll
            .map_or(Duration::ZERO, |t| ROSTER_POLL.saturating_sub(t.elapsed()))
    }

    /// At most every [`ROSTER_POLL`]: the rosters that came, then the
    /// ready gate.
    pub(super) fn poll(&mut self, now: Instant, args: PollArgs<'_>) -> Result<()> {
        if self
            .last_poll
            .is_some_and(|t| now.saturating_duration_since(t) < ROSTER_POLL)
        {
            return Ok(());
        }
        let PollArgs {
            context,
            process_node,
            params,
            host,
            slots,
            poll,
            observers,
            counters,
        } = args;
        self.last_poll = Some(now);
        let mut batch = Vec::new();
        loop {
            match self.rosters.take() {
                Ok(Some((roster, info))) => {
                    let writer = info.publisher_gid();
                    match self.manager.admit(context, writer) {
                        node_support::Admit::Known | node_support::Admit::Unclaimed => {
                            batch.push(roster)
                        }
                        node_support::Admit::New => {
                            // What came before is the old manager's.
                            batch.clear();
                            host.forget_windows();
                            batch.push(roster);
                        }
                        node_support::Admit::Foreign => {
                            counters.foreign_rosters += 1;
                            let who = node_support::peers::participant_of(writer);
                            self.foreign.foreign(
                                "/evolution/roster",
                                &node_support::peers::hex(&who),
                                "evolution manager",
                            );
                        }
                    }
                }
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
            make_slots(context, &plan, slots, params.lockstep, poll)?;
            if !plan.new_slots.is_empty() {
                self.endpoints_made = Some(Instant::now());
            }
            log_roster(&plan, host, counters);
            if let Some(old) = self.gate.take() {
                tracing::warn!(
                    window_seq = old.window_seq,
                    "a newer roster came before this window was ready: its ControllersReady is not sent"
                );
            }
            let settle = self.endpoints_made.map_or(Duration::ZERO, |t| {
                NEW_ENDPOINT_SETTLE.saturating_sub(t.elapsed())
            });
            self.gate = Some(ReadyGate::new(
                plan.window_seq,
                plan.owned.clone(),
                plan.ready.clone(),
                Instant::now(),
                settle,
            ));
        }
        if let Some(g) = &self.gate {
            // Batched: every slot is served over the process's lockstep
            // topics; per robot: over its own.
            let physics = physics_status(process_node);
            let decision = g.poll(Instant::now(), |k| {
                if !slots.contains_key(&k) {
                    MatchStatus::Unmatched {
                        physics_seen: false,
                    }
                } else if params.lockstep == LockstepMode::PerRobot {
                    physics_status_of_slot(process_node, k)
                } else {
                    physics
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
            let send =
                send && observed_or_late(g, &params.await_observers, observers, context, slots);
            if send {
                let msg = ControllersReady {
                    window_seq: g.window_seq,
                    process: params.process,
                    slots: g.ready.clone(),
                };
                match self.ready.publish(msg) {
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
                self.gate = None;
            }
        }
        Ok(())
    }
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
        foreign_rosters = counters.foreign_rosters,
        foreign_states = counters.foreign_states,
        "roster applied"
    );
}
