#!/usr/bin/env bash
# The tests on a fresh machine: fetch libtorch once, then run the test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/fetch-libtorch.sh
exec cargo test "$@"
