"""A world written in Python: registered, compiled against, run, trained on through the env."""

import importlib.util

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import btc


def test_registered_world_compiles_and_runs(repo, corridor):
    assert "corridor" in btc.worlds()
    p = btc.compile(repo / "python/examples/corridor.bts")
    assert p.world == "corridor"
    assert p.action("cross")["acc"] == ["clear"]
    a = btc.run(p, 1, episodes=100, seed=5, config="scripted")
    b = btc.run(p, 1, episodes=100, seed=5, config="scripted")
    assert a == b
    row = a[0]
    assert 0 < row["success_pct"] < 100 and row["death_pct"] > 0, "the scripted cross bumps into the cleaner at times"
    c = btc.run(p, 1, episodes=100, seed=6, config="scripted")
    assert c != a


def test_a_good_policy_beats_the_script(repo, corridor):
    from test_env import cautious

    p = btc.compile(repo / "python/examples/corridor.bts")
    scripted = btc.run(p, 1, episodes=200, config="scripted")[0]
    learned = btc.run(p, 1, episodes=200, config="nr_ee", policies={"cross": cautious})[0]
    assert learned["success_pct"] > scripted["success_pct"]
    assert learned["violation_episodes_pct"] < scripted["violation_episodes_pct"]


def test_env_of_a_python_world_passes_the_checker(repo, corridor):
    p = btc.compile(repo / "python/examples/corridor.bts")
    env = btc.make_env(p, "cross", "nr_ee", render_mode="ansi")
    check_env(env)
    assert "R" in env.render(), "the Python world's own render"
    vec = btc.make_vec_env(p, "cross", "nr_ee", 3, seed=0)
    obs, _ = vec.reset()
    assert obs.shape == (3, 6)
    obs, rew, te, tr, _ = vec.step(np.array([2, 2, 2]))
    assert rew.shape == (3,)


def test_compile_errors_name_the_python_worlds_vocabulary(repo, corridor, tmp_path):
    f = tmp_path / "bad.bts"
    f.write_text("world corridor\ncondition c = at(kitchen)\ngoal c\naction a { post: c run: fly() }\n")
    with pytest.raises(btc.CompileError) as e:
        btc.compile(f)
    codes = {d.code for d in e.value.diagnostics}
    assert len(codes) >= 2
    assert "door" in e.value.rendered, "the hint lists the world's own nouns"


def test_registration_is_checked(corridor):
    def vocab(**over):
        v = dict(
            name="tmp_world",
            version="1",
            sensors=[btc.Sensor("x")],
            skills=[btc.Skill("s")],
            primitive_actions=["a"],
            observation=["x"],
        )
        v.update(over)
        return btc.Vocabulary(**v)

    def world(v):
        return type("W", (btc.World,), {"vocabulary": v})

    with pytest.raises(ValueError, match="registered already"):
        btc.register_world(corridor.Corridor)
    with pytest.raises(ValueError, match="not a name"):
        btc.register_world(world(vocab(sensors=[btc.Sensor("not a name")])))
    with pytest.raises(ValueError, match="keyword of the .bts language"):
        btc.register_world(world(vocab(sensors=[btc.Sensor("true")])))
    with pytest.raises(ValueError, match="keyword of the .bts language"):
        btc.register_world(world(vocab(name="world")))
    with pytest.raises(ValueError, match="type"):
        btc.register_world(world(vocab(sensors=[btc.Sensor("x", "text")])))
    with pytest.raises(ValueError, match="noun list"):
        btc.register_world(world(vocab(sensors=[btc.Sensor("x", param="places")])))
    with pytest.raises(ValueError, match="primitive actions"):
        btc.register_world(world(vocab(primitive_actions=[])))
    with pytest.raises(ValueError, match="two sensors"):
        btc.register_world(world(vocab(sensors=[btc.Sensor("x"), btc.Sensor("x")])))
    with pytest.raises(TypeError):
        btc.register_world(object)
    # Every problem at once, as the library's registry lists them.
    with pytest.raises(ValueError) as e:
        btc.register_world(
            world(
                vocab(
                    name="tmp_many",
                    sensors=[btc.Sensor("x"), btc.Sensor("x"), btc.Sensor("goal")],
                    skills=[btc.Skill("bad name")],
                    primitive_actions=[],
                )
            )
        )
    text = str(e.value)
    assert text.startswith("world `tmp_many` cannot be registered: 4 problems"), text
    for want in ["a sensor `goal` is a keyword", "a skill `bad name` is not a name", "two sensors are called `x`", "0 primitive actions"]:
        assert want in text, text
    assert "tmp_many" not in btc.worlds(), "a refused world is not registered"


def test_a_process_registers_any_number_of_worlds(repo, corridor, tmp_path):
    """Twenty copies of the corridor under names of their own, each compiled and run: each tree
    runs in its own registration, and all agree, since they are the same world."""
    import dataclasses
    import shutil

    source = (repo / "python/examples/corridor.bts").read_text()
    rows = []
    for i in range(20):
        name = f"corridor_copy{i}"
        cls = type(f"Copy{i}", (corridor.Corridor,), {"vocabulary": dataclasses.replace(corridor.Corridor.vocabulary, name=name)})
        btc.register_world(cls)
        (tmp_path / f"{name}.bts").write_text(source.replace("world corridor", f"world {name}"))
        (tmp_path / "scenarios" / name).mkdir(parents=True)
        shutil.copy(repo / "python/examples/scenarios/corridor/1.ron", tmp_path / "scenarios" / name / "1.ron")
    for i in range(20):
        p = btc.compile(tmp_path / f"corridor_copy{i}.bts")
        assert p.world == f"corridor_copy{i}"
        rows.append(btc.run(p, 1, episodes=20, seed=3, config="scripted")[0])
    assert all(r == rows[0] for r in rows), rows
    assert {f"corridor_copy{i}" for i in range(20)} <= set(btc.worlds())


class Faulty(btc.World):
    """Raises from `step` after a few ticks, or returns too few sensors."""

    vocabulary = btc.Vocabulary(
        name="faulty",
        version="1",
        sensors=[btc.Sensor("done", "bool"), btc.Sensor("t")],
        skills=[btc.Skill("work")],
        primitive_actions=["work", "rest"],
        observation=["t"],
    )

    def __init__(self, scenario, seed):
        self.t = 0
        self.mode = scenario["mode"]

    def sensors(self):
        if self.mode == "short" and self.t > 2:
            return [0.0]
        if self.mode == "nan" and self.t > 2:
            return [float("nan"), float(self.t)]
        return [0.0, float(self.t)]

    def act(self, skill, arg):
        return 0

    def observe(self, skill, arg):
        if self.mode == "inf" and self.t > 2:
            return [float("inf")]
        return [float(self.t)]

    def step(self, control):
        self.t += 1
        if self.mode == "raise" and self.t > 3:
            raise ArithmeticError("the world broke")


class OutOfBounds(btc.World):
    """Declares its observation in [0, 1] and leaves it at tick 3."""

    vocabulary = btc.Vocabulary(
        name="out_of_bounds",
        version="1",
        sensors=[btc.Sensor("done", "bool")],
        skills=[btc.Skill("work")],
        primitive_actions=["work"],
        observation=["t/2", "zero"],
        observation_bounds=[(0.0, 1.0), (0.0, 0.0)],
    )

    def __init__(self, scenario, seed):
        self.t = 0

    def sensors(self):
        return [0.0]

    def act(self, skill, arg):
        return 0

    def observe(self, skill, arg):
        return [self.t / 2, 0.0]

    def step(self, control):
        self.t += 1


def test_a_world_declares_its_observations_bounds(tmp_path):
    btc.register_world(OutOfBounds)
    (tmp_path / "t.bts").write_text(
        "world out_of_bounds\ncondition done = done\ngoal done\n"
        "action work { post: done run: work() }\nlearn { action work { max_steps = 50 } }\n"
    )
    (tmp_path / "1.ron").write_text('(name: "one", max_steps: 100)')
    p = btc.compile(tmp_path / "t.bts")
    env = btc.make_env(p, "work", "default", scenario=str(tmp_path / "1.ron"))
    assert env.observation_space == gym.spaces.Box(np.array([0, 0], np.float32), np.array([1, 0], np.float32))
    env.reset()
    with pytest.raises(ValueError, match=r"returned 1.5 at index 0 \(`t/2`\), outside the bounds \[0, 1\]"):
        for _ in range(5):
            env.step(0)
    bad = btc.Vocabulary(
        name="few_bounds", version="1", sensors=[btc.Sensor("x")], skills=[btc.Skill("s")],
        primitive_actions=["a"], observation=["x", "y"], observation_bounds=[(0, 1)],
    )
    with pytest.raises(ValueError, match="one pair per entry"):
        btc.register_world(type("W", (btc.World,), {"vocabulary": bad}))
    for wrong in ([(1, 0), (0, 1)], [(float("nan"), 1), (0, 1)]):
        v = btc.Vocabulary(
            name="wrong_bounds", version="1", sensors=[btc.Sensor("x")], skills=[btc.Skill("s")],
            primitive_actions=["a"], observation=["x", "y"], observation_bounds=wrong,
        )
        with pytest.raises(ValueError, match="low must be at most high"):
            btc.register_world(type("W", (btc.World,), {"vocabulary": v}))


def test_a_world_that_raises_raises_from_btc(tmp_path):
    btc.register_world(Faulty)
    (tmp_path / "t.bts").write_text(
        "world faulty\ncondition done = done\ngoal done\n"
        "action work { post: done run: work() }\nlearn { action work { max_steps = 50 } }\n"
    )
    p = btc.compile(tmp_path / "t.bts")
    for mode, error, match in [("raise", ArithmeticError, "the world broke"), ("short", ValueError, "slots")]:
        s = tmp_path / f"{mode}.ron"
        s.write_text(f'(name: "{mode}", max_steps: 100, mode: "{mode}")')
        with pytest.raises(error, match=match):
            btc.run(p, str(s), episodes=10, config="scripted")
        env = btc.make_env(p, "work", "default", scenario=str(s))
        env.reset()
        with pytest.raises(error, match=match):
            for _ in range(10):
                env.step(0)
    # A NaN sensor (which a boolean sensor would read as true) and an infinite observation are
    # errors naming the world, what it returned and when.
    nan = tmp_path / "nan.ron"
    nan.write_text('(name: "nan", max_steps: 100, mode: "nan")')
    with pytest.raises(ValueError, match=r"world `faulty`: `sensors\(\)` returned NaN for `done` at tick 3"):
        btc.run(p, str(nan), episodes=1, config="scripted")
    inf = tmp_path / "inf.ron"
    inf.write_text('(name: "inf", max_steps: 100, mode: "inf")')
    env = btc.make_env(p, "work", "default", scenario=str(inf))
    env.reset()
    with pytest.raises(ValueError, match="observations must be finite"):
        for _ in range(10):
            env.step(0)
    bad = tmp_path / "bad.ron"
    bad.write_text('(name: "x", mode: "raise")')
    with pytest.raises(ValueError, match="max_steps"):
        btc.run(p, str(bad), episodes=1, config="scripted")


def test_scenarios_are_checked_where_they_are_read(repo, corridor, tmp_path):
    p = btc.compile(repo / "python/examples/corridor.bts")
    good = (repo / "python/examples/scenarios/corridor/1.ron").read_text()
    cases = [
        (good.replace("cleaner_every: 2", "cleaner_every: 0"), "S0010", "cleaner_every"),
        (good.replace("    door: 8,\n", ""), "S0010", "`door`"),
        (good.replace("max_steps: 300", "max_steps: 0"), "S0010", "max_steps"),
        (good.replace("max_steps: 300", "max_steps: 2.5"), "S0010", "whole number"),
        (good.replace('name: "sweep",', ""), "S0003", "name"),
        (good.replace("(12, 20)", "(12, 20"), "S0001", ""),
    ]
    for i, (text, code, words) in enumerate(cases):
        f = tmp_path / f"{i}.ron"
        f.write_text(text)
        with pytest.raises(ValueError) as e:
            btc.run(p, f, episodes=1, config="scripted")
        msg = str(e.value)
        assert f"[{code}]" in msg and words in msg and str(f) in msg, msg
        with pytest.raises(ValueError):
            btc.make_env(p, "cross", "nr_ee", scenario=f)
    f = tmp_path / "every.ron"
    f.write_text(good.replace("cleaner_every: 2", "cleaner_every: 0"))
    with pytest.raises(ValueError) as e:
        btc.run(p, f, episodes=1, config="scripted")
    line = next(n for n, l in enumerate(f.read_text().splitlines(), 1) if "cleaner_every" in l)
    assert f"every.ron:{line}:5:" in str(e.value), "the error points at the field"


def test_envs_of_a_python_world_run_in_subprocesses(repo, corridor):
    """Gymnasium's AsyncVectorEnv with spawned workers (as SB3's SubprocVecEnv): each worker
    unpickles the env factory, which imports the world's module before compiling the tree, and
    steps as the same envs do here."""
    import gymnasium as gym

    tree = btc.compile(repo / "python/examples/corridor.bts")
    makers = [lambda i=i: btc.make_env(tree, "cross", "nr_ee", seed=i) for i in range(2)]
    here = gym.vector.SyncVectorEnv(makers)
    there = gym.vector.AsyncVectorEnv(makers, context="spawn")
    try:
        a, _ = here.reset(seed=[3, 4])
        b, _ = there.reset(seed=[3, 4])
        np.testing.assert_array_equal(a, b)
        for t in range(40):
            actions = np.array([t % 3, (t + 1) % 3])
            ra = here.step(actions)
            rb = there.step(actions)
            for x, y in zip(ra[:4], rb[:4]):
                np.testing.assert_array_equal(x, y)
    finally:
        there.close()
        here.close()
    if importlib.util.find_spec("stable_baselines3") is not None:
        # Not in CI (SB3 pulls a 5 GB torch); run where SB3 is installed. SB3's own vector envs,
        # in this process and in spawned workers, step alike, episode ends and resets included.
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        dummy = DummyVecEnv(makers)
        sub = SubprocVecEnv(makers, start_method="spawn")
        try:
            dummy.seed(3)
            sub.seed(3)
            np.testing.assert_array_equal(dummy.reset(), sub.reset())
            dones = 0
            for t in range(100):
                actions = np.array([2, 2 if t % 4 else 1])  # forward, mostly: episodes end
                ra, rb = dummy.step(actions), sub.step(actions)
                for x, y in zip(ra[:3], rb[:3]):
                    np.testing.assert_array_equal(x, y)
                dones += int(ra[2].sum())
            assert dones > 0, "episodes ended, and the workers reset as this process did"
        finally:
            sub.close()
            dummy.close()


class Reentrant(btc.World):
    """Steps, from inside its own `step`, the env that is stepping it (when one is set)."""

    vocabulary = btc.Vocabulary(
        name="reentrant",
        version="1",
        sensors=[btc.Sensor("done", "bool"), btc.Sensor("t")],
        skills=[btc.Skill("work")],
        primitive_actions=["work", "rest"],
        observation=["t"],
    )
    env = None

    def __init__(self, scenario, seed):
        self.t = 0

    def sensors(self):
        return [0.0, float(self.t)]

    def act(self, skill, arg):
        return 0

    def observe(self, skill, arg):
        return [float(self.t)]

    def step(self, control):
        self.t += 1
        # Python code between calls: the interpreter may switch threads here.
        sum(range(2000))
        if Reentrant.env is not None:
            Reentrant.env.step(0)


def test_threads_are_treated_alike_for_every_world(repo, corridor, tmp_path):
    """Two threads stepping one env take turns, for an embedded world and for Python worlds
    alike; a world that steps its own env from inside a step is told so."""
    import threading

    btc.register_world(Reentrant)
    (tmp_path / "t.bts").write_text(
        "world reentrant\ncondition done = done\ngoal done\n"
        "action work { post: done run: work() }\nlearn { action work { max_steps = 1000000 } }\n"
    )
    (tmp_path / "s.ron").write_text('(name: "s", max_steps: 1000000)')
    cases = [
        btc.make_env(repo / "trees/minecraft.bts", "chase_cow", "nr_ee"),
        btc.make_env(repo / "python/examples/corridor.bts", "cross", "nr_ee"),
        btc.make_env(tmp_path / "t.bts", "work", "default", scenario=str(tmp_path / "s.ron")),
    ]
    for env in cases:
        env.reset(seed=1)
        errors = []

        def stepper():
            try:
                for _ in range(300):
                    _, _, terminated, truncated, _ = env.step(0)
                    if terminated or truncated:
                        env.reset()
            except Exception as e:  # noqa: BLE001 - the test reports whatever a thread met
                errors.append(e)

        threads = [threading.Thread(target=stepper) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert errors == [], f"{env}: {errors}"
    env = cases[2]
    Reentrant.env = env
    try:
        with pytest.raises(RuntimeError, match="from inside one of their own steps"):
            env.step(0)
    finally:
        Reentrant.env = None
