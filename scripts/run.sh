#!/usr/bin/env bash
# The main job on a fresh machine: fetch libtorch once, build, and run btc with the given arguments,
# e.g. `scripts/run.sh run --scenario 1` or `scripts/run.sh train`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-libtorch.sh
exec cargo run --release --quiet -- "$@"
