#!/usr/bin/env bash
# The BehaviorTree.CPP export and the Groot2 replays checked against the real BT.CPP runtime
# (behaviortreepy; scripts/btlog_check.py for the replays): for the
# minecraft tree, 100 traced episodes of each scenario and each configuration (scripted and the
# four trained ones, on the shipped policies); for 20 random action tables (src/gen.rs: shared
# subtrees, chaining cycles cut), 100 traced episodes each; for the hand-written trees/patrol.bts,
# 100 episodes of each scenario. scripts/btcpp_conformance.py ticks BT.CPP along every trace and
# fails on the first tick where it does other than btc did. Then 60 random hand-written trees over
# every node kind (scripts/btcpp_mixed_conformance.py).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/python-env.sh
cargo build --quiet --examples --bins
btc=target/debug/btc
py=.venv/bin/python
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Names BT.CPP refuses as nodes are refused by the export.
"$py" scripts/btcpp_reserved.py "$btc"
"$btc" compile trees/minecraft.bts --emit btcpp -o "$work/minecraft.xml"
traces=()
for n in 1 2; do
    for c in scripted standard neg_reward end_episode nr_ee; do
        "$btc" run trees/minecraft.bts --scenario "$n" --config "$c" --episodes 100 --seed 1 \
            --trace "$work/minecraft-$n-$c.jsonl" >/dev/null
        traces+=("$work/minecraft-$n-$c.jsonl")
    done
done
"$py" scripts/btcpp_conformance.py "$work/minecraft.xml" "${traces[@]}"
# Groot2 replays: the first episode of each scenario and configuration.
for n in 1 2; do
    for c in scripted nr_ee; do
        "$btc" run trees/minecraft.bts --scenario "$n" --config "$c" --episodes 1 --seed 1 \
            --btlog "$work/minecraft-$n-$c.btlog" --trace "$work/one.jsonl" >/dev/null
        "$py" scripts/btlog_check.py "$work/minecraft-$n-$c.btlog" "$work/one.jsonl" "$work/minecraft.xml"
    done
done

target/debug/examples/random_tables "$work/random" 20 1000
shared=0 cycles=0
for f in "$work"/random/*.bts; do
    x=${f%.bts}.xml
    "$btc" compile "$f" --emit btcpp -o "$x" 2>"${f%.bts}.warnings"
    grep -q '<SubTree' "$x" && shared=$((shared + 1))
    grep -q 'W0071' "${f%.bts}.warnings" && cycles=$((cycles + 1))
    "$btc" run "$f" --scenario $(( 1 + $(stat -c %s "$f") % 2 )) --config scripted --episodes 100 --trace "${f%.bts}.jsonl" >/dev/null 2>&1
    "$py" scripts/btcpp_conformance.py "$x" "${f%.bts}.jsonl"
    "$btc" run "$f" --scenario 2 --config scripted --episodes 1 --btlog "${f%.bts}.btlog" --trace "$work/one.jsonl" >/dev/null 2>&1
    "$py" scripts/btlog_check.py "${f%.bts}.btlog" "$work/one.jsonl" "$x"
done
# A table with parameters (actions/minecraft-params.bts): its groundings exported with ports.
printf 'world minecraft\nuse "%s/actions/minecraft-params.bts"\ngoal far_from(fire), safe_from_hostiles, not_hungry\n' "$PWD" >"$work/params.bts"
"$btc" compile "$work/params.bts" --emit btcpp -o "$work/params.xml"
grep -q '<chase x="cow"/>' "$work/params.xml"
for n in 1 2; do
    "$btc" run "$work/params.bts" --scenario "$n" --config scripted --episodes 100 --seed 1 \
        --trace "$work/params-$n.jsonl" >/dev/null
done
"$py" scripts/btcpp_conformance.py "$work/params.xml" "$work/params-1.jsonl" "$work/params-2.jsonl"
# A hand-written tree with chained parts (memory_sequence, retry, timeout, achieve, subtrees), traced
# in the world: 100 episodes of each scenario, BT.CPP's nodes keeping their memory along each.
"$btc" compile trees/patrol.bts --emit btcpp -o "$work/patrol.xml"
for n in 1 2; do
    "$btc" run trees/patrol.bts --scenario "$n" --config scripted --episodes 100 --seed 1 \
        --trace "$work/patrol-$n.jsonl" >/dev/null
done
"$py" scripts/btcpp_conformance.py "$work/patrol.xml" "$work/patrol-1.jsonl" "$work/patrol-2.jsonl"
# Its Groot2 replays, memory and all.
for n in 1 2; do
    "$btc" run trees/patrol.bts --scenario "$n" --config scripted --episodes 1 --seed 1 \
        --btlog "$work/patrol-$n.btlog" --trace "$work/one.jsonl" >/dev/null
    "$py" scripts/btlog_check.py "$work/patrol-$n.btlog" "$work/one.jsonl" "$work/patrol.xml"
done
# Random hand-written trees over every node kind, every leaf's answers scripted (about 40 s: a tree
# with a Timeout is ticked on BT.CPP's clock).
target/debug/examples/mixed_traces "$work/mixed" 60 50
for f in "$work"/mixed/*.bts; do
    "$btc" compile "$f" --emit btcpp -o "${f%.bts}.xml" 2>/dev/null
done
"$py" scripts/btcpp_mixed_conformance.py "$work/mixed"

echo "btcpp conformance: the minecraft tree (2 scenarios x 5 configurations x 100 episodes) and 20 random tables ($shared with shared subtrees, $cycles with chaining cycles cut): BT.CPP ran what btc ran on every tick"
[ "$shared" -gt 0 ] && [ "$cycles" -gt 0 ] || { echo "FAIL: the random tables should include shared subtrees and cycles"; exit 1; }
