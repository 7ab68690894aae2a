//! The demo mode: one window of bare-genome robots on a grid, any DDS
//! peer driving their `joint_commands`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use arena::Spawn;
use evolution::{WindowRobot, WindowSpec};
use neat::Genome;
use runner::WindowRunner;
use tracing::info;

use crate::{Demo, Settings};

use super::control::Lockstep;
use super::endpoints::Physics;

/// The demo: one window of `demo.robots` bare-genome robots on a grid,
/// each slot holding its last command.
pub(super) fn run_demo(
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
