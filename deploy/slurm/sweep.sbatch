#!/bin/bash
# One shard of a btc training sweep per task of a Slurm job array; submit.sh sizes the array and
# queues the merge after it. Every task writes only its own jobs' files into OUT, a folder on the
# cluster's shared filesystem; a task that is requeued or run again skips its finished jobs and
# resumes a half-done one from its checkpoint.
#SBATCH --job-name=btc-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=btc-sweep-%A_%a.out
set -euo pipefail
: "${TREE:?TREE: the .bts file}" "${OUT:?OUT: the shared folder for the jobs' files}"
# --shard auto reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_MIN and SLURM_ARRAY_TASK_COUNT.
exec btc train "$TREE" --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT" "$@"
