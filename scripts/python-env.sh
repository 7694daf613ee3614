#!/usr/bin/env bash
# The project's Python environment, `.venv` in the checkout: the clients btc is tested against
# (scripts/requirements.txt, small wheels only), made once and brought up to date when that list
# changes. Prints nothing on success; `.venv/bin/python` is then ready.
set -euo pipefail
cd "$(dirname "$0")/.."
req=scripts/requirements.txt
stamp=.venv/.requirements
# Both lists make the stamp: the deploy check's is included in the other.
wanted=$(cat "$req" scripts/requirements-deploy.txt)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$wanted" ]; then
    exit 0
fi
python3 -m venv .venv
.venv/bin/pip install --quiet --disable-pip-version-check -r "$req"
printf '%s' "$wanted" >"$stamp"
