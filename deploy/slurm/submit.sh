#!/bin/bash
# Queues a sweep as a Slurm job array of SHARDS tasks, then its merge (_summary.json and the
# maps) once every task has succeeded:
#
#   deploy/slurm/submit.sh SPEC.toml OUT_DIR SHARDS
#
# If some tasks fail, resubmit just those (sbatch --array=3,17 ...); `walker sweep --merge
# OUT_DIR` names the shards still missing.
set -euo pipefail
spec=${1:?usage: submit.sh SPEC.toml OUT_DIR SHARDS}
out=${2:?usage: submit.sh SPEC.toml OUT_DIR SHARDS}
shards=${3:?usage: submit.sh SPEC.toml OUT_DIR SHARDS}
here=$(dirname "$0")
job=$(sbatch --parsable --array=0-$((shards - 1)) "$here/sweep.sbatch" "$spec" "$out")
sbatch --parsable --dependency=afterok:"$job" --job-name=walker-merge \
    --output=walker-merge-%j.out --wrap "${WALKER:-walker} sweep --merge $out"
echo "queued array $job ($shards shards) and its merge"
