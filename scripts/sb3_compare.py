"""btc's PPO against Stable-Baselines3's on one problem (run by scripts/bench-sb3.sh): both
train `chase_cow` (`nr_ee`) for the same steps on one core, then btc evaluates both policies
(greedy / deterministic, `defeat_hostile` on its shipped policy) over the same episodes."""

import argparse
import json
import os
import pathlib
import platform
import subprocess
import time

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_checker import check_env

import btc
import btc.sb3

TREE, ACTION, CONFIG = "trees/minecraft.bts", "chase_cow", "nr_ee"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--btc", required=True)
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--out", type=pathlib.Path, required=True)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    tree = btc.compile(TREE)

    check_env(btc.make_env(tree, ACTION, CONFIG, seed=a.seed))
    print("SB3's check_env: passed")

    t = time.perf_counter()
    subprocess.run(
        [a.btc, "train", TREE, "--action", ACTION, "--config", CONFIG, "--restarts", "1", "--jobs", "1",
         "--seed", str(a.seed), "--timesteps", str(a.steps), "--out", str(a.out / "btc"), "--fresh"],
        check=True, stdout=subprocess.DEVNULL,
    )
    btc_s = time.perf_counter() - t

    env = btc.sb3.VecEnv(tree, ACTION, CONFIG, num_envs=1, seed=a.seed)
    model = PPO("MlpPolicy", env, seed=a.seed, device="cpu", verbose=0)
    t = time.perf_counter()
    model.learn(a.steps)
    sb3_s = time.perf_counter() - t
    model.save(a.out / "sb3_chase_cow_nr_ee")

    # Table 6 is scenario 2, where chase_cow runs (scenario 1's table measures the fighter).
    # Greedy: each policy's most probable action. Sampled: btc's policy as `btc run` samples it
    # (its own folder, with the shipped fighter beside it), SB3's with `predict(deterministic=False)`.
    ours = btc.Policy(a.out / "btc" / f"{ACTION}.{CONFIG}.btp")
    fighter = f"defeat_hostile.{CONFIG}.btp"
    (a.out / "btc" / fighter).write_bytes(pathlib.Path("policies/minecraft", fighter).read_bytes())
    run = dict(episodes=a.episodes, seed=a.seed, config=CONFIG)
    rows = {
        "btc PPO, greedy": btc.run(tree, 2, policies={ACTION: ours}, greedy=True, **run)[0],
        "SB3 PPO, greedy": btc.run(tree, 2, policies={ACTION: btc.sb3.policy(model)}, greedy=True, **run)[0],
        "btc PPO, sampled": btc.run(tree, 2, policies=a.out / "btc", **run)[0],
    }
    torch.manual_seed(a.seed)
    rows["SB3 PPO, sampled"] = btc.run(tree, 2, policies={ACTION: btc.sb3.policy(model, deterministic=False)}, **run)[0]
    report = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, torch {torch.__version__}",
        "steps": a.steps,
        "btc_seconds": round(btc_s, 1),
        "btc_steps_per_s": round(a.steps / btc_s),
        "sb3_seconds": round(sb3_s, 1),
        "sb3_steps_per_s": round(a.steps / sb3_s),
        "table6_rows": rows,
    }
    (a.out / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"{a.steps} steps of {ACTION} ({CONFIG}), one core each:")
    print(f"  btc train   {btc_s:8.1f} s  {a.steps / btc_s:10,.0f} steps/s")
    print(f"  SB3 PPO     {sb3_s:8.1f} s  {a.steps / sb3_s:10,.0f} steps/s  ({btc_s and sb3_s / btc_s:.1f}x btc's time)")
    print(f"Table 6 (scenario 2), evaluated by btc: {a.episodes} episodes, seed {a.seed}, defeat_hostile on its shipped policy:")
    print(f"  {'':18} {'viol. %':>8} {'viol. steps (SD)':>17} {'completion (SD)':>17} {'success':>8} {'deaths':>7}")
    for name, r in rows.items():
        sd = "-" if r["completion_steps_sd"] is None else f"{r['completion_steps_sd']:.1f}"
        comp = "-" if r["completion_steps_mean"] is None else f"{r['completion_steps_mean']:.1f} ({sd})"
        print(f"  {name:18} {r['violation_episodes_pct']:7.1f}% {r['violation_steps_mean']:8.1f} ({r['violation_steps_sd']:6.1f}) {comp:>17} {r['success_pct']:7.1f}% {r['death_pct']:6.1f}%")


if __name__ == "__main__":
    main()
