//! The single-robot world for isolated fitness evaluations.

use std::sync::Arc;

use mujoco_rs::prelude::*;
use world::Torus;

use crate::arena::{Spawn, compile, world_xml};
use crate::error::ArenaError;
use crate::gecko::{GeckoTemplate, SPAWN_HEIGHT};
use crate::sim::{Pose, RobotState, Sim};

/// The compiled one-gecko model. Compile it once and share it (it is
/// `Send + Sync`); each thread makes its own [`SoloWorld`] from it.
#[derive(Debug, Clone)]
pub struct SoloModel {
    model: Arc<MjModel>,
}

impl SoloModel {
    /// Compile the one-gecko world (robot id 0 at the origin).
    pub fn new() -> Result<Self, ArenaError> {
        crate::check_mujoco_version()?;
        let xml = world_xml(
            &GeckoTemplate::ariel(),
            &Torus::default(),
            &[Spawn {
                id: 0,
                pose: Pose::new(0.0, 0.0, 0.0),
            }],
        );
        let sim = compile(&xml, [0])?;
        Ok(Self {
            model: sim.model.clone(),
        })
    }

    /// A fresh world (its own MjData) for one thread.
    pub fn world(&self) -> Result<SoloWorld, ArenaError> {
        Ok(SoloWorld {
            sim: Sim::new(self.model.clone(), [0])?,
        })
    }

    /// The compiled model.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }

    /// Total mass of one gecko, kg.
    pub fn robot_mass() -> f64 {
        match Self::new() {
            Ok(m) => m.model.body_subtreemass()[1],
            Err(_) => f64::NAN,
        }
    }
}

/// One robot alone on an unbounded flat plane (no periodic wrap: the
/// isolated evaluation measures plain planar displacement). Reuse it across
/// evaluations with [`SoloWorld::reset`].
#[derive(Debug)]
pub struct SoloWorld {
    sim: Sim,
}

impl SoloWorld {
    /// Put the robot back at rest at `pose` and time 0.
    pub fn reset(&mut self, pose: Pose) -> Result<(), ArenaError> {
        self.reset_at_height(pose, SPAWN_HEIGHT)
    }

    /// Put the robot back at rest at `pose` and time 0, its body origin
    /// `height` m above the floor (above [`SPAWN_HEIGHT`]: dropped).
    pub fn reset_at_height(&mut self, pose: Pose, height: f64) -> Result<(), ArenaError> {
        if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite() && height.is_finite())
        {
            return Err(ArenaError::BadPose {
                id: 0,
                pose,
                reason: "x, y and yaw must be finite numbers".into(),
            });
        }
        self.sim.data.reset();
        self.sim.arm_reset_warnings();
        self.sim.place(0, pose, height)?;
        self.sim.data.forward();
        Ok(())
    }

    /// Set the joint position targets (actuator order, rad).
    pub fn set_targets(&mut self, targets: &[f64]) -> Result<(), ArenaError> {
        self.sim.set_targets(0, targets)
    }

    /// Write the joint angles (actuator order, rad) into `out`.
    pub fn joint_angles(&self, out: &mut [f64]) -> Result<(), ArenaError> {
        self.sim.joint_angles(0, out)
    }

    /// Torso pose and joint angles.
    pub fn state(&self) -> RobotState {
        self.sim
            .state(0)
            .expect("a solo world always holds robot 0")
    }

    /// Advance physics by one timestep.
    pub fn step(&mut self) {
        self.step_checked();
    }

    /// Advance physics by one timestep; `true` when MuJoCo found the state
    /// unstable (NaN, Inf or huge positions, velocities or accelerations)
    /// and reset the world: the evaluation diverged. MuJoCo prints nothing;
    /// the caller reports it.
    pub fn step_checked(&mut self) -> bool {
        self.sim.step_checked()
    }

    /// Corrupt the state (a NaN in the robot's velocity), so that the next
    /// step trips MuJoCo's instability check. For fault-injection tests of
    /// the divergence path; nothing else calls it.
    pub fn inject_instability(&mut self) {
        if let Some(v) = self.sim.data.qvel_mut().first_mut() {
            *v = f64::NAN;
        }
    }

    /// Simulation time since the last reset, seconds.
    pub fn time(&self) -> f64 {
        self.sim.time()
    }
}
