"""btc.run: the CLI's numbers, from .btp policies and from Python callables."""

import json

import pytest

import btc


@pytest.mark.parametrize(
    "tree,scenario,config,episodes,seed",
    [
        ("trees/minecraft.bts", 1, "all", 300, 0),
        ("trees/minecraft.bts", 2, "nr_ee", 200, 9),
        ("trees/warehouse.bts", 2, "all", 200, 4),
    ],
)
def test_rows_are_the_cli_json(repo, cli, tree, scenario, config, episodes, seed):
    rows = btc.run(repo / tree, scenario, episodes=episodes, seed=seed, config=config)
    out = cli("run", tree, "--scenario", scenario, "--episodes", episodes, "--seed", seed, "--config", config, "--format", "json")
    assert rows == json.loads(out)["rows"]
    assert json.dumps(rows) == json.dumps(json.loads(out)["rows"]), "same numbers, same field order"


def test_greedy_and_max_steps_are_the_cli_flags(repo, cli):
    rows = btc.run(repo / "trees/minecraft.bts", 1, episodes=100, config="nr_ee", greedy=True, max_steps=150)
    out = cli("run", "trees/minecraft.bts", "--scenario", 1, "--episodes", 100, "--config", "nr_ee", "--greedy", "--max-steps", 150, "--format", "json")
    assert rows == json.loads(out)["rows"]


def test_callable_policies_run_deterministically(repo):
    p = btc.compile(repo / "trees/minecraft.bts")
    calls = []

    def forward(obs):
        calls.append(obs.shape)
        return 0

    a = btc.run(p, 2, episodes=20, config="nr_ee", policies={"chase_cow": forward, "defeat_hostile": lambda o: 1})
    b = btc.run(p, 2, episodes=20, config="nr_ee", policies={"chase_cow": forward, "defeat_hostile": lambda o: 1})
    assert a == b and a[0]["config"] == "nr_ee"
    assert calls and all(s == (137,) for s in calls), "a callable gets the observation as a float32 array"


def test_callables_and_btp_policies_act_together(repo, cli):
    """A callable for one learned action, the shipped .btp policy for the other: where the callable
    is the .btp policy's own greedy choice, the numbers are the CLI's with --greedy."""
    p = btc.compile(repo / "trees/minecraft.bts")
    with pytest.raises(ValueError, match="no trained policy for defeat_hostile"):
        btc.run(p, 1, episodes=5, config="nr_ee", policies={"chase_cow": lambda o: 0}, policy_dir=repo / "target")
    chase = btc.Policy(repo / "policies/minecraft/chase_cow.nr_ee.btp")
    assert chase.meta["action"] == "chase_cow" and chase.meta["config"] == "nr_ee"
    for scenario in (1, 2):
        rows = btc.run(p, scenario, episodes=100, seed=3, config="nr_ee", policies={"chase_cow": chase}, greedy=True)
        out = cli("run", "trees/minecraft.bts", "--scenario", scenario, "--episodes", 100, "--seed", 3, "--config", "nr_ee", "--greedy", "--format", "json")
        assert rows == json.loads(out)["rows"]


def test_callable_policies_are_checked(repo):
    p = btc.compile(repo / "trees/minecraft.bts")
    with pytest.raises(ValueError, match="not a learned action"):
        btc.run(p, 1, episodes=5, config="nr_ee", policies={"eat_cow": lambda o: 0})
    with pytest.raises(ValueError, match="one configuration"):
        btc.run(p, 1, episodes=5, policies={"chase_cow": lambda o: 0})
    with pytest.raises(ValueError, match="outside the action space"):
        btc.run(p, 2, episodes=5, config="nr_ee", policies={"chase_cow": lambda o: 99, "defeat_hostile": lambda o: 0})

    class Boom(Exception):
        pass

    def boom(obs):
        raise Boom("from the policy")

    with pytest.raises(Boom, match="from the policy"):
        btc.run(p, 2, episodes=5, config="nr_ee", policies={"chase_cow": boom, "defeat_hostile": boom})


def test_missing_policies_are_warnings_or_errors(repo, tmp_path):
    with pytest.warns(UserWarning, match="no trained policy"):
        rows = btc.run(repo / "trees/minecraft.bts", 1, episodes=10, policies=tmp_path)
    assert [r["config"] for r in rows] == ["scripted"]
    with pytest.raises(ValueError, match="no trained policy"):
        btc.run(repo / "trees/minecraft.bts", 1, episodes=10, config="nr_ee", policies=tmp_path)
    with pytest.raises(ValueError, match="unknown configuration"):
        btc.run(repo / "trees/minecraft.bts", 1, episodes=10, config="nope")
    with pytest.raises(ValueError, match="episodes must be between 1 and 1000000000, got 0"):
        btc.run(repo / "trees/minecraft.bts", 1, episodes=0)
    with pytest.raises(ValueError, match="episodes must be between 1 and 1000000000, got -3"):
        btc.run(repo / "trees/minecraft.bts", 1, episodes=-3)


@pytest.mark.parametrize("threads", ["embedded", "python"])
def test_ctrl_c_ends_a_run_promptly(repo, corridor, threads):
    """SIGINT during btc.run raises KeyboardInterrupt within a second or two, for the embedded
    worlds (rayon's threads) and for a Python world (one thread calling back into Python)."""
    import os
    import signal
    import threading
    import time

    if threads == "embedded":
        tree, scenario = repo / "trees/minecraft.bts", 2
    else:
        tree, scenario = repo / "python/examples/corridor.bts", 1
    # Python leaves SIGINT ignored when it starts with it ignored (a job started in the background
    # by a shell without job control, as `nohup CMD &` is): the signal would never arrive and the run
    # would go on for its ten million episodes. A user's Ctrl-C reaches Python's own handler.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            btc.run(tree, scenario, episodes=10_000_000, config="scripted")
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)
    took = time.monotonic() - start
    assert took < 6.0, f"{took:.1f} s"
    # The request is forgotten: the next run gives its result.
    assert btc.run(repo / "trees/minecraft.bts", 1, episodes=3, config="scripted")


def test_run_over_runs_gives_each_training_run_on_the_same_episodes(repo, tmp_path):
    """Each run's row is what `btc.run` gives with that restart's policies in the kept ones'
    place; each figure over the runs is their mean, with its range."""
    import shutil

    tree = repo / "trees/minecraft.bts"
    out = btc.run_over_runs(tree, 2, episodes=20, seed=4, config="nr_ee")
    assert out["episodes"] == 20 and out["seed"] == 4
    [c] = out["configs"]
    assert c["config"] == "nr_ee"
    assert [r["config"] for r in c["runs"]] == ["nr_ee.r0", "nr_ee.r1", "nr_ee.r2"]
    for r, row in enumerate(c["runs"]):
        for action in ("chase_cow", "defeat_hostile"):
            shutil.copy(repo / f"policies/minecraft/{action}.nr_ee.r{r}.btp", tmp_path / f"{action}.nr_ee.btp")
        [alone] = btc.run(tree, 2, episodes=20, seed=4, config="nr_ee", policies=tmp_path)
        assert {**alone, "config": row["config"]} == row
    for s in c["over_runs"]:
        xs = [r[s["figure"]] for r in c["runs"] if r[s["figure"]] is not None]
        assert s["runs"] == len(xs)
        assert abs(s["mean"] - sum(xs) / len(xs)) < 2e-3, s
        assert s["min"] == min(xs) and s["max"] == max(xs), s
    with pytest.raises(ValueError, match="the scripted configuration trains nothing"):
        btc.run_over_runs(tree, 2, episodes=20, config="scripted")
    # `restarts=K`: runs 0 to K-1, whatever the learn block says (minecraft's says 3; five ship).
    five = btc.run_over_runs(tree, 2, episodes=20, seed=4, config="nr_ee", restarts=5)
    [c5] = five["configs"]
    assert [r["config"] for r in c5["runs"]] == [f"nr_ee.r{r}" for r in range(5)]
    assert c5["runs"][:3] == c["runs"]
    with pytest.raises(ValueError, match="2 to 100 training runs"):
        btc.run_over_runs(tree, 2, episodes=20, config="nr_ee", restarts=1)


@pytest.mark.parametrize(
    "tree,scenario,seed",
    [("trees/minecraft.bts", 2, 0), ("trees/minecraft.bts", 1, 7), ("trees/warehouse.bts", 2, 3)],
)
def test_analyze_is_the_cli_json(repo, cli, tree, scenario, seed):
    a = btc.analyze(repo / tree, scenario, episodes=50, seed=seed)
    out = cli("analyze", tree, "--scenario", scenario, "--episodes", 50, "--seed", seed, "--format", "json")
    assert json.dumps(a) == json.dumps(json.loads(out)), "same figures, same field order"
    top = a["configs"][0]["learn"][0]
    want = {1: "defeat_hostile", 2: "chase_cow"}[scenario] if "minecraft" in tree else "drive_to_zone"
    assert top["action"] == want
    # The tree learns it already: no block to paste (pasted, it would be E0030).
    assert top["learned"] and top["learn"] == ""
    offered = [k for k in a["configs"][0]["learn"] if not k["learned"]]
    assert all(k["learn"].startswith("learn {\n    action " + k["action"]) for k in offered)


def test_analyze_html_is_the_cli_page(repo, cli):
    page = btc.analyze_html(repo / "trees/minecraft.bts", 2, episodes=10, replay=[0, 4])
    out = cli("analyze", "trees/minecraft.bts", "--scenario", 2, "--episodes", 10, "--format", "html", "--replay", 0, 4)
    assert page == out
    with pytest.raises(ValueError, match="episodes 0 to 9"):
        btc.analyze_html(repo / "trees/minecraft.bts", 2, episodes=10, replay=[10])


def test_analyze_a_python_world(repo, corridor):
    p = btc.compile(repo / "python/examples/corridor.bts")
    a = btc.analyze(p, 1, episodes=20)
    c = a["configs"][0]
    assert c["ended"]["success"] + c["ended"]["outcome"] + c["ended"]["step_limit"] == 20
    ran = sum(x["ticks"] for x in c["actions"])
    assert 0 < ran <= c["ticks"]
    assert a == btc.analyze(p, 1, episodes=20), "the same seed, the same figures"


def test_a_python_world_draws_itself_in_the_replay(repo, corridor):
    p = btc.compile(repo / "python/examples/corridor.bts")
    page = btc.analyze_html(p, 1, episodes=3, replay=[1])
    data = json.loads(page[page.index('id="data">') + 10:page.index("</script>", page.index('id="data">'))])
    (replay,) = data["replays"]
    assert any(s["fill"] == "#963" for s in replay["backdrop"]), "the door"
    agents = [next(s for s in t["shapes"] if s.get("label") == "agent") for t in replay["ticks"]]
    assert agents and all(s["kind"] == "rect" for s in agents)
    assert len({s["x"] for s in agents}) > 1, "the robot moves"
