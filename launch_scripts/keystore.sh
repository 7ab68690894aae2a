#!/usr/bin/env bash
# Make an SROS2 keystore for the node set, with the standard tool
# (`ros2 security` of launch_scripts/ros2_env.sh): a keystore (its identity
# and permissions CAs), one enclave per node with its own key and
# certificate (/spatial_ee/physics, /spatial_ee/evolution_manager,
# /spatial_ee/controller_<p> for p < M, /spatial_ee/bag_recorder,
# /spatial_ee/foxglove_bridge) and permissions from KS/policy.xml, which
# grants each node exactly its topics of msgs/README.md
# (launch_scripts/keystore_policy.py; the README's section "Security").
#   usage: bash launch_scripts/keystore.sh KS [--controllers M] [--slots N]
#                                          [--without ENCLAVE:/TOPIC]...
# --controllers M: the controller processes of the runs it serves (default
#   2, ecosystem.sh's default); a run with more processes lacks enclaves.
# --slots N: the arena slots the permissions cover (default 150, the most a
#   roster holds).
# --without ENCLAVE:/TOPIC: leave a grant out (to see a node refused).
# Run it again on the same KS to add enclaves or change the permissions:
# the CAs, and the enclaves already there, keep their keys.
# Use it with: bash launch_scripts/ecosystem.sh --secure KS ...
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ "$#" -ge 1 ] || usage
case "$1" in -*) usage ;; esac
ks="$1"; shift
controllers=2 slots=150
without=()
while [ "$#" -gt 0 ]; do
  case "$1" in
    --controllers) [ "$#" -ge 2 ] || usage; controllers="$2"; shift 2 ;;
    --slots) [ "$#" -ge 2 ] || usage; slots="$2"; shift 2 ;;
    --without) [ "$#" -ge 2 ] || usage; without+=(--without "$2"); shift 2 ;;
    *) echo "keystore.sh: unknown argument $1" >&2; usage ;;
  esac
done
case "$controllers" in ''|*[!0-9]*|0) echo "keystore.sh: --controllers must be a positive integer" >&2; exit 2 ;; esac
case "$slots" in ''|*[!0-9]*|0) echo "keystore.sh: --slots must be a positive integer" >&2; exit 2 ;; esac

# The ros2 command line of .venv (setup.sh installs it the first time).
if [ ! -x "$root/.venv/bin/ros2" ]; then
  echo "keystore: installing the ros2 command line (launch_scripts/setup.sh)" >&2
  SETUP_ROS_ONLY=1 bash "$root/launch_scripts/setup.sh"
fi
export PATH="$root/.venv/bin:$PATH" AMENT_PREFIX_PATH="$root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
python="$root/.venv/bin/python"
mkdir -p "$ks"
ks="$(cd "$ks" && pwd)"
[ -f "$ks/public/permissions_ca.cert.pem" ] || echo "keystore: creating $ks" >&2
"$python" "$root/launch_scripts/keystore_policy.py" policy --controllers "$controllers" --slots "$slots" \
  ${without[@]+"${without[@]}"} > "$ks/policy.xml.partial"
mv "$ks/policy.xml.partial" "$ks/policy.xml"
# One call: the keystore when KS is none yet, every enclave of the policy
# (one already there keeps its key and certificate) and its permissions.
ros2 security generate_artifacts -k "$ks" -p "$ks/policy.xml" >/dev/null
"$python" "$root/launch_scripts/keystore_policy.py" finish "$ks"
echo "keystore: $ks holds the enclaves of physics, the evolution manager, $controllers controller processes, the bag recorder and the Foxglove bridge" >&2
