"""btc export --bundle and btc.deploy: the bundle checks (checksums, onnx.checker, metadata, test
vectors through the encoder built from observation.json alone), and the deployed tree in
BehaviorTree.CPP with onnxruntime decides what `btc run --greedy` decides on every tick."""

import copy
import re
import json

import pytest

import btc
import btc.deploy as deploy

CONFIGS = ["scripted", "standard", "neg_reward", "end_episode", "nr_ee"]
WORLDS = {"minecraft": ("trees/minecraft.bts", [1, 2], "health"), "warehouse": ("trees/warehouse.bts", [1, 2], "battery")}


@pytest.fixture(scope="module")
def bundles(repo, cli, tmp_path_factory):
    """A bundle per world and configuration, as `btc export --bundle` writes it."""
    root = tmp_path_factory.mktemp("bundles")
    out = {}
    for world, (tree, _, _) in WORLDS.items():
        for config in CONFIGS:
            d = root / f"{world}-{config}"
            cli("export", tree, "--bundle", d, "--config", config, "--vectors", 64)
            out[world, config] = d
    return out


@pytest.mark.parametrize("world", WORLDS)
@pytest.mark.parametrize("config", CONFIGS)
def test_a_bundle_checks(bundles, world, config):
    counts = deploy.check(bundles[world, config])
    learned = 0 if config == "scripted" else {"minecraft": 2, "warehouse": 1}[world]
    assert counts["models"] == learned
    assert counts["vectors"] == 64 * learned
    assert counts["condition_vectors"] == 64


@pytest.mark.parametrize("world, varying", [
    ("minecraft", {"can_see_cow", "not_hungry", "safe_from_fire", "safe_from_hostiles"}),
    ("warehouse", {"clear_of_people", "in_zone"}),
])
def test_every_bundle_s_conditions_have_vectors_that_find_each_true_and_false(bundles, world, varying):
    """A scripted bundle's too: its conditions had no vectors. The conditions the scripted trees'
    episodes find both true and false (measured: the warehouse's others never change in them,
    in 1,000 vectors either) are both among the 64 chosen, from many episodes."""
    d = bundles[world, "scripted"]
    vs = json.loads((d / "vectors/conditions.json").read_text())["vectors"]
    assert len(vs) == 64 and len({v["episode"] for v in vs}) >= 16
    names = [c["name"] for c in json.loads((d / "conditions.json").read_text())["conditions"]]
    both = {n for n in names if {v["conditions"][n] for v in vs} == {True, False}}
    assert varying <= both, both


@pytest.mark.parametrize("world", WORLDS)
def test_a_wrong_encoder_or_a_changed_file_is_refused(bundles, world, tmp_path):
    d = bundles[world, "nr_ee"]
    spec = json.loads((d / "observation.json").read_text())
    field = WORLDS[world][2]
    wrong = copy.deepcopy(spec)
    next(f for f in wrong["fields"] if f["name"] == field)["scale"] *= 1.1
    with pytest.raises(deploy.BundleError, match=f"field `{field}`"):
        deploy.check(d, deploy.Encoder(wrong))
    # One byte of a model changed: its checksum is not the manifest's.
    copied = tmp_path / "copy"
    import shutil

    shutil.copytree(d, copied)
    model = copied / json.loads((copied / "manifest.json").read_text())["learned"][0]["model"]
    data = bytearray(model.read_bytes())
    data[-1] ^= 1
    model.write_bytes(bytes(data))
    with pytest.raises(deploy.BundleError, match="SHA-256"):
        deploy.check(copied)


def test_the_ported_xml_is_refused_only_where_nodes_cannot_declare_ports(bundles):
    """tree.xml loads unchanged in behaviortreepy (deploy.load builds it); tree.ports.xml carries
    the binding as ports, which behaviortreepy's simple registrations cannot declare."""
    import behaviortreepy as bt
    import xml.etree.ElementTree as ET

    d = bundles["minecraft", "nr_ee"]
    ported = (d / "tree.ports.xml").read_text()
    f = bt.BehaviorTreeFactory()
    for node in ET.fromstring(ported).find("TreeNodesModel"):
        if node.tag == "Condition":
            f.register_simple_condition(node.get("ID"), lambda n: bt.NodeStatus.SUCCESS)
        else:
            f.register_simple_action(node.get("ID"), lambda n: bt.NodeStatus.SUCCESS)
    with pytest.raises(Exception, match="model"):
        f.create_tree_from_text(ported)
    plain = (d / "tree.xml").read_text()
    assert 'model="models/chase_cow.nr_ee.onnx"' in plain and "input_port" not in plain
    assert '<chase_cow model="models/chase_cow.nr_ee.onnx" observation="{chase_cow_observation}"' in ported


@pytest.mark.parametrize("world", WORLDS)
@pytest.mark.parametrize("config", CONFIGS)
def test_bt_cpp_and_onnxruntime_decide_what_btc_decides(repo, cli, bundles, tmp_path, world, config):
    tree, scenarios, _ = WORLDS[world]
    for scenario in scenarios:
        trace = tmp_path / f"{scenario}.jsonl"
        out = cli("run", tree, "--scenario", scenario, "--config", config, "--episodes", 100, "--seed", 3,
                  "--greedy", "--trace", trace, "--format", "json")
        lines = [json.loads(l) for l in trace.read_text().splitlines()]
        got = deploy.parity(repo / tree, bundles[world, config], scenario, 100, 3, lines)
        row = json.loads(out)["rows"][0]
        # The same table: the deployed tree's episodes end as btc's do.
        assert got["success_pct"] == pytest.approx(row["success_pct"], abs=1e-9)
        assert got["death_pct"] == pytest.approx(row["death_pct"], abs=1e-9)
        if row["completion_steps_mean"] is None:
            assert got["completion_steps_mean"] is None
        else:
            assert got["completion_steps_mean"] == pytest.approx(row["completion_steps_mean"], abs=1e-3)


@pytest.mark.parametrize("world", WORLDS)
def test_a_deployed_tree_samples_as_btc_run_does(repo, cli, bundles, tmp_path, world):
    """`pick="sample"` draws from btc's generator with btc's draw: seeded with `controller_seed`,
    the deployed tree samples on every tick what `btc run` (which samples) sampled."""
    tree, scenarios, _ = WORLDS[world]
    for scenario in scenarios:
        trace = tmp_path / f"{scenario}.jsonl"
        out = cli("run", tree, "--scenario", scenario, "--config", "nr_ee", "--episodes", 30, "--seed", 3,
                  "--trace", trace, "--format", "json")
        assert json.loads(out)["decisions"] == "sampled"
        lines = [json.loads(l) for l in trace.read_text().splitlines()]
        got = deploy.parity(repo / tree, bundles[world, "nr_ee"], scenario, 30, 3, lines, pick="sample")
        assert got["success_pct"] == pytest.approx(json.loads(out)["rows"][0]["success_pct"], abs=1e-9)


def test_a_tree_written_by_hand_deploys_and_its_bare_actions_succeed_as_btc_s_do(repo, cli, tmp_path):
    """Trees written by hand were refused. Its actions stand without the fallback that checks their
    postconditions, so the deployed nodes check them as btc's tick does: without that, BT.CPP ran
    `search_for_cow` on the first tick of scenario 1, with a cow in sight, where btc's succeeded."""
    tree = repo / "tests/data/deploy/hand_written.bts"
    b = tmp_path / "hand"
    cli("export", tree, "--bundle", b, "--config", "scripted", "--scenario", 2, "--vectors", 64)
    assert deploy.check(b)["condition_vectors"] == 64
    manifest = json.loads((b / "manifest.json").read_text())
    assert manifest["postconditions"]["search_for_cow"] == ["can_see_cow"]
    for scenario in (1, 2):
        trace = tmp_path / f"{scenario}.jsonl"
        out = cli("run", tree, "--scenario", scenario, "--config", "scripted", "--episodes", 30, "--seed", 3,
                  "--trace", trace, "--format", "json")
        lines = [json.loads(l) for l in trace.read_text().splitlines()]
        got = deploy.parity(tree, b, scenario, 30, 3, lines)
        assert got["success_pct"] == pytest.approx(json.loads(out)["rows"][0]["success_pct"], abs=1e-9)
    # Its learned leaf too, trained briefly: the ONNX node decides what btc's does on every tick.
    policies = tmp_path / "policies"
    cli("train", tree, "--action", "chase_cow", "--config", "nr_ee", "--out", policies, "--seed", 1)
    learned = tmp_path / "learned"
    cli("export", tree, "--bundle", learned, "--config", "nr_ee", "--policies", policies, "--vectors", 64)
    assert deploy.check(learned)["vectors"] == 64
    trace = tmp_path / "learned.jsonl"
    cli("run", tree, "--scenario", 2, "--config", "nr_ee", "--policies", policies, "--episodes", 30,
        "--seed", 3, "--greedy", "--trace", trace)
    lines = [json.loads(l) for l in trace.read_text().splitlines()]
    deploy.parity(tree, learned, 2, 30, 3, lines)


def test_a_tree_with_parameters_deploys_each_grounding_as_a_node_type_of_its_own(repo, cli, tmp_path):
    """Its XML writes groundings as ports (`<chase x="cow"/>`), which behaviortreepy's nodes
    cannot declare: `load` gives each grounding a node type of its own, and the deployed tree
    (its learned grounding in onnxruntime) decides what btc's does on every tick."""
    import xml.etree.ElementTree as ET

    tree = repo / "tests/data/deploy/parameters.bts"
    policies = tmp_path / "policies"
    cli("train", tree, "--action", "chase(cow)", "--config", "nr_ee", "--out", policies, "--seed", 1)
    assert (policies / "chase-cow.nr_ee.btp").is_file()
    b = tmp_path / "bundle"
    cli("export", tree, "--bundle", b, "--config", "nr_ee", "--policies", policies, "--vectors", 64)
    assert deploy.check(b) == {"files": 7, "models": 1, "vectors": 64, "condition_vectors": 64}
    manifest = json.loads((b / "manifest.json").read_text())
    [entry] = manifest["learned"]
    assert (entry["action"], entry["model"], entry["observation"]) == (
        "chase(cow)", "models/chase-cow.nr_ee.onnx", "chase-cow_observation")
    plain = (b / "tree.xml").read_text()
    assert '<chase x="cow"/>' in plain and '<close_to x="cow"/>' in plain
    assert '<Metadata grounding="chase(cow)" model="models/chase-cow.nr_ee.onnx"' in plain
    ported = (b / "tree.ports.xml").read_text()
    assert '<chase x="cow" model="models/chase-cow.nr_ee.onnx" observation="{chase-cow_observation}"' in ported
    model = {n.get("ID"): [p.get("name") for p in n if p.tag.endswith("_port")]
             for n in ET.fromstring(ported).find("TreeNodesModel") if n.find("input_port") is not None}
    assert model["chase"] == ["x", "model", "observation", "command"] and model["close_to"] == ["x"]
    xml, types = deploy.node_types(plain)
    assert types["chase__cow"] == ("Action", "chase(cow)") and "chase" not in types
    assert "<chase " not in xml
    for scenario in (1, 2):
        trace = tmp_path / f"{scenario}.jsonl"
        out = cli("run", tree, "--scenario", scenario, "--config", "nr_ee", "--policies", policies,
                  "--episodes", 10, "--seed", 3, "--greedy", "--trace", trace, "--format", "json")
        lines = [json.loads(l) for l in trace.read_text().splitlines()]
        got = deploy.parity(tree, b, scenario, 10, 3, lines)
        assert got["success_pct"] == pytest.approx(json.loads(out)["rows"][0]["success_pct"], abs=1e-9)
    # A binding edited in the XML's metadata is refused, as a ground action's is.
    edited = tmp_path / "edited"
    import shutil

    shutil.copytree(b, edited)
    text = (edited / "tree.xml").read_text().replace('grounding="chase(cow)" model="models/chase-cow',
                                                     'grounding="chase(cow)" model="models/other')
    (edited / "tree.xml").write_text(text)
    _rehashed(edited)
    with pytest.raises(deploy.BundleError, match=re.escape("`chase(cow)`'s model is 'models/other")):
        deploy.check(edited)


def test_a_bundle_records_greedy_and_sampled_evaluations(bundles):
    """The manifest holds both evaluations of the bundle's configuration; scripted bundles one."""
    for (world, config), d in bundles.items():
        e = json.loads((d / "manifest.json").read_text())["evaluation"]
        assert e["episodes"] == 200
        if config == "scripted":
            assert "scripted" in e and "greedy" not in e
        else:
            assert {"greedy", "sampled"} <= set(e)
            assert e["greedy"]["config"] == e["sampled"]["config"] == config


@pytest.mark.parametrize("world", WORLDS)
def test_a_wrong_encoder_decides_otherwise(repo, cli, bundles, tmp_path, world):
    tree, scenarios, field = WORLDS[world]
    d = bundles[world, "nr_ee"]
    spec = json.loads((d / "observation.json").read_text())
    next(f for f in spec["fields"] if f["name"] == field)["scale"] *= 1.1
    scenario = scenarios[-1]
    trace = tmp_path / "t.jsonl"
    cli("run", tree, "--scenario", scenario, "--config", "nr_ee", "--episodes", 100, "--seed", 3, "--greedy", "--trace", trace)
    lines = [json.loads(l) for l in trace.read_text().splitlines()]
    with pytest.raises(deploy.BundleError, match="tick"):
        deploy.parity(repo / tree, d, scenario, 100, 3, lines, deploy.Encoder(spec))



def test_load_takes_btc_s_observation_or_samples_from_a_seed(repo, cli, bundles, tmp_path):
    """`observe=` hands the learned nodes an observation built elsewhere (here btc's own): the
    same decisions as the bundle's encoder of the state, and as `btc run --greedy`. With
    `pick="sample"`, the same seed gives the same choices."""
    from btc import _native

    d = bundles["minecraft", "nr_ee"]
    p = btc.compile(repo / "trees/minecraft.bts")
    keys = [s["sensor"] + (f"({s['arg']})" if "arg" in s else "")
            for s in json.loads((d / "conditions.json").read_text())["sensors"]]

    def episode(how, pick="greedy", seed=0):
        world = _native.session(p._native, "2", 3, 0, None)
        skills = {a["name"]: (lambda n=a["name"]: world.act(n)) for a in p.actions if not a["learned"]}
        given = {"observe": lambda n: world.observe(n)} if how == "observe" else {"state": lambda n: json.loads(world.state(n))}
        tree = deploy.load(d, sensors=lambda: zip(keys, world.sensors()), skills=skills, pick=pick, seed=seed, **given)
        ran = []
        for _ in range(world.max_steps()):
            status, r = tree.tick()
            name, (kind, index) = r if r else (None, ("idle", 0))
            ran.append((name, world.control(kind, index)))
            if status == "success":
                break
            world.step(kind, index)
            if world.ended():
                break
        return ran

    trace = tmp_path / "t.jsonl"
    cli("run", "trees/minecraft.bts", "--scenario", 2, "--config", "nr_ee", "--episodes", 1, "--seed", 3,
        "--greedy", "--trace", trace)
    want = [(l["action"], l["control"]) for l in map(json.loads, trace.read_text().splitlines())]
    assert episode("observe") == episode("state") == want[:len(episode("state"))]
    assert len(want) == len(episode("state"))
    # (The trained chase is nearly certain of its moves: another seed may well sample the same.)
    assert episode("state", pick="sample", seed=5) == episode("state", pick="sample", seed=5)


def test_a_folder_that_is_not_a_bundle_is_named(tmp_path, bundles):
    with pytest.raises(deploy.BundleError, match="not a bundle"):
        deploy.check(tmp_path)
    import shutil

    d = tmp_path / "b"
    shutil.copytree(bundles["warehouse", "nr_ee"], d)
    manifest = json.loads((d / "manifest.json").read_text())
    del manifest["learned"][0]["vectors"]
    (d / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(deploy.BundleError, match="not a bundle"):
        deploy.check(d)


def test_load_refuses_what_check_refuses(bundles, tmp_path):
    """`load` checks the bundle first: a model edited in place, or two models swapped with the
    manifest's checksums made to match, never tick."""
    import hashlib
    import shutil

    d = tmp_path / "b"
    shutil.copytree(bundles["minecraft", "nr_ee"], d)
    manifest = json.loads((d / "manifest.json").read_text())
    a, b = (d / e["model"] for e in manifest["learned"][:2])
    given = dict(sensors=lambda: [], skills={}, state=lambda n: {})
    a_bytes, b_bytes = a.read_bytes(), b.read_bytes()
    a.write_bytes(a_bytes + b"\0")
    with pytest.raises(deploy.BundleError, match="SHA-256"):
        deploy.load(d, **given)
    a.write_bytes(b_bytes)
    b.write_bytes(a_bytes)
    for f in manifest["files"]:
        data = (d / f["path"]).read_bytes()
        f["bytes"], f["sha256"] = len(data), hashlib.sha256(data).hexdigest()
    (d / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(deploy.BundleError, match="metadata"):
        deploy.load(d, **given)


def _rehashed(d):
    """The manifest with every listed file's size and SHA-256 made to match the files again."""
    import hashlib

    manifest = json.loads((d / "manifest.json").read_text())
    for f in manifest["files"]:
        data = (d / f["path"]).read_bytes()
        f["bytes"], f["sha256"] = len(data), hashlib.sha256(data).hexdigest()
    (d / "manifest.json").write_text(json.dumps(manifest))
    return manifest


def _swap_bindings(d):
    xml = (d / "tree.xml").read_text()
    a, b = "models/defeat_hostile.nr_ee.onnx", "models/chase_cow.nr_ee.onnx"
    (d / "tree.xml").write_text(xml.replace(a, "@").replace(b, a).replace("@", b))
    _rehashed(d)


def _drop_xml_from_files(d):
    m = _rehashed(d)
    m["files"] = [f for f in m["files"] if f["path"] != "tree.xml"]
    (d / "manifest.json").write_text(json.dumps(m))


def _drop_learned(d):
    m = _rehashed(d)
    m["learned"] = m["learned"][1:]
    (d / "manifest.json").write_text(json.dumps(m))


def _truncate_model(d):
    p = d / "models/chase_cow.nr_ee.onnx"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    _rehashed(d)


def _empty_vectors(d):
    p = d / "vectors/chase_cow.nr_ee.json"
    v = json.loads(p.read_text())
    v["vectors"] = []
    p.write_text(json.dumps(v))
    _rehashed(d)


def _flip_a_condition(d):
    p = d / "vectors/conditions.json"
    v = json.loads(p.read_text())
    name = next(iter(v["vectors"][3]["conditions"]))
    v["vectors"][3]["conditions"][name] = not v["vectors"][3]["conditions"][name]
    p.write_text(json.dumps(v))
    _rehashed(d)


def _model_is_dev_zero(d):
    p = d / "models/chase_cow.nr_ee.onnx"
    p.unlink()
    p.symlink_to("/dev/zero")


@pytest.mark.parametrize("edit, says", [
    (_swap_bindings, "model is 'models/defeat_hostile.nr_ee.onnx' there"),
    (_drop_xml_from_files, "not one of its `files`"),
    (_drop_learned, "bound to a model there, and not in the manifest's `learned`"),
    (_truncate_model, "not a valid ONNX model"),
    (_empty_vectors, "no test vectors"),
    (_flip_a_condition, "vectors/conditions.json vector 3: condition"),
    (_model_is_dev_zero, "not a regular file"),
])
def test_a_bundle_edited_where_checksums_do_not_reach_is_refused(bundles, tmp_path, edit, says):
    """The check reads tree.xml's bindings and the manifest's own lists against the files, and
    refuses a model it cannot read with a message, not a traceback or unbounded memory."""
    import shutil

    d = tmp_path / "b"
    shutil.copytree(bundles["minecraft", "nr_ee"], d)
    edit(d)
    with pytest.raises(deploy.BundleError, match=re.escape(says)):
        deploy.check(d)
