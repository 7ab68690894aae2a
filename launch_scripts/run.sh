#!/usr/bin/env bash
# Set up, build and run the main job: the quickstart experiment (16 geckos,
# 30 generations of spatially embedded evolution) as the ROS 2 ecosystem
# (physics_node, 2 controller_node processes and the evolution_manager over
# DDS), with records in runs/quickstart-<time>/ (a new folder per run).
#   usage: bash launch_scripts/run.sh [ecosystem.sh options, e.g. --seed 2 --out DIR --controllers 3]
# The nodes run in a loopback-only network namespace (launch_scripts/
# loopback.sh), so DDS reaches nothing but this machine; set
# SPATIAL_EE_NETNS=0 to run them in the host's network (discovery then
# stays localhost-only through ROS_LOCALHOST_ONLY=1 unless you change it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
SETUP_SKIP_PYTHON=1 bash launch_scripts/setup.sh
cargo build --release --quiet --workspace --bins
export SPATIAL_EE_BIN_DIR="$root/target/release"
out=()
case " $* " in
  *" --out "* | *" --out="*) ;;
  *) out=(--out "runs/quickstart-$(date +%Y%m%d-%H%M%S)") ;;
esac
eco=(bash launch_scripts/ecosystem.sh configs/quickstart.yaml "${out[@]}" "$@")
if [ "${SPATIAL_EE_NETNS:-1}" = 1 ]; then
  exec bash launch_scripts/loopback.sh "${eco[@]}"
fi
exec "${eco[@]}"
