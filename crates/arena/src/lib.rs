//! The MuJoCo side of the project: the ARIEL gecko, the shared arena where a
//! whole population walks on one periodic 25 m x 25 m plane, and the
//! single-robot world used for isolated fitness evaluations.
//!
//! What it does: compiles worlds of N geckos at given poses, steps physics
//! (dt = 0.002 s, `implicitfast`), takes per-robot joint position targets,
//! reports per-robot joint angles (in actuator order, mapped by joint name),
//! torso position and yaw, and wraps robots across the periodic boundary.
//! Stepping allocates nothing.
//!
//! What it does not do: controllers, evolution or transport. It never names
//! DDS; the physics node and the in-process runner both drive it directly.
//!
//! Conventions (SI units: metres, radians, seconds):
//! - a robot's *torso position* is the origin of its core body frame (its
//!   free joint position), projected on the plane; the core box centre sits
//!   0.10 m along the body's +y axis from it;
//! - *yaw* is the rotation of the core body about the world z axis, zero when
//!   the body axes are the world axes (so the chain core -> butt points +y);
//! - the arena's contacts do not reach across the periodic seam: robots on
//!   opposite edges see each other only through the periodic distances.

mod arena;
mod error;
mod gecko;
mod sim;
mod solo;

pub use arena::{Arena, ArenaConfig, ModelSummary, Spawn};
pub use error::ArenaError;
pub use gecko::{CORE_GEOM_OFFSET, GECKO_MJCF, GeckoTemplate, JOINT_NAMES, N_JOINTS, SPAWN_HEIGHT};
pub use sim::{Pose, RobotState};
pub use solo::{SoloModel, SoloWorld};

/// The MuJoCo version the project is built and tested against.
pub const MUJOCO_VERSION: &str = "3.17.0";

/// Physics timestep of every world, seconds (docs/method.md section 1).
pub const TIMESTEP: f64 = 0.002;

/// The same timestep in integer nanoseconds (simulation time stamps).
pub const TIMESTEP_NS: u64 = 2_000_000;

/// The version of the MuJoCo library loaded at run time.
pub fn mujoco_version() -> String {
    mujoco_rs::mujoco_version().to_string()
}

/// Check that the MuJoCo library loaded at run time is the expected one.
pub fn check_mujoco_version() -> Result<(), ArenaError> {
    let found = mujoco_rs::mujoco_version();
    if found == MUJOCO_VERSION {
        Ok(())
    } else {
        Err(ArenaError::MujocoVersion {
            found: found.to_string(),
            expected: MUJOCO_VERSION,
        })
    }
}
