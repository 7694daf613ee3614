"""`btc.run(groot2=PORT)` and `btc.deploy.load(groot2=PORT)` seen by btview's Groot2 client."""

import threading
import time

import pytest

import btc

zmq = pytest.importorskip("zmq")
client_mod = pytest.importorskip("btview.client")
from btview.protocol.groot2 import RequestType  # noqa: E402


def _poll(port, found, stop):
    c = client_mod.Groot2Client(port=port, timeout_ms=500)
    try:
        while not stop.is_set():
            try:
                found["xml"] = c.fetch_tree_xml()
                found.setdefault("status", []).append(c._exchange(RequestType.STATUS)[1])
                found["bb"] = c.fetch_blackboard([""])
            except Exception:  # noqa: BLE001 - not up yet, or gone
                time.sleep(0.05)
    finally:
        c.close()


def test_run_serves_the_run_live_and_gives_the_same_rows(tmp_path):
    port = 24667
    found, stop = {}, threading.Event()
    t = threading.Thread(target=_poll, args=(port, found, stop), daemon=True)
    t.start()
    rows = btc.run("trees/minecraft.bts", scenario=1, episodes=2, config="scripted",
                   groot2=port, tick_rate=100, pause=True)
    stop.set()
    t.join()
    assert rows == btc.run("trees/minecraft.bts", scenario=1, episodes=2, config="scripted")
    assert "_uid=\"1\"" in found["xml"] and "<SubTree ID=\"Shared1\"" in found["xml"]
    # 41 nodes, 3 bytes each, and some node running in some sample.
    assert all(len(s) == 41 * 3 for s in found["status"])
    assert any(s[2::3].count(1) for s in found["status"])
    assert found["bb"][""]["configuration"] == "scripted"
    # The ports are free again once the run returns.
    btc.run("trees/minecraft.bts", scenario=1, episodes=1, config="scripted", groot2=port, tick_rate=0)


def test_groot2_refuses_what_it_cannot_serve():
    with pytest.raises(ValueError, match="callable"):
        btc.run("trees/minecraft.bts", scenario=1, episodes=1, config="nr_ee",
                policies={"chase_cow": lambda obs: 0, "defeat_hostile": lambda obs: 0}, groot2=24669)
    with pytest.raises(ValueError, match="tick_rate"):
        btc.run("trees/minecraft.bts", scenario=1, episodes=1, config="scripted", groot2=24669, tick_rate=-1)


def _structure(xml):
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    return [(t.get("ID"), t.get("_fullpath"), [(el.tag, el.get("_uid")) for el in t.iter() if el is not t])
            for t in root.findall("BehaviorTree")]


def test_a_deployed_tree_and_btc_run_look_the_same_in_a_monitor(repo, cli, tmp_path):
    """`deploy.load(groot2=PORT)` serves the bundle's tree through BT.CPP's own Groot2Publisher:
    btview's client sees the same tree instances and nodes as from `btc.run(groot2=PORT)`."""
    import btc.deploy as deploy
    from btc import _native

    d = tmp_path / "bundle"
    cli("export", "trees/minecraft.bts", "--bundle", d, "--config", "nr_ee", "--vectors", 8)
    p = btc.compile(repo / "trees/minecraft.bts")
    world = _native.session(p._native, "1", 0, 0, None)
    keys = [s["sensor"] + (f"({s['arg']})" if "arg" in s else "")
            for s in __import__("json").loads((d / "conditions.json").read_text())["sensors"]]
    skills = {a["name"]: (lambda n=a["name"]: world.act(n)) for a in p.actions if not a["learned"]}
    tree = deploy.load(d, sensors=lambda: zip(keys, world.sensors()), skills=skills,
                       observe=lambda n: world.observe(n), groot2=24671)
    tree.tick()
    c = client_mod.Groot2Client(port=24671, timeout_ms=5000)
    theirs = c.fetch_tree_xml()
    status = c._exchange(RequestType.STATUS)[1]
    c.close()
    found, stop = {}, threading.Event()
    t = threading.Thread(target=_poll, args=(24673, found, stop), daemon=True)
    t.start()
    btc.run("trees/minecraft.bts", scenario=1, episodes=1, config="nr_ee", groot2=24673, tick_rate=200, pause=True)
    stop.set()
    t.join()
    assert _structure(theirs) == _structure(found["xml"])
    assert len(status) == len(found["status"][0])
