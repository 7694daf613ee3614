"""A bundle of `btc export --bundle` read from Python, with nothing of btc's own code: the
observation encoder built from `observation.json` alone, the conditions evaluated from
`conditions.json`'s ASTs, and `check` that runs a bundle's test vectors through both and through
its ONNX models in onnxruntime.

    enc = btc.deploy.Encoder.load("bundle/observation.json")
    obs = enc.encode(state)            # state: what the world's observation_state holds
    btc.deploy.check("bundle")         # raises BundleError on the first disagreement
    tree = btc.deploy.load("bundle", sensors=read_sensors, skills={"eat": eat, ...}, state=read_state)
    status, ran = tree.tick()          # one tick per control step; `ran`: (action, command) or None

docs/deploy.md says what each file and field means."""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

__all__ = ["BundleError", "Deployed", "Encoder", "evaluate", "check", "load", "controller_seed", "node_types"]

_MASK = (1 << 64) - 1


class _SplitMix64:
    """btc's one generator (src/rng.rs), so that a deployed tree samples as `btc run` does."""

    def __init__(self, seed: int):
        self.state = (seed ^ 0x9E3779B97F4A7C15) & _MASK

    def next_u64(self) -> int:
        self.state = (self.state + 0x9E3779B97F4A7C15) & _MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        return z ^ (z >> 31)


def _episode_seed(seed: int, i: int) -> int:
    return _SplitMix64(((seed * 0x2545F4914F6CDD1D) & _MASK) ^ i).next_u64()


def controller_seed(seed: int, episode: int) -> int:
    """The seed btc's trained actions sample from in episode `episode` of a run seeded `seed`
    (`btc run --seed`): `load(..., pick="sample", seed=controller_seed(seed, episode))` draws what
    that episode drew."""
    return _episode_seed(seed ^ 0xC0FFEE, episode)


def _sample(logits, rng: _SplitMix64) -> int:
    """btc's draw (`Policy::sample`): the softmax in float32, one uniform from the generator's
    top 53 bits, the first action whose running sum passes it."""
    logits = np.asarray(logits, dtype=np.float32)
    e = np.exp(logits - logits.max()).astype(np.float32)
    total = np.float32(0.0)
    for x in e:
        total = np.float32(total + x)
    u = np.float32(np.float32(rng.next_u64() >> 11) / np.float32(1 << 53))
    acc = np.float32(0.0)
    for i, x in enumerate(e):
        acc = np.float32(acc + np.float32(x / total))
        if u < acc:
            return i
    return len(e) - 1


class BundleError(Exception):
    """A bundle that does not hold together: a checksum, a field, a vector that disagrees."""


def _get(state: Mapping[str, Any], path: str) -> Any:
    v: Any = state
    for key in path.split("."):
        v = v[key]
    return v


def _num(v: Any) -> float:
    return float(v) if not isinstance(v, bool) else (1.0 if v else 0.0)


def _xz(thing: Any) -> tuple:
    """A thing's cell: `[x, z]` or `{"x": .., "z": ..}`."""
    if isinstance(thing, Mapping):
        return int(thing["x"]), int(thing["z"])
    return int(thing[0]), int(thing[1])


class Encoder:
    """The observation a policy was trained on, rebuilt from a world's observation spec."""

    def __init__(self, spec: Mapping[str, Any]):
        if spec.get("format") != "btc-observation/1":
            raise BundleError(f"not an observation spec of btc-observation/1: {spec.get('format')!r}")
        self.spec = spec
        self.size = int(spec["size"])
        self.fields = list(spec["fields"])
        frame = spec["frame"]
        self._position = frame["position"]
        self._heading = frame.get("heading")
        self._to_local = frame.get("to_local", {})
        ops = {"polar", "value", "positive", "nearest_value", "nearest_ratio", "offsets", "within", "grid"}
        for f in self.fields:
            if f["op"] not in ops:
                raise BundleError(f"field `{f['name']}`: unknown op `{f['op']}`")

    @classmethod
    def load(cls, path: os.PathLike | str) -> "Encoder":
        return cls(json.loads(Path(path).read_text()))

    def _me(self, state):
        return int(_get(state, self._position[0])), int(_get(state, self._position[1]))

    def _matrix(self, state):
        return self._to_local[_get(state, self._heading)]

    def _by_distance(self, state, things: str) -> List[tuple]:
        """The things with their distance, nearest first; a stable sort keeps ties in the list's order."""
        mx, mz = self._me(state)
        out = []
        for t in state[things]:
            x, z = _xz(t)
            out.append((math.hypot(x - mx, z - mz), t))
        out.sort(key=lambda p: p[0])
        return out

    def encode(self, state: Mapping[str, Any]) -> np.ndarray:
        out = np.zeros(self.size, dtype=np.float32)
        mx, mz = self._me(state)
        for f in self.fields:
            at, op = int(f["at"]), f["op"]
            if op == "polar":
                near = self._by_distance(state, f["things"])
                if not near:
                    vals = f["absent"]
                else:
                    d, t = near[0]
                    x, z = _xz(t)
                    m = self._matrix(state)
                    dx, dz = x - mx, z - mz
                    right, forward = m[0][0] * dx + m[0][1] * dz, m[1][0] * dx + m[1][1] * dz
                    b = math.atan2(right, forward)
                    vals = [min(d * f["distance_scale"], f["distance_max"]), (math.cos(b) + 1) / 2, (math.sin(b) + 1) / 2]
            elif op == "value":
                vals = [_num(_get(state, f["path"])) * f["scale"] + f["offset"]]
            elif op == "positive":
                vals = [1.0 if _num(_get(state, f["path"])) > 0 else 0.0]
            elif op in ("nearest_value", "nearest_ratio"):
                near = self._by_distance(state, f["things"])
                if not near:
                    vals = [f["absent"]]
                elif op == "nearest_value":
                    vals = [_num(near[0][1][f["path"]])]
                else:
                    t = near[0][1]
                    vals = [_num(t[f["numerator"]]) / _num(t[f["denominator"]])]
            elif op == "offsets":
                near = self._by_distance(state, f["things"])
                vals = []
                s = f["scale"]
                for k in range(f["count"]):
                    if k >= len(near):
                        vals += f["absent"]
                        continue
                    d, t = near[k]
                    x, z = _xz(t)
                    vals += [max(-1.0, min(1.0, (x - mx) / s)), max(-1.0, min(1.0, (z - mz) / s)), min(d / s, 1.0)]
                    vals += [_num(t[a]) - _num(t[b]) for a, b in f["steps"]]
            elif op == "within":
                near = self._by_distance(state, f["things"])
                vals = [1.0 if near and near[0][0] <= f["radius"] else 0.0]
            else:  # grid
                r = int(f["radius"])
                cells = state[f["cells"]]
                codes = f["codes"]
                overlay = f.get("overlay")
                marked = {_xz(t) for t in state[overlay["things"]]} if overlay else set()
                rows, cols = f["rows"], f["columns"]
                step = lambda a, b: 1 if b >= a else -1
                vals = []
                for v in range(rows["from"], rows["to"] + step(rows["from"], rows["to"]), step(rows["from"], rows["to"])):
                    for u in range(cols["from"], cols["to"] + step(cols["from"], cols["to"]), step(cols["from"], cols["to"])):
                        if f["frame"] == "local":
                            m = self._matrix(state)
                            # (u, v) is (right, forward); the matrix is its own inverse.
                            dx, dz = m[0][0] * u + m[0][1] * v, m[1][0] * u + m[1][1] * v
                        else:
                            dx, dz = (u, v) if rows["axis"] == "z" else (v, u)
                        if (mx + dx, mz + dz) in marked:
                            vals.append(overlay["value"])
                        else:
                            vals.append(codes[cells[dz + r][dx + r]])
            out[at:at + len(vals)] = vals
        return out


# The ports a learned node bound to its model carries besides its parameters (tree.ports.xml).
_BINDING_PORTS = ("model", "observation", "command")


def node_types(xml: str):
    """The XML as behaviortreepy can load it, and the node types to register there: a map from
    each node ID to its kind (`Condition` or `Action`) and the name btc gives it. A node type whose
    `TreeNodesModel` entry declares parameters as input ports (`<close_to x="cow"/>`, one type for
    every grounding of a parameterised item) gives each of its groundings a node type of its own
    (`close_to__cow`, btc's `close_to(cow)`), the parameters' attributes taken off: behaviortreepy
    0.1.4 registers nodes without ports, and BT.CPP refuses a port its node type does not declare.
    A tree without parameters comes back unchanged."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    params, types = {}, {}
    for node in root.find("TreeNodesModel"):
        names = [p.get("name") for p in node.findall("input_port") if p.get("name") not in _BINDING_PORTS]
        if names:
            params[node.get("ID")] = (node.tag, names)
        else:
            types[node.get("ID")] = (node.tag, node.get("ID"))
    if not params:
        return xml, types
    for tree in root.findall("BehaviorTree"):
        for el in tree.iter():
            if el.tag not in params:
                continue
            kind, names = params[el.tag]
            nouns = [el.attrib.pop(p) for p in names]
            node_id = "__".join([el.tag, *nouns])
            types[node_id] = (kind, f"{el.tag}({', '.join(nouns)})")
            el.tag = node_id
    return ET.tostring(root, encoding="unicode"), types


def evaluate(expr: Mapping[str, Any], sensors: Mapping[str, float]) -> float:
    """A condition's AST (conditions.json) over sensor values keyed `dist(fire)`, `attacked`, ...;
    truth values are 1.0 and 0.0."""
    if "const" in expr:
        return float(expr["const"])
    if "sensor" in expr:
        key = expr["sensor"] + (f"({expr['arg']})" if "arg" in expr else "")
        return float(sensors[key])
    op, args = expr["op"], expr["args"]
    v = [evaluate(a, sensors) for a in args]
    b = lambda t: 1.0 if t else 0.0
    if op == "not":
        return b(v[0] == 0.0)
    if op == "neg":
        return -v[0]
    if op == "+":
        return v[0] + v[1]
    if op == "-":
        return v[0] - v[1]
    if op in ("<", "<=", ">", ">=", "==", "!="):
        return b({"<": v[0] < v[1], "<=": v[0] <= v[1], ">": v[0] > v[1], ">=": v[0] >= v[1],
                  "==": v[0] == v[1], "!=": v[0] != v[1]}[op])
    if op == "and":
        return b(all(x != 0.0 for x in v))
    if op == "or":
        return b(any(x != 0.0 for x in v))
    raise BundleError(f"unknown operator `{op}`")


def check(bundle: os.PathLike | str, encoder: Optional[Encoder] = None, tolerance: float = 1e-5) -> Dict[str, Any]:
    """Checks a bundle: every file of the manifest with its SHA-256; every ONNX model with
    `onnx.checker.check_model(full_check=True)` and its metadata; and every test vector: the
    conditions' ASTs give the recorded truth values, `encoder` (default: built from the bundle's
    observation.json) gives the recorded observation within `tolerance`, and onnxruntime the
    recorded logits within `tolerance` times the size of the largest (float32 inference in two
    runtimes agrees to a few ulps of the logits, which reach about 25) and the same most probable
    action wherever btc's top two logits are further apart than that. Raises BundleError at the
    first disagreement; returns counts of what it checked."""
    try:
        return _check(Path(bundle), encoder, tolerance)
    except BundleError:
        raise
    except (OSError, ValueError, KeyError, TypeError, IndexError) as e:
        # A file missing, not JSON, or without a field the format has: named, not a traceback.
        raise BundleError(f"{bundle}: not a bundle btc wrote ({type(e).__name__}: {e})") from e


# The largest manifest read: a few kilobytes for any tree.
_MAX_MANIFEST = 16 << 20


def _read(root: Path, rel: str, most: int) -> bytes:
    """A bundle's file: a regular file inside the bundle (no link, device or FIFO, no path out of
    it), read to at most `most` bytes and one more, so that a file longer than the manifest says
    costs no more than that."""
    if Path(rel).is_absolute() or ".." in Path(rel).parts:
        raise BundleError(f"{rel}: a bundle's paths stay inside it")
    path = root / rel
    try:
        st = os.lstat(path)
    except OSError as e:
        raise BundleError(f"{rel}: cannot read it ({e.strerror})") from e
    import stat

    if not stat.S_ISREG(st.st_mode):
        raise BundleError(f"{rel}: not a regular file (a link, a device or a folder)")
    with open(path, "rb") as f:
        return f.read(most + 1)


def _check_lists(manifest: Mapping[str, Any], listed: Mapping[str, bytes]) -> None:
    """The manifest's own lists against its files and `tree.xml`: every file it names is one of
    its checksummed `files`, and the XML binds each of the manifest's learned actions to the
    model, observation and command the manifest gives it, and binds no other action to a model
    (a scripted bundle's XML marks the tree's learned actions, bound to nothing)."""
    import xml.etree.ElementTree as ET

    named = [manifest["conditions"], manifest["condition_vectors"], manifest["xml"]["metadata"]]
    if manifest.get("observation"):
        named.append(manifest["observation"]["spec"])
    if manifest["xml"].get("ports"):
        named.append(manifest["xml"]["ports"])
    for entry in manifest["learned"]:
        named += [entry["model"], entry["vectors"]]
    for n in named:
        if n not in listed:
            raise BundleError(f"{n}: named by the manifest but not one of its `files` (no checksum)")
    xml = manifest["xml"]["metadata"]
    learned = {}
    known = {c["name"] for c in json.loads(listed[manifest["conditions"]].decode())["conditions"]}
    post = manifest["postconditions"]
    text = listed[xml].decode()
    _, types = node_types(text)
    for kind, action in types.values():
        if kind != "Action":
            continue
        if action not in post:
            raise BundleError(f"{xml}: action `{action}` has no entry in the manifest's `postconditions`")
        unknown = [c for c in post[action] if c not in known]
        if unknown:
            raise BundleError(f"manifest.json: the postconditions of `{action}` name conditions "
                              f"{unknown} that conditions.json does not have")
    for node in ET.fromstring(text).find("TreeNodesModel"):
        if node.tag != "Action":
            continue
        meta = {}
        for m in node.iter("Metadata"):
            if "grounding" in m.attrib:
                # A grounding of a parameterised action, bound on its node type's entry by name.
                learned[m.get("grounding")] = {k: m.get(k) for k in _BINDING_PORTS}
            else:
                meta.update(m.attrib)
        if meta.get("learned") == "true" and "model" in meta:
            learned[node.get("ID")] = {k: meta.get(k) for k in _BINDING_PORTS}
    entries = {e["action"]: e for e in manifest["learned"]}
    for action in sorted(set(learned) | set(entries)):
        if action not in entries:
            raise BundleError(f"{xml}: `{action}` is bound to a model there, and not in the manifest's `learned`")
        if action not in learned:
            raise BundleError(f"{xml}: `{action}` is bound to no model there, though the manifest's `learned` has it")
        for k, v in learned[action].items():
            if v != entries[action][k]:
                raise BundleError(f"{xml}: `{action}`'s {k} is {v!r} there, the manifest's is {entries[action][k]!r}")


def _check(root: Path, encoder: Optional[Encoder], tolerance: float) -> Dict[str, Any]:
    import onnx
    import onnxruntime as ort

    if not (root / "manifest.json").is_file():
        raise BundleError(f"{root}: not a bundle btc wrote (no manifest.json)")
    manifest = json.loads(_read(root, "manifest.json", _MAX_MANIFEST).decode())
    if manifest.get("format") != "btc-bundle/1":
        raise BundleError(f"{root}: not a btc-bundle/1 manifest")
    listed = {}
    for f in manifest["files"]:
        data = _read(root, f["path"], int(f["bytes"]))
        if len(data) != f["bytes"] or hashlib.sha256(data).hexdigest() != f["sha256"]:
            raise BundleError(f"{f['path']}: its bytes are not the manifest's (size or SHA-256)")
        listed[f["path"]] = data
    _check_lists(manifest, listed)
    conditions = json.loads(listed[manifest["conditions"]].decode())["conditions"]
    if encoder is None and manifest.get("observation"):
        encoder = Encoder(json.loads(listed[manifest["observation"]["spec"]].decode()))
    counts = {"files": len(manifest["files"]), "models": 0, "vectors": 0, "condition_vectors": 0}
    # The conditions on their own vectors (a scripted bundle's only ones), then on every action's.
    cvs = json.loads(listed[manifest["condition_vectors"]].decode())["vectors"]
    if not cvs:
        raise BundleError(f"{manifest['condition_vectors']}: no condition vectors")
    for i, vec in enumerate(cvs):
        _check_conditions(conditions, vec, f"{manifest['condition_vectors']} vector {i}")
        counts["condition_vectors"] += 1
    for entry in manifest["learned"]:
        model_path = root / entry["model"]
        try:
            model = onnx.load_model_from_string(listed[entry["model"]])
            onnx.checker.check_model(model, full_check=True)
        except Exception as e:  # onnx raises its own errors (DecodeError, ValidationError, ...)
            raise BundleError(f"{entry['model']}: not a valid ONNX model ({type(e).__name__}: "
                              f"{str(e)[:200]})") from e
        meta = {p.key: p.value for p in model.metadata_props}
        want = {"btc.action": entry["action"], "btc.config": manifest["config"],
                "btc.fingerprint": entry["fingerprint"], "btc.world": manifest["world"]["name"],
                "btc.observation_layout": manifest["observation"]["layout"],
                "btc.actions": ",".join(manifest["actions"])}
        for k, v in want.items():
            if meta.get(k) != v:
                raise BundleError(f"{entry['model']}: metadata `{k}` is {meta.get(k)!r}, the manifest says {v!r}")
        session = ort.InferenceSession(str(model_path), providers=["CPUExecutionProvider"])
        vectors = json.loads(listed[entry["vectors"]].decode())["vectors"]
        if not vectors:
            raise BundleError(f"{entry['vectors']}: no test vectors for `{entry['action']}`")
        for i, vec in enumerate(vectors):
            where = f"{entry['vectors']} vector {i}"
            _check_conditions(conditions, vec, where)
            want_obs = np.asarray(vec["observation"], dtype=np.float32)
            obs = encoder.encode(vec["state"])
            bad = np.flatnonzero(np.abs(obs - want_obs) > tolerance)
            if bad.size:
                j = int(bad[0])
                field = next((f["name"] for f in reversed(encoder.fields) if f["at"] <= j), "?")
                raise BundleError(f"{where}: observation[{j}] (field `{field}`) is {obs[j]}, btc's is {want_obs[j]}")
            logits = session.run(None, {"obs": obs[None, :]})[0][0].astype(np.float64)
            want_logits = np.asarray(vec["logits"], dtype=np.float64)
            if logits.shape != want_logits.shape:
                raise BundleError(f"{where}: the model gives {logits.size} logits, btc {want_logits.size}")
            allowed = tolerance * max(1.0, float(np.abs(want_logits).max()))
            off = float(np.abs(logits - want_logits).max())
            if not off <= allowed:
                raise BundleError(f"{where}: the model's logits are not btc's (off by {off:.3g}, "
                                  f"{allowed:.3g} allowed)")
            top = np.sort(want_logits)[::-1]
            clear = top.size < 2 or top[0] - top[1] > 2 * allowed
            if clear and logits.argmax() != want_logits.argmax():
                raise BundleError(f"{where}: the model's most probable action is "
                                  f"{int(logits.argmax())}, btc's {int(want_logits.argmax())}")
            counts["vectors"] += 1
        counts["models"] += 1
    return counts


def _check_conditions(conditions, vec: Mapping[str, Any], where: str) -> None:
    """Every condition's expression on the vector's sensors gives the truth value btc recorded."""
    if set(vec["conditions"]) != {c["name"] for c in conditions}:
        raise BundleError(f"{where}: its conditions are not conditions.json's")
    for c in conditions:
        got = evaluate(c["expr"], vec["sensors"]) != 0.0
        if got != vec["conditions"][c["name"]]:
            raise BundleError(f"{where}: condition `{c['name']}` ({c['text']}) is {got}, btc had {not got}")


class Deployed:
    """A bundle's tree in BehaviorTree.CPP (behaviortreepy): see `load`."""

    def __init__(self, bundle, sensors, skills, observe=None, state=None, pick="greedy", seed=0, groot2=None):
        import behaviortreepy as bt
        import onnxruntime as ort

        root = Path(bundle)
        self.manifest = json.loads((root / "manifest.json").read_text())
        conditions = json.loads((root / self.manifest["conditions"]).read_text())
        self._exprs = {c["name"]: c["expr"] for c in conditions["conditions"]}
        self._post = self.manifest["postconditions"]
        self._sensors, self._skills, self._observe, self._state = sensors, skills, observe, state
        if pick not in ("greedy", "sample"):
            raise ValueError("`pick` is `greedy` or `sample`")
        self._pick, self._rng = pick, _SplitMix64(seed)
        self._learned = {}
        for entry in self.manifest["learned"]:
            session = ort.InferenceSession(str(root / entry["model"]), providers=["CPUExecutionProvider"])
            self._learned[entry["action"]] = session
        self.encoder = None
        if self._learned and observe is None:
            if state is None:
                raise ValueError("learned actions need `observe` (the observation) or `state` (for the bundle's encoder)")
            self.encoder = Encoder.load(root / self.manifest["observation"]["spec"])
        self._frame: Dict[str, float] = {}
        self.ran = None
        self._bt = bt
        factory = bt.BehaviorTreeFactory()
        xml, types = node_types((root / self.manifest["xml"]["metadata"]).read_text())
        for node_id, (kind, name) in types.items():
            if kind == "Condition":
                factory.register_simple_condition(node_id, self._condition(name))
            elif name in self._learned:
                factory.register_simple_stateful_action(node_id, self._learned_node(name), self._learned_node(name))
            else:
                if name not in skills:
                    raise ValueError(f"no skill given for action `{name}`")
                factory.register_simple_stateful_action(node_id, self._skill_node(name), self._skill_node(name))
        self.tree = factory.create_tree_from_text(xml)
        # BT.CPP's own publisher, so that a monitor sees the deployed tree as it sees `btc run
        # --groot2`; kept as long as the tree.
        self.groot2 = None
        if groot2 is not None:
            if not self._bt.GROOT2_AVAILABLE:
                raise BundleError("this behaviortreepy was built without Groot2Publisher")
            self.groot2 = self._bt.Groot2Publisher(self.tree, int(groot2))

    def _condition(self, name):
        expr = self._exprs[name]

        def tick(node):
            ok = evaluate(expr, self._frame) != 0.0
            return self._bt.NodeStatus.SUCCESS if ok else self._bt.NodeStatus.FAILURE
        return tick

    def _done(self, name) -> bool:
        """Whether the action's postconditions all hold (then it succeeds without acting, as in
        btc's tick; in a chained tree the fallback above it has asked already)."""
        return all(evaluate(self._exprs[c], self._frame) != 0.0 for c in self._post[name])

    def _learned_node(self, name):
        session = self._learned[name]

        def tick(node):
            if self._done(name):
                return self._bt.NodeStatus.SUCCESS
            obs = self._observe(name) if self._observe is not None else self.encoder.encode(self._state(name))
            logits = session.run(None, {"obs": np.asarray(obs, dtype=np.float32)[None, :]})[0][0]
            if self._pick == "greedy":
                choice = int(np.argmax(logits))
            else:
                choice = _sample(logits, self._rng)
            self.ran = (name, ("primitive", choice))
            return self._bt.NodeStatus.RUNNING
        return tick

    def _skill_node(self, name):
        skill = self._skills[name]

        def tick(node):
            if self._done(name):
                return self._bt.NodeStatus.SUCCESS
            if skill():
                self.ran = (name, ("skill", 0))
                return self._bt.NodeStatus.RUNNING
            return self._bt.NodeStatus.FAILURE
        return tick

    def tick(self):
        """One tick from the root, the sensors read once at its start. Returns the root's status
        (`success`, `failure`, `running`) and what ran: `(action, ("primitive", i))` for a learned
        action (i an index into the manifest's `actions`), `(action, ("skill", 0))` for a scripted
        one whose skill acted, or None."""
        self._frame = dict(self._sensors())
        self.ran = None
        status = self.tree.tick_exactly_once()
        names = {self._bt.NodeStatus.SUCCESS: "success", self._bt.NodeStatus.FAILURE: "failure",
                 self._bt.NodeStatus.RUNNING: "running"}
        return names[status], self.ran


def load(bundle, sensors, skills, observe=None, state=None, pick="greedy", seed=0, groot2=None) -> Deployed:
    """The bundle's tree (`tree.xml`) in BehaviorTree.CPP, through behaviortreepy, loaded
    unchanged (but for a tree with parameters, whose every grounding becomes a node type of its
    own: `node_types`). Every condition node evaluates its `conditions.json` expression over
    `sensors()` (a mapping keyed `dist(fire)`, `attacked`, ..., read once per tick); every action
    node whose manifest `postconditions` all hold returns SUCCESS and does nothing, as in btc's
    tick (a tree written by hand may place an action without the fallback that asks); otherwise every learned
    node runs its ONNX model in onnxruntime on `observe(action)` (the observation vector), or on
    the bundle's encoder of `state(action)` (what the world's observation_state holds), picks
    the most probable action (`pick="greedy"`) or samples it (`"sample"`, from `seed`), and returns
    RUNNING; every other action calls `skills[action]()` (a grounding by btc's name for it,
    `skills["chase(zombie)"]`), which returns whether it acts (RUNNING)
    or cannot (FAILURE). One `tick()` per control step. The bundle is checked first, as `check`
    checks it (its files, models and test vectors), and refused with `BundleError` where that
    fails: a swapped or edited model never ticks. With `groot2=PORT`, BT.CPP's own
    `Groot2Publisher` serves the tree on PORT and PORT + 1 for Groot2 and other monitors, as
    `btc run --groot2=PORT` serves btc's run."""
    check(bundle)
    return Deployed(bundle, sensors, skills, observe, state, pick, seed, groot2)


def parity(tree, bundle, scenario, episodes: int, seed: int, trace_lines, encoder: Optional[Encoder] = None,
           pick: str = "greedy"):
    """Drives `bundle` in BehaviorTree.CPP with btc's own world (`btc._native.session`: btc
    supplies the sensors and the observation state and steps the world with the commands the
    deployed tree chose) for `episodes` episodes of `scenario`, and compares every tick with
    `trace_lines` (`btc run --greedy --trace` of the same episodes, parsed; with `pick="sample"`,
    `btc run --trace`, each episode's draws from `controller_seed`): the action that ran and
    its control. Returns per-configuration figures measured on the deployed side (success,
    completion, outcomes); raises BundleError at the first tick that differs."""
    from . import _native
    from .compiler import _program

    p = _program(tree)
    root = Path(bundle)
    manifest = json.loads((root / "manifest.json").read_text())
    keys = [s["sensor"] + (f"({s['arg']})" if "arg" in s else "")
            for s in json.loads((root / manifest["conditions"]).read_text())["sensors"]]
    by_episode: Dict[int, list] = {}
    for line in trace_lines:
        by_episode.setdefault(line["episode"], []).append(line)
    learned = {e["action"] for e in manifest["learned"]}
    success = outcome = completion = ticks = 0
    scenario_arg = str(scenario) if isinstance(scenario, int) else os.fspath(scenario)
    for ep in range(episodes):
        world = _native.session(p._native, scenario_arg, seed, ep, None)
        skills = {n: (lambda n=n: world.act(n)) for n in (a["name"] for a in p.actions) if n not in learned}
        d = Deployed(root, sensors=lambda: zip(keys, world.sensors()), skills=skills,
                     state=lambda n: json.loads(world.state(n)), pick=pick, seed=controller_seed(seed, ep))
        if encoder is not None:
            d.encoder = encoder
        lines = by_episode.get(ep, [])
        for t in range(world.max_steps() + 1):
            status, ran = d.tick()
            ticks += 1
            if t >= len(lines):
                raise BundleError(f"episode {ep}: the deployed tree ran past btc's {len(lines)} ticks")
            line = lines[t]
            name, (kind, index) = ran if ran else (None, ("idle", 0))
            control = world.control(kind, index)
            if (name, control) != (line["action"], line["control"]) or status != line["root"]:
                raise BundleError(f"episode {ep} tick {t}: BT.CPP ran {name} ({control}), root {status}; "
                                  f"btc ran {line['action']} ({line['control']}), root {line['root']}")
            if status == "success":
                success += 1
                completion += t
                break
            if t == world.max_steps():
                break
            world.step(kind, index)
            if world.ended():
                outcome += 1
                break
        if len(lines) != t + 1:
            raise BundleError(f"episode {ep}: the deployed tree ended after {t + 1} ticks, btc after {len(lines)}")
    return {"config": manifest["config"], "episodes": episodes, "ticks": ticks,
            "success_pct": 100.0 * success / episodes, "death_pct": 100.0 * outcome / episodes,
            "completion_steps_mean": completion / success if success else None}


def _main(argv: Sequence[str]) -> int:
    """`python deploy.py BUNDLE [--scale FIELD FACTOR]`: checks BUNDLE; with `--scale`, with an
    encoder whose FIELD is scaled by FACTOR (a wrong encoder, which the check must refuse)."""
    import copy
    import sys

    if not argv or len(argv) not in (1, 4) or (len(argv) == 4 and argv[1] != "--scale"):
        print(_main.__doc__, file=sys.stderr)
        return 2
    root = Path(argv[0])
    encoder = None
    if len(argv) == 4:
        manifest = json.loads((root / "manifest.json").read_text())
        spec = copy.deepcopy(json.loads((root / manifest["observation"]["spec"]).read_text()))
        field = next(f for f in spec["fields"] if f["name"] == argv[2])
        key = next(k for k in ("scale", "distance_scale") if k in field)
        field[key] *= float(argv[3])
        encoder = Encoder(spec)
    try:
        counts = check(root, encoder)
    except BundleError as e:
        print(f"{root}: {e}")
        return 1
    print(f"{root}: {counts['files']} files, {counts['models']} models (onnx.checker full_check, "
          f"metadata), {counts['vectors']} test vectors: observation, conditions and logits agree; "
          f"{counts['condition_vectors']} condition vectors agree")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(_main(sys.argv[1:]))
