#!/usr/bin/env bash
# A simulated subnet of hosts on this machine, for trying and testing a run
# spread over machines: N network namespaces NAME-h1..NAME-hN, each with
# one interface eth0 (10.77.0.K/24, multicast routed through it) joined by
# a bridge in the namespace NAME-sw. Nothing else is touched: the
# interfaces are made inside the new namespaces, and no namespace has a
# route anywhere but the subnet.
#   usage: bash launch_scripts/subnet.sh up NAME N [--loss PERCENT] [--delay-ms MS] [--no-multicast]
#          bash launch_scripts/subnet.sh down NAME
# `up` prints the namespaces, one per line; run a command on host K with
#   ip netns exec NAME-hK CMD...
# --loss PERCENT drops that share of the packets each host receives on
# eth0, at random (iptables' statistic match): a lossy link.
# --delay-ms MS holds every packet a host sends on eth0 for MS
# milliseconds (iptables NFQUEUE and one `spatial-ee-bench link-delay`
# per host, left running until `down`; for kernels built without tc
# netem): a slow link. Set SPATIAL_EE_BIN_DIR to the folder of
# spatial-ee-bench (default target/release).
# --no-multicast: the hosts have no multicast (no route for it, eth0's
# multicast flag off), as on networks that block it: discovery then needs
# ROS_STATIC_PEERS.
# Needs root (ip netns), iproute2 and, for --loss, --delay-ms and
# --no-multicast, iptables (with the kernel's NFQUEUE for --delay-ms).
set -euo pipefail
usage() { sed -n '2,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ "$#" -ge 2 ] || usage
cmd="$1" name="$2"
case "$name" in ''|*[!A-Za-z0-9_-]*) echo "subnet.sh: NAME must be letters, digits, - or _, got '$name'" >&2; exit 2 ;; esac
state_of() { echo "${TMPDIR:-/tmp}/spatial-ee-subnet-$name"; }
hosts_of() { ip netns list | awk '{print $1}' | grep -E "^${name}-h[0-9]+$" | sort -V || true; }

case "$cmd" in
  up)
    [ "$#" -ge 3 ] || usage
    n="$3"; shift 3
    loss="" delay="" multicast=1
    while [ "$#" -gt 0 ]; do
      case "$1" in
        --loss) [ "$#" -ge 2 ] || usage; loss="$2"; shift 2 ;;
        --no-multicast) multicast=0; shift ;;
        --delay-ms) [ "$#" -ge 2 ] || usage; delay="$2"; shift 2 ;;
        *) usage ;;
      esac
    done
    case "$n" in ''|*[!0-9]*) echo "subnet.sh: N must be a number of hosts (1-200), got '$n'" >&2; exit 2 ;; esac
    { [ "$n" -ge 1 ] && [ "$n" -le 200 ]; } || { echo "subnet.sh: N must be a number of hosts (1-200), got '$n'" >&2; exit 2; }
    if [ -n "$loss" ]; then
      case "$loss" in ''|*[!0-9.]*) echo "subnet.sh: --loss takes a percentage in [0, 100), got '$loss'" >&2; exit 2 ;; esac
      command -v iptables >/dev/null || { echo "subnet.sh: --loss needs iptables (apt-get install iptables)" >&2; exit 2; }
    fi
    bench=""
    if [ -n "$delay" ]; then
      case "$delay" in ''|*[!0-9.]*) echo "subnet.sh: --delay-ms takes milliseconds, got '$delay'" >&2; exit 2 ;; esac
      bench="${SPATIAL_EE_BIN_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/target/release}/spatial-ee-bench"
      [ -x "$bench" ] || { echo "subnet.sh: --delay-ms needs $bench (cargo build --release --bin spatial-ee-bench)" >&2; exit 2; }
      command -v iptables >/dev/null || { echo "subnet.sh: --delay-ms needs iptables (apt-get install iptables)" >&2; exit 2; }
    fi
    if ip netns list | awk '{print $1}' | grep -qE "^${name}-(sw|h[0-9]+)$"; then
      echo "subnet.sh: namespaces of $name exist already (bash launch_scripts/subnet.sh down $name)" >&2; exit 2
    fi
    # A folder left by an earlier subnet of this name holds nothing live.
    rm -rf "$(state_of)"
    sw="$name-sw"
    ip netns add "$sw"
    ip -n "$sw" link set lo up
    ip -n "$sw" link add br0 type bridge mcast_snooping 0
    ip -n "$sw" link set br0 up
    for ((k = 1; k <= n; k++)); do
      h="$name-h$k"
      ip netns add "$h"
      ip -n "$h" link set lo up
      # Both ends are made inside the new namespaces.
      ip -n "$h" link add eth0 type veth peer name "p$k" netns "$sw"
      ip -n "$sw" link set "p$k" master br0
      ip -n "$sw" link set "p$k" up
      ip -n "$h" addr add "10.77.0.$k/24" dev eth0
      if [ "$multicast" = 1 ]; then
        ip -n "$h" link set eth0 multicast on
        ip -n "$h" link set eth0 up
        ip -n "$h" route add 224.0.0.0/4 dev eth0
      else
        ip -n "$h" link set eth0 multicast off
        ip -n "$h" link set eth0 up
        # Multicast sent anyway is dropped on the way out.
        ip netns exec "$h" iptables -A OUTPUT -d 224.0.0.0/4 -j DROP 2>/dev/null \
          || { echo "subnet.sh: --no-multicast needs iptables (apt-get install iptables)" >&2; bash "${BASH_SOURCE[0]}" down "$name"; exit 2; }
      fi
      if [ -n "$loss" ]; then
        p=$(awk -v l="$loss" 'BEGIN { if (l < 0 || l >= 100) exit 1; printf "%.4f", l / 100 }') \
          || { echo "subnet.sh: --loss takes a percentage in [0, 100), got '$loss'" >&2; bash "${BASH_SOURCE[0]}" down "$name"; exit 2; }
        ip netns exec "$h" iptables -A INPUT -i eth0 -m statistic --mode random --probability "$p" -j DROP
      fi
      if [ -n "$delay" ]; then
        state=$(state_of)
        mkdir -p "$state"
        ip netns exec "$h" iptables -A OUTPUT -o eth0 -j NFQUEUE --queue-num 0 --queue-bypass
        ip netns exec "$h" "$bench" link-delay --queue 0 --delay-ms "$delay" > "$state/h$k.log" 2>&1 &
        echo $! > "$state/h$k.pid"
        for ((i = 0; ; i++)); do
          grep -q "holding every packet" "$state/h$k.log" 2>/dev/null && break
          if ! kill -0 "$(cat "$state/h$k.pid")" 2>/dev/null || [ "$i" -ge 200 ]; then
            echo "subnet.sh: the link delayer of $h did not start:" >&2
            cat "$state/h$k.log" >&2
            bash "${BASH_SOURCE[0]}" down "$name"
            exit 1
          fi
          sleep 0.05
        done
      fi
      echo "$h"
    done
    ;;
  down)
    state=$(state_of)
    if [ -d "$state" ]; then
      for f in "$state"/h*.pid; do
        [ -f "$f" ] || continue
        p=$(cat "$f")
        # Only a link delayer of ours: a stale pid may be anything now.
        tr '\0' ' ' < "/proc/$p/cmdline" 2>/dev/null | grep -q "link-delay" || continue
        kill -TERM "$p" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.05; done
        kill -KILL "$p" 2>/dev/null || true
      done
      rm -rf "$state"
    fi
    for h in $(hosts_of); do ip netns del "$h" 2>/dev/null || true; done
    ip netns del "$name-sw" 2>/dev/null || true
    ;;
  *) usage ;;
esac
