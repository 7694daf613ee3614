#!/usr/bin/env python3
"""`btc run --groot2` checked by two real clients of the Groot2 protocol:
`python scripts/groot2_check.py BTC TREE SCENARIO CONFIG EPISODES PORT [HZ [MAX_STEPS [late]]]`
(PORT and PORT + 1 for btc, PORT + 2 and up for BT.CPP's publishers; HZ the tick rate, default 40;
`late`: the client connects a second into the run, not paused, so that what it is first shown is
the run's state caught up mid-episode).

1. btview's own Groot2 client (`btview.client.Groot2Client`) connects to a paced `btc run
   --groot2 --pause --trace`, fetches the tree (parsed by btview's own parser) and polls the status
   buffer and the blackboard until the run ends. A poll whose blackboard names the same tick
   before and after the status request is a sample of that tick.
2. BehaviorTree.CPP's own `Groot2Publisher` (behaviortreepy) serves the exported XML ticked along
   the same trace (every leaf answering as the trace says, a fresh tree each episode); its replies
   are read with the same client after every tick.
3. Checked: the FULLTREE replies hold the same trees (every `<BehaviorTree>` with its `ID` and
   `_fullpath`, every node with its tag, `name`, `_uid`, ports), the reply headers the same
   layout (22 bytes: the request's 6, protocol 2, then a 16-byte tree identity, which differs);
   every sampled tick's status buffer is byte for byte the one BT.CPP's publisher gives after
   that tick; the running action in it is the trace's; most ticks were sampled. Meanwhile
   clients that send garbage, break off mid-request, ask for what btc does not serve or never
   read are let loose on the server: the run's table and trace must be those of the same run
   without `--groot2`.
"""

import json
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import xml.etree.ElementTree as ET

import behaviortreepy as bt
import zmq
from btview.client import Groot2Client
from btview.protocol.groot2 import RequestType

INNER = {"ReactiveSequence", "ReactiveFallback", "Sequence", "Fallback", "Parallel", "SubTree",
         "RetryUntilSuccessful", "Repeat", "Timeout", "Inverter", "ForceSuccess", "ForceFailure"}


def structure(xml):
    """Each `<BehaviorTree>` of a FULLTREE reply: (ID, _fullpath, [(tag, attributes)...])."""
    root = ET.fromstring(xml)
    out = []
    for t in root.findall("BehaviorTree"):
        nodes = [(el.tag, dict(el.attrib)) for el in t.iter() if el is not t]
        out.append((t.get("ID"), t.get("_fullpath"), nodes))
    return out


def raw(client, kind, payload=None):
    return client._exchange(kind, payload)


def harass(port, stop, rounds, errors, running, begun):
    """Clients a server must survive, over and over until `stop`; a round that fails while the
    run is still going is an error. `begun` counts the rounds begun while the run went on (their
    garbage sent first), `rounds` those finished."""
    while not stop.is_set():
        try:
            if running():
                begun.append(1)
            harass_once(port)
            rounds.append(1)
        except Exception as e:  # noqa: BLE001 - reported below unless the run had ended
            time.sleep(1)  # the server closes as the run prints its table
            if running():
                errors.append(repr(e))
            return


def harass_once(port):
    garbage(port)
    requests(port)


def garbage(port):
    """Connections that never make a request (so a run held by --pause stays held)."""
    # Garbage instead of a ZMTP greeting.
    with socket.create_connection(("127.0.0.1", port)) as s:
        s.sendall(os.urandom(100))
    # A greeting cut short.
    with socket.create_connection(("127.0.0.1", port)) as s:
        s.sendall(b"\xff\x00\x00\x00\x00\x00\x00\x00\x01\x7f\x03")
    # A frame announcing more than the server takes.
    with socket.create_connection(("127.0.0.1", port)) as s:
        s.settimeout(2)
        s.sendall(b"\xff" + b"\0" * 8 + b"\x7f\x03\x00NULL" + b"\0" * 48)
        s.sendall(b"\x04\x19\x05READY\x0bSocket-Type\x00\x00\x00\x03REQ")
        s.sendall(b"\x02" + (1 << 40).to_bytes(8, "big"))
        # The server drops it (its greeting and READY first) rather than wait for a terabyte.
        while s.recv(4096):
            pass


def requests(port):
    ctx = zmq.Context()
    # Requests with a wrong header, one btc does not serve, and a client that never reads.
    req = ctx.socket(zmq.REQ)
    req.setsockopt(zmq.LINGER, 0)
    req.setsockopt(zmq.RCVTIMEO, 2000)
    req.connect(f"tcp://127.0.0.1:{port}")
    req.send(b"xyz")
    reply = req.recv_multipart()
    assert reply[0] == b"error" and reply[1] == b"wrong request header", reply
    req.send_multipart([bytes([2, ord("I"), 1, 2, 3, 4]), b"{}"])
    reply = req.recv_multipart()
    assert reply[0] == b"error" and b"not served" in reply[1], reply
    req.send_multipart([bytes([2, ord("T"), 1, 2, 3, 4])])
    req.close()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    sub.connect(f"tcp://127.0.0.1:{port + 1}")
    time.sleep(0.05)
    sub.close()
    ctx.destroy(linger=0)


def main():
    btc, tree, scenario, config, episodes, port = sys.argv[1:7]
    port = int(port)
    hz = sys.argv[7] if len(sys.argv) > 7 else "40"
    limit = ["--max-steps", sys.argv[8]] if len(sys.argv) > 8 and sys.argv[8] != "-" else []
    late = len(sys.argv) > 9 and sys.argv[9] == "late"
    work = tempfile.mkdtemp()
    xml_path = os.path.join(work, "tree.xml")
    subprocess.run([btc, "compile", tree, "--emit", "btcpp", "-o", xml_path], check=True)
    common = ["run", tree, "--scenario", scenario, "--config", config, "--episodes", episodes,
              "--seed", "3", "--format", "json", *limit]
    plain_trace = os.path.join(work, "plain.jsonl")
    plain = subprocess.run([btc, *common, "--trace", plain_trace], check=True,
                           capture_output=True, text=True).stdout
    live_trace = os.path.join(work, "live.jsonl")
    proc = subprocess.Popen([btc, *common, "--trace", live_trace, f"--groot2={port}",
                             "--tick-rate", hz, *([] if late else ["--pause"])],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if late:
        time.sleep(1.0)
    else:
        # Garbage while the run is held for its first request: a run that ends within moments of
        # it (a random table whose goal fails at once) is still harassed once before it goes.
        deadline = time.monotonic() + 60
        while True:
            try:
                garbage(port)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
    client = Groot2Client(port=port, timeout_ms=5000)
    deadline = time.monotonic() + 60
    while True:
        try:
            ours_xml = client.fetch_tree_xml()
            break
        except Exception:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
    model = client.fetch_tree()  # btview's own parser
    head = raw(client, RequestType.FULLTREE)[0]
    assert len(head) == 22 and head[0] == 2 and head[1] == ord("T"), head
    stop = threading.Event()
    rounds, errors, begun = [], [], []
    harasser = threading.Thread(target=harass, daemon=True,
                                args=(port, stop, rounds, errors, lambda: proc.poll() is None, begun))
    harasser.start()
    samples = {}
    started = time.monotonic()
    while proc.poll() is None:
        try:
            before = client.fetch_blackboard([""]).get("", {})
            status = raw(client, RequestType.STATUS)[1]
            after = client.fetch_blackboard([""]).get("", {})
        except Exception:
            continue
        if before and before.get("tick") == after.get("tick") and before.get("episode") == after.get("episode"):
            samples[(before["episode"], before["tick"])] = (status, before.get("running"))
        time.sleep(0.003)
    stop.set()
    harasser.join()
    assert not errors, f"a harassing client failed while the run went on: {errors}"
    ran = time.monotonic() - started
    # A run shorter than a round (a second or so, several on a loaded machine, where the server
    # drops the oversized frame's connection late) had its garbage before it, or in a round begun
    # while it went on.
    assert rounds or begun or (not late and ran < 2.0), \
        f"no harassing client began a round while the run went on ({ran:.1f} s)"
    out, err = proc.communicate()
    assert proc.returncode == 0, err
    assert out == plain, "the table with --groot2 is not the table without"
    assert open(live_trace).read() == open(plain_trace).read(), "the trace with --groot2 differs"
    client.close()

    # BT.CPP's own publisher, the exported tree ticked along the trace.
    lines = [json.loads(l) for l in open(live_trace)]
    lines = [l for l in lines if l["config"] == lines[0]["config"]]
    now = {}
    factory = bt.BehaviorTreeFactory()
    for node in ET.parse(xml_path).getroot().find("TreeNodesModel"):
        name = node.get("ID")
        if node.tag == "Condition":
            factory.register_simple_condition(
                name, lambda n, name=name: bt.NodeStatus.SUCCESS if now["c"].get(name) else bt.NodeStatus.FAILURE)
        else:
            f = lambda n, name=name: (bt.NodeStatus.RUNNING if now["a"] == name else
                                      bt.NodeStatus.SUCCESS if name in now["s"] else bt.NodeStatus.FAILURE)
            factory.register_simple_stateful_action(name, f, f)
    text = open(xml_path).read()
    expected = {}
    theirs_xml = None
    episode, tree_, publisher, theirs = None, None, None, None
    sampled = {e for e, _ in samples}
    for k, line in enumerate(lines):
        if line["episode"] not in sampled:
            continue
        if line["episode"] != episode:
            if theirs is not None:
                theirs.close()
            del publisher, tree_
            episode = line["episode"]
            tree_ = factory.create_tree_from_text(text)
            p = port + 2 + 2 * episode
            publisher = bt.Groot2Publisher(tree_, p)
            theirs = Groot2Client(port=p, timeout_ms=5000)
            if theirs_xml is None:
                theirs_xml = theirs.fetch_tree_xml()
                their_head = raw(theirs, RequestType.FULLTREE)[0]
                assert len(their_head) == len(head) and their_head[:2] == head[:2]
        now.update(c=dict(line["conditions"]), a=line["action"], s=line.get("succeeded", []))
        tree_.tick_exactly_once()
        expected[(line["episode"], line["t"])] = raw(theirs, RequestType.STATUS)[1]
    theirs.close()
    del publisher, tree_

    ours_s, theirs_s = structure(ours_xml), structure(theirs_xml)
    assert ours_s == theirs_s, f"FULLTREE differs:\nbtc   {ours_s[:2]}\nBT.CPP {theirs_s[:2]}"
    uids = {}
    for _, _, nodes in ours_s:
        for tag, attrs in nodes:
            uids[int(attrs["_uid"])] = tag
    # btview's own parser unfolds the reply into the nodes BT.CPP built, in uid order.
    walked = [(n.uid, n.registration) for n in model.walk()]
    assert walked == sorted(uids.items()), f"btview parses {walked[:5]}..., the reply holds {sorted(uids.items())[:5]}..."
    by_tick = {(l["episode"], l["t"]): l for l in lines}
    assert samples, "no tick sampled"
    for key, (status, running) in samples.items():
        want = expected[key]
        assert status == want, f"episode {key[0]} tick {key[1]}: btc {status.hex()} BT.CPP {want.hex()}"
        codes = {int.from_bytes(status[i:i + 2], "little"): status[i + 2] for i in range(0, len(status), 3)}
        running_leaves = [uids[u] for u, c in codes.items() if c == 1 and uids[u] not in INNER]
        trace_action = by_tick[key]["action"]
        assert running_leaves == ([trace_action] if trace_action else []), (key, running_leaves, trace_action)
        assert running == (trace_action or ""), (key, running, trace_action)
    share = len(samples) / len(lines)
    if hz == "0":
        # Unpaced, episodes run in parallel and whichever starts while none is shown is shown:
        # a poll catches a tick now and then.
        assert len(samples) >= 10, f"only {len(samples)} ticks sampled"
    else:
        assert share >= (0.2 if late else 0.5), f"only {len(samples)} of {len(lines)} ticks sampled"
    if late:
        first = min(samples)
        assert first > (0, 0), "a late client saw the first tick"
    n_nodes = sum(len(n) for _, _, n in ours_s)
    print(f"{tree}{' (client connected late)' if late else ''}: {len(lines)} ticks served live, {len(samples)} sampled by btview "
          f"({100 * share:.0f}%), each the status buffer BT.CPP's Groot2Publisher gives "
          f"({n_nodes} nodes, {len(ours_s)} tree instances, the same FULLTREE); "
          f"table and trace as without --groot2; {len(rounds)} rounds of garbage and dropped clients harmless")


if __name__ == "__main__":
    main()
