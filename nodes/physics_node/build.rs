//! Make the physics node binary and its tests find libmujoco.so at run time.
fn main() {
    mujoco_rpath();
}

include!("../../crates/arena/mujoco_rpath.rs");
