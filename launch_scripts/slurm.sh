#!/usr/bin/env bash
# A one-node SLURM cluster for the SLURM sweep test: munged, slurmctld and
# slurmd from Debian's packages (SETUP_SLURM=1 bash launch_scripts/setup.sh),
# every file under STATE, started in the current network namespace (run it
# inside launch_scripts/loopback.sh; see docs/platform.md for the traps).
#   usage: bash launch_scripts/slurm.sh start STATE     # prints `export SLURM_CONF=...`
#          bash launch_scripts/slurm.sh stop STATE
set -euo pipefail
usage() { sed -n '2,7p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ "$#" -eq 2 ] || usage
cmd="$1" state="$2"

stop() {
  local f
  for f in slurmd slurmctld munged; do
    if [ -f "$state/$f.pid" ]; then
      kill -TERM "$(cat "$state/$f.pid")" 2>/dev/null || true
    fi
  done
  for _ in $(seq 50); do
    local alive=0
    for f in slurmd slurmctld munged; do
      [ -f "$state/$f.pid" ] && kill -0 "$(cat "$state/$f.pid")" 2>/dev/null && alive=1
    done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for f in slurmd slurmctld munged; do
    [ -f "$state/$f.pid" ] && kill -KILL "$(cat "$state/$f.pid")" 2>/dev/null || true
    rm -f "$state/$f.pid"
  done
  # Job step daemons (slurmstepd) outlive slurmd: stop this cluster's (their
  # working folder is STATE) and whatever they still run.
  local dir p cwd
  dir="$(cd "$state" 2>/dev/null && pwd || echo "$state")"
  for p in /proc/[0-9]*; do
    cwd="$(readlink "$p/cwd" 2>/dev/null || true)"
    case "$cwd" in
      "$dir" | "$dir"/* | "$dir (deleted)")
        pkill -KILL -P "${p#/proc/}" 2>/dev/null || true
        kill -KILL "${p#/proc/}" 2>/dev/null || true
        ;;
    esac
  done
}

case "$cmd" in
  stop) stop; exit 0 ;;
  start) ;;
  *) usage ;;
esac

for b in munged slurmctld slurmd sbatch; do
  command -v "$b" >/dev/null || { echo "slurm.sh: $b missing: SETUP_SLURM=1 bash launch_scripts/setup.sh" >&2; exit 2; }
done
mkdir -p "$state"
state="$(cd "$state" && pwd)"
chmod 755 "$state"
mkdir -p "$state/munge" "$state/spool" "$state/ctld"
chmod 755 "$state/munge"
# slurmctld dies ("Address family not supported") when lo holds only 127.0.0.1.
ip addr add 127.0.0.2/8 dev lo 2>/dev/null || true

key="$state/munge/munge.key"
[ -f "$key" ] || { head -c 1024 /dev/urandom > "$key"; chmod 400 "$key"; }
munged --force --key-file="$key" --socket="$state/munge/munge.socket" \
  --pid-file="$state/munged.pid" --log-file="$state/munged.log" --seed-file="$state/munge/munge.seed"

cpus="$(nproc)"
cat > "$state/slurm.conf" <<CONF
ClusterName=sweeptest
SlurmctldHost=localhost(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$state/munge/munge.socket
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/slurmctld.log
SlurmdLogFile=$state/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
SchedulerType=sched/backfill
NodeName=localhost NodeHostname=$(hostname) NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$state/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 150); do
  if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    echo "export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 0.2
done
echo "slurm.sh: the node did not come up within 30 s; logs in $state" >&2
sinfo >&2 || true
tail -n 20 "$state/slurmctld.log" "$state/slurmd.log" >&2 || true
stop
exit 1
