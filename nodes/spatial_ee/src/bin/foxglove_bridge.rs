//! The `foxglove_bridge` executable of the `spatial_ee` ROS 2 package.

fn main() -> std::process::ExitCode {
    foxglove_bridge::main()
}
