#!/usr/bin/env bash
# `btc analyze` against `btc run` on hand-written trees with a memory node of many children (a
# memory_sequence of N conditions, then `eat`), N = 20,000 / 80,000 / 160,000, 3 scripted
# episodes each: analyze replays every tick node by node, and should cost what the run costs,
# growing with N as the run does (it grew with N squared: docs/performance.md). Release build.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin btc
btc=$PWD/target/release/btc
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/trees"
cp -r actions "$work/"
for n in 20000 80000 160000; do
    python3 - "$n" > "$work/trees/m$n.bts" <<'PY'
import sys
n = int(sys.argv[1])
print('world minecraft\nuse "../actions/minecraft.bts"\ntree main {\n  memory_sequence {')
for i in range(n):
    print('    not_hungry' if i % 2 else '    safe_from_fire')
print('    eat\n  }\n}')
PY
done
cd "$work"
for n in 20000 80000 160000; do
    hyperfine --warmup 1 --runs 5 -N \
        "$btc run trees/m$n.bts --scenario 1 --episodes 3 --config scripted" \
        "$btc analyze trees/m$n.bts --scenario 1 --episodes 3 --config scripted"
done
