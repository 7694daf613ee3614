#!/usr/bin/env python3
"""The README's result table, from the shipped policies: for each learned configuration, each
figure's mean over its K training runs with the 95% Student's t interval of that mean and the
runs' range (`btc run --over-runs --restarts K --format json`); for `scripted`, which trains
nothing, the one evaluation with its interval over the episodes (`btc run --config scripted`).
Every column is the same 1,000 episodes (seed 0 unless `--seed`).

    python3 scripts/results-table.py [--btc target/release/btc] [--restarts 5] [--seed 0]
"""
import argparse
import json
import os
import subprocess
import sys

COLUMNS = [
    ("trees/minecraft.bts", 1, "minecraft, scenario 1 (Table 5)"),
    ("trees/minecraft.bts", 2, "minecraft, scenario 2 (Table 6)"),
    ("trees/warehouse.bts", 2, "warehouse, scenario 2"),
]


def btc(exe, *args):
    out = subprocess.run([exe, *map(str, args)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def interval(lo, hi):
    return f"({lo:.1f}-{hi:.1f})"


def learned_cell(c):
    """`mean% (lo-hi) [min-max] / mean (lo-hi) [min-max]` over the runs."""
    f = {s["figure"]: s for s in c["over_runs"]}
    v, t = f["violation_episodes_pct"], f["completion_steps_mean"]
    cell = f"{v['mean']:.1f}% {interval(*v['ci95'])} [{v['min']:.1f}-{v['max']:.1f}]"
    if t["runs"] == 0:
        return cell + " / never completes"
    done = f"{t['mean']:.1f} {interval(*t['ci95'])} [{t['min']:.1f}-{t['max']:.1f}]"
    if t["runs"] < len(c["runs"]):
        done += f" ({t['runs']} of {len(c['runs'])} runs complete)"
    return f"{cell} / {done}"


def scripted_cell(row):
    v = row["violation_episodes_pct"]
    cell = f"{v:.1f}% {interval(*row['violation_episodes_pct_ci95'])}"
    t = row["completion_steps_mean"]
    if t is None:
        return cell + " / never completes"
    return f"{cell} / {t:.1f} {interval(*row['completion_steps_mean_ci95'])}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--btc", default="target/release/btc")
    ap.add_argument("--restarts", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    if not os.access(a.btc, os.X_OK):
        sys.exit(f"no btc at {a.btc}: build it with `cargo build --release --bins` (scripts/run.sh does), or name one with --btc")
    cells = {}
    order = ["scripted"]
    for tree, scenario, _ in COLUMNS:
        base = ["run", tree, "--scenario", scenario, "--seed", a.seed]
        [row] = btc(a.btc, *base, "--config", "scripted", "--format", "json")["rows"]
        cells[("scripted", tree, scenario)] = scripted_cell(row)
        runs = btc(a.btc, *base, "--over-runs", "--restarts", a.restarts, "--format", "json")
        for c in runs["configs"]:
            if c["config"] not in order:
                order.append(c["config"])
            cells[(c["config"], tree, scenario)] = learned_cell(c)
    print("| configuration | " + " | ".join(title for _, _, title in COLUMNS) + " |")
    print("|---|" + "---:|" * len(COLUMNS))
    for config in order:
        row = [cells.get((config, tree, scenario), "-") for tree, scenario, _ in COLUMNS]
        print(f"| {config} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
