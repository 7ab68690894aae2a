//! The viewer topics of a window (`/arena/poses`, `/arena/markers`, the
//! window's last `/clock`) and its real-time pacing, after each physics
//! step; and [`Physics::run_window`], one window of the runner under the
//! lockstep control with them.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use arena::{Arena, TIMESTEP, TIMESTEP_NS};
use evolution::{EngineError, PortError, WindowOutcome, WindowSpec};
use msgs::{Clock, Header, MarkerArray, Pose, PoseArray, Time};
use ros2_client::Publisher;
use runner::WindowRunner;
use tracing::{debug, warn};

use crate::lockstep::{Counters, RateLimit};
use crate::markers::{self, RobotMark};

use super::control::{DdsControl, Lockstep};
use super::endpoints::Physics;

/// `/arena/poses` goes out every this many physics steps.
const POSES_EVERY: u64 = msgs::topics::ARENA_POSES_EVERY_STEPS;

/// What a window shows after each physics step.
struct Viewer<'a> {
    clock: &'a Publisher<Clock>,
    poses: &'a Publisher<PoseArray>,
    markers: &'a Publisher<MarkerArray>,
    view: markers::View<'a>,
    spec: &'a WindowSpec<'a>,
    /// The window's last physics step: its `/clock` always goes out.
    last_step: u64,
    /// When the window started, if it runs in real time.
    realtime: Option<Instant>,
    /// Publishing errors, logged at most once a second.
    errors: RateLimit,
}

impl Viewer<'_> {
    /// After physics step `step`: the topics due at it, then (in real
    /// time) sleep until the step's simulated time.
    fn observe(&mut self, step: u64, arena: &Arena) {
        let stamp = Time::from_nanos(step * TIMESTEP_NS);
        if step == self.last_step
            && let Err(e) = self.clock.publish(Clock { clock: stamp })
        {
            self.warn("/clock", &e);
        }
        if step.is_multiple_of(POSES_EVERY) {
            let poses = (0..arena.len())
                .filter_map(|i| arena.pose(i).ok())
                .map(|p| Pose::planar(p.x, p.y, p.yaw))
                .collect();
            let msg = PoseArray {
                header: Header {
                    stamp,
                    frame_id: "arena".into(),
                },
                poses,
            };
            if let Err(e) = self.poses.publish(msg) {
                self.warn("/arena/poses", &e);
            }
        }
        if markers::due(step) {
            let robots = self.spec.robots.iter().enumerate().map(|(i, r)| {
                let s = arena.state(i).unwrap_or_default();
                RobotMark {
                    id: r.id,
                    position: [s.x, s.y, s.z],
                    yaw: s.yaw,
                }
            });
            let msg = markers::arena_markers(stamp, &self.view, robots);
            if let Err(e) = self.markers.publish(msg) {
                self.warn("/arena/markers", &e);
            }
        }
        if let Some(started) = self.realtime {
            let due = started + Duration::from_secs_f64(step as f64 * TIMESTEP);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
    }

    fn warn(&mut self, topic: &str, e: &dyn std::fmt::Display) {
        if self.errors.allow(Instant::now()).is_some() {
            warn!(error = %e, "publishing {topic}");
        }
    }
}

impl Physics {
    /// Run one window: endpoints for its slots, the lockstep control
    /// (which also publishes `/clock` at each control step, once the
    /// step's commands are in), and `/arena/poses`, `/arena/markers` and
    /// the window's last `/clock` after the physics steps.
    pub(super) fn run_window(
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
                Err(PortError::Transport(format!("{e:#}")).into()),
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
            owners,
        } = self;
        let view = markers::View {
            world: [config.world.width, config.world.height],
            zone_radius: config.zones.radius,
            zones: spec.zones,
        };
        let mut control = DdsControl::new(node, clock, batch, slots, poll, lockstep, stop)
            .with_external(&config.slots.external)
            .with_owners(owners.as_mut());
        let started = Instant::now();
        let mut viewer = Viewer {
            clock,
            poses,
            markers: marker_pub,
            view,
            spec,
            last_step,
            realtime: realtime.then_some(started),
            errors: RateLimit::new(Duration::from_secs(1)),
        };
        let mut observe = |step: u64, arena: &Arena| viewer.observe(step, arena);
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
