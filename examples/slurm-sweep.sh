#!/usr/bin/env bash
# A sweep as a SLURM job array: task K of N runs the K-th deterministic slice of the trials
# (`--shard K/N`) into its own directory; a follow-up job merges the slices into exactly
# the files one run on one machine writes (byte-identical rounds.csv, summary.csv,
# claims.md, and the figures).
#
#   sbatch examples/slurm-sweep.sh                       # 8 shards of the gap sweep
#   sbatch --array=1-16 --export=ALL,SHARDS=16 examples/slurm-sweep.sh
#   # when every task has finished (or chain it: sbatch --dependency=afterok:<jobid> …):
#   tomteach sim merge results/gap-shard-* --out results/gap
#
# Settings come from the environment so that one script serves every sweep:
#   EXPERIMENT (default gap), SHARDS (must equal the array's size, default 8),
#   OUT (prefix of the shard directories, default results/$EXPERIMENT-shard),
#   TOMTEACH (the binary, default tomteach on PATH), SIM_ARGS (further `sim` flags,
#   e.g. "--trials 200 --dims 10,20,40,80,160"). Every shard must get the same flags.
# A task that is requeued or rerun resumes: `sim` skips the runs its directory already has.
#
#SBATCH --job-name=tomteach-sweep
#SBATCH --array=1-8
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=tomteach-sweep-%A_%a.log
set -euo pipefail

experiment=${EXPERIMENT:-gap}
shards=${SHARDS:-8}
out=${OUT:-results/$experiment-shard}
tomteach=${TOMTEACH:-tomteach}
task=${SLURM_ARRAY_TASK_ID:?run this script with sbatch --array=1-$shards}

# SIM_ARGS is split into words on purpose (several flags in one variable).
# shellcheck disable=SC2086
exec "$tomteach" sim "$experiment" ${SIM_ARGS:-} \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet \
  --shard "$task/$shards" --out "$out-$task"
