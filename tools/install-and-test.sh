#!/usr/bin/env bash
# Installs neckopt and what its tests need into .venv (fresh machine: Debian packages too), then
# runs the whole test suite.  This is the README's test command and what .ci/run calls.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
# Debian packages: CalculiX (the real external solver of the command-evaluator tests) and
# Chromium (the headless browser the report tests open report.html in)
DEB=()
command -v ccx >/dev/null 2>&1 || DEB+=(calculix-ccx)
command -v chromium >/dev/null 2>&1 || DEB+=(chromium)
if [ ${#DEB[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${DEB[@]}" >/dev/null
fi
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e '.[test]'
# binout reader: lasso-python pins pandas 2 / rich 13; it works with the newer ones, so the pieces
# it imports go in first and it goes in without its pins (pip checks pins only when it resolves
# dependencies, so this order prints no resolver ERROR about them)
.venv/bin/python -m pip install --quiet h5py rich psutil
.venv/bin/python -m pip install --quiet --no-deps 'lasso-python>=2.0,<3'
# neckopt's own modules byte-compiled (pip leaves an editable install's source uncompiled, and where
# PYTHONDONTWRITEBYTECODE is set every `python -m neckopt` a test starts would compile them again)
.venv/bin/python -m compileall -q src
# the head-neck simulator's kernels into numba's cache (about 45 s once per install or kernel edit;
# otherwise each test worker would compile them again)
.venv/bin/python -m neckopt.headneck.compile
# the tests on every core and one more (pytest-xdist): many wait on subprocesses, kills, sleeps and
# Chromium (3 workers on 2 cores kept 1.64 cores busy: CPU time over wall time); work stealing
# evens out the last minutes; the 15 slowest are listed at the end
.venv/bin/python -m pytest -q -p no:cacheprovider -n "$(( $(nproc) + 1 ))" --dist worksteal --durations=15 "$@"
