#!/bin/bash
# One shard of a btc training sweep per task of a Slurm job array; submit.sh sizes the array and
# queues the merge after it. Every task writes only its own jobs' files into OUT, a folder on the
# cluster's shared filesystem; a task that is requeued (`scontrol requeue`, or by Slurm when its
# node fails) or run again skips its finished jobs and resumes a half-done one from its
# checkpoint, and its output file keeps every run's lines.
#SBATCH --job-name=btc-sweep
#SBATCH --cpus-per-task=1
#SBATCH --output=btc-sweep-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail
: "${TREE:?TREE: the .bts file}" "${OUT:?OUT: the shared folder for the files of the jobs}"
# --shard auto reads SLURM_ARRAY_TASK_ID, _MIN, _STEP and _COUNT.
exec btc train "$TREE" --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT" "$@"
