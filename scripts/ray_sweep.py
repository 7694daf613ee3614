#!/usr/bin/env python3
"""A `btc train` sweep on a Ray cluster: one Ray task per job of `btc train --plan`.

Each task runs `btc train TREE --job K` in a temporary folder on whichever node it lands, and
returns the job's files (policy, log, checkpoint) through Ray's object store, so no shared
filesystem is needed; the tree, its imports and scenarios travel to the nodes as the task's
`working_dir` (the project folder of the tree, without build outputs). A task whose worker dies is
retried (`--max-retries`); the job then starts over on its node and, being deterministic, ends in
the same bytes. The driver writes each job's files under `--parts` and merges them into `--out`
with `btc train --merge`, which keeps the best restarts as one machine would.

    python scripts/ray_sweep.py trees/minecraft.bts --out policies/minecraft -- --timesteps 100000

Arguments after `--` (flags for `btc train`) go to every `btc train` (plan, jobs and merge alike): `--seed`, `--timesteps`,
`--action`, `--config`, `--restarts`. `--address` names the cluster (default: a local one, or the
one `ray start` runs here). Every node needs `btc` and `btc-train` at `--btc` (or on PATH), with
libtorch where `btc-train` finds it (its rpath, or LIBTORCH).
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import ray


def die_with_parent():
    """In the child, before exec: the kernel kills `btc` when the Ray worker that started it dies,
    so that a killed worker leaves no orphan training behind."""
    import ctypes

    PR_SET_PDEATHSIG = 1
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


@ray.remote(num_cpus=1)
def run_job(btc, tree, args, job):
    """Trains job `job` of the sweep in a temporary folder; returns {file name: bytes}."""
    attempts = os.environ.get("BTC_RAY_ATTEMPTS")
    if attempts:  # for tests on one machine: a line per try of a job, with the worker's pid
        with open(attempts, "a") as f:
            f.write(f"{job} {os.getpid()}\n")
    with tempfile.TemporaryDirectory(prefix=f"btc-job{job}-") as out:
        cmd = [btc, "train", tree, "--job", str(job), "--jobs", "1", "--out", out, *args]
        done = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=die_with_parent)
        if done.returncode != 0:
            raise RuntimeError(f"`{' '.join(cmd)}` failed ({done.returncode}):\n{done.stderr}")
        return {
            name: Path(out, name).read_bytes()
            for name in sorted(os.listdir(out))
            if not name.endswith(".lock")
        }


def project_root(tree):
    """The folder a tree's `use` lines and scenarios are found from: the one above `trees/`."""
    return tree.resolve().parent.parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tree", type=Path)
    ap.add_argument("--out", type=Path, required=True, help="where the merged policies go")
    ap.add_argument("--parts", type=Path, help="where each job's files go (default: OUT.parts)")
    ap.add_argument("--address", help="the Ray cluster (default: local, or `ray start`'s)")
    ap.add_argument("--btc", default=shutil.which("btc") or "target/release/btc")
    ap.add_argument("--max-retries", type=int, default=3, help="tries of a job whose worker died")
    argv = sys.argv[1:]
    cut = argv.index("--") if "--" in argv else len(argv)
    a = ap.parse_args(argv[:cut])
    a.btc_args = argv[cut + 1:]
    btc = str(Path(a.btc).resolve()) if os.sep in a.btc else a.btc
    root = project_root(a.tree)
    tree = str(a.tree.resolve().relative_to(root))
    parts = a.parts or a.out.with_name(a.out.name + ".parts")

    plan = subprocess.run(
        [btc, "train", str(a.tree), "--plan", *a.btc_args],
        check=True, capture_output=True, text=True,
    ).stdout
    jobs = [json.loads(line) for line in plan.splitlines()]
    print(f"{len(jobs)} jobs", flush=True)

    env = {k: os.environ[k] for k in ["BTC_RAY_ATTEMPTS", "LIBTORCH"] if k in os.environ}
    ray.init(
        address=a.address,
        runtime_env={
            "working_dir": str(root),
            "excludes": ["target", "libtorch", ".venv", ".git", "policies", "fuzz"],
            "env_vars": env,
        },
    )
    task = run_job.options(max_retries=a.max_retries, retry_exceptions=False)
    pending = {task.remote(btc, tree, a.btc_args, j["job"]): j for j in jobs}
    folders = []
    start = time.time()
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        j = pending.pop(ready[0])
        files = ray.get(ready[0])
        folder = parts / f"job{j['job']}"
        folder.mkdir(parents=True, exist_ok=True)
        for name, data in files.items():
            tmp = Path(folder, name + ".part")
            tmp.write_bytes(data)
            tmp.replace(Path(folder, name))
        folders.append(folder)
        print(f"job {j['job']} ({j['action']}/{j['config']} r{j['restart']}) done: "
              f"{len(files)} files, {time.time() - start:.1f} s", flush=True)
    ray.shutdown()
    merge = [btc, "train", str(a.tree), *a.btc_args, "--out", str(a.out), "--merge", *map(str, folders)]
    sys.exit(subprocess.run(merge).returncode)


if __name__ == "__main__":
    main()
