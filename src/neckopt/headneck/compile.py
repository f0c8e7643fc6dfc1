"""Compile the simulator's kernels into numba's cache (the package's ``__pycache__``), so the first
study after an install does not wait for them:

    python -m neckopt.headneck.compile

numba compiles a kernel per kind of call, each once per install (or edit of the kernel): the
one-design kernel (about 9 s on a 2-core machine) and the batch kernel, whose designs advance
together as SIMD lanes (about 10–13 s), each with pins and with translational joints
(``joints.translation``).  ``tools/install-and-test.sh`` runs this before the tests.
"""

from __future__ import annotations

import sys
import time

from .model import simulate

_SETTINGS = {"duration": 0.002, "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0}}


def compile_kernels(translation: bool = False) -> float:
    """Run a one-design call and a batch (2 ms of a sled pulse each), compiling what they use
    unless it is cached; returns the seconds taken."""
    import numba

    t0 = time.perf_counter()
    settings = {**_SETTINGS, "joints": {"translation": {"enabled": translation}}}
    simulate(settings, [{}])
    cores = numba.config.NUMBA_NUM_THREADS
    numba.config.NUMBA_NUM_THREADS = 1  # one slice of two designs: the batch kernel
    try:
        simulate(settings, [{}, {}])
    finally:
        numba.config.NUMBA_NUM_THREADS = cores
    return time.perf_counter() - t0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv:
        print("usage: python -m neckopt.headneck.compile", file=sys.stderr)
        return 2
    for translation, what in ((False, "pins"), (True, "translational joints")):
        print(f"head-neck kernels with {what}: {compile_kernels(translation):.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
