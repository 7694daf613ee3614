#!/usr/bin/env bash
# The Python package (python/): built from source with maturin into the project's `.venv`, then
# its pytest suite, which compares it with the `btc` binary built here and runs Gymnasium's
# environment checker.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/python-env.sh
cargo build --quiet --bins
PATH="$PWD/.venv/bin:$PATH" .venv/bin/pip install --quiet --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./python
BTC_BIN="$PWD/target/debug/btc" .venv/bin/pytest -q -p no:cacheprovider python/tests
