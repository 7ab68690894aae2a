//! The node executables link MuJoCo (through the physics node and the
//! manager): find libmujoco.so at run time; and give the records the
//! manager writes (and the bags the recorder writes) the git state they
//! were built from.
fn main() {
    mujoco_rpath();
    git_build_info();
}

include!("../../crates/arena/mujoco_rpath.rs");
include!("../../crates/record/git_build_info.rs");
