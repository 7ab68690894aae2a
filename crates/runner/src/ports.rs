//! The in-process ports: MuJoCo evaluation and mating window.

use arena::{Arena, ArenaConfig, N_JOINTS, Pose, SoloModel, Spawn};
use config::{ExperimentConfig, FitnessKind};
use controller::{Controller, Substrate, direction_input};
use evaluation::{EvalConfig, Evaluator};
use evolution::{
    EngineError, EvalPurpose, Evaluate, MatingWindow, WindowOutcome, WindowSpec, bias_vector,
};
use neat::Genome;
use world::{Torus, Vec2};

/// Isolated evaluations on all cores (results independent of the thread
/// count): the configured fitness at birth, directional fitness for the
/// incubation EA.
#[derive(Debug)]
pub struct LocalEvaluator {
    birth: Evaluator,
    incubation: Evaluator,
}

impl LocalEvaluator {
    /// Evaluators for `config` over `threads` threads (0: every core).
    pub fn new(config: &ExperimentConfig, threads: usize) -> Result<Self, EngineError> {
        let model = SoloModel::new().map_err(port)?;
        let substrate = config.substrate.validate().map_err(port)?;
        let incubation_cfg = EvalConfig {
            fitness: FitnessKind::Directional,
            ..config.evaluation.clone()
        };
        Ok(Self {
            birth: Evaluator::new(
                model.clone(),
                substrate.clone(),
                config.evaluation.clone(),
                threads,
            )
            .map_err(port)?,
            incubation: Evaluator::new(model, substrate, incubation_cfg, threads).map_err(port)?,
        })
    }
}

fn port(e: impl std::fmt::Display) -> EngineError {
    EngineError::Port(e.to_string())
}

impl Evaluate for LocalEvaluator {
    fn evaluate(
        &mut self,
        genomes: &[&Genome],
        purpose: EvalPurpose,
    ) -> Result<Vec<f64>, EngineError> {
        let evaluator = match purpose {
            EvalPurpose::Birth => &self.birth,
            EvalPurpose::Incubation => &self.incubation,
        };
        let owned: Vec<Genome> = genomes.iter().map(|g| (*g).clone()).collect();
        evaluator
            .evaluate(&owned)
            .into_iter()
            .map(|r| r.map(|e| e.fitness).map_err(port))
            .collect()
    }
}

/// The shared arena: every live robot, its decoded controller, the
/// movement bias, for the window's duration.
#[derive(Debug)]
pub struct LocalWindow {
    arena: Arena,
    substrate: Substrate,
    config: ExperimentConfig,
    torus: Torus,
    /// Physics steps of the last window (for benchmarks).
    pub last_steps: usize,
    /// When set, the ctrl vector of every physics step of the next window
    /// is appended here (benchmarks replay it on bare mj_step).
    pub ctrl_log: Option<Vec<f64>>,
}

impl LocalWindow {
    /// A window runner for `config`.
    pub fn new(config: &ExperimentConfig) -> Result<Self, EngineError> {
        let arena = Arena::new(ArenaConfig {
            width: config.world.width,
            height: config.world.height,
            max_robots: config::MAX_ROBOTS.max(config.population.max + 1),
        })
        .map_err(port)?;
        let torus = *arena.torus();
        Ok(Self {
            arena,
            substrate: config.substrate.validate().map_err(port)?,
            config: config.clone(),
            torus,
            last_steps: 0,
            ctrl_log: None,
        })
    }

    /// The arena of the last window (for benchmarks and tools).
    pub fn arena(&self) -> &Arena {
        &self.arena
    }
}

impl MatingWindow for LocalWindow {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        let n = spec.robots.len();
        let roster = spec
            .robots
            .iter()
            .map(|r| {
                let id = u32::try_from(r.id)
                    .map_err(|_| EngineError::Port(format!("robot id {} exceeds u32", r.id)))?;
                Ok(Spawn {
                    id,
                    pose: Pose::new(r.position[0], r.position[1], r.yaw),
                })
            })
            .collect::<Result<Vec<_>, EngineError>>()?;
        // More robots than one world holds: the run is exploding; report
        // them where they stood and let termination end it.
        if n > self.arena.config().max_robots {
            return Ok(WindowOutcome {
                positions: spec.robots.iter().map(|r| r.position).collect(),
                yaws: spec.robots.iter().map(|r| r.yaw).collect(),
                trajectories: vec![Vec::new(); n],
            });
        }
        self.arena.rebuild(&roster).map_err(port)?;
        let mut controllers: Vec<Controller> = spec
            .robots
            .iter()
            .map(|r| self.substrate.decode(r.genome))
            .collect();

        let w = &self.config.window;
        let steps = (w.duration_s / arena::TIMESTEP).round() as usize;
        let decimation = w.decimation.max(1) as usize;
        let sample_every = ((w.trajectory_interval_s / arena::TIMESTEP).round() as usize).max(1);
        let record = self.config.records.trajectories;
        let mut trajectories: Vec<Vec<Vec2>> = (0..n)
            .map(|_| Vec::with_capacity(if record { steps / sample_every + 2 } else { 0 }))
            .collect();
        let mut positions: Vec<Vec2> = spec.robots.iter().map(|r| r.position).collect();
        let mut yaws: Vec<f64> = spec.robots.iter().map(|r| r.yaw).collect();
        let mut joints = [0.0; N_JOINTS];
        let mut targets = [0.0; N_JOINTS];
        for step in 0..=steps {
            let sample = record && step % sample_every == 0;
            let control = step < steps && step % decimation == 0;
            if sample || control || step == steps {
                for i in 0..n {
                    let s = self.arena.state(i).map_err(port)?;
                    positions[i] = [s.x, s.y];
                    yaws[i] = s.yaw;
                    if sample {
                        trajectories[i].push(positions[i]);
                    }
                }
            }
            if step == steps {
                break;
            }
            if control {
                let t = self.arena.time();
                for (i, c) in controllers.iter_mut().enumerate() {
                    let world_dir = bias_vector(
                        w.bias,
                        &self.torus,
                        i,
                        &positions,
                        spec.zones,
                        spec.robots[i].zone,
                    );
                    let dir = direction_input(world_dir, yaws[i], w.frame);
                    self.arena.joint_angles(i, &mut joints).map_err(port)?;
                    c.step(&joints, t, dir, &mut targets).map_err(port)?;
                    self.arena.set_targets(i, &targets).map_err(port)?;
                }
            }
            if let Some(log) = &mut self.ctrl_log {
                log.extend_from_slice(self.arena.data().ctrl());
            }
            self.arena.step();
        }
        self.last_steps = steps;
        Ok(WindowOutcome {
            positions,
            yaws,
            trajectories,
        })
    }
}
