//! The `controller_node` executable of the `spatial_ee` ROS 2 package.

fn main() -> std::process::ExitCode {
    controller_node::main()
}
