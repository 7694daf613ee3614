"""Gymnasium environments of one learned action with the rest of the tree running around it
(Definition 6 over btc's own runtime): `Env`, and `VecEnv`, N of them stepped in Rust in one call."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.vector.utils import batch_space

from . import _native
from .compiler import PathLike, Program, _program


def _scenario(scenario: Union[None, int, PathLike]) -> Optional[str]:
    if scenario is None:
        return None
    if isinstance(scenario, bool) or (isinstance(scenario, int) and scenario < 0):
        raise ValueError(f"not a scenario: {scenario!r}")
    return str(scenario) if isinstance(scenario, int) else os.fspath(scenario)


def _seed(seed: int) -> int:
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or not 0 <= seed < 2**64:
        raise ValueError(f"a seed is a whole number from 0 to 2**64 - 1, got {seed!r}")
    return int(seed)


def integer_actions(value: Any, count: int, n: Optional[int]) -> np.ndarray:
    """The one rule for actions, on every path that takes them (`Env.step`, `VecEnv.step`, the
    SB3 `VecEnv`, callable policies in `btc.run`): `count` integers (Python ints, NumPy integer
    scalars or arrays) in `0..n` (`n` None: the range is checked later, by the run). Anything else is a `ValueError` naming it: floats (even `2.0`:
    nothing is rounded or truncated), NaN, booleans, or the wrong number of actions."""
    a = np.asarray(value)
    if a.dtype.kind not in "iu" or a.size != count:
        what = "an integer action" if count == 1 else f"{count} integer actions"
        raise ValueError(f"{what} expected, got {value!r} ({a.dtype}, shape {a.shape}): actions are not rounded")
    flat = a.reshape(count)
    outside = (flat < 0) | (flat >= n) if n is not None else flat < 0
    if outside.any():
        space = f"Discrete({n}) (0..{n - 1})" if n is not None else "the action space"
        raise ValueError(f"action {flat[outside][0]} is not in {space}")
    return flat.astype(np.int64)


# The id `import btc` registers `Env` under (`gymnasium.make(ENV_ID, tree=..., ...)`).
ENV_ID = "btc/LearnedAction-v0"

# The frames a second a video of an episode plays at: `btc run --groot2`'s default tick rate.
RENDER_FPS = 10


def _observation_space(native) -> spaces.Box:
    """The observation's `Box`: the bounds the world declares (`observation_bounds`), or
    unbounded where it declares none."""
    bounds = native.obs_bounds
    if bounds is None:
        return spaces.Box(-np.inf, np.inf, (native.obs_len,), np.float32)
    low, high = bounds
    return spaces.Box(np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32)


def _spec(entry_point: str, **kwargs: Any) -> EnvSpec:
    """The spec `gymnasium.make` would give an environment made with these arguments (a
    `Program` stays one: the spec makes the same environment again, without a file)."""
    return EnvSpec(id=ENV_ID, entry_point=entry_point, vector_entry_point="btc.envs:VecEnv", kwargs=kwargs)


class _Buffers:
    """What the Rust side writes a step into."""

    def __init__(self, n: int, k: int):
        self.actions = np.zeros(n, dtype=np.int64)
        self.obs = np.zeros((n, k), dtype=np.float32)
        self.rewards = np.zeros(n, dtype=np.float32)
        self.shaping = np.zeros(n, dtype=np.float32)
        self.flags = np.zeros((n, 4), dtype=np.uint8)
        self.final_obs = np.zeros((n, k), dtype=np.float32)


class Env(gym.Env):
    """One learned action's training environment, as `btc train` trains it.

    `step(a)` applies primitive action `a` (`Discrete(n)`, the world's `primitive_actions`) and
    runs the rest of the tree, on its scripted skills, until the action runs again. The reward is
    Definition 6's (`m_p` when the postcondition holds, else `m_acc` when an ACC is false, else
    `m_t`) plus the world's own weighted terms and, while the rest of the tree repairs a violated
    ACC, that time's rewards. `terminated`: the postcondition holds, the world reached a terminal
    outcome, the episode ended while the rest of the tree ran, or (with `end_on_acc`) an ACC is
    violated; then the world is *not* reset: the next `reset()` goes on from where the tree takes
    it. `truncated`: the learn block's `max_steps`, or the scenario's step limit.
    `info`: `acc_violated` and `post` after the step, and `shaping`: the part of the reward the
    learn block's `shaping` added (`gamma * phi(s') - phi(s)`; 0.0 without it), so that the
    unshaped return is the sum of `reward - info["shaping"]`.

    `reset(seed=s)` starts the first world of seed `s`'s stream (the same observation every
    time); `reset()` goes on to the next episode (the next world of the stream if an episode was
    under way). The observation is the world's (float32), within the bounds the world declares
    (`Box(low, high)`; unbounded for a world that declares none). `render_mode="ansi"` renders
    the world as text, as `btc run --render` shows it; `"rgb_array"` as pixels (height x width x
    3, uint8) drawn from the shapes of btc's HTML replay, each frame of an episode the same size,
    so that `gymnasium.wrappers.RecordVideo` records it. `env.spec` is set however the
    environment is made (`gymnasium.make`, `btc.make_env`, `Env(...)`)."""

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": RENDER_FPS}

    def __init__(
        self,
        tree: Union[Program, PathLike],
        action: str,
        config: str,
        scenario: Union[None, int, PathLike] = None,
        seed: int = 0,
        render_mode: Optional[str] = None,
    ):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode {render_mode!r}: btc's worlds render as text (\"ansi\") or pixels (\"rgb_array\")"
            )
        self.render_mode = render_mode
        self.spec = _spec("btc.envs:Env", tree=tree, action=action, config=config, scenario=scenario,
                          seed=seed, render_mode=render_mode)
        self._extent = None
        self.program = _program(tree)
        self.action = action
        self.config = config
        self._native = _native.Envs(self.program._native, action, config, _scenario(scenario), [_seed(seed)])
        k, n = self._native.obs_len, self._native.n_actions
        self.observation_space = _observation_space(self._native)
        self.action_space = spaces.Discrete(n)
        self._b = _Buffers(1, k)
        # Gymnasium's order: `reset()` first, and again after an episode ends.
        self._needs_reset = True

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        seed = None if seed is None else _seed(seed)
        super().reset(seed=seed)
        self._native.reset_one(0, seed, self._b.obs[0])
        self._needs_reset = False
        self._extent = None
        return self._b.obs[0].copy(), {}

    def step(self, action):
        if self._needs_reset:
            raise gym.error.ResetNeeded(
                "call reset() before step(), and again after an episode terminated or was truncated"
            )
        b = self._b
        b.actions[0] = integer_actions(action, 1, self.action_space.n)[0]
        self._native.step(b.actions, b.obs, b.rewards, b.shaping, b.flags, b.final_obs)
        terminated, truncated, acc, post = (bool(x) for x in b.flags[0])
        self._needs_reset = terminated or truncated
        obs = b.final_obs[0] if terminated or truncated else b.obs[0]
        info = {"acc_violated": acc, "post": post, "shaping": float(b.shaping[0])}
        return obs.copy(), float(b.rewards[0]), terminated, truncated, info

    def render(self) -> Union[None, str, np.ndarray]:
        """With `render_mode="ansi"`: the world as text (after an end, the next episode's); with
        `"rgb_array"`: its picture, over the extent of the episode's first picture."""
        if self.render_mode == "ansi":
            return self._native.render(0)
        if self.render_mode == "rgb_array":
            h, w, pixels, self._extent = self._native.render_rgb(0, self._extent)
            return np.frombuffer(pixels, dtype=np.uint8).reshape(h, w, 3).copy()
        return None


class VecEnv(gym.vector.VectorEnv):
    """`num_envs` environments of one learned action, stepped in Rust in one call (no Python loop
    per environment), in Gymnasium's same-step autoreset mode: an environment whose episode ended
    returns its next episode's first observation, with the one the episode ended at in
    `infos["final_obs"]` (masked by `infos["_final_obs"]`). Environment `i` is `Env(...,
    seed=seed + i)`, step for step. `btc.sb3.VecEnv` wraps one for Stable-Baselines3."""

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}

    def __init__(
        self,
        tree: Union[Program, PathLike],
        action: str,
        config: str,
        num_envs: int,
        scenario: Union[None, int, PathLike] = None,
        seed: int = 0,
    ):
        if num_envs < 1:
            raise ValueError("`num_envs` must be at least 1")
        self.program = _program(tree)
        self.action = action
        self.config = config
        self.num_envs = num_envs
        seeds = [_seed(seed + i) for i in range(num_envs)]
        self._native = _native.Envs(self.program._native, action, config, _scenario(scenario), seeds)
        k, n = self._native.obs_len, self._native.n_actions
        self.single_observation_space = _observation_space(self._native)
        self.spec = _spec("btc.envs:Env", tree=tree, action=action, config=config, scenario=scenario, seed=seed)
        self.single_action_space = spaces.Discrete(n)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._b = _Buffers(num_envs, k)

    def reset(self, *, seed: Union[None, int, Sequence[Optional[int]]] = None, options=None):
        if seed is None:
            seeds: List[Optional[int]] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [_seed(seed + i) for i in range(self.num_envs)]
        else:
            seeds = [None if s is None else _seed(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(
                seeds[0] if seeds[0] is not None else None
            )
        for i, s in enumerate(seeds):
            self._native.reset_one(i, s, self._b.obs[i])
        return self._b.obs.copy(), {}

    def step_arrays(self, actions) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One step of every environment into this env's own buffers (no copies): observations,
        rewards, flags (terminated, truncated, acc_violated, post as uint8 columns) and final
        observations (where each step left its environment before any autoreset: the ended
        episode's last observation, else the same row as the observations). The arrays are
        overwritten by the next step."""
        return self._step_checked(integer_actions(actions, self.num_envs, self.single_action_space.n))

    def _step_checked(self, actions: np.ndarray):
        """`step_arrays` for actions `integer_actions` has checked already (the SB3 `VecEnv`
        checks them in `step_async`, where SB3 expects the error)."""
        b = self._b
        b.actions[:] = actions
        self._native.step(b.actions, b.obs, b.rewards, b.shaping, b.flags, b.final_obs)
        return b.obs, b.rewards, b.flags, b.final_obs, b.actions

    def step(self, actions):
        obs, rewards, flags, final_obs, _ = self.step_arrays(actions)
        terminated = flags[:, 0].astype(bool)
        truncated = flags[:, 1].astype(bool)
        ended = terminated | truncated
        infos: Dict[str, Any] = {
            "acc_violated": flags[:, 2].astype(bool),
            "post": flags[:, 3].astype(bool),
            "shaping": self._b.shaping.copy(),
        }
        if ended.any():
            finals = np.empty(self.num_envs, dtype=object)
            for i in np.flatnonzero(ended):
                finals[i] = final_obs[i].copy()
            infos["final_obs"] = finals
            infos["_final_obs"] = ended
        return obs.copy(), rewards.copy(), terminated, truncated, infos


def make_env(
    tree: Union[Program, PathLike],
    action: str,
    config: str,
    scenario: Union[None, int, PathLike] = None,
    seed: int = 0,
    render_mode: Optional[str] = None,
) -> Env:
    """The training environment of learned action `action` in configuration `config`, in
    `scenario` (default: the learn block's `scenario = N`, or each world drawn from its list
    `scenario = [N, M]`), its worlds drawn from `seed`."""
    return Env(tree, action, config, scenario=scenario, seed=seed, render_mode=render_mode)


def make_vec_env(
    tree: Union[Program, PathLike],
    action: str,
    config: str,
    num_envs: int,
    scenario: Union[None, int, PathLike] = None,
    seed: int = 0,
) -> VecEnv:
    """`num_envs` environments as `make_env` makes them, environment `i` from `seed + i`."""
    return VecEnv(tree, action, config, num_envs, scenario=scenario, seed=seed)
