"""Training a tree's learned leaves with btc's own PPO from Python: `btc.train` runs the `btc
train` command (the package links no libtorch; the command's `btc-train` helper does), with the
same flags, so policies, logs, checkpoints, fingerprints and their bytes are the command's. A world
written in Python trains too when the tree names its file (`world NAME in "FILE.py"`): the
command steps it in worker processes of this same Python."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence, Union

from .compiler import PathLike, Program


class TrainError(RuntimeError):
    """`btc train` failed: its error message, as the command printed it."""


@dataclass(frozen=True)
class Trained:
    """What a training wrote: the folder, the policies in it (`ACTION.CONFIG.btp`, and each
    restart's), and the command's summary table."""

    out: Path
    policies: List[Path]
    summary: str


def btc_command() -> str:
    """The `btc` command `train` runs: `$BTC_BIN`, else `btc` on the `PATH`."""
    found = os.environ.get("BTC_BIN") or shutil.which("btc")
    if not found:
        raise TrainError(
            "training needs the `btc` command (built with libtorch: `cargo build --release`, or "
            "`cargo install --path .` in btc's checkout); put it on the PATH or set BTC_BIN to it"
        )
    return found


def train(
    tree: Union[Program, PathLike],
    action: Union[None, str, Sequence[str]] = None,
    config: Optional[str] = None,
    out: Optional[PathLike] = None,
    timesteps: Optional[int] = None,
    seed: int = 0,
    restarts: Optional[int] = None,
    jobs: int = 1,
    fresh: bool = False,
) -> Trained:
    """Trains the learned actions of `tree` (a compiled program or a `.bts` path), as `btc train
    TREE` with the flags of the same names: `action` (one or several; default every learned
    action), `config` (a configuration, or every one), `out` (default: the tree's
    `policies/<name>` folder), `timesteps` (default: the learn block's), `seed`, `restarts`
    (default: the learn block's), `jobs` (lanes trained on at once: one per core at most) and
    `fresh` (start over rather than resume from checkpoints). The same arguments give the same
    policy bytes. Raises `TrainError` with the command's message when it fails."""
    path = tree.path if isinstance(tree, Program) else os.fspath(tree)
    if seed < 0:
        raise ValueError("`seed` must not be negative")
    if jobs < 1:
        raise ValueError("`jobs` must be at least 1")
    args = [btc_command(), "train", path, "--seed", str(seed), "--jobs", str(jobs)]
    actions = [action] if isinstance(action, str) else list(action or [])
    for a in actions:
        args += ["--action", a]
    if config is not None:
        args += ["--config", config]
    if out is not None:
        args += ["--out", os.fspath(out)]
    if timesteps is not None:
        args += ["--timesteps", str(timesteps)]
    if restarts is not None:
        args += ["--restarts", str(restarts)]
    if fresh:
        args.append("--fresh")
    env = dict(os.environ)
    # The command's workers for a Python world run in this Python, which has this package.
    env.setdefault("BTC_PYTHON", sys.executable)
    done = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    if done.returncode != 0:
        message = done.stderr.strip() or f"`btc train` ended with status {done.returncode}"
        raise TrainError(message)
    if done.stderr:
        sys.stderr.write(done.stderr)
    summary = done.stdout
    folder = _out_folder(summary, out)
    policies = sorted(p for p in folder.glob("*.btp") if not p.name.endswith(".checkpoint.btp"))
    return Trained(out=folder, policies=policies, summary=summary)


def _out_folder(summary: str, out: Optional[PathLike]) -> Path:
    """The folder the command wrote to: `out`, or the one its summary's last line names."""
    if out is not None:
        return Path(out)
    for line in reversed(summary.splitlines()):
        prefix = "policies, logs and plots in "
        if line.startswith(prefix):
            return Path(line[len(prefix):].strip())
    raise TrainError(f"`btc train` did not say where it wrote:\n{summary}")
