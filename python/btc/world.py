"""Worlds written in Python: a `World` subclass with a `Vocabulary`, registered by name, so that
`.bts` files saying `world NAME` compile, run and train against it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Dict, List, Optional, Sequence, Tuple

from . import _native


@dataclass(frozen=True)
class Sensor:
    """A sensor `.bts` conditions read: `type` "num" or "bool"; with `param`, the name of a noun
    list, the sensor takes one of its nouns (`at(door)`) and has one slot per noun."""

    name: str
    type: str = "num"
    param: Optional[str] = None
    doc: str = ""


@dataclass(frozen=True)
class Skill:
    """A scripted skill a `.bts` action runs (`run: open(door)`), with an optional noun `param`."""

    name: str
    param: Optional[str] = None
    doc: str = ""


@dataclass(frozen=True)
class Outcome:
    """A way an episode ends for good other than the tree succeeding (a fall, a flat battery)."""

    name: str
    doc: str = ""


@dataclass(frozen=True)
class Reward:
    """A reward term the world reports each tick, weighed by learn-block setting `setting`
    (default 0); `sign` "nonnegative" or "nonpositive" is the sign the setting may take."""

    setting: str
    sign: str = "nonnegative"
    doc: str = ""
    why: str = ""


@dataclass(frozen=True)
class Figure:
    """A figure the world reports at each episode's end (`World.figures()`), which `btc run`
    summarises per configuration: `kind` "share" (the episode had it, a value other than 0: the
    percentage of episodes, as Crafter's achievements) or "mean" (a number: its mean)."""

    name: str
    kind: str = "mean"
    doc: str = ""


@dataclass(frozen=True)
class Vocabulary:
    """What a world offers `.bts` files and learners. `observation` names the entries of a
    learned action's observation vector (its length is the observation's size);
    `observation_bounds`, one `(low, high)` per entry or none, bounds them (Gymnasium's `Box`
    takes them; an observation outside them is an error naming the entry);
    `primitive_actions` are a policy's Discrete actions; `version` changes whenever the rules,
    the observation or the actions change (policies trained in another version are refused)."""

    name: str
    version: str
    sensors: Sequence[Sensor]
    skills: Sequence[Skill]
    primitive_actions: Sequence[str]
    observation: Sequence[str]
    nouns: Dict[str, Sequence[str]] = field(default_factory=dict)
    outcomes: Sequence[Outcome] = ()
    outcome_heading: str = "failed"
    rewards: Sequence[Reward] = ()
    figures: Sequence[Figure] = ()
    observation_bounds: Sequence[Tuple[float, float]] = ()

    def slots(self) -> List[str]:
        """The sensor slots in the order `World.sensors()` returns them (`at(door)` for each noun
        of a parameterised sensor)."""
        out: List[str] = []
        for s in self.sensors:
            if s.param is None:
                out.append(s.name)
            else:
                out.extend(f"{s.name}({n})" for n in self.nouns[s.param])
        return out


class ScenarioError(ValueError):
    """What a world's `check_scenario` raises for a scenario it refuses; `field` names the
    scenario's field at fault, so that the error points at it in the file."""

    def __init__(self, message: str, field: Optional[str] = None):
        super().__init__(message)
        self.message = message
        self.field = field


class World:
    """A world written in Python. A subclass sets `vocabulary` and implements the methods below;
    btc makes one instance per episode, `cls(scenario, seed)`, and calls them as the tree ticks.
    Everything random in an episode must flow from `seed`. A method that raises ends the btc
    call (the `run`, the `step`) with its exception.

    Scenarios are RON files (`scenarios/NAME/N.ron` beside the tree's folder, or a path) holding a
    struct with at least `name` and `max_steps`; the instance gets it as a dict. A class may
    define `check_scenario` (a classmethod or staticmethod taking the dict) to refuse scenarios
    when they are read, raising `btc.ScenarioError(message, field)`: the error then carries the
    file, line and column."""

    vocabulary: ClassVar[Vocabulary]

    def __init__(self, scenario: Dict[str, Any], seed: int):
        self.scenario = scenario
        self.seed = seed

    def sensors(self) -> Sequence[float]:
        """The sensor frame, one number per slot in `vocabulary.slots()` order (bools as 0/1)."""
        raise NotImplementedError

    def act(self, skill: str, arg: Optional[str]) -> Optional[int]:
        """This tick's control for a scripted skill: an integer the world's `step` understands
        (a primitive action's index, or another code of the world's own), or None when the skill
        has nothing to act on (the action fails)."""
        raise NotImplementedError

    def observe(self, skill: str, arg: Optional[str]) -> Sequence[float]:
        """A learned action's observation (`len(vocabulary.observation)` floats); `skill` and
        `arg` are the action's scripted skill, saying what it is about."""
        raise NotImplementedError

    def step(self, control: Optional[int]) -> None:
        """Advances one tick under `control` (None: no action ran)."""
        raise NotImplementedError

    def outcome(self) -> Optional[str]:
        """The name of the terminal outcome the episode ended in, if any."""
        return None

    def reward_terms(self) -> Sequence[float]:
        """The last step's amount of each of `vocabulary.rewards`, in order."""
        return []

    def figures(self) -> Sequence[float]:
        """The episode's value of each of `vocabulary.figures`, in order, asked once as the
        episode ends (finite numbers)."""
        return []

    def trace(self) -> Dict[str, Any]:
        """The world's part of a trace line (a JSON-able dict)."""
        return {}

    def render(self) -> str:
        return ""

    def backdrop(self) -> List[Dict[str, Any]]:
        """What stays put through an episode, drawn in the HTML replay (`btc analyze --format
        html`) under `shapes()`: a list of `{"kind": "rect" or "circle", "x", "y", "w", "h",
        "fill", "label"}` in the world's own units (a circle is round (x, y), of diameter w;
        `w` and `h` default to 1, `label` is optional)."""
        return []

    def shapes(self) -> List[Dict[str, Any]]:
        """What moves, as `backdrop()`'s shapes, each tick of the replay; the agent's shape
        labelled `"agent"`, whose place the replay shows."""
        return []

    def status(self) -> str:
        return ""


def register_world(cls: type) -> type:
    """Registers a `World` subclass under its vocabulary's name, once per process; usable as a
    class decorator. A vocabulary with problems is refused with every problem listed."""
    if not isinstance(cls, type) or not issubclass(cls, World):
        raise TypeError("register_world takes a subclass of btc.World")
    if not isinstance(getattr(cls, "vocabulary", None), Vocabulary):
        raise TypeError(f"{cls.__name__}.vocabulary must be a btc.Vocabulary")
    _native.register_world(cls)
    _modules[cls.vocabulary.name] = cls.__module__
    _classes[cls.vocabulary.name] = cls
    return cls


# The module each Python world was registered from, for pickled programs to import first.
_modules: Dict[str, str] = {}

# The class registered under each world's name.
_classes: Dict[str, type] = {}


def _module_of(world: str) -> Optional[str]:
    """The module that registered `world` (None for an embedded world, or one registered from
    `__main__`, which a subprocess cannot import by name)."""
    m = _modules.get(world)
    return None if m in (None, "__main__", "__mp_main__") else m


def worlds() -> List[str]:
    """The names of the worlds `.bts` files may name now."""
    return list(_native.world_names())
