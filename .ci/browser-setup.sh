#!/usr/bin/env bash
# Installs what the station's browser test needs (tests/test_station_browser.py):
# Debian's headless Chromium and the `playwright` Python package. It does NOT run
# `playwright install` (which downloads its own browser); the test drives /usr/bin/chromium.
# Called by .ci/run before `make test`; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PY:-.venv/bin/python}"

if ! command -v chromium >/dev/null 2>&1; then
    SUDO=""
    if [ "$(id -u)" != "0" ]; then SUDO="sudo"; fi
    $SUDO apt-get update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends chromium
fi

if ! "$PY" -c "import playwright" >/dev/null 2>&1; then
    "$PY" -m pip install --quiet --disable-pip-version-check "playwright>=1.40"
fi

chromium --version
"$PY" -c "import playwright, importlib.metadata as m; print('playwright', m.version('playwright'))"
