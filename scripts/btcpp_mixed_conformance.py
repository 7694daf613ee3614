#!/usr/bin/env python3
"""Ticks random hand-written trees in the real BehaviorTree.CPP runtime (behaviortreepy) with the
leaves' answers btc's ticks had (`cargo run --example mixed_traces`), and checks that BT.CPP ticks
the same leaves in the same order, with the same answers, and ends every tick with btc's root
status.

    python scripts/btcpp_mixed_conformance.py DIR

DIR holds mixed_K.xml (`btc compile mixed_K.bts --emit btcpp`) and mixed_K.trace.json. A
condition answers from its name and the tick; an action from its name, the tick and how many
times it was ticked before in that tick: the hash of btc::gen::scripted_answer, written again
here. BT.CPP's Timeout counts milliseconds on a timer thread: a tree with one is ticked every
PERIOD seconds on a fixed schedule, its `msec` set to expire half a period before the tick on
which btc's `timeout(T)` fails (T = msec / TICK_MS). Exits 1 with the first mismatches.
"""

import glob
import json
import os
import re
import sys
import time
import xml.etree.ElementTree as ET

import behaviortreepy as bt

TICK_MS = 100  # btc::ir::TICK_MS: the milliseconds of BT.CPP's Timeout one btc tick stands for
PERIOD_MS = 40
M = (1 << 64) - 1
NAMES = {bt.NodeStatus.RUNNING: "running", bt.NodeStatus.SUCCESS: "success",
         bt.NodeStatus.FAILURE: "failure"}
STATUS = {v: k for k, v in NAMES.items()}


def mix(z):
    z = (z + 0x9E3779B97F4A7C15) & M
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M
    return z ^ (z >> 31)


def answer(seed, name, tick, k):
    h = 0xcbf29ce484222325
    for b in name.encode():
        h = ((h ^ b) * 0x100000001b3) & M
    return mix(mix(mix(seed ^ h) ^ tick) ^ k)


def check(xml_path, trace_path):
    trace = json.load(open(trace_path))
    seed = trace["seed"]
    xml = open(xml_path).read()
    timed = "<Timeout " in xml
    xml = re.sub(r'msec="(\d+)"',
                 lambda m: f'msec="{int(m.group(1)) // TICK_MS * PERIOD_MS - PERIOD_MS // 2}"', xml)
    now = {"tick": 0, "leaves": [], "asked": {}}
    factory = bt.BehaviorTreeFactory()

    def condition(name):
        def tick(node):
            value = answer(seed, name, now["tick"], 0) % 2 == 0
            st = bt.NodeStatus.SUCCESS if value else bt.NodeStatus.FAILURE
            now["leaves"].append([name, NAMES[st]])
            return st
        return tick

    def action(name):
        def tick(node):
            k = now["asked"].get(name, 0)
            now["asked"][name] = k + 1
            r = answer(seed, name, now["tick"], k) % 10
            st = (bt.NodeStatus.RUNNING if r <= 3 else
                  bt.NodeStatus.SUCCESS if r <= 6 else bt.NodeStatus.FAILURE)
            now["leaves"].append([name, NAMES[st]])
            return st
        return tick

    model = ET.fromstring(xml).find("TreeNodesModel")
    for node in model:
        name = node.get("ID")
        if node.tag == "Condition":
            factory.register_simple_condition(name, condition(name))
        else:
            factory.register_simple_stateful_action(name, action(name), action(name))
    tree = factory.create_tree_from_text(xml)
    start = time.monotonic()
    errors = []
    for t, line in enumerate(trace["ticks"]):
        if timed:
            wait = start + t * PERIOD_MS / 1000 - time.monotonic()
            if wait > 0:
                time.sleep(wait)
        now.update(tick=t, leaves=[], asked={})
        status = NAMES[tree.tick_exactly_once()]
        where = f"{xml_path} tick {t}"
        if now["leaves"] != line["leaves"]:
            errors.append(f"{where}: BT.CPP ticked {now['leaves']}, btc {line['leaves']}")
        if status != line["root"]:
            errors.append(f"{where}: BT.CPP's root returned {status}, btc's {line['root']}")
        if errors:
            break
    return len(trace["ticks"]), timed, errors


def main():
    folder = sys.argv[1]
    ticks = trees = timed = 0
    errors = []
    kinds = set()
    for xml_path in sorted(glob.glob(os.path.join(folder, "mixed_*.xml"))):
        trace_path = xml_path[:-len(".xml")] + ".trace.json"
        n, has_timeout, errs = check(xml_path, trace_path)
        kinds |= {e.tag for e in ET.parse(xml_path).getroot().iter()}
        ticks += n
        trees += 1
        timed += has_timeout
        errors += errs
    if errors:
        print("\n".join(errors[:20]))
        sys.exit(1)
    want = {"ReactiveSequence", "ReactiveFallback", "Sequence", "Fallback", "Parallel",
            "RetryUntilSuccessful", "Repeat", "Timeout", "Inverter", "ForceSuccess", "ForceFailure"}
    missing = want - kinds
    if missing or trees == 0:
        print(f"FAIL: the trees never used {sorted(missing)}")
        sys.exit(1)
    print(f"btcpp mixed conformance: {trees} random hand-written trees ({timed} with a Timeout), "
          f"{ticks} ticks: BT.CPP ticked the same leaves with the same answers and returned btc's "
          f"root status on every tick, over every node kind")


if __name__ == "__main__":
    main()
