//! The `physics_node` executable of the `spatial_ee` ROS 2 package.

fn main() -> std::process::ExitCode {
    physics_node::main()
}
