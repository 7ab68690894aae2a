# Source it (bash): puts the ROS 2 Jazzy command line `ros2` (and colcon),
# this project's colcon workspace (target/colcon/install: the messages
# spatial_ee_msgs and, once `colcon build` has run, the spatial_ee package
# of `ros2 run` and `ros2 launch`) and a running ecosystem's discovery
# settings into this shell.
#   usage: source launch_scripts/ros2_env.sh [RUN_DIR]
# RUN_DIR is the folder of a running ecosystem (run.sh or ecosystem.sh
# --out); without it, the newest running one under runs/. Its
# ROS_DOMAIN_ID and discovery range are exported, and when it runs in a
# network namespace of its own (run.sh's loopback-only one), `ros2` in this
# shell runs inside that namespace. Without a running ecosystem only the
# tools and the messages are set up. The first time, it runs
# launch_scripts/setup.sh to install them (SETUP_ROS_ONLY=1: a few minutes).

_spatial_ee_ros2_env() {
  local root venv install msgs
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  venv="$root/.venv"
  install="$root/target/colcon/install"
  msgs="$install/spatial_ee_msgs"
  local have_ros2=0
  [ -x "$venv/bin/ros2" ] && have_ros2=1
  [ -n "${ROS_DISTRO:-}" ] && command -v ros2 >/dev/null 2>&1 && have_ros2=1
  if [ "$have_ros2" = 0 ] || [ ! -d "$msgs/share/spatial_ee_msgs" ]; then
    echo "ros2_env: installing the ros2 command line and building the messages (launch_scripts/setup.sh)" >&2
    SETUP_ROS_ONLY=1 bash "$root/launch_scripts/setup.sh" || return 1
  fi
  # prepend VAR DIR: DIR first in the path list VAR, once.
  _spatial_ee_prepend() {
    local current="${!1:-}"
    case ":$current:" in *":$2:"*) return 0 ;; esac
    export "$1=$2${current:+:$current}"
  }
  if [ -x "$venv/bin/ros2" ] && [ -z "${ROS_DISTRO:-}" ]; then
    _spatial_ee_prepend PATH "$venv/bin"
    _spatial_ee_prepend AMENT_PREFIX_PATH "$venv"
    # What `colcon build` of the workspace finds the Jazzy packages by.
    _spatial_ee_prepend CMAKE_PREFIX_PATH "$venv"
  fi
  # The workspace's packages (colcon's isolated layout: a prefix each).
  local prefix site
  for prefix in "$install"/*/; do
    prefix="${prefix%/}"
    [ -f "$prefix/share/$(basename "$prefix")/package.xml" ] || continue
    _spatial_ee_prepend AMENT_PREFIX_PATH "$prefix"
    [ -d "$prefix/lib" ] && _spatial_ee_prepend LD_LIBRARY_PATH "$prefix/lib"
    for site in "$prefix"/lib/python3*/site-packages; do
      [ -d "$site" ] && _spatial_ee_prepend PYTHONPATH "$site"
    done
  done
  unset -f _spatial_ee_prepend

  # The run: its ros2.env names its domain, discovery range and the
  # ecosystem script's pid (whose network namespace the nodes share).
  local run="${1:-}" env_file="" pid=""
  if [ -n "$run" ]; then
    env_file="$run/logs/ros2.env"
    [ -f "$env_file" ] || { echo "ros2_env: $run is no ecosystem run folder (no logs/ros2.env)" >&2; return 1; }
  else
    local f p
    for f in $(ls -t "$root"/runs/*/logs/ros2.env 2>/dev/null); do
      p="$(sed -n 's/^SPATIAL_EE_ECOSYSTEM_PID=//p' "$f")"
      if [ -n "$p" ] && grep -qa ecosystem.sh "/proc/$p/cmdline" 2>/dev/null; then
        env_file="$f"
        break
      fi
    done
  fi
  # No namespace wrapper unless this run has a namespace of its own.
  export PATH="${PATH//$root\/launch_scripts\/netns:/}"
  unset SPATIAL_EE_NETNS_PID SPATIAL_EE_ROS2
  if [ -z "$env_file" ]; then
    echo "ros2_env: ros2 and $(_spatial_ee_packages) ready (no running ecosystem found: ROS_DOMAIN_ID ${ROS_DOMAIN_ID:-0})" >&2
    return 0
  fi
  local key value
  while IFS='=' read -r key value; do
    case "$key" in
      ROS_DOMAIN_ID | ROS_AUTOMATIC_DISCOVERY_RANGE | ROS_STATIC_PEERS)
        if [ -n "$value" ]; then export "$key=$value"; else unset "$key"; fi ;;
      SPATIAL_EE_ECOSYSTEM_PID) pid="$value" ;;
    esac
  done < "$env_file"
  # rcl warns of the deprecated ROS_LOCALHOST_ONLY; the range says it all.
  [ -n "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ] && unset ROS_LOCALHOST_ONLY
  local where="this network"
  if [ -n "$pid" ] && grep -qa ecosystem.sh "/proc/$pid/cmdline" 2>/dev/null \
    && [ "$(readlink "/proc/$pid/ns/net")" != "$(readlink /proc/self/ns/net)" ]; then
    export SPATIAL_EE_NETNS_PID="$pid"
    # The wrapper first on PATH: every `ros2` (from `timeout`, `watch` or
    # a script too) joins the run's network namespace.
    SPATIAL_EE_ROS2="$(type -P ros2)"
    export SPATIAL_EE_ROS2
    case ":$PATH:" in *":$root/launch_scripts/netns:"*) ;; *) export PATH="$root/launch_scripts/netns:$PATH" ;; esac
    where="the run's network namespace (pid $pid)"
  fi
  echo "ros2_env: ros2 and $(_spatial_ee_packages) ready; run $(dirname "$(dirname "$env_file")"): ROS_DOMAIN_ID $ROS_DOMAIN_ID, discovery ${ROS_AUTOMATIC_DISCOVERY_RANGE:-SUBNET}, in $where" >&2
}
# The workspace's packages this shell has, for the messages above.
_spatial_ee_packages() {
  if [ -f "$(dirname "${BASH_SOURCE[0]}")/../target/colcon/install/spatial_ee/share/spatial_ee/package.xml" ]; then
    echo "spatial_ee_msgs, spatial_ee"
  else
    echo "spatial_ee_msgs (colcon build adds spatial_ee)"
  fi
}
_spatial_ee_ros2_env "$@"
unset -f _spatial_ee_ros2_env _spatial_ee_packages
