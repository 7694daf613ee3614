"""Running a tree in its world: the rows of the paper's tables, as `btc run --format json` prints them."""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

from . import _native
from .compiler import PathLike, Program, _program
from .envs import integer_actions

import numpy as np

Policy = Callable[[np.ndarray], int]


def _on_array(f: Policy) -> Callable[[List[float]], int]:
    """`f` on an array, its answer held to the one rule for actions (`btc.envs.integer_actions`;
    the run checks the range)."""
    return lambda obs: int(integer_actions(f(np.asarray(obs, dtype=np.float32)), 1, None)[0])


def run(
    tree: Union[Program, PathLike],
    scenario: Union[int, PathLike],
    episodes: int = 1000,
    seed: int = 0,
    config: str = "all",
    policies: Union[None, PathLike, Mapping[str, Policy]] = None,
    max_steps: Optional[int] = None,
    greedy: bool = False,
    policy_dir: Optional[PathLike] = None,
    groot2: Optional[int] = None,
    tick_rate: float = 10.0,
    pause: bool = False,
) -> List[Dict[str, Any]]:
    """Runs `episodes` episodes of `tree` in `scenario` (a number: `scenarios/N.ron` beside the
    tree's folder, or a scenario file) and returns the report's rows, the same numbers as
    `btc run --format json` prints (`config`, `violation_episodes_pct`, `violation_steps_mean`,
    `violation_steps_sd`, `completion_steps_mean`, `completion_steps_sd`, `success_pct`,
    `death_pct`: the share of episodes that ended in one of the world's terminal outcomes,
    whatever the world calls them).

    `policies` is a folder of trained `.btp` policies (default: the tree's `policies/<name>`),
    or a mapping from learned actions of configuration `config` to callables
    `f(observation) -> int`, the observation a float32 numpy array (e.g. around a
    Stable-Baselines3 model's `predict`); the configuration's other learned actions act on their
    `.btp` policies from `policy_dir` (default: the tree's). With callables, or in a world
    written in Python, episodes run one after the other on one thread, so that callables with
    state of their own see the same calls every run.

    `greedy` makes `.btp` policies take their most probable action instead of sampling.
    Configurations left out of `all` for want of trained policies are reported as warnings.

    `groot2=PORT` serves the first configuration's episodes live over BehaviorTree.CPP's Groot2
    protocol on PORT and PORT + 1, `tick_rate` ticks a second (0: unpaced), `pause` waiting for a
    client's first request, as `btc run --groot2=PORT --tick-rate HZ [--pause]` does (not with
    callable policies); the rows are the same."""
    # Episodes, the step limit and the configuration are checked by the library, as for the CLI.
    if seed < 0:
        raise ValueError("`seed` must not be negative")
    p = _program(tree)
    folder = None
    callables = None
    if isinstance(policies, Mapping):
        callables = []
        for name, f in policies.items():
            if not callable(f):
                raise TypeError(f"the policy for `{name}` is not callable")
            callables.append((str(name), _on_array(f)))
        if policy_dir is not None:
            folder = os.fspath(policy_dir)
    elif policy_dir is not None:
        raise ValueError("`policy_dir` goes with callable `policies`; pass a folder as `policies`")
    elif policies is not None:
        folder = os.fspath(policies)
    out = json.loads(
        _native.run(
            p._native,
            _scenario_arg(scenario),
            episodes,
            seed,
            config,
            max_steps,
            greedy,
            folder,
            callables,
            None if groot2 is None else (int(groot2), float(tick_rate), bool(pause)),
        )
    )
    for note in out["notes"]:
        warnings.warn(note, stacklevel=2)
    return out["report"]["rows"]


def _scenario_arg(scenario: Union[int, PathLike]) -> str:
    """`scenario` as `btc run --scenario` takes it: a number, or a file's path."""
    return str(scenario) if isinstance(scenario, int) else os.fspath(scenario)


def run_over_runs(
    tree: Union[Program, PathLike],
    scenario: Union[int, PathLike],
    episodes: int = 1000,
    seed: int = 0,
    config: str = "all",
    policies: Optional[PathLike] = None,
    max_steps: Optional[int] = None,
    greedy: bool = False,
    restarts: Optional[int] = None,
) -> Dict[str, Any]:
    """Evaluates each learned configuration once per training run (every restart's policies,
    `ACTION.CONFIG.rN.btp` in `policies`, default the tree's folder) on the same episodes, as
    `btc run --over-runs --format json` does, and returns what it prints: per configuration its
    `runs` (one row each, as `run` returns them) and `over_runs` (each figure's `mean`, `ci95`,
    `min` and `max` over the runs). `restarts=K` takes runs 0 to K-1 whatever the learn block's
    `restarts` (`btc run --over-runs --restarts K`)."""
    if seed < 0:
        raise ValueError("`seed` must not be negative")
    if restarts is not None and restarts < 0:
        raise ValueError("`restarts` must not be negative")
    p = _program(tree)
    folder = None if policies is None else os.fspath(policies)
    return json.loads(
        _native.run_over_runs(
            p._native,
            _scenario_arg(scenario),
            episodes,
            seed,
            config,
            max_steps,
            greedy,
            folder,
            restarts,
        )
    )


def analyze(
    tree: Union[Program, PathLike],
    scenario: Union[int, PathLike],
    episodes: int = 1000,
    seed: int = 0,
    config: str = "scripted",
    policies: Optional[PathLike] = None,
    max_steps: Optional[int] = None,
    greedy: bool = False,
) -> Dict[str, Any]:
    """Runs episodes as `run` does and returns what `btc analyze --format json` prints: per
    configuration (`configs`; `config` default `scripted`) the episodes' endings, each action's
    figures (`activations`, `ticks`, `reached_post`, `ticks_to_post`, `failures`, `violations`,
    `violation_ticks`; per occurrence where the tree holds it twice), the ACC `violations` by the
    action that began them with their `repair`, the undo `loops`, and what to `learn`, ranked,
    each with a `learn` block to paste into the tree. `btc analyze --help` says how each figure
    is counted."""
    return json.loads(_analyze(tree, scenario, episodes, seed, config, policies, max_steps, greedy, None)[0])


def analyze_html(
    tree: Union[Program, PathLike],
    scenario: Union[int, PathLike],
    episodes: int = 1000,
    seed: int = 0,
    config: str = "scripted",
    policies: Optional[PathLike] = None,
    max_steps: Optional[int] = None,
    greedy: bool = False,
    replay: Sequence[int] = (0,),
) -> str:
    """The analysis as `btc analyze --format html` writes it: one self-contained page with the
    tree, the tables and a replay of the episodes `replay` names (of each configuration)."""
    kept = [int(i) for i in replay]
    return _analyze(tree, scenario, episodes, seed, config, policies, max_steps, greedy, kept)[1]


def _analyze(tree, scenario, episodes, seed, config, policies, max_steps, greedy, replay):
    if seed < 0:
        raise ValueError("`seed` must not be negative")
    p = _program(tree)
    folder = None if policies is None else os.fspath(policies)
    data, page = _native.analyze(
        p._native, _scenario_arg(scenario), episodes, seed, config, max_steps, greedy, folder, replay
    )
    for note in json.loads(data)["notes"]:
        warnings.warn(note, stacklevel=3)
    return data, page
