#!/usr/bin/env bash
# Single-node, throw-away Slurm cluster for tests (Debian packages, no systemd).
#
#   cluster.sh install      install slurmctld/slurmd/slurm-client/munge if missing
#   cluster.sh start DIR    generate config + munge key under DIR, start munged,
#                           slurmctld and slurmd, wait until the node is idle and
#                           print `export SLURM_CONF=DIR/slurm.conf` on stdout
#                           (also written to DIR/env.sh); progress goes to stderr,
#                           so `eval "$(cluster.sh start DIR)"` works
#   cluster.sh stop DIR     cancel jobs, stop the daemons by pid, leave nothing running
#
# Everything (config, key, sockets, state, spool, logs, pid files) lives under
# DIR; nothing in /etc or /var is read or written besides the installed packages.
#
# Environment knobs:
#   SLURM_TEST_PORT          SlurmctldPort (default 16817); SlurmdPort is +1
#   SLURM_TEST_TIMEOUT       seconds to wait for the node to become idle (30)
#   SLURM_TEST_MIN_JOB_AGE   seconds a finished job stays visible to
#                            scontrol/squeue (300, Slurm's default)
#   SLURM_TEST_MEMORY_MB     RealMemory advertised for the node (1024)
#   SLURM_TEST_EXTRA_CONF    extra slurm.conf lines, appended verbatim
set -euo pipefail

PACKAGES=(slurmctld slurmd slurm-client munge)
# Marker put into the daemons' environment only (not into env.sh), so stop can
# recognise our own processes (and stray slurmstepd's forked by our slurmd)
# without matching by process name.
MARKER=EMS_SLURM_TEST_DIR

log() { printf 'cluster.sh: %s\n' "$*" >&2; }
die() { log "error: $*"; exit 1; }

usage() {
  sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}

# ---------------------------------------------------------------------------
# install
# ---------------------------------------------------------------------------
is_installed() {
  [[ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" == "install ok installed" ]]
}

cmd_install() {
  local missing=() p
  for p in "${PACKAGES[@]}"; do is_installed "$p" || missing+=("$p"); done
  ((${#missing[@]} == 0)) && return 0
  [[ $EUID -eq 0 ]] || die "need root to install: ${missing[*]}"
  log "installing ${missing[*]}"
  # The postinst scripts try to start the system services. On this machine
  # /usr/sbin/policy-rc.d denies that (exit 101) and there is no systemd, so
  # nothing is left running; the system munged/slurmd would not interfere
  # anyway, as everything here uses its own socket, ports and files.
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq >/dev/null
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
abs_dir() { # create DIR if needed and print its absolute path
  mkdir -p "$1"
  (cd "$1" && pwd -P)
}

port_in_use() { # something accepts connections on 127.0.0.1:$1
  (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null
}

# Is pid $1 alive and one of ours (carries the marker for DIR $2)?  Guards
# against killing an unrelated process that reused a stale pid.
is_ours() {
  local pid=$1 dir=$2
  [[ -n "$pid" && -r /proc/$pid/environ ]] || return 1
  # -z: environ is NUL-separated (no pipe, so no SIGPIPE under pipefail).
  grep -qzxF "$MARKER=$dir" "/proc/$pid/environ" 2>/dev/null
}

# Start "$@" detached (own session, stdin closed, output to a file) with the
# marker in its environment and record its pid. The daemons run in the
# foreground (-F / -D) so $! is the daemon itself: `setsid` execs directly
# because a background child of a non-interactive shell is not a process
# group leader, and `env` execs too.
launch() {
  local dir=$1 name=$2; shift 2
  env "$MARKER=$dir" SLURM_CONF="$dir/slurm.conf" \
    setsid "$@" </dev/null >"$dir/log/$name.stdout" 2>&1 &
  local pid=$! i
  echo "$pid" >"$dir/run/$name.pid"
  # Until the background shell has exec'd env, its environ lacks the marker, and a
  # check right after this (is_ours) would take the daemon for one that exited: wait
  # (up to 1 s) for the marker, or for the process to be gone.
  for ((i = 0; i < 50; i++)); do
    is_ours "$pid" "$dir" && return 0
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.02
  done
}

# On failure: the daemons' log files, then the end of their stdout/stderr
# (with -D the slurm daemons copy their log there, so only a few lines: the
# useful part is a crash or exec error that never reached the log).
tail_logs() {
  local dir=$1 f n
  for f in "$dir"/log/*.log "$dir"/log/*.stdout; do
    [[ -s "$f" ]] || continue
    n=20; [[ $f == *.stdout ]] && n=5
    printf '\n----- %s (last %d lines) -----\n' "$f" "$n" >&2
    tail -n "$n" "$f" >&2
  done
}

# The daemons are re-parented to PID 1 once `start` returns, so after they
# exit they stay zombies (shown by pgrep as <defunct>) until PID 1 reaps them,
# which here takes a second or two; wait (up to 5 s in total) for all of
# them so callers see a clean process table.
wait_reaped() {
  local i pid zombie
  for ((i = 0; i < 50; i++)); do
    zombie=
    for pid in "$@"; do
      [[ "$(awk '/^State:/ {print $2}' "/proc/$pid/status" 2>/dev/null)" == Z ]] && zombie=1
    done
    [[ -n $zombie ]] || return 0
    sleep 0.1
  done
}

# TERM, wait up to $3 s, then KILL. Only for pids that are ours (a zombie has
# an empty environ, so it no longer counts as ours).
stop_pid() {
  local pid=$1 dir=$2 wait_s=${3:-15} i
  is_ours "$pid" "$dir" || return 0
  kill -TERM "$pid" 2>/dev/null || return 0
  for ((i = 0; i < wait_s * 10; i++)); do
    is_ours "$pid" "$dir" || return 0
    sleep 0.1
  done
  log "pid $pid did not exit after ${wait_s}s, sending KILL"
  kill -KILL "$pid" 2>/dev/null || true
  for ((i = 0; i < 50; i++)); do
    is_ours "$pid" "$dir" || return 0
    sleep 0.1
  done
  log "warning: pid $pid still present"
}

kill_tree() { # KILL pid $1 and all its descendants (by parent pid, not name)
  local child
  for child in $(pgrep -P "$1" 2>/dev/null || true); do kill_tree "$child"; done
  kill -KILL "$1" 2>/dev/null || true
}

# ---------------------------------------------------------------------------
# start
# ---------------------------------------------------------------------------
write_slurm_conf() {
  local dir=$1 node=$2 ctld_port=$3 slurmd_port=$4 cpus=$5 mem=$6 min_age=$7
  cat >"$dir/slurm.conf" <<EOF
# Generated by tests/slurm/cluster.sh -- throw-away single-node test cluster.
ClusterName=emstest
# slurmctld only runs if SlurmctldHost names this host (short hostname); the
# address in parentheses avoids depending on name resolution.
SlurmctldHost=${node}(127.0.0.1)
SlurmctldPort=${ctld_port}
SlurmdPort=${slurmd_port}

# Everything runs as root: slurmd must be root anyway (it setuid()s to the
# job's user), and SlurmUser=root avoids needing a 'slurm' account that owns
# the state directory.
SlurmUser=root
SlurmdUser=root

# Munge with a private socket (AuthInfo is used by both auth/munge and
# cred/munge, by daemons and by client commands reading this file).
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${dir}/munge/munge.socket

StateSaveLocation=${dir}/state
SlurmdSpoolDir=${dir}/spool
SlurmctldPidFile=${dir}/run/slurmctld.slurm.pid
SlurmdPidFile=${dir}/run/slurmd.slurm.pid
SlurmctldLogFile=${dir}/log/slurmctld.log
SlurmdLogFile=${dir}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info

# No cgroups at all (there is no systemd/cgroup delegation here): track job
# processes by parent pid, no task binding, no resource sampling.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SwitchType=switch/none

# No slurmdbd: accounting off ('sacct' then just says "Slurm accounting storage
# is disabled"). Finished jobs are instead (a) kept in slurmctld's memory for
# about MinJobAge seconds (scontrol show job -o / squeue -t all -j; purged a
# few seconds later than that) and (b) appended as one "Key=Value ..." line per
# job/array task (JobState=, ExitCode=, ArrayJobId=, ArrayTaskId=) to
# JobCompLoc, which lasts. 'sacct -c' reads that file too, but 22.05's parser
# rejects the array fields and -j only matches the raw JobId.
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=${dir}/jobcomp.txt
MinJobAge=${min_age}
# /usr/bin/mail is not installed; keep slurmctld from trying to run it.
MailProg=/bin/true

# Per-CPU scheduling without memory accounting: with the cons_tres default
# (CR_Core_Memory) a job without --mem would take the whole node's memory
# and array tasks would run one at a time.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# A fresh DIR has no state, so the node starts DOWN/UNKNOWN; 2 = return it to
# service as soon as slurmd registers with a valid configuration.
ReturnToService=2
# Trust the configured CPUs/memory even if the hardware reports more/less
# (we advertise a modest RealMemory and nproc CPUs).
SlurmdParameters=config_overrides
# Short grace between SIGTERM and SIGKILL on scancel/timeout.
KillWait=5

NodeName=${node} NodeAddr=127.0.0.1 CPUs=${cpus} RealMemory=${mem} State=UNKNOWN
PartitionName=test Nodes=${node} Default=YES MaxTime=INFINITE State=UP
EOF
  if [[ -n ${SLURM_TEST_EXTRA_CONF:-} ]]; then
    printf '\n# From SLURM_TEST_EXTRA_CONF:\n%s\n' "$SLURM_TEST_EXTRA_CONF" >>"$dir/slurm.conf"
  fi
}

start_munged() {
  local dir=$1 i
  # munged refuses a key not owned by the user it runs as (root here: "should
  # be owned by UID 0") or accessible by group/other.
  if command -v mungekey >/dev/null; then
    mungekey --create --keyfile="$dir/munge/munge.key"
  else
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  fi
  chown root:root "$dir/munge/munge.key"
  chmod 0400 "$dir/munge/munge.key"
  # In --foreground mode munged logs to stderr (captured in
  # log/munged.stdout), not to --log-file; its own --pid-file is still written.
  launch "$dir" munged munged --foreground \
    --socket="$dir/munge/munge.socket" \
    --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/munge/munged.pid" \
    --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munged.seed"
  for ((i = 0; i < 50; i++)); do
    if munge -n -S "$dir/munge/munge.socket" 2>/dev/null |
      unmunge -S "$dir/munge/munge.socket" >/dev/null 2>&1; then
      return 0
    fi
    is_ours "$(cat "$dir/run/munged.pid")" "$dir" || break
    sleep 0.1
  done
  return 1
}

cmd_start() {
  [[ $# -eq 1 ]] || usage
  [[ $EUID -eq 0 ]] || die "must run as root (slurmd has to be root)"
  local p
  for p in munged slurmctld slurmd sinfo; do
    command -v "$p" >/dev/null || die "$p not found; run '$0 install' first"
  done

  local dir
  dir=$(abs_dir "$1")
  if [[ -e "$dir/slurm.conf" ]]; then
    for p in munged slurmctld slurmd; do
      ! is_ours "$(cat "$dir/run/$p.pid" 2>/dev/null || true)" "$dir" ||
        die "a cluster is already running in $dir"
    done
    die "$dir already holds a cluster (stopped); use a fresh directory"
  fi
  # Unix socket paths are limited to 107 bytes.
  ((${#dir} <= 80)) || die "path too long for the munge socket: $dir"

  # Slurm's daemons resolve their listening address with getaddrinfo(AI_ADDRCONFIG),
  # which finds nothing on a host whose only addresses are loopback ones, as in the
  # private network namespace of ./ems test ("Unable to bind listen port"). There, and
  # only there (no interface but lo), give lo a private address of its own; nothing
  # leaves the namespace.
  if ! ip -o addr show scope global 2>/dev/null | grep -q . &&
     [[ "$(ip -o link show 2>/dev/null | awk -F': ' '{print $2}' | tr '\n' ' ')" == "lo " ]]; then
    ip addr add 10.254.0.1/32 dev lo || die "cannot give lo an address for slurmd"
    log "no global address in this namespace: added 10.254.0.1/32 on lo"
  fi

  local ctld_port=${SLURM_TEST_PORT:-16817}
  local slurmd_port=$((ctld_port + 1))
  for p in "$ctld_port" "$slurmd_port"; do
    ! port_in_use "$p" || die "port $p is in use (set SLURM_TEST_PORT)"
  done

  # slurmd derives its NodeName from the short hostname; the conf must match.
  local node cpus mem timeout min_age
  node=$(hostname -s)
  cpus=$(nproc)
  mem=${SLURM_TEST_MEMORY_MB:-1024}
  timeout=${SLURM_TEST_TIMEOUT:-30}
  min_age=${SLURM_TEST_MIN_JOB_AGE:-300}

  # munged refuses a socket that not everybody can reach ("execute permissions
  # for all required"): the socket's directory and all its ancestors need o+x
  # (mktemp -d makes DIR 0700; a DIR under a 0700 parent such as /root fails).
  # Its directories must not be group/other writable either.
  chmod go+x "$dir"
  mkdir -p "$dir"/{munge,state,run,log}
  chmod 0755 "$dir/munge"
  chmod 0700 "$dir"/{state,run,log}
  # slurmd wants its spool dir 0755 so job scripts there can be executed by
  # the job's user.
  mkdir -p "$dir/spool"
  chmod 0755 "$dir/spool"
  write_slurm_conf "$dir" "$node" "$ctld_port" "$slurmd_port" "$cpus" "$mem" "$min_age"
  export SLURM_CONF=$dir/slurm.conf
  printf 'export SLURM_CONF=%q\n' "$SLURM_CONF" >"$dir/env.sh"

  local t0=$SECONDS failed=
  log "starting munged"
  start_munged "$dir" || failed="munged did not come up"

  if [[ -z $failed ]]; then
    log "starting slurmctld (port $ctld_port) and slurmd (port $slurmd_port)"
    launch "$dir" slurmctld slurmctld -D -f "$SLURM_CONF"
    launch "$dir" slurmd slurmd -D -f "$SLURM_CONF"

    local state="" i
    for ((i = 0; i < timeout * 5; i++)); do
      for p in slurmctld slurmd; do
        is_ours "$(cat "$dir/run/$p.pid")" "$dir" || failed="$p exited"
      done
      [[ -z $failed ]] || break
      state=$(sinfo -h -N -n "$node" -o %T 2>/dev/null || true)
      [[ $state == idle ]] && break
      sleep 0.2
    done
    [[ -n $failed || $state == idle ]] ||
      failed="node $node not idle after ${timeout}s (state: '${state:-none}')"
  fi

  if [[ -n $failed ]]; then
    log "error: $failed"
    tail_logs "$dir"
    cmd_stop "$dir" >/dev/null 2>&1 || true
    exit 1
  fi
  log "node $node idle after $((SECONDS - t0))s; cluster in $dir"
  cat "$dir/env.sh"
}

# ---------------------------------------------------------------------------
# stop
# ---------------------------------------------------------------------------
cmd_stop() {
  [[ $# -eq 1 ]] || usage
  [[ -d "$1" ]] || die "no such directory: $1"
  local dir pid p i
  dir=$(cd "$1" && pwd -P)
  export SLURM_CONF=$dir/slurm.conf

  # A running job's slurmstepd outlives slurmd (it is not killed with it), so
  # cancel every job first, while slurmctld is still up.
  if is_ours "$(cat "$dir/run/slurmctld.pid" 2>/dev/null || true)" "$dir"; then
    local jobs
    jobs=$(squeue -h -o %F 2>/dev/null | sort -u || true)
    if [[ -n $jobs ]]; then
      log "cancelling jobs: ${jobs//$'\n'/ }"
      # shellcheck disable=SC2086
      scancel $jobs 2>/dev/null || true
      for ((i = 0; i < 100; i++)); do
        [[ -z $(squeue -h -o %i 2>/dev/null || true) ]] && break
        sleep 0.2
      done
    fi
  fi

  # slurmd, then slurmctld, munged last (the Slurm daemons may still need
  # it to authenticate while shutting down).
  local stopped=()
  for p in slurmd slurmctld munged; do
    pid=$(cat "$dir/run/$p.pid" 2>/dev/null || true)
    [[ -n $pid ]] || continue
    stop_pid "$pid" "$dir" 15
    stopped+=("$pid")
  done

  # Anything else that inherited our marker (a stray slurmstepd and the job
  # processes under it) is killed too.
  for p in /proc/[0-9]*; do
    pid=${p#/proc/}
    [[ $pid == "$$" ]] && continue
    if is_ours "$pid" "$dir"; then
      log "killing leftover process $pid ($(tr '\0' ' ' <"$p/cmdline" 2>/dev/null))"
      kill_tree "$pid"
      stopped+=("$pid")
    fi
  done
  ((${#stopped[@]} == 0)) || wait_reaped "${stopped[@]}"
  log "stopped cluster in $dir"
}

case "${1:-}" in
  install) shift; cmd_install "$@" ;;
  start) shift; cmd_start "$@" ;;
  stop) shift; cmd_stop "$@" ;;
  *) usage ;;
esac
