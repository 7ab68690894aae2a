//! Make tests of this crate find libmujoco.so at run time.
fn main() {
    mujoco_rpath();
}

include!("../arena/mujoco_rpath.rs");
