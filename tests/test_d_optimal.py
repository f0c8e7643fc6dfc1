import itertools
import time

import numpy as np
import pytest

from neckopt.doe import DesignError, candidate_grid, d_efficiency, make_design, select
from neckopt.space import Region
from neckopt.terms import exponents, model_matrix, n_terms


def test_term_counts_match_lsopt():
    for n in range(1, 8):
        assert n_terms("linear", n) == n + 1
        assert n_terms("elliptic", n) == 2 * n + 1
        assert n_terms("interaction", n) == 1 + n + n * (n - 1) // 2
        assert n_terms("quadratic", n) == (n + 1) * (n + 2) // 2


def test_reaches_brute_force_maximum_3_factors_linear_7_points():
    C = candidate_grid(3, 3)
    E = exponents("linear", 3)
    F = model_matrix(C, E)
    # brute force over all C(27, 7) = 888 030 subsets, batched determinants
    best = 0.0
    combos = np.array(list(itertools.combinations(range(len(C)), 7)))
    for chunk in np.array_split(combos, 20):
        X = F[chunk]  # (b, 7, 4)
        dets = np.linalg.det(np.einsum("bij,bik->bjk", X, X))
        best = max(best, float(dets.max()))
    res = select(C, 7, E, rng=0, restarts=10)
    assert np.exp(res.logdet) == pytest.approx(best, rel=1e-9)
    assert best == pytest.approx(2048.0)


@pytest.mark.slow
def test_5_factor_quadratic_32_points_non_singular_and_at_least_pydoe3():
    from pyDOE3.doe_optimal import optimal_design

    C = candidate_grid(5, 3)
    E = exponents("quadratic", 5)
    res = select(C, 32, E, rng=0, restarts=5)
    ours = d_efficiency(model_matrix(C[res.indices], E))
    assert res.rank == 21 and ours > 0
    theirs = {}
    # pyDOE3's strongest settings here (benchmarks/d_optimal_vs_pydoe3.py runs all of them)
    for method, alpha in (("modified_fedorov", 1e-3), ("detmax", 1e-3), ("detmax", 0.0)):
        design, _ = optimal_design(C, n_points=32, degree=2, criterion="D", method=method, alpha=alpha)
        theirs[(method, alpha)] = d_efficiency(model_matrix(np.asarray(design), E))
    assert ours >= max(theirs.values()) * (1 - 1e-9), (ours, theirs)


def test_augmentation_complements_fixed_points_and_never_repeats_them():
    C = candidate_grid(2, 3)
    E = exponents("linear", 2)
    fixed = np.array([[1.0, 1.0], [-1.0, -1.0]])
    res = select(C, 2, E, fixed=fixed, rng=1)
    chosen = C[res.indices]
    assert not any(np.allclose(c, f) for c in chosen for f in fixed)
    # the best two points to add to the diagonal are the two other corners
    assert {tuple(c) for c in chosen} == {(1.0, -1.0), (-1.0, 1.0)}


def test_excluded_points_are_not_proposed():
    C = candidate_grid(2, 3)
    E = exponents("linear", 2)
    exclude = np.array([[1.0, 1.0]])
    res = select(C, 4, E, exclude=exclude, rng=0)
    assert not any(np.allclose(c, exclude[0]) for c in C[res.indices])


def test_impossible_design_is_an_error_not_a_singular_design():
    with pytest.raises(DesignError, match="5 points cannot fit a model of 10 terms"):
        select(candidate_grid(3, 3), 5, exponents("quadratic", 3), rng=0)  # 5 points < 10 terms
    with pytest.raises(DesignError, match="6 points requested but only 4 distinct candidates"):
        select(candidate_grid(2, 2), 6, exponents("quadratic", 2), rng=0)  # 2-level grid: x² = 1


def test_seeded_and_deterministic():
    C = candidate_grid(4, 3)
    E = exponents("interaction", 4)
    a = select(C, 16, E, rng=5)
    b = select(C, 16, E, rng=5)
    assert np.array_equal(a.indices, b.indices)


def test_space_filling_candidates_for_many_variables():
    C = candidate_grid(9, 3, max_candidates=800, rng=0)
    assert len(C) >= 800 and np.all(np.abs(C) <= 1)
    res = select(C, 16, exponents("linear", 9), rng=0, restarts=2)
    assert res.rank == 10


def test_make_design_in_physical_units_inside_region():
    region = Region(np.array([0.0, 10.0]), np.array([1.0, 30.0]))
    for kind in ("d_optimal", "lhs", "space_filling", "full_factorial", "koshal"):
        X = make_design(kind, region, 6, "linear", 0)
        # 6 points as asked, but where the design's size is fixed: 3² factorial, n + 1 Koshal
        assert X.shape == ({"full_factorial": 9, "koshal": 3}.get(kind, 6), 2)
        assert np.all(X >= region.lower - 1e-12) and np.all(X <= region.upper + 1e-12)
    assert len(make_design("full_factorial", region, 0, "linear", 0)) == 9
    assert len(make_design("koshal", region, 0, "quadratic", 0)) == 6


def test_speed_is_reasonable_for_quadratic_6_factors():
    t = time.perf_counter()
    res = select(candidate_grid(6, 3), 43, exponents("quadratic", 6), rng=0, restarts=3)
    assert res.rank == 28
    assert time.perf_counter() - t < 30  # a sanity bound, not a benchmark
