#!/usr/bin/env bash
# The Kubernetes manifests checked without a cluster: both validated against the Kubernetes API
# schema (kubernetes-validate, strict: an unknown field is an error), and the sweep's `completions`
# checked against the number of jobs `btc train --plan` prints for the command it runs, with the
# merge selecting the same sweep. Not applied to a cluster: none is here.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/python-env.sh
cargo build --quiet --bins
.venv/bin/kubernetes-validate --strict --quiet -k 1.34.0 deploy/kubernetes/sweep.yaml deploy/kubernetes/merge.yaml
.venv/bin/python - target/debug/btc <<'PY'
import subprocess, sys, yaml

btc = sys.argv[1]
def job(path):
    with open(path) as f:
        spec = yaml.safe_load(f)["spec"]
    (container,) = spec["template"]["spec"]["containers"]
    return spec, container["command"]

def without(cmd, flags):
    """The command's `btc train` arguments less the given flags and their values."""
    assert cmd[:2] == ["btc", "train"], cmd
    out, rest = [], cmd[2:]
    while rest:
        a = rest.pop(0)
        if a in flags:
            if flags[a]:
                rest.pop(0)
        else:
            out.append(a)
    return out

sweep, train = job("deploy/kubernetes/sweep.yaml")
_, merge = job("deploy/kubernetes/merge.yaml")
selection = without(train, {"--shard": 1, "--jobs": 1, "--out": 1})
if "--shard" not in train or train[train.index("--shard") + 1] != "auto":
    sys.exit(f"FAIL: the sweep's pods do not run `--shard auto`: {train}")
if without(merge, {"--merge": 1, "--out": 1}) != selection:
    sys.exit(f"FAIL: the merge selects another sweep: {merge} against {train}")
plan = subprocess.run([btc, "train", *selection, "--plan"], check=True, capture_output=True, text=True)
jobs = len(plan.stdout.splitlines())
if sweep["completions"] != jobs or sweep.get("completionMode") != "Indexed":
    sys.exit(f"FAIL: sweep.yaml has {sweep['completions']} completions ({sweep.get('completionMode')}); `btc train {' '.join(selection)} --plan` has {jobs} jobs")
print(f"kubernetes manifests: valid against the 1.34 API schema; {jobs} completions, one per job of the plan; the merge selects the same sweep")
PY
