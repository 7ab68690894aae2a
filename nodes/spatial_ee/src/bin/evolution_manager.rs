//! The `evolution_manager` executable of the `spatial_ee` ROS 2 package.

fn main() -> std::process::ExitCode {
    evolution_manager::main(record::build_info!("evolution_manager"))
}
