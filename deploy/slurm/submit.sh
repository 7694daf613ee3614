#!/bin/bash
# Submits a btc training sweep to Slurm: an array of up to TASKS tasks (default: one per job of
# `btc train --plan`), then the merge, which runs when every task has succeeded and writes the kept
# policies, curves and summary into POLICIES.
#   TREE=trees/minecraft.bts OUT=/shared/sweep POLICIES=/shared/policies deploy/slurm/submit.sh --seed 0
# Further arguments go to every `btc train` (the same selection flags for plan, tasks and merge).
# STEP=k numbers the tasks 0, k, 2k, ... (`--array=0-MAX:k`); each still trains one shard.
# Run it from a folder on the shared filesystem: the tasks start there, resolve TREE from there and
# write their output (btc-sweep-ARRAY_TASK.out, btc-merge-JOB.out) there. `btc` and `btc-train`
# must be on PATH, and libtorch where btc-train finds it, on every node.
set -euo pipefail
: "${TREE:?TREE: the .bts file}" "${OUT:?OUT: the shared folder for the files of the jobs}" \
    "${POLICIES:?POLICIES: the folder for the merged policies}"
jobs=$(btc train "$TREE" --plan --out "$OUT" "$@" | wc -l)
tasks=${TASKS:-$jobs}
step=${STEP:-1}
[ "$tasks" -ge 1 ] && [ "$step" -ge 1 ] || { echo "TASKS and STEP must be at least 1" >&2; exit 2; }
[ "$tasks" -le "$jobs" ] || tasks=$jobs
here=$(dirname "$0")
# `--parsable` prints `ID` or `ID;CLUSTER`.
array=$(TREE="$TREE" OUT="$OUT" sbatch --parsable --export=ALL \
    --array="0-$(((tasks - 1) * step)):$step" "$here/sweep.sbatch" "$@")
array=${array%%;*}
# The merge's command line, each argument quoted for the shell that --wrap starts.
merge=$(printf '%q ' btc train "$TREE" "$@" --merge "$OUT" --out "$POLICIES")
# afterok: only when every task has succeeded; a task that fails for good cancels the merge rather
# than leaving it pending for ever.
after=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
    --job-name=btc-merge --output=btc-merge-%j.out --wrap "$merge")
after=${after%%;*}
echo "sweep of $jobs jobs: array $array ($tasks tasks, step $step), merge $after queued after it"
