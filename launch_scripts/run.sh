#!/usr/bin/env bash
# Set up, build and run the main job: the quickstart experiment (16 geckos,
# 30 generations of spatially embedded evolution) as the ROS 2 ecosystem
# (physics_node, 2 controller_node processes and the evolution_manager over
# DDS), with records in runs/quickstart-<time>/ (a new folder per run);
# at the end it writes the run's report page (spatial-ee report) and prints
# its path.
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
# The run folder: --out DIR / --out=DIR when given, else a new one.
run_dir=""
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[$i]}" in
    --out) run_dir="${args[$((i + 1))]:-}" ;;
    --out=*) run_dir="${args[$i]#--out=}" ;;
  esac
done
out=()
if [ -z "$run_dir" ]; then
  run_dir="runs/quickstart-$(date +%Y%m%d-%H%M%S)"
  out=(--out "$run_dir")
fi
eco=(bash launch_scripts/ecosystem.sh configs/quickstart.yaml "${out[@]}" "$@")
status=0
if [ "${SPATIAL_EE_NETNS:-1}" = 1 ]; then
  bash launch_scripts/loopback.sh "${eco[@]}" || status=$?
else
  "${eco[@]}" || status=$?
fi
# The run's report page (also after a failed or stopped run: the
# generations it finished are on it); the exit status stays the run's.
if [ -f "$run_dir/generations.csv" ]; then
  if page="$("$SPATIAL_EE_BIN_DIR/spatial-ee" report "$run_dir")"; then
    echo "report: $page"
  else
    echo "run.sh: could not write the report of $run_dir" >&2
  fi
fi
exit "$status"
