#!/usr/bin/env bash
# selftest.sh: install and start a real single-node SLURM in a fresh
# temporary folder, run the job shapes the Monte Carlo campaigns use (a job
# array, a merge job with --dependency=afterok), check the results and exit
# codes, then stop the cluster and check that none of its processes is left.
#
#   cluster/slurm/selftest.sh
#
# Environment:
#   TETHER_SKIP_SLURM=1               skip everything, exit 0
#   TETHER_SLURM_SELFTEST_FAIL_AT=X   fail on purpose at step X (start|array),
#                                     to check that the cleanup still runs
#   TETHER_SLURM_KEEP=1               keep the temporary folder (logs) even on success
# The last line is "selftest: N passed, 0 failed" on success.
set -euo pipefail

readonly ME=selftest
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
readonly LC=$HERE/local-cluster.sh
# Upper bound for any one sbatch --wait (seconds): a hung cluster fails the
# test instead of hanging CI.
readonly JOB_TIMEOUT=${TETHER_SLURM_JOB_TIMEOUT:-120}

log() { printf '%s: %s\n' "$ME" "$*" >&2; }
since() { awk -v a="$1" -v b="$EPOCHREALTIME" 'BEGIN { printf "%.1f", b - a }'; }

if [[ "${TETHER_SKIP_SLURM:-0}" == 1 ]]; then
    log "TETHER_SKIP_SLURM=1: SLURM self-test skipped"
    exit 0
fi

PASSED=0
# Record one passed check.
pass() { PASSED=$((PASSED + 1)); log "ok: $*"; }
# Fail the test (the EXIT trap stops the cluster).
fail() { log "FAILED: $*"; exit 1; }

# Deliberate failure hook, for checking the cleanup path.
maybe_break() {
    if [[ "${TETHER_SLURM_SELFTEST_FAIL_AT:-}" == "$1" ]]; then
        log "TETHER_SLURM_SELFTEST_FAIL_AT=$1: failing here on purpose"
        false
    fi
}

declare -A TIME=()
DIR=
# PID of a background "sbatch --wait", if one runs.
array_waiter=

# EXIT trap: stop the cluster whatever happened, check by ps that none of
# its daemons is left, print the timings.
cleanup() {
    local rc=$? t0=$EPOCHREALTIME left
    trap - EXIT
    # A background sbatch --wait would retry forever once slurmctld is gone.
    if [[ -n "$array_waiter" ]] && kill -0 "$array_waiter" 2>/dev/null; then
        kill "$array_waiter" 2>/dev/null || true
        wait "$array_waiter" 2>/dev/null || true
    fi
    if [[ -n "$DIR" ]]; then
        "$LC" stop "$DIR" || rc=1
        TIME[stop]=$(since "$t0")
        # Independent of stop's own check: the daemons' command lines name DIR.
        # (zombies, "<defunct>", are dead and not yet reaped: not counted.)
        # The ps snapshot is taken first, so that the filter (whose own
        # arguments name DIR) is not in it.
        left=$(ps -e -o pid=,stat=,args=)
        left=$(awk -v d="$DIR" 'index($0, d) && $2 !~ /^Z/' <<< "$left")
        if [[ -n "$left" ]]; then
            log "FAILED: processes of $DIR left after stop:"
            printf '%s\n' "$left" >&2
            rc=1
        else
            log "ok: no process of $DIR left (ps)"
            [[ $rc -eq 0 ]] && PASSED=$((PASSED + 1))
        fi
        if [[ $rc -eq 0 && "${TETHER_SLURM_KEEP:-0}" != 1 ]]; then
            rm -rf "$DIR"
        else
            log "kept $DIR (logs in $DIR/log, job output in $DIR/work)"
        fi
    fi
    log "timings (s): install ${TIME[install]:--}, start ${TIME[start]:--}," \
        "array 0-3 ${TIME[array]:--}, merge ${TIME[merge]:--}," \
        "failing array ${TIME[fail_array]:--}, stop ${TIME[stop]:--}"
    if [[ $rc -eq 0 ]]; then
        echo "$ME: $PASSED passed, 0 failed"
    else
        echo "$ME: $PASSED passed, 1 failed"
    fi
    exit "$rc"
}
trap cleanup EXIT
# A signal ends the script through the EXIT trap too.
trap 'exit 130' INT TERM

# ---------------------------------------------------------------- install, start

t=$EPOCHREALTIME
"$LC" install
TIME[install]=$(since "$t")

DIR=$(mktemp -d "${TMPDIR:-/tmp}/tether-slurm.XXXXXX")
t=$EPOCHREALTIME
"$LC" start "$DIR" >/dev/null
TIME[start]=$(since "$t")
# shellcheck source=/dev/null  # written by local-cluster.sh start
. "$DIR/env.sh"
pass "cluster started under $DIR ($(sinfo -h -o '%P %a %D %T'))"
maybe_break start

# Job files live in DIR/work; jobs run with it as working directory.
W=$DIR/work
mkdir -p "$W"

# ---------------------------------------------------------------- job array

# Each task writes its index, and its start and end times, then sleeps 2 s
# so that overlapping tasks are visible.
cat > "$W/task.sh" <<'EOF'
#!/bin/bash
set -eu
echo "$SLURM_ARRAY_TASK_ID" > "task.$SLURM_ARRAY_TASK_ID"
start=$EPOCHREALTIME
sleep 2
echo "$start $EPOCHREALTIME" > "time.$SLURM_ARRAY_TASK_ID"
EOF
# The merge job concatenates the tasks' files in index order.
cat > "$W/merge.sh" <<'EOF'
#!/bin/bash
set -eu
cat task.0 task.1 task.2 task.3 > merged
EOF

t=$EPOCHREALTIME
# The array runs under sbatch --wait in the background; --parsable makes it
# print the job id at once (it flushes before waiting), so the merge job can
# be submitted while the tasks still run and really waits on the dependency.
timeout "$JOB_TIMEOUT" sbatch --parsable --wait --array=0-3 --chdir="$W" \
    --output="$W/array-%A_%a.out" --job-name=array "$W/task.sh" > "$W/array.id" &
array_waiter=$!
# Bounded wait for the job id.
for _ in $(seq 100); do [[ -s "$W/array.id" ]] && break; sleep 0.1; done
[[ -s "$W/array.id" ]] || fail "sbatch printed no job id for the array"
# --parsable prints "jobid" or "jobid;cluster".
array_id=$(cut -d';' -f1 < "$W/array.id")
if [[ "${TETHER_SLURM_SELFTEST_FAIL_AT:-}" == array ]]; then
    # Fail while tasks run, so that stop must cancel running jobs.
    for _ in $(seq 100); do
        [[ -n "$(squeue -h -t RUNNING -j "$array_id" -o %i)" ]] && break
        sleep 0.1
    done
    log "running tasks: $(squeue -h -t RUNNING -j "$array_id" -o %i | tr '\n' ' ')"
fi
maybe_break array

merge_rc=0
timeout "$JOB_TIMEOUT" sbatch --parsable --wait --dependency=afterok:"$array_id" --chdir="$W" \
    --output="$W/merge-%j.out" --job-name=merge "$W/merge.sh" > "$W/merge.id" || merge_rc=$?
TIME[merge]=$(since "$t")
array_rc=0
wait "$array_waiter" || array_rc=$?
array_waiter=
TIME[array]=$(since "$t")

[[ $array_rc -eq 0 ]] || fail "sbatch --wait of the array exited $array_rc (124 = timed out)"
pass "array $array_id: sbatch --wait returned 0"
[[ $merge_rc -eq 0 ]] || fail "sbatch --wait of the merge job exited $merge_rc"
[[ "$(cat "$W/merged" 2>/dev/null)" == "$(printf '0\n1\n2\n3')" ]] ||
    fail "merged file is not 0..3: $(cat "$W/merged" 2>&1)"
pass "merge job (afterok:$array_id) concatenated the four task files"

# The merge must have started after the last task ended: its file is newer
# than every time.* file (written as each task's last act).
for i in 0 1 2 3; do
    [[ "$W/merged" -nt "$W/time.$i" ]] || fail "merged is not newer than time.$i"
done
pass "merge ran after all four tasks"

# With 2 CPUs and CR_Core, two 1-CPU tasks must have run at the same time:
# some pair of [start, end] intervals overlaps.
if [[ $(nproc) -ge 2 ]]; then
    overlap=$(cat "$W"/time.* | awk '{ s[NR] = $1; e[NR] = $2 }
        END { n = 0; for (i = 1; i <= NR; i++) for (j = i + 1; j <= NR; j++)
              if (s[i] < e[j] && s[j] < e[i]) n++; print n }')
    [[ $overlap -ge 1 ]] || fail "no two array tasks ran at the same time"
    pass "array tasks ran concurrently ($overlap overlapping pairs)"
fi

# ---------------------------------------------------------------- failing array

# Task 2 exits 3, task 1 exits 1: sbatch --wait must return the highest
# task exit code, 3.  A merge job with afterok on it must never run.
cat > "$W/failing.sh" <<'EOF'
#!/bin/bash
case "$SLURM_ARRAY_TASK_ID" in
    1) exit 1 ;;
    2) exit 3 ;;
esac
exit 0
EOF
t=$EPOCHREALTIME
fail_rc=0
timeout "$JOB_TIMEOUT" sbatch --parsable --wait --array=0-3 --chdir="$W" \
    --output="$W/failing-%A_%a.out" --job-name=failing "$W/failing.sh" > "$W/failing.id" || fail_rc=$?
TIME[fail_array]=$(since "$t")
[[ $fail_rc -eq 3 ]] || fail "sbatch --wait of the failing array exited $fail_rc, not 3"
pass "failing array: sbatch --wait returned the highest task exit code (3)"

# The dependency can never be met: with DependencyParameters=kill_invalid_depend
# SLURM cancels the merge job.  Note that sbatch --wait then returns 0: a
# cancelled job has exit code 0, so a caller must not take the merge's 0 alone.
fail_id=$(cut -d';' -f1 < "$W/failing.id")
dep_rc=0
timeout "$JOB_TIMEOUT" sbatch --parsable --wait --dependency=afterok:"$fail_id" --chdir="$W" \
    --output="$W/never-%j.out" --job-name=never --wrap 'touch never-ran' > "$W/never.id" || dep_rc=$?
[[ $dep_rc -ne 124 ]] || fail "merge on a failed array still pending after ${JOB_TIMEOUT} s"
never_id=$(cut -d';' -f1 < "$W/never.id")
state=$(scontrol show job "$never_id" | grep -o 'JobState=[A-Z_]*' || true)
[[ ! -e "$W/never-ran" && $state == JobState=CANCELLED ]] ||
    fail "merge on a failed array: $state, never-ran exists: $([[ -e $W/never-ran ]] && echo yes || echo no)"
pass "afterok on the failing array: merge cancelled, not run (its sbatch --wait returned $dep_rc)"
