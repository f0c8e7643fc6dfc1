"""Distributions, FORM, importance sampling and Monte Carlo statistics against closed forms and a
second method (neckopt.probabilistic, OpenTURNS underneath)."""

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize
from scipy.stats import norm

from neckopt.probabilistic import describe, exceedance, form, importance_sampling, marginal, parameter_form, sample

LINEAR = [{"type": "normal", "mean": 10.0, "std": 2.0}, {"type": "normal", "mean": 5.0, "std": 1.0}]


def linear(X):
    return 3.0 * X[:, 0] - 2.0 * X[:, 1]


def test_form_on_a_linear_limit_state_of_normal_variables_is_exact_and_sampling_agrees_within_its_interval():
    ms = [marginal(s) for s in LINEAR]
    beta = (35.0 - (3 * 10 - 2 * 5)) / np.sqrt(9 * 4 + 4 * 1)  # (threshold - mean) / std of 3 X1 - 2 X2
    r = form(linear, ms, 35.0, "upper")
    assert r.converged and r.beta == pytest.approx(beta, abs=1e-7)
    assert r.probability == pytest.approx(norm.sf(beta), rel=1e-7)
    assert linear(r.design_point[None, :])[0] == pytest.approx(35.0, abs=1e-6)
    assert r.importance == pytest.approx([0.9, 0.1], abs=1e-7)  # (3·2)² : (2·1)² of 40
    mc = exceedance(linear(sample(ms, 200_000, np.random.default_rng(3))), 35.0)
    assert mc["ci"][0] <= norm.sf(beta) <= mc["ci"][1] and mc["samples"] == 200_000
    s = importance_sampling(r, 20_000, seed=4)
    assert s["ci"][0] <= norm.sf(beta) <= s["ci"][1] and s["cov"] < 0.03 and s["samples"] == 20_000
    low = form(linear, ms, 5.0, "lower")  # the other tail
    assert low.beta == pytest.approx((20.0 - 5.0) / np.sqrt(40.0), abs=1e-7)


def test_on_the_cubic_limit_state_importance_sampling_matches_ten_million_plain_samples_and_form_a_second_search():
    """g = x1³ + x2³ < 18, x1 ~ N(10, 5), x2 ~ N(9.9, 5) (Grooteman 2008, Struct. Saf. 30:533):
    FORM's linearisation is poor here, the sampling around its design point is not."""
    ms = [marginal({"type": "normal", "mean": 10.0, "std": 5.0}), marginal({"type": "normal", "mean": 9.9, "std": 5.0})]

    def cubic(X):
        return X[:, 0] ** 3 + X[:, 1] ** 3

    r = form(cubic, ms, 18.0, "lower")
    rng = np.random.default_rng(11)
    mc = exceedance(cubic(np.column_stack([rng.normal(10, 5, 10**7), rng.normal(9.9, 5, 10**7)])), 18.0, "lower")
    s = importance_sampling(r, 40_000, seed=2)
    assert s["ci"][0] <= mc["ci"][1] and mc["ci"][0] <= s["ci"][1], (s, mc)  # the intervals overlap
    assert abs(s["probability"] - mc["probability"]) < 0.05 * mc["probability"]
    # the design point: the nearest point of the limit state to the origin of the standard space
    to_x = lambda u: np.array([10.0, 9.9]) + 5.0 * u
    best = minimize(
        lambda u: u @ u,
        np.array([-1.0, -1.0]),
        method="SLSQP",
        constraints={"type": "eq", "fun": lambda u: cubic(to_x(u)[None, :])[0] - 18.0},
    )
    assert r.beta == pytest.approx(np.sqrt(best.fun), rel=1e-4)
    assert r.probability == pytest.approx(norm.sf(r.beta), rel=1e-9)


@pytest.mark.parametrize(
    "spec",
    [
        {"type": "normal", "mean": 3.0, "std": 0.5},
        {"type": "lognormal", "mean": 3.0, "std": 0.5},
        {"type": "uniform", "mean": 3.0, "std": 0.5},
        {"type": "weibull", "mean": 3.0, "std": 0.5},
        {"type": "gumbel", "mean": 3.0, "std": 0.5},
    ],
)
def test_a_distribution_given_by_mean_and_std_has_them_and_a_design_variable_moves_its_mean(spec):
    d = marginal(spec)
    assert d.getMean()[0] == pytest.approx(3.0, rel=1e-9)
    assert d.getStandardDeviation()[0] == pytest.approx(0.5, rel=1e-9)
    moved = marginal({k: v for k, v in spec.items() if k != "mean"}, mean=7.5)
    assert moved.getMean()[0] == pytest.approx(7.5, rel=1e-9)
    assert moved.getStandardDeviation()[0] == pytest.approx(0.5, rel=1e-9)
    x = sample([d], 100_000, np.random.default_rng(0))[:, 0]
    assert np.mean(x) == pytest.approx(3.0, abs=0.01) and np.std(x) == pytest.approx(0.5, rel=0.02)


def test_native_parameters_are_the_families_own_and_a_design_variable_translates_them():
    d = marginal({"type": "weibull", "scale": 2.0, "shape": 1.5})
    from scipy.special import gamma

    assert d.getMean()[0] == pytest.approx(2.0 * gamma(1 + 1 / 1.5), rel=1e-9)  # scale Γ(1 + 1/shape)
    t = marginal({"type": "truncated_normal", "mu": 0.0, "sigma": 1.0, "lower": -1.0, "upper": 2.0})
    phi, Phi = norm.pdf, norm.cdf
    assert t.getMean()[0] == pytest.approx((phi(-1) - phi(2)) / (Phi(2) - Phi(-1)), rel=1e-9)
    moved = marginal({"type": "truncated_normal", "mu": 0.0, "sigma": 1.0, "lower": -1.0, "upper": 2.0}, mean=5.0)
    assert moved.getMean()[0] == pytest.approx(5.0)
    assert moved.getStandardDeviation()[0] == pytest.approx(t.getStandardDeviation()[0])
    g = marginal({"type": "gumbel", "scale": 2.0, "location": 1.0})
    assert g.getMean()[0] == pytest.approx(1.0 + 2.0 * np.euler_gamma, rel=1e-9)


def test_a_distribution_with_the_wrong_keys_is_refused_naming_the_forms_it_takes():
    with pytest.raises(ValueError, match=r"lognormal distribution is given by \(mean, std\) or \(mu_log, sigma_log\)"):
        parameter_form({"type": "lognormal", "mean": 1.0, "sigma_log": 0.1})
    with pytest.raises(ValueError, match="takes no 'mean'"):
        parameter_form({"type": "normal", "mean": 1.0, "std": 0.1}, mean_given=True)
    assert parameter_form({"type": "normal", "std": 0.1}, mean_given=True) == ("mean", "std")


def test_samples_come_from_the_generator_and_a_latin_hypercube_has_one_point_per_stratum():
    ms = [marginal(s) for s in LINEAR]
    a, b = sample(ms, 50, np.random.default_rng(7)), sample(ms, 50, np.random.default_rng(7))
    assert np.array_equal(a, b)
    X = sample(ms, 50, np.random.default_rng(7), method="lhs")
    strata = np.floor(norm.cdf((X - [10.0, 5.0]) / [2.0, 1.0]) * 50).astype(int)
    assert all(sorted(strata[:, j]) == list(range(50)) for j in range(2))


def test_statistics_of_samples():
    y = np.r_[np.arange(1.0, 101.0), np.nan]
    d = describe(y)
    assert d["samples"] == 100 and d["mean"] == 50.5 and d["q50"] == 50.5
    assert d["std"] == pytest.approx(np.std(y[:-1], ddof=1))
    e = exceedance(y, 90.0)
    assert e["failures"] == 10 and e["probability"] == 0.1 and e["ci"][0] < 0.1 < e["ci"][1]


def _written(tmp_path, data: dict):
    """``data`` as the study file ``<name>.yaml`` in ``tmp_path``, without a report."""
    import yaml

    data = {**data, "analysis": {"report": False, "plot_files": []}}
    path = tmp_path / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _mc_study(tmp_path, mode="metamodel", name="mc", **strategy):
    return _written(
        tmp_path,
        {
            "name": name,
            "seed": 3,
            "parameters": {
                "x1": {"noise": True, "distribution": {"type": "normal", "mean": 10.0, "std": 2.0}},
                "x2": {"lower": 0.0, "upper": 10.0, "start": 5.0, "distribution": {"type": "normal", "std": 1.0}},
            },
            "evaluator": {
                "type": "python",
                "function": "neckopt.examples.reliability:limit_states",
                "options": strategy.pop("options", {}),
            },
            "responses": {"linear": {"scalar": "linear"}, "cubic": {"scalar": "cubic"}},
            "objective": {"terms": [{"type": "response", "response": "linear"}]},
            "constraints": [{"response": "linear", "upper": 35.0}],
            "strategy": {"type": "monte_carlo", "mode": mode, **strategy},
        },
    )


@pytest.mark.slow
def test_monte_carlo_on_the_metamodel_of_a_linear_response_gives_its_moments_probability_and_variance_shares(tmp_path):
    """3 x1 − 2 x2 with x1 ~ N(10, 2) (noise) and x2 ~ N(5, 1) (a design variable at its start):
    mean 20, std √40, P(> 35) = Φ(−15/√40), shares 36/40 and 4/40."""
    import neckopt

    res = neckopt.run_study(_mc_study(tmp_path, surface="quadratic"), output=tmp_path / "out")
    out = tmp_path / "out"
    stats = pd.read_csv(out / "monte_carlo_statistics.csv").set_index("response")
    n = stats.loc["linear", "samples"]
    assert n == 100_000 and res.summary["evaluations"] == 10  # 10 runs for a quadratic surface, no more
    assert abs(stats.loc["linear", "mean"] - 20.0) < 3 * np.sqrt(40 / n)
    assert stats.loc["linear", "std"] == pytest.approx(np.sqrt(40.0), rel=0.01)
    prob = pd.read_csv(out / "monte_carlo_probabilities.csv").iloc[0]
    exact = norm.sf(15 / np.sqrt(40))
    assert prob["beta"] == pytest.approx(15 / np.sqrt(40), rel=1e-6)
    assert prob["form_probability"] == pytest.approx(exact, rel=1e-5)
    assert prob["mc_ci_low"] <= exact <= prob["mc_ci_high"] and prob["is_ci_low"] <= exact <= prob["is_ci_high"]
    assert prob["design_point_x1"] == pytest.approx(14.5, rel=1e-5)
    assert prob["design_point_x2"] == pytest.approx(4.25, rel=1e-5)
    share = pd.read_csv(out / "monte_carlo_contribution.csv").query("response == 'linear'").set_index("parameter")
    assert share["S1"].to_numpy() == pytest.approx([0.9, 0.1], abs=0.02)
    assert share["ST"].to_numpy() == pytest.approx([0.9, 0.1], abs=0.02)


@pytest.mark.slow
def test_monte_carlo_strategy_refuses_a_variable_without_distribution_and_others_refuse_distributions(tmp_path):
    import yaml

    from conftest import run_cli

    path = _mc_study(tmp_path)
    data = yaml.safe_load(path.read_text())
    del data["parameters"]["x2"]["distribution"]
    path.write_text(yaml.safe_dump(data))
    r = run_cli("check", path)
    assert r.returncode != 0 and "parameters.x2" in r.stderr + r.stdout
    assert "give it a 'distribution'" in r.stderr + r.stdout
    data = yaml.safe_load(_mc_study(tmp_path, name="srsm").read_text())
    data["strategy"] = {"type": "srsm", "iterations": 2}
    path.write_text(yaml.safe_dump(data))
    r = run_cli("check", path)
    text = r.stderr + r.stdout
    assert r.returncode != 0 and "parameters.x1.noise" in text and "parameters.x2.distribution" in text, text
    assert "Traceback" not in text


@pytest.mark.slow
def test_monte_carlo_direct_resumes_after_sigkill_without_running_a_sample_twice(tmp_path):
    import json

    import neckopt
    from conftest import kill_repeatedly, logged_points, recorded_points, resume_matches_reference

    (tmp_path / "ref").mkdir()
    opts = {"delay": 0.02}
    ref = _mc_study(
        tmp_path / "ref",
        mode="direct",
        name="mc-kill",
        samples=40,
        importance_samples=30,
        options={**opts, "log": str(tmp_path / "ref.log")},
    )
    neckopt.run_study(ref, output=tmp_path / "ref-out")
    reference = json.loads((tmp_path / "ref-out" / "summary.json").read_text())
    log = tmp_path / "killed.log"
    study = _mc_study(
        tmp_path, mode="direct", name="mc-kill", samples=40, importance_samples=30, options={**opts, "log": str(log)}
    )
    in_flight = kill_repeatedly(study, tmp_path / "out", log, (15, 35))  # in the samples, in FORM
    assert 0 < len(recorded_points(tmp_path / "out")) < reference["evaluations"]
    assert len(logged_points(log)) > 40  # the second kill: past the samples
    resume_matches_reference(study, tmp_path / "out", log, reference, in_flight)
    a = pd.read_csv(tmp_path / "ref-out" / "monte_carlo_probabilities.csv")
    b = pd.read_csv(tmp_path / "out" / "monte_carlo_probabilities.csv")
    pd.testing.assert_frame_equal(a, b)
    assert a.loc[0, "beta"] == pytest.approx(15 / np.sqrt(40), rel=1e-6)  # FORM through the runs, exact
    assert a.loc[0, "mc_samples"] == 40


def _rbdo_study(tmp_path, name, function, parameters, responses, constraints, **strategy):
    return _written(
        tmp_path,
        {
            "name": name,
            "seed": 1,
            "parameters": parameters,
            "evaluator": {"type": "python", "function": f"neckopt.examples.reliability:{function}"},
            "responses": {r: {"scalar": r} for r in responses},
            "objective": {"terms": [{"type": "response", "response": "cost"}]},
            "constraints": constraints,
            "strategy": {"type": "srsm", "iterations": 12, "surface": "quadratic", **strategy},
        },
    )


@pytest.mark.slow
def test_reliability_based_design_finds_the_closed_form_optimum_and_checks_it_through_the_evaluator(tmp_path):
    """min x1² + x2² with P(x1 + 2 x2 − x3 < 10) ≤ Φ(−3), x1, x2 ~ N(d, 0.5), x3 ~ N(0, 1) noise:
    d1 + 2 d2 ≥ 14.5, so d = (2.9, 5.8), cost 42.05 (examples.reliability.linear_capacity)."""
    import neckopt

    p = float(norm.sf(3.0))
    normal = {"type": "normal", "std": 0.5}
    res = neckopt.run_study(
        _rbdo_study(
            tmp_path,
            "rbdo-linear",
            "linear_capacity",
            {
                "x1": {"lower": 0.0, "upper": 10.0, "start": 5.0, "distribution": normal},
                "x2": {"lower": 0.0, "upper": 10.0, "start": 5.0, "distribution": normal},
                "x3": {"noise": True, "distribution": {"type": "normal", "mean": 0.0, "std": 1.0}},
            },
            ["cost", "capacity"],
            [{"response": "capacity", "lower": 10.0, "probability": p}],
            reliability_samples=400,
        ),
        output=tmp_path / "out",
    )
    best = res.summary["best"]
    assert best["parameters"]["x1"] == pytest.approx(2.9, rel=1e-3)
    assert best["parameters"]["x2"] == pytest.approx(5.8, rel=1e-3)
    assert best["parameters"]["x3"] == 0.0  # a noise variable stays at its mean
    assert best["objective"] == pytest.approx(42.05, rel=1e-3)
    check = pd.read_csv(res.output / "reliability_check.csv").iloc[0]
    assert check["method"].startswith("importance sampling") and check["samples"] == 400
    assert check["metamodel_beta"] == pytest.approx(3.0, rel=1e-3)
    assert check["ci_low"] <= p <= check["ci_high"] and check["verdict"].startswith("at the target")


@pytest.mark.slow
def test_reliability_based_design_of_the_youn_choi_problem_matches_a_nested_double_loop_within_one_percent(tmp_path):
    """Youn & Choi's two-variable, three-constraint problem at β_t = 3 (σ = 0.3): SRSM with SORA on
    quadratic surfaces against the performance-measure optimum by a nested double loop of SLSQP on
    the exact functions — (3.4391, 3.2866), cost 6.7257, as published (Youn & Choi 2004, recalled [R])."""
    import neckopt
    from neckopt.examples.reliability import youn_choi

    p = float(norm.sf(3.0))
    normal = {"type": "normal", "std": 0.3}
    res = neckopt.run_study(
        _rbdo_study(
            tmp_path,
            "rbdo-yc",
            "youn_choi",
            {
                "x1": {"lower": 0.0, "upper": 10.0, "start": 5.0, "distribution": normal},
                "x2": {"lower": 0.0, "upper": 10.0, "start": 5.0, "distribution": normal},
            },
            ["cost", "g1", "g2", "g3"],
            [{"response": g, "lower": 0.0, "probability": p} for g in ("g1", "g2", "g3")],
            reliability_samples=40,
        ),
        output=tmp_path / "out",
    )

    def g(i, x):
        return youn_choi({"x1": x[0], "x2": x[1]})["scalars"][f"g{i}"]

    def percentile(i, d):  # min of G_i on the circle ‖u‖ = 3 around d (σ = 0.3)
        starts = [np.array(v, float) / np.linalg.norm(v) * 3 for v in ([-1, -1], [1, -1], [-1, 1], [1, 1])]
        return min(
            minimize(
                lambda u: g(i, d + 0.3 * u),
                u0,
                method="SLSQP",
                options={"ftol": 1e-14},
                constraints={"type": "eq", "fun": lambda u: u @ u - 9.0},
            ).fun
            for u0 in starts
        )

    ref = minimize(
        lambda d: d[0] + d[1],
        [3.5, 3.5],
        method="SLSQP",
        bounds=[(0, 10)] * 2,
        options={"ftol": 1e-12},
        constraints=[{"type": "ineq", "fun": (lambda d, i=i: percentile(i, d))} for i in (1, 2, 3)],
    )
    assert ref.x == pytest.approx([3.4391, 3.2866], abs=2e-3) and ref.fun == pytest.approx(6.7257, abs=2e-3)
    best = res.summary["best"]
    assert best["objective"] == pytest.approx(ref.fun, rel=0.01)
    assert [best["parameters"]["x1"], best["parameters"]["x2"]] == pytest.approx(list(ref.x), rel=0.01)
    assert res.summary["iterations"] <= 13 and "reliability of the design" in res.stop_reason


@pytest.mark.slow
def test_robust_design_minimises_mean_plus_three_standard_deviations_at_the_closed_form_optimum(tmp_path):
    """r = (x1 − 3)² + x1 x2, x2 ~ N(0, 1) noise: mean (x1 − 3)², standard deviation |x1| (exact
    to first order: r is linear in x2), so mean + 3 std = (x1 − 3)² + 3 x1 is least at x1 = 1.5,
    6.75; a run's objective is its value alone (2.25 there)."""
    import neckopt

    data = {
        "name": "robust",
        "seed": 1,
        "parameters": {
            "x1": {"lower": 0.0, "upper": 5.0, "start": 4.0},
            "x2": {"noise": True, "distribution": {"type": "normal", "mean": 0.0, "std": 1.0}},
        },
        "evaluator": {"type": "python", "function": "neckopt.examples.reliability:robust_quadratic"},
        "responses": {"r": {"scalar": "r"}},
        "objective": {
            "terms": [
                {"type": "response", "response": "r", "statistic": "mean"},
                {"type": "response", "response": "r", "statistic": "std", "weight": 3.0},
            ]
        },
        "strategy": {"type": "srsm", "iterations": 8, "surface": "quadratic"},
    }
    res = neckopt.run_study(_written(tmp_path, data), output=tmp_path / "out")
    best = res.summary["best"]
    assert best["parameters"]["x1"] == pytest.approx(1.5, rel=1e-3) and best["parameters"]["x2"] == 0.0
    assert best["objective"] == pytest.approx(2.25, rel=1e-3)
    last = res.iterations.dropna(subset=["predicted_objective"]).iloc[-1]
    assert last["predicted_objective"] == pytest.approx(6.75, rel=1e-3)
    assert {"response_r_mean", "response_r_std"} <= set(res.runs.columns) and res.runs["response_r_std"].isna().all()


@pytest.mark.slow
def test_a_monte_carlo_report_has_its_histograms_probabilities_and_contributions_in_headless_chromium(tmp_path):
    import yaml

    import neckopt
    from neckopt.report.browser import inspect

    path = _mc_study(tmp_path, surface="quadratic", samples=20_000)
    data = yaml.safe_load(path.read_text())
    data["analysis"]["report"] = True
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    res = neckopt.run_study(path, output=tmp_path / "out")
    page = inspect(res.output / "report.html")
    assert {
        "Distributions of the responses (Monte Carlo)",
        "Correlation of the samples",
        "Probability of passing the bounds",
        "Stochastic contribution",
    } <= set(page["titles"])
    assert "Identifiability of the parameters" not in page["titles"]  # nothing was optimised
    ok, total = page["images"]
    assert ok == total and page["resources"] == 0
    assert page["plots"] >= 2 and page["plot_errors"] == [] and page["unhovered"] == []  # histograms, shares
    html = (res.output / "report.html").read_text()
    assert "standard deviation" in html and "β (FORM)" in html and "2.372" in html  # β = 15/√40


@pytest.mark.slow
def test_check_names_every_mistake_of_the_probabilistic_keys_in_one_pass(tmp_path):
    from conftest import run_cli

    path = tmp_path / "bad.yaml"
    path.write_text("""name: bad
parameters:
  x1: {noise: true, distribution: {type: normall, mean: 10.0, std: 2.0}}
  x2: {lower: 0, upper: 10, start: 5.0, distribution: {type: normal, mean: 3, std: 1.0}}
  x3: {noise: true, distribution: {type: lognormal, mean: 1.0}}
  x4: {noise: true}
evaluator: {type: python, function: "neckopt.examples.reliability:limit_states"}
responses:
  linear: {scalar: linear}
objective: {terms: [{type: response, response: linear}]}
constraints:
  - {response: linear, upper: 35.0, lower: 1.0, probability: 0.01}
strategy: {type: monte_carlo, mode: metamodell}
""")
    r = run_cli("check", path)
    lines = [ln for ln in (r.stderr + r.stdout).splitlines() if ln.startswith(str(path))]
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert [ln.split(": ", 2)[0].rsplit(":", 1)[1] for ln in lines] == ["3", "4", "5", "6", "12", "13"], lines
    text = "\n".join(lines)
    for expected in (
        "parameters.x1.distribution.type",
        "takes no 'mean'",
        "(mean, std) or (mu_log, sigma_log)",
        "a noise variable needs a 'distribution'",
        "bounds one side",
        "strategy.mode",
    ):
        assert expected in text, expected


@pytest.mark.slow
def test_monte_carlo_through_the_evaluator_gives_the_same_tables_with_one_or_two_workers(tmp_path):
    import neckopt

    one = neckopt.run_study(
        _mc_study(tmp_path, mode="direct", name="mc-one", samples=40, importance_samples=20), output=tmp_path / "one"
    )
    two = neckopt.run_study(
        _mc_study(tmp_path, mode="direct", name="mc-one", samples=40, importance_samples=20),
        output=tmp_path / "two",
        jobs=2,
    )
    for table in ("statistics", "probabilities"):
        pd.testing.assert_frame_equal(
            pd.read_csv(one.output / f"monte_carlo_{table}.csv"), pd.read_csv(two.output / f"monte_carlo_{table}.csv")
        )
    assert one.runs[["x1", "x2", "linear"]].equals(two.runs[["x1", "x2", "linear"]])
