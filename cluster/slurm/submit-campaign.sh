#!/usr/bin/env bash
# Submit a whole Monte Carlo campaign: an array of N shard tasks and a merge job that starts only if
# every task succeeded (--dependency=afterok).
#
#   cluster/slurm/submit-campaign.sh [--wait] SCENARIO OUT N [monte-carlo options]
#
# Prints the two job ids. With --wait it waits for both (sbatch --wait) and exits with the array's
# highest task exit code, or the merge's; SLURM cancels the merge when a task fails, so a failed
# campaign exits non-zero. Resubmitting the same command after a failure reruns only the missing
# shards. Extra sbatch options go in SBATCH_* environment variables (e.g. SBATCH_PARTITION).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
wait=0
if [[ "${1:-}" == --wait ]]; then
    wait=1
    shift
fi
if [[ $# -lt 3 ]]; then
    echo "usage: $0 [--wait] SCENARIO OUT N [monte-carlo options]" >&2
    exit 2
fi
scenario=$1 out=$2 n=$3
shift 3
mkdir -p "$out"
# absolute paths: the tasks run in their own working folder
scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
out=$(cd "$out" && pwd)
waitopt=()
[[ $wait == 1 ]] && waitopt=(--wait)
if [[ $wait == 1 ]]; then
    # the array first (its --wait returns the highest task exit code), then the merge
    set +e
    array=$(sbatch --parsable --wait --chdir="$out" --array=0-$((n - 1)) \
        "$HERE/monte-carlo.sbatch" "$scenario" "$out" "$n" "$@")
    code=$?
    set -e
    echo "array job $array"
    if [[ $code -ne 0 ]]; then
        echo "the array failed (highest task exit code $code): no merge; resubmit to rerun the missing shards" >&2
        exit "$code"
    fi
    merge=$(sbatch --parsable "${waitopt[@]}" --chdir="$out" --dependency="afterok:${array%%;*}" \
        "$HERE/merge.sbatch" "$out")
    echo "merge job $merge"
else
    array=$(sbatch --parsable --chdir="$out" --array=0-$((n - 1)) \
        "$HERE/monte-carlo.sbatch" "$scenario" "$out" "$n" "$@")
    merge=$(sbatch --parsable --chdir="$out" --dependency="afterok:${array%%;*}" \
        "$HERE/merge.sbatch" "$out")
    echo "array job $array"
    echo "merge job $merge"
fi
