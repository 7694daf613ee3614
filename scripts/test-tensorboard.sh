#!/usr/bin/env bash
# `btc train --tensorboard DIR` read back by the tensorboard package's own reader
# (scripts/tensorboard_check.py): the warehouse's drive (shaped: the unshaped reward too), three
# restarts, the minecraft chase (plain), and a chase evaluated every 4096 steps (the `eval/` tags
# on the evaluated rows alone), 12 rollouts a run so that each run has two event files; then the same sweep as --plan, one --job at a time and --merge
# must give the same event files, byte for byte. About a minute.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-libtorch.sh
bash scripts/python-env.sh
cargo build --quiet --bins
btc=target/debug/btc
py=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

ware=(trees/warehouse.bts --action drive_to_zone --config nr_ee --restarts 3
      --timesteps 24576 --seed 5)
"$btc" train "${ware[@]}" --out "$work/ware" --tensorboard "$work/tb-ware" >/dev/null
"$py" scripts/tensorboard_check.py "$work/tb-ware" "$work/ware"
"$btc" train trees/minecraft.bts --action chase_cow --config nr_ee --timesteps 24576 --seed 5 \
    --out "$work/mine" --tensorboard "$work/tb-mine" >/dev/null
"$py" scripts/tensorboard_check.py "$work/tb-mine" "$work/mine"
cat > "$work/evaluated.bts" <<'EOF'
world minecraft
condition close = dist(cow) <= 2
condition fed = hunger < 10
action chase { post: close  run: approach(cow) }
action eat   { pre: close  post: fed  run: eat() }
goal fed
learn {
    action chase { scenario = 2  keep = "eval"  eval_every = 4096  eval_episodes = 3 }
}
EOF
"$btc" train "$work/evaluated.bts" --timesteps 24576 --seed 5 \
    --out "$work/eval" --tensorboard "$work/tb-eval" >/dev/null
"$py" scripts/tensorboard_check.py "$work/tb-eval" "$work/eval"

# A sweep taken apart: each job writes its own runs' event files, the merge all of them.
jobs=$("$btc" train "${ware[@]}" --plan --out "$work/jobs" --tensorboard "$work/tb-jobs" | wc -l)
for k in $(seq 0 $((jobs - 1))); do
    "$btc" train "${ware[@]}" --job "$k" --out "$work/job$k" --tensorboard "$work/tb-jobs" >/dev/null
done
diff -r "$work/tb-ware" "$work/tb-jobs"
"$btc" train "${ware[@]}" --merge "$work"/job* --out "$work/merged" --tensorboard "$work/tb-merged" >/dev/null
diff -r "$work/tb-ware" "$work/tb-merged"
echo "tensorboard: $jobs jobs trained apart and merged wrote the one sweep's event files, byte for byte"
