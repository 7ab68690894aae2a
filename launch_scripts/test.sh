#!/usr/bin/env bash
# Set up everything and run the whole test suite, the tests inside a
# loopback-only network namespace.
#   usage: bash launch_scripts/test.sh [extra cargo test args...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
# SETUP_SLURM=1: the one-node SLURM cluster of the sweep test (Debian's
# packages, seconds); the test then requires it instead of skipping.
SETUP_SLURM=1 bash launch_scripts/setup.sh
export SPATIAL_EE_REQUIRE_SLURM=1
# Fetch and build with the network (crates.io); then run with none. The
# ecosystem tests start the release binaries of the nodes.
cargo build --release --workspace --bins --quiet
# The repository as a ROS 2 workspace (colcon_defaults.yaml): the messages
# and the spatial_ee package (the node executables, the launch file) into
# target/colcon/install, for the `ros2 run` and `ros2 launch` tests; its
# cargo step reuses the release build above.
# In a subshell: the test run keeps this shell's environment.
rm -f target/colcon/build.log
(
  source launch_scripts/ros2_env.sh || exit 1
  colcon build > target/colcon/build.log 2>&1
) || {
  echo "test.sh: colcon build of the workspace failed (colcon's output, if it ran: target/colcon/build.log)" >&2
  tail -n 30 target/colcon/build.log >&2 2>/dev/null || true
  exit 1
}
cargo test --workspace --no-run --quiet
export SPATIAL_EE_BIN_DIR="$root/target/release"
bash launch_scripts/loopback.sh cargo test --workspace --offline "$@"
