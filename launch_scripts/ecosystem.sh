#!/usr/bin/env bash
# Run an experiment as the ROS 2 ecosystem: one physics_node, M
# controller_node processes and the evolution_manager, talking only over DDS.
#   usage: bash launch_scripts/ecosystem.sh CONFIG [--seed N] [--out DIR] [--set KEY=VALUE]...
#                 [--controllers M] [--pictures] [--record BAG [--record-robots all|none|0,3]
#                 [--record-compression none|zstd]]
#          bash launch_scripts/ecosystem.sh --resume DIR [--controllers M] [--record BAG ...]
# Builds the node binaries if needed (set SPATIAL_EE_BIN_DIR to use
# prebuilt ones), starts the nodes, waits for the run, stops every process
# it started on exit or Ctrl-C, and exits with the run's status. Discovery is
# localhost-only unless ROS_LOCALHOST_ONLY=0 / ROS_AUTOMATIC_DISCOVERY_RANGE
# says otherwise; ROS_DOMAIN_ID is honoured. Node logs go to OUT/logs/.
# --record BAG runs bag_recorder alongside: a rosbag2 (MCAP) bag of /clock,
# /arena/*, /evolution/* and the joint states and commands of the chosen
# robots (default all), finished when the run ends.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }

config="" out="" resume="" controllers=2 record="" record_robots=all record_compression=none
sets=() manager_extra=()
while [ "$#" -gt 0 ]; do
  case "$1" in
    --seed) [ "$#" -ge 2 ] || usage; sets+=(--set "seed=$2"); shift 2 ;;
    --seed=*) sets+=(--set "seed=${1#--seed=}"); shift ;;
    --out) [ "$#" -ge 2 ] || usage; out="$2"; shift 2 ;;
    --out=*) out="${1#--out=}"; shift ;;
    --set) [ "$#" -ge 2 ] || usage; sets+=(--set "$2"); shift 2 ;;
    --set=*) sets+=(--set "${1#--set=}"); shift ;;
    --controllers) [ "$#" -ge 2 ] || usage; controllers="$2"; shift 2 ;;
    --resume) [ "$#" -ge 2 ] || usage; resume="$2"; shift 2 ;;
    --pictures) manager_extra+=(--pictures); shift ;;
    --record) [ "$#" -ge 2 ] || usage; record="$2"; shift 2 ;;
    --record=*) record="${1#--record=}"; shift ;;
    --record-robots) [ "$#" -ge 2 ] || usage; record_robots="$2"; shift 2 ;;
    --record-compression) [ "$#" -ge 2 ] || usage; record_compression="$2"; shift 2 ;;
    -h|--help) usage ;;
    -*) echo "ecosystem.sh: unknown option $1" >&2; usage ;;
    *) [ -z "$config" ] || usage; config="$1"; shift ;;
  esac
done
case "$controllers" in ''|*[!0-9]*) echo "ecosystem.sh: --controllers must be a positive integer" >&2; exit 2 ;; esac
[ "$controllers" -ge 1 ] || { echo "ecosystem.sh: --controllers must be at least 1" >&2; exit 2; }
if [ -n "$resume" ]; then
  [ -z "$config" ] && [ "${#sets[@]}" -eq 0 ] && [ -z "$out" ] || { echo "ecosystem.sh: --resume takes no CONFIG, --seed, --set or --out" >&2; exit 2; }
  [ -f "$resume/config.yaml" ] || { echo "ecosystem.sh: $resume holds no run (no config.yaml)" >&2; exit 2; }
  out="$resume"; node_config="$resume/config.yaml"
else
  [ -n "$config" ] || usage
  [ -f "$config" ] || { echo "ecosystem.sh: config $config not found" >&2; exit 2; }
  [ -n "$out" ] || out="runs/$(basename "${config%.*}")-$(date +%Y%m%d-%H%M%S)"
  node_config="$config"
fi

export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-0}"
if [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ] && [ "${ROS_LOCALHOST_ONLY:-1}" = 1 ]; then
  export ROS_LOCALHOST_ONLY=1 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
fi

bin="${SPATIAL_EE_BIN_DIR:-}"
if [ -z "$bin" ]; then
  SETUP_SKIP_PYTHON=1 bash "$root/launch_scripts/setup.sh"
  (cd "$root" && cargo build --release --quiet -p physics_node -p controller_node -p evolution_manager -p bag_recorder)
  bin="$root/target/release"
fi
needed=(physics_node controller_node evolution_manager)
[ -z "$record" ] || needed+=(bag_recorder)
for b in "${needed[@]}"; do
  [ -x "$bin/$b" ] || { echo "ecosystem.sh: $bin/$b missing" >&2; exit 2; }
done

if [ -n "$record" ]; then
  # Checked before anything starts or is written, so a bad value or a used
  # folder costs no run.
  "$bin/bag_recorder" --out "$record" --robots "$record_robots" --compression "$record_compression" --check || exit 2
fi

logs="$out/logs"
mkdir -p "$logs"
pids=()
cleanup() {
  trap - EXIT INT TERM
  local p
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for _ in $(seq 50); do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

recorder=""
if [ -n "$record" ]; then
  "$bin/bag_recorder" --out "$record" --robots "$record_robots" --compression "$record_compression" >"$logs/bag_recorder.log" 2>&1 &
  recorder=$!
  pids+=("$recorder")
  echo "ecosystem: recording into $record" >&2
fi

node_args=(--config "$node_config" "${sets[@]}")
"$bin/physics_node" "${node_args[@]}" >"$logs/physics.log" 2>&1 &
pids+=($!)
for ((p = 0; p < controllers; p++)); do
  "$bin/controller_node" "${node_args[@]}" --process "$p" --processes "$controllers" >"$logs/controller_$p.log" 2>&1 &
  pids+=($!)
done
echo "ecosystem: physics_node + $controllers controller process(es) up (domain $ROS_DOMAIN_ID); logs in $logs" >&2

status=0
if [ -n "$resume" ]; then
  "$bin/evolution_manager" --resume "$resume" --processes "$controllers" "${manager_extra[@]}" &
else
  "$bin/evolution_manager" "$config" --out "$out" --processes "$controllers" "${sets[@]}" "${manager_extra[@]}" &
fi
manager=$!
pids+=("$manager")
wait "$manager" || status=$?
if [ -n "$recorder" ]; then
  # Let the last messages arrive, then have the recorder finish the bag.
  sleep 0.5
  kill -TERM "$recorder" 2>/dev/null || true
  for _ in $(seq 100); do kill -0 "$recorder" 2>/dev/null || break; sleep 0.1; done
  wait "$recorder" || echo "ecosystem.sh: bag_recorder failed; see $logs/bag_recorder.log" >&2
  echo "ecosystem: bag in $record" >&2
fi
exit "$status"
