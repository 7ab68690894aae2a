//! `spatial-ee demo`: the main job until the evolution engine lands. N
//! geckos with seeded open-loop sine gaits share the periodic arena.

use std::time::Instant;

use anyhow::Context;
use arena::{Arena, ArenaConfig, N_JOINTS, Pose, Spawn};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Options of the demo.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Number of robots.
    #[arg(long, default_value_t = 30)]
    robots: usize,
    /// Simulated seconds.
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// Seed of poses and gaits.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// An open-loop gait: target_k(t) = a_k sin(w t + phi_k).
struct Gait {
    amplitude: [f64; N_JOINTS],
    phase: [f64; N_JOINTS],
    omega: f64,
}

pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.seconds.is_finite() && args.seconds > 0.0,
        "--seconds must be a positive number, got {}",
        args.seconds
    );
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut arena = Arena::new(ArenaConfig::default()).context("creating the arena")?;
    let torus = *arena.torus();
    let roster: Vec<Spawn> = (0..args.robots)
        .map(|i| Spawn {
            id: i as u32,
            pose: Pose::new(
                rng.random_range(0.0..torus.width()),
                rng.random_range(0.0..torus.height()),
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            ),
        })
        .collect();
    let gaits: Vec<Gait> = (0..args.robots)
        .map(|_| Gait {
            amplitude: std::array::from_fn(|_| rng.random_range(0.3..1.5)),
            phase: std::array::from_fn(|_| rng.random_range(0.0..std::f64::consts::TAU)),
            omega: rng.random_range(2.0..8.0),
        })
        .collect();
    arena.rebuild(&roster).context("building the world")?;

    let steps = (args.seconds / arena::TIMESTEP).round() as usize;
    let mut targets = vec![0.0; args.robots * N_JOINTS];
    let mut path = vec![0.0; args.robots];
    let mut last: Vec<[f64; 2]> = roster.iter().map(|s| s.pose.xy()).collect();
    let start = Instant::now();
    for _ in 0..steps {
        let t = arena.time();
        for (i, g) in gaits.iter().enumerate() {
            for k in 0..N_JOINTS {
                targets[i * N_JOINTS + k] = g.amplitude[k] * (g.omega * t + g.phase[k]).sin();
            }
        }
        arena.set_all_targets(&targets)?;
        arena.step();
        for i in 0..args.robots {
            let p = arena.pose(i)?.xy();
            path[i] += torus.distance(last[i], p);
            last[i] = p;
        }
    }
    let wall = start.elapsed().as_secs_f64();

    crate::emit("robot  start (x, y) m       end (x, y) m         net m   path m")?;
    let mut best = (0, 0.0);
    for (i, s) in roster.iter().enumerate() {
        let net = torus.distance(s.pose.xy(), last[i]);
        if net > best.1 {
            best = (i, net);
        }
        crate::emit(&format!(
            "{:>5}  ({:>6.2}, {:>6.2})    ({:>6.2}, {:>6.2})    {:>6.3}   {:>6.3}",
            s.id, s.pose.x, s.pose.y, last[i][0], last[i][1], net, path[i]
        ))?;
    }
    let mean_net = roster
        .iter()
        .enumerate()
        .map(|(i, s)| torus.distance(s.pose.xy(), last[i]))
        .sum::<f64>()
        / args.robots.max(1) as f64;
    crate::emit(&format!(
        "{} robots, {:.1} simulated s in {:.2} wall s: {:.0} world steps/s, {:.0} robot-steps/s",
        args.robots,
        arena.time(),
        wall,
        steps as f64 / wall,
        (steps * args.robots) as f64 / wall
    ))?;
    crate::emit(&format!(
        "mean net displacement {:.3} m; farthest robot {} moved {:.3} m",
        mean_net, best.0, best.1
    ))?;
    Ok(())
}
