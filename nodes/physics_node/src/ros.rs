//! Everything of the physics node that touches DDS (ros2-client): the
//! node `/physics` and its parameters, its endpoints (evolution topics,
//! `/clock`, `/arena/poses`, `/arena/markers`, and per arena slot the
//! `joint_states` and `direction` publishers and the `joint_commands`
//! subscription, created when a roster first needs the slot and kept for
//! the process), the batched lockstep topics `/lockstep/states` and
//! `/lockstep/commands`, the serving loop, and [`DdsControl`], the
//! lockstep `ControlPort` of the window runner. Slots are served over the
//! batched topics or, with `--lockstep per-robot` and for the config's
//! external slots, over their own topics (commands stamped with the step
//! they answer).

use std::cell::Cell;
use std::collections::HashSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use arena::{Arena, JOINT_NAMES, N_JOINTS, Spawn, TIMESTEP, TIMESTEP_NS};
use evolution::{EngineError, Evaluate, WindowOutcome, WindowRobot, WindowSpec};
use futures::FutureExt as _;
use msgs::topics::{self, control_qos, evolution_qos, lockstep_commands_qos, stream_qos};
use msgs::{
    Clock, EvalRequest, EvalResult, Float64MultiArray, Header, JointState, LockstepCommands,
    LockstepMode, LockstepStates, MarkerArray, Pose, PoseArray, Roster, Time, Vector3,
    Vector3Stamped, WindowEnd, WindowStart,
};
use neat::Genome;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::{Node, NodeName, NodeOptions, ParameterValue, Publisher, Subscription};
use runner::{ControlPort, LocalEvaluator, WindowRunner};
use tracing::{debug, error, info, warn};

use crate::lockstep::{Counters, RateLimit, StepWait, WaitRules, check_command, split_commands};
use crate::markers::{self, RobotMark};
use crate::protocol::{Gate, ParsedRoster, WindowGate, parse_eval_request, window_end};
use crate::{Demo, Settings};

/// `/arena/poses` goes out every this many physics steps.
const POSES_EVERY: u64 = msgs::topics::ARENA_POSES_EVERY_STEPS;
/// How long the idle serving loop sleeps between looks at its topics.
const IDLE: Duration = Duration::from_millis(2);
/// The longest a control step blocks waiting for commands before it
/// looks at every command reader anyway, the stop flag and the timeouts.
const WAIT_SLICE: Duration = Duration::from_millis(2);
/// How long a control step polls for commands without blocking: an
/// answer usually takes a few hundred microseconds, and waking from a
/// blocked poll adds tens of microseconds to each step.
const SPIN: Duration = Duration::from_micros(600);
/// How often a window re-checks which per-slot topics have subscribers
/// (messages on a topic nobody reads are not sent at all).
const OBSERVERS_EVERY: Duration = Duration::from_millis(100);
/// The poll token of `/lockstep/commands`; slot k's `joint_commands` is
/// token k + 1.
const BATCH_TOKEN: Token = Token(0);

/// Whether `probe` (a ros2-client match future run once) or, once that
/// has matched, `count` says that the endpoint has a matched peer.
fn matched_now(known: &Cell<bool>, count: &dyn Fn() -> usize, probe: &dyn Fn() -> bool) -> bool {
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
fn subscribed<M: serde::Serialize>(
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
fn published<M: 'static>(known: &Cell<bool>, subscription: &Subscription<M>, node: &Node) -> bool {
    matched_now(known, &|| subscription.get_publisher_count(node), &|| {
        subscription
            .wait_for_publisher(node)
            .now_or_never()
            .is_some()
    })
}

/// The endpoints of one arena slot.
struct Slot {
    states: Publisher<JointState>,
    direction: Publisher<Vector3Stamped>,
    commands: Subscription<Float64MultiArray>,
    /// Each endpoint (states, direction, commands) has matched once, so
    /// ros2-client knows it and its match count can be read (before the
    /// first match that lookup logs an error).
    known: [Cell<bool>; 3],
}

impl Slot {
    /// Whether each of the slot's endpoints has a matched peer now.
    fn matched(&self, node: &Node) -> [bool; 3] {
        [
            subscribed(&self.known[0], &self.states, node),
            subscribed(&self.known[1], &self.direction, node),
            published(&self.known[2], &self.commands, node),
        ]
    }
}

/// The batched lockstep endpoints: every slot's states in one message,
/// each controller process's commands in one message.
struct Batch {
    states: Publisher<LockstepStates>,
    commands: Subscription<LockstepCommands>,
    /// As [`Slot::known`], for `states` and `commands`.
    known: [Cell<bool>; 2],
}

impl Batch {
    /// Whether a controller process is matched on both topics.
    fn matched(&self, node: &Node) -> bool {
        subscribed(&self.known[0], &self.states, node)
            && published(&self.known[1], &self.commands, node)
    }
}

/// The node and its endpoints.
struct Physics {
    node: Node,
    clock: Publisher<Clock>,
    poses: Publisher<PoseArray>,
    markers: Publisher<MarkerArray>,
    batch: Batch,
    slots: Vec<Slot>,
    /// Wakes a waiting control step when a command reader has data.
    poll: Poll,
}

impl Physics {
    fn new(mut node: Node) -> anyhow::Result<Self> {
        let mut commands = msgs::node::subscription(
            &mut node,
            &topics::lockstep_commands(),
            &lockstep_commands_qos(),
        )?;
        let poll = Poll::new().context("creating the command poll")?;
        poll.registry()
            .register(&mut commands, BATCH_TOKEN, Interest::READABLE)
            .context("registering /lockstep/commands")?;
        Ok(Self {
            clock: msgs::node::publisher(&mut node, &topics::clock(), &stream_qos())?,
            poses: msgs::node::publisher(&mut node, &topics::arena_poses(), &stream_qos())?,
            markers: msgs::node::publisher(&mut node, &topics::arena_markers(), &stream_qos())?,
            batch: Batch {
                states: msgs::node::publisher(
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
        })
    }

    /// Create the endpoints of slots up to `n` (kept for the process, so
    /// the controllers' endpoints stay matched across generations).
    fn ensure_slots(&mut self, n: usize) -> anyhow::Result<()> {
        let qos = control_qos();
        while self.slots.len() < n {
            let k = self.slots.len();
            let mut commands =
                msgs::node::subscription(&mut self.node, &topics::joint_commands(k), &qos)?;
            self.poll
                .registry()
                .register(&mut commands, Token(k + 1), Interest::READABLE)
                .with_context(|| format!("registering /robot_{k}/joint_commands"))?;
            let slot = Slot {
                states: msgs::node::publisher(&mut self.node, &topics::joint_states(k), &qos)?,
                direction: msgs::node::publisher(&mut self.node, &topics::direction(k), &qos)?,
                commands,
                known: Default::default(),
            };
            self.slots.push(slot);
            debug!(slot = k, "slot endpoints created");
        }
        Ok(())
    }

    /// Run one window: endpoints for its slots, the lockstep control
    /// (which also publishes `/clock` at each control step, once the
    /// step's commands are in), and `/arena/poses`, `/arena/markers` and
    /// the window's last `/clock` after the physics steps.
    fn run_window(
        &mut self,
        runner: &mut WindowRunner,
        spec: &WindowSpec<'_>,
        config: &config::ExperimentConfig,
        lockstep: Lockstep,
        realtime: bool,
        stop: &AtomicBool,
    ) -> (Result<WindowOutcome, EngineError>, Counters) {
        let last_step = (config.window.duration_s / TIMESTEP).round() as u64;
        if let Err(e) = self.ensure_slots(spec.robots.len()) {
            return (
                Err(EngineError::Port(format!("{e:#}"))),
                Counters::default(),
            );
        }
        let Physics {
            node,
            clock,
            poses,
            markers: marker_pub,
            batch,
            slots,
            poll,
        } = self;
        let view = markers::View {
            world: [config.world.width, config.world.height],
            zone_radius: config.zones.radius,
            zones: spec.zones,
        };
        let mut control = DdsControl::new(node, clock, batch, slots, poll, lockstep, stop)
            .with_external(&config.slots.external);
        let mut pub_errors = RateLimit::new(Duration::from_secs(1));
        let started = Instant::now();
        let mut observe = |step: u64, arena: &Arena| {
            let stamp = Time::from_nanos(step * TIMESTEP_NS);
            if step == last_step
                && let Err(e) = clock.publish(Clock { clock: stamp })
                && pub_errors.allow(Instant::now()).is_some()
            {
                warn!(error = %e, "publishing /clock");
            }
            if step.is_multiple_of(POSES_EVERY) {
                let poses_now = (0..arena.len())
                    .filter_map(|i| arena.pose(i).ok())
                    .map(|p| Pose::planar(p.x, p.y, p.yaw))
                    .collect();
                let msg = PoseArray {
                    header: Header {
                        stamp,
                        frame_id: "arena".into(),
                    },
                    poses: poses_now,
                };
                if let Err(e) = poses.publish(msg)
                    && pub_errors.allow(Instant::now()).is_some()
                {
                    warn!(error = %e, "publishing /arena/poses");
                }
            }
            if markers::due(step) {
                let robots = spec.robots.iter().enumerate().map(|(i, r)| {
                    let s = arena.state(i).unwrap_or_default();
                    RobotMark {
                        id: r.id,
                        position: [s.x, s.y, s.z],
                        yaw: s.yaw,
                    }
                });
                let msg = markers::arena_markers(stamp, &view, robots);
                if let Err(e) = marker_pub.publish(msg)
                    && pub_errors.allow(Instant::now()).is_some()
                {
                    warn!(error = %e, "publishing /arena/markers");
                }
            }
            if realtime {
                let due = started + Duration::from_secs_f64(step as f64 * TIMESTEP);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
        };
        let result = runner.run(spec, &mut control, &mut observe);
        let t = control.timing;
        let per_step = |d: Duration| d.as_secs_f64() * 1e6 / t.steps.max(1) as f64;
        debug!(
            control_steps = t.steps,
            publish_us = per_step(t.publish),
            observers_us = per_step(t.observers),
            wait_us = per_step(t.wait),
            total_s = started.elapsed().as_secs_f64(),
            "lockstep timing per control step"
        );
        (result, control.counters)
    }
}

/// How the lockstep treats the slots.
#[derive(Debug, Clone)]
struct Lockstep {
    rules: WaitRules,
    match_timeout: Duration,
    /// Slots whose `joint_states` must have a subscriber before a window's
    /// first step (a recorder's, `--await-observers`), waited for at most
    /// `match_timeout`.
    await_observers: msgs::Robots,
    /// Wait only for slots that have sent a command before (demo: an
    /// unattended slot costs nothing, and the first command of a slot is
    /// taken whenever it comes). Also skips the endpoint-matching wait.
    only_attended: bool,
    /// Throw away commands queued before a step's states go out: they
    /// answer an earlier step that timed out (never in demo, whose peers
    /// publish at their own pace).
    drop_stale: bool,
    /// Batched or per robot.
    mode: LockstepMode,
}

/// Where the lockstep time of a window went.
#[derive(Debug, Clone, Copy, Default)]
struct Timing {
    /// Control steps.
    steps: u64,
    /// Publishing directions and joint states.
    publish: Duration,
    /// Of which: looking which per-slot topics have subscribers.
    observers: Duration,
    /// Waiting for (and taking) the commands.
    wait: Duration,
}

/// The lockstep [`ControlPort`] over DDS: per control step it publishes
/// every slot's direction and joint state in one `/lockstep/states` (and
/// on each slot's `direction` and `joint_states` topics, to whoever
/// subscribes), then collects one command per slot, from
/// `/lockstep/commands` or from the slot's `joint_commands`.
struct DdsControl<'a> {
    node: &'a Node,
    /// `/clock`, published once a control step has its commands: the
    /// lockstep messages do not queue behind its deliveries.
    clock: &'a Publisher<Clock>,
    batch: &'a Batch,
    slots: &'a [Slot],
    poll: &'a mut Poll,
    events: Events,
    /// Per poll token (`/lockstep/commands`, then slot k at k + 1): the
    /// reader may hold data. Set by its poll event, cleared only when a
    /// take finds the reader empty.
    ready: Vec<bool>,
    lockstep: Lockstep,
    stop: &'a AtomicBool,
    /// Slots of the current window.
    n: usize,
    /// Per slot: the step waits for its command. In a window every slot
    /// starts attended (demo: none); a slot that was held after a timeout
    /// is no longer waited for — its last targets stay — until a command of
    /// its comes again (a restarted controller rejoins), so a dead
    /// controller costs one timeout, not one per step.
    commanded: Vec<bool>,
    /// Per slot: answered on `/lockstep/commands` in this window. A
    /// well-formed command on its `joint_commands` is then the copy its
    /// controller publishes for observers, not an answer.
    batched: Vec<bool>,
    /// Per slot: served over its own topics, whoever listens (every slot
    /// in the per-robot lockstep; the config's external slots in either).
    own_topics: Vec<bool>,
    /// The config's external slots.
    external: &'a [usize],
    /// Per slot: `joint_states` and `direction` have a subscriber (only
    /// then are they published), and when that was last looked at.
    observed: Vec<[bool; 2]>,
    observed_at: Option<Instant>,
    /// `/clock` has a subscriber (looked at with the slots' topics): only
    /// then is it published at every control step. Nobody in the
    /// ecosystem itself subscribes (its nodes do not use sim time), so a
    /// run without a clock reader saves a write and a wake-up of the DDS
    /// event loop per step; a window's last `/clock` is always published.
    clock_observed: bool,
    clock_known: Cell<bool>,
    /// The stamp of the states last sent and when: the step whose
    /// commands `receive` waits for.
    sent: Option<(Time, Instant)>,
    timing: Timing,
    counters: Counters,
    names: Vec<String>,
    malformed_log: RateLimit,
    timeout_log: RateLimit,
    clock_log: RateLimit,
}

impl<'a> DdsControl<'a> {
    fn new(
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
        }
    }

    /// The config's external slots (none by default).
    fn with_external(mut self, external: &'a [usize]) -> Self {
        self.external = external;
        self
    }

    fn stopped(&self) -> Result<(), EngineError> {
        if self.stop.load(Ordering::Relaxed) {
            Err(EngineError::Port("interrupted by a signal".into()))
        } else {
            Ok(())
        }
    }

    fn matched(&self, k: usize) -> [bool; 3] {
        self.slots[k].matched(self.node)
    }

    /// Mark the readers that got data since the last look, waiting up to
    /// `timeout` for one; whether any did.
    fn collect(&mut self, timeout: Duration) -> bool {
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
    fn take_slot(&mut self, k: usize) -> Option<Result<Float64MultiArray, String>> {
        if !self.ready[k + 1] {
            return None;
        }
        match self.slots[k].commands.take() {
            Ok(Some((cmd, _))) => Some(Ok(cmd)),
            Ok(None) => {
                self.ready[k + 1] = false;
                None
            }
            Err(e) => Some(Err(e.to_string())),
        }
    }

    /// Empty slot `k`'s command queue; returns how many commands it held.
    fn drain(&mut self, k: usize) -> u64 {
        let mut n = 0;
        while let Some(Ok(_)) = self.take_slot(k) {
            n += 1;
        }
        n
    }

    /// Take every `/lockstep/commands` sample queued: the targets of the
    /// step stamped `stamp`.
    fn take_batches(
        &mut self,
        stamp: Time,
        wait: &mut StepWait,
        targets: &mut [[f64; N_JOINTS]],
    ) -> bool {
        let mut got = false;
        while self.ready[0] {
            match self.batch.commands.take() {
                Ok(Some((msg, _))) => {
                    got = true;
                    self.on_batch(&msg, stamp, wait, targets);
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
    fn on_batch(
        &mut self,
        msg: &LockstepCommands,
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

    fn malformed_batch(&mut self, process: Option<u32>, why: &dyn std::fmt::Display) {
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

    fn malformed(&mut self, k: usize, why: &dyn std::fmt::Display) {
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
    fn refresh_observed(&mut self) {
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
    fn await_observers(&mut self) -> Result<(), EngineError> {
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
    fn await_controllers(&mut self) -> Result<(), EngineError> {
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

impl ControlPort for DdsControl<'_> {
    fn begin(&mut self, spec: &WindowSpec<'_>) -> Result<(), EngineError> {
        self.n = spec.robots.len();
        if self.n > self.slots.len() {
            return Err(EngineError::Port(format!(
                "{} robots but endpoints for {} slots",
                self.n,
                self.slots.len()
            )));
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
                .map_err(|e| EngineError::Port(format!("publishing /lockstep/states: {e}")))?;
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
                    EngineError::Port(format!("publishing /robot_{k}/direction: {e}"))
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
                    EngineError::Port(format!("publishing /robot_{k}/joint_states: {e}"))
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
            EngineError::Port(format!(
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
                match check_command(&cmd.data) {
                    Ok(_) if self.batched[k] => {}
                    // An answer to an earlier step: the slot's node is
                    // back, waited for from the next step on.
                    Ok(_) if cmd.answered_stamp().is_some_and(|s| s != stamp) => {
                        self.counters.stale += 1;
                        self.commanded[k] = true;
                    }
                    Ok(t) => {
                        *target = t;
                        self.commanded[k] = true;
                    }
                    Err(e) => self.malformed(k, &e),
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
                        Some(Ok(cmd)) => match check_command(&cmd.data) {
                            // A copy of an answer on /lockstep/commands.
                            Ok(_) if self.batched[k] => {}
                            // Stamped for an earlier step (one that timed
                            // out): not this step's answer.
                            Ok(_) if cmd.answered_stamp().is_some_and(|s| s != stamp) => {
                                self.counters.stale += 1;
                            }
                            Ok(t) => {
                                *target = t;
                                wait.answer(k);
                                self.commanded[k] = true;
                            }
                            Err(e) => self.malformed(k, &e),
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

fn node_options(settings: &Settings) -> NodeOptions {
    let c = &settings.config;
    let demo = settings.demo.unwrap_or(Demo {
        robots: 0,
        seconds: 0.0,
        realtime: false,
    });
    let int = |v: u64| ParameterValue::Integer(i64::try_from(v).unwrap_or(i64::MAX));
    let params = vec![
        (
            "config",
            ParameterValue::String(settings.config_path.clone()),
        ),
        ("seed", int(c.seed)),
        (
            "command_timeout_ms",
            int(settings.rules.timeout.as_millis() as u64),
        ),
        (
            "timeout_policy",
            ParameterValue::String(settings.rules.policy.name().into()),
        ),
        (
            "wait_limit_s",
            ParameterValue::Double(settings.rules.wait_limit.as_secs_f64()),
        ),
        (
            "match_timeout_s",
            ParameterValue::Double(settings.match_timeout.as_secs_f64()),
        ),
        (
            "await_observers",
            ParameterValue::String(settings.await_observers.to_string()),
        ),
        ("decimation", int(u64::from(c.window.decimation))),
        (
            "actuation_delay_steps",
            int(u64::from(c.window.actuation_delay_steps)),
        ),
        (
            "lockstep",
            ParameterValue::String(settings.lockstep.name().into()),
        ),
        (
            "external_slots",
            ParameterValue::IntegerArray(c.slots.external.iter().map(|&k| k as i64).collect()),
        ),
        (
            "window_duration_s",
            ParameterValue::Double(c.window.duration_s),
        ),
        ("demo_robots", int(demo.robots as u64)),
        ("demo_seconds", ParameterValue::Double(demo.seconds)),
        ("realtime", ParameterValue::Boolean(demo.realtime)),
    ];
    let fixed: Vec<(String, ParameterValue)> = params
        .iter()
        .map(|(n, v)| ((*n).to_owned(), v.clone()))
        .collect();
    params
        .into_iter()
        .fold(NodeOptions::new().enable_rosout(true), |o, (n, v)| {
            o.declare_parameter(n, v)
        })
        .parameter_validator(Box::new(move |name, value| read_only(&fixed, name, value)))
}

/// Every declared parameter reports how the node was started, read once at
/// start: a set over the parameter services to another value is refused
/// with the reason (ros2-client checks the standard `use_sim_time` itself).
fn read_only(
    fixed: &[(String, ParameterValue)],
    name: &str,
    value: &ParameterValue,
) -> Result<(), String> {
    if fixed.iter().any(|(n, v)| n == name && v == value) {
        return Ok(());
    }
    Err(format!(
        "parameter '{name}' is read-only: /physics reads it once at start from its config and \
         arguments; restart the node to change it"
    ))
}

/// Start DDS and the node, then serve the manager (or run the demo) until
/// `stop` is set.
pub fn run(settings: &Settings, stop: &AtomicBool) -> anyhow::Result<()> {
    let dds = msgs::DdsSettings::from_env()?;
    let context = msgs::make_context(dds)?;
    refuse_a_second_physics(&context, settings.clash_wait, dds.domain_id)?;
    let mut node = context
        .new_node(
            NodeName::new("/", "physics").context("node name")?,
            node_options(settings),
        )
        .map_err(|e| anyhow::anyhow!("creating node /physics: {e:?}"))?;
    let _spinner = msgs::node::spin(&mut node)?;
    info!(
        domain = dds.domain_id,
        localhost_only = dds.localhost_only,
        "node /physics up"
    );
    let mut physics = Physics::new(node)?;
    let mut runner = WindowRunner::new(&settings.config).context("building the arena")?;
    match settings.demo {
        Some(demo) => run_demo(&mut physics, &mut runner, settings, demo, stop),
        None => serve(&mut physics, &mut runner, settings, stop),
    }
}

/// Fails when another physics node runs on this DDS domain: one that
/// publishes `/lockstep/states` (only a physics node does) is looked for
/// during `wait`, before this node creates any endpoint. Two arenas on one
/// domain would take each other's rosters, commands and evaluation
/// requests and corrupt both runs; refusing is the only safe answer.
/// (Two started within `wait` of each other can both miss the other.)
fn refuse_a_second_physics(
    context: &ros2_client::Context,
    wait: Duration,
    domain: u16,
) -> anyhow::Result<()> {
    let states = format!("rt{}", topics::lockstep_states().ros_name());
    let t0 = Instant::now();
    loop {
        if let Some(w) = context
            .domain_participant()
            .discovered_writers()
            .into_iter()
            .find(|w| w.publication_topic_data.topic_name == states)
        {
            anyhow::bail!(
                "another physics node already runs on ROS_DOMAIN_ID={domain} (a publisher of \
                 {} was discovered, participant {:?}): refusing to start a second one, which \
                 would corrupt both runs; stop the other ecosystem or choose another ROS_DOMAIN_ID",
                topics::lockstep_states().ros_name(),
                w.writer_proxy.remote_writer_guid.prefix
            );
        }
        if t0.elapsed() >= wait {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The demo: one window of `demo.robots` bare-genome robots on a grid,
/// each slot holding its last command.
fn run_demo(
    physics: &mut Physics,
    runner: &mut WindowRunner,
    settings: &Settings,
    demo: Demo,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let torus = world::Torus::new(settings.config.world.width, settings.config.world.height)
        .context("world size")?;
    // The genome only matters to in-process controllers; DDS peers bring
    // their own.
    let genome = Genome::new(Genome::io_nodes(), Vec::new()).context("bare genome")?;
    let spawns = Spawn::grid(demo.robots, &torus);
    let spec = WindowSpec {
        generation: 0,
        robots: spawns
            .iter()
            .map(|s| WindowRobot {
                id: u64::from(s.id),
                genome: &genome,
                position: [s.pose.x, s.pose.y],
                yaw: s.pose.yaw,
                zone: None,
            })
            .collect(),
        zones: &[],
    };
    physics.ensure_slots(demo.robots)?;
    // Give late peers the discovery time before the robots move.
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_millis(500) && !stop.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let lockstep = Lockstep {
        rules: settings.rules,
        match_timeout: settings.match_timeout,
        await_observers: msgs::Robots::Slots(Default::default()),
        only_attended: true,
        drop_stale: false,
        mode: settings.lockstep,
    };
    info!(
        robots = demo.robots,
        seconds = demo.seconds,
        realtime = demo.realtime,
        "demo window start"
    );
    let wall = Instant::now();
    let (result, counters) = physics.run_window(
        runner,
        &spec,
        &settings.config,
        lockstep,
        demo.realtime,
        stop,
    );
    match result {
        Ok(_) => {
            info!(
                steps = runner.last_steps,
                wall_s = wall.elapsed().as_secs_f64(),
                timeouts = counters.timeouts,
                dropped = counters.dropped,
                "demo window end"
            );
            Ok(())
        }
        Err(_) if stop.load(Ordering::Relaxed) => {
            info!("demo stopped by a signal");
            Ok(())
        }
        Err(e) => Err(anyhow::anyhow!("demo window: {e}")),
    }
}

/// The evolution topics of the serving loop.
struct EvolutionTopics {
    roster: Subscription<Roster>,
    window_start: Subscription<WindowStart>,
    eval_request: Subscription<EvalRequest>,
    /// Read to learn which requests are answered already (transient local
    /// hands a restarted node old requests).
    eval_seen: Subscription<EvalResult>,
    window_end: Publisher<WindowEnd>,
    eval_result: Publisher<EvalResult>,
}

impl EvolutionTopics {
    fn new(node: &mut Node) -> anyhow::Result<Self> {
        let q = evolution_qos();
        Ok(Self {
            roster: msgs::node::subscription(node, &topics::roster(), &q)?,
            window_start: msgs::node::subscription(node, &topics::window_start(), &q)?,
            eval_request: msgs::node::subscription(node, &topics::eval_request(), &q)?,
            eval_seen: msgs::node::subscription(node, &topics::eval_result(), &q)?,
            window_end: msgs::node::publisher(node, &topics::window_end(), &q)?,
            eval_result: msgs::node::publisher(node, &topics::eval_result(), &q)?,
        })
    }
}

/// Samples of the evolution topics that were dropped, per topic: those
/// that do not deserialize and malformed ones (a warning at most once a
/// second), and apart from them well-formed ones of old windows (stale:
/// transient local redelivers them, so only at debug level); totals with
/// each window end and at stop.
struct BadSamples {
    counts: std::collections::BTreeMap<&'static str, u64>,
    stale: std::collections::BTreeMap<&'static str, u64>,
    log: RateLimit,
}

impl BadSamples {
    fn new() -> Self {
        Self {
            counts: Default::default(),
            stale: Default::default(),
            log: RateLimit::new(Duration::from_secs(1)),
        }
    }

    fn stale(&mut self, topic: &'static str, window: u64) {
        *self.stale.entry(topic).or_default() += 1;
        debug!(topic, window, "sample of an old window ignored");
    }

    fn count(&mut self, topic: &'static str, why: &dyn std::fmt::Display) {
        let n = self.counts.entry(topic).or_default();
        *n += 1;
        let n = *n;
        if let Some(held_back) = self.log.allow(Instant::now()) {
            warn!(topic, dropped = n, held_back, "bad sample dropped: {why}");
        }
    }

    fn total(&self) -> u64 {
        self.counts.values().sum()
    }
}

/// Every message waiting on `sub`; samples that do not deserialize are
/// counted in `bad` and skipped (each one is consumed by the take that
/// fails, so the next take goes on with the next sample).
fn take_all<M: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<M>,
    topic: &'static str,
    bad: &mut BadSamples,
) -> Vec<M> {
    let mut out = Vec::new();
    // Bounded: a flood cannot hold the serving loop here for ever.
    for _ in 0..4096 {
        match sub.take() {
            Ok(Some((m, _))) => out.push(m),
            Ok(None) => break,
            Err(e) => bad.count(topic, &e),
        }
    }
    out
}

/// Serve the manager: evaluations and windows, until `stop`.
fn serve(
    physics: &mut Physics,
    runner: &mut WindowRunner,
    settings: &Settings,
    stop: &AtomicBool,
) -> anyhow::Result<()> {
    let config = &settings.config;
    let mut evaluator =
        LocalEvaluator::new(config, config.threads).context("building the evaluator")?;
    let evo = EvolutionTopics::new(&mut physics.node)?;
    let mut answered: HashSet<u64> = HashSet::new();
    let mut gate = WindowGate::default();
    let mut bad = BadSamples::new();
    let lockstep = Lockstep {
        rules: settings.rules,
        match_timeout: settings.match_timeout,
        await_observers: settings.await_observers.clone(),
        only_attended: false,
        drop_stale: true,
        mode: settings.lockstep,
    };
    info!(
        config = %settings.config_path,
        timeout_ms = settings.rules.timeout.as_millis() as u64,
        policy = settings.rules.policy.name(),
        lockstep = %settings.lockstep,
        external_slots = ?config.slots.external,
        evaluation_threads = evaluator.threads(),
        actuation_delay_steps = config.window.actuation_delay_steps,
        "serving evaluations and windows"
    );
    while !stop.load(Ordering::Relaxed) {
        let mut busy = false;
        for r in take_all(&evo.eval_seen, "/evolution/eval_result", &mut bad) {
            answered.insert(r.request_id);
        }
        for req in take_all(&evo.eval_request, "/evolution/eval_request", &mut bad) {
            busy = true;
            if !answered.insert(req.request_id) {
                debug!(request = req.request_id, "request answered already");
                continue;
            }
            let result = evaluate(&mut evaluator, &req);
            if !result.error.is_empty() {
                bad.count("/evolution/eval_request", &result.error);
            }
            if let Err(e) = evo.eval_result.publish(result) {
                error!(request = req.request_id, error = %e, "publishing the eval result");
            }
        }
        for roster in take_all(&evo.roster, "/evolution/roster", &mut bad) {
            busy = true;
            let seq = roster.window_seq;
            if (roster.duration_s - config.window.duration_s).abs() > 1e-9 {
                warn!(
                    window = seq,
                    roster_s = roster.duration_s,
                    config_s = config.window.duration_s,
                    "roster window length differs from the config's: running the config's"
                );
            }
            match ParsedRoster::parse(roster) {
                Ok(parsed) => {
                    let n = parsed.len();
                    // Endpoints now, so they match while controllers get
                    // ready (a failure here fails the window, reported in
                    // its WindowEnd).
                    if let Err(e) = physics.ensure_slots(n) {
                        error!(window = seq, "creating slot endpoints: {e:#}");
                    }
                    if gate.roster(parsed) == Gate::Stale {
                        bad.stale("/evolution/roster", seq);
                    } else {
                        info!(window = seq, robots = n, "roster stored");
                    }
                }
                Err(e) => bad.count("/evolution/roster", &format!("window {seq}: {e}")),
            }
        }
        for start in take_all(&evo.window_start, "/evolution/window_start", &mut bad) {
            busy = true;
            if gate.start(start.window_seq) == Gate::Stale {
                bad.stale("/evolution/window_start", start.window_seq);
            }
        }
        if let Some(parsed) = gate.take_ready() {
            busy = true;
            let end = run_window(physics, runner, settings, lockstep.clone(), parsed, stop);
            info!(
                window = end.window_seq,
                bad_samples = bad.total(),
                per_topic = ?bad.counts,
                stale = ?bad.stale,
                "bad samples on the evolution topics so far"
            );
            if let Err(e) = evo.window_end.publish(end) {
                error!(error = %e, "publishing the window end");
            }
        }
        if !busy {
            std::thread::sleep(IDLE);
        }
    }
    info!(
        bad_samples = bad.total(),
        per_topic = ?bad.counts,
        stale = ?bad.stale,
        "stopped"
    );
    Ok(())
}

fn evaluate(evaluator: &mut LocalEvaluator, req: &EvalRequest) -> EvalResult {
    let t0 = Instant::now();
    let outcome = parse_eval_request(req).and_then(|(genomes, purpose)| {
        let refs: Vec<&Genome> = genomes.iter().collect();
        evaluator
            .evaluate(&refs, purpose)
            .map_err(|e| format!("request {}: {e}", req.request_id))
    });
    match outcome {
        Ok(fitness) => {
            info!(
                request = req.request_id,
                purpose = req.purpose,
                genomes = fitness.len(),
                s = t0.elapsed().as_secs_f64(),
                "evaluated"
            );
            EvalResult {
                request_id: req.request_id,
                fitness,
                error: String::new(),
            }
        }
        Err(e) => {
            warn!(request = req.request_id, "evaluation refused: {e}");
            EvalResult {
                request_id: req.request_id,
                fitness: Vec::new(),
                error: e,
            }
        }
    }
}

fn run_window(
    physics: &mut Physics,
    runner: &mut WindowRunner,
    settings: &Settings,
    lockstep: Lockstep,
    parsed: &ParsedRoster,
    stop: &AtomicBool,
) -> WindowEnd {
    let r = &parsed.roster;
    info!(
        window = r.window_seq,
        generation = r.generation,
        robots = parsed.len(),
        "window start"
    );
    let wall = Instant::now();
    let spec = parsed.spec();
    let (result, counters) =
        physics.run_window(runner, &spec, &settings.config, lockstep, false, stop);
    let end = result
        .map_err(|e| e.to_string())
        .and_then(|outcome| window_end(r, &outcome, &counters));
    let wall_s = wall.elapsed().as_secs_f64();
    let steps = runner.last_steps;
    match end {
        Ok(end) => {
            info!(
                window = r.window_seq,
                generation = r.generation,
                robots = parsed.len(),
                steps,
                wall_s,
                steps_per_s = steps as f64 / wall_s.max(1e-9),
                timeouts = counters.timeouts,
                holds = counters.holds,
                dropped = counters.dropped,
                stale = counters.stale,
                "window end"
            );
            end
        }
        Err(e) => {
            error!(window = r.window_seq, "window failed: {e}");
            crate::protocol::window_failed(r, &counters, e)
        }
    }
}
