"""Checks a `btc analyze --format html` report in headless Chromium against btc's own trace.

    browser_check.py CHROMIUM REPORT.html TRACE.jsonl TREE.json SHOT.png [--replay K:EPISODE ...]

For each replay K (the report's K-th replay is trace episode EPISODE) and a few ticks t of it, the
page is opened at `#replay=K&t=t` (the page moves its slider to t and fires the slider's `input`
event, as a user's drag does) and its DOM read back after its scripts ran (`--dump-dom`). Then:
no error was caught by the page or logged to the console; as many tree nodes are drawn as the
tree unfolds into (TREE.json: `btc compile --emit tree --format json`, each use of a shared
subtree counted); the page shows the trace's tick, running action and agent position at t. Last,
a screenshot is taken and must not be blank. A page that throws must fail the check: the script
first checks that on a page of its own.
"""

import json
import re
import struct
import subprocess
import sys
import tempfile
import zlib
from html import unescape
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]


def chromium(binary, url, *extra):
    out = subprocess.run([binary, *FLAGS, *extra, url], capture_output=True, text=True, timeout=120)
    console = [l for l in out.stderr.splitlines() if "CONSOLE" in l]
    return out.stdout, console


def text_of(dom, element_id):
    m = re.search(r'id="' + re.escape(element_id) + r'"[^>]*>(.*?)</', dom, re.S)
    if m is None:
        raise SystemExit(f"FAIL: the page has no element #{element_id}")
    return unescape(re.sub(r"<[^>]+>", "", m.group(1))).strip()


def errors(dom, console):
    found = [l for l in console if re.search(r"error|uncaught", l, re.I)]
    caught = text_of(dom, "errors")
    if caught:
        found.append(caught)
    return found


def unfolded_count(tree):
    nodes = {n["id"]: n for n in tree["nodes"]}
    count, stack = 0, [tree["root"]]
    while stack:
        n = nodes[stack.pop()]
        count += 1
        stack.extend(n.get("children") or [])
    return count


def png_pixels(path):
    """The pixels of an 8-bit RGB or RGBA PNG (what Chromium writes), as rows of bytes."""
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and colour in (2, 6), f"PNG colour type {colour}, depth {depth}"
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b, c = prev[i], prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return rows, channels


def not_blank(path):
    rows, ch = png_pixels(path)
    colours, inked, total = set(), 0, 0
    for row in rows[::4]:
        for x in range(0, len(row), ch * 4):
            px = row[x:x + 3]
            colours.add(px)
            total += 1
            inked += px != b"\xff\xff\xff"
    return len(colours), inked / max(total, 1)


def main():
    args = sys.argv[1:]
    if len(args) < 5:
        raise SystemExit(__doc__)
    binary, report, trace, tree_json, shot = args[:5]
    replays = [tuple(map(int, a.split(":"))) for a in args[6:]] if args[5:6] == ["--replay"] else [(0, 0)]
    report = Path(report).resolve()

    # The check must see a page's errors: a page that throws is refused.
    with tempfile.TemporaryDirectory() as d:
        bad = Path(d) / "bad.html"
        bad.write_text('<div id="errors"></div><script>window.addEventListener("error",function(e){'
                       'document.getElementById("errors").textContent=e.message});'
                       'null.x;</script>')
        dom, console = chromium(binary, bad.as_uri(), "--dump-dom")
        if not errors(dom, console):
            raise SystemExit("FAIL: the check saw no error on a page that throws")

    lines = [json.loads(l) for l in Path(trace).read_text().splitlines()]
    want_nodes = unfolded_count(json.loads(Path(tree_json).read_text()))
    checked = 0
    for k, episode in replays:
        ticks = [l for l in lines if l["episode"] == episode]
        if not ticks:
            raise SystemExit(f"FAIL: the trace has no episode {episode}")
        for t in sorted({0, len(ticks) // 3, len(ticks) // 2, len(ticks) - 1}):
            dom, console = chromium(binary, f"{report.as_uri()}#replay={k}&t={t}", "--dump-dom")
            if text_of(dom, "title") == "" or 'data-ready="1"' not in dom:
                raise SystemExit(f"FAIL: replay {k} tick {t}: the page's script did not finish")
            bad = errors(dom, console)
            if bad:
                raise SystemExit(f"FAIL: replay {k} tick {t}: errors: {bad}")
            drawn = dom.count('class="node"')
            if drawn != want_nodes:
                raise SystemExit(f"FAIL: {drawn} tree nodes drawn, the tree unfolds into {want_nodes}")
            line = ticks[t]
            # The embedded worlds trace their agent as {x, z}; Crafter (a Python world) its player's `pos`.
            agent = line.get("agent") or line.get("robot") or dict(zip("xz", line["pos"]))
            want = {"tick": str(line["t"]), "action": line["action"] or "-",
                    "agent-pos": f"({agent['x']}, {agent['z']})"}
            got = {key: text_of(dom, key) for key in want}
            if got != want:
                raise SystemExit(f"FAIL: replay {k} (episode {episode}) at tick {t}: the page shows "
                                 f"{got}, the trace says {want}")
            checked += 1
    subprocess.run([binary, *FLAGS, "--window-size=1300,900", f"--screenshot={shot}",
                    f"{report.as_uri()}#replay=0&t={len(lines) // 3}"],
                   capture_output=True, timeout=120, check=True)
    colours, inked = not_blank(shot)
    if colours < 8 or inked < 0.05:
        raise SystemExit(f"FAIL: the screenshot looks blank ({colours} colours, {inked:.1%} not white)")
    print(f"ok: {report.name}: {checked} ticks checked in Chromium against the trace, "
          f"{want_nodes} tree nodes drawn, no console error; screenshot {colours} colours, "
          f"{inked:.0%} of it not white")


if __name__ == "__main__":
    main()
