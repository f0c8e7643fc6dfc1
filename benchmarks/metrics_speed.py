"""Rating speed: neckopt's ISO/TS 18571 vs the TU Graz reference (objective-rating-metrics), and CORA.

    python benchmarks/metrics_speed.py

Both implementations are warmed up first (the reference compiles its DTW with numba on the first
call); the first-call times are measured in fresh interpreters, side by side.
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

FIRST_CALL = """
import time, numpy as np
t = np.arange(3000) * 1e-4
y = np.exp(-((t - 0.1) / 0.03) ** 2); x = 1.1 * np.exp(-((t - 0.115) / 0.035) ** 2)
t0 = time.perf_counter()
{call}
print(time.perf_counter() - t0)
"""


def _pair(n=3000, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-4
    ref = np.exp(-(((t - 0.1) / 0.03) ** 2)) + 0.02 * rng.normal(size=n)
    comp = 1.1 * np.exp(-(((t - 0.115) / 0.035) ** 2)) + 0.02 * rng.normal(size=n)
    return t, ref, comp


def _timeit(fn, repeat=5):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _first_call(call):
    out = subprocess.run([sys.executable, "-c", FIRST_CALL.format(call=call)], capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1]) if out.returncode == 0 else float("nan")


def main():
    from neckopt import metrics

    t, ref, comp = _pair()
    metrics.iso18571(ref, comp)
    ours = _timeit(lambda: metrics.iso18571(ref, comp))
    print("ISO/TS 18571, 3000-sample pair (0.3 s at 10 kHz), best of 5, warm")
    print(f"  neckopt               {ours * 1e3:8.2f} ms")
    try:
        from objective_rating_metrics.rating import ISO18571
    except ImportError:
        print("  reference not installed (pip install objective-rating-metrics)")
        theirs = None
    else:

        def reference():
            r = ISO18571(np.column_stack([t, ref]), np.column_stack([t, comp]))
            return r.overall_rating(-1)

        reference()
        theirs = _timeit(reference, repeat=3)
        print(f"  TU Graz reference     {theirs * 1e3:8.2f} ms")
        print(f"  speed-up (warm)       {theirs / ours:8.1f} x")
        print(f"  totals                {metrics.iso18571(ref, comp)['total']:.6f} vs {reference():.6f}")
    print("first call in a fresh interpreter (imports + compilation or cache load)")
    print(f"  neckopt               {_first_call('from neckopt import metrics; metrics.iso18571(y, x)'):8.2f} s")
    if theirs is not None:
        call = (
            "from objective_rating_metrics.rating import ISO18571\n"
            "ISO18571(np.column_stack([t, y]), np.column_stack([t, x])).overall_rating()"
        )
        print(f"  TU Graz reference     {_first_call(call):8.2f} s")
    from neckopt.metrics.cora import CoraReference

    print("CORA, one call / against a prepared reference (what an objective term does per predicted curve)")
    for step, label in ((1, "same pair, 3000 samples"), (10, "301 samples (1 kHz)")):
        tt, rr, cc = t[::step], ref[::step], comp[::step]
        prepared = CoraReference(tt, rr)
        assert prepared.rate(cc) == metrics.cora(tt, rr, cc)
        one = _timeit(lambda: [metrics.cora(tt, rr, cc) for _ in range(100)]) / 100
        many = _timeit(lambda: [prepared.rate(cc) for _ in range(100)]) / 100
        print(f"  {label:24s} {one * 1e6:7.0f} us / {many * 1e6:5.0f} us  ({one / many:.1f}x)")


if __name__ == "__main__":
    main()
