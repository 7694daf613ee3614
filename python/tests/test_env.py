"""Gymnasium environments: the checker, determinism, the vector env, rewards and ends as Definition 6 says."""

import importlib.util
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import btc

CASES = [
    ("trees/minecraft.bts", "chase_cow", "nr_ee"),
    ("trees/minecraft.bts", "chase_cow", "standard"),
    ("trees/minecraft.bts", "defeat_hostile", "end_episode"),
    ("trees/warehouse.bts", "drive_to_zone", "nr_ee"),
]


@pytest.fixture(scope="module")
def programs(repo):
    return {t: btc.compile(repo / t) for t in {c[0] for c in CASES}}


def spec_of(p, action, config):
    return next(s for s in p.specs["specs"] if s["action"] == action and s["config"] == config)


@pytest.mark.parametrize("tree,action,config", CASES)
def test_gymnasium_check_env(programs, tree, action, config):
    env = btc.make_env(programs[tree], action, config, seed=0, render_mode="ansi")
    # Without a warning: bounded observations, a render fps, a spec (through which the checker
    # makes the env again in every render mode).
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []
    assert env.render().strip()
    spec = spec_of(programs[tree], action, config)
    assert env.observation_space.shape == (spec["observation"]["size"],)
    assert env.action_space.n == spec["action_space"]["discrete"]


@pytest.mark.parametrize("tree,action,config", CASES)
def test_observations_lie_within_the_worlds_bounds(programs, tree, action, config):
    env = btc.make_env(programs[tree], action, config, seed=3)
    space = env.observation_space
    assert np.isfinite(space.low).all() and np.isfinite(space.high).all()
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(1500):
        assert space.contains(obs), (obs.min(), obs.max())
        obs, _, te, tr, _ = env.step(int(rng.integers(env.action_space.n)))
        if te or tr:
            obs, _ = env.reset()
    vec = btc.make_vec_env(programs[tree], action, config, 2)
    assert vec.single_observation_space == space


def test_every_env_has_a_spec_that_makes_it_again(programs):
    p = programs["trees/minecraft.bts"]
    env = btc.make_env(p, "chase_cow", "nr_ee", seed=2)
    assert env.spec.id == "btc/LearnedAction-v0"
    again = env.spec.make()
    np.testing.assert_array_equal(again.reset(seed=4)[0], env.reset(seed=4)[0])
    made = gym.make("btc/LearnedAction-v0", tree=p, action="chase_cow", config="nr_ee")
    assert made.spec.id == env.spec.id and made.spec.kwargs["action"] == "chase_cow"
    assert btc.make_vec_env(p, "chase_cow", "nr_ee", 2).spec.id == env.spec.id


@pytest.mark.parametrize("tree,action,config", [CASES[0], CASES[3]])
def test_rgb_array_frames_record_a_video(programs, tree, action, config, tmp_path):
    import imageio.v2 as imageio

    env = btc.make_env(programs[tree], action, config, seed=1, render_mode="rgb_array")
    env.reset(seed=1)
    first = env.render()
    assert first.dtype == np.uint8 and first.ndim == 3 and first.shape[2] == 3
    assert first.shape[0] % 2 == 0 and first.shape[1] % 2 == 0
    # The agent is drawn, in the HTML replay's colours (#14f; the warehouse's robot carrying, #028).
    assert any((first == c).all(axis=2).any() for c in ([0x11, 0x44, 0xFF], [0x00, 0x22, 0x88]))
    video = gym.wrappers.RecordVideo(
        gym.wrappers.TimeLimit(env, 30), str(tmp_path / "video"), episode_trigger=lambda e: True, disable_logger=True
    )
    video.reset(seed=1)
    steps = 0
    while True:
        _, _, te, tr, _ = video.step(0)
        steps += 1
        if te or tr:
            break
    video.close()
    files = sorted((tmp_path / "video").glob("*.mp4"))
    assert len(files) == 1, files
    reader = imageio.get_reader(files[0])
    read = [f for f in reader]
    reader.close()
    assert len(read) == steps + 1
    assert read[0].shape == first.shape


def test_gymnasium_make_builds_the_same_envs(programs):
    p = programs["trees/minecraft.bts"]
    env = gym.make("btc/LearnedAction-v0", tree=p, action="chase_cow", config="nr_ee")
    check_env(env.unwrapped, skip_render_check=True)
    np.testing.assert_array_equal(env.reset(seed=4)[0], btc.make_env(p, "chase_cow", "nr_ee").reset(seed=4)[0])
    vec = gym.make_vec(
        "btc/LearnedAction-v0", num_envs=2, vectorization_mode="vector_entry_point", tree=p, action="chase_cow", config="nr_ee"
    )
    assert isinstance(vec.unwrapped, btc.VecEnv) and vec.num_envs == 2


def rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, r, te, tr, info = env.step(a)
        out.append((obs, r, te, tr, info["acc_violated"], info["post"]))
        if te or tr:
            out.append(env.reset()[0])
    return out


def same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, tuple):
            np.testing.assert_array_equal(x[0], y[0])
            assert x[1:] == y[1:]
        else:
            np.testing.assert_array_equal(x, y)


def test_reset_with_a_seed_is_deterministic(programs):
    p = programs["trees/minecraft.bts"]
    actions = np.random.default_rng(7).integers(0, 6, 600)
    a = rollout(btc.make_env(p, "chase_cow", "nr_ee", seed=1), actions, seed=42)
    env = btc.make_env(p, "chase_cow", "nr_ee", seed=2)
    rollout(env, actions[:50], seed=3)  # whatever happened before
    b = rollout(env, actions, seed=42)
    same(a, b)
    c = rollout(env, actions, seed=43)
    assert not np.array_equal(a[0], c[0]) or any(
        not np.array_equal(x[0], y[0]) for x, y in zip(a[1:], c[1:]) if isinstance(x, tuple) and isinstance(y, tuple)
    ), "another seed, another stream of worlds"


@pytest.mark.parametrize("tree,action,config", CASES[:1] + CASES[3:])
def test_vector_env_equals_single_envs_step_for_step(programs, tree, action, config):
    n, steps = 4, 500
    p = programs[tree]
    vec = btc.make_vec_env(p, action, config, n, seed=10)
    singles = [btc.make_env(p, action, config, seed=10 + i) for i in range(n)]
    obs, _ = vec.reset()
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(obs[i], e.reset()[0])
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(steps):
        acts = rng.integers(0, vec.single_action_space.n, n)
        obs, rew, te, tr, infos = vec.step(acts)
        for i, e in enumerate(singles):
            o, r, t1, t2, info = e.step(int(acts[i]))
            assert (rew[i], te[i], tr[i]) == (np.float32(r), t1, t2)
            assert infos["acc_violated"][i] == info["acc_violated"] and infos["post"][i] == info["post"]
            if t1 or t2:
                ends += 1
                assert infos["_final_obs"][i]
                np.testing.assert_array_equal(infos["final_obs"][i], o)
                np.testing.assert_array_equal(obs[i], e.reset()[0])
            else:
                np.testing.assert_array_equal(obs[i], o)
    assert ends > 0, "the comparison crossed episode ends"


def test_step_arrays_and_the_native_buffers_are_checked(programs):
    p = programs["trees/minecraft.bts"]
    vec = btc.make_vec_env(p, "chase_cow", "nr_ee", 2, seed=0)
    vec.reset()
    rng = np.random.default_rng(3)
    for _ in range(300):
        obs, rew, flags, final_obs, _ = vec.step_arrays(rng.integers(0, 6, 2))
        for i in range(2):
            if not (flags[i, 0] or flags[i, 1]):
                np.testing.assert_array_equal(final_obs[i], obs[i])
    native, b = vec._native, vec._b
    before = b.obs.copy()
    with pytest.raises(ValueError, match="`flags` holds 4 items where 8"):
        native.step(b.actions, b.obs, b.rewards, b.shaping, np.zeros(4, np.uint8), b.final_obs)
    with pytest.raises(ValueError, match="`actions` holds 3"):
        native.step(np.zeros(3, np.int64), b.obs, b.rewards, b.shaping, b.flags, b.final_obs)
    with pytest.raises(ValueError, match="`shaping` holds 1"):
        native.step(b.actions, b.obs, b.rewards, np.zeros(1, np.float32), b.flags, b.final_obs)
    np.testing.assert_array_equal(b.obs, before)  # a refused step steps nothing
    a, _, _, _, _ = vec.step_arrays(np.array([0, 0]))
    assert a.shape == (2, 137)


def test_vector_env_reset_seeds(programs):
    p = programs["trees/minecraft.bts"]
    vec = btc.make_vec_env(p, "chase_cow", "nr_ee", 3, seed=0)
    a, _ = vec.reset(seed=5)
    b, _ = vec.reset(seed=[5, 6, 7])
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[1], btc.make_env(p, "chase_cow", "nr_ee").reset(seed=6)[0])
    with pytest.raises(ValueError):
        vec.step(np.array([0, 1, 99]))
    with pytest.raises(ValueError):
        vec.step(np.array([0.0, 1.0, 2.0]))
    with pytest.raises(ValueError):
        vec.step(np.array([0, 1]))
    with pytest.raises(ValueError):
        vec.reset(seed=[1, 2])


def cautious(obs, n=24):
    """A good policy for the corridor's `cross`: past the cleaner only while it rests."""
    pos, cleaner, heading, resting = obs[0] * n, obs[1] * n, obs[2], obs[3]
    ahead = cleaner - pos
    if resting or ahead < -1:
        return 2
    if ahead <= 2:
        return 0
    return 2 if heading > 0 else 1


SMOKE = [
    ("trees/minecraft.bts", "chase_cow", "nr_ee", None),
    ("trees/warehouse.bts", "drive_to_zone", "nr_ee", None),
    ("trees/minecraft.bts", "chase_cow", "standard", None),
    ("trees/warehouse.bts", "drive_to_zone", "neg_reward", None),
    ("python/examples/corridor.bts", "cross", "nr_ee", cautious),
    ("python/examples/corridor.bts", "cross", "standard", cautious),
]


@pytest.mark.parametrize("tree,action,config,policy", SMOKE)
def test_actions_earn_and_end_as_the_spec_says(repo, corridor, tree, action, config, policy):
    """A short training smoke test without a learner: random (or mostly good) actions, every
    reward and every end checked against the spec."""
    p = btc.compile(repo / tree)
    spec = spec_of(p, action, config)
    m_p, m_acc, m_t = (spec["reward"][k] for k in ("m_p", "m_acc", "m_t"))
    max_steps = spec["termination"]["max_steps"]
    end_on_acc = spec["termination"]["on_acc_violation"]
    shaped = "shaping" in spec
    env = btc.make_env(p, action, config, seed=3)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(1)
    length, seen = 0, {"post": 0, "acc": 0, "truncated": 0, "plain": 0, "shaping": 0}
    for _ in range(20000):
        a = policy(obs) if policy and rng.random() < 0.9 else int(rng.integers(0, env.action_space.n))
        obs, r, te, tr, info = env.step(a)
        # Definition 6's reward is what is left without the shaping term, which only a shaped
        # spec adds.
        assert shaped or info["shaping"] == 0.0
        seen["shaping"] += info["shaping"] != 0.0
        r -= info["shaping"]
        length += 1
        assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
        assert length <= max_steps
        if info["post"]:
            seen["post"] += 1
            assert te and not tr and r == pytest.approx(m_p), "the postcondition ends the episode with m_p"
        elif info["acc_violated"]:
            seen["acc"] += 1
            if end_on_acc:
                assert te and r == pytest.approx(m_acc), "end_on_acc ends the episode with m_acc"
        elif not te:
            seen["plain"] += 1
            # m_t for the step, plus m_t or m_acc for each tick the rest of the tree ran after it.
            assert r <= m_t + 1e-4 and r >= min(m_t, m_acc) * 10000
        if tr:
            seen["truncated"] += 1
            # The learn block's `max_steps`, or the scenario's own step limit, which comes first.
            assert not te
        if te or tr:
            length = 0
            obs, _ = env.reset()
    assert seen["acc"] > 0 and seen["plain"] > 0
    assert seen["post"] > 0 or policy is None
    assert (seen["shaping"] > 0) == shaped


def test_bad_arguments_are_errors(programs):
    p = programs["trees/minecraft.bts"]
    with pytest.raises(ValueError, match="not a learned action"):
        btc.make_env(p, "eat_cow", "nr_ee")
    with pytest.raises(ValueError, match="no configuration"):
        btc.make_env(p, "chase_cow", "nope")
    with pytest.raises(ValueError):
        btc.make_env(p, "chase_cow", "nr_ee", seed=-1)
    with pytest.raises(ValueError, match="no scenario 99"):
        btc.make_env(p, "chase_cow", "nr_ee", scenario=99)
    env = btc.make_env(p, "chase_cow", "nr_ee")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    env.reset(seed=np.int64(5))  # numpy's integers are seeds as Python's are
    with pytest.raises(ValueError):
        env.step(env.action_space.n)
    with pytest.raises(ValueError):
        env.step(-1)
    with pytest.raises(ValueError):
        env.step(1.5)
    env.step(np.array([1]))  # SB3 and others hand over one-element arrays
    env.step(np.int32(2))


@pytest.mark.parametrize("bad", [1.9, 2.0, float("nan"), np.float32(1.0), True, np.array([1, 2]), "1"])
def test_one_rule_for_actions_on_every_path(programs, bad):
    """Floats (even whole ones), NaN, booleans, strings and the wrong count are refused the same
    way by Env.step, VecEnv.step and callable policies in btc.run; integers of any NumPy kind pass."""
    p = programs["trees/minecraft.bts"]
    env = btc.make_env(p, "chase_cow", "nr_ee")
    env.reset(seed=1)
    with pytest.raises(ValueError, match="not rounded"):
        env.step(bad)
    vec = btc.make_vec_env(p, "chase_cow", "nr_ee", 1, seed=0)
    vec.reset(seed=1)
    with pytest.raises(ValueError, match="not rounded"):
        vec.step(np.array([bad], dtype=object) if not isinstance(bad, np.ndarray) else bad)
    with pytest.raises(ValueError, match="not rounded"):
        btc.run(p, 2, episodes=1, config="nr_ee", policies={"chase_cow": lambda o: bad, "defeat_hostile": lambda o: 0})
    for good in [1, np.int64(1), np.uint8(1), np.array(1), np.array([1])]:
        env.step(good)
    btc.run(p, 2, episodes=1, config="nr_ee", policies={"chase_cow": lambda o: np.int32(1), "defeat_hostile": lambda o: 0})
    if importlib.util.find_spec("stable_baselines3") is not None:
        from btc.sb3 import VecEnv as SB3VecEnv

        sb3 = SB3VecEnv(p, "chase_cow", "nr_ee", 1, seed=0)
        sb3.reset()
        with pytest.raises(ValueError, match="not rounded"):
            sb3.step_async(np.array([bad], dtype=object) if not isinstance(bad, np.ndarray) else bad)


def test_a_scenario_list_draws_each_world_from_one_of_them(repo, tmp_path):
    (tmp_path / "trees").mkdir()
    (tmp_path / "scenarios").symlink_to(repo / "scenarios")
    tree = tmp_path / "trees" / "list.bts"
    tree.write_text(
        f'world minecraft\nuse "{repo / "actions/minecraft.bts"}"\n'
        "goal safe_from_fire, safe_from_hostiles, not_hungry\n"
        "learn {\n  action defeat_hostile { scenario = [1, 2] }\n  config standard { m_acc = 0 }\n}\n"
    )
    p = btc.compile(tree)
    assert spec_of(p, "defeat_hostile", "standard")["scenario"] == [1, 2]
    both = btc.make_env(p, "defeat_hostile", "standard")
    alone = {n: btc.make_env(p, "defeat_hostile", "standard", scenario=n) for n in (1, 2)}
    drawn = []
    for seed in range(12):
        obs = both.reset(seed=seed)[0]
        # World 0 of a stream is drawn from one scenario and seeded as that scenario's own would be.
        same = [n for n, env in alone.items() if np.array_equal(env.reset(seed=seed)[0], obs)]
        assert len(same) == 1, f"seed {seed}: {same}"
        drawn.append(same[0])
    assert set(drawn) == {1, 2}, drawn
