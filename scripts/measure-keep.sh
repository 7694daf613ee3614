#!/usr/bin/env bash
# `keep = "reward"` against `keep = "eval"` on held-out episodes: minecraft's chase_cow in its
# nr_ee problem (scenario 2, the minecraft tree's settings), trained TIMESTEPS steps (default
# 200000) from each seed given (default 1 2 3) with evaluations every 20480 steps on 20 greedy
# episodes. The two configurations differ only in `keep`, so from one seed they train the same
# networks, update for update: what differs is which rollout's policy each keeps. Each kept policy
# is then run in the whole tree on 1,000 episodes of scenario 2 from seed 777 (a stream no
# evaluation during training draws from), sampled and greedy.
#
#     scripts/measure-keep.sh [SEED...]          (TIMESTEPS=... to change the run's length)
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=("${@:-1 2 3}")
read -r -a seeds <<< "${seeds[*]}"
steps=${TIMESTEPS:-200000}
bash scripts/fetch-libtorch.sh
cargo build --release --quiet --bins
btc=target/release/btc
work=target/measure-keep
mkdir -p "$work"
cp actions/minecraft.bts "$work/actions.bts"
cat > "$work/keep.bts" <<EOF
// scripts/measure-keep.sh: chase_cow's nr_ee, its kept policy chosen by reward or by evaluation.
world minecraft
use "actions.bts"
goal safe_from_fire, safe_from_hostiles, not_hungry
learn {
    action chase_cow { scenario = 2  max_steps = 2500  ppo { reward_scale = 0.001 } }
    m_acc = -1000  end_on_acc = true  timesteps = $steps
    eval_every = 20480  eval_episodes = 20  eval_decisions = "greedy"
    config reward { keep = "reward" }
    config eval   { keep = "eval" }
}
EOF
for s in "${seeds[@]}"; do
    out="$work/seed$s"
    "$btc" train "$work/keep.bts" --seed "$s" --jobs 1 --out "$out" > "$out.train.txt" 2>&1
    for config in reward eval; do
        kept=$(python3 - "$out/chase_cow.$config.btp" <<'PY'
import json, sys
data = open(sys.argv[1], "rb").read()
start = data.index(b"{")
meta, _ = json.JSONDecoder().raw_decode(data[start:].decode("latin-1"))
print(meta.get("timesteps"))
PY
)
        echo "seed $s, keep = \"$config\": kept the policy of step $kept"
    done
    "$btc" run "$work/keep.bts" --scenario 2 --episodes 1000 --seed 777 --config all \
        --policies "$out" --decisions both --format md
done
