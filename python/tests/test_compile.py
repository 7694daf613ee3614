"""btc.compile: the program as the CLI emits it, and compile errors as exceptions."""

import json

import pytest

import btc


def test_program_is_the_cli_output(repo, cli):
    for tree in ("trees/minecraft.bts", "trees/warehouse.bts", "trees/patrol.bts"):
        p = btc.compile(repo / tree)
        assert p.acc == json.loads(cli("compile", tree, "--emit", "acc", "--format", "json"))
        assert p.specs == json.loads(cli("compile", tree, "--emit", "spec", "--format", "json"))
        assert p.tree == json.loads(cli("compile", tree, "--emit", "tree", "--format", "json"))
        assert p.dot == cli("compile", tree, "--emit", "dot")


def test_actions_carry_pre_post_accs_and_learn_settings(repo):
    p = btc.compile(repo / "trees/minecraft.bts")
    chase = p.action("chase_cow")
    assert chase["pre"] == ["can_see_cow"] and chase["post"] == ["close_to_cow"]
    assert chase["learned"] and chase["configs"] == ["standard", "neg_reward", "end_episode", "nr_ee"]
    spec = next(s for s in p.specs["specs"] if s["action"] == "chase_cow" and s["config"] == "nr_ee")
    assert [c["name"] for c in spec["acc"]] == chase["acc"]
    assert spec["termination"]["on_acc_violation"] is True
    assert p.learned_actions() == ["defeat_hostile", "chase_cow"]
    assert p.goals and all(g in [c["name"] for c in p.conditions] for g in p.goals)


def test_errors_raise_compile_error_with_structured_diagnostics(repo, btc_bin):
    import subprocess

    path = repo / "tests/data/invalid/unknown_names.bts"
    with pytest.raises(btc.CompileError) as e:
        btc.compile(path)
    err = e.value
    errors = [d for d in err.diagnostics if d.severity == "error"]
    assert len(errors) >= 2
    checked = subprocess.run([btc_bin, "--color", "never", "check", str(path)], capture_output=True, text=True)
    assert checked.returncode == 1
    for d in errors:
        assert d.code.startswith("E") and d.file.endswith("unknown_names.bts")
        assert d.line >= 1 and d.column >= 1 and d.message
        # The CLI renders the same diagnostics, at the same places.
        assert f"[{d.code}]" in checked.stderr and f"unknown_names.bts:{d.line}:{d.column}" in checked.stderr
    assert err.rendered in checked.stderr
    assert sorted((d.file, d.line, d.column) for d in err.diagnostics) == [
        (d.file, d.line, d.column) for d in err.diagnostics
    ]


def test_errors_past_those_kept_are_counted(tmp_path):
    tree = tmp_path / "many.bts"
    tree.write_text("world minecraft\ngoal " + ", ".join(f"g{i}" for i in range(300)) + "\n")
    with pytest.raises(btc.CompileError) as e:
        btc.compile(tree)
    assert e.value.errors == 300 and "(300 errors)" in str(e.value)
    assert [d.message for d in e.value.diagnostics] == [f"unknown condition `g{i}`" for i in range(100)]


@pytest.mark.parametrize("name", ["syntax_errors", "type_errors", "learn_errors", "non_utf8", "empty", "circular_a", "missing_import", "unknown_world"])
def test_every_invalid_file_is_an_exception_never_a_crash(repo, name):
    with pytest.raises(btc.CompileError) as e:
        btc.compile(repo / f"tests/data/invalid/{name}.bts")
    assert e.value.diagnostics and all(d.code for d in e.value.diagnostics)


def test_hostile_input_is_an_exception(tmp_path):
    for text in [b"(" * 100000, b"\xff\xfe garbage", b"world minecraft\ncondition c = " + b"(" * 5000 + b"1"]:
        f = tmp_path / "bad.bts"
        f.write_bytes(text)
        with pytest.raises(btc.CompileError):
            btc.compile(f)


def test_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(OSError):
        btc.compile(tmp_path / "nowhere.bts")


def test_a_program_pickles_by_compiling_again(repo):
    import copy
    import pickle

    p = btc.compile(repo / "trees/warehouse.bts")
    assert copy.deepcopy(p) is p
    q = pickle.loads(pickle.dumps(p))
    assert q is not p and q.specs == p.specs and q.dot == p.dot


def test_an_unknown_world_says_how_a_python_world_is_registered_or_read_from_its_file(tmp_path):
    path = tmp_path / "t.bts"
    path.write_text("world qqqqqqqqqq\ngoal g\n")
    with pytest.raises(btc.CompileError) as e:
        btc.compile(path)
    (d,) = [d for d in e.value.diagnostics if d.code == "E0010"]
    assert "btc.register_world" in d.hint and "docs/python.md" in d.hint
    assert 'world NAME in \"FILE.py\"' in d.hint


def test_a_pickled_program_is_its_file_by_absolute_path_and_refuses_an_edited_one(repo, tmp_path, monkeypatch):
    import pickle
    import shutil

    for folder in ["trees", "actions", "scenarios"]:
        shutil.copytree(repo / folder, tmp_path / folder)
    monkeypatch.chdir(tmp_path)
    data = pickle.dumps(btc.compile("trees/warehouse.bts"))
    monkeypatch.chdir(repo)
    assert pickle.loads(data).specs == btc.compile(tmp_path / "trees/warehouse.bts").specs
    # An edit to an imported file, after pickling, is refused rather than picked up.
    imported = tmp_path / "actions/warehouse.bts"
    imported.write_text(imported.read_text() + "\n// edited\n")
    with pytest.raises(ValueError, match="has changed since the program was pickled"):
        pickle.loads(data)


def test_a_hand_written_tree_has_its_trees_and_every_node_kind(repo):
    p = btc.compile(repo / "trees/patrol.bts")
    assert p.main == "main" and set(p.trees) == {"main", "forage", "patrol"}
    kinds = {n["kind"] for n in p.tree["nodes"]}
    assert {"sequence", "fallback", "memory_sequence", "retry", "timeout", "condition", "action"} <= kinds
    timeout = next(n for n in p.tree["nodes"] if n["kind"] == "timeout")
    assert timeout["ticks"] == 400
    assert btc.compile(repo / "trees/minecraft.bts").main is None
