//! The manager links the runner (and through it MuJoCo): find libmujoco.so
//! at run time.
fn main() {
    mujoco_rpath();
}

include!("../../crates/arena/mujoco_rpath.rs");
