//! Make binaries and tests of this crate find libmujoco.so at run time.
fn main() {
    mujoco_rpath();
}

include!("mujoco_rpath.rs");
