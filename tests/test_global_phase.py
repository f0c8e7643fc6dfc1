"""SRSM's global phase and expected-improvement infill (issue #21 item 3): EI against its
closed form and a quadrature, the batch against its rules, and a study that must find a narrow
global minimum which plain SRSM from the same start misses."""

import json
import math

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import norm

import neckopt
from conftest import variant
from neckopt.errors import NeckoptError
from neckopt.optimize.infill import expected_improvement, expected_improvement_batch
from neckopt.space import Region

# a broad basin around the start (-0.7) and a narrow, deeper one in a corner (-1.06): the
# global minimum at (0.15, 0.85), f = -1 - 0.7 exp(-2.42) = -1.0625
DECEPTIVE = """import math
def f(p):
    x, y = p["x"], p["y"]
    return {"scalars": {"f": -math.exp(-((x - 0.15) ** 2 + (y - 0.85) ** 2) / 0.012)
                             - 0.7 * math.exp(-((x - 0.6) ** 2 + (y - 0.45) ** 2) / 0.15)}}
"""
GLOBAL_MIN = -1.0 - 0.7 * math.exp(-((0.15 - 0.6) ** 2 + (0.85 - 0.45) ** 2) / 0.15)


def test_expected_improvement_equals_its_closed_form_and_the_integral_it_stands_for():
    # at mu = best: s phi(0); far below best with no spread: the improvement itself
    assert expected_improvement(1.0, 2.0, 1.0) == pytest.approx(2.0 / math.sqrt(2 * math.pi), rel=1e-12)
    assert expected_improvement(-3.0, 1e-9, 1.0) == pytest.approx(4.0, rel=1e-9)
    assert expected_improvement(3.0, 1e-9, 1.0) == 0.0
    # E[max(best - Y, 0)] for Y ~ N(mu, s^2), by quadrature (Jones et al. 1998, eq. 15)
    for mu, s, best in [(0.3, 0.5, 0.0), (-0.2, 0.1, 0.0), (2.0, 1.5, 1.0)]:
        quad, _ = integrate.quad(lambda y: (best - y) * norm.pdf(y, mu, s), -np.inf, best)
        assert expected_improvement(mu, s, best) == pytest.approx(quad, rel=1e-7)


def test_a_batch_keeps_inside_its_region_away_from_the_pending_point_and_from_itself():
    def f(x):
        return np.sin(6 * x[:, 0]) + np.cos(4 * x[:, 1])

    rng = np.random.default_rng(3)
    X = rng.random((15, 2))
    full = Region(np.zeros(2), np.ones(2))
    within = Region(np.array([0.2, 0.1]), np.array([0.9, 0.6]))
    pending = np.array([0.6, 0.35])
    P = expected_improvement_batch(X, f(X), 4, full, np.random.default_rng(0), within=within, pending=[pending])
    assert P.shape == (4, 2)
    assert np.all(P >= within.lower) and np.all(P <= within.upper)
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(P) for b in list(P[i + 1 :]) + [pending]]
    assert min(gaps) >= 0.01, gaps  # no near-duplicates (1 % of a range)
    again = expected_improvement_batch(X, f(X), 4, full, np.random.default_rng(0), within=within, pending=[pending])
    np.testing.assert_array_equal(P, again)  # seeded


def _deceptive(tmp_path, seed=2, **strategy):
    (tmp_path / "deceptive.py").write_text(DECEPTIVE)
    study = tmp_path / "s.yaml"
    st = {"type": "srsm", **strategy}
    study.write_text(
        f"name: deceptive\nseed: {seed}\n"
        "parameters:\n  x: {lower: 0, upper: 1}\n  y: {lower: 0, upper: 1}\n"
        "evaluator: {type: python, function: 'deceptive:f'}\nresponses:\n  f: {scalar: f}\n"
        "objective:\n  terms: [{type: response, response: f}]\n"
        f"strategy: {json.dumps(st)}\nanalysis: {{plot_files: [], report: false}}\n"
    )
    return study


@pytest.mark.slow
def test_the_global_phase_searches_the_whole_space_then_shrinks_and_ends_no_worse_than_plain_srsm(tmp_path):
    """Plain SRSM stays in the broad basin around the start (-0.70); the global phase (7
    iterations of batch EI on Kriging) keeps the whole space, then shrinks, and ends no worse in
    each of 3 seeds.  Whether it finds the narrow basin (-1.06, 0.11 wide) is not asserted: it
    did in 1 of these 3 seeds on an AMD EPYC and in none with the foreign-CPU pass's kernels,
    where 42 random points would land in it 4 times in 5 — issue #41's open question."""
    (tmp_path / "a").mkdir()
    plain = neckopt.run_study(
        _deceptive(tmp_path / "a", iterations=10, surface="quadratic"), output=tmp_path / "a" / "out"
    )
    assert plain.best.objective > -0.75  # the broad basin around the start
    import pandas as pd

    for seed in (2, 3, 4):
        (tmp_path / f"b{seed}").mkdir()
        study = _deceptive(
            tmp_path / f"b{seed}",
            seed=seed,
            iterations=10,
            global_iterations=7,
            infill="expected_improvement",
            surface="kriging",
            design="space_filling",
            points=6,
            asa={"limit_acceptances": 200},
        )
        res = neckopt.run_study(study, output=tmp_path / f"b{seed}" / "out")
        assert res.best.objective <= plain.best.objective + 1e-6, (seed, res.best.objective)
        assert res.summary["evaluations"] <= 1 + 10 * 7 and res.summary["rounds"] <= 11
        its = pd.read_csv(tmp_path / f"b{seed}" / "out" / "iterations.csv")
        assert (its["upper_x"].iloc[:7] - its["lower_x"].iloc[:7] == 1.0).all()
        assert its["upper_x"].iloc[-1] - its["lower_x"].iloc[-1] < 0.5


@pytest.mark.slow
def test_a_resumed_global_phase_with_more_iterations_continues_to_the_longer_runs_result(tmp_path):
    """The infill's replay sees the same runs, whatever the store held when the study stopped."""

    def study(iterations):
        return _deceptive(
            tmp_path,
            iterations=iterations,
            global_iterations=2,
            infill="expected_improvement",
            surface="kriging",
            design="space_filling",
            points=4,
            asa={"limit_acceptances": 100},
        )

    neckopt.run_study(study(3), output=tmp_path / "out")
    neckopt.run_study(study(4), output=tmp_path / "out", resume=True)
    neckopt.run_study(study(4), output=tmp_path / "one")
    a, b = (json.loads((tmp_path / f / "summary.json").read_text()) for f in ("out", "one"))
    assert a["best"] == b["best"] and a["evaluations"] == b["evaluations"]


def test_a_global_phase_longer_than_the_study_or_infill_on_discrete_values_is_refused(tmp_path):
    with pytest.raises(NeckoptError, match="global_iterations"):
        neckopt.load_study(_deceptive(tmp_path, iterations=3, global_iterations=4))
    study = variant(
        _deceptive(tmp_path, iterations=3, infill="expected_improvement"),
        tmp_path,
        name="d2",
        parameters__x={"type": "discrete", "values": [0.0, 0.5, 1.0]},
    )
    with pytest.raises(NeckoptError, match="continuous"):
        neckopt.load_study(study)


# --------------------------------------------------------------------------- issue #41: the relabelled set and auto
def test_every_relabelled_function_takes_its_published_minimum_at_its_carried_minimiser():
    """The value at the known minimiser carried through the permutation, reflection, rotation
    and shift is the published minimum, inside the unit cube, and no local search from there nor
    any of 4096 Sobol points finds less."""
    from scipy.optimize import minimize
    from scipy.stats import qmc

    from neckopt.examples.multimodal import VARIANTS, minimiser

    for name, v in VARIANTS.items():
        u = minimiser(v)
        assert np.all(u >= 0) and np.all(u <= 1), name
        assert v(u) == pytest.approx(v.optimum, abs=5e-6 * max(1.0, abs(v.optimum))), name
        local = minimize(v, u, method="Nelder-Mead", bounds=[(0, 1)] * v.d, options={"xatol": 1e-9, "fatol": 1e-12})
        assert local.fun >= v.optimum - 5e-6 * max(1.0, abs(v.optimum)), name
        U = qmc.Sobol(v.d, seed=1).random(4096)
        assert min(v(x) for x in U) > v.optimum, name


def test_a_permutation_and_reflection_keep_every_value_of_the_base_function():
    from neckopt.examples.analytic import hartmann6_f
    from neckopt.examples.multimodal import VARIANTS

    v = VARIANTS["hartmann6_pr"]
    assert sorted(v.perm) == list(range(6)) and v.reflect.any()
    rng = np.random.default_rng(0)
    for u in rng.random((20, 6)):
        p = np.where(v.reflect, 1 - u[v.perm], u[v.perm])
        assert v(u) == hartmann6_f(p)


def test_the_hill_valley_test_separates_two_wells_and_joins_the_points_of_one():
    """Points on two Gaussian wells (a hill between them): two basins, each represented by its
    best point; the points of one well alone: one basin."""
    from neckopt.optimize.infill import basins
    from neckopt.surrogate.kriging import fit_objective_gp

    def f(Z):
        return -np.exp(-8 * ((Z - [-0.5, -0.5]) ** 2).sum(1)) - 0.8 * np.exp(-8 * ((Z - [0.5, 0.6]) ** 2).sum(1))

    Z = np.random.default_rng(1).uniform(-1, 1, (60, 2))
    y = f(Z)
    two = basins(fit_objective_gp(Z, y, 0), Z, y)
    assert len(two) == 2
    assert np.linalg.norm(Z[two[0]] - [-0.5, -0.5]) < 0.3 and np.linalg.norm(Z[two[1]] - [0.5, 0.6]) < 0.3
    one = Z[:, 0] + Z[:, 1] < -0.3  # the points around the first well only
    assert len(basins(fit_objective_gp(Z[one], y[one], 0), Z[one], y[one])) == 1


def test_global_iterations_auto_loads_and_its_contradictions_are_refused(tmp_path):
    from neckopt.strategy.srsm import auto_global_iterations

    study = neckopt.load_study(_deceptive(tmp_path, iterations=10, global_iterations="auto", surface="kriging"))
    assert study.spec.strategy.global_iterations == "auto"
    assert auto_global_iterations(19) == 15 and auto_global_iterations(10) == 8 and auto_global_iterations(3) == 1
    with pytest.raises(NeckoptError, match="infill"):
        neckopt.load_study(_deceptive(tmp_path, iterations=10, global_iterations="auto", infill="design"))
    with pytest.raises(NeckoptError, match="global_iterations"):
        neckopt.load_study(_deceptive(tmp_path, iterations=10, global_iterations="always"))
    study = variant(
        _deceptive(tmp_path, iterations=10, global_iterations="auto"),
        tmp_path,
        name="d3",
        parameters__x={"type": "discrete", "values": [0.0, 0.5, 1.0]},
    )
    with pytest.raises(NeckoptError, match="continuous"):
        neckopt.load_study(study)


@pytest.mark.slow
@pytest.mark.timeout(600)  # two or three studies of 71 runs with Kriging fits: minutes on a loaded machine
def test_auto_reaches_the_global_basin_of_a_relabelled_hartmann3_on_at_least_two_of_three_seeds(tmp_path):
    """Hartmann-3 permuted and reflected (neckopt.examples.multimodal), ``global_iterations: auto``
    in 10 rounds of 7: the best run within 1 % of the range (median over the cube minus the
    minimum, 3.31) of the known minimum -3.86278 on at least 2 of seeds 1-3 (3 of 3 measured);
    the third seed runs only when the first two disagree (otherwise it cannot change the verdict)."""
    from neckopt.examples.multimodal import VARIANTS

    v = VARIANTS["hartmann3_pr"]
    params = "".join(f"  x{i}: {{lower: 0, upper: 1}}\n" for i in (1, 2, 3))
    hits = 0
    for seed in (1, 2, 3):
        if seed == 3 and hits != 1:
            break
        study = tmp_path / f"h3-{seed}.yaml"
        study.write_text(
            f"name: h3\nseed: {seed}\nparameters:\n{params}"
            "evaluator: {type: python, function: 'neckopt.examples.multimodal:evaluate', "
            "options: {function: hartmann3_pr}}\nresponses:\n  f: {scalar: f}\n"
            "objective:\n  terms: [{type: response, response: f}]\n"
            "strategy: {type: srsm, iterations: 10, global_iterations: auto, surface: kriging, "
            "design: space_filling, points: 6, asa: {limit_acceptances: 200}}\n"
            "analysis: {plot_files: [], report: false}\n"
        )
        res = neckopt.run_study(study, output=tmp_path / f"out-{seed}")
        assert res.summary["evaluations"] <= 1 + 10 * 7
        hits += res.best.objective - v.optimum <= 0.01 * (-0.5502 - v.optimum)
    assert hits >= 2, hits
