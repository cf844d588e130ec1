#!/bin/bash
# One shard of a sweep per Slurm array task:
#
#   sbatch --array=0-63 deploy/slurm/sweep.sbatch SPEC.toml OUT_DIR
#
# or deploy/slurm/submit.sh, which also queues the merge. Run from any folder (the spec's
# `base` and gait paths resolve from the spec file's folder), on a file system that every
# node shares. A task's shard depends only on its index and the array's size: rerunning
# a failed task, or the whole array, rewrites nothing that is already finished.
#SBATCH --job-name=walker-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=512M
#SBATCH --time=02:00:00
#SBATCH --output=walker-sweep-%A_%a.out
set -euo pipefail
spec=${1:?usage: sbatch --array=0-N-1 sweep.sbatch SPEC.toml OUT_DIR}
out=${2:?usage: sbatch --array=0-N-1 sweep.sbatch SPEC.toml OUT_DIR}
: "${SLURM_ARRAY_TASK_ID:?submit as an array: sbatch --array=0-N-1}"
: "${SLURM_ARRAY_TASK_COUNT:?submit as an array: sbatch --array=0-N-1}"
# The runs of a shard go to the task's cores (rayon), not to every core of the node.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
exec "${WALKER:-walker}" sweep "$spec" --out "$out" \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
