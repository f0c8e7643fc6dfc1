#!/usr/bin/env bash
# The foreign-CPU pass: the tests that assert numbers, run again with numba, OpenBLAS and numpy
# told to use an older instruction set than the host's, so a test that depends on the last bits
# of a result (and so on the CPU) fails here before it fails on a user's machine.
#
#   bash tools/foreign-cpu-test.sh            # after tools/install-and-test.sh (needs .venv)
#   bash tools/foreign-cpu-test.sh -k srsm    # extra pytest arguments
#
# The emulated CPU is Sandy Bridge (AVX, no AVX2 and no FMA), a different machine from the
# usual hosts: AVX-512 servers, and AVX2 + FMA ones (Haswell, AMD Zen) — OpenBLAS runs its
# Haswell kernels on Zen, so "Haswell" here would change nothing on an AMD host.
# - numba compiles the head-neck kernel for that CPU (NUMBA_CPU_NAME; NUMBA_CPU_FEATURES empty:
#   the CPU's own features, not the host's), into its own cache folder so the host's cached
#   kernels are neither used nor replaced;
# - OpenBLAS picks its Sandy Bridge kernels (OPENBLAS_CORETYPE; numpy's and scipy's copies);
# - numpy's own SIMD loops keep to x86-64-v2 (NPY_DISABLE_CPU_FEATURES: no AVX2/FMA3 dispatch).
# The pass runs the tests marked `numeric` (tests/conftest.py says which and why).
set -euo pipefail
cd "$(dirname "$0")/.."
export NUMBA_CPU_NAME=sandybridge NUMBA_CPU_FEATURES="" OPENBLAS_CORETYPE=Sandybridge
export NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4"
export NUMBA_CACHE_DIR="$PWD/.numba-foreign-cpu"
.venv/bin/python -c 'import threadpoolctl, numba
print("foreign CPU:", numba.config.CPU_NAME, "(numba);",
      ", ".join(sorted({i.get("architecture") or "?" for i in threadpoolctl.threadpool_info()
                        if i["internal_api"] == "openblas"})), "(OpenBLAS)")'
.venv/bin/python -m neckopt.headneck.compile
.venv/bin/python -m pytest -q -p no:cacheprovider -n "$(( $(nproc) + 1 ))" --dist worksteal -m numeric --durations=10 "$@"
