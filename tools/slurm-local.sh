#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, for testing the pipeline's SLURM profile
# (Debian 12 as root, no systemd): Debian's munge and SLURM 22.05 from apt, a minimal
# slurm.conf (this node with its cores and memory, one partition `local`), and munged,
# slurmctld and slurmd started in the background, each tracked by a PID file, and job
# accounting (sacct) through slurmdbd on a MariaDB server of its own (own data directory,
# 127.0.0.1 only).
#
#   tools/slurm-local.sh start    # install (apt, once), configure, start; waits until the node is idle
#   tools/slurm-local.sh status   # the daemons this script started, and sinfo
#   tools/slurm-local.sh stop     # ends the daemons it started (by their PIDs) and nothing else
#
# State (config, PID files, logs, spool) lives in $SLURM_LOCAL_DIR (/tmp/slurm-local).
# /etc/slurm/slurm.conf is made a link to its slurm.conf if there is none (so that sinfo,
# sbatch, sacct and the executor plugin find it without SLURM_CONF); stop removes the link.
set -euo pipefail

state=${SLURM_LOCAL_DIR:-/tmp/slurm-local}
partition=local
conf=/etc/slurm/slurm.conf
daemons=(munged mariadbd slurmdbd slurmctld slurmd)
db_port=${SLURM_LOCAL_DB_PORT:-3307}

log() { echo "slurm-local: $*" >&2; }

pid_of() {  # the PID this script recorded for a daemon, if that process still runs (and is that daemon)
  local file="$state/$1.pid" pid
  [ -f "$file" ] || return 1
  pid=$(cat "$file")
  [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null || return 1
  [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ] || return 1   # not a reused PID
  echo "$pid"
}

install_packages() {
  local missing=()
  command -v munged >/dev/null || missing+=(munge)
  command -v slurmctld >/dev/null || missing+=(slurmctld)
  command -v slurmd >/dev/null || missing+=(slurmd)
  command -v sbatch >/dev/null || missing+=(slurm-client)
  command -v slurmdbd >/dev/null || missing+=(slurmdbd)
  command -v mariadbd >/dev/null || missing+=(mariadb-server)
  if [ ${#missing[@]} -gt 0 ]; then
    log "installing ${missing[*]} (apt)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

write_config() {
  local host node
  host=$(hostname -s)
  # this node as slurmd sees it (CPUs, sockets, cores, threads, RealMemory), less 1 GB for the system
  node=$(slurmd -C | head -1)
  local memory=${node##*RealMemory=}
  node="${node% RealMemory=*} RealMemory=$((memory - 1024))"
  mkdir -p "$state/spool/ctld" "$state/spool/d" "$state/log"
  cat > "$state/slurm.conf" <<EOF
# written by tools/slurm-local.sh: a one-node cluster on $host
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$state/spool/ctld
SlurmdSpoolDir=$state/spool/d
SlurmctldPidFile=$state/slurmctld.daemon.pid
SlurmdPidFile=$state/slurmd.daemon.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# the solver (DOLFINx, Open MPI) runs under srun: Open MPI wires up through PMIx
MpiDefault=pmix
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=10
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=$host
AccountingStoreFlags=job_comment
JobCompType=jobcomp/none
MinJobAge=300
KillWait=5
InactiveLimit=0
SlurmctldTimeout=30
SlurmdTimeout=60
$node State=UNKNOWN
PartitionName=$partition Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  cat > "$state/slurmdbd.conf" <<EOF
# written by tools/slurm-local.sh
AuthType=auth/munge
DbdHost=$host
SlurmUser=root
PidFile=$state/slurmdbd.daemon.pid
LogFile=$state/log/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$db_port
StorageUser=slurm
StoragePass=slurm-local
StorageLoc=slurm_acct_db
EOF
  chmod 600 "$state/slurmdbd.conf"
  if [ ! -e "$conf" ]; then
    ln -s "$state/slurm.conf" "$conf"
  elif [ "$(readlink -f "$conf")" != "$(readlink -f "$state/slurm.conf")" ]; then
    log "$conf exists and is not this script's; export SLURM_CONF=$state/slurm.conf to use this cluster"
  fi
}

munge_works() { munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; }

start_daemon() {  # name, command...: in the background, its PID in $state/name.pid
  local name=$1
  shift
  if pid_of "$name" >/dev/null; then
    log "$name already running (pid $(pid_of "$name"))"
    return
  fi
  nohup "$@" >"$state/log/$name.out" 2>&1 </dev/null &
  echo $! > "$state/$name.pid"
  log "started $name (pid $!)"
}

wait_for() {  # daemon, seconds, description, command...: until the command succeeds
  local name=$1 seconds=$2 what=$3
  shift 3
  local deadline=$((SECONDS + seconds))
  until "$@" >/dev/null 2>&1; do
    if ! kill -0 "$(cat "$state/$name.pid")" 2>/dev/null || [ $SECONDS -ge $deadline ]; then
      log "$what: not ready after $seconds s or $name ended (tools/slurm-local.sh stop ends the others); log:"
      tail -n 20 "$state/log/$name.out" >&2 || true
      return 1
    fi
    sleep 0.5
  done
}

node_idle() { [ "$(SLURM_CONF=$state/slurm.conf sinfo -h -p "$partition" -o %t)" = idle ]; }

start() {
  [ "$(id -u)" = 0 ] || { log "run as root"; exit 1; }
  install_packages
  write_config
  export SLURM_CONF=$state/slurm.conf
  if munge_works && ! pid_of munged >/dev/null; then
    log "using the munged already running"
  else
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/log/munge /var/lib/munge
    if [ ! -s /etc/munge/munge.key ]; then
      install -d -o munge -g munge -m 0700 /etc/munge
      dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
      chown munge:munge /etc/munge/munge.key
      chmod 0400 /etc/munge/munge.key
    fi
    start_daemon munged setpriv --reuid=munge --regid=munge --init-groups munged --foreground
    wait_for munged 30 munged munge_works
  fi
  if [ ! -d "$state/mysql/mysql" ]; then
    install -d -o mysql -g mysql -m 0700 "$state/mysql"
    mariadb-install-db --user=mysql --datadir="$state/mysql" --auth-root-authentication-method=socket \
      --skip-test-db >"$state/log/mariadb-install-db.out" 2>&1
  fi
  start_daemon mariadbd mariadbd --no-defaults --user=mysql --datadir="$state/mysql" \
    --socket="$state/mysql/mysql.sock" --pid-file="$state/mysql/mariadbd.pid" --port="$db_port" \
    --bind-address=127.0.0.1
  wait_for mariadbd 60 mariadbd mariadb --no-defaults --socket="$state/mysql/mysql.sock" -e "select 1"
  mariadb --no-defaults --socket="$state/mysql/mysql.sock" -e "
    CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY 'slurm-local';
    CREATE DATABASE IF NOT EXISTS slurm_acct_db;
    GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';"
  start_daemon slurmdbd slurmdbd -D   # reads slurmdbd.conf next to $SLURM_CONF
  wait_for slurmdbd 60 slurmdbd sacctmgr -n list cluster
  start_daemon slurmctld slurmctld -D -f "$state/slurm.conf"
  wait_for slurmctld 60 slurmctld scontrol ping
  start_daemon slurmd slurmd -D -f "$state/slurm.conf"
  wait_for slurmd 90 "node $(hostname -s) idle" node_idle
  log "up: partition '$partition' on $(hostname -s) ($(sinfo -h -p "$partition" -o '%c CPUs, %m MB'))"
}

stop() {
  local name pid
  if pid_of slurmctld >/dev/null; then   # the jobs of this cluster first (their slurmstepd end with them)
    export SLURM_CONF=$state/slurm.conf
    local jobs
    jobs=$(squeue -h -o %i 2>/dev/null || true)
    if [ -n "$jobs" ]; then
      log "cancelling jobs $(echo $jobs)"
      scancel $jobs 2>/dev/null || true
      for _ in $(seq 60); do [ -z "$(squeue -h -t running,completing -o %i 2>/dev/null)" ] && break; sleep 0.5; done
    fi
  fi
  for name in slurmd slurmctld slurmdbd mariadbd munged; do   # reverse order of start
    if pid=$(pid_of "$name"); then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 60); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
      if kill -0 "$pid" 2>/dev/null; then
        log "$name (pid $pid) did not stop, killing it"
        kill -KILL "$pid" 2>/dev/null || true
      fi
      log "stopped $name (pid $pid)"
    fi
    rm -f "$state/$name.pid"
  done
  if [ -L "$conf" ] && [ "$(readlink "$conf")" = "$state/slurm.conf" ]; then
    rm -f "$conf"
  fi
}

status() {
  local name pid rc=0
  for name in "${daemons[@]}"; do
    if pid=$(pid_of "$name"); then echo "$name: running (pid $pid)"; else echo "$name: not running"; rc=1; fi
  done
  SLURM_CONF=$state/slurm.conf sinfo 2>/dev/null || true
  return $rc
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
