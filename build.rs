//! Make the spatial-ee binary and its tests find libmujoco.so at run time,
//! and give its run records the git state it was built from.
fn main() {
    mujoco_rpath();
    git_build_info();
}

include!("crates/arena/mujoco_rpath.rs");
include!("crates/record/git_build_info.rs");
