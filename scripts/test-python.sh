#!/usr/bin/env bash
# The Python package (python/): built from source with maturin into the project's `.venv`, then
# its pytest suite, which compares it with the `btc` binary built here (in release) and runs Gymnasium's
# environment checker.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/python-env.sh
# The release build (.ci/run's README step has made it already): the tests train and bundle
# through `btc`, which in the debug build took four times as long (a bundle's export and its
# training, 255 s against 57 s for the slowest test, 2026-12-25).
cargo build --quiet --release --bins
PATH="$PWD/.venv/bin:$PATH" .venv/bin/pip install --quiet --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./python
BTC_BIN="$PWD/target/release/btc" .venv/bin/pytest -q -p no:cacheprovider python/tests
