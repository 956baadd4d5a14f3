#!/usr/bin/env bash
# A throw-away one-node Slurm cluster on this machine, all of it in one folder: its own munged
# (own key and socket), its own slurmctld and slurmd on free loopback ports, its own state, logs
# and config. Nothing outside DIR is used or changed, so it cannot clash with another Slurm or
# munge on the machine (RECIPES: Debian's slurm-wlm 22.05 and munge, run as root).
#
#   scripts/slurm-local.sh start DIR   # prints the SLURM_CONF to export; waits for the node
#   scripts/slurm-local.sh stop DIR    # stops what start started (by the pids it recorded)
#
# Clients find the cluster through SLURM_CONF=DIR/slurm.conf (sbatch, squeue, scontrol). The
# test of the Slurm example (scripts/test-cluster.sh) starts one and stops it in a trap.
set -euo pipefail

usage() {
  echo "usage: $0 start|stop DIR" >&2
  exit 2
}
[ $# -eq 2 ] || usage
action=$1
dir=$2

# A free TCP port on 127.0.0.1 (the kernel's choice; released at once, used right after).
free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# Waits until `$@` succeeds, at most $1 seconds.
wait_for() {
  local seconds=$1
  shift
  local deadline=$((SECONDS + seconds))
  until "$@" >/dev/null 2>&1; do
    if [ "$SECONDS" -ge "$deadline" ]; then
      return 1
    fi
    sleep 0.2
  done
}

node_idle() {
  [ "$(sinfo --noheader --nodes="$node" --format=%t 2>/dev/null)" = idle ]
}

no_jobs() {
  [ -z "$(timeout 10 squeue --noheader --format=%i 2>/dev/null || echo unknown)" ]
}

# Ends the process whose pid is in file $1 (if it runs), waiting at most 10 s, then SIGKILL.
stop_pid_file() {
  local file=$1 pid
  # (A daemon that is stopping removes its pid file: gone is stopped.)
  pid=$(cat "$file" 2>/dev/null) || return 0
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 0
  kill "$pid" 2>/dev/null || true
  for _ in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.2
  done
  kill -KILL "$pid" 2>/dev/null || true
}

start() {
  for cmd in munged mungekey slurmctld slurmd sinfo python3; do
    command -v "$cmd" >/dev/null || {
      echo "slurm-local: $cmd is missing (apt-get install slurm-wlm munge)" >&2
      exit 1
    }
  done
  [ "$(id -u)" = 0 ] || {
    echo "slurm-local: slurmd runs jobs as their users and needs root" >&2
    exit 1
  }
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd)
  # munged checks its socket's folder: every folder of the path searchable by all.
  chmod 755 "$dir"
  local up=$dir
  while [ "$up" != / ]; do
    up=$(dirname "$up")
    [ "$(($(stat -c %a "$up" | sed 's/^/0/') & 1))" = 1 ] || {
      echo "slurm-local: munged needs $up searchable by all (chmod o+x)" >&2
      exit 1
    }
  done
  mkdir -p "$dir/munge" "$dir/ctld" "$dir/d"
  chmod 755 "$dir/munge"
  mungekey --create --keyfile="$dir/munge/munge.key" --force
  munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
    --seed-file="$dir/munge/munged.seed"

  node=$(hostname)
  ctld_port=$(free_port)
  slurmd_port=$(free_port)
  while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done
  memory_mb=$(($(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024))
  cat >"$dir/slurm.conf" <<EOF
# Written by scripts/slurm-local.sh: a one-node cluster in $dir, on loopback only.
ClusterName=grasplab-test
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
CommunicationParameters=NoInAddrAny,NoCtldInAddrAny
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
StateSaveLocation=$dir/ctld
SlurmdSpoolDir=$dir/d
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SwitchType=switch/none
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MailProg=/bin/true
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$memory_mb State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  slurmctld -f "$SLURM_CONF"
  slurmd -f "$SLURM_CONF" -N "$node"
  if ! wait_for 60 node_idle; then
    echo "slurm-local: the node is not idle after 60 s; logs in $dir:" >&2
    tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
    exit 1
  fi
  echo "SLURM_CONF=$SLURM_CONF"
}

stop() {
  [ -d "$dir" ] || return 0
  local ctld
  ctld=$(cat "$dir/slurmctld.pid" 2>/dev/null) || ctld=
  if [ -f "$dir/slurm.conf" ] && [ -n "$ctld" ] && kill -0 "$ctld" 2>/dev/null; then
    # Cancels what is still queued or running (job processes outlive slurmd otherwise), waits
    # at most 30 s for them to end, then stops both daemons.
    export SLURM_CONF="$dir/slurm.conf"
    timeout 20 scancel --user="$(id -un)" >/dev/null 2>&1 || true
    wait_for 30 no_jobs || echo "slurm-local: jobs still listed after 30 s" >&2
    timeout 20 scontrol shutdown >/dev/null 2>&1 || true
  fi
  stop_pid_file "$dir/slurmd.pid"
  stop_pid_file "$dir/slurmctld.pid"
  stop_pid_file "$dir/munge/munged.pid"
}

case $action in
  start) start ;;
  stop) stop ;;
  *) usage ;;
esac
