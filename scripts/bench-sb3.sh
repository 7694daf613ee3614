#!/usr/bin/env bash
# btc's PPO and Stable-Baselines3's PPO (its defaults) side by side on one problem: `chase_cow`
# in configuration `nr_ee` of trees/minecraft.bts, the same number of steps each (default: the
# learn block's 2,000,000), one core each, SB3 on `btc.sb3.VecEnv`. Prints both speeds and both
# policies' rows of Table 6 (scenario 2), greedy and sampled, evaluated by btc through the
# Python API. Not part of CI: torch for Python is a 5 GB download (`.venv-sb3`, made here once).
#   scripts/bench-sb3.sh [STEPS]
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-2000000}
venv=.venv-sb3
req=scripts/requirements-sb3.txt
if ! { [ -f "$venv/.requirements" ] && cmp -s "$req" "$venv/.requirements"; }; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$req"
    cp "$req" "$venv/.requirements"
fi
PATH="$PWD/$venv/bin:$PATH" "$venv/bin/pip" install --quiet --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./python
bash scripts/fetch-libtorch.sh
cargo build --release --quiet
exec "$venv/bin/python" scripts/sb3_compare.py --btc target/release/btc --steps "$steps" --out target/sb3
