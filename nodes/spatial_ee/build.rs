//! The node executables link MuJoCo (through the physics node and the
//! manager): find libmujoco.so at run time.
fn main() {
    mujoco_rpath();
}

include!("../../crates/arena/mujoco_rpath.rs");
