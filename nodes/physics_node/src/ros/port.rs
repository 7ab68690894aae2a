//! The window runner's `ControlPort` over DDS: per control step, publish
//! the states, then wait for one command per slot (or its timeout).

use std::time::{Duration, Instant};

use arena::{N_JOINTS, TIMESTEP_NS};
use evolution::{EngineError, PortError, WindowSpec};
use msgs::{
    Clock, Header, JointState, LockstepMode, LockstepStates, Time, Vector3, Vector3Stamped,
};
use runner::ControlPort;
use tracing::{debug, info, warn};

use crate::lockstep::{SlotCommand, StepWait, classify_slot_command};

use super::control::DdsControl;

/// The longest a control step blocks waiting for commands before it
/// looks at every command reader anyway, the stop flag and the timeouts.
const WAIT_SLICE: Duration = Duration::from_millis(2);
/// How long a control step polls for commands without blocking: an
/// answer usually takes a few hundred microseconds, and waking from a
/// blocked poll adds tens of microseconds to each step.
const SPIN: Duration = Duration::from_micros(600);

impl ControlPort for DdsControl<'_> {
    fn begin(&mut self, spec: &WindowSpec<'_>) -> Result<(), EngineError> {
        self.n = spec.robots.len();
        if self.n > self.slots.len() {
            return Err(PortError::Refused(format!(
                "{} robots but endpoints for {} slots",
                self.n,
                self.slots.len()
            ))
            .into());
        }
        // Commands left from an earlier window belong to no step of this one.
        self.ready.fill(true);
        let mut leftovers: u64 = (0..self.slots.len()).map(|k| self.drain(k)).sum();
        while let Ok(Some(_)) = self.batch.commands.take() {
            leftovers += 1;
        }
        if leftovers > 0 {
            debug!(leftovers, "commands from before the window thrown away");
        }
        self.commanded = vec![!self.lockstep.only_attended; self.n];
        self.batched = vec![false; self.n];
        self.own_topics = (0..self.n)
            .map(|k| self.lockstep.mode == LockstepMode::PerRobot || self.external.contains(&k))
            .collect();
        let external: Vec<usize> = self
            .external
            .iter()
            .copied()
            .filter(|&k| k < self.n)
            .collect();
        if !external.is_empty() {
            info!(
                slots = ?external,
                "external slots: driven by whoever answers on their own topics"
            );
        }
        self.observed = vec![[false; 2]; self.n];
        self.observed_at = None;
        if self.lockstep.only_attended {
            return Ok(());
        }
        self.await_controllers()?;
        self.await_observers()
    }

    fn send(
        &mut self,
        step: u64,
        _t: f64,
        joints: &[[f64; N_JOINTS]],
        directions: &[[f64; 2]],
    ) -> Result<(), EngineError> {
        self.stopped()?;
        let n = self.n;
        self.collect(Duration::ZERO);
        // Commands for slots outside the roster are dropped and counted.
        for k in n..self.slots.len() {
            let extra = self.drain(k);
            if extra > 0 {
                self.counters.dropped += extra;
                if let Some(held_back) = self.malformed_log.allow(Instant::now()) {
                    warn!(
                        slot = k,
                        held_back, "command for a slot outside the roster dropped"
                    );
                }
            }
        }
        if self.lockstep.drop_stale {
            // Only attended slots: a command queued for a held slot is its
            // controller coming back, taken below as the slot's rejoin.
            // (On `/lockstep/commands` the stamp tells stale answers apart.)
            for k in 0..n {
                if self.commanded[k] {
                    let drained = self.drain(k);
                    if !self.batched[k] {
                        self.counters.stale += drained;
                    }
                }
            }
        }
        let publish_start = Instant::now();
        let stamp = Time::from_nanos(step * TIMESTEP_NS);
        if self.lockstep.mode == LockstepMode::Batched {
            let states = LockstepStates {
                stamp,
                joints: N_JOINTS as u32,
                position: joints[..n].iter().flatten().copied().collect(),
                direction_x: directions[..n].iter().map(|d| d[0]).collect(),
                direction_y: directions[..n].iter().map(|d| d[1]).collect(),
            };
            self.batch
                .states
                .publish(states)
                .map_err(|e| PortError::Transport(format!("publishing /lockstep/states: {e}")))?;
        }
        self.refresh_observed();
        for k in 0..n {
            let [observed_state, observed_direction] = self.observed[k];
            let state_seen = observed_state || self.own_topics[k];
            let direction_seen = observed_direction || self.own_topics[k];
            let header = Header {
                stamp,
                frame_id: String::new(),
            };
            let slot = &self.slots[k];
            if direction_seen {
                let dir = Vector3Stamped {
                    header: header.clone(),
                    vector: Vector3 {
                        x: directions[k][0],
                        y: directions[k][1],
                        z: 0.0,
                    },
                };
                slot.direction.publish(dir).map_err(|e| {
                    PortError::Transport(format!("publishing /robot_{k}/direction: {e}"))
                })?;
            }
            if state_seen {
                let state = JointState {
                    header,
                    name: self.names.clone(),
                    position: joints[k].to_vec(),
                    velocity: Vec::new(),
                    effort: Vec::new(),
                };
                slot.states.publish(state).map_err(|e| {
                    PortError::Transport(format!("publishing /robot_{k}/joint_states: {e}"))
                })?;
            }
        }
        let sent = Instant::now();
        self.timing.publish += sent - publish_start;
        self.sent = Some((stamp, sent));
        Ok(())
    }

    fn receive(&mut self, step: u64, targets: &mut [[f64; N_JOINTS]]) -> Result<(), EngineError> {
        let n = self.n;
        let (stamp, sent) = self.sent.take().ok_or_else(|| {
            PortError::Protocol(format!(
                "step {step}: commands taken before states were sent"
            ))
        })?;
        let wait_start = Instant::now();
        let expect: Vec<bool> = self.commanded[..n].to_vec();
        // Slots not waited for still take a command that is already there.
        for (k, target) in targets.iter_mut().enumerate().take(n) {
            if expect[k] {
                continue;
            }
            while let Some(Ok(cmd)) = self.take_slot(k) {
                match classify_slot_command(
                    &cmd.data,
                    cmd.answered_stamp(),
                    &stamp,
                    self.batched[k],
                ) {
                    SlotCommand::Copy => {}
                    // An answer to an earlier step: the slot's node is
                    // back, waited for from the next step on.
                    SlotCommand::Stale => {
                        self.counters.stale += 1;
                        self.commanded[k] = true;
                    }
                    SlotCommand::Answer(t) => {
                        *target = t;
                        self.commanded[k] = true;
                    }
                    SlotCommand::Malformed(e) => self.malformed(k, &e),
                }
            }
        }
        // The command timeout runs from when the states went out.
        let mut wait = StepWait::new(expect, sent);
        while !wait.done() {
            self.take_batches(stamp, &mut wait, targets);
            for (k, target) in targets.iter_mut().enumerate().take(n) {
                while wait.is_pending(k) {
                    match self.take_slot(k) {
                        Some(Ok(cmd)) => match classify_slot_command(
                            &cmd.data,
                            cmd.answered_stamp(),
                            &stamp,
                            self.batched[k],
                        ) {
                            SlotCommand::Copy => {}
                            // Not this step's answer.
                            SlotCommand::Stale => self.counters.stale += 1,
                            SlotCommand::Answer(t) => {
                                *target = t;
                                wait.answer(k);
                                self.commanded[k] = true;
                            }
                            SlotCommand::Malformed(e) => self.malformed(k, &e),
                        },
                        Some(Err(e)) => {
                            self.malformed(k, &e);
                            break;
                        }
                        None => break,
                    }
                }
            }
            if wait.done() {
                break;
            }
            let held = wait.tick(Instant::now(), &self.lockstep.rules, &mut self.counters);
            for &k in &held {
                self.commanded[k] = false;
            }
            if !held.is_empty()
                && let Some(held_back) = self.timeout_log.allow(Instant::now())
            {
                warn!(
                    step,
                    slots = ?held,
                    held_back,
                    timeouts = self.counters.timeouts,
                    "no command in time: holding the last targets"
                );
            }
            self.stopped()?;
            // Spin briefly (an answer takes a few hundred microseconds),
            // then block until a command reader has data; after a quiet
            // slice, look at every reader anyway.
            if wait_start.elapsed() < SPIN {
                std::thread::yield_now();
                self.collect(Duration::ZERO);
            } else if !self.collect(WAIT_SLICE) {
                self.ready.fill(true);
            }
        }
        self.timing.wait += wait_start.elapsed();
        self.timing.steps += 1;
        if self.clock_observed
            && let Err(e) = self.clock.publish(Clock { clock: stamp })
            && self.clock_log.allow(Instant::now()).is_some()
        {
            warn!(error = %e, "publishing /clock");
        }
        Ok(())
    }
}
