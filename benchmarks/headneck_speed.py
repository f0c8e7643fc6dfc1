"""Throughput of the built-in head-neck simulator (issue #3): one 0.3 s event alone, a batch of 64,
the per-design speed-up of the batch and simulated events per second.  Female50, APF + PDE +
co-contraction, 5.8 km/h sled pulse, step 0.1 ms (3000 steps), designs differing in KP/KD/TND;
then the same with translational joints (``joints.translation``, 16 more coordinates), side by
side in the same run.

    python benchmarks/headneck_speed.py [--empty-cache]

``--empty-cache``: numba's cache in a new temporary folder, so the first call is the compilation
a fresh install (or an edited kernel) pays once.
"""
import os
import sys
import tempfile
import time

if "--empty-cache" in sys.argv:        # before numba is imported
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="neckopt-numba-")

import numpy as np  # noqa: E402

from neckopt.headneck import simulate  # noqa: E402

SETTINGS = {"duration": 0.3, "pulse": {"type": "sled", "delta_v": 1.61, "peak": 42.0},
            "controller": {"type": "apf", "kp": "{KP}", "kd": "{KD}", "delay": "{TND}"},
            "muscles": {"damping": 30000.0, "cocontraction": 0.02}}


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


def main():
    t0 = time.perf_counter()
    simulate(SETTINGS, designs(1))
    first = time.perf_counter() - t0
    one = best_of(lambda: simulate(SETTINGS, designs(1)), 5)
    batch = best_of(lambda: simulate(SETTINGS, designs(64)), 3)
    what = "compile, empty cache" if "--empty-cache" in sys.argv else "compile or load the cached kernel"
    print(f"machine: {os.cpu_count()} cores; first call ({what}) {first:.2f} s")
    print(f"one 0.3 s event alone      : {one * 1000:8.1f} ms")
    print(f"batch of 64 events         : {batch:8.3f} s  ({64 / batch:.0f} events/s)")
    print(f"per-design speed-up (64)   : {64 * one / batch:8.2f}x  (64 × single / batch)")
    discs = {**SETTINGS, "joints": {"translation": {"enabled": True}}}
    simulate(discs, designs(1))
    one_d = best_of(lambda: simulate(discs, designs(1)), 5)
    batch_d = best_of(lambda: simulate(discs, designs(64)), 3)
    print(f"with translational joints  : one event {one_d * 1000:.1f} ms ({one_d / one:.2f}x the pins'), "
          f"batch of 64 {batch_d:.3f} s ({batch_d / batch:.2f}x)")


if __name__ == "__main__":
    main()
