//! `spatial-ee-bench arena` and `controller`: the arena's stepping against
//! bare `mj_step` on the same compiled world (with the memory of rebuilds),
//! and the controller's cost per robot-step relative to physics.

use std::time::Instant;

use anyhow::Context;
use arena::{Arena, ArenaConfig, N_JOINTS, Spawn};
use controller::{Controller, SubstrateConfig};
use mujoco_rs::prelude::*;
use neat::{Genome, InnovationTracker, VariationConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::json;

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

pub fn bench_arena(robots: usize, steps: usize, rebuilds: usize) -> anyhow::Result<()> {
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

/// Controllers of the second controller arm: the "per 100 robots" figure.
const MANY_CONTROLLERS: usize = 100;

/// The `bench controller` measurements as one JSON object.
///
/// Four arms. decode: `Substrate::decode` over `genomes` random genomes.
/// physics: `Arena::step` (mj_step + periodic wrap) on a `robots`-robot
/// `Spawn::grid` world, each call timed on its own; after each step every
/// robot's joint angles are logged (untimed). controller: `Controller::step`
/// of `robots` decoded random genomes over the angles logged in the same
/// round. controller_100: the same with 100 controllers (robot i % robots
/// feeds controller i). The physics, controller and controller_100 arms run
/// one after another in each of `rounds` rounds; between rounds the physics
/// takes the controllers' last targets, so the robots move as they would.
pub fn measure_controller(
    robots: usize,
    steps: usize,
    genomes: usize,
    seed: u64,
) -> anyhow::Result<serde_json::Value> {
    anyhow::ensure!(robots > 0, "--robots must be at least 1");
    anyhow::ensure!(steps > 0, "--steps must be at least 1");
    anyhow::ensure!(genomes > 0, "--genomes must be at least 1");
    let substrate = SubstrateConfig::default().validate()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tracker = InnovationTracker::new();
    let variation = VariationConfig::default();
    let pool: Vec<Genome> = (0..genomes.max(robots).max(MANY_CONTROLLERS))
        .map(|_| Genome::random(&variation, &mut tracker, &mut rng))
        .collect();

    // Decode arm: a few passes over the batch, so one pass's noise is not
    // the answer.
    let passes = 5;
    let mut decoded = 0usize;
    let mut nonzero = 0usize;
    let t = Instant::now();
    for _ in 0..passes {
        for g in &pool[..genomes] {
            let c = std::hint::black_box(substrate.decode(std::hint::black_box(g)));
            nonzero += c.nonzero_weights();
            decoded += 1;
        }
    }
    let decode_us = t.elapsed().as_secs_f64() * 1e6 / decoded as f64;

    let mut few: Vec<Controller> = pool[..robots].iter().map(|g| substrate.decode(g)).collect();
    let mut many: Vec<Controller> = pool[..MANY_CONTROLLERS]
        .iter()
        .map(|g| substrate.decode(g))
        .collect();

    let mut arena = Arena::new(ArenaConfig {
        max_robots: robots.max(150),
        ..ArenaConfig::default()
    })?;
    arena.rebuild(&Spawn::grid(robots, arena.torus()))?;

    let rounds = 8;
    let per_round = steps.div_ceil(rounds).max(1);
    let mut angle_log = vec![0.0; per_round * robots * N_JOINTS];
    let mut time_log = vec![0.0; per_round];
    let mut targets = vec![0.0; robots * N_JOINTS];
    let mut out_few = vec![0.0; robots * N_JOINTS];
    let mut out_many = vec![0.0; MANY_CONTROLLERS * N_JOINTS];
    // Some unit vector: its value does not change the cost.
    let direction = [0.6, 0.8];
    let (mut physics_s, mut few_s, mut many_s) = (0.0, 0.0, 0.0);
    let mut done = 0usize;
    let mut sink = 0.0;
    // Warm-up round (caches, first contacts), not counted. Within a round
    // the loop is the mating window's: every step the 30 controllers read
    // the real joint angles and set the targets the next physics step uses
    // (the controller arm is timed around their steps, the physics arm
    // around `Arena::step`); the 100-controller arm then replays the
    // round's logged angles.
    for round in 0..=rounds {
        let (mut round_physics, mut round_few) = (0.0, 0.0);
        for s in 0..per_round {
            let time = arena.time();
            time_log[s] = time;
            let row = &mut angle_log[s * robots * N_JOINTS..(s + 1) * robots * N_JOINTS];
            for (i, angles) in row.chunks_exact_mut(N_JOINTS).enumerate() {
                arena.joint_angles(i, angles)?;
            }
            let t = Instant::now();
            // As the mating window does: the CPG inputs once per step.
            let cpg = controller::cpg_signals(substrate.cpg_omega(), time);
            for ((c, angles), out) in few
                .iter_mut()
                .zip(row.chunks_exact(N_JOINTS))
                .zip(out_few.chunks_exact_mut(N_JOINTS))
            {
                c.step_with_cpg(angles, cpg, direction, out)?;
            }
            round_few += t.elapsed().as_secs_f64();
            std::hint::black_box(&mut out_few);
            targets.copy_from_slice(&out_few);
            arena.set_all_targets(&targets)?;
            let t = Instant::now();
            arena.step();
            round_physics += t.elapsed().as_secs_f64();
        }

        let t = Instant::now();
        for (s, &time) in time_log.iter().enumerate() {
            let row = &angle_log[s * robots * N_JOINTS..(s + 1) * robots * N_JOINTS];
            for (i, (c, out)) in many
                .iter_mut()
                .zip(out_many.chunks_exact_mut(N_JOINTS))
                .enumerate()
            {
                let r = i % robots;
                c.step(&row[r * N_JOINTS..(r + 1) * N_JOINTS], time, direction, out)?;
            }
            std::hint::black_box(&mut out_many);
        }
        let round_many = t.elapsed().as_secs_f64();

        sink += out_few.iter().sum::<f64>() + out_many[0];
        if round > 0 {
            physics_s += round_physics;
            few_s += round_few;
            many_s += round_many;
            done += per_round;
        }
    }
    let robot_steps = (done * robots) as f64;
    let physics_ns = physics_s * 1e9 / robot_steps;
    let controller_ns = few_s * 1e9 / robot_steps;
    let ratio = controller_ns / physics_ns;
    let moved = (0..robots)
        .map(|i| arena.pose(i).map(|p| p.xy()))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(json!({
        "bench": "controller",
        "robots": robots,
        "rounds": rounds,
        "steps_per_arm": done,
        "arms": {
            "decode": format!("Substrate::decode of {genomes} random genomes (ChaCha8 seed {seed}), {passes} passes"),
            "physics": format!("arena::Arena::step (mj_step + periodic wrap) on a {robots}-robot Spawn::grid world driven in closed loop by the controllers, each call timed"),
            "controller": format!("Controller::step_with_cpg of {robots} decoded random genomes on the real joint angles of each step (the CPG inputs computed once per step, as the mating window does), timed around the {robots} calls, interleaved with the physics arm"),
            "controller_100": format!("Controller::step of {MANY_CONTROLLERS} decoded random genomes on the same logged angles"),
        },
        "controller_ns_per_robot_step": controller_ns,
        "controller_us_per_step_100_robots": many_s * 1e6 / done as f64,
        "decode_us_per_genome": decode_us,
        "decoded_nonzero_weights_mean": nonzero as f64 / decoded as f64,
        "physics_ns_per_robot_step": physics_ns,
        "ratio_to_physics": ratio,
        "ratio_goal": "< 0.01",
        "ratio_meets_goal": ratio < 0.01,
        "checksum": sink.is_finite() && moved.iter().all(|p| p[0].is_finite() && p[1].is_finite()),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_bench_reports_every_figure() {
        let out = measure_controller(2, 16, 3, 7).unwrap();
        for key in [
            "controller_ns_per_robot_step",
            "controller_us_per_step_100_robots",
            "decode_us_per_genome",
            "physics_ns_per_robot_step",
            "ratio_to_physics",
        ] {
            let v = out[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v > 0.0, "{key} = {v}");
        }
        assert_eq!(out["steps_per_arm"], 16);
        assert_eq!(out["checksum"], true);
        assert!(measure_controller(0, 16, 3, 7).is_err());
    }
}
