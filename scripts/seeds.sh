#!/usr/bin/env bash
# Seed-to-seed variation of scenario 2: trains chase_cow's four configurations with each seed given
# (default 1 2) into target/seeds/SEED, two seeds at a time (one lane each), with the shipped
# defeat_hostile policies beside them, then evaluates scenario 2 (1,000 episodes, seed 0) on each.
# One run per seed (`--restarts 1`): this shows what a single training run gives.
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=("${@:-1 2}")
read -r -a seeds <<< "${seeds[*]}"
bash scripts/fetch-libtorch.sh
cargo build --release --quiet
btc=target/release/btc
train() {
    local dir=target/seeds/$1
    mkdir -p "$dir"
    cp policies/minecraft/defeat_hostile.*.btp "$dir"/
    rm -f "$dir"/defeat_hostile.*.checkpoint.btp
    "$btc" train trees/minecraft.bts --action chase_cow --seed "$1" --restarts 1 --jobs 1 --out "$dir" > "$dir/train.txt" 2>&1
}
for ((i = 0; i < ${#seeds[@]}; i += 2)); do
    pids=()
    train "${seeds[i]}" & pids+=($!)
    if ((i + 1 < ${#seeds[@]})); then train "${seeds[i + 1]}" & pids+=($!); fi
    for p in "${pids[@]}"; do wait "$p"; done
done
for s in "${seeds[@]}"; do
    echo "chase_cow trained with seed $s:"
    "$btc" run trees/minecraft.bts --scenario 2 --config all --policies "target/seeds/$s" --format md
done
