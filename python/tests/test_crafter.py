"""Crafter as a btc world (worlds/crafter/crafter_world.py): the real `crafter` package simulates,
the command line compiles, runs, analyses and trains its tree, and the world's figures are
Crafter's achievements."""

import json
import os
import subprocess
import sys
import textwrap

import btc
import crafter  # scripts/requirements.txt installs it: the world's simulator


def command(btc_bin, repo, *args):
    env = dict(os.environ, BTC_PYTHON=sys.executable)
    return subprocess.run([btc_bin, *map(str, args)], cwd=repo, capture_output=True, text=True, env=env)


def test_the_world_steps_as_crafters_own_environment_does(repo):
    # In a process of its own: importing the world's file registers world `crafter` there.
    script = textwrap.dedent(
        f"""
        import random, sys
        sys.path.insert(0, {str(repo / "worlds" / "crafter")!r})
        import crafter, crafter_world
        scenario = dict(name="t", max_steps=1000, area=64, length=1000, sight=24)
        for seed in (3, 11, 5, 8):
            ours = crafter_world.Crafter(scenario, seed)
            theirs = crafter.Env(area=(64, 64), length=1000, seed=seed)
            theirs.reset()
            # Crafter's own order of a chunk's creatures follows memory addresses; ours is fixed
            # (crafter_world.order_chunks), and theirs is made the same to compare step by step.
            crafter_world.order_chunks(theirs._world)
            rng = random.Random(seed)
            for t in range(1000):
                a = rng.randrange(17)
                ours.step(a)
                _, reward, done, info = theirs.step(a)
                assert info["inventory"] == ours.player.inventory, (seed, t)
                assert info["achievements"] == ours.player.achievements, (seed, t)
                assert list(info["player_pos"]) == list(ours.player.pos), (seed, t)
                assert (ours.outcome() == "died") == (info["discount"] == 0), (seed, t)
                if done:
                    break
            figures = ours.figures()
            names = [f.name for f in crafter_world.Crafter.vocabulary.figures]
            assert names[:22] == sorted(crafter.constants.achievements)
            unlocked = {{k for k, v in info["achievements"].items() if v > 0}}
            assert {{n for n, v in zip(names[:22], figures) if v}} == unlocked
        print("same")
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "same"


def test_the_command_line_checks_runs_and_analyses_the_crafter_tree(repo, btc_bin):
    checked = command(btc_bin, repo, "check", "trees/crafter.bts")
    assert checked.returncode == 0, checked.stderr
    ran = command(btc_bin, repo, "run", "trees/crafter.bts", "--scenario", 2, "--episodes", 2, "--config", "scripted", "--format", "json")
    assert ran.returncode == 0, ran.stderr
    report = json.loads(ran.stdout)
    (row,) = report["rows"]
    names = [f["name"] for f in row["figures"]]
    assert names == sorted(crafter.constants.achievements) + ["reward", "length"]
    # The tree gathers wood in every episode: the first goal after survival.
    assert row["figures"][names.index("collect_wood")]["value"] == 100.0
    again = command(btc_bin, repo, "run", "trees/crafter.bts", "--scenario", 2, "--episodes", 2, "--config", "scripted", "--format", "json")
    assert again.stdout == ran.stdout
    analysed = command(btc_bin, repo, "analyze", "trees/crafter.bts", "--scenario", 2, "--episodes", 2, "--config", "scripted", "--format", "json")
    assert analysed.returncode == 0, analysed.stderr
    assert "chop_tree" in analysed.stdout


def test_btc_train_trains_a_crafter_leaf_with_btcs_ppo(repo, tmp_path):
    one = btc.train(repo / "trees/crafter.bts", action="hunt_cow", config="nr_ee", timesteps=128, out=tmp_path / "a")
    two = btc.train(repo / "trees/crafter.bts", action="hunt_cow", config="nr_ee", timesteps=128, out=tmp_path / "b")
    assert [p.name for p in one.policies] == ["hunt_cow.nr_ee.btp"]
    assert one.policies[0].read_bytes() == two.policies[0].read_bytes()


def test_the_random_agent_unlocks_only_what_chance_does(repo, btc_bin):
    ran = command(btc_bin, repo, "run", "trees/crafter_random.bts", "--scenario", 2, "--episodes", 3, "--config", "scripted", "--format", "json")
    assert ran.returncode == 0, ran.stderr
    (row,) = json.loads(ran.stdout)["rows"]
    rates = {f["name"]: f["value"] for f in row["figures"]}
    # Tools need a table, which needs wood first: 17 uniform actions do not make an iron pickaxe.
    assert rates["make_iron_pickaxe"] == rates["collect_diamond"] == 0.0
    assert rates["length"] > 0
    # And what chance does unlock, so that an agent reporting no achievements would fail: a
    # random agent wakes up in most episodes (91% over the 200 of docs/crafter.md) and collects
    # a sapling in about half (55%); these 3 episodes (seed 0) do both.
    assert rates["wake_up"] > 0 and rates["collect_sapling"] > 0


def test_lava_is_seen_near_the_map_s_edges_too(repo):
    """threat(lava) is the Manhattan distance to the nearest lava within 12 cells, wherever the
    player stands (Crafter's `nearby` slices from x - 12, empty within 12 cells of the top or left
    edge: read through it, lava there was 99 away)."""
    script = textwrap.dedent(
        f"""
        import sys
        import numpy as np
        sys.path.insert(0, {str(repo / "worlds" / "crafter")!r})
        import crafter_world
        scenario = dict(name="t", max_steps=10, area=64, length=10, sight=24)
        ours = crafter_world.Crafter(scenario, 0)
        w = ours.world
        lava_id = w._mat_ids["lava"]
        w._mat_map[w._mat_map == lava_id] = w._mat_ids["grass"]
        for at, lava in (((3, 3), (6, 3)), ((32, 32), (32, 37)), ((60, 1), (60, 9))):
            ours.player.pos = np.array(at)
            w._mat_map[lava] = lava_id
            ours._snapshot()
            ours._look()
            want = abs(at[0] - lava[0]) + abs(at[1] - lava[1])
            assert ours.threats["lava"] == want, (at, ours.threats["lava"], want)
            w._mat_map[lava] = w._mat_ids["grass"]
        print("seen")
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "seen"


def test_crafters_env_passes_gymnasiums_checker_and_draws_frames(repo):
    # Bounded observations, a spec and both render modes, without a warning; frames of one size.
    script = textwrap.dedent(
        f"""
        import sys, warnings
        sys.path.insert(0, {str(repo / "worlds" / "crafter")!r})
        import crafter_world, btc, numpy as np
        from gymnasium.utils.env_checker import check_env
        p = btc.compile({str(repo / "trees" / "crafter.bts")!r})
        action = next(s["action"] for s in p.specs["specs"])
        env = btc.make_env(p, action, "nr_ee", seed=0, render_mode="rgb_array")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env)
        assert [str(w.message) for w in caught] == [], caught
        assert (env.observation_space.low == 0).all() and (env.observation_space.high == 1).all()
        env.reset(seed=2)
        shapes = set()
        for t in range(40):
            obs, _, te, tr, _ = env.step(t % env.action_space.n)
            assert env.observation_space.contains(obs)
            frame = env.render()
            shapes.add(frame.shape)
            if te or tr:
                break
        assert len(shapes) == 1 and frame.dtype == np.uint8, shapes
        assert (frame == [0xDD, 0x22, 0x22]).all(axis=2).any(), "the player is drawn"
        print("clean")
        """
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=repo)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "clean"
