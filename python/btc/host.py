"""Serves a world written in Python to btc's command line, which starts one of these per episode
it runs at once: `python -m btc.host FILE NAME` imports FILE (which registers world NAME with
`btc.register_world`), writes the world's vocabulary, then answers requests until its input
closes. Each request is one JSON line on stdin, each reply one line on stdout: `{"ok": VALUE}` or
`{"error": MESSAGE}`. What the world prints goes to stderr, since stdout is the protocol's.

The world's methods are called, and their results checked, as the package's own process calls
and checks them (`btc.World`), so a tree runs the same in both."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
import os
import signal
import sys
import traceback
from pathlib import Path
from typing import Any, Dict, List, Optional

from .world import ScenarioError, World, _classes


class Refused(Exception):
    """A result of the world's that btc cannot use (a wrong length, a value not finite)."""


def load(file: str, name: str) -> type:
    """Imports `file` as a script is run (its folder first on `sys.path`, its stem as the module's
    name), and returns the class it registered as world `name`."""
    path = Path(file).resolve()
    sys.path.insert(0, str(path.parent))
    stem = path.stem
    if stem not in sys.modules:
        spec = importlib.util.spec_from_file_location(stem, path)
        if spec is None or spec.loader is None:
            raise ImportError(f"`{file}` is not a Python module")
        module = importlib.util.module_from_spec(spec)
        sys.modules[stem] = module
        spec.loader.exec_module(module)
    cls = _classes.get(name)
    if cls is None:
        others = ", ".join(f"`{n}`" for n in _classes) or "none"
        raise LookupError(
            f"`{file}` registered no world named `{name}` (it registered {others}); "
            "the file must call `btc.register_world` on a `btc.World` subclass whose vocabulary has that name"
        )
    return cls


def describe(cls: type) -> Dict[str, Any]:
    """The vocabulary as btc reads it: the dataclasses as dicts, the noun lists as (kind, nouns)
    pairs in their order."""
    v = cls.vocabulary
    d = dataclasses.asdict(v)
    d["nouns"] = [[k, list(ns)] for k, ns in v.nouns.items()]
    for key in ("sensors", "skills", "primitive_actions", "observation", "outcomes", "rewards", "figures"):
        d[key] = list(d[key])
    d["observation_bounds"] = [[float(low), float(high)] for low, high in v.observation_bounds]
    return d


def _finite(values: Any, what: str, names: Optional[List[str]], world: str, tick: int) -> List[float]:
    out = [float(x) for x in values]
    for i, x in enumerate(out):
        if not math.isfinite(x):
            at = f"`{names[i]}`" if names is not None else f"index {i}"
            raise Refused(
                f"world `{world}`: `{what}()` returned {_py(x)} for {at} at tick {tick}; {what} values must be finite numbers"
            )
    return out


def _py(x: float) -> str:
    # As Rust writes them, so that the messages read as the package's own.
    return "NaN" if math.isnan(x) else ("inf" if x > 0 else "-inf")


class Session:
    """The world's class and the episode it runs now."""

    def __init__(self, cls: type):
        self.cls = cls
        self.v = cls.vocabulary
        self.slots = self.v.slots()
        self.outcomes = [o.name for o in self.v.outcomes]
        self.world: Optional[World] = None
        self.tick = 0

    def frame(self) -> Dict[str, Any]:
        w, v = self.world, self.v
        sensors = list(w.sensors())
        if len(sensors) != len(self.slots):
            raise Refused(
                f"world `{v.name}`: `sensors()` returned {len(sensors)} values, the vocabulary has "
                f"{len(self.slots)} slots ({', '.join(self.slots)})"
            )
        sensors = _finite(sensors, "sensors", self.slots, v.name, self.tick)
        outcome = w.outcome()
        index = None
        if outcome is not None:
            if outcome not in self.outcomes:
                raise Refused(f"world `{v.name}`: `outcome()` returned `{outcome}`, not one of its outcomes")
            index = self.outcomes.index(outcome)
        terms: List[float] = []
        if v.rewards:
            terms = list(w.reward_terms())
            if len(terms) != len(v.rewards):
                raise Refused(
                    f"world `{v.name}`: `reward_terms()` returned {len(terms)} values for {len(v.rewards)} reward settings"
                )
            terms = _finite(terms, "reward_terms", [r.setting for r in v.rewards], v.name, self.tick)
        return {"sensors": sensors, "outcome": index, "terms": terms}

    def handle(self, req: Dict[str, Any]) -> Any:
        op = req["op"]
        if op == "reset":
            self.world = self.cls(req["scenario"], req["seed"])
            self.tick = 0
            return self.frame()
        if op == "check":
            check = getattr(self.cls, "check_scenario", None)
            if check is None:
                return None
            try:
                check(req["scenario"])
            except Exception as e:  # the world's refusal, whatever it raised
                message = e.message if isinstance(e, ScenarioError) else str(e)
                field = getattr(e, "field", None)
                return {"field": field if isinstance(field, str) else None, "message": message, "kind": type(e).__name__}
            return None
        w = self.world
        if w is None:
            raise Refused("a request before the first reset")
        if op == "step":
            w.step(req["control"])
            self.tick += 1
            return self.frame()
        if op == "act":
            c = w.act(req["skill"], req["arg"])
            if c is not None and not isinstance(c, int):
                raise TypeError(f"`act()` must return an int or None, got {type(c).__name__}")
            return None if c is None else int(c)
        if op == "observe":
            obs = list(w.observe(req["skill"], req["arg"]))
            size = len(self.v.observation)
            if len(obs) != size:
                raise Refused(f"world `{self.v.name}`: `observe()` returned {len(obs)} values, the observation has {size}")
            out = [float(x) for x in obs]
            for i, x in enumerate(out):
                if not math.isfinite(x):
                    raise Refused(
                        f"world `{self.v.name}`: `observe()` returned {_py(x)} at index {i} of the observation at tick {self.tick}; observations must be finite numbers"
                    )
            return out
        if op == "figures":
            names = [f.name for f in self.v.figures]
            figures = list(w.figures()) if names else []
            if len(figures) != len(names):
                raise Refused(f"world `{self.v.name}`: `figures()` returned {len(figures)} values for {len(names)} figures")
            return _finite(figures, "figures", names, self.v.name, self.tick)
        if op == "trace":
            t = w.trace()
            if not isinstance(t, dict):
                raise TypeError("`trace()` must return a dict")
            return t
        if op in ("render", "status"):
            return str(getattr(w, op)())
        if op in ("backdrop", "shapes"):
            return getattr(w, op)()
        raise Refused(f"no request `{op}`")


def _error(e: BaseException) -> str:
    """One line: the exception, and where in the world's code it was raised."""
    if isinstance(e, Refused):
        return str(e)
    frames = traceback.extract_tb(e.__traceback__)
    where = ""
    if frames:
        f = frames[-1]
        where = f" (at {f.filename}:{f.lineno}, in `{f.name}`)"
    return f"{type(e).__name__}: {e}{where}"


def main(argv: List[str]) -> int:
    if len(argv) != 2:
        print("usage: python -m btc.host FILE NAME", file=sys.stderr)
        return 2
    file, name = argv
    # btc stops its workers by closing their input: a Ctrl-C at the terminal is btc's to handle.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The protocol keeps the process's stdout; everything else printed goes to stderr.
    out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)
    sys.stdout = sys.stderr

    def send(reply: Dict[str, Any]) -> None:
        out.write(json.dumps(reply, allow_nan=False) + "\n")
        out.flush()

    def ok(value: Any) -> None:
        out.write('{"ok": ' + json.dumps(value, allow_nan=False) + "}\n")
        out.flush()

    try:
        session = Session(load(file, name))
        ok(describe(session.cls))
    except BaseException as e:
        traceback.print_exc()
        send({"error": _error(e)})
        return 1
    for line in sys.stdin:
        try:
            value = session.handle(json.loads(line))
        except Exception as e:
            if not isinstance(e, Refused):
                traceback.print_exc()
            send({"error": _error(e)})
            continue
        try:
            ok(value)
        except ValueError as e:  # a value JSON cannot hold (NaN in a trace)
            send({"error": f"world `{name}`: a result that is not JSON: {e}"})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
