#!/usr/bin/env bash
# `btc run --groot2` checked by real clients of the Groot2 protocol (scripts/groot2_check.py):
# btview's Groot2 client polls the live run, BehaviorTree.CPP's own Groot2Publisher (behaviortreepy)
# serves the exported tree ticked along the same trace, and every sampled tick's status buffer must
# be the same bytes; garbage and dropped clients meanwhile. The minecraft tree scripted and trained,
# the warehouse, the hand-written patrol tree (memory nodes, decorators), and 6 random tables
# (shared subtrees); twice with a client that connects late. About four minutes.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/python-env.sh
cargo build --quiet --examples --bins
btc=target/debug/btc
py=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
port=${BTC_GROOT2_TEST_PORT:-21667}
"$py" scripts/groot2_check.py "$btc" trees/minecraft.bts 1 scripted 2 "$port"
"$py" scripts/groot2_check.py "$btc" trees/minecraft.bts 2 nr_ee 2 "$port"
"$py" scripts/groot2_check.py "$btc" trees/warehouse.bts 1 scripted 1 "$port"
"$py" scripts/groot2_check.py "$btc" trees/patrol.bts 2 scripted 2 "$port"
# Unpaced: the configuration's episodes in parallel, whichever starts while none is shown shown.
"$py" scripts/groot2_check.py "$btc" trees/minecraft.bts 2 scripted 1000 "$port" 0
# A client that connects mid-episode is shown what BT.CPP's publisher would show then.
"$py" scripts/groot2_check.py "$btc" trees/minecraft.bts 1 scripted 2 "$port" 40 - late
"$py" scripts/groot2_check.py "$btc" trees/patrol.bts 2 scripted 2 "$port" 40 - late
target/debug/examples/random_tables "$work/random" 6 500
for f in "$work"/random/*.bts; do
    "$py" scripts/groot2_check.py "$btc" "$f" 2 scripted 1 "$port" 100 300
done
