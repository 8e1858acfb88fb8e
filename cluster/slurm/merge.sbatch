#!/usr/bin/env bash
# The merge of a Monte Carlo campaign: submit it with --dependency=afterok:<array job id>.
#
#   sbatch --dependency=afterok:JOBID cluster/slurm/merge.sbatch OUT
#
# Checks that the shard files in OUT are one campaign covering every run exactly once, then writes the
# same CSV, JSON and PNG into OUT as a single `tether-deploy monte-carlo` run would.
#SBATCH --job-name=tether-mc-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=tether-mc-merge-%j.out
set -euo pipefail
if [[ $# -ne 1 ]]; then
    echo "usage: sbatch --dependency=afterok:JOBID $0 OUT" >&2
    exit 2
fi
exec "${TETHER_DEPLOY:-tether-deploy}" merge "$1" --out "$1"
