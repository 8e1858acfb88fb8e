#!/usr/bin/env bash
# One shard of a Monte Carlo campaign, as a task of a SLURM job array.
#
#   sbatch --array=0-$((N-1)) cluster/slurm/monte-carlo.sbatch SCENARIO OUT N [monte-carlo options]
#
# Task K runs `tether-deploy monte-carlo SCENARIO --shard K/N --out OUT`: the runs
# [K runs/N, (K+1) runs/N) of the scenario's [monte_carlo] section, each drawn from its own random
# stream, written as OUT/<name>_monte_carlo.shard-K-of-N.jsonl. A shard already complete in OUT (same
# campaign) is skipped, so resubmitting the same array after a failure reruns only what is missing.
# Set TETHER_DEPLOY to the binary if it is not on PATH. Rayon uses the task's CPUs.
#SBATCH --job-name=tether-mc
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=tether-mc-%A_%a.out
set -euo pipefail
if [[ $# -lt 3 || -z "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    echo "usage: sbatch --array=0-\$((N-1)) $0 SCENARIO OUT N [monte-carlo options]" >&2
    exit 2
fi
scenario=$1 out=$2 n=$3
shift 3
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
exec "${TETHER_DEPLOY:-tether-deploy}" monte-carlo "$scenario" --shard "$SLURM_ARRAY_TASK_ID/$n" --out "$out" "$@"
