//! The config crate links MuJoCo (through `evaluation` and `arena`), so the
//! binary and tests of this package need MuJoCo's folder as an rpath.
fn main() {
    mujoco_rpath();
}

include!("../../crates/arena/mujoco_rpath.rs");
