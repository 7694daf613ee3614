#!/usr/bin/env python3
"""Crafter's score for a btc tree, as the Crafter paper's analysis computes it, beside the
`crafter` package's published scoreboards (docs/crafter.md).

Each batch is `btc run TREE --scenario N --episodes E --seed S --format json` with its own seed;
its per-achievement success rates s_i (% of episodes in which achievement i was unlocked at
least once: the world's `share` figures) give the batch's score S = exp(mean_i ln(1 + s_i)) - 1
over the 22 achievements. The score is reported as the mean over the batches with its 95%
Student's t interval, and the success rates over all episodes with Wilson intervals (btc's own,
from one run of every episode).

    BTC_PYTHON=.venv/bin/python python3 scripts/crafter-score.py trees/crafter_random.bts \\
        --config scripted --batches 5 --episodes 40 [--btc target/release/btc] [--json out.json]
"""
import argparse
import json
import math
import os
import subprocess
import sys

# The `crafter` package's README (1.8.3), its two scoreboards: score in %.
PUBLISHED = [
    ("Human experts", "external knowledge", 50.5),
    ("SPRING", "external knowledge", 27.3),
    ("Achievement Distillation", "external knowledge", 21.8),
    ("Curious Replay", "reinforcement learning", 19.4),
    ("DreamerV3", "reinforcement learning", 14.5),
    ("DreamerV2", "reinforcement learning", 10.0),
    ("PPO", "reinforcement learning", 4.6),
    ("Random", "reinforcement learning", 1.6),
]

T975 = [12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281, 2.2010,
        2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860]


def score(rates):
    """Crafter's score of success rates in percent: the geometric mean of 1 + s_i, less 1."""
    return math.exp(sum(math.log(1 + s) for s in rates) / len(rates)) - 1


def achievements(row):
    return {f["name"]: f["value"] for f in row["figures"] if f["kind"] == "share"}


def run(exe, tree, config, scenario, episodes, seed, policies):
    args = [exe, "run", tree, "--scenario", str(scenario), "--episodes", str(episodes),
            "--seed", str(seed), "--config", config, "--format", "json"]
    if policies:
        args += ["--policies", policies]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"btc run failed:\n{done.stderr}")
    (row,) = json.loads(done.stdout)["rows"]
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tree")
    ap.add_argument("--config", default="scripted")
    ap.add_argument("--scenario", default="1")
    ap.add_argument("--batches", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=40, help="episodes per batch")
    ap.add_argument("--seed", type=int, default=0, help="batch k runs with seed SEED + k")
    ap.add_argument("--policies")
    ap.add_argument("--btc", default=os.environ.get("BTC_BIN", "target/release/btc"))
    ap.add_argument("--json", help="also write the figures here, as JSON")
    ap.add_argument("--category", default="external knowledge", help="the scoreboard this agent belongs on")
    a = ap.parse_args()
    if a.batches < 1 or a.episodes < 1:
        sys.exit("--batches and --episodes must be at least 1")
    rows = [run(a.btc, a.tree, a.config, a.scenario, a.episodes, a.seed + k, a.policies) for k in range(a.batches)]
    scores = [score(list(achievements(r).values())) for r in rows]
    n = len(scores)
    mean = sum(scores) / n
    ci = None
    if n >= 2:
        sd = math.sqrt(sum((s - mean) ** 2 for s in scores) / (n - 1))
        half = T975[min(n - 1, len(T975)) - 1] * sd / math.sqrt(n)
        ci = [max(0.0, mean - half), mean + half]
    # Every episode together: the success rates of all batches, weighted by their episodes.
    names = list(achievements(rows[0]))
    rates = {k: sum(achievements(r)[k] for r in rows) / n for k in names}
    figures = {f["name"]: [] for f in rows[0]["figures"] if f["kind"] == "mean"}
    for r in rows:
        for f in r["figures"]:
            if f["kind"] == "mean":
                figures[f["name"]].append(f["value"])
    out = {
        "tree": a.tree,
        "config": a.config,
        "scenario": a.scenario,
        "batches": n,
        "episodes_per_batch": a.episodes,
        "seeds": [a.seed + k for k in range(n)],
        "score_pct": round(mean, 3),
        "score_pct_ci95": None if ci is None else [round(x, 3) for x in ci],
        "batch_scores_pct": [round(s, 3) for s in scores],
        "success_rates_pct": {k: round(v, 3) for k, v in rates.items()},
        "deaths_pct": round(sum(r["death_pct"] for r in rows) / n, 3),
        "means": {k: round(sum(v) / n, 3) for k, v in figures.items()},
    }
    shown = f"{mean:.2f}%" + ("" if ci is None else f" (95% CI {ci[0]:.2f}-{ci[1]:.2f}, over {n} batches)")
    print(f"{a.tree}, config {a.config}, scenario {a.scenario}: {n} x {a.episodes} episodes")
    print(f"Crafter score: {shown}")
    print(f"deaths {out['deaths_pct']:.1f}%, " + ", ".join(f"{k} {v:.1f}" for k, v in out["means"].items()))
    print("\n| Achievement | success rate (% episodes) |\n|---|---:|")
    for k, v in sorted(rates.items(), key=lambda kv: -kv[1]):
        print(f"| {k} | {v:.1f}% |")
    print("\n| Agent | category | Crafter score |\n|---|---|---:|")
    for name, kind, s in PUBLISHED:
        print(f"| {name} (published) | {kind} | {s:.1f}% |")
    print(f"| {os.path.basename(a.tree)}, `{a.config}` (measured here) | {a.category} | {shown} |")
    if a.json:
        with open(a.json + ".tmp", "w") as f:
            json.dump(out, f, indent=1)
        os.replace(a.json + ".tmp", a.json)


if __name__ == "__main__":
    main()
