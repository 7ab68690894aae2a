//! [`DdsControl`], the lockstep state of one window over DDS: which slots
//! are waited for, taking commands from `/lockstep/commands` and the
//! slots' own topics, who observes, and waiting for controllers and
//! observers to match. Its `ControlPort` is `port.rs`.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use arena::{JOINT_NAMES, N_JOINTS};
use evolution::{EngineError, PortError};
use msgs::{Clock, Float64MultiArray, LockstepCommands, LockstepMode, Time};
use ros2_client::dds::rustdds::mio1::{Events, Poll};
use ros2_client::{Node, Publisher};
use tracing::{debug, warn};

use crate::lockstep::{Counters, RateLimit, StepWait, WaitRules, split_commands};

use super::endpoints::{Batch, Slot, subscribed};

/// How often a window re-checks which per-slot topics have subscribers
/// (messages on a topic nobody reads are not sent at all).
const OBSERVERS_EVERY: Duration = Duration::from_millis(100);

/// How the lockstep treats the slots.
#[derive(Debug, Clone)]
pub(super) struct Lockstep {
    pub(super) rules: WaitRules,
    pub(super) match_timeout: Duration,
    /// Slots whose `joint_states` must have a subscriber before a window's
    /// first step (a recorder's, `--await-observers`), waited for at most
    /// `match_timeout`.
    pub(super) await_observers: msgs::Robots,
    /// Wait only for slots that have sent a command before (demo: an
    /// unattended slot costs nothing, and the first command of a slot is
    /// taken whenever it comes). Also skips the endpoint-matching wait.
    pub(super) only_attended: bool,
    /// Throw away commands queued before a step's states go out: they
    /// answer an earlier step that timed out (never in demo, whose peers
    /// publish at their own pace).
    pub(super) drop_stale: bool,
    /// Batched or per robot.
    pub(super) mode: LockstepMode,
}

/// Where the lockstep time of a window went.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Timing {
    /// Control steps.
    pub(super) steps: u64,
    /// Publishing directions and joint states.
    pub(super) publish: Duration,
    /// Of which: looking which per-slot topics have subscribers.
    pub(super) observers: Duration,
    /// Waiting for (and taking) the commands.
    pub(super) wait: Duration,
}

/// The lockstep [`ControlPort`] over DDS: per control step it publishes
/// every slot's direction and joint state in one `/lockstep/states` (and
/// on each slot's `direction` and `joint_states` topics, to whoever
/// subscribes), then collects one command per slot, from
/// `/lockstep/commands` or from the slot's `joint_commands`.
pub(super) struct DdsControl<'a> {
    pub(super) node: &'a Node,
    /// `/clock`, published once a control step has its commands: the
    /// lockstep messages do not queue behind its deliveries.
    pub(super) clock: &'a Publisher<Clock>,
    pub(super) batch: &'a Batch,
    pub(super) slots: &'a [Slot],
    pub(super) poll: &'a mut Poll,
    pub(super) events: Events,
    /// Per poll token (`/lockstep/commands`, then slot k at k + 1): the
    /// reader may hold data. Set by its poll event, cleared only when a
    /// take finds the reader empty.
    pub(super) ready: Vec<bool>,
    pub(super) lockstep: Lockstep,
    pub(super) stop: &'a AtomicBool,
    /// Slots of the current window.
    pub(super) n: usize,
    /// Per slot: the step waits for its command. In a window every slot
    /// starts attended (demo: none); a slot that was held after a timeout
    /// is no longer waited for — its last targets stay — until a command of
    /// its comes again (a restarted controller rejoins), so a dead
    /// controller costs one timeout, not one per step.
    pub(super) commanded: Vec<bool>,
    /// Per slot: answered on `/lockstep/commands` in this window. A
    /// well-formed command on its `joint_commands` is then the copy its
    /// controller publishes for observers, not an answer.
    pub(super) batched: Vec<bool>,
    /// Per slot: served over its own topics, whoever listens (every slot
    /// in the per-robot lockstep; the config's external slots in either).
    pub(super) own_topics: Vec<bool>,
    /// The config's external slots.
    pub(super) external: &'a [usize],
    /// Per slot: `joint_states` and `direction` have a subscriber (only
    /// then are they published), and when that was last looked at.
    pub(super) observed: Vec<[bool; 2]>,
    pub(super) observed_at: Option<Instant>,
    /// `/clock` has a subscriber (looked at with the slots' topics): only
    /// then is it published at every control step. Nobody in the
    /// ecosystem itself subscribes (its nodes do not use sim time), so a
    /// run without a clock reader saves a write and a wake-up of the DDS
    /// event loop per step; a window's last `/clock` is always published.
    pub(super) clock_observed: bool,
    pub(super) clock_known: Cell<bool>,
    /// The stamp of the states last sent and when: the step whose
    /// commands `receive` waits for.
    pub(super) sent: Option<(Time, Instant)>,
    pub(super) timing: Timing,
    pub(super) counters: Counters,
    pub(super) names: Vec<String>,
    pub(super) malformed_log: RateLimit,
    pub(super) timeout_log: RateLimit,
    pub(super) clock_log: RateLimit,
    /// Who may command each slot (a run's windows); `None`: anyone (the
    /// demo).
    pub(super) owners: Option<&'a mut super::owners::SlotOwners>,
}

impl<'a> DdsControl<'a> {
    pub(super) fn new(
        node: &'a Node,
        clock: &'a Publisher<Clock>,
        batch: &'a Batch,
        slots: &'a [Slot],
        poll: &'a mut Poll,
        lockstep: Lockstep,
        stop: &'a AtomicBool,
    ) -> Self {
        Self {
            node,
            clock,
            batch,
            slots,
            poll,
            events: Events::with_capacity(256),
            ready: vec![true; slots.len() + 1],
            lockstep,
            stop,
            n: 0,
            commanded: Vec::new(),
            batched: Vec::new(),
            own_topics: Vec::new(),
            external: &[],
            observed: Vec::new(),
            observed_at: None,
            clock_observed: false,
            clock_known: Cell::new(false),
            sent: None,
            timing: Timing::default(),
            counters: Counters::default(),
            names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            malformed_log: RateLimit::new(Duration::from_secs(1)),
            timeout_log: RateLimit::new(Duration::from_secs(1)),
            clock_log: RateLimit::new(Duration::from_secs(1)),
            owners: None,
        }
    }

    /// Take each slot's commands only from the writers `owners` allows.
    pub(super) fn with_owners(mut self, owners: Option<&'a mut super::owners::SlotOwners>) -> Self {
        self.owners = owners;
        self
    }

    /// Whether `writer` may command slot `k`; a refused command is
    /// counted.
    fn may_command(&mut self, k: usize, writer: ros2_client::Gid) -> bool {
        let external = self.external.contains(&k);
        let allowed = self
            .owners
            .as_deref_mut()
            .is_none_or(|o| o.may_command(k, external, writer));
        if !allowed {
            self.counters.dropped += 1;
            self.counters.foreign += 1;
        }
        allowed
    }

    /// The config's external slots (none by default).
    pub(super) fn with_external(mut self, external: &'a [usize]) -> Self {
        self.external = external;
        self
    }

    pub(super) fn stopped(&self) -> Result<(), EngineError> {
        if self.stop.load(Ordering::Relaxed) {
            Err(PortError::Interrupted.into())
        } else {
            Ok(())
        }
    }

    pub(super) fn matched(&self, k: usize) -> [bool; 3] {
        self.slots[k].matched(self.node)
    }

    /// Mark the readers that got data since the last look, waiting up to
    /// `timeout` for one; whether any did.
    pub(super) fn collect(&mut self, timeout: Duration) -> bool {
        if let Err(e) = self.poll.poll(&mut self.events, Some(timeout)) {
            // Interrupted: look at every reader.
            debug!(error = %e, "command poll");
            self.ready.fill(true);
            return true;
        }
        let mut any = false;
        for event in &self.events {
            if let Some(r) = self.ready.get_mut(event.token().0) {
                *r = true;
                any = true;
            }
        }
        any
    }

    /// The next command queued on slot `k`'s `joint_commands`, if its
    /// reader may hold one.
    pub(super) fn take_slot(&mut self, k: usize) -> Option<Result<Float64MultiArray, String>> {
        if !self.ready[k + 1] {
            return None;
        }
        loop {
            match self.slots[k].commands.take() {
                // Not this slot's writer: counted, and on to the next.
                Ok(Some((_, info))) if !self.may_command(k, info.publisher_gid()) => {}
                Ok(Some((cmd, _))) => return Some(Ok(cmd)),
                Ok(None) => {
                    self.ready[k + 1] = false;
                    return None;
                }
                Err(e) => return Some(Err(e.to_string())),
            }
        }
    }

    /// Empty slot `k`'s command queue; returns how many commands it held.
    pub(super) fn drain(&mut self, k: usize) -> u64 {
        let mut n = 0;
        while let Some(Ok(_)) = self.take_slot(k) {
            n += 1;
        }
        n
    }

    /// Take every `/lockstep/commands` sample queued: the targets of the
    /// step stamped `stamp`.
    pub(super) fn take_batches(
        &mut self,
        stamp: Time,
        wait: &mut StepWait,
        targets: &mut [[f64; N_JOINTS]],
    ) -> bool {
        let mut got = false;
        while self.ready[0] {
            match self.batch.commands.take() {
                Ok(Some((msg, info))) => {
                    got = true;
                    self.on_batch(&msg, info.publisher_gid(), stamp, wait, targets);
                }
                Ok(None) => self.ready[0] = false,
                Err(e) => {
                    self.malformed_batch(None, &e);
                    break;
                }
            }
        }
        got
    }

    /// One process's answers: each well-formed slot command of this
    /// step's stamp answers its slot (or brings back a held slot); a
    /// sample of an older stamp answers an earlier step that timed out and
    /// only marks its slots as attended again.
    pub(super) fn on_batch(
        &mut self,
        msg: &LockstepCommands,
        writer: ros2_client::Gid,
        stamp: Time,
        wait: &mut StepWait,
        targets: &mut [[f64; N_JOINTS]],
    ) {
        let fresh = msg.stamp == stamp;
        if !fresh {
            self.counters.stale += 1;
        }
        let commands = match split_commands(&msg.slots, &msg.data) {
            Ok(c) => c,
            Err(e) => {
                self.malformed_batch(Some(msg.process), &e);
                return;
            }
        };
        for (k, command) in commands {
            if k >= self.n {
                self.counters.dropped += 1;
                if let Some(held_back) = self.malformed_log.allow(Instant::now()) {
                    warn!(
                        slot = k,
                        process = msg.process,
                        held_back,
                        "command for a slot outside the roster dropped"
                    );
                }
                continue;
            }
            if !self.may_command(k, writer) {
                continue;
            }
            match command {
                Ok(t) => {
                    self.batched[k] = true;
                    if fresh && (wait.answer(k) || !self.commanded[k]) {
                        targets[k] = t;
                    }
                    self.commanded[k] = true;
                }
                Err(e) => self.malformed(k, &e),
            }
        }
    }

    pub(super) fn malformed_batch(&mut self, process: Option<u32>, why: &dyn std::fmt::Display) {
        self.counters.dropped += 1;
        if let Some(held_back) = self.malformed_log.allow(Instant::now()) {
            warn!(
                ?process,
                held_back,
                dropped = self.counters.dropped,
                "/lockstep/commands sample dropped: {why}"
            );
        }
    }

    pub(super) fn malformed(&mut self, k: usize, why: &dyn std::fmt::Display) {
        self.counters.dropped += 1;
        if let Some(held_back) = self.malformed_log.allow(Instant::now()) {
            warn!(
                slot = k,
                held_back,
                dropped = self.counters.dropped,
                "command dropped: {why}"
            );
        }
    }

    /// Look again (at most every [`OBSERVERS_EVERY`]) which slots'
    /// `joint_states` and `direction` have subscribers.
    pub(super) fn refresh_observed(&mut self) {
        let now = Instant::now();
        if self
            .observed_at
            .is_some_and(|t| now.saturating_duration_since(t) < OBSERVERS_EVERY)
        {
            return;
        }
        self.observed_at = Some(now);
        for k in 0..self.n {
            let [states, direction, _] = self.matched(k);
            self.observed[k] = [states, direction];
        }
        self.clock_observed = subscribed(&self.clock_known, self.clock, self.node);
        self.timing.observers += now.elapsed();
    }

    /// Waits (at most the match timeout) until the `joint_states` of every
    /// slot of the window in `--await-observers` has a subscriber, so a
    /// recorder that subscribed to them at this window's roster stores the
    /// window from its first step.
    pub(super) fn await_observers(&mut self) -> Result<(), EngineError> {
        let want: Vec<usize> = (0..self.n)
            .filter(|&k| self.lockstep.await_observers.covers(k))
            .collect();
        let t0 = Instant::now();
        loop {
            self.stopped()?;
            let missing: Vec<usize> = want
                .iter()
                .copied()
                .filter(|&k| !self.matched(k)[0])
                .collect();
            if missing.is_empty() {
                break;
            }
            if t0.elapsed() >= self.lockstep.match_timeout {
                warn!(
                    slots = ?missing,
                    "no subscriber on these slots' joint_states (--await-observers): the window starts without them"
                );
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        // The first step looks again at who observes.
        self.observed_at = None;
        Ok(())
    }

    /// Waits (at most the match timeout) until every slot is served.
    pub(super) fn await_controllers(&mut self) -> Result<(), EngineError> {
        let t0 = Instant::now();
        loop {
            self.stopped()?;
            // A slot is served by a controller process on the batched
            // topics or by a peer on its own topics (per-robot lockstep and
            // external slots: only there). An external node need not read
            // the direction (an open-loop gait does not).
            let batch =
                self.lockstep.mode == LockstepMode::Batched && self.batch.matched(self.node);
            let unmatched: Vec<usize> = (0..self.n)
                .filter(|&k| {
                    let [state, direction, command] = self.matched(k);
                    let served = state && command && (direction || self.external.contains(&k));
                    (self.own_topics[k] || !batch) && !served
                })
                .collect();
            if unmatched.is_empty() {
                debug!(
                    slots = self.n,
                    batch,
                    ms = t0.elapsed().as_millis() as u64,
                    "every slot matched"
                );
                return Ok(());
            }
            if t0.elapsed() >= self.lockstep.match_timeout {
                for &k in &unmatched {
                    let [state, direction, command] = self.matched(k);
                    warn!(
                        slot = k,
                        state_subscriber = state,
                        direction_subscriber = direction,
                        command_publisher = command,
                        lockstep_topics = batch,
                        "slot endpoints did not match; its commands will time out"
                    );
                }
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}
