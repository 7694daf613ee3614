#!/usr/bin/env python3
"""btc's overhead over stepping Crafter alone (docs/crafter.md): steps per second of one process,
on the same random actions from the same seeds, of
  1. `crafter.Env` as its users step it (rendering the 64x64 pixels each step),
  2. the same environment without the pixels (the world's `_Env`: Crafter's step alone),
  3. btc's world object stepped directly (Crafter's step, and the sensors' search each step),
  4. `btc run trees/crafter_random.bts --jobs`-less, one worker: the whole path, a tick's request
     and reply through the worker's pipe included (measured over whole episodes, resets in).

    BTC_PYTHON=.venv/bin/python .venv/bin/python scripts/bench-crafter.py [--steps 3000]
"""
import argparse
import json
import os
import random
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "worlds", "crafter"))


def timed(step, steps, seed):
    rng = random.Random(seed)
    start = time.perf_counter()
    for _ in range(steps):
        if step(rng.randrange(17)):
            break
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--btc", default=os.environ.get("BTC_BIN", os.path.join(ROOT, "target", "release", "btc")))
    a = ap.parse_args()
    import crafter
    import crafter_world

    scenario = dict(name="bench", max_steps=a.steps, area=64, length=a.steps, sight=24)
    rows = []
    for name, make in [
        ("crafter.Env, with pixels", lambda s: crafter.Env(area=(64, 64), length=a.steps, seed=s)),
        ("crafter.Env, no pixels", lambda s: crafter_world._Env(area=(64, 64), length=a.steps, seed=s)),
    ]:
        total, n = 0.0, 0
        for seed in range(3):
            env = make(seed)
            env.reset()
            count = [0]

            def step(action, env=env, count=count):
                count[0] += 1
                return env.step(action)[2]

            total += timed(step, a.steps, seed)
            n += count[0]
        rows.append((name, n, n / total))
    total, n = 0.0, 0
    for seed in range(3):
        w = crafter_world.Crafter(scenario, seed)
        count = [0]

        def step(action, w=w, count=count):
            count[0] += 1
            w.step(action)
            w.sensors()
            return w.outcome() is not None

        total += timed(step, a.steps, seed)
        n += count[0]
    rows.append(("btc's world object (step + sensors)", n, n / total))
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    start = time.perf_counter()
    out = subprocess.run([a.btc, "run", os.path.join(ROOT, "trees", "crafter_random.bts"), "--scenario", "1", "--episodes", "20",
                          "--config", "scripted", "--format", "json"], capture_output=True, text=True, env=env, check=True)
    wall = time.perf_counter() - start
    (row,) = json.loads(out.stdout)["rows"]
    length = next(f["value"] for f in row["figures"] if f["name"] == "length")
    steps = length * 20
    rows.append(("btc run, one worker (20 whole episodes, resets in)", int(steps), steps / wall))
    print("| path | steps | steps/s |\n|---|---:|---:|")
    for name, n, rate in rows:
        print(f"| {name} | {n} | {rate:.0f} |")


if __name__ == "__main__":
    main()
