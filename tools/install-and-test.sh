#!/usr/bin/env bash
# Installs neckopt and what its tests need into .venv (fresh machine: Debian packages too), then
# runs the whole test suite.  This is the README's test command and what .ci/run calls.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e '.[test]'
.venv/bin/python -m pytest -q -p no:cacheprovider "$@"
