//! Answering the control steps: the batched `/lockstep/states` with one
//! `/lockstep/commands` of the process's slots, or per robot each slot's
//! own states and direction with its stamped `joint_commands`.

use std::collections::BTreeMap;
use std::time::Instant;

use msgs::{Float64MultiArray, LockstepCommands};

use crate::host::ControllerHost;
use crate::slots::Answer;

use super::endpoints::{Observers, SlotEndpoints};
use super::{Limits, Lockstep, STATES_DEPTH, TransportCounters};

/// The run's physics node, the participant publishing `/lockstep/states`:
/// states and directions from anyone else are foreign (dropped before
/// they reach a controller, whose state they would change).
pub(super) struct FromPhysics {
    context: ros2_client::Context,
    peer: node_support::RunPeer,
    drops: node_support::Drops,
}

impl FromPhysics {
    pub(super) fn new(context: &ros2_client::Context) -> Self {
        Self {
            context: context.clone(),
            peer: node_support::RunPeer::new("physics node", &msgs::topics::lockstep_states()),
            drops: node_support::Drops::default(),
        }
    }

    /// Whether a sample of `topic` by `writer` is the run's physics
    /// node's; anyone else's is counted.
    fn admits(
        &mut self,
        topic: &'static str,
        writer: ros2_client::Gid,
        counters: &mut TransportCounters,
    ) -> bool {
        let admitted = self.peer.admit(&self.context, writer).admitted();
        if !admitted {
            counters.foreign_states += 1;
            let who = node_support::peers::participant_of(writer);
            self.drops
                .foreign(topic, &node_support::peers::hex(&who), "physics node");
        }
        admitted
    }
}

/// Take every queued `/lockstep/states` and answer each with one
/// `/lockstep/commands` of this process's slots (copied per slot to the
/// observed `joint_commands`).
pub(super) fn answer_states(
    lockstep: &Lockstep,
    slots: &BTreeMap<usize, SlotEndpoints>,
    host: &mut ControllerHost,
    observers: &mut Observers,
    physics: &mut FromPhysics,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) {
    loop {
        let msg = match lockstep.states.take() {
            Ok(Some((_, info)))
                if !physics.admits("/lockstep/states", info.publisher_gid(), counters) =>
            {
                continue;
            }
            Ok(Some((msg, _))) => msg,
            Ok(None) => break,
            Err(error) => {
                read_error("lockstep states", &error, limits, counters);
                break;
            }
        };
        observers.refresh(&physics.context, slots);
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

/// Per-robot lockstep: take every slot's queued states and directions and
/// answer each slot whose two halves of one stamp are in, on its
/// `joint_commands` with that stamp.
pub(super) fn answer_slots(
    slots: &mut BTreeMap<usize, SlotEndpoints>,
    host: &mut ControllerHost,
    physics: &mut FromPhysics,
    limits: &mut Limits,
    counters: &mut TransportCounters,
) {
    for (&k, ep) in slots.iter_mut() {
        let Some(inputs) = ep.inputs.as_mut() else {
            continue;
        };
        if !inputs.ready {
            continue;
        }
        // Bounded: a flood cannot hold the loop here for ever (the slot
        // stays ready, so the rest is read next time). The newest sample
        // of each topic is the step's (physics sends one a step).
        let mut drained = 0;
        for _ in 0..STATES_DEPTH {
            match inputs.direction.take() {
                Ok(Some((_, info)))
                    if !physics.admits("direction", info.publisher_gid(), counters) => {}
                Ok(Some((d, _))) => {
                    inputs.dir = Some((d.header.stamp, [d.vector.x, d.vector.y]));
                }
                Ok(None) => {
                    drained += 1;
                    break;
                }
                Err(error) => read_error("direction", &error, limits, counters),
            }
        }
        for _ in 0..STATES_DEPTH {
            match inputs.states.take() {
                Ok(Some((_, info)))
                    if !physics.admits("joint_states", info.publisher_gid(), counters) => {}
                Ok(Some((st, _))) => inputs.state = Some((st.header.stamp, st.position)),
                Ok(None) => {
                    drained += 1;
                    break;
                }
                Err(error) => read_error("joint states", &error, limits, counters),
            }
        }
        if drained == 2 {
            inputs.ready = false;
        }
        let (Some((ts, _)), Some((td, _))) = (&inputs.state, &inputs.dir) else {
            continue;
        };
        if ts != td {
            continue; // the other half of the newer stamp is on its way
        }
        let Some((stamp, position)) = inputs.state.take() else {
            continue;
        };
        let Some((_, direction)) = inputs.dir.take() else {
            continue;
        };
        match host.on_slot(k, stamp, &position, direction) {
            Some(Answer::Command(targets)) => {
                if position.iter().any(|p| !p.is_finite())
                    && let Some(suppressed) = limits.non_finite_state.allow(Instant::now())
                {
                    tracing::warn!(
                        slot = k,
                        stamp_ns = stamp.nanos(),
                        suppressed,
                        "joint states hold non-finite positions: they enter the controller as 0"
                    );
                }
                let msg = Float64MultiArray::joints_answering(targets.to_vec(), stamp);
                if let Err(error) = ep.commands.publish(msg) {
                    counters.write_errors += 1;
                    if let Some(suppressed) = limits.write_error.allow(Instant::now()) {
                        tracing::error!(slot = k, error = ?error, suppressed, "publishing a joint command failed");
                    }
                }
            }
            Some(Answer::Malformed { expected, found }) => {
                if let Some(suppressed) = limits.malformed_state.allow(Instant::now()) {
                    tracing::warn!(
                        slot = k,
                        stamp_ns = stamp.nanos(),
                        expected,
                        found,
                        suppressed,
                        "malformed joint states dropped"
                    );
                }
            }
            Some(Answer::NoController) | None => {}
        }
    }
}

pub(super) fn read_error(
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
