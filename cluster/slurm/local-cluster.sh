#!/usr/bin/env bash
# local-cluster.sh: a real, single-node SLURM (munged + slurmctld + slurmd)
# whose every file lives under one folder that the caller gives.
#
#   local-cluster.sh install       apt-get install slurm-wlm and munge (skips if present)
#   local-cluster.sh start  DIR    start munged, slurmctld, slurmd under DIR; writes DIR/env.sh
#   local-cluster.sh stop   DIR    stop them by the PIDs recorded under DIR; checks none is left
#   local-cluster.sh status DIR    print what runs; exit 0 all up, 1 partly up, 3 all down
#
# After `start DIR`, `. DIR/env.sh` sets SLURM_CONF so that sbatch, squeue,
# sinfo, scancel and scontrol talk to this cluster and no other.
#
# Needs root (slurmd runs jobs as their submitter; munged is started as the
# munge user).  TETHER_SKIP_SLURM=1 makes `install` and `start` do nothing
# and exit 0 (then no DIR/env.sh is written).  This is for tests only: on a
# real cluster use the site's SLURM, not this script.
set -euo pipefail

# Name used in messages.
readonly ME=local-cluster
# Bounded waits, in seconds (overridable for slow machines).
readonly START_TIMEOUT=${TETHER_SLURM_START_TIMEOUT:-30}
readonly STOP_TIMEOUT=${TETHER_SLURM_STOP_TIMEOUT:-15}
# Every daemon we start carries this variable in its environment (value: the
# cluster folder); `stop` uses it to find strays such as slurmstepd, so it
# never has to kill anything by name.
readonly MARKER=TETHER_LOCAL_CLUSTER

log() { printf '%s: %s\n' "$ME" "$*" >&2; }
die() { log "error: $*"; exit 1; }

# Seconds elapsed since $1 (an $EPOCHREALTIME value), with one decimal.
since() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }'; }

usage() {
    sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
}

skipping() {
    if [[ "${TETHER_SKIP_SLURM:-0}" == 1 ]]; then
        log "TETHER_SKIP_SLURM=1: '$1' skipped"
        return 0
    fi
    return 1
}

need_root() {
    [[ $EUID -eq 0 ]] || die "'$1' needs root (slurmd and munged must run as root / as the munge user)"
}

# ---------------------------------------------------------------- install

cmd_install() {
    skipping install && return 0
    local t0=$EPOCHREALTIME missing=() c
    for c in slurmctld slurmd munged sbatch; do
        command -v "$c" >/dev/null 2>&1 || missing+=("$c")
    done
    if [[ ${#missing[@]} -eq 0 ]]; then
        log "install: slurmctld, slurmd, munged, sbatch already on PATH; nothing to do ($(since "$t0") s)"
        return 0
    fi
    need_root install
    log "install: missing ${missing[*]}; installing slurm-wlm and munge"
    export DEBIAN_FRONTEND=noninteractive
    # Package scripts must not start the system's own munged/slurmctld/slurmd
    # (/etc/munge, /etc/slurm): a policy-rc.d that answers 101 ("action not
    # allowed") stops invoke-rc.d from doing that.  Docker images ship one; if
    # this machine has none, put one there for the install and remove it after.
    local policy=/usr/sbin/policy-rc.d
    if [[ ! -e $policy ]]; then
        # Removed on any exit, an interrupted install included.
        trap 'rm -f "'"$policy"'"' EXIT
        printf '#!/bin/sh\n# temporary, from %s install\nexit 101\n' "$ME" > "$policy"
        chmod 0755 "$policy"
    fi
    # An apt-cache with no candidate for slurm-wlm means the package lists were
    # never fetched on this machine: fetch them first.
    if ! apt-cache policy slurm-wlm 2>/dev/null | grep -q 'Candidate: [0-9]'; then
        apt-get update -q
    fi
    local rc=0
    # A failure here may be stale lists (404 on an old .deb): update once and retry.
    apt-get install -y -q --no-install-recommends slurm-wlm munge ||
        { apt-get update -q && apt-get install -y -q --no-install-recommends slurm-wlm munge; } || rc=$?
    [[ $rc -eq 0 ]] || die "install: apt-get failed (exit $rc)"
    for c in slurmctld slurmd munged sbatch; do
        command -v "$c" >/dev/null 2>&1 || die "install: $c still not on PATH"
    done
    log "install: done in $(since "$t0") s ($(slurmctld -V), $(munged --version 2>&1 | head -n1))"
}

# ---------------------------------------------------------------- helpers on DIR

# Absolute, symlink-free form of DIR (so the marker and paths are unique).
canon_dir() {
    [[ -n "${1:-}" ]] || usage
    [[ -d "$1" ]] || die "no such folder: $1"
    (cd "$1" && pwd -P)
}

# True if PID $1 runs and carries our marker for folder $2 (guards against a
# recycled PID belonging to someone else).
is_ours() {
    local pid=$1 dir=$2
    [[ "$pid" =~ ^[0-9]+$ ]] || return 1
    local env
    # /proc/PID/environ is NUL-separated; turn it into lines (no pipe into
    # grep -q: under pipefail an early grep exit could fail the test).
    env=$(tr '\0' '\n' 2>/dev/null < "/proc/$pid/environ") || return 1
    # Exact line match of MARKER=DIR.
    [[ $'\n'"$env"$'\n' == *$'\n'"$MARKER=$dir"$'\n'* ]]
}

# PID of daemon $1 (munged|slurmctld|slurmd) of folder $2 if it is running, else "".
daemon_pid() {
    local f="$2/run/$1.pid" pid
    [[ -s "$f" ]] || return 0
    pid=$(tr -dc '0-9' < "$f")
    if is_ours "$pid" "$2"; then echo "$pid"; fi
}

# True if PID $1 is a slurmstepd of the cluster under $2.  slurmd does not
# pass its environment (so not the marker) to slurmstepd, and slurmstepd
# overwrites its own; but every slurmstepd keeps slurmd's log file open.
is_our_stepd() {
    local pid=$1 dir=$2 comm fd
    comm=$(cat 2>/dev/null "/proc/$pid/comm") || return 1
    [[ $comm == slurmstepd ]] || return 1
    for fd in "/proc/$pid"/fd/*; do
        [[ "$(readlink 2>/dev/null "$fd")" == "$dir/log/slurmd.log" ]] && return 0
    done
    return 1
}

# Every running process of the cluster under $1: those that carry our
# marker, and its slurmstepd processes.  Only processes named slurm* or
# munged are candidates (read with the builtin: no fork per process); each
# is then confirmed by the marker or by the log file, never by name alone.
cluster_pids() {
    local dir=$1 p pid comm
    for p in /proc/[0-9]*; do
        pid=${p#/proc/}
        read -r comm 2>/dev/null < "$p/comm" || continue
        [[ $comm == slurm* || $comm == munged ]] || continue
        if is_ours "$pid" "$dir" || is_our_stepd "$pid" "$dir"; then echo "$pid"; fi
    done
}

# True if something accepts TCP connections on 127.0.0.1:$1.
port_busy() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

# First pair of free ports (slurmctld, slurmd) from $TETHER_SLURM_PORT (6817,
# SLURM's default) upwards, so a second local cluster, or a site's slurmd on a
# developer's machine, does not collide with this one.
free_port_pair() {
    local p=${TETHER_SLURM_PORT:-6817} i
    for ((i = 0; i < 50; i++, p += 2)); do
        if ! port_busy "$p" && ! port_busy $((p + 1)); then
            echo "$p"
            return 0
        fi
    done
    die "no free port pair found from ${TETHER_SLURM_PORT:-6817} on"
}

# Wait up to $1 seconds for the command "${@:2}" to succeed.
wait_for() {
    local limit=$1 t0=$EPOCHREALTIME
    shift
    until "$@" >/dev/null 2>&1; do
        if awk -v a="$t0" -v b="$EPOCHREALTIME" -v l="$limit" 'BEGIN { exit !(b - a > l) }'; then
            return 1
        fi
        sleep 0.1
    done
}

# Print the last lines of the daemons' logs (for a failed start).
show_logs() {
    local f
    for f in "$1"/log/*.log "$1"/munge/munged.log; do
        [[ -s "$f" ]] || continue
        log "---- last lines of $f"
        tail -n 15 "$f" >&2
    done
}

# ---------------------------------------------------------------- start

write_conf() {
    local dir=$1 port=$2 cpus mem
    cpus=$(nproc)
    # MiB of memory, less 10 %: slurmd flags a node whose real memory is below
    # the configured RealMemory, so stay safely under what it will measure.
    mem=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
    cat > "$dir/slurm.conf" <<EOF
# Written by cluster/slurm/local-cluster.sh: single-node test cluster.
# Everything (state, spool, logs, pids, munge socket) is under $dir.
ClusterName=local
SlurmctldHost=localhost
SlurmctldPort=$port
SlurmdPort=$((port + 1))
# Daemons run as root; jobs run as their submitter.
SlurmUser=root
SlurmdUser=root
# MUNGE authentication through our own munged's socket (22.05 supports
# AuthInfo=socket= for both auth/munge and cred/munge).
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket.2
StateSaveLocation=$dir/slurmctld
SlurmdSpoolDir=$dir/slurmd
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups: track job processes through /proc, bind nothing.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# No accounting daemon, no job completion log.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
# Start jobs as soon as they are submitted: plain FIFO, no batch delay.
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0
# A job whose dependency can never be met (afterok on a failed job) is
# cancelled instead of pending forever.  NB: "sbatch --wait" on such a
# cancelled job returns 0, so check the dependency's own exit code too.
DependencyParameters=kill_invalid_depend
# Short timeouts: everything is on this machine.
MessageTimeout=5
KillWait=5
InactiveLimit=0
# A node marked DOWN (e.g. by a previous run's state) returns when slurmd registers.
ReturnToService=2
# Jobs keep slurmd's own resource limits (propagating the submitter's fails
# noisily in containers that forbid raising some limits).
PropagateResourceLimits=NONE
# No mail program on test machines.
MailProg=/bin/true
# Allocate single cores, so two 1-CPU tasks run at once on a 2-CPU node.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
NodeName=localhost CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

write_env() {
    local dir=$1
    cat > "$dir/env.sh" <<EOF
# Source this file to use the local SLURM cluster under $dir.
export SLURM_CONF=$dir/slurm.conf
# The munge socket is not the default one; SLURM reads it from slurm.conf
# (AuthInfo).  munge(1)/unmunge(1) need it passed as --socket.
export TETHER_MUNGE_SOCKET=$dir/munge/munge.socket.2
export TETHER_SLURM_DIR=$dir
EOF
}

# State of node localhost as sinfo prints it: "idle", "mixed", "allocated",
# "down*" (a trailing * means slurmd does not respond), ...
node_state() { SLURM_CONF="$1/slurm.conf" sinfo -h -N -n localhost -o %T 2>/dev/null; }

# Is the node idle (up, responding, no job)?
node_idle() { [[ "$(node_state "$1")" == idle ]]; }

# Is the node up and responding, whether or not it runs jobs?
node_up() { [[ "$(node_state "$1")" =~ ^(idle|mixed|allocated|completing)$ ]]; }

start_munge() {
    local dir=$1 m=$1/munge
    # munged runs as the munge user, so DIR must be traversable (not
    # readable) by it; and munged insists that every user can traverse the
    # socket's folder (clients of any user connect to it), while no one but
    # munge may write there.  Hence 0711 for both.
    chmod 0711 "$dir"
    mkdir -p "$m"
    chown munge:munge "$m"
    chmod 0711 "$m"
    if [[ ! -s "$m/munge.key" ]]; then
        # A fresh random key for this cluster only (the system key is untouched).
        mungekey --create --keyfile="$m/munge.key"
    fi
    chown munge:munge "$m/munge.key"
    chmod 0400 "$m/munge.key"
    # Drop to the munge user without PAM (setpriv), tag the daemon with the
    # marker, and point every munged file into DIR/munge.  munged forks into
    # the background and writes its pid file itself.
    setpriv --reuid=munge --regid=munge --clear-groups \
        env "$MARKER=$dir" munged \
        --socket="$m/munge.socket.2" \
        --key-file="$m/munge.key" \
        --pid-file="$m/munged.pid" \
        --log-file="$m/munged.log" \
        --seed-file="$m/munged.seed" || die "munged exited $? (see $m/munged.log)"
    # munged writes its pid file in its own folder (munge-owned); keep a copy
    # beside the SLURM ones so stop/status find all three in DIR/run.
    wait_for "$START_TIMEOUT" test -S "$m/munge.socket.2" || die "munged made no socket"
    cp "$m/munged.pid" "$dir/run/munged.pid"
    [[ -n "$(daemon_pid munged "$dir")" ]] || die "munged is not running"
    # A credential round trip proves the key and socket work.
    munge -n --socket="$m/munge.socket.2" | unmunge --socket="$m/munge.socket.2" >/dev/null ||
        die "munge round trip failed"
}

# EXIT trap of `start`: on failure show the logs and stop what was started.
START_DIR=
on_start_exit() {
    local rc=$?
    trap - EXIT
    if [[ $rc -ne 0 && -n "$START_DIR" ]]; then
        show_logs "$START_DIR"
        log "start failed (exit $rc); stopping what was started"
        ( cmd_stop "$START_DIR" ) || true
    fi
    exit "$rc"
}

cmd_start() {
    skipping start && return 0
    need_root start
    local dir t0=$EPOCHREALTIME
    dir=$(canon_dir "${1:-}")
    for c in slurmctld slurmd munged sbatch sinfo mungekey; do
        command -v "$c" >/dev/null 2>&1 || die "$c not on PATH (run '$0 install' first)"
    done
    # A unix socket path holds at most 107 bytes; slurmd's step sockets under
    # the spool folder are about as long as the munge one.
    (( ${#dir} + 30 < 107 )) || die "folder path too long for unix sockets: $dir"

    # Already up?  Then only (re)write env.sh.
    if [[ -n "$(daemon_pid munged "$dir")" && -n "$(daemon_pid slurmctld "$dir")" &&
          -n "$(daemon_pid slurmd "$dir")" ]] && node_up "$dir"; then
        write_env "$dir"
        log "start: already running under $dir"
        cat "$dir/env.sh"
        return 0
    fi
    # Half up (e.g. a crash): clear what is left, then start afresh.  In a
    # subshell, so that a failing stop (die = exit) does not end this script.
    ( cmd_stop "$dir" ) >/dev/null 2>&1 || true

    # From here on, any failure (or Ctrl-C) stops whatever was started.
    START_DIR=$dir
    trap on_start_exit EXIT
    trap 'exit 130' INT TERM

    mkdir -p "$dir/run" "$dir/log" "$dir/slurmctld" "$dir/slurmd"
    rm -f "$dir"/run/*.pid

    local t_m=$EPOCHREALTIME
    start_munge "$dir"
    log "start: munged up ($(since "$t_m") s)"

    # Two starts at once (parallel tests) must not pick the same ports: hold
    # a machine-wide lock from choosing the ports until slurmd listens.  The
    # daemons get fd 9 closed (9>&-) so that they do not keep the lock.
    exec 9> "${TETHER_SLURM_LOCK:-/tmp/tether-local-cluster.lock}"
    flock -w "$START_TIMEOUT" 9 || die "could not take the start lock"
    local port
    port=$(free_port_pair)
    write_conf "$dir" "$port"

    local t_c=$EPOCHREALTIME
    # Both daemons fork into the background and write their pid files
    # (SlurmctldPidFile, SlurmdPidFile); the marker tags them and their
    # children (slurmstepd).  SLURM_CONF as well as -f, so that anything they
    # spawn reads the same file.
    env "$MARKER=$dir" SLURM_CONF="$dir/slurm.conf" slurmctld -f "$dir/slurm.conf" 9>&- ||
        die "slurmctld exited $?"
    wait_for "$START_TIMEOUT" test -s "$dir/run/slurmctld.pid" || die "slurmctld wrote no pid file"
    wait_for "$START_TIMEOUT" env SLURM_CONF="$dir/slurm.conf" scontrol ping ||
        die "slurmctld does not answer"
    log "start: slurmctld up on port $port ($(since "$t_c") s)"

    local t_d=$EPOCHREALTIME
    # -N: this slurmd is node "localhost" whatever the machine's hostname.
    env "$MARKER=$dir" SLURM_CONF="$dir/slurm.conf" slurmd -N localhost -f "$dir/slurm.conf" 9>&- ||
        die "slurmd exited $?"
    wait_for "$START_TIMEOUT" test -s "$dir/run/slurmd.pid" || die "slurmd wrote no pid file"
    if ! wait_for "$START_TIMEOUT" node_idle "$dir"; then
        SLURM_CONF="$dir/slurm.conf" sinfo -N -l >&2 || true
        SLURM_CONF="$dir/slurm.conf" sinfo -R >&2 || true
        die "node localhost not idle after ${START_TIMEOUT} s"
    fi
    log "start: slurmd up, node idle ($(since "$t_d") s)"
    # Ports taken: release the lock.
    exec 9>&-
    for c in munged slurmctld slurmd; do
        [[ -n "$(daemon_pid "$c" "$dir")" ]] || die "$c died after starting"
    done

    write_env "$dir"
    trap - EXIT INT TERM
    log "start: cluster up under $dir in $(since "$t0") s; source $dir/env.sh"
    cat "$dir/env.sh"
}

# ---------------------------------------------------------------- stop

# Send TERM to the given PIDs, wait up to STOP_TIMEOUT for them to go, then KILL.
term_then_kill() {
    local dir=$1 pid t0=$EPOCHREALTIME alive
    shift
    [[ $# -gt 0 ]] || return 0
    kill -TERM "$@" 2>/dev/null || true
    while :; do
        alive=()
        for pid in "$@"; do
            if is_ours "$pid" "$dir" || is_our_stepd "$pid" "$dir"; then alive+=("$pid"); fi
        done
        [[ ${#alive[@]} -eq 0 ]] && return 0
        if awk -v a="$t0" -v b="$EPOCHREALTIME" -v l="$STOP_TIMEOUT" 'BEGIN { exit !(b - a > l) }'; then
            log "stop: ${alive[*]} ignored TERM for ${STOP_TIMEOUT} s; sending KILL"
            kill -KILL "${alive[@]}" 2>/dev/null || true
            sleep 0.5
            return 0
        fi
        sleep 0.1
    done
}

# True if the cluster under $1 lists no job (pending, running or completing).
queue_empty() {
    local q
    q=$(SLURM_CONF="$1/slurm.conf" squeue -h -o %A 2>/dev/null) || return 1
    [[ -z "$q" ]]
}

cmd_stop() {
    local dir t0=$EPOCHREALTIME pid c
    dir=$(canon_dir "${1:-}")
    need_root stop
    # Cancel the cluster's jobs first, so that slurmstepd and job processes
    # end through SLURM (slurmd's TERM leaves running steps alone).
    if [[ -n "$(daemon_pid slurmctld "$dir")" ]]; then
        local jobs
        jobs=$(SLURM_CONF="$dir/slurm.conf" squeue -h -o %A 2>/dev/null | tr '\n' ' ') || true
        if [[ -n "${jobs// /}" ]]; then
            log "stop: cancelling jobs $jobs"
            # shellcheck disable=SC2086  # one word per job id
            SLURM_CONF="$dir/slurm.conf" scancel $jobs 2>/dev/null || true
            wait_for "$STOP_TIMEOUT" queue_empty "$dir" ||
                log "stop: jobs still listed after ${STOP_TIMEOUT} s"
        fi
    fi
    # slurmd first (it reports to slurmctld), then slurmctld, then munged,
    # which both need while shutting down.
    for c in slurmd slurmctld munged; do
        pid=$(daemon_pid "$c" "$dir")
        if [[ -n "$pid" ]]; then
            log "stop: $c (pid $pid)"
            term_then_kill "$dir" "$pid"
        fi
    done
    # Anything else of this cluster still running (a slurmstepd, or a daemon
    # whose pid file was lost) goes the same way.
    local strays
    mapfile -t strays < <(cluster_pids "$dir")
    if [[ ${#strays[@]} -gt 0 ]]; then
        log "stop: stray processes of this cluster: ${strays[*]}"
        term_then_kill "$dir" "${strays[@]}"
    fi
    mapfile -t strays < <(cluster_pids "$dir")
    if [[ ${#strays[@]} -gt 0 ]]; then
        ps -o pid,user,args -p "$(IFS=,; echo "${strays[*]}")" >&2 || true
        die "stop: processes of $dir still running: ${strays[*]}"
    fi
    rm -f "$dir"/run/*.pid "$dir/env.sh"
    log "stop: nothing of $dir is running ($(since "$t0") s)"
}

# ---------------------------------------------------------------- status

cmd_status() {
    local dir up=0 c pid
    dir=$(canon_dir "${1:-}")
    for c in munged slurmctld slurmd; do
        pid=$(daemon_pid "$c" "$dir")
        if [[ -n "$pid" ]]; then
            echo "$c: running (pid $pid)"
            up=$((up + 1))
        else
            echo "$c: not running"
        fi
    done
    if [[ $up -ge 2 && -n "$(daemon_pid slurmctld "$dir")" ]]; then
        SLURM_CONF="$dir/slurm.conf" sinfo -N -l || true
        SLURM_CONF="$dir/slurm.conf" squeue || true
    fi
    # LSB-like exit codes: 0 all running, 3 nothing running, 1 in between.
    if [[ $up -eq 3 ]]; then return 0; elif [[ $up -eq 0 ]]; then return 3; else return 1; fi
}

# ---------------------------------------------------------------- main

case "${1:-}" in
    install) cmd_install ;;
    start) cmd_start "${2:-}" ;;
    stop) cmd_stop "${2:-}" ;;
    status) cmd_status "${2:-}" ;;
    *) usage ;;
esac
