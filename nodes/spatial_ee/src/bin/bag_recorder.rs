//! The `bag_recorder` executable of the `spatial_ee` ROS 2 package.

fn main() -> std::process::ExitCode {
    bag_recorder::main(record::build_info!("bag_recorder"))
}
