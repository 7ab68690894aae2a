#!/usr/bin/env bash
# Run an experiment as the ROS 2 ecosystem: one physics_node, M
# controller_node processes and the evolution_manager, talking only over DDS.
#   usage: bash launch_scripts/ecosystem.sh CONFIG [--seed N] [--out DIR] [--set KEY=VALUE]...
#                 [--controllers M] [--pictures] [--reply-timeout-s S] [--controller-restarts N]
#                 [--command-timeout-ms MS] [--timeout-policy wait|hold] [--ready-timeout-s S]
#                 [--lockstep batched|per-robot] [--external-slot K]...
#                 [--record BAG [--record-robots all|none|0,3] [--record-compression none|zstd]]
#                 [--foxglove PORT] [--only physics,controllers,manager,recorder]
#                 [--stall-timeout-s S] [--secure KS]
#          bash launch_scripts/ecosystem.sh --resume DIR [--controllers M] [--lockstep MODE] [--record BAG ...] [--foxglove PORT] [--secure KS]
# Builds the node binaries if needed (set SPATIAL_EE_BIN_DIR to use
# prebuilt ones), starts the nodes, waits for the run, stops every process
# it started on exit, Ctrl-C or TERM, and exits with the run's status.
# Discovery is localhost-only unless ROS_LOCALHOST_ONLY=0 /
# ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise; ROS_DOMAIN_ID is honoured.
# Node logs go to OUT/logs/ (the manager's also to stderr).
# A node that dies is named with its log on stderr at once: physics_node or
# the evolution_manager (unless it finished the run, status 0) stops the
# ecosystem, exit status non-zero; a controller process is restarted (its
# slots hold their targets meanwhile) at most --controller-restarts times
# in all (default 3), then it stops the ecosystem too; a dead bag_recorder
# leaves the run going (`spatial-ee bag reindex BAG` recovers its bag).
# --reply-timeout-s S: the manager's limit on one physics reply (default:
# 60 s plus 0.1 s per simulated robot-second of the request).
# --command-timeout-ms, --timeout-policy: passed to physics_node (how long
# a control step waits for a slot's command, and what then: keep waiting
# up to 30 s, or hold the slot's last targets). --ready-timeout-s: passed
# to the manager (how long a window waits for every slot's controller to
# be ready, default 30 s).
# The physics node starts first and refuses to run when another physics
# node is on the same ROS_DOMAIN_ID; only once it is up do the
# controllers and the manager start, so they never join another run.
# Every node exits when this script dies, even by kill -9 (each watches
# its parent pid and stops itself when it changes).
# --stall-timeout-s S (default 30, below the 50 s after which DDS
# peers forget a silent participant): a node that is alive but stopped
# (SIGSTOP, Ctrl-Z, a debugger holding it: state T or t) for longer than
# S seconds is named, the run is stopped as by Ctrl-C (every finished
# generation kept; `--resume OUT` goes on) and the script exits with
# status 3. A shorter stop is ridden out (0: never stop for a stall).
# --only LIST (comma-separated: physics, controllers, manager, recorder;
# default all): start only these here, for a run spread over machines,
# each host running this script with the same CONFIG, --set, --seed and
# --controllers M. Set ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET on every host
# (the default is LOCALHOST, which stays on this machine) and the same
# ROS_DOMAIN_ID. The run folder (--out) is the manager's host's; the others
# write only their logs/ there. Without the manager here, the nodes stop by
# themselves when the run's manager publishes the run's outcome
# (--until-run-end), and so does this script, with status 0. Start the
# physics host first: the others wait for it.
# --secure KS: ROS 2 security (DDS Security with the SROS2 keystore KS,
# made by launch_scripts/keystore.sh KS --controllers M): sets
# ROS_SECURITY_ENABLE=true, ROS_SECURITY_STRATEGY=Enforce and
# ROS_SECURITY_KEYSTORE=KS for every node, which then loads its own enclave
# (/spatial_ee/physics, /spatial_ee/controller_<p>, ...) and refuses to
# start without it; only participants with an enclave of KS see the run.
# --lockstep per-robot: every controller_<k> node works on its own robot's
# topics (/robot_<k>/joint_states and /direction in, /robot_<k>/joint_commands
# out, stamped) instead of the batched /lockstep/* topics (the default,
# `batched`, which is faster); the records are the same.
# --external-slot K (repeatable; sets the config's slots.external): no
# controller is started for arena slot K; whatever ROS 2 node answers on
# /robot_K/joint_commands in lockstep drives the robot in that slot (the
# stamp protocol of msgs/README.md), in every window; the records name the
# individual it drove per generation (events.jsonl, kind slot_drivers).
# --record BAG runs bag_recorder alongside: a rosbag2 (MCAP) bag of /clock,
# /arena/*, /evolution/* and the joint states and commands of the chosen
# robots (default all), finished when the run ends; each window starts once
# the recorder has subscribed to those robots' topics (physics_node and
# controller_node --await-observers), so the bag holds every step.
# --foxglove PORT runs foxglove_bridge alongside: Foxglove (desktop or web)
# connects to ws://localhost:PORT and shows the arena live (scene, poses,
# per-generation statistics, /clock); assets/foxglove_layout.json is a
# layout for it. A port that cannot be served stops the script before the
# run starts; a bridge that dies later leaves the run going.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }

config="" out="" resume="" controllers=2 record="" record_robots=all record_compression=none foxglove=""
controller_restarts=3 lockstep=batched stall_timeout=30 record_robots_given="" only=physics,controllers,manager,recorder
secure=""
sets=() manager_extra=() physics_extra=() controller_extra=() external=()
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
    --reply-timeout-s) [ "$#" -ge 2 ] || usage; manager_extra+=(--reply-timeout-s "$2"); shift 2 ;;
    --controller-restarts) [ "$#" -ge 2 ] || usage; controller_restarts="$2"; shift 2 ;;
    --command-timeout-ms) [ "$#" -ge 2 ] || usage; physics_extra+=(--command-timeout-ms "$2"); shift 2 ;;
    --timeout-policy) [ "$#" -ge 2 ] || usage; physics_extra+=(--timeout-policy "$2"); shift 2 ;;
    --ready-timeout-s) [ "$#" -ge 2 ] || usage; manager_extra+=(--ready-timeout-s "$2"); shift 2 ;;
    --lockstep) [ "$#" -ge 2 ] || usage; lockstep="$2"; shift 2 ;;
    --lockstep=*) lockstep="${1#--lockstep=}"; shift ;;
    --external-slot) [ "$#" -ge 2 ] || usage; external+=("$2"); shift 2 ;;
    --external-slot=*) external+=("${1#--external-slot=}"); shift ;;
    --record) [ "$#" -ge 2 ] || usage; record="$2"; shift 2 ;;
    --record=*) record="${1#--record=}"; shift ;;
    --record-robots) [ "$#" -ge 2 ] || usage; record_robots="$2"; record_robots_given=1; shift 2 ;;
    --record-compression) [ "$#" -ge 2 ] || usage; record_compression="$2"; shift 2 ;;
    --foxglove) [ "$#" -ge 2 ] || usage; foxglove="$2"; shift 2 ;;
    --foxglove=*) foxglove="${1#--foxglove=}"; shift ;;
    --only) [ "$#" -ge 2 ] || usage; only="$2"; shift 2 ;;
    --stall-timeout-s) [ "$#" -ge 2 ] || usage; stall_timeout="$2"; shift 2 ;;
    --stall-timeout-s=*) stall_timeout="${1#--stall-timeout-s=}"; shift ;;
    --only=*) only="${1#--only=}"; shift ;;
    --secure) [ "$#" -ge 2 ] || usage; secure="$2"; shift 2 ;;
    --secure=*) secure="${1#--secure=}"; shift ;;
    -h|--help) usage ;;
    -*) echo "ecosystem.sh: unknown option $1" >&2; usage ;;
    *) [ -z "$config" ] || usage; config="$1"; shift ;;
  esac
done
case "$controllers" in ''|*[!0-9]*) echo "ecosystem.sh: --controllers must be a positive integer" >&2; exit 2 ;; esac
[ "$controllers" -ge 1 ] || { echo "ecosystem.sh: --controllers must be at least 1" >&2; exit 2; }
case "$lockstep" in batched|per-robot) ;; *) echo "ecosystem.sh: --lockstep must be batched or per-robot, got '$lockstep'" >&2; exit 2 ;; esac
if [ "${#external[@]}" -gt 0 ]; then
  for k in "${external[@]}"; do
    case "$k" in ''|*[!0-9]*) echo "ecosystem.sh: --external-slot must be a slot index (a non-negative integer), got '$k'" >&2; exit 2 ;; esac
  done
  [ -z "$resume" ] || { echo "ecosystem.sh: --resume takes no --external-slot (the run's config.yaml keeps its slots.external)" >&2; exit 2; }
  list=$(IFS=,; echo "${external[*]}")
  sets+=(--set "slots.external=[$list]")
fi
declare -A here=()
IFS=, read -r -a parts <<< "$only"
for part in "${parts[@]}"; do
  case "$part" in
    physics|controllers|manager|recorder) here[$part]=1 ;;
    *) echo "ecosystem.sh: --only takes a comma-separated list of physics, controllers, manager, recorder; got '$part'" >&2; exit 2 ;;
  esac
done
[ "${#here[@]}" -gt 0 ] || { echo "ecosystem.sh: --only needs at least one of physics, controllers, manager, recorder" >&2; exit 2; }
if [ -n "${here[recorder]:-}" ] && [ -z "$record" ] && [ "${#here[@]}" -eq 1 ]; then
  echo "ecosystem.sh: --only recorder needs --record BAG" >&2; exit 2
fi
if [ -n "$record" ] && [ -z "${here[recorder]:-}" ]; then
  echo "ecosystem.sh: --record starts the recorder here, but --only $only leaves it out" >&2; exit 2
fi
# Without the manager here, the nodes here end with the run.
until_end=()
[ -n "${here[manager]:-}" ] || until_end=(--until-run-end)
case "$stall_timeout" in ''|*[!0-9]*) echo "ecosystem.sh: --stall-timeout-s must be a whole number of seconds (0: never), got '$stall_timeout'" >&2; exit 2 ;; esac
case "$controller_restarts" in ''|*[!0-9]*) echo "ecosystem.sh: --controller-restarts must be a non-negative integer" >&2; exit 2 ;; esac
if [ -n "$foxglove" ]; then
  case "$foxglove" in *[!0-9]*) echo "ecosystem.sh: --foxglove takes a port number (0-65535), not $foxglove" >&2; exit 2 ;; esac
  [ "$foxglove" -le 65535 ] || { echo "ecosystem.sh: --foxglove takes a port number (0-65535), not $foxglove" >&2; exit 2; }
fi
if [ -n "$resume" ] && [ -z "${here[manager]:-}" ]; then
  echo "ecosystem.sh: --resume belongs to the manager's host; on the others start the nodes with the run's DIR/config.yaml as CONFIG" >&2; exit 2
fi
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
if [ -n "$secure" ]; then
  [ -d "$secure/enclaves" ] || { echo "ecosystem.sh: --secure $secure: no SROS2 keystore there (no enclaves/; make one with launch_scripts/keystore.sh $secure --controllers $controllers)" >&2; exit 2; }
  if [ -n "${here[controllers]:-}" ]; then
    for ((p = 0; p < controllers; p++)); do
      [ -d "$secure/enclaves/spatial_ee/controller_$p" ] || { echo "ecosystem.sh: --secure $secure has no enclave /spatial_ee/controller_$p for the controller process $p of $controllers (launch_scripts/keystore.sh $secure --controllers $controllers adds it)" >&2; exit 2; }
    done
  fi
  ROS_SECURITY_KEYSTORE="$(cd "$secure" && pwd)"
  export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE
  echo "ecosystem: secured by the keystore $ROS_SECURITY_KEYSTORE (DDS Security, Enforce)" >&2
fi
if [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ] && [ "${ROS_LOCALHOST_ONLY:-1}" = 1 ]; then
  export ROS_LOCALHOST_ONLY=1 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
fi
if [ "$only" != physics,controllers,manager,recorder ]; then
  echo "ecosystem: on this host: ${!here[*]} (discovery ${ROS_AUTOMATIC_DISCOVERY_RANGE:-SUBNET}, domain $ROS_DOMAIN_ID)" >&2
fi

bin="${SPATIAL_EE_BIN_DIR:-}"
if [ -z "$bin" ]; then
  SETUP_SKIP_PYTHON=1 bash "$root/launch_scripts/setup.sh"
  (cd "$root" && cargo build --release --quiet -p spatial_ee)
  bin="$root/target/release"
fi
needed=()
[ -z "${here[physics]:-}" ] || needed+=(physics_node)
[ -z "${here[controllers]:-}" ] || needed+=(controller_node)
[ -z "${here[manager]:-}" ] || needed+=(evolution_manager)
[ -z "$record" ] || needed+=(bag_recorder)
[ -z "$foxglove" ] || needed+=(foxglove_bridge)
for b in "${needed[@]}"; do
  [ -x "$bin/$b" ] || { echo "ecosystem.sh: $bin/$b missing" >&2; exit 2; }
done

if [ -z "$record" ] && [ -n "$record_robots_given" ]; then
  # The recorder runs on another host: the windows here wait for it too.
  physics_extra+=(--await-observers "$record_robots")
  controller_extra=(--await-observers "$record_robots")
fi
if [ -n "$record" ]; then
  # Checked before anything starts or is written, so a bad value or a used
  # folder costs no run.
  "$bin/bag_recorder" --out "$record" --robots "$record_robots" --compression "$record_compression" --check || exit 2
  # A barrier, not luck: each window waits until the recorder subscribes
  # to the joint topics of the robots it records (it does so when their
  # roster comes), so the bag holds every step of every window.
  physics_extra+=(--await-observers "$record_robots")
  controller_extra=(--await-observers "$record_robots")
fi

logs="$out/logs"
mkdir -p "$logs"
# Where this run's DDS is, for `source launch_scripts/ros2_env.sh RUN`:
# its domain, discovery range and this script's pid (the nodes share its
# network namespace).
{
  echo "ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
  echo "ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-}"
  echo "ROS_LOCALHOST_ONLY=${ROS_LOCALHOST_ONLY:-}"
  echo "ROS_STATIC_PEERS=${ROS_STATIC_PEERS:-}"
  echo "SPATIAL_EE_ECOSYSTEM_PID=$$"
} > "$logs/ros2.env"
pids=()              # every process started, for the cleanup
declare -A name_of=() log_of=()
cleanup() {
  trap - EXIT INT TERM
  local p
  [ -z "${ticker:-}" ] || kill -KILL "$ticker" 2>/dev/null || true
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  # A stopped node handles its TERM once it runs again.
  for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; done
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
trap 'echo "ecosystem: interrupted; stopping every node" >&2; exit 130' INT
trap 'echo "ecosystem: terminated; stopping every node" >&2; exit 143' TERM

# started NAME LOG: book-keeping for the last background process.
started() { pids+=("$!"); name_of[$!]="$1"; log_of[$!]="$2"; }

recorder=""
if [ -n "$record" ]; then
  "$bin/bag_recorder" --out "$record" --robots "$record_robots" --compression "$record_compression" --until-outcome >>"$logs/bag_recorder.log" 2>&1 &
  recorder=$!
  started bag_recorder "$logs/bag_recorder.log"
  echo "ecosystem: recording into $record" >&2
fi

node_args=(--config "$node_config" "${sets[@]}")
physics=""
if [ -n "${here[physics]:-}" ]; then
physics_log_from=$(( $(stat -c %s "$logs/physics.log" 2>/dev/null || echo 0) + 1 ))
"$bin/physics_node" "${node_args[@]}" --lockstep "$lockstep" "${physics_extra[@]}" "${until_end[@]}" >>"$logs/physics.log" 2>&1 &
physics=$!
started physics_node "$logs/physics.log"
# Nothing else joins the domain before the physics node is up: it refuses
# to start beside another one, and the others would join that other run.
for ((i = 0; ; i++)); do
  tail -c "+$physics_log_from" "$logs/physics.log" 2>/dev/null | grep -q "serving evaluations and windows" && break
  if ! kill -0 "$physics" 2>/dev/null; then
    code=0; wait "$physics" || code=$?
    echo "ecosystem.sh: physics_node (pid $physics) exited with status $code before it was up; its log: $logs/physics.log:" >&2
    tail -c "+$physics_log_from" "$logs/physics.log" | tail -n 5 >&2
    exit $((code == 0 ? 1 : code))
  fi
  if [ "$i" -ge 1200 ]; then
    echo "ecosystem.sh: physics_node (pid $physics) not up after 120 s; its log: $logs/physics.log; stopping it" >&2
    exit 1
  fi
  sleep 0.1
done
fi
bridge=""
if [ -n "$foxglove" ]; then
  # Up (its port bound) before the run starts, so a client sees it all.
  bridge_log_from=$(( $(stat -c %s "$logs/foxglove.log" 2>/dev/null || echo 0) + 1 ))
  "$bin/foxglove_bridge" --port "$foxglove" --config "$node_config" "${sets[@]}" >>"$logs/foxglove.log" 2>&1 &
  bridge=$!
  started foxglove_bridge "$logs/foxglove.log"
  for ((i = 0; ; i++)); do
    tail -c "+$bridge_log_from" "$logs/foxglove.log" 2>/dev/null | grep -q "listening on" && break
    if ! kill -0 "$bridge" 2>/dev/null || [ "$i" -ge 200 ]; then
      echo "ecosystem.sh: foxglove_bridge (pid $bridge) did not come up on port $foxglove; its log: $logs/foxglove.log:" >&2
      tail -c "+$bridge_log_from" "$logs/foxglove.log" | tail -n 5 >&2
      exit 2
    fi
    sleep 0.05
  done
  echo "ecosystem: Foxglove live view on $(tail -c "+$bridge_log_from" "$logs/foxglove.log" | grep -o 'ws://[^ ]*' | head -n 1)" >&2
fi
declare -A controller_of=()
start_controller() {
  "$bin/controller_node" "${node_args[@]}" "${controller_extra[@]}" "${until_end[@]}" --process "$1" --processes "$controllers" --lockstep "$lockstep" >>"$logs/controller_$1.log" 2>&1 &
  started "controller_node $1" "$logs/controller_$1.log"
  controller_of[$!]="$1"
}
if [ -n "${here[controllers]:-}" ]; then
  for ((p = 0; p < controllers; p++)); do start_controller "$p"; done
fi
if [ -n "$physics" ] && [ -n "${here[controllers]:-}" ]; then
  echo "ecosystem: physics_node + $controllers controller process(es) up (domain $ROS_DOMAIN_ID), lockstep $lockstep; logs in $logs" >&2
elif [ -n "$physics" ]; then
  echo "ecosystem: physics_node up (domain $ROS_DOMAIN_ID), lockstep $lockstep; logs in $logs" >&2
elif [ -n "${here[controllers]:-}" ]; then
  echo "ecosystem: $controllers controller process(es) up (domain $ROS_DOMAIN_ID), lockstep $lockstep; logs in $logs" >&2
fi
[ "${#external[@]}" -eq 0 ] || echo "ecosystem: external slot(s) ${external[*]}: driven by whoever answers on /robot_<k>/joint_commands" >&2

# The manager's log goes to the terminal and to its file.
manager_log="$logs/evolution_manager.log"
manager=""
if [ -z "${here[manager]:-}" ]; then
  :
elif [ -n "$resume" ]; then
  "$bin/evolution_manager" --resume "$resume" --processes "$controllers" --lockstep "$lockstep" "${manager_extra[@]}" 2> >(tee -a "$manager_log" >&2) &
else
  "$bin/evolution_manager" "$config" --out "$out" --processes "$controllers" --lockstep "$lockstep" "${sets[@]}" "${manager_extra[@]}" 2> >(tee -a "$manager_log" >&2) &
fi
if [ -n "${here[manager]:-}" ]; then
  manager=$!
  started evolution_manager "$manager_log"
else
  echo "ecosystem: waiting for the run's end (its manager runs elsewhere)" >&2
fi

# Wait for whichever node ends first, until the manager does (or, with no
# manager here, until the nodes here saw the run's end).
watched=($physics $manager "${!controller_of[@]}")
[ -z "$recorder" ] || watched+=("$recorder")
[ -z "$bridge" ] || watched+=("$bridge")
restarts=0 status=0 recorder_done=""
# The stall watch: once a second a ticker's SIGUSR1 wakes the wait below,
# and every watched node's state is looked at (/proc/PID/stat: T stopped
# by a signal, t by a debugger).
declare -A stopped_since=()
stalled=""
check_stalls() {
  local p state now=$SECONDS
  for p in "${watched[@]}"; do
    state=$(sed -E 's/^[0-9]+ \(.*\) ([A-Za-z]).*/\1/' "/proc/$p/stat" 2>/dev/null) || continue
    if [ "$state" = T ] || [ "$state" = t ]; then
      : "${stopped_since[$p]:=$now}"
      if [ $((now - stopped_since[$p])) -gt "$stall_timeout" ]; then
        stalled=$p
      fi
    else
      unset "stopped_since[$p]"
    fi
  done
}
ticker=""
if [ "$stall_timeout" -gt 0 ]; then
  trap 'check_stalls' USR1
  ( trap - INT TERM USR1; while kill -0 $$ 2>/dev/null; do sleep 1; kill -USR1 $$ 2>/dev/null || exit 0; done ) &
  ticker=$!
  # Not a job of this shell: its end, by the cleanup's kill, is not reported.
  disown "$ticker"
fi
while :; do
  died="" code=0
  live=0
  for p in "${watched[@]}"; do [ "$p" = "$bridge" ] || live=1; done
  if [ "$live" = 0 ]; then
    # Nothing of the run is left here (a recorder-only host whose recorder
    # ended): done, well or not.
    [ -n "$recorder_done" ] || status=1
    break
  fi
  wait -n -p died "${watched[@]}" || code=$?
  if [ -n "$stalled" ]; then
    if [ -n "$manager" ]; then
      hint="resume it with: bash launch_scripts/ecosystem.sh --resume $out"
    else
      hint="the manager's host holds the run: resume it there with --resume"
    fi
    echo "ecosystem.sh: ${name_of[$stalled]} (pid $stalled) has been stopped for more than $stall_timeout s (--stall-timeout-s); its log: ${log_of[$stalled]}; stopping the run ($hint)" >&2
    status=3
    break
  fi
  [ -n "${died:-}" ] || continue   # a trapped signal interrupted the wait
  remaining=()
  for p in "${watched[@]}"; do [ "$p" = "$died" ] || remaining+=("$p"); done
  watched=("${remaining[@]}")
  what="${name_of[$died]} (pid $died)"
  if [ "$died" = "$manager" ]; then
    status=$code
    [ "$code" = 0 ] || echo "ecosystem.sh: $what failed with status $code; its log: ${log_of[$died]}; stopping the others" >&2
    break
  elif [ "$died" = "$recorder" ] && [ "$code" = 0 ]; then
    # It stored the run's outcome and finished the bag (--until-outcome).
    recorder_done=1
    [ -n "$manager" ] || [ "${#watched[@]}" -gt 0 ] || break
  elif [ -z "$manager" ] && [ "$code" = 0 ] && { [ "$died" = "$physics" ] || [ -n "${controller_of[$died]:-}" ]; } \
       && tail -n 20 "${log_of[$died]}" 2>/dev/null | grep -q "the run ended: stopping"; then
    # It saw the run's end (--until-run-end).
    [ "$died" != "$physics" ] || physics=""
    unset "controller_of[$died]"
    live=0
    for p in "${watched[@]}"; do [ "$p" = "$recorder" ] || [ "$p" = "$bridge" ] || live=1; done
    if [ "$live" = 0 ]; then
      echo "ecosystem: the run ended; the nodes here stopped" >&2
      break
    fi
  elif [ "$died" = "$recorder" ]; then
    echo "ecosystem.sh: $what died with status $code; its log: ${log_of[$died]}; the run goes on unrecorded (\`spatial-ee bag reindex $record\` recovers the bag)" >&2
    recorder=""
  elif [ "$died" = "$bridge" ]; then
    echo "ecosystem.sh: $what died with status $code; its log: ${log_of[$died]}; the run goes on without the Foxglove view" >&2
    bridge=""
  elif [ -n "${controller_of[$died]:-}" ] && tail -n 20 "${log_of[$died]}" 2>/dev/null | grep -q "is gone without the run's outcome"; then
    # The run's manager, elsewhere, vanished (--until-run-end): a restart
    # would wait for it for ever.
    echo "ecosystem.sh: $what stopped: the run's evolution manager is gone without the run's outcome; its log: ${log_of[$died]}; stopping the others (resume the run on the manager's host, then start this host again)" >&2
    status=1
    break
  elif [ -n "${controller_of[$died]:-}" ]; then
    k="${controller_of[$died]}"
    unset "controller_of[$died]"
    if [ "$restarts" -ge "$controller_restarts" ]; then
      echo "ecosystem.sh: $what died with status $code; its log: ${log_of[$died]}; $restarts restart(s) used up (--controller-restarts $controller_restarts): stopping the others" >&2
      status=$((code == 0 ? 1 : code))
      break
    fi
    restarts=$((restarts + 1))
    echo "ecosystem.sh: $what died with status $code; its log: ${log_of[$died]}; restarting it (restart $restarts of $controller_restarts; its slots hold meanwhile)" >&2
    start_controller "$k"
    watched+=("$!")
  else
    echo "ecosystem.sh: $what died with status $code; its log: ${log_of[$died]}; stopping the others" >&2
    status=$((code == 0 ? 1 : code))
    break
  fi
done
if [ -n "$recorder" ] && [ "$status" = 0 ]; then
  # The barrier: the recorder finishes the bag by itself once it has stored
  # the run's outcome (--until-outcome: the manager's last message, on
  # /evolution/generation). Bounded: after 30 s it is told to finish.
  if [ -z "$recorder_done" ]; then
    watched=("$recorder")
    for _ in $(seq 300); do
      kill -0 "$recorder" 2>/dev/null || break
      if [ -n "$stalled" ]; then
        echo "ecosystem.sh: bag_recorder (pid $recorder) has been stopped for more than $stall_timeout s (--stall-timeout-s); its log: ${log_of[$recorder]}; the run is complete, the bag unfinished (\`spatial-ee bag reindex $record\` recovers it)" >&2
        exit 3
      fi
      sleep 0.1
    done
    if kill -0 "$recorder" 2>/dev/null; then
      echo "ecosystem.sh: bag_recorder did not see the run's outcome within 30 s; finishing the bag now" >&2
      kill -TERM "$recorder" 2>/dev/null || true
      for _ in $(seq 100); do kill -0 "$recorder" 2>/dev/null || break; sleep 0.1; done
    fi
    wait "$recorder" || echo "ecosystem.sh: bag_recorder failed; see $logs/bag_recorder.log" >&2
  fi
  echo "ecosystem: bag in $record" >&2
fi
exit "$status"
