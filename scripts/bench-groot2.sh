#!/usr/bin/env bash
# What `--groot2` costs a run at full speed (`--tick-rate 0`) with no client connected: the same
# 5,000 scripted minecraft episodes with and without it, on one thread (RAYON_NUM_THREADS=1, so
# that both run their episodes one after another) and on every core (where the served
# configuration's episodes run one after another, the others in parallel). Release build.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin btc
btc=target/release/btc
run="$btc run trees/minecraft.bts --scenario 1 --config scripted --episodes 5000 --format json"
for threads in 1 ""; do
    echo "RAYON_NUM_THREADS=${threads:-(all cores)}"
    RAYON_NUM_THREADS=$threads hyperfine --warmup 1 --runs 10 -N \
        "$run" "$run --groot2=23667 --tick-rate 0"
done
