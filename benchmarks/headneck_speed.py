"""Throughput of the built-in head-neck simulator (issues #3, #21 item 4): one 0.3 s event alone;
a batch of 64 on one thread (the kernel's SIMD lanes alone: item 4's per-design speed-up, 64 single
calls against one batch) and on every core (events per second); then the same with translational
joints (``joints.translation``, 16 more coordinates), side by side in the same run.  Female50, APF +
PDE + co-contraction, 5.8 km/h sled pulse, step 0.1 ms (3000 steps), designs differing in KP/KD/TND.

    python benchmarks/headneck_speed.py [--empty-cache] [--outside-kernel] [--per-design-json]

``--empty-cache``: numba's cache in a new temporary folder, so the first calls are the
compilation a fresh install (or an edited kernel) pays once: the one-design kernel on the first
call, the batch kernel on the first batch.  ``--outside-kernel``: also what a design costs
outside the kernel (settings, pulse, balance, channels, NIC) on one thread, in a batch of 64 and
alone, with a timer around the kernel's chunks (best of three).  ``--per-design-json``: only
those figures, after a warm-up, as one line of JSON (for ``headneck_ablations.py``).
"""

import json
import os
import sys
import tempfile
import time

if "--empty-cache" in sys.argv:  # before numba is imported
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="neckopt-numba-")

import numba  # noqa: E402
import numpy as np  # noqa: E402

from neckopt.headneck import simulate  # noqa: E402

SETTINGS = {
    "duration": 0.3,
    "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0},
    "controller": {"type": "apf", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}"},
    "muscles": {"damping": 30000.0, "cocontraction": 0.02},
}


def designs(n, seed=0):
    rng = np.random.default_rng(seed)
    return [{"KP": rng.uniform(0, 10), "KD": rng.uniform(0, 1), "TND": rng.uniform(0.01, 0.06)} for _ in range(n)]


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def one_thread(fn):
    """``fn()`` with the batch on one thread (the model splits a batch over numba's thread count)."""
    cores = numba.config.NUMBA_NUM_THREADS
    numba.config.NUMBA_NUM_THREADS = 1
    try:
        return fn()
    finally:
        numba.config.NUMBA_NUM_THREADS = cores


def figures(settings, repeat_one=5, repeat_batch=3):
    """(one event alone, batch of 64 on one thread, batch of 64 on every core), seconds."""
    one = best_of(lambda: simulate(settings, designs(1)), repeat_one)
    serial = one_thread(lambda: best_of(lambda: simulate(settings, designs(64)), repeat_batch))
    batch = best_of(lambda: simulate(settings, designs(64)), repeat_batch)
    return one, serial, batch


def first_calls():
    """Seconds of the first call (one design) and of the first batch (4): the kernels compiled
    or loaded from numba's cache."""
    t0 = time.perf_counter()
    simulate(SETTINGS, designs(1))
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate(SETTINGS, designs(4))
    return first, time.perf_counter() - t0


def main():
    first, first_batch = first_calls()
    what = "compile, empty cache" if "--empty-cache" in sys.argv else "compile or load the cached kernel"
    cores = numba.config.NUMBA_NUM_THREADS
    print(
        f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; first call ({what}) {first:.2f} s, "
        f"first batch {first_batch:.2f} s"
    )
    one, serial, batch = figures(SETTINGS)
    print(f"one 0.3 s event alone          : {one * 1000:8.1f} ms")
    print(f"batch of 64, one thread        : {serial:8.3f} s  ({64 / serial:.0f} events/s)")
    print(f"per-design speed-up, one thread: {64 * one / serial:8.2f}x  (64 × single / batch)")
    print(f"batch of 64, {cores} threads         : {batch:8.3f} s  ({64 / batch:.0f} events/s)")
    discs = {**SETTINGS, "joints": {"translation": {"enabled": True}}}
    simulate(discs, designs(1))
    simulate(discs, designs(4))
    one_d, serial_d, batch_d = figures(discs, 3, 2)
    print(
        f"with translational joints      : one event {one_d * 1000:.1f} ms ({one_d / one:.2f}x the pins'), "
        f"batch of 64 on one thread {serial_d:.3f} s ({64 * one_d / serial_d:.2f}x per design), "
        f"on {cores} threads {batch_d:.3f} s ({64 / batch_d:.0f} events/s)"
    )


def outside_kernel():
    """Per design on one thread, (total, in the kernel) in seconds: a batch of 64, one design alone."""
    from neckopt.headneck import _kernel

    chunk, inside = _kernel.integrate_chunk, [0.0]

    def timed(*args):
        t0 = time.perf_counter()
        chunk(*args)
        inside[0] += time.perf_counter() - t0

    _kernel.integrate_chunk = timed
    try:
        out = []
        for n, calls in ((64, 1), (1, 64)):
            best = None
            for _ in range(3):
                inside[0] = 0.0
                t0 = time.perf_counter()
                for _ in range(calls):
                    one_thread(lambda: simulate(SETTINGS, designs(n)))
                total = time.perf_counter() - t0
                best = (total, inside[0]) if best is None or total < best[0] else best
            out.append((best[0] / 64, best[1] / 64))
        return out
    finally:
        _kernel.integrate_chunk = chunk


if __name__ == "__main__":
    if "--per-design-json" in sys.argv:
        first_calls()
        (batch, batch_in), (alone, alone_in) = outside_kernel()
        print(json.dumps({"batch": batch, "batch_kernel": batch_in, "alone": alone, "alone_kernel": alone_in}))
        sys.exit(0)
    main()
    if "--outside-kernel" in sys.argv:
        for label, (total, inside) in zip(("batch of 64", "one alone  "), outside_kernel()):
            print(
                f"{label}, one thread, per design: {total * 1000:6.2f} ms, outside the kernel "
                f"{(total - inside) * 1000:5.2f} ms"
            )
