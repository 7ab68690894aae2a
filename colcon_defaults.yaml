# The repository as a colcon workspace: `colcon build` here (in a shell
# where `source launch_scripts/ros2_env.sh` put the venv's colcon on PATH)
# builds msgs/ (spatial_ee_msgs) and nodes/spatial_ee (the ament_cargo
# package of the node executables and launch/ecosystem.launch.py) into
# target/colcon/; then `source target/colcon/install/local_setup.bash`, or
# ros2_env.sh again, makes `ros2 run spatial_ee ...` and `ros2 launch
# spatial_ee ecosystem.launch.py ...` find them. Only these two folders:
# the root Cargo.toml is a cargo workspace, whose other crates are
# libraries of these packages, not ROS packages.
"":
  log-base: target/colcon/log
build:
  base-paths: [msgs, nodes/spatial_ee]
  build-base: target/colcon/build
  install-base: target/colcon/install
  # Release, and the whole cargo workspace: the same features as
  # `cargo build --release --workspace`, so after it colcon's cargo step
  # has nothing left to compile (its build folder's release/ is
  # target/release, linked by launch_scripts/setup.sh).
  cargo-args: [--release, --workspace]
  cmake-args: [-DBUILD_TESTING=OFF]
