"""Shared fixtures: the repository's trees, the `btc` binary to compare against, the example world."""

import os
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "python" / "examples"
sys.path.insert(0, str(EXAMPLES))


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def btc_bin():
    """The CLI the package must agree with: $BTC_BIN, else the checkout's debug or release build."""
    candidates = [os.environ.get("BTC_BIN")] + [str(REPO / "target" / p / "btc") for p in ("debug", "release")]
    for c in candidates:
        if c and os.access(c, os.X_OK):
            return c
    pytest.fail("no btc binary: build it (`cargo build --bins`) or set BTC_BIN")


@pytest.fixture(scope="session")
def cli(btc_bin):
    def run(*args):
        return subprocess.run([btc_bin, *map(str, args)], cwd=REPO, check=True, capture_output=True, text=True).stdout

    return run


@pytest.fixture(scope="session")
def corridor():
    """The example world written in Python, registered once for the session."""
    import corridor as module

    return module
