//! `spatial-ee bench ...`: speed measurements printed as one JSON object.
//! Every ratio compares two arms measured side by side in one run, in
//! interleaved rounds, because these machines are noisy.

use std::time::Instant;

use anyhow::Context;
use arena::{Arena, ArenaConfig, N_JOINTS, Spawn};
use mujoco_rs::prelude::*;
use serde_json::json;

/// Which benchmark.
#[derive(Debug, clap::Subcommand)]
pub enum Bench {
    /// Arena stepping (targets, step, wrap, observations) against bare
    /// mj_step on the same compiled world; RSS growth over rebuilds.
    Arena {
        /// Robots in the world.
        #[arg(long, default_value_t = 30)]
        robots: usize,
        /// Physics steps per arm (split over interleaved rounds).
        #[arg(long, default_value_t = 4000)]
        steps: usize,
        /// Rebuilds of a 30-robot world for the memory check.
        #[arg(long, default_value_t = 200)]
        rebuilds: usize,
    },
}

pub fn run(which: &Bench) -> anyhow::Result<()> {
    match *which {
        Bench::Arena {
            robots,
            steps,
            rebuilds,
        } => bench_arena(robots, steps, rebuilds),
    }
}

/// Resident set size of this process, MiB (from /proc/self/statm).
fn rss_mib() -> anyhow::Result<f64> {
    let statm = std::fs::read_to_string("/proc/self/statm").context("reading /proc/self/statm")?;
    let pages: f64 = statm
        .split_whitespace()
        .nth(1)
        .context("short /proc/self/statm")?
        .parse()
        .context("parsing /proc/self/statm")?;
    Ok(pages * 4096.0 / (1024.0 * 1024.0))
}

/// A fixed gait pattern that changes every 0.5 s, identical for both arms,
/// so both simulate the same motion and the ratio measures overhead only.
fn pattern(step: usize, robot: usize, joint: usize) -> f64 {
    let phase = (step / 250) as f64;
    0.9 * (phase * 1.3 + robot as f64 * 0.7 + joint as f64 * 1.1).sin()
}

fn bench_arena(robots: usize, steps: usize, rebuilds: usize) -> anyhow::Result<()> {
    anyhow::ensure!(robots > 0, "--robots must be at least 1");
    let mut arena = Arena::new(ArenaConfig {
        max_robots: robots.max(150),
        ..ArenaConfig::default()
    })?;
    let roster = Spawn::grid(robots, arena.torus());
    arena.rebuild(&roster)?;
    let model = arena.model().clone();
    let mut bare = MjData::new(model.clone());

    let rounds = 8;
    let per_round = steps.div_ceil(rounds).max(1);
    let mut targets = vec![0.0; robots * N_JOINTS];
    let mut angles = [0.0; N_JOINTS];
    let mut sink = 0.0;
    let (mut bare_s, mut arena_s) = (0.0, 0.0);
    let (mut bare_step, mut arena_step) = (0usize, 0usize);
    // Warm-up of both arms (caches, first contacts).
    for _ in 0..50 {
        bare.step();
        arena.step();
    }
    for _ in 0..rounds {
        let t = Instant::now();
        for _ in 0..per_round {
            if bare_step % 250 == 0 {
                let ctrl = bare.ctrl_mut();
                for (a, c) in ctrl.iter_mut().enumerate() {
                    *c = pattern(bare_step, a / N_JOINTS, a % N_JOINTS);
                }
            }
            bare.step();
            bare_step += 1;
        }
        bare_s += t.elapsed().as_secs_f64();

        let t = Instant::now();
        for _ in 0..per_round {
            if arena_step % 250 == 0 {
                for (a, v) in targets.iter_mut().enumerate() {
                    *v = pattern(arena_step, a / N_JOINTS, a % N_JOINTS);
                }
            }
            // What a driver does every step: all targets in, one step with
            // the periodic wrap, every robot's pose and joint angles out.
            arena.set_all_targets(&targets)?;
            arena.step();
            for i in 0..robots {
                let s = arena.state(i)?;
                arena.joint_angles(i, &mut angles)?;
                sink += s.x + angles[0];
            }
            arena_step += 1;
        }
        arena_s += t.elapsed().as_secs_f64();
    }
    let bare_rate = bare_step as f64 / bare_s;
    let arena_rate = arena_step as f64 / arena_s;

    // Memory over rebuilds of a 30-robot world.
    let roster30 = Spawn::grid(30, arena.torus());
    arena.rebuild(&roster30)?;
    let rss_before = rss_mib()?;
    let t = Instant::now();
    for _ in 0..rebuilds {
        arena.rebuild(&roster30)?;
        arena.step();
    }
    let rebuild_ms = t.elapsed().as_secs_f64() * 1e3 / rebuilds.max(1) as f64;
    let rss_after = rss_mib()?;

    let out = json!({
        "bench": "arena",
        "robots": robots,
        "steps_per_arm": bare_step,
        "rounds": rounds,
        "bare_mj_step_steps_per_s": bare_rate,
        "arena_steps_per_s": arena_rate,
        "arena_robot_steps_per_s": arena_rate * robots as f64,
        "ratio": arena_rate / bare_rate,
        "rebuilds": rebuilds,
        "rebuild_ms_mean": rebuild_ms,
        "rss_before_mib": rss_before,
        "rss_after_mib": rss_after,
        "rss_growth_mib": rss_after - rss_before,
        "checksum": sink.is_finite(),
    });
    crate::emit(&serde_json::to_string_pretty(&out)?)?;
    Ok(())
}
