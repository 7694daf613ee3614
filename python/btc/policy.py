"""Trained `.btp` policies (from `btc train`) in Python, run by btc's own inference."""

from __future__ import annotations

import json
import os
from typing import Any, Dict

import numpy as np

from . import _native
from .compiler import PathLike


class Policy:
    """A `.btp` policy: `policy(obs)` (and `greedy(obs)`) is the most probable action,
    `probabilities(obs)` the distribution, `value(obs)` the critic's estimate. `meta` holds what
    it was trained for (action, config, spec fingerprint, world version, seed, timesteps)."""

    def __init__(self, path: PathLike):
        self._native = _native.Policy(os.fspath(path))
        self.meta: Dict[str, Any] = json.loads(self._native.meta_json())

    def greedy(self, obs) -> int:
        return self._native.greedy(np.asarray(obs, dtype=np.float32).tolist())

    __call__ = greedy

    def probabilities(self, obs) -> np.ndarray:
        return np.asarray(self._native.probabilities(np.asarray(obs, dtype=np.float32).tolist()), dtype=np.float32)

    def value(self, obs) -> float:
        return self._native.value(np.asarray(obs, dtype=np.float32).tolist())

    def __repr__(self) -> str:
        m = self.meta
        return f"<btc.Policy {m['action']}.{m['config']}: {m['timesteps']} steps from seed {m['seed']}>"
