#!/usr/bin/env python3
"""Runs recorded observations through an exported actor (and critic) with onnxruntime and checks
them against btc's own outputs: `python scripts/onnx_check.py ACTOR.onnx CRITIC.onnx OBS.jsonl`,
OBS.jsonl as `examples/policy_observations` writes it. Fails unless every logit agrees within 1e-5
(every value within 1e-5 of its size) and the most probable action is the same everywhere."""

import json
import sys

import numpy as np
import onnxruntime as ort

actor_path, critic_path, obs_path = sys.argv[1:4]
rows = [json.loads(line) for line in open(obs_path)]
obs = np.array([r["obs"] for r in rows], dtype=np.float32)
want_logits = np.array([r["logits"] for r in rows], dtype=np.float32)
want_value = np.array([r["value"] for r in rows], dtype=np.float32)

actor = ort.InferenceSession(actor_path, providers=["CPUExecutionProvider"])
critic = ort.InferenceSession(critic_path, providers=["CPUExecutionProvider"])
(inp,) = actor.get_inputs()
assert inp.name == "obs" and inp.shape == ["N", obs.shape[1]], inp
assert actor.get_outputs()[0].name == "logits"
logits = actor.run(None, {"obs": obs})[0]
value = critic.run(None, {"obs": obs})[0]
# The batch dimension is free: one row at a time gives the same.
single = np.concatenate([actor.run(None, {"obs": obs[i:i + 1]})[0] for i in range(0, len(obs), 97)])

d_logits = float(np.abs(logits - want_logits).max())
# Values reach the thousands (rewards of +-1000): compared relative to their size.
d_value = float((np.abs(value - want_value) / np.maximum(1.0, np.abs(want_value))).max())
same_argmax = bool((logits.argmax(1) == want_logits.argmax(1)).all())
ok = d_logits <= 1e-5 and d_value <= 1e-5 and same_argmax and np.allclose(single, logits[::97], atol=1e-6)
print(f"{actor_path}: {len(rows)} observations, max |logit difference| {d_logits:.2e}, "
      f"max relative value difference {d_value:.2e}, same argmax: {same_argmax}")
sys.exit(0 if ok else 1)
