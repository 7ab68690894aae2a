//! One isolated evaluation on a reused solo world.

use arena::{N_JOINTS, Pose, SoloWorld};
use controller::{Controller, Substrate, direction_input};
use neat::Genome;
use serde::{Deserialize, Serialize};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::{DROP_HEIGHT, DROP_TARGET_DISTANCE, EvalConfig, FitnessKind};
use crate::error::EvalError;
use crate::fitness::{direction_to_target, directional_fitness, distance_fitness};

/// What one isolated evaluation measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// The configured fitness (m for `distance`; m, weighted, for
    /// `directional`).
    pub fitness: f64,
    /// Net planar displacement |x_end - x_start|, m.
    pub displacement: f64,
    /// Planar path length of the torso, summed over physics steps, m.
    pub path_length: f64,
    /// Planar torso positions [x, y] (m) at t = 0 and every
    /// `trajectory_interval_s` after.
    pub trajectory: Vec<[f64; 2]>,
    /// Non-finite controller inputs replaced by 0 during this evaluation.
    pub nan_inputs: u64,
}

fn finite_xy(world: &SoloWorld) -> Result<[f64; 2], EvalError> {
    let s = world.state();
    if s.x.is_finite() && s.y.is_finite() {
        Ok([s.x, s.y])
    } else {
        Err(EvalError::Diverged {
            time_s: world.time(),
            x: s.x,
            y: s.y,
        })
    }
}

/// Evaluate `controller` alone on the flat plane for `cfg.duration_s`.
///
/// The world is reset first: the robot starts at rest at (0, 0), yaw 0,
/// time 0. The controller is stepped every `cfg.decimation` physics steps,
/// before the physics step, with the joint angles of that moment, the
/// simulation time as CPG time, and the direction inputs: (0, 0) for the
/// distance fitness, for the directional fitness the unit vector from the
/// current torso position toward start + `target_offset`, expressed in
/// `cfg.frame`. Its targets are held until the next controller step; with
/// `cfg.actuation_delay_steps` = 1 they take effect after that physics
/// step (the robot starts on zero targets).
/// Nothing is allocated inside the loop (the trajectory is reserved up
/// front).
pub fn evaluate(
    world: &mut SoloWorld,
    controller: &mut Controller,
    cfg: &EvalConfig,
) -> Result<EvalResult, EvalError> {
    run(world, controller, cfg, None, 0)
}

/// The target of a [`FitnessKind::DropDirectional`] evaluation, relative to
/// the start, m: a distance uniform in [`DROP_TARGET_DISTANCE`] and a
/// direction uniform in [-pi, pi), from the ChaCha8 stream `key` (the
/// genome's fingerprint) of the run's `seed`.
pub fn drop_target_offset(seed: u64, key: u64) -> [f64; 2] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(key);
    let [lo, hi] = DROP_TARGET_DISTANCE;
    let distance = rng.random_range(lo..hi);
    let angle = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    [distance * angle.cos(), distance * angle.sin()]
}

/// The centre of the core box in 3-D, m: the body origin plus the box's
/// offset turned by the yaw (tilt neglected: it moves the centre by under
/// a millimetre at the tilts a walking gecko has).
pub fn core_centre(s: &arena::RobotState) -> [f64; 3] {
    let [ox, oy] = arena::CORE_GEOM_OFFSET;
    let (sin, cos) = s.yaw.sin_cos();
    [s.x + ox * cos - oy * sin, s.y + ox * sin + oy * cos, s.z]
}

fn distance3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A fault injected into an evaluation, for tests of the divergence path:
/// after physics step `at_step` the robot's velocity is made NaN, so the
/// next step goes through MuJoCo's own instability check and reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InjectedFault {
    /// The physics step after which the state is corrupted.
    pub at_step: u64,
}

fn run(
    world: &mut SoloWorld,
    controller: &mut Controller,
    cfg: &EvalConfig,
    fault: Option<InjectedFault>,
    key: u64,
) -> Result<EvalResult, EvalError> {
    cfg.validate()?;
    if controller.n_joints() != N_JOINTS {
        return Err(EvalError::JointCount {
            expected: N_JOINTS,
            found: controller.n_joints(),
        });
    }
    let dropped = cfg.fitness == FitnessKind::DropDirectional;
    if dropped {
        world.reset_at_height(Pose::new(0.0, 0.0, 0.0), DROP_HEIGHT)?;
    } else {
        world.reset(Pose::new(0.0, 0.0, 0.0))?;
    }
    let steps = cfg.steps();
    let sample_every = cfg.trajectory_every();
    let decimation = u64::from(cfg.decimation);
    let directional = cfg.fitness != FitnessKind::Distance;
    let nan_before = controller.nan_inputs();

    let start = finite_xy(world)?;
    let core_start = core_centre(&world.state());
    let offset = if dropped {
        drop_target_offset(cfg.seed, key)
    } else {
        cfg.target_offset
    };
    // The drop's target is measured from the core box (where the authors'
    // code tracks the robot), the others' from the body origin.
    let target = if dropped {
        [core_start[0] + offset[0], core_start[1] + offset[1]]
    } else {
        [start[0] + offset[0], start[1] + offset[1]]
    };
    let mut trajectory = Vec::with_capacity((steps / sample_every) as usize + 1);
    trajectory.push(start);
    let mut targets = [0.0; N_JOINTS];
    let mut prev = start;
    let mut path_length = 0.0;

    let delayed = cfg.actuation_delay_steps > 0;
    for k in 0..steps {
        let control_now = k % decimation == 0;
        if control_now {
            let s = world.state();
            let direction = if directional {
                let from = if dropped {
                    let c = core_centre(&s);
                    [c[0], c[1]]
                } else {
                    [s.x, s.y]
                };
                direction_input(direction_to_target(from, target), s.yaw, cfg.frame)
            } else {
                [0.0, 0.0]
            };
            controller.step(&s.joints, world.time(), direction, &mut targets)?;
            if !delayed {
                world.set_targets(&targets)?;
            }
        }
        if world.step_checked() {
            return Err(EvalError::Unstable {
                time_s: world.time(),
            });
        }
        if control_now && delayed {
            world.set_targets(&targets)?;
        }
        if fault.is_some_and(|f| f.at_step == k) {
            world.inject_instability();
        }
        let xy = finite_xy(world)?;
        path_length += (xy[0] - prev[0]).hypot(xy[1] - prev[1]);
        prev = xy;
        if (k + 1) % sample_every == 0 {
            trajectory.push(xy);
        }
    }

    let end = prev;
    let displacement = distance_fitness(start, end);
    let fitness = match cfg.fitness {
        FitnessKind::Distance => displacement,
        FitnessKind::Directional => {
            directional_fitness(path_length, start, end, target, cfg.w_progress)
        }
        FitnessKind::DropDirectional => {
            let core_end = core_centre(&world.state());
            let target3 = [target[0], target[1], core_start[2]];
            drop_directional_fitness(core_start, core_end, target3, cfg.w_progress)
        }
    };
    Ok(EvalResult {
        fitness,
        displacement,
        path_length,
        trajectory,
        nan_inputs: controller.nan_inputs() - nan_before,
    })
}

/// The fitness of [`FitnessKind::DropDirectional`]: total = |E - S|,
/// progress = |T - S| - |T - E| (3-D, m), f = total + w (progress), or 0
/// when total <= 0.01 m.
pub fn drop_directional_fitness(start: [f64; 3], end: [f64; 3], target: [f64; 3], w: f64) -> f64 {
    let total = distance3(end, start);
    if total <= 0.01 {
        return 0.0;
    }
    total + w * (distance3(target, start) - distance3(target, end))
}

/// Decode `genome` on `substrate` and [`evaluate`] the controller.
pub fn evaluate_genome(
    world: &mut SoloWorld,
    genome: &Genome,
    substrate: &Substrate,
    cfg: &EvalConfig,
) -> Result<EvalResult, EvalError> {
    evaluate_genome_with(world, genome, substrate, cfg, None)
}

/// [`evaluate_genome`] with an optional [`InjectedFault`].
pub fn evaluate_genome_with(
    world: &mut SoloWorld,
    genome: &Genome,
    substrate: &Substrate,
    cfg: &EvalConfig,
    fault: Option<InjectedFault>,
) -> Result<EvalResult, EvalError> {
    if substrate.n_joints() != N_JOINTS {
        return Err(EvalError::JointCount {
            expected: N_JOINTS,
            found: substrate.n_joints(),
        });
    }
    let mut controller = substrate.decode(genome);
    run(
        world,
        &mut controller,
        cfg,
        fault,
        crate::fingerprint(genome),
    )
}
