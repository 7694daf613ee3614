#!/usr/bin/env bash
# Wall-clock cost of 20,000 scripted ticks on each of the largest legal arenas in benches/arenas/
# (and on the shipped scenarios), one thread: `scripts/bench-arenas.sh [TICKS]`.
set -euo pipefail
cd "$(dirname "$0")/.."
ticks=${1:-20000}
cargo build --release --quiet --example arena_ticks
for f in benches/arenas/*.ron scenarios/[0-9]*.ron scenarios/warehouse/[0-9]*.ron; do
    case $f in
        *warehouse*) tree=trees/warehouse.bts ;;
        *) tree=trees/minecraft.bts ;;
    esac
    target/release/examples/arena_ticks "$tree" "$f" "$ticks"
done
