//! One isolated evaluation on a reused solo world.

use arena::{N_JOINTS, Pose, SoloWorld};
use controller::{Controller, Substrate, direction_input};
use neat::Genome;
use serde::{Deserialize, Serialize};

use crate::config::{EvalConfig, FitnessKind};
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
    run(world, controller, cfg, None)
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
) -> Result<EvalResult, EvalError> {
    cfg.validate()?;
    if controller.n_joints() != N_JOINTS {
        return Err(EvalError::JointCount {
            expected: N_JOINTS,
            found: controller.n_joints(),
        });
    }
    world.reset(Pose::new(0.0, 0.0, 0.0))?;
    let steps = cfg.steps();
    let sample_every = cfg.trajectory_every();
    let decimation = u64::from(cfg.decimation);
    let directional = cfg.fitness == FitnessKind::Directional;
    let nan_before = controller.nan_inputs();

    let start = finite_xy(world)?;
    let target = [
        start[0] + cfg.target_offset[0],
        start[1] + cfg.target_offset[1],
    ];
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
                direction_input(direction_to_target([s.x, s.y], target), s.yaw, cfg.frame)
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
    };
    Ok(EvalResult {
        fitness,
        displacement,
        path_length,
        trajectory,
        nan_inputs: controller.nan_inputs() - nan_before,
    })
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
    run(world, &mut controller, cfg, fault)
}
