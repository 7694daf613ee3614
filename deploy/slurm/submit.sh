#!/bin/bash
# Submits a btc training sweep to Slurm: an array of up to TASKS tasks (default: one per job of
# `btc train --plan`), then the merge, which runs when every task has succeeded and writes the kept
# policies, curves and summary into POLICIES.
#   TREE=trees/minecraft.bts OUT=/shared/sweep POLICIES=/shared/policies deploy/slurm/submit.sh --seed 0
# Further arguments go to every `btc train` (the same selection flags for plan, tasks and merge).
set -euo pipefail
: "${TREE:?}" "${OUT:?}" "${POLICIES:?}"
jobs=$(btc train "$TREE" --plan --out "$OUT" "$@" | wc -l)
tasks=${TASKS:-$jobs}
[ "$tasks" -le "$jobs" ] || tasks=$jobs
here=$(dirname "$0")
array=$(TREE="$TREE" OUT="$OUT" sbatch --parsable --export=ALL --array="0-$((tasks - 1))" \
    "$here/sweep.sbatch" "$@")
sbatch --parsable --dependency="afterok:$array" --job-name=btc-merge --output=btc-merge-%j.out \
    --wrap "btc train '$TREE' $* --merge '$OUT' --out '$POLICIES'"
echo "sweep of $jobs jobs: array $array ($tasks tasks), merge queued after it"
