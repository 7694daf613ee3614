#!/usr/bin/env bash
# The HTML report of `btc analyze` opened in a real browser (Debian's chromium, headless): a
# minecraft, a warehouse, a hand-written and a Crafter analysis, two replays each. scripts/browser_check.py moves each
# replay's slider to several ticks and checks what the page shows against btc's trace of the
# same episodes: the tick, the running action, the agent's place; that the page logged no error;
# that it drew every node of the tree; and that a screenshot is not blank.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null; then
    [ "$(id -u)" = 0 ] || { echo "FAIL: chromium is not installed, and installing it needs root"; exit 1; }
    echo "installing chromium" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1 ||
        { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium >/dev/null; }
fi
cargo build --quiet --bins
# Crafter's world runs in workers of the project's Python, which needs the btc package
# (scripts/test-python.sh installs it; .ci/run runs that first).
bash scripts/python-env.sh
if ! .venv/bin/python -c "import btc" 2>/dev/null; then
    PATH="$PWD/.venv/bin:$PATH" .venv/bin/pip install --quiet --disable-pip-version-check \
        --no-build-isolation --no-deps ./python
fi
btc=target/debug/btc
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

check() { # TREE SCENARIO NAME [EPISODES [MAX_STEPS]]
    local limit=()
    [ -z "${5:-}" ] || limit=(--max-steps "$5")
    "$btc" analyze "$1" --scenario "$2" --episodes "${4:-20}" --seed 3 --format html --replay 0 1 \
        "${limit[@]}" -o "$work/$3.html"
    "$btc" run "$1" --scenario "$2" --config scripted --episodes 2 --seed 3 "${limit[@]}" \
        --trace "$work/$3.jsonl" >/dev/null
    "$btc" compile "$1" --emit tree --format json -o "$work/$3-tree.json"
    python3 scripts/browser_check.py chromium "$work/$3.html" "$work/$3.jsonl" \
        "$work/$3-tree.json" "$work/$3.png" --replay 0:0 1:1
}
check trees/minecraft.bts 2 minecraft
check trees/warehouse.bts 2 warehouse
# A tree written by hand: its memory nodes replayed by ticking it again along the episode.
check trees/patrol.bts 2 patrol
# A world written in Python, drawn by itself (Crafter's semantic map): two episodes cut at 400 ticks.
BTC_PYTHON="$PWD/.venv/bin/python" check trees/crafter.bts 1 crafter 2 400
