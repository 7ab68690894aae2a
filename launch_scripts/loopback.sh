#!/usr/bin/env bash
# Run a command where its packets can reach only this machine: in a fresh
# network namespace holding just `lo` (up, multicast routed), so DDS
# discovery cannot leave the host. Uses the workplace's
# ../shared/tools/loopback-only when present, else does the same itself
# (needs root, or unprivileged user namespaces).
#   usage: bash launch_scripts/loopback.sh CMD [ARG...]
set -euo pipefail
if [ "$#" -eq 0 ]; then echo "usage: loopback.sh CMD [ARG...]" >&2; exit 2; fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
shared="$root/../shared/tools/loopback-only"
if [ -x "$shared" ] || [ -f "$shared" ]; then
  exec bash "$shared" "$@"
fi
userns=()
[ "$(id -u)" -eq 0 ] || userns=(--map-root-user)
exec unshare "${userns[@]}" --net -- bash -c '
  ip link set lo up
  ip link set lo multicast on
  ip route add 224.0.0.0/4 dev lo 2>/dev/null || true
  exec "$@"' loopback "$@"
