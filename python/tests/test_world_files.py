"""Worlds read from their files (`world NAME in "FILE.py"`): the command line steps them in worker
processes (`btc.host`), trains them with btc's PPO, and gives the numbers the package gives; their
failures are errors that name the world, not crashes."""

import filecmp
import json
import os
import subprocess
import sys

import pytest

import btc

FAULTY = '''
import btc


class Filed(btc.World):
    vocabulary = btc.Vocabulary(
        name="filed",
        version="1",
        sensors=[btc.Sensor("done", "bool"), btc.Sensor("t")],
        skills=[btc.Skill("work")],
        primitive_actions=["work", "rest"],
        observation=["t"],
    )

    @staticmethod
    def check_scenario(s):
        if s.get("mode") not in ("fine", "raise", "nan", "print"):
            raise btc.ScenarioError("`mode` is fine, raise, nan or print", "mode")

    def __init__(self, scenario, seed):
        self.t = 0
        self.mode = scenario["mode"]

    def sensors(self):
        if self.mode == "nan" and self.t > 2:
            return [float("nan"), float(self.t)]
        return [float(self.t >= 5), float(self.t)]

    def act(self, skill, arg):
        return 0

    def observe(self, skill, arg):
        return [float(self.t)]

    def step(self, control):
        self.t += 1
        if self.mode == "print":
            print("a world's own output", self.t)
        if self.mode == "raise" and self.t > 3:
            raise ArithmeticError("the world broke")


btc.register_world(Filed)
'''

TREE = """world filed in "filed.py"
condition done = done
goal done
action work { post: done run: work() }
learn { action work { max_steps = 50 } }
"""


@pytest.fixture()
def filed(tmp_path):
    (tmp_path / "filed.py").write_text(FAULTY)
    (tmp_path / "t.bts").write_text(TREE)
    for mode in ("fine", "raise", "nan", "print", "other"):
        (tmp_path / f"{mode}.ron").write_text(f'(name: "{mode}", max_steps: 100, mode: "{mode}")')
    return tmp_path


def command(btc_bin, *args, cwd=None):
    env = dict(os.environ, BTC_PYTHON=sys.executable)
    return subprocess.run([btc_bin, *map(str, args)], cwd=cwd, capture_output=True, text=True, env=env)


def test_the_command_line_runs_a_world_file_as_the_package_runs_it(repo, btc_bin, corridor):
    tree = repo / "python/examples/corridor.bts"
    assert 'world corridor in "corridor.py"' in tree.read_text()
    for config, seed in [("scripted", 0), ("scripted", 7)]:
        done = command(btc_bin, "run", tree, "--scenario", 1, "--episodes", 150, "--seed", seed, "--config", config, "--format", "json")
        assert done.returncode == 0, done.stderr
        rows = btc.run(btc.compile(tree), scenario=1, episodes=150, seed=seed, config=config)
        assert json.loads(done.stdout)["rows"] == rows
        # The world's own figures: every episode that reached the exit opened the door first.
        door, cells = rows[0]["figures"]
        assert (door["name"], door["kind"], cells["name"], cells["kind"]) == ("door_opened", "share", "cells_to_exit", "mean")
        assert door["value"] >= rows[0]["success_pct"] > 0 and cells["value"] > 0
        assert door["ci95"][0] <= door["value"] <= door["ci95"][1]
    text = command(btc_bin, "run", tree, "--scenario", 1, "--episodes", 150, "--config", "scripted").stdout
    assert "world's figures" in text and "door_opened" in text and "cells_to_exit" in text
    checked = command(btc_bin, "check", tree)
    assert checked.returncode == 0, checked.stderr


def test_btc_train_trains_a_world_file_with_btcs_ppo_the_same_bytes_from_the_same_seed(repo, tmp_path, corridor):
    tree = repo / "python/examples/corridor.bts"
    one = btc.train(tree, config="nr_ee", timesteps=4096, seed=5, restarts=2, jobs=1, out=tmp_path / "one")
    two = btc.train(btc.compile(tree), config="nr_ee", timesteps=4096, seed=5, restarts=2, jobs=2, out=tmp_path / "two")
    names = sorted(p.name for p in one.policies)
    assert names == ["cross.nr_ee.btp", "cross.nr_ee.r0.btp", "cross.nr_ee.r1.btp"]
    assert names == sorted(p.name for p in two.policies)
    for p in one.policies:
        assert filecmp.cmp(p, tmp_path / "two" / p.name, shallow=False), p.name
    assert "cross" in one.summary and "(kept)" in one.summary
    # Over the two runs, each of the world's figures is the mean of the runs' own.
    over = btc.run_over_runs(tree, 1, episodes=60, seed=2, config="nr_ee", policies=one.out, restarts=2)
    (c,) = over["configs"]
    for i, spread in enumerate(c["figures_over_runs"]):
        values = [r["figures"][i]["value"] for r in c["runs"]]
        assert spread["figure"] == c["runs"][0]["figures"][i]["name"]
        assert spread["mean"] == pytest.approx(sum(values) / 2, abs=1e-3)
        assert (spread["min"], spread["max"]) == (min(values), max(values))
    assert [s["figure"] for s in c["figures_over_runs"]] == ["door_opened", "cells_to_exit"]
    # Another seed trains another policy.
    other = btc.train(tree, config="nr_ee", timesteps=4096, seed=6, restarts=1, out=tmp_path / "other")
    assert not filecmp.cmp(other.policies[0], one.policies[0], shallow=False)


def test_a_world_files_sweep_trained_job_by_job_and_merged_is_the_whole_sweeps_bytes(repo, tmp_path, btc_bin, corridor):
    # The sweep machinery (plan, job, merge) on a world read from its file, as on embedded ones.
    tree = repo / "python/examples/corridor.bts"
    args = ["train", tree, "--config", "nr_ee", "--timesteps", 4096, "--seed", 5, "--restarts", 2]
    whole = command(btc_bin, *args, "--jobs", 2, "--out", tmp_path / "whole")
    assert whole.returncode == 0, whole.stderr
    plan = command(btc_bin, *args, "--plan", "--out", tmp_path / "jobs")
    jobs = [json.loads(line) for line in plan.stdout.splitlines()]
    assert [j["restart"] for j in jobs] == [0, 1]
    for j in jobs:
        done = command(btc_bin, *args, "--job", j["job"], "--out", tmp_path / f"job{j['job']}")
        assert done.returncode == 0, done.stderr
    merged = command(btc_bin, *args, "--merge", tmp_path / "job0", tmp_path / "job1", "--out", tmp_path / "merged")
    assert merged.returncode == 0, merged.stderr
    files = sorted(p.name for p in (tmp_path / "whole").iterdir() if not p.name.startswith("."))
    assert "cross.nr_ee.btp" in files and "cross.svg" in files
    assert files == sorted(p.name for p in (tmp_path / "merged").iterdir() if not p.name.startswith("."))
    for name in files:
        assert filecmp.cmp(tmp_path / "whole" / name, tmp_path / "merged" / name, shallow=False), name


def test_a_policy_trained_on_the_world_file_runs_the_same_in_this_process(repo, tmp_path, btc_bin, corridor):
    tree = repo / "python/examples/corridor.bts"
    t = btc.train(tree, config="nr_ee", timesteps=4096, out=tmp_path / "p")
    rows = btc.run(btc.compile(tree), scenario=1, episodes=200, seed=3, config="nr_ee", policies=t.out)
    done = command(btc_bin, "run", tree, "--scenario", 1, "--episodes", 200, "--seed", 3, "--config", "nr_ee", "--policies", t.out, "--format", "json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["rows"] == rows


def test_a_world_file_that_fails_is_an_error_naming_the_world(filed, btc_bin):
    fine = command(btc_bin, "run", "t.bts", "--scenario", "fine.ron", "--episodes", 5, "--config", "scripted", cwd=filed)
    assert fine.returncode == 0, fine.stderr
    assert "100.0%" in fine.stdout
    printed = command(btc_bin, "run", "t.bts", "--scenario", "print.ron", "--episodes", 3, "--config", "scripted", "--format", "json", cwd=filed)
    assert printed.returncode == 0, printed.stderr
    assert json.loads(printed.stdout)["rows"][0]["success_pct"] == 100.0
    assert "a world's own output" in printed.stderr
    broke = command(btc_bin, "run", "t.bts", "--scenario", "raise.ron", "--episodes", 5, "--config", "scripted", cwd=filed)
    assert broke.returncode == 1
    assert "error: world `filed`" in broke.stderr and "ArithmeticError: the world broke" in broke.stderr
    assert "in `step`" in broke.stderr and "panicked" not in broke.stderr
    nan = command(btc_bin, "run", "t.bts", "--scenario", "nan.ron", "--episodes", 1, "--config", "scripted", cwd=filed)
    assert nan.returncode == 1
    assert "`sensors()` returned NaN for `done` at tick 3" in nan.stderr
    refused = command(btc_bin, "run", "t.bts", "--scenario", "other.ron", "--episodes", 1, "--config", "scripted", cwd=filed)
    assert refused.returncode == 1
    assert "other.ron:1:" in refused.stderr and "`mode` is fine, raise, nan or print" in refused.stderr
    with pytest.raises(btc.TrainError, match="the world broke"):
        (filed / "l.bts").write_text(TREE.replace("max_steps = 50", 'max_steps = 50 scenario = "raise.ron"'))
        btc.train(filed / "l.bts", timesteps=256, out=filed / "out")


def test_a_world_file_that_cannot_be_read_is_a_compile_error_at_its_name(filed, btc_bin):
    cases = {
        'world filed in "missing.py"': "cannot read world `filed` from",
        'world other in "filed.py"': "registered no world named `other`",
        'world minecraft in "filed.py"': "world `minecraft` is built into btc",
    }
    for line, message in cases.items():
        (filed / "bad.bts").write_text(TREE.replace('world filed in "filed.py"', line))
        done = command(btc_bin, "check", "bad.bts", cwd=filed)
        assert done.returncode == 1, line
        assert "E0013" in done.stderr and message in done.stderr, done.stderr
        assert "bad.bts:1:" in done.stderr
    (filed / "broken.py").write_text("import btc\nraise RuntimeError('no world today')\n")
    (filed / "bad.bts").write_text(TREE.replace("filed.py", "broken.py"))
    done = command(btc_bin, "check", "bad.bts", cwd=filed)
    assert done.returncode == 1 and "RuntimeError: no world today" in done.stderr
