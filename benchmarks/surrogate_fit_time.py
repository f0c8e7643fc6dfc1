"""Fit time of each surface for one iteration's worth of data: 6 parameters, 60 points, 10
histories of 3000 samples each (plus the prediction of all of them at one point).

    python benchmarks/surrogate_fit_time.py

Polynomials fit every sample (one QR for all); Kriging and neural networks fit the scores of a
reduced basis (PCA of each history); RBF solves for every sample at once.  Then the fit of
scalar Kriging surfaces (the ``auto`` kernel: a plain and an additive kernel with their
restarts, the one with the larger evidence
kept) with neckopt's closed-form likelihood and with scikit-learn's own, side by side.  Last,
the same scalar fits with OpenBLAS on one thread (what ``fit_surfaces`` does) and on as many as
it starts by default, side by side, on the machine as it is and with every core kept busy by
another process.
"""

from __future__ import annotations

import os
import time
import warnings

import numpy as np
from scipy.stats import qmc

from neckopt.space import Region
from neckopt.surrogate import make_surface, one_blas_thread

warnings.filterwarnings("ignore")


def main(n=6, N=60, histories=10, samples=3000):
    rng = np.random.default_rng(0)
    X = qmc.LatinHypercube(n, rng=0).random(N)
    t = np.linspace(0, 0.3, samples)
    region = Region(np.zeros(n), np.ones(n))
    curves = []
    for _ in range(histories):
        w = rng.uniform(0.5, 2, n)
        shift = X @ w / w.sum() * 0.05
        amp = 1 + X @ rng.uniform(-0.5, 0.5, n)
        curves.append(
            amp[:, None] * np.sin(2 * np.pi * (t[None, :] - shift[:, None]) / 0.2) * np.exp(-t[None, :] / 0.15)
        )
    print(f"{n} parameters, {N} points, {histories} histories x {samples} samples")
    for kind in ("linear", "quadratic", "kriging", "rbf", "neural"):
        t0 = time.perf_counter()
        with one_blas_thread():  # as fit_surfaces fits them
            fitted = [make_surface(kind, seed=1).fit(X, Y, region) for Y in curves]
        fit = time.perf_counter() - t0
        t0 = time.perf_counter()
        for s in fitted:
            s.predict(X[0])
        pred = time.perf_counter() - t0
        extra = ""
        if kind in ("kriging", "neural"):
            extra = f"  ({np.mean([s.basis.components.shape[0] for s in fitted]):.1f} basis components per history)"
        print(f"  {kind:10s} fit {fit:7.3f} s   predict all at one point {pred * 1e3:7.2f} ms{extra}")


def scalar_kriging(n=6, N=60, responses=5):
    """Fit time of ``responses`` scalar Kriging surfaces, the likelihood written out against
    scikit-learn's kernel objects computing it (the same hyper-parameter search otherwise)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    from neckopt.surrogate import kriging

    X = qmc.LatinHypercube(n, rng=1).random(N)
    rng = np.random.default_rng(1)
    ys = [np.sin(X @ rng.uniform(1, 4, n)) + (X[:, 0] - 0.5) ** 2 * rng.uniform(1, 3) for _ in range(responses)]
    region = Region(np.zeros(n), np.ones(n))
    times, lml = {}, {}
    for label, cls in (("closed form", kriging._gp_class()), ("scikit-learn", GaussianProcessRegressor)):
        kriging._GP_CLASS = cls
        t0 = time.perf_counter()
        with one_blas_thread():
            fitted = [make_surface("kriging", seed=1).fit(X, y, region) for y in ys]
        times[label] = time.perf_counter() - t0
        lml[label] = [s.gp.log_marginal_likelihood_value_ for s in fitted]
    kriging._GP_CLASS = None
    print(f"{responses} scalar Kriging surfaces ({n} parameters, {N} points, kernel auto):")
    for label, t in times.items():
        print(f"  likelihood by {label:12s} fit {t:7.3f} s")
    for label, vals in lml.items():
        print(f"  fitted log evidence, {label:12s}", " ".join(f"{v:8.2f}" for v in vals))
    print(
        f"  ratio {times['scikit-learn'] / times['closed form']:.1f}x; largest difference of the fitted log "
        f"evidence {max(abs(a - b) for a, b in zip(*lml.values())):.2g}"
    )


def _spin(seconds):
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def blas_threads(n=6, responses=5, busy=0, sizes=(60, 200)):
    """Scalar Kriging fits (kernel auto) with BLAS on one thread and on its default thread count,
    alternated twice; ``busy`` processes spinning beside them (a machine whose cores are taken by
    simulations, other studies or other users)."""
    import multiprocessing

    from threadpoolctl import threadpool_info

    default = max((i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"), default=1)
    print(
        f"{responses} scalar Kriging surfaces, BLAS threads: one against the default ({default}; "
        f"{os.cpu_count()} cores, {busy} other processes busy):"
    )
    hogs = [multiprocessing.Process(target=_spin, args=(3600,), daemon=True) for _ in range(busy)]
    for h in hogs:
        h.start()
    for N in sizes:
        X = qmc.LatinHypercube(n, rng=2).random(N)
        rng = np.random.default_rng(2)
        ys = [np.sin(X @ rng.uniform(1, 4, n)) + (X[:, 0] - 0.5) ** 2 * rng.uniform(1, 3) for _ in range(responses)]
        region = Region(np.zeros(n), np.ones(n))
        times = {"one thread": [], "default": []}
        for _ in range(2):
            for label in times:
                t0 = time.perf_counter()
                if label == "one thread":
                    with one_blas_thread():
                        [make_surface("kriging", seed=1).fit(X, y, region) for y in ys]
                else:
                    [make_surface("kriging", seed=1).fit(X, y, region) for y in ys]
                times[label].append(time.perf_counter() - t0)
        one, dflt = min(times["one thread"]), min(times["default"])
        print(f"  {N:4d} points: one thread {one:7.3f} s, default {dflt:7.3f} s, ratio {dflt / one:.1f}x")
    for h in hogs:
        h.terminate()


if __name__ == "__main__":
    main()
    scalar_kriging()
    print()
    blas_threads()
    blas_threads(busy=os.cpu_count() or 1, sizes=(60,))
