#!/usr/bin/env python3
"""Ticks a tree exported by `btc compile --emit btcpp` in the real BehaviorTree.CPP runtime
(behaviortreepy) along a `btc run --trace` of it, and checks that BT.CPP does what btc did.

    python scripts/btcpp_conformance.py TREE.xml TRACE.jsonl [TRACE.jsonl...]

Each condition node answers with the value the trace recorded for it at that tick; each action node
is a stateful action that says RUNNING if it is the action btc ran at that tick, SUCCESS if btc
found its postconditions true (hand-written trees only), and FAILURE otherwise. A tree's nodes keep
their memory from tick to tick within an episode, as btc's do. For every tick of every episode (a fresh BT.CPP tree per episode) it asserts that BT.CPP
ticks exactly the conditions btc evaluated, reaches and runs the action btc ran (or none), and
ends the tick with btc's root status. Exits 1 with the first mismatches.
"""

import json
import sys

import behaviortreepy as bt

STATUS = {"running": bt.NodeStatus.RUNNING, "success": bt.NodeStatus.SUCCESS,
          "failure": bt.NodeStatus.FAILURE}


def node_types(xml):
    """btc.deploy's `node_types` (each grounding of a parameterised node a node type of its own),
    read from the source tree (deploy.py stands alone): the package need not be built for this
    check."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "python/btc/deploy.py"
    spec = importlib.util.spec_from_file_location("btc_deploy", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.node_types(xml)


def main():
    xml_path, traces = sys.argv[1], sys.argv[2:]
    xml = open(xml_path).read()
    now = {}  # the tick being replayed: its line, and what BT.CPP did
    factory = bt.BehaviorTreeFactory()

    def condition(name):
        def tick(node):
            values = now["conditions"]
            now["asked"].add(name)
            if name not in values:
                now["unrecorded"].add(name)
                return bt.NodeStatus.FAILURE
            return bt.NodeStatus.SUCCESS if values[name] else bt.NodeStatus.FAILURE
        return tick

    def action(name):
        def tick(node):
            if now["line"]["action"] == name:
                now["ran"].append(name)
                return bt.NodeStatus.RUNNING
            if name in now["line"].get("succeeded", []):
                return bt.NodeStatus.SUCCESS
            now["refused"].append(name)
            return bt.NodeStatus.FAILURE
        return tick

    xml, types = node_types(xml)
    for node_id, (kind, name) in types.items():
        if kind == "Condition":
            factory.register_simple_condition(node_id, condition(name))
        else:
            factory.register_simple_stateful_action(node_id, action(name), action(name))
    groundings = sum(node_id != name for node_id, (_, name) in types.items())
    if groundings:
        print(f"{xml_path}: {groundings} groundings of parameterised nodes, each given a node "
              "type of its own (behaviortreepy's nodes cannot declare the ports they are written with)")

    ticks = episodes = 0
    errors = []
    for trace in traces:
        episode, tree = None, None
        for raw in open(trace):
            line = json.loads(raw)
            if (trace, line["episode"]) != episode:
                episode = (trace, line["episode"])
                tree = factory.create_tree_from_text(xml)
                episodes += 1
            now.clear()
            now.update(line=line, conditions=dict(line["conditions"]), asked=set(),
                       unrecorded=set(), ran=[], refused=[])
            status = tree.tick_exactly_once()
            ticks += 1
            want = [line["action"]] if line["action"] else []
            where = f"{trace} episode {line['episode']} tick {line['t']}"
            if now["unrecorded"]:
                errors.append(f"{where}: BT.CPP ticked {sorted(now['unrecorded'])}, which btc did not evaluate")
            if now["asked"] != set(now["conditions"]):
                errors.append(f"{where}: BT.CPP ticked conditions {sorted(now['asked'])}, btc evaluated {sorted(now['conditions'])}")
            if now["ran"] != want:
                errors.append(f"{where}: BT.CPP ran {now['ran']}, btc ran {want}")
            if status != STATUS[line["root"]]:
                errors.append(f"{where}: BT.CPP's root {status}, btc's {line['root']}")
            if len(errors) >= 10:
                break
        if errors:
            break
    if errors:
        print("\n".join(errors))
        sys.exit(1)
    print(f"{xml_path}: {episodes} episodes, {ticks} ticks: BT.CPP ran what btc ran on every tick")


if __name__ == "__main__":
    main()
