//! Per-robot state access shared by the arena and the solo world.

use std::sync::Arc;

use mujoco_rs::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::ArenaError;
use crate::gecko::{CORE_BODY, JOINT_NAMES, N_JOINTS, ROOT_JOINT, robot_prefix};

/// A planar pose: position (m) and yaw about the world z axis (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Yaw, radians (0: the robot's core -> butt axis points along +y).
    pub yaw: f64,
}

impl Pose {
    /// A pose from its parts.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// Position on the plane.
    pub fn xy(&self) -> [f64; 2] {
        [self.x, self.y]
    }
}

/// What one robot reports after a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotState {
    /// Torso position and yaw.
    pub x: f64,
    /// Torso y, metres.
    pub y: f64,
    /// Torso height, metres.
    pub z: f64,
    /// Yaw, radians, in (-pi, pi].
    pub yaw: f64,
    /// Joint angles in actuator order, radians.
    pub joints: [f64; N_JOINTS],
}

/// Where one robot's numbers live in qpos, qvel and ctrl.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RobotSlots {
    /// qpos address of the free joint (x, y, z, qw, qx, qy, qz).
    pub free_qpos: usize,
    /// qpos address of each actuated joint, in actuator order.
    pub joint_qpos: [usize; N_JOINTS],
    /// ctrl index of each actuator, in actuator order.
    pub ctrl: [usize; N_JOINTS],
}

impl RobotSlots {
    /// Look the robot's joints and actuators up by name, so that the qpos
    /// tree order and the actuator order cannot be confused.
    pub fn find(model: &MjModel, prefix: &str) -> Result<Self, ArenaError> {
        let missing = |kind: &str, name: &str| {
            ArenaError::Compile(format!("{kind} `{name}` not in the compiled world"))
        };
        let qposadr = model.jnt_qposadr();
        let root = format!("{prefix}{ROOT_JOINT}");
        let root_id = model
            .name_to_id(MjtObjBase::mjOBJ_JOINT, &root)
            .ok_or_else(|| missing("joint", &root))?;
        let core = format!("{prefix}{CORE_BODY}");
        model
            .name_to_id(MjtObjBase::mjOBJ_BODY, &core)
            .ok_or_else(|| missing("body", &core))?;
        let mut joint_qpos = [0; N_JOINTS];
        let mut ctrl = [0; N_JOINTS];
        let trnid = model.actuator_trnid();
        for (k, name) in JOINT_NAMES.iter().enumerate() {
            let full = format!("{prefix}{name}");
            let jid = model
                .name_to_id(MjtObjBase::mjOBJ_JOINT, &full)
                .ok_or_else(|| missing("joint", &full))?;
            let aid = model
                .name_to_id(MjtObjBase::mjOBJ_ACTUATOR, &full)
                .ok_or_else(|| missing("actuator", &full))?;
            if trnid[aid][0] as usize != jid {
                return Err(ArenaError::Compile(format!(
                    "actuator `{full}` does not drive joint `{full}`"
                )));
            }
            joint_qpos[k] = qposadr[jid] as usize;
            ctrl[k] = aid;
        }
        Ok(Self {
            free_qpos: qposadr[root_id] as usize,
            joint_qpos,
            ctrl,
        })
    }
}

/// The warnings after which MuJoCo resets the whole data by itself (NaN,
/// Inf or huge values in qpos, qvel or qacc: its automatic reset).
const RESET_WARNINGS: [MjtWarning; 3] = [
    MjtWarning::mjWARN_BADQPOS,
    MjtWarning::mjWARN_BADQVEL,
    MjtWarning::mjWARN_BADQACC,
];

/// What [`Sim::arm_reset_warnings`] writes into the reset warnings'
/// counters. MuJoCo prints a warning (to stdout and to `MUJOCO_LOG.TXT` in
/// the working folder) only when its counter is 0, and its reset zeroes
/// every counter: with the counters at this mark, MuJoCo stays quiet and
/// any change of them shows that it found the state unstable. The callers
/// log and count that themselves.
const ARMED: i32 = 1_000_000;

/// A compiled model with its data and the slots of every robot in it.
#[derive(Debug)]
pub(crate) struct Sim {
    pub model: Arc<MjModel>,
    pub data: MjData<Arc<MjModel>>,
    pub slots: Vec<RobotSlots>,
}

impl Sim {
    pub fn new(
        model: Arc<MjModel>,
        ids: impl IntoIterator<Item = u32>,
    ) -> Result<Self, ArenaError> {
        let slots = ids
            .into_iter()
            .map(|id| RobotSlots::find(&model, &robot_prefix(id)))
            .collect::<Result<Vec<_>, _>>()?;
        let data =
            MjData::try_new(model.clone()).map_err(|e| ArenaError::Compile(e.to_string()))?;
        let mut sim = Self { model, data, slots };
        sim.arm_reset_warnings();
        Ok(sim)
    }

    /// Put the reset warnings' counters at [`ARMED`] (after a new data, a
    /// reset, or a detected instability).
    pub fn arm_reset_warnings(&mut self) {
        let warnings = self.data.warning_mut();
        for w in RESET_WARNINGS {
            warnings[w as usize].number = ARMED;
        }
    }

    /// One `mj_step`; `true` when MuJoCo found the state unstable during it
    /// (and, by its automatic reset, put the whole data back to the model's
    /// initial state). The warnings are re-armed for the next step.
    pub fn step_checked(&mut self) -> bool {
        self.data.step();
        self.unstable()
    }

    /// The first half of a step, `mj_step1`: everything that depends on
    /// positions and velocities alone (kinematics, collisions, the
    /// constraints, bias forces), none of it on the controls. The controls
    /// may be set between it and [`Sim::step2_checked`]. `true` when
    /// MuJoCo found the positions or velocities unstable and reset the
    /// data (controls included), as [`Sim::step_checked`].
    pub fn step1_checked(&mut self) -> bool {
        self.data.step1();
        self.unstable()
    }

    /// The second half, `mj_step2` (actuation, the constraint solver, the
    /// integrator); with [`Sim::step1`] before it the same arithmetic as
    /// one `mj_step` with the controls set first (MuJoCo runs the same
    /// stages in the same order for the implicit and Euler integrators).
    /// `true` when MuJoCo found the state unstable in this half.
    pub fn step2_checked(&mut self) -> bool {
        self.data.step2();
        self.unstable()
    }

    /// Whether a reset warning fired since the last arming (re-arms them).
    fn unstable(&mut self) -> bool {
        let warnings = self.data.warning();
        let unstable = RESET_WARNINGS
            .iter()
            .any(|&w| warnings[w as usize].number != ARMED);
        if unstable {
            self.arm_reset_warnings();
        }
        unstable
    }

    pub fn slot(&self, index: usize) -> Result<&RobotSlots, ArenaError> {
        self.slots.get(index).ok_or(ArenaError::RobotIndex {
            index,
            len: self.slots.len(),
        })
    }

    pub fn time(&self) -> f64 {
        self.data.ffi().time
    }

    /// Set one robot's position targets (actuator order, radians).
    pub fn set_targets(&mut self, index: usize, targets: &[f64]) -> Result<(), ArenaError> {
        if targets.len() != N_JOINTS {
            return Err(ArenaError::Length {
                what: "joint targets",
                expected: N_JOINTS,
                got: targets.len(),
            });
        }
        if let Some((joint, &value)) = targets.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ArenaError::NonFiniteTarget {
                robot: index,
                joint,
                value,
            });
        }
        let slot = *self.slot(index)?;
        let ctrl = self.data.ctrl_mut();
        for (k, &t) in targets.iter().enumerate() {
            ctrl[slot.ctrl[k]] = t;
        }
        Ok(())
    }

    /// Set every robot's targets from one flat slice (robot-major).
    pub fn set_all_targets(&mut self, targets: &[f64]) -> Result<(), ArenaError> {
        let n = self.slots.len();
        if targets.len() != n * N_JOINTS {
            return Err(ArenaError::Length {
                what: "targets of all robots",
                expected: n * N_JOINTS,
                got: targets.len(),
            });
        }
        for i in 0..n {
            self.set_targets(i, &targets[i * N_JOINTS..(i + 1) * N_JOINTS])?;
        }
        Ok(())
    }

    /// Joint angles of one robot in actuator order.
    pub fn joint_angles(&self, index: usize, out: &mut [f64]) -> Result<(), ArenaError> {
        if out.len() != N_JOINTS {
            return Err(ArenaError::Length {
                what: "joint angle buffer",
                expected: N_JOINTS,
                got: out.len(),
            });
        }
        let slot = self.slot(index)?;
        let qpos = self.data.qpos();
        for (o, &adr) in out.iter_mut().zip(&slot.joint_qpos) {
            *o = qpos[adr];
        }
        Ok(())
    }

    /// Torso position and yaw and joint angles of one robot.
    pub fn state(&self, index: usize) -> Result<RobotState, ArenaError> {
        let slot = self.slot(index)?;
        let qpos = self.data.qpos();
        let f = slot.free_qpos;
        let mut joints = [0.0; N_JOINTS];
        for (o, &adr) in joints.iter_mut().zip(&slot.joint_qpos) {
            *o = qpos[adr];
        }
        Ok(RobotState {
            x: qpos[f],
            y: qpos[f + 1],
            z: qpos[f + 2],
            yaw: yaw_of([qpos[f + 3], qpos[f + 4], qpos[f + 5], qpos[f + 6]]),
            joints,
        })
    }

    /// Place a robot's free joint at `pose` (height and tilt reset to spawn,
    /// velocities zeroed). Used by the solo world between evaluations.
    pub fn place(&mut self, index: usize, pose: Pose, height: f64) -> Result<(), ArenaError> {
        let slot = *self.slot(index)?;
        let f = slot.free_qpos;
        let qpos = self.data.qpos_mut();
        qpos[f] = pose.x;
        qpos[f + 1] = pose.y;
        qpos[f + 2] = height;
        let (s, c) = (pose.yaw / 2.0).sin_cos();
        qpos[f + 3..f + 7].copy_from_slice(&[c, 0.0, 0.0, s]);
        Ok(())
    }
}

/// Yaw (rotation about world z) of a unit quaternion (w, x, y, z).
pub(crate) fn yaw_of(q: [f64; 4]) -> f64 {
    let [w, x, y, z] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_of_rotation_about_z() {
        for yaw in [-3.0, -1.0, 0.0, 0.3, 2.5] {
            let q = [(yaw / 2.0f64).cos(), 0.0, 0.0, (yaw / 2.0f64).sin()];
            assert!((yaw_of(q) - yaw).abs() < 1e-12);
        }
    }
}
