#!/usr/bin/env bash
# Evaluates each of chase_cow's shipped restarts on its own: scenario 2 (1,000 episodes, seed 0) with
# policies/minecraft/chase_cow.CONFIG.rN.btp in place of the kept policy, the shipped defeat_hostile
# policies beside it. Shows what each training run gives, and whether the run kept by training
# reward is the one that evaluates best.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-libtorch.sh
cargo build --release --quiet
btc=target/release/btc
src=policies/minecraft
for r in $(ls "$src"/chase_cow.standard.r*.csv | sed -E 's/.*\.r([0-9]+)\.csv$/\1/'); do
    dir=target/restarts/r$r
    mkdir -p "$dir"
    cp "$src"/defeat_hostile.*.btp "$dir"/
    for f in "$src"/chase_cow.*.r$r.btp; do
        config=$(basename "$f" .r$r.btp)
        cp "$f" "$dir/$config.btp"
    done
    echo "chase_cow restart $r:"
    "$btc" run trees/minecraft.bts --scenario 2 --config all --policies "$dir" --format md
done
