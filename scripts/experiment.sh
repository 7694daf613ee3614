#!/usr/bin/env bash
# The paper's whole experiment, timed: train the policies of trees/minecraft.bts (2M steps each,
# seed 0; chase_cow's with the learn block's 3 restarts) into DIR (default target/experiment), then
# evaluate scenarios 1 and 2 with every configuration (1,000 episodes each) on them. Prints both
# tables and the wall time of each part. Further arguments go to `btc train`: `--restarts 1` gives
# the paper's 8 training runs.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/experiment}
shift || true
bash scripts/fetch-libtorch.sh
cargo build --release --quiet
btc=target/release/btc
t0=$(date +%s.%N)
"$btc" train trees/minecraft.bts --seed 0 --out "$out" "$@"
t1=$(date +%s.%N)
for n in 1 2; do
    "$btc" run trees/minecraft.bts --scenario "$n" --config all --policies "$out" --format md
done
t2=$(date +%s.%N)
awk -v a="$t0" -v b="$t1" -v c="$t2" 'BEGIN {
    printf "training %.1f s, evaluation %.1f s, whole experiment %.1f s (%.1f min)\n", b - a, c - b, c - a, (c - a) / 60
}'
