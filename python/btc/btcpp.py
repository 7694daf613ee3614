"""btc's BehaviorTree.CPP XML as behaviortreepy can load it: standard library only, so that
scripts/btcpp_conformance.py reads it from the source tree without the package built."""

# The ports a learned node bound to its model carries besides its parameters (tree.ports.xml).
BINDING_PORTS = ("model", "observation", "command")


def node_types(xml: str):
    """The XML as behaviortreepy can load it, and the node types to register there: a map from
    each node ID to its kind (`Condition` or `Action`) and the name btc gives it. A node type whose
    `TreeNodesModel` entry declares parameters as input ports (`<close_to x="cow"/>`, one type for
    every grounding of a parameterised item) gives each of its groundings a node type of its own
    (`close_to__cow`, btc's `close_to(cow)`), the parameters' attributes taken off: behaviortreepy
    0.1.4 registers nodes without ports, and BT.CPP refuses a port its node type does not declare.
    A tree without parameters comes back unchanged."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(xml)
    params, types = {}, {}
    for node in root.find("TreeNodesModel"):
        names = [p.get("name") for p in node.findall("input_port") if p.get("name") not in BINDING_PORTS]
        if names:
            params[node.get("ID")] = (node.tag, names)
        else:
            types[node.get("ID")] = (node.tag, node.get("ID"))
    if not params:
        return xml, types
    for tree in root.findall("BehaviorTree"):
        for el in tree.iter():
            if el.tag not in params:
                continue
            kind, names = params[el.tag]
            nouns = [el.attrib.pop(p) for p in names]
            node_id = "__".join([el.tag, *nouns])
            types[node_id] = (kind, f"{el.tag}({', '.join(nouns)})")
            el.tag = node_id
    return ET.tostring(root, encoding="unicode"), types
