#!/usr/bin/env bash
# The main job on a fresh machine: fetch libtorch once, build, and run btc with the given arguments,
# e.g. `scripts/run.sh run --scenario 1` or `scripts/run.sh train`. Both binaries are built: `btc
# train` hands its work to the `btc-train` helper beside `btc`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-libtorch.sh
# Not --quiet: a build behind another cargo's lock says so ("Blocking waiting for file lock")
# rather than sit silent for minutes.
cargo build --release --bins
exec target/release/btc "$@"
