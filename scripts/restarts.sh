#!/usr/bin/env bash
# Evaluates each shipped restart of one learned action on its own: `scripts/restarts.sh [ACTION
# [SCENARIO]]` (default: chase_cow in scenario 2; defeat_hostile's is scenario 1) runs SCENARIO
# (1,000 episodes, seed 0) with policies/minecraft/ACTION.CONFIG.rN.btp in place of the kept policy
# and the other action's kept policies beside it. Shows what each training run gives, and whether
# the run kept by training reward is the one that evaluates best.
set -euo pipefail
cd "$(dirname "$0")/.."
action=${1:-chase_cow}
scenario=${2:-2}
bash scripts/fetch-libtorch.sh
cargo build --release --quiet
btc=target/release/btc
src=policies/minecraft
for r in $(ls "$src/$action".standard.r*.csv | sed -E 's/.*\.r([0-9]+)\.csv$/\1/'); do
    dir=target/restarts/$action.r$r
    rm -rf "$dir"
    mkdir -p "$dir"
    # The kept policies (ACTION.CONFIG.btp, not the .rN ones), then this run's in place of ACTION's.
    for f in "$src"/*.btp; do
        case "$f" in *.r[0-9]*.btp) ;; *) cp "$f" "$dir"/ ;; esac
    done
    for f in "$src/$action".*.r$r.btp; do
        config=$(basename "$f" .r$r.btp)
        cp "$f" "$dir/$config.btp"
    done
    echo "$action restart $r:"
    "$btc" run trees/minecraft.bts --scenario "$scenario" --config all --policies "$dir" --format md
done
