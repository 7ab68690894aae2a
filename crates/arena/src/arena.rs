//! The shared arena: N geckos on one periodic plane.

use std::collections::BTreeSet;
use std::sync::Arc;

use mujoco_rs::prelude::*;
use serde::{Deserialize, Serialize};
use world::Torus;

use crate::error::ArenaError;
use crate::gecko::{CORE_BODY, GeckoTemplate, N_JOINTS, SPAWN_HEIGHT, robot_prefix};
use crate::sim::{Pose, RobotState, Sim};

/// Settings of the shared arena.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArenaConfig {
    /// World width along x, metres.
    pub width: f64,
    /// World height along y, metres.
    pub height: f64,
    /// Most robots one world may hold.
    pub max_robots: usize,
    /// Height of each body origin when a world is built, metres
    /// (default [`SPAWN_HEIGHT`]: resting height plus 1 cm; higher drops
    /// the robots).
    pub spawn_height: f64,
}

impl Default for ArenaConfig {
    fn default() -> Self {
        Self {
            width: 25.0,
            height: 25.0,
            max_robots: 150,
            spawn_height: SPAWN_HEIGHT,
        }
    }
}

/// One robot of a roster: its id (unique in the world) and spawn pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spawn {
    /// Robot id; its MuJoCo names are prefixed `r<id>_`.
    pub id: u32,
    /// Spawn pose; (x, y) must lie inside the world box.
    pub pose: Pose,
}

impl Spawn {
    /// `n` robots on an even grid over the world, ids 0..n, all facing the
    /// same way (yaw 0). Used by tools and benchmarks that need a roster
    /// without an evolution behind it.
    pub fn grid(n: usize, torus: &Torus) -> Vec<Spawn> {
        let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
        let rows = n.div_ceil(cols).max(1);
        let (dx, dy) = (torus.width() / cols as f64, torus.height() / rows as f64);
        (0..n)
            .map(|i| Spawn {
                id: i as u32,
                pose: Pose::new(
                    ((i % cols) as f64 + 0.5) * dx,
                    ((i / cols) as f64 + 0.5) * dy,
                    0.0,
                ),
            })
            .collect()
    }
}

/// Names and mass of a compiled world, for `spatial-ee model`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelSummary {
    /// Every body name, in body id order (the world body first).
    pub bodies: Vec<String>,
    /// Every joint name, in qpos order.
    pub joints: Vec<String>,
    /// Every actuator name, in ctrl order.
    pub actuators: Vec<String>,
    /// Total mass of one robot, kg.
    pub robot_mass_kg: f64,
    /// Number of robots.
    pub robots: usize,
    /// Number of geoms (floor included).
    pub geoms: usize,
}

/// The shared world. Build it once, then [`Arena::rebuild`] it for every new
/// roster; stepping allocates nothing.
#[derive(Debug)]
pub struct Arena {
    config: ArenaConfig,
    torus: Torus,
    template: GeckoTemplate,
    ids: Vec<u32>,
    xml: String,
    sim: Sim,
    /// qpos, ctrl and time before the step in progress, to put the robots
    /// back if MuJoCo resets the world (sized at rebuild: stepping
    /// allocates nothing).
    before: Snapshot,
    /// Instabilities since the last rebuild.
    resets: u64,
    /// The first half of the step in progress found the world unstable
    /// ([`Arena::step_end`] undoes the step).
    unstable_begun: bool,
}

/// The part of the state a reset must not lose.
#[derive(Debug, Default)]
struct Snapshot {
    qpos: Vec<f64>,
    ctrl: Vec<f64>,
    time: f64,
}

impl Arena {
    /// An empty arena (no robots yet).
    pub fn new(config: ArenaConfig) -> Result<Self, ArenaError> {
        crate::check_mujoco_version()?;
        let torus = Torus::new(config.width, config.height)
            .map_err(|e| ArenaError::Config(e.to_string()))?;
        if config.max_robots == 0 {
            return Err(ArenaError::Config("max_robots must be at least 1".into()));
        }
        if !(SPAWN_HEIGHT..=10.0).contains(&config.spawn_height) {
            return Err(ArenaError::Config(format!(
                "spawn_height {} must be in [{SPAWN_HEIGHT}, 10] m",
                config.spawn_height
            )));
        }
        let template = GeckoTemplate::ariel();
        let xml = world_xml(&template, &torus, &[]);
        let sim = compile(&xml, std::iter::empty())?;
        Ok(Self {
            config,
            torus,
            template,
            ids: Vec::new(),
            xml,
            before: Snapshot::sized(&sim),
            sim,
            resets: 0,
            unstable_begun: false,
        })
    }

    /// Replace the world with one holding exactly `roster`, each robot at
    /// rest at its pose. Robot `i` of the roster is index `i` of every
    /// per-robot call afterwards. On error the previous world stays.
    pub fn rebuild(&mut self, roster: &[Spawn]) -> Result<(), ArenaError> {
        validate_roster(&self.config, &self.torus, roster)?;
        let xml = world_xml_at(
            &self.template,
            &self.torus,
            roster,
            self.config.spawn_height - SPAWN_HEIGHT,
        );
        let sim = compile(&xml, roster.iter().map(|s| s.id))?;
        self.before = Snapshot::sized(&sim);
        self.sim = sim;
        self.resets = 0;
        self.unstable_begun = false;
        self.xml = xml;
        self.ids.clear();
        self.ids.extend(roster.iter().map(|s| s.id));
        Ok(())
    }

    /// The periodic geometry of this world.
    pub fn torus(&self) -> &Torus {
        &self.torus
    }

    /// The settings this arena was made with.
    pub fn config(&self) -> &ArenaConfig {
        &self.config
    }

    /// Robot ids in roster order.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// Number of robots in the world.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether the world holds no robot.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Simulation time since the last rebuild, seconds.
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// The MJCF text of the current world (standalone: MuJoCo's own tools
    /// load it as it is).
    pub fn xml(&self) -> &str {
        &self.xml
    }

    /// The compiled model (shared, read-only).
    pub fn model(&self) -> &Arc<MjModel> {
        &self.sim.model
    }

    /// The live MuJoCo data, read-only (for inspection tools and tests).
    pub fn data(&self) -> &MjData<Arc<MjModel>> {
        &self.sim.data
    }

    /// Set robot `index`'s joint position targets (actuator order, rad).
    /// MuJoCo clips them to the servo range +-pi/2.
    pub fn set_targets(&mut self, index: usize, targets: &[f64]) -> Result<(), ArenaError> {
        self.sim.set_targets(index, targets)
    }

    /// Set every robot's targets from one robot-major slice of len N * 8.
    pub fn set_all_targets(&mut self, targets: &[f64]) -> Result<(), ArenaError> {
        self.sim.set_all_targets(targets)
    }

    /// Write robot `index`'s joint angles (actuator order, rad) into `out`.
    pub fn joint_angles(&self, index: usize, out: &mut [f64]) -> Result<(), ArenaError> {
        self.sim.joint_angles(index, out)
    }

    /// Torso pose and joint angles of robot `index`.
    pub fn state(&self, index: usize) -> Result<RobotState, ArenaError> {
        self.sim.state(index)
    }

    /// Torso position and yaw of robot `index`.
    pub fn pose(&self, index: usize) -> Result<Pose, ArenaError> {
        self.state(index).map(|s| Pose::new(s.x, s.y, s.yaw))
    }

    /// Advance physics by one timestep, then wrap robots that left the box:
    /// [`Arena::step_begin`] and [`Arena::step_end`] with the targets as
    /// they are.
    pub fn step(&mut self) {
        self.step_begin();
        self.step_end();
    }

    /// The first half of a step (`mj_step1`: kinematics, collisions and
    /// constraints of the current positions and velocities), which does
    /// not depend on the targets. Set the step's targets after it, then
    /// call [`Arena::step_end`]: so a driver can compute this half while
    /// the step's targets are still on their way (the DDS lockstep), and
    /// the step is the same arithmetic as [`Arena::step`] with the targets
    /// set first (MuJoCo runs the same stages in the same order).
    pub fn step_begin(&mut self) {
        let data = &self.sim.data;
        self.before.qpos.copy_from_slice(data.qpos());
        self.before.ctrl.copy_from_slice(data.ctrl());
        self.before.time = self.sim.time();
        self.unstable_begun = self.sim.step1_checked();
        if self.unstable_begun {
            // MuJoCo's reset zeroed every target: the robots keep theirs,
            // and the targets set before step_end still go over them.
            self.sim.data.ctrl_mut().copy_from_slice(&self.before.ctrl);
        }
    }

    /// The rest of the step begun by [`Arena::step_begin`] (`mj_step2`:
    /// actuation from the targets, the constraint solver, the integrator),
    /// then the periodic wrap.
    ///
    /// When MuJoCo finds the state unstable (NaN, Inf or huge positions,
    /// velocities or accelerations) it resets the whole world to the
    /// model's spawn poses. That must not teleport every robot: the step is
    /// undone instead (every robot back where it stood before it, at rest,
    /// with its targets), time still advances by one step, and
    /// [`Arena::resets`] counts it for the caller to report.
    pub fn step_end(&mut self) {
        self.before.ctrl.copy_from_slice(self.sim.data.ctrl());
        let begun_unstable = std::mem::take(&mut self.unstable_begun);
        if self.sim.step2_checked() || begun_unstable {
            let data = &mut self.sim.data;
            data.qpos_mut().copy_from_slice(&self.before.qpos);
            data.qvel_mut().fill(0.0);
            data.ctrl_mut().copy_from_slice(&self.before.ctrl);
            data.set_time(self.before.time + self.sim.model.opt().timestep);
            data.forward();
            self.resets += 1;
        }
        self.wrap();
    }

    /// Times MuJoCo found the world unstable since the last rebuild (each
    /// undone by [`Arena::step`]).
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// Move every robot whose torso left [0, W) x [0, H) to the opposite
    /// side by shifting its free joint by a multiple of W or H; velocities
    /// are kept. Returns how many robots were moved.
    pub fn wrap(&mut self) -> usize {
        let mut moved = 0;
        let torus = self.torus;
        let qpos = self.sim.data.qpos_mut();
        for slot in &self.sim.slots {
            let f = slot.free_qpos;
            let shift = torus.wrap_shift([qpos[f], qpos[f + 1]]);
            if shift != [0.0, 0.0] {
                qpos[f] += shift[0];
                qpos[f + 1] += shift[1];
                moved += 1;
            }
        }
        moved
    }

    /// Direct access to the free-joint velocity of robot `index` (vx, vy, vz,
    /// wx, wy, wz), for tests and tools that push robots around.
    pub fn free_velocity_mut(&mut self, index: usize) -> Result<&mut [f64], ArenaError> {
        let f = self.sim.slot(index)?.free_qpos;
        let model = self.sim.model.clone();
        // The free joint is the robot's first joint; its dof address follows
        // from the joint whose qpos address is `f`.
        let jnt = model
            .jnt_qposadr()
            .iter()
            .position(|&a| a as usize == f)
            .ok_or_else(|| ArenaError::Compile("free joint not found".into()))?;
        let dof = model.jnt_dofadr()[jnt] as usize;
        Ok(&mut self.sim.data.qvel_mut()[dof..dof + 6])
    }

    /// Names and mass of the current world.
    pub fn summary(&self) -> ModelSummary {
        summarize(self.model(), self.len())
    }

    /// Write the current world as a standalone MJCF file.
    pub fn save_xml(&self, path: &std::path::Path) -> Result<(), ArenaError> {
        std::fs::write(path, &self.xml).map_err(|source| ArenaError::Io {
            path: path.display().to_string(),
            source,
        })
    }
}

impl Snapshot {
    fn sized(sim: &Sim) -> Self {
        Self {
            qpos: vec![0.0; sim.data.qpos().len()],
            ctrl: vec![0.0; sim.data.ctrl().len()],
            time: 0.0,
        }
    }
}

fn validate_roster(
    config: &ArenaConfig,
    torus: &Torus,
    roster: &[Spawn],
) -> Result<(), ArenaError> {
    if roster.len() > config.max_robots {
        return Err(ArenaError::TooManyRobots {
            requested: roster.len(),
            max: config.max_robots,
        });
    }
    let mut seen = BTreeSet::new();
    for s in roster {
        if !seen.insert(s.id) {
            return Err(ArenaError::DuplicateId(s.id));
        }
        let p = s.pose;
        let bad = |reason: String| ArenaError::BadPose {
            id: s.id,
            pose: p,
            reason,
        };
        if !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()) {
            return Err(bad("x, y and yaw must be finite numbers".into()));
        }
        if !torus.contains(p.xy()) {
            return Err(bad(format!(
                "(x, y) must lie in [0, {}) x [0, {}) m",
                torus.width(),
                torus.height()
            )));
        }
    }
    Ok(())
}

/// The MJCF of a world holding `roster`.
pub(crate) fn world_xml(template: &GeckoTemplate, torus: &Torus, roster: &[Spawn]) -> String {
    world_xml_at(template, torus, roster, 0.0)
}

/// [`world_xml`] with every robot `lift` m above its resting spawn height.
fn world_xml_at(template: &GeckoTemplate, torus: &Torus, roster: &[Spawn], lift: f64) -> String {
    let (w, h) = (torus.width(), torus.height());
    let mut xml = String::with_capacity(2048 + roster.len() * 6500);
    xml.push_str(template.header());
    xml.push_str("<worldbody>\n");
    xml.push_str("    <light name=\"sun\" pos=\"0 0 10\" dir=\"0 0 -1\" directional=\"true\"/>\n");
    // A plane collides everywhere whatever its size; the size only draws the
    // periodic world box.
    xml.push_str(&format!(
        "    <geom name=\"floor\" type=\"plane\" pos=\"{} {} 0\" size=\"{} {} 0.05\" rgba=\"0.8 0.8 0.8 1\"/>\n",
        w / 2.0,
        h / 2.0,
        w / 2.0,
        h / 2.0
    ));
    for s in roster {
        template.write_body(
            &mut xml,
            &robot_prefix(s.id),
            [s.pose.x, s.pose.y, lift],
            s.pose.yaw,
        );
    }
    xml.push_str("  </worldbody>\n  <actuator>\n");
    for s in roster {
        template.write_actuators(&mut xml, &robot_prefix(s.id));
    }
    xml.push_str("  </actuator>\n</mujoco>\n");
    xml
}

pub(crate) fn compile(xml: &str, ids: impl IntoIterator<Item = u32>) -> Result<Sim, ArenaError> {
    let model = MjModel::from_xml_string(xml).map_err(|e| ArenaError::Compile(format!("{e:?}")))?;
    Sim::new(Arc::new(model), ids)
}

pub(crate) fn summarize(model: &MjModel, robots: usize) -> ModelSummary {
    let names = |kind: MjtObjBase, n: i64| -> Vec<String> {
        (0..n.max(0) as usize)
            .map(|i| model.id_to_name(kind, i).unwrap_or("").to_string())
            .collect()
    };
    let ffi = model.ffi();
    let bodies = names(MjtObjBase::mjOBJ_BODY, ffi.nbody);
    let robot_mass_kg = match bodies
        .iter()
        .position(|b| b.ends_with(&format!("_{CORE_BODY}")))
    {
        Some(core) => model.body_subtreemass()[core],
        None => crate::solo::SoloModel::robot_mass(),
    };
    ModelSummary {
        joints: names(MjtObjBase::mjOBJ_JOINT, ffi.njnt),
        actuators: names(MjtObjBase::mjOBJ_ACTUATOR, ffi.nu),
        bodies,
        robot_mass_kg,
        robots,
        geoms: ffi.ngeom as usize,
    }
}

// Keep the joint count in one place for the flat target slices.
const _: () = assert!(N_JOINTS == 8);
