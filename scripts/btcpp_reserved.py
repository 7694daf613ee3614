#!/usr/bin/env python3
"""Names BehaviorTree.CPP will not take as a node, against the names btc refuses to export.

    python scripts/btcpp_reserved.py BTC

For each tag name of BT.CPP's XML vocabulary (and a plain name as a control), asks the real
BT.CPP (behaviortreepy) to register a condition of that name and load a tree using it, and asks
`btc compile --emit btcpp` to export a table with a condition of that name. Every name BT.CPP
refuses, btc must refuse; btc may refuse besides only the names it reserves for later BT.CPP
releases (`Root`, since 4.8.4). Exits 1 naming the names that disagree.
"""

import os
import subprocess
import sys
import tempfile

import behaviortreepy as bt

# The element and attribute-bearing tags BT.CPP's parser knows, and a name it has no use for.
CANDIDATES = ["Action", "Condition", "Control", "Decorator", "BehaviorTree", "SubTree",
              "SubTreePlus", "TreeNodesModel", "include", "root", "Root", "input_port",
              "output_port", "inout_port", "Metadata", "MetadataFields", "Script", "plain_name"]
LATER_RELEASES = {"Root"}


def bt_cpp_refuses(name):
    factory = bt.BehaviorTreeFactory()
    try:
        factory.register_simple_condition(name, lambda node: bt.NodeStatus.SUCCESS)
        xml = (f'<?xml version="1.0"?><root BTCPP_format="4" main_tree_to_execute="T">'
               f'<BehaviorTree ID="T"><ReactiveSequence><{name}/><AlwaysSuccess/></ReactiveSequence>'
               f'</BehaviorTree></root>')
        factory.create_tree_from_text(xml).tick_once()
    except Exception as e:  # BT.CPP's errors reach Python as RuntimeError and others
        return str(e).splitlines()[0]
    return None


def btc_refuses(btc, name, folder):
    path = os.path.join(folder, f"{name}.bts")
    with open(path, "w") as f:
        f.write(f"world minecraft\ncondition {name} = hunger < 5\n"
                f"action eat_up {{ post: {name}  run: eat() }}\ngoal {name}\n")
    r = subprocess.run([btc, "compile", path, "--emit", "btcpp"], capture_output=True, text=True)
    return r.stderr.strip().splitlines()[0] if r.returncode != 0 else None


def main():
    btc = sys.argv[1]
    wrong = []
    with tempfile.TemporaryDirectory() as folder:
        for name in CANDIDATES:
            theirs, ours = bt_cpp_refuses(name), btc_refuses(btc, name, folder)
            if theirs and not ours:
                wrong.append(f"{name}: BT.CPP refuses it ({theirs}) but btc exports it")
            if ours and not theirs and name not in LATER_RELEASES:
                wrong.append(f"{name}: btc refuses it ({ours}) but BT.CPP takes it")
    if wrong:
        print("FAIL:\n" + "\n".join(wrong))
        sys.exit(1)
    print(f"btcpp names: btc refuses every one of {len(CANDIDATES)} candidate names that BT.CPP refuses, and no other but {sorted(LATER_RELEASES)}")


if __name__ == "__main__":
    main()
