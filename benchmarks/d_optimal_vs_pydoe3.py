"""D-optimal quality and time: neckopt's modified Fedorov exchange vs every pyDOE3 method.

    python benchmarks/d_optimal_vs_pydoe3.py

D-efficiency = 100 · det(XᵀX)^(1/p) / N, computed the same way for both designs.  pyDOE3's
``alpha = 0`` (its default) is included: it returns singular designs for quadratic models.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from neckopt.doe import candidate_grid, d_efficiency, select
from neckopt.terms import exponents, model_matrix

CASES = [
    ("3 factors, linear, 7 points", 3, "linear", 1, 7),
    ("5 factors, quadratic, 32 points", 5, "quadratic", 2, 32),
    ("6 factors, quadratic, 43 points", 6, "quadratic", 2, 43),
]
METHODS = ["sequential", "simple_exchange", "fedorov", "modified_fedorov", "detmax"]


def main():
    from pyDOE3.doe_optimal import optimal_design

    warnings.simplefilter("ignore")
    for label, n, terms, degree, N in CASES:
        C = candidate_grid(n, 3)
        E = exponents(terms, n)
        t = time.perf_counter()
        res = select(C, N, E, rng=0, restarts=5)
        ours_t = time.perf_counter() - t
        ours = d_efficiency(model_matrix(C[res.indices], E))
        print(f"\n{label} ({len(C)} candidates, p = {E.shape[0]})")
        print(f"  {'neckopt d_optimal (5 restarts)':38s} D-eff {ours:7.3f} %  rank {res.rank:3d}  {ours_t:7.3f} s")
        best = 0.0
        for method in METHODS:
            for alpha in (0.0, 1e-3):
                t = time.perf_counter()
                design, _ = optimal_design(C, n_points=N, degree=degree, criterion="D", method=method, alpha=alpha)
                dt = time.perf_counter() - t
                F = model_matrix(np.asarray(design), E)
                eff = d_efficiency(F)
                best = max(best, eff)
                print(
                    f"  pyDOE3 {method + f' alpha={alpha:g}':31s} D-eff {eff:7.3f} %  rank "
                    f"{np.linalg.matrix_rank(F):3d}  {dt:7.3f} s"
                )
        print(f"  ratio neckopt / best pyDOE3 D-efficiency: {ours / best:.4f}")


if __name__ == "__main__":
    main()
