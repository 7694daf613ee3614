"""`btc train --tensorboard DIR` read back by TensorBoard's own reader (EventAccumulator): every run
folder under DIR holds, for each row of the run's CSV log in OUT, one event at the row's
environment steps with each column's value as the CSV writes it (a float32, as TensorBoard keeps
scalars), under the tag btc documents; no more events than rows, no other runs.

    python scripts/tensorboard_check.py DIR OUT
"""
import csv
import os
import sys
import warnings

import numpy as np

warnings.simplefilter("error")  # TensorBoard's reader must read the files without complaint
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: E402

TAGS = {
    "rollout": "time/iterations",
    "episodes": "time/episodes",
    "ep_rew_mean": "rollout/ep_rew_mean",
    "ep_len_mean": "rollout/ep_len_mean",
    "policy_loss": "train/policy_gradient_loss",
    "value_loss": "train/value_loss",
    "entropy": "train/entropy",
    "approx_kl": "train/approx_kl",
    "clip_fraction": "train/clip_fraction",
    "ep_rew_unshaped_mean": "rollout/ep_rew_unshaped_mean",
    "eval_success_rate": "eval/success_rate",
    "eval_acc_violation_rate": "eval/acc_violation_rate",
    "eval_ep_len_mean": "eval/mean_ep_length",
}


def main():
    tb, out = sys.argv[1:3]
    runs = sorted(os.listdir(tb))
    assert runs, f"no run folders in {tb}"
    logs = sorted(f[:-4] for f in os.listdir(out) if f.endswith(".csv"))
    # A run per training run: with restarts, the kept copy (no .rN) is not a run of its own.
    trained = [s for s in logs if not any(o != s and o.startswith(s + ".r") for o in logs)]
    assert runs == trained, f"run folders {runs}, training runs {trained}"
    events = 0
    for run in runs:
        acc = EventAccumulator(os.path.join(tb, run), size_guidance={"scalars": 0})
        acc.Reload()
        with open(os.path.join(out, run + ".csv")) as f:
            rows = list(csv.DictReader(f))
        columns = [c for c in rows[0] if c != "timesteps"]
        assert sorted(acc.Tags()["scalars"]) == sorted(TAGS[c] for c in columns), acc.Tags()
        for c in columns:
            got = acc.Scalars(TAGS[c])
            # An evaluation's cells are empty in the rows of rollouts not evaluated: no event there.
            held = [r for r in rows if r[c] != ""]
            assert held, (run, c)
            assert [e.step for e in got] == [int(r["timesteps"]) for r in held], (run, c)
            want = [np.float32(float(r[c])) for r in held]
            assert [np.float32(e.value) for e in got] == want, (run, c)
            assert [e.wall_time for e in got] == [float(r["rollout"]) for r in held], (run, c)
            events += len(got)
        shaped = "ep_rew_unshaped_mean" in columns
        evaluated = sum(r["eval_success_rate"] != "" for r in rows) if "eval_success_rate" in columns else 0
        print(f"{run}: {len(rows)} rows, {len(columns)} scalars each{' (shaped)' if shaped else ''}"
              f"{f', {evaluated} evaluated' if evaluated else ''}: TensorBoard read what the CSV holds")
    print(f"tensorboard: {len(runs)} runs, {events} scalar events equal to their CSV logs")


if __name__ == "__main__":
    main()
