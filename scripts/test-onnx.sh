#!/usr/bin/env bash
# Every shipped minecraft policy exported with `btc export-policy` (actor and critic) and run by
# onnxruntime on 1,000 observations recorded from real episodes: the same logits and values as
# btc's own inference within 1e-5, and the same most probable action everywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/python-env.sh
cargo build --quiet --examples --bins
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
n=0
for p in policies/minecraft/*.btp; do
    case $p in *.r[0-9].btp) continue ;; esac
    s=$(basename "$p" .btp)
    target/debug/btc export-policy "$p" -o "$work/$s.actor.onnx" --critic "$work/$s.critic.onnx"
    target/debug/examples/policy_observations trees/minecraft.bts "$p" 1000 "$n" >"$work/$s.jsonl"
    .venv/bin/python scripts/onnx_check.py "$work/$s.actor.onnx" "$work/$s.critic.onnx" "$work/$s.jsonl"
    n=$((n + 1))
done
echo "onnx: $n policies exported and checked with onnxruntime"
