#!/usr/bin/env bash
# A Monte Carlo campaign with GNU parallel, on one workstation or over ssh hosts.
#
#   cluster/parallel/campaign.sh SCENARIO OUT N [JOBS] [-- monte-carlo options]
#
# Runs the N shards `tether-deploy monte-carlo SCENARIO --shard K/N --out OUT` JOBS at a time (default:
# the number of cores; each shard then uses one core), then merges them into OUT. Over ssh hosts: set
# PARALLEL="--sshloginfile hosts.txt --workdir ." (GNU parallel reads options from $PARALLEL) with OUT on a
# shared file system and tether-deploy installed on each host. Shards already complete are skipped, so a
# rerun after an interruption finishes the campaign. GNU parallel: `apt-get install parallel`.
set -euo pipefail
if [[ $# -lt 3 ]]; then
    echo "usage: $0 SCENARIO OUT N [JOBS] [-- monte-carlo options]" >&2
    exit 2
fi
scenario=$1 out=$2 n=$3
shift 3
jobs=$(nproc)
if [[ $# -gt 0 && "$1" != -- ]]; then
    jobs=$1
    shift
fi
[[ "${1:-}" == -- ]] && shift
bin=${TETHER_DEPLOY:-tether-deploy}
mkdir -p "$out"
seq 0 $((n - 1)) | RAYON_NUM_THREADS=1 parallel --halt now,fail=1 -j "$jobs" \
    "$bin" monte-carlo "$scenario" --shard {}/"$n" --out "$out" "$@"
"$bin" merge "$out" --out "$out"
