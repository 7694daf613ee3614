#!/usr/bin/env python3
"""Every relative link in the repository's Markdown files leads somewhere: the file (or folder) it
names exists, and an `#anchor` is a heading of that file, as GitHub makes anchors of headings.
Links to the web (`http:`, `https:`, `mailto:`) are not followed: CI has no internet.
Usage: scripts/check-links.py [FILE.md ...] (default: every Markdown file git tracks)."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"(?<!\!)\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)|!\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^\s*(```|~~~)")


def prose(text):
    """The lines outside fenced code blocks, with their numbers, inline code removed."""
    inside = False
    for n, line in enumerate(text.splitlines(), 1):
        if FENCE.match(line):
            inside = not inside
            continue
        if not inside:
            yield n, re.sub(r"`[^`]*`", "", line)


def slug(heading, seen):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens, and
    `-1`, `-2`, ... for repeats."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    s = text.replace(" ", "-")
    n = seen.get(s, 0)
    seen[s] = n + 1
    return s if n == 0 else f"{s}-{n}"


def anchors(path, cache={}):
    if path not in cache:
        seen = {}
        cache[path] = {
            slug(m.group(2), seen)
            for _, line in prose(path.read_text(encoding="utf-8"))
            if (m := re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line))
        }
    return cache[path]


def main(files):
    problems = []
    for f in files:
        for n, line in prose(f.read_text(encoding="utf-8")):
            for m in LINK.finditer(line):
                target = m.group(1) or m.group(2)
                if re.match(r"^[a-z]+:", target):
                    continue
                path, _, anchor = target.partition("#")
                dest = (f.parent / path).resolve() if path else f
                where = f"{f.relative_to(ROOT)}:{n}"
                if not dest.exists():
                    problems.append(f"{where}: `{target}`: no file {path}")
                elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                    problems.append(f"{where}: `{target}`: {dest.relative_to(ROOT)} has no heading #{anchor}")
    for p in problems:
        print(p, file=sys.stderr)
    print(f"{len(files)} Markdown files, {len(problems)} broken links")
    return 1 if problems else 0


if __name__ == "__main__":
    if len(sys.argv) > 1:
        files = [Path(a).resolve() for a in sys.argv[1:]]
    else:
        listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "*.md"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
        files = [ROOT / f for f in listed]
    sys.exit(main(files))
