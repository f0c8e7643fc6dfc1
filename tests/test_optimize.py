import numpy as np
import pytest
from scipy.optimize import minimize as scipy_minimize

from neckopt.examples.analytic import (
    KNOWN_MINIMA,
    branin_f,
    rosenbrock_f,
    six_hump_camel_f,
    two_bar_truss_f,
    two_bar_truss_g,
)
from neckopt.optimize import Problem, asa, lfop, lfopc, minimize

SEEDS = range(10)


@pytest.mark.parametrize(
    "name,f,lo,hi",
    [
        ("branin", branin_f, [-5, 0], [10, 15]),
        ("six_hump_camel", six_hump_camel_f, [-3, -2], [3, 2]),
    ],
)
@pytest.mark.slow
def test_hybrid_sa_finds_known_global_minimum_from_10_seeds(name, f, lo, hi):
    fstar = KNOWN_MINIMA[name][0]
    for seed in SEEDS:
        res = minimize(Problem(f, lo, hi), "hybrid_sa", rng=seed)
        assert res.fun == pytest.approx(fstar, abs=1e-5), seed


def _truss_slsqp():
    r = scipy_minimize(
        two_bar_truss_f,
        [2.0, 1.0],
        method="SLSQP",
        bounds=[(0.2, 4), (0.1, 1.6)],
        constraints={"type": "ineq", "fun": lambda x: 1.0 - two_bar_truss_g(x)},
        tol=1e-12,
    )
    assert r.success
    return r


@pytest.mark.slow
def test_hybrid_sa_constrained_two_bar_truss_matches_slsqp_from_10_seeds():
    ref = _truss_slsqp()
    problem = Problem(two_bar_truss_f, [0.2, 0.1], [4.0, 1.6], constraints=lambda x: two_bar_truss_g(x) - 1.0)
    for seed in SEEDS:
        res = minimize(problem, "hybrid_sa", rng=seed)
        assert res.feasible and res.max_violation < 1e-6, seed
        assert res.fun == pytest.approx(ref.fun, rel=1e-5), seed
        assert res.x == pytest.approx(ref.x, rel=1e-3), seed


def test_lfop_unconstrained_core_on_rosenbrock_and_an_ill_conditioned_bowl():
    x, _ = lfop(
        lambda x: np.array([-400 * x[0] * (x[1] - x[0] ** 2) - 2 * (1 - x[0]), 200 * (x[1] - x[0] ** 2)]),
        np.array([-1.2, 1.0]),
        steps=20000,
    )
    assert x == pytest.approx([1.0, 1.0], abs=1e-4)
    A = np.diag([1.0, 1e4])
    b = np.array([1.0, 2.0])
    x, _ = lfop(lambda x: A @ x - b, np.zeros(2), steps=20000)
    assert x == pytest.approx(np.linalg.solve(A, b), rel=1e-4)


def test_lfopc_alone_converges_on_an_active_bound_and_constraint():
    # min (x-2)² + (y-2)² s.t. x + y <= 2, 0 <= x, y <= 3: optimum (1, 1)
    p = Problem(
        lambda x: (x[0] - 2) ** 2 + (x[1] - 2) ** 2,
        [0, 0],
        [3, 3],
        grad=lambda x: 2 * (np.asarray(x) - 2),
        constraints=lambda x: np.array([x[0] + x[1] - 2.0]),
        constraints_jac=lambda x: np.array([[1.0, 1.0]]),
    )
    res = lfopc(p, [0.2, 2.9])
    assert res.x == pytest.approx([1.0, 1.0], abs=1e-4)
    assert res.max_violation < 1e-6
    # an optimum on a bound: min (x+1)² on [0, 3] -> x = 0
    res = lfopc(Problem(lambda x: (x[0] + 1) ** 2, [0.0], [3.0]), [2.0])
    assert res.x[0] == pytest.approx(0.0, abs=1e-4)


def test_asa_alone_gets_near_the_global_minimum_and_is_deterministic():
    p = Problem(branin_f, [-5, 0], [10, 15])
    a = asa(p, rng=3)
    b = asa(p, rng=3)
    assert a.fun == b.fun and np.array_equal(a.x, b.x)
    assert a.fun < KNOWN_MINIMA["branin"][0] + 0.05


def test_asa_generating_distribution_matches_ingbers_formula():
    """|y| = T[(1 + 1/T)^|2u-1| - 1]: with the draws kept inside [0, 1] from the centre (|y| <= ½),
    |2u-1| is uniform on [0, a], a = ln(1 + 1/(2T)) / ln(1 + 1/T), so the median |y| is
    T[(1 + 1/T)^(a/2) - 1]."""
    from neckopt.optimize.asa import _generate

    rng = np.random.default_rng(0)
    u = np.full(4, 0.5)
    for T in (1e-2, 1e-4, 1e-6):
        y = np.abs(np.array([_generate(u, np.full(4, T), rng) for _ in range(4000)]) - 0.5).ravel()
        assert y.max() <= 0.5
        a = np.log(1 + 0.5 / T) / np.log(1 + 1 / T)
        assert np.median(y) == pytest.approx(T * ((1 + 1 / T) ** (a / 2) - 1), rel=0.08)


def test_unknown_method_is_an_error():
    with pytest.raises(ValueError, match="unknown optimizer 'newton'; choose from hybrid_sa, asa, lfopc"):
        minimize(Problem(branin_f, [-5, 0], [10, 15]), "newton")


def test_rosenbrock_problem_with_hybrid_sa():
    res = minimize(Problem(rosenbrock_f, [-2, -2], [2, 2]), "hybrid_sa", rng=0)
    assert res.x == pytest.approx([1, 1], abs=1e-3)
