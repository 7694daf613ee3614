"""Stable-Baselines3 glue (needs `stable-baselines3`, which this package does not install):
`VecEnv`, btc's vector environment as SB3's `VecEnv`, and `policy`, an SB3 model as a
`btc.run` policy.

    from stable_baselines3 import PPO
    import btc, btc.sb3
    env = btc.sb3.VecEnv("trees/minecraft.bts", "chase_cow", "nr_ee", num_envs=8, seed=0)
    model = PPO("MlpPolicy", env, seed=0).learn(2_000_000)
    btc.run("trees/minecraft.bts", 2, config="nr_ee", policies={"chase_cow": btc.sb3.policy(model)})
"""

from __future__ import annotations

from typing import Any, Callable, List, Optional, Sequence, Union

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv

from .compiler import PathLike, Program
from .envs import VecEnv as _BtcVecEnv
from .envs import integer_actions


class VecEnv(_SB3VecEnv):
    """`num_envs` btc environments stepped in Rust in one call, in SB3's conventions: `done` is
    terminated or truncated, the ended episode's last observation is in
    `infos[i]["terminal_observation"]`, `infos[i]["TimeLimit.truncated"]` marks truncations (SB3
    bootstraps from them). Environment `i` is `btc.make_env(..., seed=seed + i)`; SB3's
    `seed(s)` (PPO's `seed=`) restarts environment `i` from `s + i` at the next `reset()`."""

    def __init__(
        self,
        tree: Union[Program, PathLike],
        action: str,
        config: str,
        num_envs: int = 1,
        scenario: Union[None, int, PathLike] = None,
        seed: int = 0,
    ):
        self.btc = _BtcVecEnv(tree, action, config, num_envs, scenario=scenario, seed=seed)
        self.render_mode = None
        super().__init__(num_envs, self.btc.single_observation_space, self.btc.single_action_space)
        self._actions = np.zeros(num_envs, dtype=np.int64)

    def reset(self):
        obs, _ = self.btc.reset(seed=list(self._seeds))
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = integer_actions(actions, self.num_envs, self.btc.single_action_space.n)

    def step_wait(self):
        obs, rewards, flags, final_obs, _ = self.btc._step_checked(self._actions)
        terminated = flags[:, 0].astype(bool)
        truncated = flags[:, 1].astype(bool)
        dones = terminated | truncated
        infos: List[dict] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = final_obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs.copy(), rewards.copy(), dones, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> List[Any]:
        if attr_name == "render_mode":
            return [None for _ in self._get_indices(indices)]
        value = getattr(self.btc, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"btc environments have no settable attribute `{attr_name}`")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> List[Any]:
        raise AttributeError(f"btc environments are stepped together in Rust: no per-environment `{method_name}`")

    def env_is_wrapped(self, wrapper_class, indices=None) -> List[bool]:
        return [False for _ in self._get_indices(indices)]


def policy(model, deterministic: bool = True) -> Callable[[np.ndarray], int]:
    """An SB3 model as a `btc.run` policy: the model's `predict` on one observation."""

    def pick(obs: np.ndarray):
        action, _ = model.predict(obs, deterministic=deterministic)
        return np.asarray(action).reshape(-1)[0]

    return pick
