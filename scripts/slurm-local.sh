#!/usr/bin/env bash
# A throw-away one-node SLURM cluster on this machine, for testing `actinet sweep --slurm`.
#
#   scripts/slurm-local.sh start DIR   # munged + slurmctld + slurmd, all state under DIR
#   export SLURM_CONF=DIR/slurm.conf   # then sbatch/squeue/sinfo talk to it
#   scripts/slurm-local.sh stop DIR    # stops the three daemons by their pid files
#
# Needs Debian's slurm-wlm and munge (apt-get install -y --no-install-recommends slurm-wlm
# munge) and root (slurmd starts jobs as their user). Nothing is installed and nothing outside
# DIR is written: munged gets its own key and socket in DIR, the daemons their own ports
# (ACTINET_SLURM_PORT, default 16817, and the next one) on 127.0.0.1. The configuration is the
# project's choice for a machine without systemd or cgroups: proctrack/linuxproc,
# task/none, no accounting.
set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"

usage() { echo "usage: $0 start|stop DIR" >&2; exit 2; }
[ $# -eq 2 ] || usage
cmd=$1
dir=$2

stop_pidfile() {
    local f=$1
    [ -f "$f" ] || return 0
    local pid
    pid=$(cat "$f")
    if kill "$pid" 2>/dev/null; then
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    fi
    rm -f "$f"
}

case "$cmd" in
stop)
    stop_pidfile "$dir/slurmd.pid"
    stop_pidfile "$dir/slurmctld.pid"
    stop_pidfile "$dir/munge/munged.pid"
    exit 0
    ;;
start) ;;
*) usage ;;
esac

for prog in munged slurmctld slurmd sbatch sinfo scontrol; do
    command -v "$prog" >/dev/null || {
        echo "$0: $prog not found; install: apt-get install -y --no-install-recommends slurm-wlm munge" >&2
        exit 3
    }
done
[ "$(id -u)" -eq 0 ] || { echo "$0: must run as root (slurmd runs the jobs)" >&2; exit 3; }

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
chmod 0755 "$dir"
mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
chmod 0700 "$dir/munge"

# munge: own key, socket, pid, log
key="$dir/munge/munge.key"
[ -f "$key" ] || { head -c 1024 /dev/urandom > "$key"; chmod 0400 "$key"; }
socket="$dir/munge/munge.socket"
munged --force --key-file="$key" --socket="$socket" --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed"
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
munge -S "$socket" -n | unmunge -S "$socket" >/dev/null \
    || { echo "$0: munge does not work; see $dir/munge/munged.log" >&2; exit 4; }

host=$(hostname -s)
port=${ACTINET_SLURM_PORT:-16817}
# the node line as slurmd sees this machine (CPUs, memory must match or the node drains)
node=$(slurmd -C | head -n 1)
case "$node" in NodeName=*) ;; *) echo "$0: slurmd -C said: $node" >&2; exit 4 ;; esac

cat > "$dir/slurm.conf" <<CONF
# one-node test cluster written by scripts/slurm-local.sh
ClusterName=actinet-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"

slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
nodename=${node#NodeName=}
nodename=${nodename%% *}
for i in $(seq 120); do
    state=$(sinfo -h -o %T 2>/dev/null | head -n 1 || true)
    case "$state" in
    idle*) echo "$0: cluster up (node $nodename $state); export SLURM_CONF=$SLURM_CONF"; exit 0 ;;
    down*|drain*) scontrol update nodename="$nodename" state=resume 2>/dev/null || true ;;
    esac
    sleep 0.5
done
echo "$0: the node did not become idle within 60 s (state: ${state:-none}); logs in $dir" >&2
exit 5
