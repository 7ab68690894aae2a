//! The in-process ports: MuJoCo evaluation and mating window.

use arena::{Arena, ArenaConfig, N_JOINTS, Pose, SoloModel, Spawn};
use config::{ExperimentConfig, FitnessKind};
use controller::{Controller, Substrate, direction_input};
use evaluation::{EvalConfig, Evaluator};
use evolution::{
    EngineError, EvalPurpose, Evaluate, MatingWindow, PortError, WindowOutcome, WindowSpec,
    bias_vector_with,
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

/// Test-only fault injection: with `SPATIAL_EE_FAULT_DIVERGE_EVERY=K` in the
/// environment, every genome whose [`evaluation::fingerprint`] is a multiple
/// of K has its isolated evaluation corrupted after its first physics step,
/// so the divergence path runs end to end (MuJoCo's check, fitness 0, the
/// records) in both drivers. Never set in a real run.
pub const FAULT_DIVERGE_ENV: &str = "SPATIAL_EE_FAULT_DIVERGE_EVERY";

impl LocalEvaluator {
    /// Evaluators for `config` over `threads` threads (0: every core).
    pub fn new(config: &ExperimentConfig, threads: usize) -> Result<Self, EngineError> {
        let model = SoloModel::new().map_err(simulation)?;
        let substrate = config.substrate.validate().map_err(refused)?;
        // The robot evaluated is the robot of the window: the same
        // sensing-to-actuation delay.
        let birth_cfg = EvalConfig {
            actuation_delay_steps: config.window.actuation_delay_steps,
            seed: config.seed,
            ..config.evaluation.clone()
        };
        let incubation_cfg = EvalConfig {
            fitness: FitnessKind::Directional,
            ..birth_cfg.clone()
        };
        let mut birth = Evaluator::new(model.clone(), substrate.clone(), birth_cfg, threads)
            .map_err(simulation)?;
        let mut incubation =
            Evaluator::new(model, substrate, incubation_cfg, threads).map_err(simulation)?;
        if let Some(every) = std::env::var(FAULT_DIVERGE_ENV)
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
        {
            tracing::info!(
                every,
                "fault injection: evaluations of some genomes will diverge"
            );
            birth = birth.with_divergence_every(every);
            incubation = incubation.with_divergence_every(every);
        }
        Ok(Self { birth, incubation })
    }

    /// The threads each batch runs on (resolved: never 0).
    pub fn threads(&self) -> usize {
        self.birth.threads()
    }
}

/// A failure of MuJoCo or an evaluation in this process.
fn simulation(e: impl std::fmt::Display) -> EngineError {
    PortError::Simulation(e.to_string()).into()
}

/// A setting this port cannot run.
fn refused(e: impl std::fmt::Display) -> EngineError {
    PortError::Refused(e.to_string()).into()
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
        // A diverged evaluation is reported as NaN: the engine scores it 0
        // and records it with the genome's id.
        evaluator
            .evaluate(&owned)
            .into_iter()
            .map(|r| match r {
                Ok(e) => Ok(e.fitness),
                Err(e) if e.is_divergence() => Ok(f64::NAN),
                Err(e) => Err(simulation(e)),
            })
            .collect()
    }
}

/// What drives the robots of a window: at every control step it gets each
/// slot's joint angles (actuator order), the CPG time and the direction
/// inputs (already in the configured frame), and then fills each slot's
/// joint targets. In-process the slots' decoded controllers answer directly
/// ([`LocalControl`]); the physics node answers over DDS.
///
/// A control step is two calls so that a driver may overlap them with
/// physics: with `window.actuation_delay_steps: 1` the window runner steps
/// the arena between [`ControlPort::send`] and [`ControlPort::receive`]
/// (the targets act from the next physics step on); with 0 it runs the
/// half of the step that does not depend on the targets between them
/// ([`Arena::step_begin`]) and the rest after the targets are set.
pub trait ControlPort {
    /// A new window with these robots is about to start.
    fn begin(&mut self, spec: &WindowSpec<'_>) -> Result<(), EngineError>;
    /// Hand out one control step's inputs of every slot. `step` counts
    /// physics steps from 0, `t` is [`step_time`] of it.
    fn send(
        &mut self,
        step: u64,
        t: f64,
        joints: &[[f64; N_JOINTS]],
        directions: &[[f64; 2]],
    ) -> Result<(), EngineError>;
    /// The answers to the last [`ControlPort::send`] (of physics step
    /// `step`): each slot's targets; a slot without an answer keeps what
    /// `targets` holds.
    fn receive(&mut self, step: u64, targets: &mut [[f64; N_JOINTS]]) -> Result<(), EngineError>;
}

/// Simulation time of physics step `step`, s: integer nanoseconds / 1e9.
/// Both the in-process runner and the DDS nodes (from the JointState
/// stamp) use this one formula, so their controllers see identical times.
pub fn step_time(step: u64) -> f64 {
    (step * arena::TIMESTEP_NS) as f64 / 1e9
}

/// The in-process control: each slot's decoded controller, or for the
/// slots of `slots.open_loop` the open-loop gait (their genomes are not
/// decoded).
#[derive(Debug)]
pub struct LocalControl {
    substrate: Substrate,
    slots: config::SlotsConfig,
    /// Per slot of the window: its decoded controller, `None` for an
    /// open-loop slot.
    controllers: Vec<Option<Controller>>,
    /// Per slot: the targets of the last control step, until received.
    targets: Vec<[f64; N_JOINTS]>,
}

impl LocalControl {
    /// Controllers decoded with `substrate`; the slots of `slots.open_loop`
    /// run `slots.gait`. External slots cannot run in process: refused.
    pub fn new(substrate: Substrate, slots: &config::SlotsConfig) -> Result<Self, EngineError> {
        if !slots.external.is_empty() {
            return Err(PortError::Refused(format!(
                "slots.external = {:?}: external slots are driven by a ROS 2 node over DDS; run \
                 this config with launch_scripts/ecosystem.sh (or run the slot's gait in process \
                 with slots.open_loop)",
                slots.external
            ))
            .into());
        }
        Ok(Self {
            substrate,
            slots: slots.clone(),
            controllers: Vec::new(),
            targets: Vec::new(),
        })
    }
}

impl ControlPort for LocalControl {
    fn begin(&mut self, spec: &WindowSpec<'_>) -> Result<(), EngineError> {
        self.controllers = spec
            .robots
            .iter()
            .enumerate()
            .map(|(k, r)| (!self.slots.is_open_loop(k)).then(|| self.substrate.decode(r.genome)))
            .collect();
        Ok(())
    }

    fn send(
        &mut self,
        _step: u64,
        t: f64,
        joints: &[[f64; N_JOINTS]],
        directions: &[[f64; 2]],
    ) -> Result<(), EngineError> {
        // The CPG inputs depend on time alone: once per step for everyone.
        let cpg = controller::cpg_signals(self.substrate.cpg_omega(), t);
        self.targets.resize(self.controllers.len(), [0.0; N_JOINTS]);
        for (i, c) in self.controllers.iter_mut().enumerate() {
            match c {
                Some(c) => c
                    .step_with_cpg(&joints[i], cpg, directions[i], &mut self.targets[i])
                    .map_err(simulation)?,
                None => self.slots.gait.targets(t, &mut self.targets[i]),
            }
        }
        Ok(())
    }

    fn receive(&mut self, _step: u64, targets: &mut [[f64; N_JOINTS]]) -> Result<(), EngineError> {
        targets[..self.targets.len()].copy_from_slice(&self.targets);
        Ok(())
    }
}

/// The shared arena for mating windows: every live robot, the movement
/// bias, stepped for the window's duration, driven through a
/// [`ControlPort`].
#[derive(Debug)]
pub struct WindowRunner {
    arena: Arena,
    config: ExperimentConfig,
    torus: Torus,
    /// Physics steps of the last window (for benchmarks).
    pub last_steps: usize,
    /// When set, the ctrl vector of every physics step of the next window
    /// is appended here (benchmarks replay it on bare mj_step).
    pub ctrl_log: Option<Vec<f64>>,
}

impl WindowRunner {
    /// A window runner for `config`.
    pub fn new(config: &ExperimentConfig) -> Result<Self, EngineError> {
        let arena = Arena::new(ArenaConfig {
            width: config.world.width,
            height: config.world.height,
            max_robots: config::MAX_ROBOTS,
            spawn_height: config.compat.spawn_height.unwrap_or(arena::SPAWN_HEIGHT),
        })
        .map_err(simulation)?;
        let torus = *arena.torus();
        Ok(Self {
            arena,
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

    /// Run the window of `spec`, the robots driven by `control`; `observe`
    /// sees the arena after every physics step (for /clock, poses).
    pub fn run(
        &mut self,
        spec: &WindowSpec<'_>,
        control: &mut impl ControlPort,
        observe: &mut dyn FnMut(u64, &Arena),
    ) -> Result<WindowOutcome, EngineError> {
        let n = spec.robots.len();
        let roster = spec
            .robots
            .iter()
            .map(|r| {
                let id = u32::try_from(r.id)
                    .map_err(|_| PortError::Refused(format!("robot id {} exceeds u32", r.id)))?;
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
                arena_resets: 0,
            });
        }
        self.arena.rebuild(&roster).map_err(simulation)?;
        control.begin(spec)?;

        let w = &self.config.window;
        let steps = (w.duration_s / arena::TIMESTEP).round() as usize;
        let decimation = w.decimation.max(1) as usize;
        let delayed = w.actuation_delay_steps > 0;
        let sample_every = ((w.trajectory_interval_s / arena::TIMESTEP).round() as usize).max(1);
        // Sampled whatever `records.trajectories` says: the path is what
        // foraging and the contest measure the metres walked on, and the
        // records settings must never change the dynamics (the writer
        // alone skips them when they are off).
        let mut trajectories: Vec<Vec<Vec2>> = (0..n)
            .map(|_| Vec::with_capacity(steps / sample_every + 2))
            .collect();
        let mut positions: Vec<Vec2> = spec.robots.iter().map(|r| r.position).collect();
        let mut yaws: Vec<f64> = spec.robots.iter().map(|r| r.yaw).collect();
        let mut joints = vec![[0.0; N_JOINTS]; n];
        let mut directions = vec![[0.0; 2]; n];
        let mut targets = vec![[0.0; N_JOINTS]; n];
        let compat = &self.config.compat;
        for step in 0..=steps {
            let sample = step % sample_every == 0;
            let control_now = step < steps && step % decimation == 0;
            if sample || control_now || step == steps {
                for i in 0..n {
                    let s = self.arena.state(i).map_err(simulation)?;
                    positions[i] = if compat.core_geom_position {
                        core_geom_xy(&s)
                    } else {
                        [s.x, s.y]
                    };
                    yaws[i] = s.yaw;
                    joints[i] = s.joints;
                    if sample {
                        trajectories[i].push(positions[i]);
                    }
                }
            }
            if step == steps {
                break;
            }
            if control_now {
                for (i, d) in directions.iter_mut().enumerate() {
                    let world_dir = bias_vector_with(
                        w.bias,
                        &self.torus,
                        i,
                        &positions,
                        spec.zones,
                        spec.robots[i].zone,
                        compat.neighbor_dead_zone,
                    );
                    *d = direction_input(world_dir, yaws[i], w.frame);
                }
                control.send(step as u64, step_time(step as u64), &joints, &directions)?;
            }
            // The half of the step that does not depend on the targets runs
            // while the control port computes (or the network carries) them.
            self.arena.step_begin();
            if control_now && !delayed {
                apply(&mut self.arena, control, step as u64, &mut targets)?;
            }
            if let Some(log) = &mut self.ctrl_log {
                log.extend_from_slice(self.arena.data().ctrl());
            }
            // Delayed: this step runs on the previous targets while the
            // control port computes (or the network carries) the new ones.
            self.arena.step_end();
            if control_now && delayed {
                apply(&mut self.arena, control, step as u64, &mut targets)?;
            }
            observe(step as u64 + 1, &self.arena);
        }
        self.last_steps = steps;
        Ok(WindowOutcome {
            positions,
            yaws,
            trajectories,
            arena_resets: u32::try_from(self.arena.resets()).unwrap_or(u32::MAX),
        })
    }
}

/// `compat.core_geom_position`: the planar centre of a robot's core box
/// ([`arena::CORE_GEOM_OFFSET`] turned by its yaw), where the authors'
/// code tracks a robot.
fn core_geom_xy(s: &arena::RobotState) -> Vec2 {
    let c = evaluation::core_centre(s);
    [c[0], c[1]]
}

/// The answers of the control step of `step`, as the arena's targets.
fn apply(
    arena: &mut Arena,
    control: &mut impl ControlPort,
    step: u64,
    targets: &mut [[f64; N_JOINTS]],
) -> Result<(), EngineError> {
    control.receive(step, targets)?;
    for (i, t) in targets.iter().enumerate() {
        arena.set_targets(i, t).map_err(simulation)?;
    }
    Ok(())
}

/// The in-process mating window: a [`WindowRunner`] driven by the slots'
/// decoded controllers.
#[derive(Debug)]
pub struct LocalWindow {
    /// The arena loop.
    pub runner: WindowRunner,
    control: LocalControl,
}

impl LocalWindow {
    /// A window for `config`.
    pub fn new(config: &ExperimentConfig) -> Result<Self, EngineError> {
        Ok(Self {
            runner: WindowRunner::new(config)?,
            control: LocalControl::new(
                config.substrate.validate().map_err(refused)?,
                &config.slots,
            )?,
        })
    }
}

impl MatingWindow for LocalWindow {
    fn run(&mut self, spec: &WindowSpec<'_>) -> Result<WindowOutcome, EngineError> {
        self.runner.run(spec, &mut self.control, &mut |_, _| {})
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Targets that depend on the step alone, so two windows that differ
    /// only in the delay can be compared step by step.
    struct Clocked {
        step: u64,
    }

    impl ControlPort for Clocked {
        fn begin(&mut self, _: &WindowSpec<'_>) -> Result<(), EngineError> {
            Ok(())
        }
        fn send(
            &mut self,
            step: u64,
            _: f64,
            _: &[[f64; N_JOINTS]],
            _: &[[f64; 2]],
        ) -> Result<(), EngineError> {
            self.step = step;
            Ok(())
        }
        fn receive(&mut self, _: u64, targets: &mut [[f64; N_JOINTS]]) -> Result<(), EngineError> {
            for (i, t) in targets.iter_mut().enumerate() {
                *t = [0.05 * (self.step + 1) as f64 + 0.01 * i as f64; N_JOINTS];
            }
            Ok(())
        }
    }

    fn genomes(n: usize) -> Vec<Genome> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut tracker = neat::InnovationTracker::new();
        let variation = neat::VariationConfig::default();
        (0..n)
            .map(|_| Genome::random(&variation, &mut tracker, &mut rng))
            .collect()
    }

    fn spec(genomes: &[Genome]) -> WindowSpec<'_> {
        WindowSpec {
            generation: 1,
            robots: genomes
                .iter()
                .enumerate()
                .map(|(i, g)| evolution::WindowRobot {
                    id: i as u64,
                    genome: g,
                    position: [2.0 + 3.0 * i as f64, 5.0],
                    yaw: 0.3 * i as f64,
                    zone: None,
                })
                .collect(),
            zones: &[],
        }
    }

    fn config(delay: u32, window_s: f64) -> ExperimentConfig {
        let mut c = ExperimentConfig::default();
        c.window.duration_s = window_s;
        c.window.actuation_delay_steps = delay;
        c.window.bias = config::Bias::NearestNeighbor;
        c.evaluation.duration_s = window_s;
        c
    }

    #[test]
    fn a_delay_of_one_step_applies_each_command_one_physics_step_later() {
        let genomes = genomes(2);
        let logs: Vec<Vec<f64>> = [0, 1]
            .into_iter()
            .map(|delay| {
                let mut runner = WindowRunner::new(&config(delay, 0.02)).expect("runner");
                runner.ctrl_log = Some(Vec::new());
                runner
                    .run(&spec(&genomes), &mut Clocked { step: 0 }, &mut |_, _| {})
                    .expect("window");
                runner.ctrl_log.take().expect("log")
            })
            .collect();
        let nu = 2 * N_JOINTS;
        let (now, delayed) = (&logs[0], &logs[1]);
        assert_eq!(now.len(), 10 * nu, "10 physics steps of 2 robots");
        assert_eq!(delayed.len(), now.len());
        assert!(
            delayed[..nu].iter().all(|&c| c == 0.0),
            "step 0 on zero targets"
        );
        assert_eq!(
            delayed[nu..],
            now[..now.len() - nu],
            "the rest one step later"
        );
    }

    #[test]
    fn a_delay_changes_the_window_and_the_evaluations() {
        let genomes = genomes(3);
        let refs: Vec<&Genome> = genomes.iter().collect();
        let [(p0, f0), (p1, f1)] = [0, 1].map(|delay| {
            let c = config(delay, 0.5);
            let mut window = LocalWindow::new(&c).expect("window");
            let out = window.run(&spec(&genomes)).expect("window runs");
            let mut eval = LocalEvaluator::new(&c, 1).expect("evaluator");
            let fitness = eval
                .evaluate(&refs, EvalPurpose::Birth)
                .expect("evaluations");
            (out.positions, fitness)
        });
        assert_ne!(p0, p1, "the delay moves the robots differently");
        assert_ne!(f0, f1, "the evaluated robot has the delay too");
        // Deterministic all the same.
        let c = config(1, 0.5);
        let again = LocalWindow::new(&c)
            .expect("window")
            .run(&spec(&genomes))
            .expect("window runs");
        assert_eq!(again.positions, p1);
    }

    #[test]
    fn with_the_core_position_a_window_reports_core_centres_and_a_drop_lands() {
        let genomes = genomes(2);
        let run = |core: bool, height: Option<f64>| {
            let mut c = config(0, 0.002);
            c.compat.core_geom_position = core;
            c.compat.spawn_height = height;
            let mut runner = WindowRunner::new(&c).expect("runner");
            let out = runner
                .run(&spec(&genomes), &mut Clocked { step: 0 }, &mut |_, _| {})
                .expect("window");
            let z: Vec<f64> = (0..2)
                .map(|i| runner.arena().state(i).expect("state").z)
                .collect();
            (out, z)
        };
        let (origin, z_rest) = run(false, None);
        let (core, _) = run(true, None);
        for i in 0..2 {
            let yaw = origin.yaws[i];
            let [ox, oy] = origin.positions[i];
            let want = [ox - 0.10 * yaw.sin(), oy + 0.10 * yaw.cos()];
            assert!(
                (core.positions[i][0] - want[0]).abs() < 1e-9
                    && (core.positions[i][1] - want[1]).abs() < 1e-9,
                "robot {i}: {:?} against {want:?}",
                core.positions[i]
            );
            // The trajectory samples are core centres too.
            assert_eq!(core.trajectories[i][0].len(), 2);
        }
        // One step after a spawn at 0.237 m the robots are still falling,
        // 0.127 m above where they rest after a spawn at 0.11 m.
        let (_, z_drop) = run(false, Some(0.237));
        for i in 0..2 {
            assert!(
                (z_drop[i] - z_rest[i] - 0.127).abs() < 0.01,
                "{z_drop:?} {z_rest:?}"
            );
        }
    }

    #[test]
    fn the_qpos_place_of_each_joint_is_the_compiled_gecko_qpos_order() {
        let genomes = genomes(1);
        let mut runner = WindowRunner::new(&config(0, 0.002)).expect("runner");
        runner
            .run(&spec(&genomes), &mut Clocked { step: 0 }, &mut |_, _| {})
            .expect("window");
        let model = runner.arena().model();
        let qposadr = model.jnt_qposadr();
        // Joint 0 is the free joint (7 qpos); the hinges follow in tree order.
        let addresses: Vec<usize> = arena::JOINT_NAMES
            .iter()
            .map(|name| {
                let id = model
                    .name_to_id(
                        mujoco_rs::prelude::MjtObjBase::mjOBJ_JOINT,
                        &format!("r0_{name}"),
                    )
                    .expect("joint");
                qposadr[id] as usize - 7
            })
            .collect();
        assert_eq!(addresses, controller::GECKO_QPOS_PLACE.to_vec());
    }
}
