"""btc from Python: compile `.bts` action tables into behavior trees, run them in their worlds,
train their learned leaves with any Gymnasium learner, and write worlds in Python.

    import btc
    tree = btc.compile("trees/minecraft.bts")
    env = btc.make_env(tree, "chase_cow", "nr_ee", seed=0)      # a gymnasium.Env
    rows = btc.run(tree, scenario=1, episodes=100, config="scripted")

`gymnasium.make("btc/LearnedAction-v0", tree=..., action=..., config=...)` makes `btc.Env`s too.

`btc.train(tree, ...)` trains the learned leaves with btc's own PPO by running the `btc train`
command (this package links no libtorch); the environments serve any Gymnasium learner too.
"""

from .compiler import CompileError, Diagnostic, Program, compile
from .envs import Env, VecEnv, make_env, make_vec_env
from .policy import Policy
from .running import analyze, analyze_html, run, run_over_runs
from .training import TrainError, Trained, train
from .world import Figure, Outcome, Reward, ScenarioError, Sensor, Skill, Vocabulary, World, register_world, worlds

import sys as _sys

import gymnasium as _gym

from . import _native
from . import envs as _envs

# A tree whose world is read from a file (`world NAME in "FILE.py"`) steps it in processes of this
# Python, which has this package.
_native.run_workers_in(_sys.executable)

# `gymnasium.make("btc/LearnedAction-v0", tree=..., action=..., config=...)` and `gymnasium.make_vec`
# (with `vectorization_mode="vector_entry_point"`) build the same environments.
_gym.register(id=_envs.ENV_ID, entry_point="btc.envs:Env", vector_entry_point="btc.envs:VecEnv")

__all__ = [
    "CompileError",
    "Diagnostic",
    "Env",
    "Figure",
    "Outcome",
    "Policy",
    "Program",
    "Reward",
    "ScenarioError",
    "Sensor",
    "Skill",
    "TrainError",
    "Trained",
    "VecEnv",
    "Vocabulary",
    "World",
    "analyze",
    "analyze_html",
    "compile",
    "make_env",
    "make_vec_env",
    "register_world",
    "run",
    "run_over_runs",
    "train",
    "worlds",
]
