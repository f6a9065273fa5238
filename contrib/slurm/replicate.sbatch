#!/bin/bash
# One shard of a manifest per Slurm array task (README, "Many machines"):
#
#   sbatch --array=0-19 contrib/slurm/replicate.sbatch experiments/paper/sparse_mountain_car.toml 20 results
#
# Arguments: MANIFEST SHARDS [RESULTS]. SHARDS is the array's size, given explicitly: a resubmitted
# single index (`sbatch --array=7 ... 20`) must still run shard 7 of 20, and SLURM_ARRAY_TASK_COUNT
# would be 1 there. RESULTS (default `results`) is the results root; on a shared filesystem every
# task writes its own trials of one tree (disjoint files); `{task}` in it is replaced by the task's
# index, for trees kept per machine and combined later with `mcts-cem merge OUT DIR... --manifest M`.
# A task cancelled or killed keeps its finished episodes: resubmit its index and it resumes.
# MCTS_CEM_BIN overrides the binary (default target/release/mcts-cem, built by `make build`).
#SBATCH --job-name=mcts-cem
#SBATCH --cpus-per-task=2
set -euo pipefail
manifest=${1:?usage: replicate.sbatch MANIFEST SHARDS [RESULTS]}
shards=${2:?usage: replicate.sbatch MANIFEST SHARDS [RESULTS]}
results=${3:-results}
task=${SLURM_ARRAY_TASK_ID:?run as a Slurm array task (sbatch --array=...)}
results=${results//\{task\}/$task}
exec "${MCTS_CEM_BIN:-target/release/mcts-cem}" run "$manifest" --shard "$task/$shards" \
  --threads "${SLURM_CPUS_PER_TASK:-2}" --results "$results"
