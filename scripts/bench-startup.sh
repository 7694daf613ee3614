#!/usr/bin/env bash
# Start-up of the commands an editor or a hook calls, timed by hyperfine (Debian's package): the
# median wall time of `btc check` and `btc compile --emit acc` on trees/minecraft.bts, which must stay
# under 10 ms, and whether `btc` maps libtorch at all (it must not: only `btc-train` links it).
# `scripts/bench-startup.sh [OTHER_BTC]` times another build beside this one (e.g. an older commit's).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v hyperfine >/dev/null || { echo "hyperfine is missing: apt-get install hyperfine" >&2; exit 1; }
bash scripts/fetch-libtorch.sh
cargo build --release --quiet
btc=target/release/btc
if readelf -d "$btc" | grep -q 'NEEDED.*torch'; then
    echo "FAIL: $btc links libtorch:" >&2
    readelf -d "$btc" | grep NEEDED >&2
    exit 1
fi
json=$(mktemp)
trap 'rm -f "$json"' EXIT
cmds=("$btc check trees/minecraft.bts" "$btc compile trees/minecraft.bts --emit acc")
if [ $# -gt 0 ]; then
    cmds+=("$1 check trees/minecraft.bts" "$1 compile trees/minecraft.bts --emit acc")
fi
hyperfine -N --warmup 10 --runs 200 --export-json "$json" "${cmds[@]}" >/dev/null
python3 - "$json" <<'PY'
import json, sys
results = json.load(open(sys.argv[1]))["results"]
bad = False
for i, r in enumerate(results):
    median = r["median"] * 1000
    print(f"{r['command']:<60} median {median:6.1f} ms  (mean {r['mean'] * 1000:.1f} ± {r['stddev'] * 1000:.1f} ms, {len(r['times'])} runs)")
    if i < 2 and median >= 10:
        bad = True
if bad:
    print("FAIL: a command of this build took 10 ms or more (median)")
    sys.exit(1)
PY
