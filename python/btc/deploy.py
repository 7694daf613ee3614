"""A bundle of `btc export --bundle` read from Python, with nothing of btc's own code: the
observation encoder built from `observation.json` alone, the conditions evaluated from
`conditions.json`'s ASTs, and `check` that runs a bundle's test vectors through both and through
its ONNX models in onnxruntime.

    enc = btc.deploy.Encoder.load("bundle/observation.json")
    obs = enc.encode(state)            # state: what the world's observation_state holds
    btc.deploy.check("bundle")         # raises BundleError on the first disagreement

docs/deploy.md says what each file and field means."""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

__all__ = ["BundleError", "Encoder", "evaluate", "check"]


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
    observation.json) gives the recorded observation, and onnxruntime the recorded logits and the
    same most probable action, within `tolerance`. Raises BundleError at the first disagreement;
    returns counts of what it checked."""
    import onnx
    import onnxruntime as ort

    root = Path(bundle)
    manifest = json.loads((root / "manifest.json").read_text())
    if manifest.get("format") != "btc-bundle/1":
        raise BundleError(f"{root}: not a btc-bundle/1 manifest")
    for f in manifest["files"]:
        data = (root / f["path"]).read_bytes()
        if len(data) != f["bytes"] or hashlib.sha256(data).hexdigest() != f["sha256"]:
            raise BundleError(f"{f['path']}: its bytes are not the manifest's (size or SHA-256)")
    conditions = json.loads((root / manifest["conditions"]).read_text())["conditions"]
    if encoder is None and manifest.get("observation"):
        encoder = Encoder.load(root / manifest["observation"]["spec"])
    counts = {"files": len(manifest["files"]), "models": 0, "vectors": 0}
    for entry in manifest["learned"]:
        model_path = root / entry["model"]
        model = onnx.load(str(model_path))
        onnx.checker.check_model(model, full_check=True)
        meta = {p.key: p.value for p in model.metadata_props}
        want = {"btc.action": entry["action"], "btc.config": manifest["config"],
                "btc.fingerprint": entry["fingerprint"], "btc.world": manifest["world"]["name"],
                "btc.observation_layout": manifest["observation"]["layout"],
                "btc.actions": ",".join(manifest["actions"])}
        for k, v in want.items():
            if meta.get(k) != v:
                raise BundleError(f"{entry['model']}: metadata `{k}` is {meta.get(k)!r}, the manifest says {v!r}")
        session = ort.InferenceSession(str(model_path), providers=["CPUExecutionProvider"])
        vectors = json.loads((root / entry["vectors"]).read_text())["vectors"]
        for i, vec in enumerate(vectors):
            where = f"{entry['vectors']} vector {i}"
            for c in conditions:
                got = evaluate(c["expr"], vec["sensors"]) != 0.0
                if got != vec["conditions"][c["name"]]:
                    raise BundleError(f"{where}: condition `{c['name']}` ({c['text']}) is {got}, btc had {not got}")
            want_obs = np.asarray(vec["observation"], dtype=np.float32)
            obs = encoder.encode(vec["state"])
            bad = np.flatnonzero(np.abs(obs - want_obs) > tolerance)
            if bad.size:
                j = int(bad[0])
                field = next((f["name"] for f in reversed(encoder.fields) if f["at"] <= j), "?")
                raise BundleError(f"{where}: observation[{j}] (field `{field}`) is {obs[j]}, btc's is {want_obs[j]}")
            logits = session.run(None, {"obs": obs[None, :]})[0][0]
            want_logits = np.asarray(vec["logits"], dtype=np.float32)
            if np.abs(logits - want_logits).max() > tolerance or logits.argmax() != want_logits.argmax():
                raise BundleError(f"{where}: the model's logits are not btc's")
            counts["vectors"] += 1
        counts["models"] += 1
    return counts
