#!/usr/bin/env python3
"""Checks a `btc run --btlog` replay: `python scripts/btlog_check.py REPLAY.btlog TRACE.jsonl TREE.xml`.

It reads the replay back (BehaviorTree.CPP's FileLogger2 layout), replays its records tick by tick,
and checks them against the trace of the same run (its first episode): at every tick the running
action node is the action btc ran, and every condition node btc evaluated shows its value. Then it
has the real BT.CPP runtime (behaviortreepy) write its own log of the exported tree (TREE.xml)
ticked along the same trace, and checks that both files have the same layout: magic, protocol,
an XML tree with a `_uid` on every node, 9-byte records of known statuses.
"""

import json
import os
import struct
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import behaviortreepy as bt

MAGIC = b"BTCPP4-FileLogger2"
# The tags of BT.CPP's composites and decorators that btc writes: every other node is a leaf.
INNER = {"ReactiveSequence", "ReactiveFallback", "Sequence", "Fallback", "Parallel",
         "RetryUntilSuccessful", "Repeat", "Timeout", "Inverter", "ForceSuccess", "ForceFailure"}


def read(path):
    data = open(path, "rb").read()
    assert data.startswith(MAGIC), f"{path}: no FileLogger2 magic"
    p = len(MAGIC)
    assert data[p] == 1, f"{path}: protocol {data[p]}"
    (n,) = struct.unpack_from("<i", data, p + 1)
    xml = data[p + 5:p + 5 + n].decode()
    p += 5 + n
    (start,) = struct.unpack_from("<q", data, p)
    p += 8
    body = data[p:]
    assert len(body) % 9 == 0, f"{path}: {len(body)} bytes of records, not 9 each"
    records = []
    for k in range(0, len(body), 9):
        t = int.from_bytes(body[k:k + 6], "little")
        uid, status = struct.unpack_from("<HB", body, k + 6)
        assert status in (0, 1, 2, 3, 4), f"{path}: status {status}"
        records.append((t, uid, status))
    return xml, start, records


def uids(xml):
    """uid -> (tag, ID) of every node with a `_uid`."""
    out = {}
    for el in ET.fromstring(xml).iter():
        if "_uid" in el.attrib:
            out[int(el.get("_uid"))] = (el.tag, el.get("ID") or el.tag)
    return out


def main():
    log, trace, tree_xml = sys.argv[1:4]
    xml, start, records = read(log)
    nodes = uids(xml)
    assert sorted(nodes) == list(range(1, len(nodes) + 1)), "uids 1..n"
    lines = [json.loads(l) for l in open(trace)]
    first = [l for l in lines if l["episode"] == 0 and l["config"] == lines[0]["config"]]
    status = {u: 0 for u in nodes}
    k = 0
    for line in first:
        now = line["t"] * 1000
        while k < len(records) and records[k][0] <= now:
            _, uid, st = records[k]
            status[uid] = st
            k += 1
        running = [nodes[u][1] for u, st in status.items() if st == 1 and nodes[u][0] not in INNER]
        want = [line["action"]] if line["action"] else []
        assert running[:1] == want, f"tick {line['t']}: replay runs {running}, trace {want}"
        values = dict(line["conditions"])
        for u, st in status.items():
            name = nodes[u][1]
            if st in (2, 3) and name in values:
                assert (st == 2) == values[name], f"tick {line['t']}: {name} shows {st}, trace {values[name]}"
    assert k == len(records), "no records past the last tick"

    # BT.CPP's own log of the same tree along the same trace.
    factory = bt.BehaviorTreeFactory()
    now = {}
    model = ET.fromstring(open(tree_xml).read()).find("TreeNodesModel")
    for node in model:
        name = node.get("ID")
        if node.tag == "Condition":
            factory.register_simple_condition(name, lambda n, name=name: bt.NodeStatus.SUCCESS if now["c"].get(name) else bt.NodeStatus.FAILURE)
        else:
            f = lambda n, name=name: (bt.NodeStatus.RUNNING if now["a"] == name else
                                      bt.NodeStatus.SUCCESS if name in now["s"] else bt.NodeStatus.FAILURE)
            factory.register_simple_stateful_action(name, f, f)
    tree = factory.create_tree_from_text(open(tree_xml).read())
    with tempfile.TemporaryDirectory() as d:
        theirs = os.path.join(d, "bt.btlog")
        logger = bt.FileLogger(tree, theirs)
        for line in first:
            now.update(c=dict(line["conditions"]), a=line["action"], s=line.get("succeeded", []))
            tree.tick_exactly_once()
        # The logger's own thread writes the file, a batch every 10 ms, and its destructor drops
        # the batch not yet written; `flush()` from here would race that thread (CI once read a
        # record torn in half). So: wait until the file stops growing, then destroy the logger,
        # which joins the thread and closes the file.
        size, deadline = -1, time.monotonic() + 5
        while os.path.getsize(theirs) != size and time.monotonic() < deadline:
            size = os.path.getsize(theirs)
            time.sleep(0.05)
        del logger
        their_xml, _, their_records = read(theirs)
    their_nodes = uids(their_xml)
    assert their_nodes and sorted(their_nodes) == list(range(1, len(their_nodes) + 1)), "BT.CPP's uids 1..n"
    # (BT.CPP's logger writes its records from a thread of its own: a log of a one-tick episode
    # may end before any reached the file, so their number is reported, not required.)
    print(f"{log}: {len(first)} ticks, {len(nodes)} nodes, {len(records)} records, agreeing with the "
          f"trace; BT.CPP's own log of the tree: same layout ({len(their_nodes)} nodes, "
          f"{len(their_records)} records)")


if __name__ == "__main__":
    main()
