"""Compiling a `.bts` file: the program as data, and compile errors as exceptions."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Union

from . import _native

PathLike = Union[str, "os.PathLike[str]"]


@dataclass(frozen=True)
class Diagnostic:
    """One diagnostic, as `btc check` prints it: a stable code, where (1-based line and column,
    in characters), the message, the label under the place, a hint, and related places."""

    severity: str
    code: str
    file: str
    line: int
    column: int
    end_line: int
    end_column: int
    message: str
    label: str
    hint: Optional[str]
    related: List[Dict[str, Any]]

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.severity}[{self.code}]: {self.message}"


class CompileError(Exception):
    """A `.bts` file that does not compile. `str(e)` and `e.rendered` are the diagnostics as
    `btc check` renders them; `e.diagnostics` are the same as data (errors and warnings: of each,
    the first 100 by place, as `btc check` keeps no more); `e.errors` counts every error."""

    def __init__(self, path: str, rendered: str, diagnostics: List[Diagnostic], errors: int):
        super().__init__(
            f"could not compile `{path}` ({errors} error{'s' if errors != 1 else ''})\n{rendered}"
        )
        self.path = path
        self.rendered = rendered
        self.diagnostics = diagnostics
        self.errors = errors


class Program:
    """A compiled tree. Its fields are the same data as `btc compile --emit acc|spec|tree --format
    json` and `--emit dot`:

    - `world`: the world's name; `goals`: condition names; `trees`: the names of the trees written
      by hand (`tree NAME { … }`), `main` the root's (`None` for a goal-chained tree);
    - `conditions`: `[{"name", "expr"}]`;
    - `actions`: `[{"name", "skill", "pre", "post", "acc", "learned", "configs"}]`, `acc` the
      action's ACCs (Definition 5, the union over its occurrences), `configs` its learn block's
      configuration names;
    - `acc`: the ACC table, one entry per occurrence (`--emit acc --format json`);
    - `specs`: the RL problem specs (`--emit spec --format json`);
    - `tree`: the tree as data (`--emit tree --format json`), every node kind named as the
      language names it (`sequence`, `memory_sequence`, `parallel`, `retry`, …); `dot`: Graphviz text.
    - `warnings`: diagnostics that did not stop compilation.
    """

    def __init__(self, native: "_native.Tree", warnings: List[Diagnostic]):
        self._native = native
        data = json.loads(native.program_json())
        self.path: str = str(native.path)
        self.world: str = data["world"]
        self.conditions: List[Dict[str, str]] = data["conditions"]
        self.goals: List[str] = data["goals"]
        self.trees: List[str] = data["trees"]
        self.main: Optional[str] = data["main"]
        self.actions: List[Dict[str, Any]] = data["actions"]
        self.acc: Dict[str, Any] = data["acc"]
        self.specs: Dict[str, Any] = data["specs"]
        self.tree: Dict[str, Any] = data["tree"]
        self.dot: str = data["dot"]
        self.warnings = warnings

    def action(self, name: str) -> Dict[str, Any]:
        """The action called `name` (KeyError if there is none)."""
        for a in self.actions:
            if a["name"] == name:
                return a
        raise KeyError(name)

    def learned_actions(self) -> List[str]:
        return [a["name"] for a in self.actions if a["learned"]]

    def __repr__(self) -> str:
        return f"<btc.Program {self.path!r}: world {self.world}, {len(self.actions)} actions>"

    # A program never changes: copies are the program itself (`gymnasium.make` deep-copies its
    # arguments), and a pickled one compiles its file again where it is unpickled (a subprocess).
    def __copy__(self) -> "Program":
        return self

    def __deepcopy__(self, memo) -> "Program":
        return self

    def __reduce__(self):
        # The file's absolute path, the fingerprint of its sources, and the module that
        # registers its world (a Python world): a subprocess imports the module first, compiles
        # the same file, and refuses it if it has changed since.
        from .world import _module_of

        return (_recompile, (os.path.abspath(self.path), self._native.digest, _module_of(self.world)))


def compile(path: PathLike) -> Program:
    """Compiles a `.bts` file (and its imports) against the registered worlds.

    Raises `CompileError` when it has errors, `OSError` when it cannot be read."""
    native, rendered, diags, errors = _native.compile(os.fspath(path))
    diagnostics = [Diagnostic(**d) for d in json.loads(diags)]
    if native is None:
        raise CompileError(os.fspath(path), rendered, diagnostics, errors)
    return Program(native, diagnostics)


def _recompile(path: str, digest: str, module: Optional[str]) -> Program:
    """A pickled `Program` where it is unpickled: see `Program.__reduce__`."""
    if module is not None:
        import importlib

        importlib.import_module(module)
    p = compile(path)
    if p._native.digest != digest:
        raise ValueError(
            f"`{path}` (or a file it imports) has changed since the program was pickled: "
            "compile it again and pickle the new program"
        )
    return p


def _program(tree: Union[Program, PathLike]) -> Program:
    return tree if isinstance(tree, Program) else compile(tree)
